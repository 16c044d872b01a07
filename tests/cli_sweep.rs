//! `mountsweep plan` and `run` end to end: bad sweep files, determinism across thread counts,
//! resume after SIGKILL, failed jobs as rows, and the table read back column by column.

use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{mountsweep, read, split, text, without_time};

const SHORT: &str = "[set]\n\"solver.steps\" = 3000\n\"spectral.nperseg\" = 1024\n";

fn small_sweep(dir: &Path, name: &str, body: &str) -> String {
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), format!("name = \"{name}\"\n{body}")).unwrap();
    file
}

#[test]
fn bad_sweep_files_exit_2_naming_file_line_and_key_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let axis = |body: &str| format!("{SHORT}\n[[axis]]\n{body}\n");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "syntax",
            "seed = = 3\n".into(),
            vec!["syntax.toml:2", "TOML syntax error"],
        ),
        (
            "topkey",
            "replicate = 3\n".into(),
            vec!["topkey.toml:2", "`replicate`", "`replicates`"],
        ),
        (
            "axiskey",
            axis("key = \"mounts.k1\"\nvalue = [1.0]"),
            vec!["axiskey.toml:", "`axis.value`", "`values`"],
        ),
        (
            "modelkey",
            axis("key = \"mounts.kk1\"\nvalues = [1.0]"),
            vec!["modelkey.toml:7", "`mounts.kk1`", "`mounts.k1`"],
        ),
        (
            "setkey",
            "[set]\n\"solver.step\" = 10\n".into(),
            vec!["setkey.toml:3", "`solver.step`", "`solver.steps`"],
        ),
        (
            "type",
            "replicates = \"four\"\n".into(),
            vec!["type.toml:2", "`replicates`", "whole number"],
        ),
        (
            "empty",
            axis("key = \"mounts.k1\"\nvalues = []"),
            vec!["empty.toml:8", "`mounts.k1`", "empty list"],
        ),
        (
            "count",
            axis("key = \"mounts.k1\"\nlinspace = [1.0, 2.0, 0]"),
            vec!["count.toml:8", "count must be a whole number ≥ 1"],
        ),
        (
            "items",
            axis("key = \"mounts.k1\"\nlinspace = [1.0, 2.0]"),
            vec!["items.toml:8", "got 2 items"],
        ),
        (
            "logneg",
            axis("key = \"mounts.k1\"\nlogspace = [0.0, 100.0, 3]"),
            vec!["logneg.toml:8", "logspace bounds must be > 0"],
        ),
        (
            "nan",
            axis("key = \"mounts.k1\"\nvalues = [1.0, nan]"),
            vec!["nan.toml:8", "item 2", "finite"],
        ),
        (
            "zip",
            axis("zip = { \"mounts.k1\" = [1.0, 2.0], \"mounts.k2\" = [1.0] }"),
            vec!["zip.toml:7", "same length"],
        ),
        (
            "twice",
            format!(
                "{SHORT}\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [1.0]\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [2.0]\n"
            ),
            vec!["twice.toml:9", "`mounts.k1`", "axis 1 and axis 2"],
        ),
        (
            "preset",
            "base = \"paper-rubber\"\n".into(),
            vec!["preset.toml:2", "`base`", "paper-classic"],
        ),
        (
            "basefile",
            "base = \"missing.toml\"\n".into(),
            vec!["basefile.toml:2", "missing.toml", "does not exist"],
        ),
        (
            "reps",
            "replicates = 0\n".into(),
            vec!["reps.toml:2", "`replicates`", "≥ 1"],
        ),
        (
            "scope",
            "seed_scope = \"shared\"\n".into(),
            vec!["scope.toml:2", "`seed_scope`", "independent"],
        ),
        (
            "negstiff",
            axis("key = \"mounts.c1\"\nvalues = [1.0e6, -5.0]"),
            vec!["negstiff.toml:", "`mounts.c1`", "got -5"],
        ),
        (
            "mass",
            format!("{SHORT}\"body.mass\" = -1.0\n"),
            vec!["mass.toml:5", "`body.mass`", "got -1"],
        ),
        (
            "dt",
            format!("{SHORT}\"solver.dt\" = 0.0\n"),
            vec!["dt.toml:5", "`solver.dt`", "got 0"],
        ),
        (
            "both",
            axis("key = \"mounts.k1\"\nvalues = [1.0]\nlinspace = [1.0, 2.0, 3]"),
            vec![
                "both.toml:",
                "`mounts.k1`",
                "`axis.values` and `axis.linspace`",
            ],
        ),
        (
            "huge",
            axis("key = \"mounts.k1\"\nlinspace = [1.0, 2.0, 9223372036854775807]"),
            vec!["huge.toml:8", "`mounts.k1`", "at most 100000"],
        ),
        (
            "large",
            axis("key = \"mounts.k1\"\nlogspace = [1.0, 2.0, 4000000000000]"),
            vec!["large.toml:8", "`mounts.k1`", "at most 100000"],
        ),
        (
            "dtaxis",
            axis("key = \"solver.dt\"\nvalues = [1e-4, -1e-4]"),
            vec!["dtaxis.toml:", "`solver.dt`", "got -0.0001"],
        ),
        // A powertrain too heavy for the truck's sprung mass is the axis's doing.
        (
            "truck",
            format!(
                "{SHORT}\"excitation.frame.kind\" = \"vehicle\"\n[[axis]]\nkey = \"body.mass\"\n\
                 values = [1680.0, 12000.0]\n"
            ),
            vec!["truck.toml:6", "`body.mass`", "sprung body"],
        ),
    ];
    for (name, body, needles) in &cases {
        let file = small_sweep(dir.path(), name, body);
        for command in ["plan", "run"] {
            let out = mountsweep(&[command, &file], dir.path());
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{name} ({command}): {err}");
            assert!(!err.contains("panicked"), "{err}");
            for n in needles {
                assert!(
                    err.contains(n),
                    "{name} ({command}): expected {n:?} in: {err}"
                );
            }
        }
    }
    let missing = mountsweep(&["run", "nowhere.toml"], dir.path());
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing.stderr).contains("cannot read sweep file nowhere.toml"));
    // Nothing was written: no results folder, no table, no parts.
    assert!(!dir.path().join("results").exists());
}

