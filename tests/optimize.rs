//! `mountsweep optimize` end to end through the binary (issue 17): the search is the same on 1
//! and 2 threads, a SIGKILLed search resumes without re-running a job and ends the same, every
//! evaluation is a row that `rank --sweep` ranks with the incumbent first, the band and the
//! limits hold, the search does no worse than a grid of four times its budget, the validation
//! and the `simulate` command of the best design, and the refusals of bad sweep files.

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use polars::prelude::DataFrame;
use serde_json::Value;

mod common;
use common::{mountsweep, read, split, text, without_time};

/// Short jobs: 0.5 s of model time, no spectra.
const SHORT: &str = "[set]\n\"solver.steps\" = 5000\n\"spectral.enabled\" = false\n";

/// Stiffness `mounts.c1` on a linear range and damping `mounts.k1` on a log range; with the
/// default model, f_z spans about 7.8–11.0 Hz over the stiffness range.
const FACTORS: &str = "[[factor]]\nkey = \"mounts.c1\"\nrange = [1.0e6, 2.0e6]\n\
                       [[factor]]\nkey = \"mounts.k1\"\nrange = [620.0, 62000.0]\nscale = \"log\"\n";

/// A band that rejects the soft third of the stiffness range.
const BAND: &str = "fz_band_hz = [9.0, 11.0]\n";

fn sweep(dir: &Path, name: &str, body: &str) -> String {
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), format!("name = \"{name}\"\n{body}")).unwrap();
    file
}

/// A search over [`FACTORS`] with `optimize` and `rank` as the bodies of those tables.
fn search(dir: &Path, name: &str, set: &str, optimize: &str, rank: &str) -> String {
    sweep(
        dir,
        name,
        &format!("seed = 3\nreplicates = 2\n{set}[optimize]\n{optimize}{FACTORS}[rank]\n{rank}"),
    )
}

fn floats(df: &DataFrame, col: &str) -> Vec<f64> {
    df.column(col)
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect()
}

fn strings(df: &DataFrame, col: &str) -> Vec<String> {
    df.column(col)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap().to_string())
        .collect()
}

fn u64s(df: &DataFrame, col: &str) -> Vec<u64> {
    let c = df.column(col).unwrap();
    let c = c.cast(&polars::prelude::DataType::UInt64).unwrap();
    c.u64().unwrap().iter().map(|v| v.unwrap()).collect()
}

