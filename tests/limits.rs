//! What the binary refuses before work starts, through the binary: plan sizes beyond what a
//! run can hold (axes, replicates, sampled designs, a search's budget and validation), names
//! too long for the files made from them, columns the model never fills, log ranges beyond
//! the doubles; and what it no longer loses or miscounts late: `--fresh` keeps the old table
//! until the new one is written, a raised budget re-validates, values given by `--set` are
//! blamed on the `--set`, and 300-digit numbers are told in a line.

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

mod common;
use common::{mountsweep, read, text};

/// Short jobs without spectra.
const SHORT: &str = "[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n";

/// One factor of a sampled or searched design.
const FACTOR: &str = "[[factor]]\nkey = \"mounts.k1\"\nrange = [600.0, 700.0]\n";

/// The most jobs a plan may hold, as docs/guide/sweeps.md states it.
const MAX_JOBS: u64 = 1 << 22;

/// Writes `dir/NAME.toml` with `body` and returns its file name.
fn sweep(dir: &Path, name: &str, body: &str) -> String {
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), format!("name = \"{name}\"\n{body}")).unwrap();
    file
}

/// Asserts exit status 2 and that stderr has every one of `needles`.
fn refused(out: &Output, needles: &[&str]) {
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

#[test]
fn every_count_a_plan_multiplies_is_refused_beyond_the_limit_naming_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let axis =
        |key: &str, n: u64| format!("[[axis]]\nkey = \"{key}\"\nlinspace = [600.0, 700.0, {n}]\n");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "reps",
            format!("replicates = 4294967295\n{SHORT}{}", axis("mounts.k1", 2)),
            "reps.toml:2: `replicates`",
        ),
        (
            "single",
            format!("replicates = 4294967295\n{SHORT}"),
            "single.toml:2: `replicates`: 1 design × 4294967295 replicates",
        ),
        (
            "axes",
            format!(
                "{SHORT}{}{}",
                axis("mounts.k1", 100000),
                axis("mounts.k2", 100000)
            ),
            "`axis`",
        ),
        (
            "random",
            format!("{SHORT}[design]\nmethod = \"random\"\nn = 1099511627776\n{FACTOR}"),
            "random.toml:7: `design.n`",
        ),
        (
            "morris",
            format!("{SHORT}[design]\nmethod = \"morris\"\ntrajectories = 1099511627776\n{FACTOR}"),
            "morris.toml:7: `design.trajectories`",
        ),
        (
            "validate",
            format!("{SHORT}[optimize]\nvalidate = 4294967295\n{FACTOR}"),
            "validate.toml:6: `optimize.validate`",
        ),
        (
            "budget",
            format!("replicates = 100000\n{SHORT}[optimize]\nbudget = 1000\n{FACTOR}"),
            "budget.toml:7: `optimize.budget`",
        ),
    ];
    for (name, body, needle) in &cases {
        let file = sweep(d, name, body);
        let started = Instant::now();
        let command = if body.contains("[optimize]") {
            "optimize"
        } else {
            "run"
        };
        let limit = if *name == "morris" {
            "at most 2097152 trajectories"
        } else {
            "4194304"
        };
        refused(&mountsweep(&[command, &file], d), &[needle, limit]);
        refused(&mountsweep(&["plan", &file], d), &[needle]);
        assert!(started.elapsed() < Duration::from_secs(20), "{name}");
    }
    // A design matrix beyond the limit is refused, not written without end.
    let random = format!("{}.toml", cases[3].0);
    refused(
        &mountsweep(&["plan", "--matrix", "m.csv", &random], d),
        &["`design.n`"],
    );
    assert!(!d.join("m.csv").exists());
    assert!(!d.join("results").exists(), "nothing was written");
}