#[test]
fn plan_counts_designs_and_jobs_and_names_the_command_of_a_job() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(
        dir.path(),
        "p",
        &format!(
            "replicates = 3\n{SHORT}\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0, 900.0]\n[[axis]]\nkey = \"mounts.c1\"\nlinspace = [1.0e6, 2.0e6, 4]\n"
        ),
    );
    let out = mountsweep(&["plan", &file, "--json"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["designs"], 8);
    assert_eq!(j["jobs"], 24);
    assert!(j["estimated_cpu_s"].as_f64().unwrap() > 0.0);
    let human = text(&mountsweep(&["plan", &file], dir.path()).stdout);
    assert!(
        human.contains("8 designs × 3 replicates = 24 jobs"),
        "{human}"
    );
    let bad = mountsweep(&["plan", &file, "--job", "24"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
}

/// `simulate --json` of job `i` of the sweep `file`, run with the command `plan --job` prints.
fn simulate_job(file: &str, i: usize, dir: &Path) -> serde_json::Value {
    let cmd = text(&mountsweep(&["plan", file, "--job", &i.to_string()], dir).stdout);
    let args = split(cmd.trim());
    assert_eq!(args[..2], ["mountsweep", "simulate"]);
    let mut sim_args: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    sim_args.push("--json");
    let sim = mountsweep(&sim_args, dir);
    assert_eq!(sim.status.code(), Some(0), "{}", text(&sim.stderr));
    serde_json::from_slice(&sim.stdout).unwrap()
}

#[test]
fn runs_are_identical_across_thread_counts_and_rows_match_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(
        dir.path(),
        "det",
        &format!(
            "seed = 3\nreplicates = 2\n{SHORT}\n[[axis]]\nkey = \"mounts.k1\"\nlogspace = [620.0, 62000.0, 3]\n[[axis]]\nkey = \"excitation.frame.amplitude\"\nvalues = [0.005, 0.01]\n"
        ),
    );
    let one = mountsweep(
        &["run", &file, "--threads", "1", "--out", "one.parquet"],
        dir.path(),
    );
    assert_eq!(one.status.code(), Some(0), "{}", text(&one.stderr));
    let two = mountsweep(
        &["run", &file, "--threads", "2", "--out", "two.parquet"],
        dir.path(),
    );
    assert_eq!(two.status.code(), Some(0), "{}", text(&two.stderr));
    let (a, b) = (
        read(&dir.path().join("one.parquet")),
        read(&dir.path().join("two.parquet")),
    );
    assert_eq!(a.height(), 12);
    assert!(without_time(&a).equals_missing(&without_time(&b)));
    // No part files are left once the table is written.
    assert!(!dir.path().join("one.parquet.parts").exists());

    // Column by column against simulate run with the command `plan --job` prints.
    let i = 7;
    let j = simulate_job(&file, i, dir.path());
    let get = |col: &str| a.column(col).unwrap().f64().unwrap().get(i).unwrap();
    assert_eq!(
        a.column("plan_index").unwrap().u64().unwrap().get(i),
        Some(i as u64)
    );
    assert_eq!(
        a.column("seed").unwrap().u64().unwrap().get(i),
        j["seed"].as_u64()
    );
    assert_eq!(
        a.column("status").unwrap().str().unwrap().get(i),
        Some("ok")
    );
    let pairs = [
        ("work_total_j", &j["work_total_j"]),
        ("heat_j", &j["heat_j"]),
        ("heat_mount3_j", &j["heat_by_mount_j"][2]),
        ("heat_y_j", &j["heat_by_axis_j"]["y"]),
        ("flux_min_w", &j["flux_min_w"]),
        ("flux_max_w", &j["flux_max_w"]),
        ("flux_mean_w", &j["flux_mean_w"]),
        ("flux_rms_w", &j["flux_rms_w"]),
        ("coh_rms_x0", &j["coherence"]["partial"]["x0"]["rms"]),
        (
            "coh_rms_torque",
            &j["coherence"]["partial"]["torque"]["rms"],
        ),
        ("coh_rms_multiple", &j["coherence"]["multiple"]["rms"]),
        ("f1_hz", &j["natural_frequencies_hz"][0]),
        ("f6_hz", &j["natural_frequencies_hz"][5]),
        ("deform_peak_z_m", &j["deformation_peak_m"]["z"]),
        ("deform_rms_x_m", &j["deformation_rms_m"]["x"]),
        ("deform_rms_z_m", &j["deformation_rms_m"]["z"]),
        ("force_rms_x_n", &j["transmitted_force_rms_n"]["x"]),
    ];
    for (col, want) in pairs {
        assert_eq!(get(col), want.as_f64().unwrap(), "{col}");
    }
    assert!((get("mounts.k1") - 6200.0).abs() < 1e-9);
    assert_eq!(get("excitation.frame.amplitude"), 0.01);
}

/// Under common random numbers a batch holds one replicate of several designs, whose inputs
/// are the same numbers: the analysis transforms and sums them once for the batch. Every
/// row's coherences are still those of the job run alone.
#[test]
fn rows_of_designs_sharing_their_inputs_match_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(
        dir.path(),
        "shared",
        "seed = 5\nreplicates = 2\n[set]\n\"solver.steps\" = 6000\n\"spectral.nperseg\" = 1024\n\
         [[axis]]\nkey = \"mounts.k1\"\nlinspace = [620.0, 6200.0, 4]\n",
    );
    let run = mountsweep(&["run", &file, "--out", "t.parquet"], dir.path());
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let table = read(&dir.path().join("t.parquet"));
    assert_eq!(table.height(), 8);
    let columns = [
        ("coh_rms_x0", "x0"),
        ("coh_rms_z0", "z0"),
        ("coh_rms_f_in", "f_in"),
        ("coh_rms_torque", "torque"),
    ];
    for i in 0..8 {
        let j = simulate_job(&file, i, dir.path());
        let row = |col: &str| table.column(col).unwrap().f64().unwrap().get(i).unwrap();
        for (col, input) in columns {
            let want = j["coherence"]["partial"][input]["rms"].as_f64().unwrap();
            assert_eq!(row(col), want, "row {i}, {col}");
        }
        let multiple = j["coherence"]["multiple"]["rms"].as_f64().unwrap();
        assert_eq!(row("coh_rms_multiple"), multiple, "row {i}");
        assert_eq!(row("heat_j"), j["heat_j"].as_f64().unwrap(), "row {i}");
    }
}