fn run_ok(args: &[&str], dir: &Path) -> (String, String) {
    let out = mountsweep(args, dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    (text(&out.stdout), err)
}

fn json_of(args: &[&str], dir: &Path) -> Value {
    let (out, _) = run_ok(args, dir);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, got {v}"))
}

/// Per design (its `design_id`, in table order): the replicate means of `columns` and the
/// design's `iteration`, from a results table.
struct Design {
    id: String,
    iteration: u64,
    c1: f64,
    k1: f64,
    means: HashMap<String, f64>,
}

fn designs(df: &DataFrame) -> Vec<Design> {
    let ids = strings(df, "design_id");
    let iteration = u64s(df, "iteration");
    let (c1, k1) = (floats(df, "mounts.c1"), floats(df, "mounts.k1"));
    let cols = [
        "heat_j",
        "f_z_hz",
        "deform_peak_x_m",
        "deform_peak_y_m",
        "force_rms_z_n",
    ];
    let values: Vec<Vec<f64>> = cols.iter().map(|c| floats(df, c)).collect();
    let xy: Vec<f64> = (0..df.height())
        .map(|i| values[2][i].max(values[3][i]))
        .collect();
    let mut out: Vec<Design> = Vec::new();
    let mut count: Vec<usize> = Vec::new();
    for i in 0..df.height() {
        if out.last().is_none_or(|d| d.id != ids[i]) {
            out.push(Design {
                id: ids[i].clone(),
                iteration: iteration[i],
                c1: c1[i],
                k1: k1[i],
                means: HashMap::new(),
            });
            count.push(0);
        }
        let d = out.last_mut().unwrap();
        assert_eq!(d.iteration, iteration[i], "one iteration per design");
        *count.last_mut().unwrap() += 1;
        for (c, v) in cols.iter().zip(&values) {
            *d.means.entry(c.to_string()).or_default() += v[i];
        }
        // rank's horizontal deformation: per replicate the larger of x and y, then the mean.
        *d.means.entry("deform_peak_xy_m".into()).or_default() += xy[i];
    }
    for (d, n) in out.iter_mut().zip(count) {
        for v in d.means.values_mut() {
            *v /= n as f64;
        }
    }
    out
}

#[test]
fn a_search_is_the_same_on_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let file = search(
        dir.path(),
        "threads",
        SHORT,
        "budget = 40\ninitial = 8\nvalidate = 4\n",
        &format!("{BAND}max_deform_xy_mm = 8.5\n"),
    );
    let one = json_of(
        &[
            "optimize",
            &file,
            "--threads",
            "1",
            "--out",
            "one.parquet",
            "--json",
        ],
        dir.path(),
    );
    let two = json_of(
        &[
            "optimize",
            &file,
            "--threads",
            "2",
            "--out",
            "two.parquet",
            "--json",
        ],
        dir.path(),
    );
    // No timing fields in the JSON: the whole object agrees, the printed command included.
    assert_eq!(one, two);
    let (a, b) = (
        read(&dir.path().join("one.parquet")),
        read(&dir.path().join("two.parquet")),
    );
    assert_eq!(a.height(), 40 * 2);
    // The table is in plan order, with an iteration column, and bit for bit the same.
    assert_eq!(u64s(&a, "plan_index"), (0..80).collect::<Vec<u64>>());
    assert!(a.column("iteration").is_ok());
    assert!(without_time(&a).equals_missing(&without_time(&b)));
    let (va, vb) = (
        read(&dir.path().join("one.validate.parquet")),
        read(&dir.path().join("two.validate.parquet")),
    );
    assert_eq!(va.height(), 3 * 4, "3 finalists × 4 validation seeds");
    assert!(without_time(&va).equals_missing(&without_time(&vb)));
}

/// The job keys of every row on disk (the table and its parts) with their `elapsed_s`.
fn finished_jobs(table: &Path) -> HashMap<String, u64> {
    let mut files = Vec::new();
    if table.is_file() {
        files.push(table.to_path_buf());
    }
    let parts = table.with_extension("parquet.parts");
    if let Ok(dir) = std::fs::read_dir(&parts) {
        for e in dir.flatten() {
            let p = e.path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".parquet") && !name.starts_with('.') {
                files.push(p);
            }
        }
    }
    let mut out = HashMap::new();
    for p in files {
        let df = read(&p);
        for (k, t) in strings(&df, "job_key")
            .into_iter()
            .zip(floats(&df, "elapsed_s"))
        {
            out.insert(k, t.to_bits());
        }
    }
    out
}