#[test]
fn the_limit_is_exact_a_grid_of_max_jobs_plans_and_one_more_row_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let side = 2048u64;
    assert_eq!(side * side, MAX_JOBS);
    let grid = |n: u64| {
        format!(
            "{SHORT}[[axis]]\nkey = \"mounts.k1\"\nlinspace = [600.0, 700.0, {side}]\n\
             [[axis]]\nkey = \"mounts.k2\"\nlinspace = [600.0, 700.0, {n}]\n"
        )
    };
    let at = sweep(d, "at", &grid(side));
    let out = mountsweep(&["plan", "--job", &(MAX_JOBS - 1).to_string(), &at], d);
    ok(&out);
    assert!(text(&out.stdout).starts_with("mountsweep simulate"));
    let beyond = sweep(d, "beyond", &grid(side + 1));
    refused(
        &mountsweep(&["plan", "--job", "0", &beyond], d),
        &["`axis`", "2048 × 2049 designs"],
    );
}

#[test]
fn validate_beyond_u32_is_refused_not_replaced_by_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = sweep(
        d,
        "v",
        &format!("{SHORT}[optimize]\nvalidate = 4294967296\n{FACTOR}"),
    );
    refused(
        &mountsweep(&["plan", &file], d),
        &[
            "v.toml:6: `optimize.validate`",
            "at most 4294967295",
            "4294967296",
        ],
    );
}

#[test]
fn a_name_too_long_for_the_files_made_from_it_is_refused_before_any_job() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid = format!("{SHORT}[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n");
    // 222 bytes: `.NAME.validate.parquet.tmp-PID` of a ten-digit PID is 255.
    let longest = "n".repeat(222);
    std::fs::write(d.join("ok.toml"), format!("name = \"{longest}\"\n{grid}")).unwrap();
    ok(&mountsweep(&["run", "ok.toml", "--quiet"], d));
    assert_eq!(
        read(&d.join(format!("results/{longest}.parquet"))).height(),
        2
    );

    let long = "n".repeat(223);
    std::fs::write(d.join("long.toml"), format!("name = \"{long}\"\n{grid}")).unwrap();
    for command in ["run", "plan"] {
        refused(
            &mountsweep(&[command, "long.toml"], d),
            &["long.toml:1: `name`", "223 bytes", "at most 222"],
        );
    }
    assert!(!d.join(format!("results/{long}.parquet.parts")).exists());

    // An --out of a name too long for its temporary name is refused before the jobs too.
    let out = format!("{}.parquet", "o".repeat(232));
    refused(
        &mountsweep(&["run", "ok.toml", "--out", &out], d),
        &["240 bytes", "at most 239", "--out"],
    );
    assert!(!d.join(format!("{out}.parts")).exists());
}

#[test]
fn a_parts_path_that_is_a_file_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = sweep(
        d,
        "p",
        &format!("{SHORT}[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0]\n"),
    );
    std::fs::create_dir(d.join("results")).unwrap();
    std::fs::write(d.join("results/p.parquet.parts"), "mine\n").unwrap();
    refused(
        &mountsweep(&["run", &file], d),
        &["results/p.parquet.parts", "is not a folder", "--out"],
    );
    assert_eq!(
        std::fs::read(d.join("results/p.parquet.parts")).unwrap(),
        b"mine\n"
    );
    assert!(!d.join("results/p.parquet").exists());
}

#[test]
fn columns_the_model_never_fills_are_refused_before_the_first_job() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid = "[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";
    let cases = [
        (
            "by",
            format!("{SHORT}[rank]\nby = \"coh_rms_x0\"\n{grid}"),
            vec![
                "by.toml:6: `rank.by`",
                "`coh_rms_x0`",
                "spectral.enabled = false",
            ],
        ),
        (
            "temp",
            format!("{SHORT}[rank]\nmax_temp_rise_k = 30.0\n{grid}"),
            vec![
                "`rank.max_temp_rise_k`",
                "`temp_rise_max_k`",
                "no [thermal]",
            ],
        ),
        (
            "lim",
            format!("{SHORT}[rank.limits]\nf_z_hot_hz = 12.0\n{grid}"),
            vec!["`rank.limits.f_z_hot_hz`", "no [thermal.coupling]"],
        ),
        (
            "road",
            format!("{SHORT}[rank.limits]\nheat_suspension_j = 12.0\n{grid}"),
            vec!["`rank.limits.heat_suspension_j`", "kind `vehicle`"],
        ),
    ];
    for (name, body, needles) in &cases {
        let file = sweep(d, name, body);
        refused(&mountsweep(&["run", &file], d), needles);
    }
    // A search: refused before its first job, nothing written.
    let search = sweep(
        d,
        "search",
        &format!("{SHORT}[optimize]\nminimize = \"coh_rms_x0\"\nbudget = 8\ninitial = 4\n{FACTOR}"),
    );
    refused(
        &mountsweep(&["optimize", &search], d),
        &["search.toml:6: `optimize.minimize`", "`coh_rms_x0`"],
    );
    assert!(!d.join("results").exists(), "nothing was written");
    // With spectra on, the same ranking is a plan.
    let on = sweep(
        d,
        "on",
        &format!("[set]\n\"solver.steps\" = 8192\n[rank]\nby = \"coh_rms_x0\"\n{grid}"),
    );
    ok(&mountsweep(&["plan", "--job", "0", &on], d));
}