#[test]
fn a_sigkilled_run_resumes_to_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(
        dir.path(),
        "resume",
        "seed = 1\nreplicates = 4\n[set]\n\"solver.steps\" = 300000\n\"spectral.enabled\" = false\n\
         [[axis]]\nkey = \"mounts.k1\"\nlinspace = [600.0, 6000.0, 20]\n",
    );
    let reference = mountsweep(&["run", &file, "--out", "ref.parquet"], dir.path());
    assert_eq!(reference.status.code(), Some(0));

    let parts = dir.path().join("results/resume.parquet.parts");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["run", &file, "--threads", "2"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill once some parts are on disk, well before the 80 jobs are done.
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(60) {
        let n = std::fs::read_dir(&parts).map_or(0, |d| d.count());
        if n >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !dir.path().join("results/resume.parquet").exists(),
        "the kill came after the run finished; make the sweep longer"
    );

    let rerun = mountsweep(&["run", &file], dir.path());
    let err = text(&rerun.stderr);
    assert_eq!(rerun.status.code(), Some(0), "{err}");
    assert!(err.contains("skipped"), "{err}");
    assert!(
        !err.contains("skipped 0 "),
        "the rerun resumed nothing: {err}"
    );
    let resumed = read(&dir.path().join("results/resume.parquet"));
    let reference = read(&dir.path().join("ref.parquet"));
    assert_eq!(resumed.height(), 80);
    let keys: HashSet<&str> = resumed
        .column("job_key")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .flatten()
        .collect();
    assert_eq!(keys.len(), 80, "no duplicate rows");
    assert!(without_time(&resumed).equals_missing(&without_time(&reference)));
    assert!(!parts.exists());

    // Running again does nothing and changes nothing.
    let again = mountsweep(&["run", &file], dir.path());
    assert!(text(&again.stderr).contains("ran 0, skipped 80"));
}