#[test]
fn a_sigkilled_search_resumes_without_rerunning_a_job_and_ends_the_same() {
    let dir = tempfile::tempdir().unwrap();
    // 200 designs × 2 replicates of 2 s of model time: a few seconds, in ~40 batches.
    let file = search(
        dir.path(),
        "kill",
        "[set]\n\"solver.steps\" = 20000\n\"spectral.enabled\" = false\n",
        "budget = 200\ninitial = 16\nvalidate = 4\n",
        BAND,
    );
    let reference = json_of(
        &["optimize", &file, "--out", "ref.parquet", "--json"],
        dir.path(),
    );
    let total = reference["jobs_run"].as_u64().unwrap();
    assert_eq!(total, 200 * 2 + 3 * 4);
    assert_eq!(reference["jobs_skipped"], 0);

    let table = dir.path().join("results/kill.parquet");
    let parts = dir.path().join("results/kill.parquet.parts");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["optimize", &file, "--threads", "2", "--json"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill several batches in: once the table holds 100 rows (50 designs) and a batch has
    // parts on disk.
    let started = Instant::now();
    let mut rows_seen = 0;
    while started.elapsed() < Duration::from_secs(60) {
        if rows_seen < 100 && table.is_file() {
            rows_seen = read(&table).height();
        }
        let parts_now = std::fs::read_dir(&parts).map_or(0, |d| d.count());
        if rows_seen >= 100 && parts_now >= 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !dir.path().join("results/kill.validate.parquet").exists(),
        "the kill came after the search ended; make the search longer"
    );
    let before = finished_jobs(&table);
    assert!(!before.is_empty(), "nothing finished before the kill");
    eprintln!("{} jobs on disk at the kill", before.len());
    assert!(
        (before.len() as u64) < 400,
        "the search was done at the kill"
    );

    let resumed = json_of(&["optimize", &file, "--json"], dir.path());
    // Nothing on disk ran twice: the rerun ran exactly what the first run had not.
    assert_eq!(
        resumed["jobs_run"].as_u64().unwrap() + before.len() as u64,
        total,
        "{} jobs were on disk at the kill",
        before.len()
    );
    assert_eq!(
        resumed["jobs_skipped"].as_u64().unwrap(),
        before.len() as u64
    );
    let mut same = resumed.clone();
    for k in ["jobs_run", "jobs_skipped"] {
        same[k] = reference[k].clone();
    }
    assert_eq!(same, reference, "the resumed search ends the same");
    let (got, want) = (read(&table), read(&dir.path().join("ref.parquet")));
    assert!(without_time(&got).equals_missing(&without_time(&want)));
    // The rows from before the kill are those rows, untouched.
    let elapsed: HashMap<String, u64> = strings(&got, "job_key")
        .into_iter()
        .zip(floats(&got, "elapsed_s").into_iter().map(f64::to_bits))
        .collect();
    for (key, t) in &before {
        assert_eq!(elapsed.get(key), Some(t), "job {key} ran again");
    }
    assert!(!parts.exists());

    // Once more: nothing runs and the table stays.
    let again = json_of(&["optimize", &file, "--json"], dir.path());
    assert_eq!(again["jobs_run"], 0);
    assert_eq!(again["jobs_skipped"].as_u64().unwrap(), total);
    assert!(read(&table).equals_missing(&got));
}

#[test]
fn every_evaluation_is_a_row_and_rank_lists_the_incumbent_first() {
    let dir = tempfile::tempdir().unwrap();
    let file = search(
        dir.path(),
        "rows",
        SHORT,
        "budget = 30\ninitial = 8\nvalidate = 2\n",
        &format!("{BAND}max_deform_xy_mm = 8.5\n"),
    );
    let j = json_of(&["optimize", &file, "--json"], dir.path());
    let df = read(&dir.path().join("results/rows.parquet"));
    let ds = designs(&df);
    let evaluations = j["evaluations"].as_u64().unwrap();
    assert_eq!(evaluations, 30);
    assert_eq!(ds.len() as u64, evaluations, "one design per evaluation");
    assert_eq!(df.height() as u64, 2 * evaluations, "a row per replicate");
    let ids: std::collections::HashSet<&str> = ds.iter().map(|d| d.id.as_str()).collect();
    assert_eq!(ids.len(), ds.len(), "no design evaluated twice");
    // Iterations run 0 (the initial designs that passed the screen) … `iterations`, in order.
    let iterations = j["iterations"].as_u64().unwrap();
    assert!(iterations >= 1);
    assert!(ds.windows(2).all(|w| w[0].iteration <= w[1].iteration));
    assert_eq!(ds.last().unwrap().iteration, iterations);
    let initial = ds.iter().filter(|d| d.iteration == 0).count();
    assert!((1..=8).contains(&initial), "{initial} initial designs");

    let rank = json_of(
        &["rank", "results/rows.parquet", "--sweep", &file, "--json"],
        dir.path(),
    );
    let first = &rank["designs"][0];
    assert_eq!(first["rank"], 1);
    assert_eq!(first["feasible"], true);
    assert_eq!(first["params"], j["best"]["params"], "rank: {first}");
    assert_eq!(first["heat_j"]["mean"], j["best"]["objective"]["mean"]);
    // The human table too.
    let (human, _) = run_ok(
        &["rank", "results/rows.parquet", "--sweep", &file],
        dir.path(),
    );
    let row1 = human.lines().nth(2).unwrap();
    assert!(row1.trim_start().starts_with("1 "), "{human}");
}

#[test]
fn the_band_and_the_limits_hold_and_an_infeasible_start_ends_feasible() {
    let dir = tempfile::tempdir().unwrap();

    // The band: designs with f_z below 9 Hz are rejected before any job, so no row has one.
    let file = search(
        dir.path(),
        "band",
        SHORT,
        "budget = 30\ninitial = 8\nvalidate = 0\n",
        BAND,
    );
    let j = json_of(&["optimize", &file, "--json"], dir.path());
    assert!(j["rejected"].as_u64().unwrap() > 0, "{j}");
    let df = read(&dir.path().join("results/band.parquet"));
    let fz = floats(&df, "f_z_hz");
    assert!(!fz.is_empty());
    assert!(fz.iter().all(|f| (9.0..=11.0).contains(f)), "{fz:?}");

    // An infeasible start: the horizontal deformation is least (8.04 mm) for k1 near 3e4 and
    // a soft c1; at most 8.06 mm holds only around there, where none of the 6 initial designs
    // lies (checked below).
    let limit_mm = 8.06;
    let file = search(
        dir.path(),
        "start",
        SHORT,
        "budget = 60\ninitial = 6\nvalidate = 4\n",
        &format!("max_deform_xy_mm = {limit_mm}\n"),
    );
    let j = json_of(&["optimize", &file, "--json"], dir.path());
    let ds = designs(&read(&dir.path().join("results/start.parquet")));
    let limit = limit_mm / 1000.0;
    let initial: Vec<&Design> = ds.iter().filter(|d| d.iteration == 0).collect();
    assert_eq!(initial.len(), 6);
    for d in &initial {
        assert!(
            d.means["deform_peak_xy_m"] > limit,
            "an initial design meets the limit (c1 {}, k1 {}): not an infeasible start",
            d.c1,
            d.k1
        );
    }
    let xy = f(&j["best"]["metrics"]["deform_peak_xy_m"]);
    assert!(xy <= limit, "best: {xy} m");
    assert!(ds.iter().any(|d| d.means["deform_peak_xy_m"] <= limit));

    // A band the factors' ranges cannot reach: refused before any job, naming the key and
    // the span of f_z.
    let file = search(
        dir.path(),
        "reach",
        SHORT,
        "budget = 30\ninitial = 8\n",
        "fz_band_hz = [20.0, 25.0]\n",
    );
    let out = mountsweep(&["optimize", &file, "--out", "reach/r.parquet"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = std::fs::read_to_string(dir.path().join(&file))
        .unwrap()
        .lines()
        .position(|l| l.starts_with("fz_band_hz"))
        .unwrap()
        + 1;
    for needle in [
        format!("reach.toml:{line}:"),
        "`rank.fz_band_hz`".into(),
        "20–25 Hz".into(),
        "spans 7.".into(),
        "–10.9".into(),
    ] {
        assert!(err.contains(&needle), "expected {needle:?} in: {err}");
    }
    assert!(!dir.path().join("reach").exists(), "nothing was written");

    // A deformation limit no design meets: exit 1, no best reported.
    let file = search(
        dir.path(),
        "none",
        SHORT,
        "budget = 20\ninitial = 8\n",
        "max_deform_xy_mm = 1.0\n",
    );
    let out = mountsweep(&["optimize", &file, "--json"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no feasible design"), "{err}");
    assert!(out.stdout.is_empty(), "{}", text(&out.stdout));
    assert!(!dir.path().join("results/none.validate.parquet").exists());
}

/// The least heat lies on the deformation limit, either where the stiffness range ends
/// (c1 = 2e6) or where the band does (c1 ≈ 1.35e6), and the search must find the better end
/// within 24 designs. Seed 3 is the test's seed of every other test here, not a chosen one; over
/// 100 seeds of this sweep the search does no worse than the grid of 4B for most
/// (docs/guide/optimize.md gives how many).
#[test]
fn a_search_of_budget_b_does_no_worse_than_a_grid_of_4b() {
    let dir = tempfile::tempdir().unwrap();
    let limits = format!("{BAND}max_deform_xy_mm = 8.5\n");
    let file = search(
        dir.path(),
        "budget",
        SHORT,
        "budget = 24\ninitial = 8\nvalidate = 8\n",
        &limits,
    );
    let j = json_of(&["optimize", &file, "--json"], dir.path());
    assert_eq!(j["evaluations"], 24);
    let found = f(&j["best"]["objective"]["mean"]);

    // The grid: 10 × 10 = 100 ≥ 4 · 24 designs over the same ranges, seeds and limits.
    let grid = sweep(
        dir.path(),
        "grid",
        &format!(
            "seed = 3\nreplicates = 2\n{SHORT}\
             [[axis]]\nkey = \"mounts.c1\"\nlinspace = [1.0e6, 2.0e6, 10]\n\
             [[axis]]\nkey = \"mounts.k1\"\nlogspace = [620.0, 62000.0, 10]\n[rank]\n{limits}"
        ),
    );
    run_ok(&["run", &grid], dir.path());
    let rank = json_of(
        &["rank", "results/grid.parquet", "--sweep", &grid, "--json"],
        dir.path(),
    );
    let grid_designs = rank["designs"].as_array().unwrap();
    assert_eq!(grid_designs.len(), 100);
    let best_grid = &grid_designs[0];
    assert_eq!(
        best_grid["feasible"], true,
        "the grid has a feasible design"
    );
    let grid_heat = f(&best_grid["heat_j"]["mean"]);
    eprintln!(
        "search of 24: {found:.6e} J at {}; best of the 100-design grid: {grid_heat:.6e} J at {}",
        j["best"]["params"], best_grid["params"]
    );
    assert!(
        found <= grid_heat,
        "the search ({found:.6e} J) is worse than the grid ({grid_heat:.6e} J)"
    );

    // The validated best lies inside the limits on the fresh seeds; the search's best is
    // reported as found, and flagged where it breaks a limit there.
    let m = &j["best"]["metrics"];
    assert!((9.0..=11.0).contains(&f(&m["f_z_hz"])));
    assert!(f(&m["deform_peak_xy_m"]) <= 8.5e-3);
    let chosen = &j["validated_best"];
    let i = chosen["finalist"].as_u64().expect("a validated best") as usize;
    let v = &j["validated"][i];
    assert_eq!(v["params"], chosen["params"]);
    assert_eq!(v["holds_limits"], true);
    let vm = &v["validated_metrics"];
    assert!(
        f(&vm["deform_peak_xy_m"]) <= 8.5e-3,
        "validated deformation {vm}"
    );
    assert!((9.0..=11.0).contains(&f(&vm["f_z_hz"])));
    for w in j["validated"].as_array().unwrap() {
        let over = f(&w["validated_metrics"]["deform_peak_xy_m"]) > 8.5e-3;
        assert_eq!(w["holds_limits"], !over, "{w}");
        assert_eq!(
            w["broken_limits"].as_array().unwrap().len(),
            over as usize,
            "{w}"
        );
    }
}

#[test]
fn the_output_names_the_validation_the_simulate_command_and_the_picture() {
    let dir = tempfile::tempdir().unwrap();
    let file = search(
        dir.path(),
        "out",
        SHORT,
        "budget = 24\ninitial = 8\nvalidate = 6\nfinalists = 3\n",
        &format!("{BAND}max_deform_xy_mm = 8.5\n"),
    );
    let j = json_of(
        &["optimize", &file, "--json", "--plot", "plots"],
        dir.path(),
    );
    let best = &j["best"];
    assert!(best["params"]["mounts.c1"].is_f64() && best["params"]["mounts.k1"].is_f64());
    let o = &best["objective"];
    let (mean, lo, hi) = (f(&o["mean"]), f(&o["ci95_low"]), f(&o["ci95_high"]));
    assert!(lo < mean && mean < hi, "{o}");
    assert_eq!(j["evaluations"], 24);
    assert!(j["iterations"].as_u64().unwrap() >= 1);
    let validated = j["validated"].as_array().unwrap();
    assert_eq!(validated.len(), 3);
    for (i, v) in validated.iter().enumerate() {
        let s = &v["validated"];
        assert_eq!(s["n"], 6, "finalist {i}: {v}");
        assert!(f(&s["ci95_low"]) < f(&s["mean"]) && f(&s["mean"]) < f(&s["ci95_high"]));
        if i > 0 {
            assert!(v["vs_best"]["mean"].is_f64(), "finalist {i}: {v}");
        }
    }
    assert_eq!(validated[0]["params"], best["params"]);
    let gap = f(&j["optimism_gap"]);
    assert_eq!(gap, mean - f(&validated[0]["validated"]["mean"]));

    // The printed command reproduces replicate 0 of the best design bit for bit.
    let cmd = j["simulate"].as_str().unwrap();
    let args = split(cmd);
    assert_eq!(args[..2], ["mountsweep", "simulate"]);
    let mut sim_args: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    sim_args.push("--json");
    let sim = json_of(&sim_args, dir.path());
    let df = read(&dir.path().join("results/out.parquet"));
    let (c1, k1, heat) = (
        floats(&df, "mounts.c1"),
        floats(&df, "mounts.k1"),
        floats(&df, "heat_j"),
    );
    let replicate = u64s(&df, "replicate");
    let seed = u64s(&df, "seed");
    let row = (0..df.height())
        .find(|&i| {
            replicate[i] == 0
                && c1[i] == f(&best["params"]["mounts.c1"])
                && k1[i] == f(&best["params"]["mounts.k1"])
        })
        .expect("the best design's replicate 0 is a row");
    assert_eq!(sim["seed"].as_u64(), Some(seed[row]));
    assert_eq!(f(&sim["heat_j"]).to_bits(), heat[row].to_bits(), "{cmd}");

    // The convergence picture: a PNG with something drawn on it.
    let png = dir.path().join("plots/optimize-convergence.png");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let pixels = &buf[..info.buffer_size()];
    assert!(info.width >= 400 && info.height >= 300);
    let first = &pixels[..3];
    let differ = pixels.chunks(3).filter(|p| p != &first).count();
    assert!(differ > 1000, "a blank picture: {differ} pixels differ");
}

#[test]
fn bad_optimize_files_exit_2_naming_file_line_and_key_and_run_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let opt = |o: &str| format!("seed = 3\n{SHORT}[optimize]\n{o}\n{FACTORS}");
    // `# <-` marks the line the message must name.
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "status",
            opt("objective = \"status\" # <-\nbudget = 20\ninitial = 8"),
            vec![
                "`optimize.objective`",
                "\"status\"",
                "not a numeric",
                "heat_j",
            ],
        ),
        (
            "typo",
            opt("objective = \"heat_jj\" # <-\nbudget = 20\ninitial = 8"),
            vec!["`optimize.objective`", "\"heat_jj\"", "not a numeric"],
        ),
        (
            "maxtypo",
            opt("maximize = \"heet_j\" # <-\nbudget = 20\ninitial = 8"),
            vec!["`optimize.maximize`", "\"heet_j\"", "not a numeric"],
        ),
        (
            "budget",
            opt("budget = 4 # <-\ninitial = 8"),
            vec!["`optimize.budget`", "below the initial designs (8)"],
        ),
        (
            "both",
            opt("minimize = \"heat_j\"\nmaximize = \"heat_j\" # <-\nbudget = 20"),
            vec![
                "`optimize.maximize`",
                "one of `objective`",
                "`minimize` or `maximize`",
            ],
        ),
        (
            "unknown",
            opt("budget = 20\nintial = 8 # <-"),
            vec!["`optimize.intial`", "did you mean `optimize.initial`?"],
        ),
        (
            "nofactor",
            format!("seed = 3\n{SHORT}[optimize] # <-\nbudget = 20\ninitial = 8\n"),
            vec!["`factor`", "needs [[factor]] entries"],
        ),
        (
            "withdesign",
            format!(
                "seed = 3\n{SHORT}[design]\nmethod = \"sobol\"\nn = 8\n[optimize] # <-\nbudget = 20\n{FACTORS}"
            ),
            vec!["`optimize`", "either [design]", "or [optimize]"],
        ),
    ];
    for (name, body, needles) in &cases {
        let file = sweep(dir.path(), name, body);
        let line = body.lines().position(|l| l.contains("# <-")).unwrap() + 2;
        let place = format!("{name}.toml:{line}:");
        let out = mountsweep(&["optimize", &file], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(out.stdout.is_empty(), "{name}: {}", text(&out.stdout));
        for n in std::iter::once(&place.as_str()).chain(needles) {
            assert!(err.contains(n), "{name}: expected {n:?} in: {err}");
        }
    }
    // `run` on a search says to use `optimize`.
    let file = sweep(dir.path(), "runit", &opt("budget = 20\ninitial = 8"));
    let out = mountsweep(&["run", &file], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("mountsweep optimize runit.toml"), "{err}");
    // Nothing was run: no results folder.
    assert!(!dir.path().join("results").exists());
}

#[test]
fn a_limit_on_any_column_in_rank_limits_holds_in_the_search() {
    let dir = tempfile::tempdir().unwrap();
    // Without it the least heat has about 1.0e5 N of vertical force (the least damping); at
    // least 2e5 N pushes the search to more damping.
    let file = search(
        dir.path(),
        "force",
        SHORT,
        "budget = 24\ninitial = 8\nvalidate = 0\n",
        "[rank.limits]\nforce_rms_z_n = { min = 2.0e5 }\n",
    );
    let j = json_of(&["optimize", &file, "--json", "--quiet"], dir.path());
    let force = f(&j["best"]["metrics"]["force_rms_z_n"]);
    assert!(force >= 2.0e5, "best: {force} N");
    let ds = designs(&read(&dir.path().join("results/force.parquet")));
    assert!(
        ds.iter().any(|d| d.means["force_rms_z_n"] < 2.0e5),
        "some evaluated design breaks the limit, so the limit decided something"
    );
    // rank judges the table alike: its first design is the search's best.
    let r = json_of(
        &["rank", "results/force.parquet", "--sweep", &file, "--json"],
        dir.path(),
    );
    assert_eq!(r["designs"][0]["feasible"], true);
    assert_eq!(r["designs"][0]["params"], j["best"]["params"]);
}

/// A `[rank.limits]` bound on a modal column (`f_roll_hz`, `decoupling_min_pct`, …) is the
/// same for every replicate, so the search screens it by the modal analysis before running a
/// job, as it screens the band; one the ranges cannot meet is refused before anything runs.
#[test]
fn a_limit_on_a_modal_column_is_screened_before_any_job() {
    let dir = tempfile::tempdir().unwrap();
    // f_roll ∝ √c₁: 15.8 Hz at 1.2e6 N/m, so c₁ above about 1.39e6 N/m breaks 17 Hz.
    let file = search(
        dir.path(),
        "roll",
        SHORT,
        "budget = 16\ninitial = 8\nvalidate = 0\n",
        "[rank.limits]\nf_roll_hz = { max = 17.0 }\n",
    );
    let (_, err) = run_ok(&["optimize", &file, "--quiet"], dir.path());
    let table = read(&dir.path().join("results/roll.parquet"));
    let roll = floats(&table, "f_roll_hz");
    assert!(!roll.is_empty(), "{err}");
    assert!(
        roll.iter().all(|&f| f <= 17.0),
        "a screened design ran: {roll:?}"
    );
    // The ranges reach past the bound, so the screen decided something.
    assert!(floats(&table, "mounts.c1").iter().all(|&c| c < 1.4e6));

    // Scaling every rate alike leaves the mode shapes, so no c₁ or k₁ decouples the paper's
    // lateral–roll pair to 99 %.
    let file = search(
        dir.path(),
        "coupled",
        SHORT,
        "budget = 16\ninitial = 8\n",
        "[rank.limits]\ndecoupling_min_pct = { min = 99.0 }\n",
    );
    let out = mountsweep(
        &["optimize", &file, "--out", "coupled/c.parquet"],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for needle in [
        "coupled.toml:",
        "`rank.limits`",
        "`decoupling_min_pct`",
        "decoupling_min_pct = 96.7",
    ] {
        assert!(err.contains(needle), "expected {needle:?} in: {err}");
    }
    assert!(!dir.path().join("coupled").exists(), "nothing was written");
}