#[test]
fn a_log_range_whose_ratio_overflows_is_refused_naming_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let factor = |range: &str| {
        format!(
            "{SHORT}[design]\nmethod = \"sobol\"\nn = 4\n[[factor]]\nkey = \"mounts.k1\"\n\
             scale = \"log\"\nrange = {range}\n"
        )
    };
    let wide = sweep(d, "wide", &factor("[1e-300, 1e300]"));
    refused(
        &mountsweep(&["plan", "--job", "0", &wide], d),
        &[
            "wide.toml:11: `factor.range`",
            "log scale",
            "narrow the range",
        ],
    );
    let fine = sweep(d, "fine", &factor("[100.0, 1e5]"));
    ok(&mountsweep(&["plan", "--job", "0", &fine], d));
}

/// The bytes of every file under `dir`, by path, sorted.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for e in walk(dir) {
        out.push((e.display().to_string(), std::fs::read(&e).unwrap()));
    }
    out.sort();
    out
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn fresh_keeps_the_old_table_until_the_new_one_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid = "[[axis]]\nkey = \"mounts.k1\"\nlinspace = [620.0, 9000.0, 40]\n";
    let first = sweep(d, "a", &format!("{SHORT}{grid}"));
    ok(&mountsweep(
        &["run", &first, "--out", "t.parquet", "--quiet"],
        d,
    ));
    let old = std::fs::read(d.join("t.parquet")).unwrap();
    // Another model whose every job diverges, stopped at its first failure: the old table is
    // still there, whole, beside the new run's parts.
    let diverging = sweep(
        d,
        "b",
        &format!("{SHORT}\"solver.divergence_limit\" = 1e-12\n{grid}"),
    );
    let out = mountsweep(
        &[
            "run",
            &diverging,
            "--out",
            "t.parquet",
            "--fresh",
            "--max-fails",
            "1",
            "--threads",
            "1",
        ],
        d,
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert_eq!(std::fs::read(d.join("t.parquet")).unwrap(), old);
    // Run to the end, the new table replaces the old and the parts are gone.
    ok(&mountsweep(
        &[
            "run",
            &diverging,
            "--out",
            "t.parquet",
            "--fresh",
            "--quiet",
        ],
        d,
    ));
    let table = read(&d.join("t.parquet"));
    assert_eq!(table.height(), 40);
    let status = table.column("status").unwrap().str().unwrap().clone();
    assert!(status.iter().all(|s| s == Some("diverged")));
    assert!(!d.join("t.parquet.parts").exists());
    let left: Vec<String> = files(d).into_iter().map(|(p, _)| p).collect();
    assert!(
        !left.iter().any(|p| p.contains(".tmp-")),
        "no temporary left: {left:?}"
    );
}

/// The (mounts.c1, mounts.k1) of every row of a table, sorted and deduplicated.
fn designs(path: &Path) -> Vec<(u64, u64)> {
    let t = read(path);
    let col = |k: &str| t.column(k).unwrap().f64().unwrap().clone();
    let (c, k) = (col("mounts.c1"), col("mounts.k1"));
    let mut out: Vec<(u64, u64)> = c
        .iter()
        .zip(k.iter())
        .map(|(c, k)| (c.unwrap().to_bits(), k.unwrap().to_bits()))
        .collect();
    out.sort();
    out.dedup();
    out
}