#[test]
fn failed_jobs_are_rows_and_max_fails_stops_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    // dt = 1 s diverges; nperseg 4096 with 2000 steps is an invalid model only in combination.
    let file = small_sweep(
        dir.path(),
        "fails",
        "[set]\n\"solver.steps\" = 8192\n\"spectral.nperseg\" = 1024\n\
         [[axis]]\nkey = \"solver.dt\"\nvalues = [1e-4, 1.0]\n\
         [[axis]]\nkey = \"solver.steps\"\nvalues = [8192, 2000]\n\
         [[axis]]\nkey = \"spectral.nperseg\"\nvalues = [1024, 4096]\n",
    );
    let out = mountsweep(&["run", &file, "--threads", "1"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let df = read(&dir.path().join("results/fails.parquet"));
    assert_eq!(df.height(), 8);
    let status: Vec<&str> = df
        .column("status")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .flatten()
        .collect();
    let error: Vec<Option<&str>> = df.column("error").unwrap().str().unwrap().iter().collect();
    let heat: Vec<Option<f64>> = df.column("heat_j").unwrap().f64().unwrap().iter().collect();
    // The last axis moves fastest: design index = 4·dt + 2·steps + nperseg positions.
    assert_eq!(status[0], "ok");
    assert_eq!(status[3], "error", "2000 steps with nperseg 4096");
    assert!(error[3].unwrap().contains("spectral.nperseg"));
    assert_eq!(status[4], "diverged");
    assert_eq!(error[4], None);
    assert_eq!(heat[4], None, "no numbers from a diverged job");
    assert!(heat[0].unwrap() > 0.0);

    let stop = mountsweep(
        &[
            "run",
            &file,
            "--fresh",
            "--threads",
            "1",
            "--max-fails",
            "1",
        ],
        dir.path(),
    );
    assert_eq!(stop.status.code(), Some(1));
    assert!(text(&stop.stderr).contains("--max-fails"));
}

#[test]
fn results_of_another_model_are_never_mixed_in() {
    let dir = tempfile::tempdir().unwrap();
    let body = |k1: f64| {
        format!(
            "[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\"mounts.k2\" = {k1}\n"
        )
    };
    let file = small_sweep(dir.path(), "mix", &body(1.0));
    assert_eq!(
        mountsweep(&["run", &file], dir.path()).status.code(),
        Some(0)
    );
    std::fs::write(
        dir.path().join(&file),
        format!("name = \"mix\"\n{}", body(2.0)),
    )
    .unwrap();
    let out = mountsweep(&["run", &file], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("another model"));
    assert!(text(&out.stderr).contains("--fresh"));
    assert_eq!(
        mountsweep(&["run", &file, "--fresh"], dir.path())
            .status
            .code(),
        Some(0)
    );
}

/// A tiny sweep: `values` of `mounts.k1`, one replicate, jobs of a few milliseconds.
fn tiny(dir: &Path, name: &str, k1: &str, extra: &str) -> String {
    small_sweep(
        dir,
        name,
        &format!(
            "[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
             [[axis]]\nkey = \"mounts.k1\"\nvalues = [{k1}]\n{extra}"
        ),
    )
}

#[test]
fn rows_of_another_plan_or_shard_are_refused_never_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "keep", "600.0, 900.0", "");
    assert_eq!(mountsweep(&["run", &file], d).status.code(), Some(0));
    let table = d.join("results/keep.parquet");
    let before = std::fs::read(&table).unwrap();
    let refused = |out: &std::process::Output, needles: &[&str]| {
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        for n in needles {
            assert!(err.contains(n), "expected {n:?} in: {err}");
        }
        // The table is as it was: no row lost.
        assert_eq!(std::fs::read(&table).unwrap(), before);
    };
    // A shrunk axis: the row of 900 is not in the plan any more.
    tiny(d, "keep", "600.0", "");
    refused(
        &mountsweep(&["run", &file], d),
        &[
            "keep.parquet holds 1 rows",
            "another plan",
            "--fresh",
            "--out",
        ],
    );
    // An axis added: no row has its column.
    tiny(
        d,
        "keep",
        "600.0, 900.0",
        "[[axis]]\nkey = \"mounts.c1\"\nvalues = [1.0e6]\n",
    );
    refused(
        &mountsweep(&["run", &file], d),
        &["holds 2 rows", "another plan"],
    );
    // One shard onto the complete table: the other shard's row would go.
    tiny(d, "keep", "600.0, 900.0", "");
    refused(
        &mountsweep(
            &[
                "run",
                &file,
                "--shard",
                "0/2",
                "--out",
                "results/keep.parquet",
            ],
            d,
        ),
        &["holds 1 rows", "other shards"],
    );
    // A grown axis keeps every row and runs only the new one.
    tiny(d, "keep", "600.0, 900.0, 1200.0", "");
    let grown = mountsweep(&["run", &file], d);
    let err = text(&grown.stderr);
    assert_eq!(grown.status.code(), Some(0), "{err}");
    assert!(err.contains("ran 1, skipped 2"), "{err}");
    // --fresh is the way to replace them.
    tiny(d, "keep", "600.0", "");
    let fresh = mountsweep(&["run", &file, "--fresh"], d);
    assert_eq!(fresh.status.code(), Some(0), "{}", text(&fresh.stderr));
    assert_eq!(read(&table).height(), 1);
}

/// A Parquet file with no key-value metadata, as another program writes one.
fn foreign_parquet(path: &Path) {
    use polars::prelude::*;
    let mut df = df!("job_key" => ["a"], "x" => [1.0]).unwrap();
    let file = std::fs::File::create(path).unwrap();
    polars_io::parquet::write::ParquetWriter::new(file)
        .finish(&mut df)
        .unwrap();
}

#[test]
fn a_parquet_file_of_another_program_is_refused_and_left_as_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "other", "600.0", "");
    let theirs = d.join("theirs.parquet");
    foreign_parquet(&theirs);
    let bytes = std::fs::read(&theirs).unwrap();
    for extra in [&[][..], &["--fresh"][..]] {
        let mut args = vec!["run", &file, "--out", "theirs.parquet"];
        args.extend(extra);
        let out = mountsweep(&args, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(
            err.contains("theirs.parquet has no mountsweep metadata"),
            "{err}"
        );
        assert!(!err.contains("fingerprint ,"), "{err}");
        assert_eq!(std::fs::read(&theirs).unwrap(), bytes, "{extra:?}");
    }
    // Among the parts: refused, and never removed at consolidation.
    let parts = d.join("results/other.parquet.parts");
    std::fs::create_dir_all(&parts).unwrap();
    let part = parts.join("part-theirs.parquet");
    foreign_parquet(&part);
    let out = mountsweep(&["run", &file], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("part-theirs.parquet has no mountsweep metadata"),
        "{err}"
    );
    assert!(part.exists());
    assert!(!d.join("results/other.parquet").exists());
}