#[test]
fn a_raised_budget_on_a_finished_search_re_validates_without_fresh() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let body = |budget: u64| {
        format!(
            "seed = 3\n{SHORT}[optimize]\nbudget = {budget}\ninitial = 4\nvalidate = 2\n\
             [[factor]]\nkey = \"mounts.c1\"\nrange = [1.0e6, 2.0e6]\n\
             [[factor]]\nkey = \"mounts.k1\"\nrange = [300.0, 3000.0]\nscale = \"log\"\n"
        )
    };
    let file = sweep(d, "ob", &body(6));
    ok(&mountsweep(&["optimize", &file, "--quiet"], d));
    let validation = d.join("results/ob.validate.parquet");
    let before = designs(&validation);
    sweep(d, "ob", &body(40));
    let out = mountsweep(&["optimize", &file, "--json"], d);
    ok(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut wanted: Vec<(u64, u64)> = json["validated"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            let p = &v["params"];
            (
                p["mounts.c1"].as_f64().unwrap().to_bits(),
                p["mounts.k1"].as_f64().unwrap().to_bits(),
            )
        })
        .collect();
    wanted.sort();
    wanted.dedup();
    let after = designs(&validation);
    assert_ne!(before, after, "the finalists moved with the budget");
    assert_eq!(
        after, wanted,
        "the validation table holds the new finalists only"
    );
    assert_eq!(
        read(&validation).height(),
        2 * json["validated"].as_array().unwrap().len()
    );
}

#[test]
fn optimize_exits_2_when_its_table_is_being_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = sweep(
        d,
        "held",
        &format!("{SHORT}[optimize]\nbudget = 8\ninitial = 4\nvalidate = 0\n{FACTOR}"),
    );
    std::fs::create_dir(d.join("results")).unwrap();
    let lock = std::fs::File::create(d.join("results/.held.parquet.lock")).unwrap();
    fs4::FileExt::try_lock(&lock).unwrap();
    refused(
        &mountsweep(&["optimize", &file, "--quiet"], d),
        &["results/held.parquet", "being written by"],
    );
    drop(lock);
    ok(&mountsweep(&["optimize", &file, "--quiet"], d));
}

#[test]
fn a_value_is_blamed_on_the_set_that_gave_it_not_on_the_preset() {
    let dir = tempfile::tempdir().unwrap();
    let out = mountsweep(&["simulate", "--set", "solver.steps=1000"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("error: --set solver.steps=1000: `spectral.nperseg`"),
        "{err}"
    );
    assert!(!err.contains("preset `paper-classic`"), "{err}");
    // The preset's own value, nothing overriding it, is still the preset's.
    let out = mountsweep(&["simulate", "--set", "mounts.k1=-1"], dir.path());
    refused(&out, &["--set mounts.k1=-1"]);
}

#[test]
fn numbers_of_300_digits_are_told_in_a_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let digits = "9".repeat(300);
    for (arg, needles) in [
        (
            format!("solver.steps={digits}"),
            ["expected a whole number ≥ 1", "\"999999999999"],
        ),
        (
            format!("mounts.k1={digits}"),
            ["expected a number", "\"999999999999"],
        ),
    ] {
        let out = mountsweep(&["simulate", "--set", &arg], d);
        refused(&out, &needles);
        refused(&out, &["(300 characters)"]);
        let err = text(&out.stderr);
        assert!(err.len() < 300, "a line, not the digits twice: {err}");
    }
    // In a sweep file, a float of 300 digits for a whole-number key.
    let file = sweep(
        d,
        "digits",
        &format!("[set]\n\"solver.steps\" = {digits}.0\n"),
    );
    let out = mountsweep(&["plan", &file], d);
    refused(&out, &["digits.toml:3: `solver.steps`", "got 1e300"]);
    assert!(text(&out.stderr).len() < 300, "{}", text(&out.stderr));
}

#[test]
fn fewer_than_two_bootstrap_resamples_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["0", "1"] {
        let out = mountsweep(
            &["sensitivity", "none.parquet", "--resamples", n],
            dir.path(),
        );
        refused(&out, &["--resamples", "2..=1000000"]);
    }
}