#[test]
fn threads_beyond_1024_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let file = tiny(dir.path(), "threads", "600.0, 900.0", "");
    for n in ["4294967295", "1025"] {
        let started = Instant::now();
        let out = mountsweep(&["run", &file, "--threads", n], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("1..=1024"), "{err}");
        assert!(started.elapsed() < Duration::from_secs(5));
    }
    // The largest is fine, and takes no more threads than there are jobs.
    let out = mountsweep(&["run", &file, "--threads", "1024"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

fn spawn_run(args: &[&str], dir: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let started = Instant::now();
    while !done() {
        assert!(started.elapsed() < Duration::from_secs(60), "never: {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &std::process::Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Waits for `child` at most `limit`; its exit status, or None when it is still running.
fn wait_at_most(child: &mut std::process::Child, limit: Duration) -> Option<i32> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

/// Jobs of about a second each on this machine (none finishes within the tests' waits).
const LONG: &str = "[set]\n\"solver.steps\" = 2000000\n\"spectral.enabled\" = false\n\
                    [[axis]]\nkey = \"mounts.k1\"\nlinspace = [600.0, 6000.0, 8]\n";

#[test]
fn a_second_run_or_a_merge_onto_a_running_output_is_refused_naming_its_process() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = small_sweep(d, "busy", LONG);
    let mut first = spawn_run(&["run", &file, "--threads", "1", "--quiet"], d);
    let lock = d.join("results/.busy.parquet.lock");
    let pid = first.id().to_string();
    wait_for("the lock holds the first run's pid", || {
        std::fs::read_to_string(&lock).is_ok_and(|s| s.trim() == pid)
    });
    let started = Instant::now();
    let second = mountsweep(&["run", &file], d);
    let err = text(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("mountsweep process {pid}")), "{err}");
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "refused at once"
    );
    // A merge onto the output the run writes, from anything, is refused the same way.
    let ok = tiny(d, "small", "600.0", "");
    assert_eq!(mountsweep(&["run", &ok], d).status.code(), Some(0));
    let merge = mountsweep(
        &[
            "merge",
            "results/small.parquet",
            "--out",
            "results/busy.parquet",
        ],
        d,
    );
    let err = text(&merge.stderr);
    assert_eq!(merge.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("mountsweep process {pid}")), "{err}");
    // The OS releases the lock of a killed run: the next run takes it.
    first.kill().unwrap();
    first.wait().unwrap();
    let again = mountsweep(&["run", &ok, "--out", "results/busy.parquet"], d);
    assert_eq!(again.status.code(), Some(0), "{}", text(&again.stderr));
}

#[test]
fn a_second_ctrl_c_exits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = small_sweep(d, "impatient", LONG);
    let mut child = spawn_run(&["run", &file, "--threads", "1", "--quiet"], d);
    let lock = d.join("results/.impatient.parquet.lock");
    wait_for("the run started", || lock.exists());
    std::thread::sleep(Duration::from_millis(200));
    signal(&child, "INT");
    std::thread::sleep(Duration::from_millis(100));
    let started = Instant::now();
    signal(&child, "INT");
    let code = wait_at_most(&mut child, Duration::from_secs(5));
    assert_eq!(code, Some(1), "the second Ctrl-C did not end the run");
    assert!(started.elapsed() < Duration::from_secs(2));
}

#[test]
fn stale_temporaries_go_and_a_folder_as_output_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "stale", "600.0", "");
    std::fs::create_dir_all(d.join("results/stale.parquet.parts")).unwrap();
    // What a SIGKILLed writer (pid 999999, long gone) left: a table and a part half written.
    let table_tmp = d.join("results/.stale.parquet.tmp-999999");
    let part_tmp = d.join("results/stale.parquet.parts/.part-1-000000.parquet.tmp-999999");
    let other = d.join("results/.other.parquet.tmp-999999");
    for f in [&table_tmp, &part_tmp, &other] {
        std::fs::write(f, b"half a table").unwrap();
    }
    let out = mountsweep(&["run", &file], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(!table_tmp.exists() && !part_tmp.exists());
    assert!(
        other.exists(),
        "another output's temporaries are not this run's"
    );

    std::fs::create_dir_all(d.join("folder.parquet")).unwrap();
    std::fs::create_dir_all(d.join("results/stale2.parquet")).unwrap();
    let file2 = tiny(d, "stale2", "600.0", "");
    for (f, args) in [(&file, vec!["--out", "folder.parquet"]), (&file2, vec![])] {
        let mut all = vec!["run", f.as_str()];
        all.extend(args);
        let out = mountsweep(&all, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("is a folder"), "{err}");
        assert!(!err.contains("ran"), "nothing ran: {err}");
    }
    assert!(!d.join("folder.parquet.parts").exists());
    assert!(!d.join("results/stale2.parquet.parts").exists());
}

#[test]
fn a_write_error_names_the_file_and_the_cause_not_thrift() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "full", "600.0, 900.0", "");
    // Files of at most 8 blocks, as on a full disk: the part cannot be written.
    let exe = env!("CARGO_BIN_EXE_mountsweep");
    let out = Command::new("sh")
        .args([
            "-c",
            &format!("trap '' XFSZ; ulimit -f 8; exec '{exe}' run {file} --quiet"),
        ])
        .current_dir(d)
        .output()
        .unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large"), "{err}");
    assert!(err.contains(".parquet.tmp-"), "names the file: {err}");
    assert!(!err.contains("thrift"), "{err}");
}

#[test]
fn a_sweep_whose_every_job_failed_says_so_and_no_meaningless_share() {
    let dir = tempfile::tempdir().unwrap();
    // dt = 1 s diverges at once.
    let file = small_sweep(
        dir.path(),
        "allfail",
        "[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\"solver.dt\" = 1.0\n\
         [[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0, 900.0]\n",
    );
    let out = mountsweep(&["run", &file], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("% of compute"), "{err}");
    assert!(err.contains("every one of the 2 jobs run failed"), "{err}");
}

#[test]
fn a_damaged_part_says_to_delete_it_or_pass_fresh() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "cut", "600.0", "");
    assert_eq!(
        mountsweep(&["run", &file, "--out", "ref.parquet"], d)
            .status
            .code(),
        Some(0)
    );
    let parts = d.join("results/cut.parquet.parts");
    std::fs::create_dir_all(&parts).unwrap();
    let whole = std::fs::read(d.join("ref.parquet")).unwrap();
    std::fs::write(parts.join("part-x.parquet"), &whole[..whole.len() / 2]).unwrap();
    let out = mountsweep(&["run", &file], d);
    let err = text(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("part-x.parquet"), "{err}");
    assert!(
        err.contains("delete it") && err.contains("--fresh"),
        "{err}"
    );
}

#[test]
fn a_rerun_with_nothing_to_do_reads_a_read_only_folder() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = tiny(d, "ro", "600.0", "");
    std::fs::create_dir_all(d.join("ro")).unwrap();
    let out = mountsweep(&["run", &file, "--out", "ro/t.parquet"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        !d.join("ro/.t.parquet.lock").exists(),
        "a finished run's lock is gone"
    );
    let ro = d.join("ro");
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    std::fs::set_permissions(&ro, perms.clone()).unwrap();
    if std::fs::write(ro.join("probe"), b"").is_ok() {
        // Root writes anyway: nothing to learn here.
        eprintln!("skipped: the folder is writable whatever its mode (root?)");
        return;
    }
    let again = mountsweep(&["run", &file, "--out", "ro/t.parquet"], d);
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&ro, perms).unwrap();
    let err = text(&again.stderr);
    assert_eq!(again.status.code(), Some(0), "{err}");
    assert!(err.contains("ran 0, skipped 1"), "{err}");
}

#[test]
fn rank_leaves_non_finite_metrics_out_counts_them_and_never_calls_them_feasible() {
    use polars::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = small_sweep(
        d,
        "nan",
        "replicates = 3\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
         [[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0, 900.0, 1200.0]\n",
    );
    assert_eq!(mountsweep(&["run", &file], d).status.code(), Some(0));
    let df = read(&d.join("results/nan.parquet"));
    // Design 0 (rows 0-2): one NaN heat_j. Design 1 (rows 3-5): NaN f_z_hz everywhere.
    let heat: Vec<Option<f64>> = df.column("heat_j").unwrap().f64().unwrap().iter().collect();
    let fz: Vec<Option<f64>> = df.column("f_z_hz").unwrap().f64().unwrap().iter().collect();
    let clean_heat_of_0 = (heat[1].unwrap() + heat[2].unwrap()) / 2.0;
    let heat: Vec<Option<f64>> = heat
        .iter()
        .enumerate()
        .map(|(i, v)| if i == 0 { Some(f64::NAN) } else { *v })
        .collect();
    let fz: Vec<Option<f64>> = fz
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if (3..6).contains(&i) {
                Some(f64::NAN)
            } else {
                *v
            }
        })
        .collect();
    let mut df = df;
    df.with_column(Column::new("heat_j".into(), heat)).unwrap();
    df.with_column(Column::new("f_z_hz".into(), fz)).unwrap();
    let file = std::fs::File::create(d.join("nan.parquet")).unwrap();
    polars_io::parquet::write::ParquetWriter::new(file)
        .finish(&mut df)
        .unwrap();
    let out = mountsweep(
        &["rank", "nan.parquet", "--json", "--fz-band", "0.1,1000"],
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let designs = j["designs"].as_array().unwrap();
    let by_k1 = |k1: f64| {
        designs
            .iter()
            .find(|x| x["params"]["mounts.k1"].as_f64() == Some(k1))
            .unwrap()
    };
    let (a, b, c) = (by_k1(600.0), by_k1(900.0), by_k1(1200.0));
    assert_eq!(a["feasible"], false, "{a}");
    assert_eq!(a["pareto"], false);
    assert_eq!(a["missing"]["heat_j"], 1, "{a}");
    assert_eq!(a["heat_j"]["n"], 2);
    assert_eq!(a["heat_j"]["mean"].as_f64().unwrap(), clean_heat_of_0);
    assert_eq!(
        b["feasible"], false,
        "a NaN frequency is not in the band: {b}"
    );
    assert_eq!(b["missing"]["f_z_hz"], 3, "{b}");
    assert_eq!(c["feasible"], true, "{c}");
    assert_eq!(designs[0]["params"]["mounts.k1"].as_f64(), Some(1200.0));
}
