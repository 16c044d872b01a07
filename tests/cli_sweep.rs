//! `mountsweep plan` and `run` end to end: bad sweep files, determinism across thread counts,
//! resume after SIGKILL, failed jobs as rows, and the table read back column by column.

use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use polars::prelude::DataFrame;
use polars_io::SerReader;

mod common;
use common::{mountsweep, text};

fn read(path: &Path) -> DataFrame {
    let file = std::fs::File::open(path).unwrap();
    polars_io::parquet::read::ParquetReader::new(file)
        .finish()
        .unwrap()
}

/// The table without `elapsed_s`, the one column allowed to differ between runs.
fn without_time(df: &DataFrame) -> DataFrame {
    df.drop("elapsed_s").unwrap()
}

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
            "dtaxis",
            axis("key = \"solver.dt\"\nvalues = [1e-4, -1e-4]"),
            vec!["dtaxis.toml:", "`solver.dt`", "got -0.0001"],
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

/// Splits a printed command line, honouring single quotes.
fn split(command: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in command.chars() {
        match c {
            '\'' => quoted = !quoted,
            ' ' if !quoted => {
                if !word.is_empty() {
                    out.push(std::mem::take(&mut word));
                }
            }
            _ => word.push(c),
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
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
    let cmd = text(&mountsweep(&["plan", &file, "--job", &i.to_string()], dir.path()).stdout);
    let args = split(cmd.trim());
    assert_eq!(args[..2], ["mountsweep", "simulate"]);
    let mut sim_args: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    sim_args.push("--json");
    let sim = mountsweep(&sim_args, dir.path());
    assert_eq!(sim.status.code(), Some(0), "{}", text(&sim.stderr));
    let j: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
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
        ("force_rms_x_n", &j["transmitted_force_rms_n"]["x"]),
    ];
    for (col, want) in pairs {
        assert_eq!(get(col), want.as_f64().unwrap(), "{col}");
    }
    assert!((get("mounts.k1") - 6200.0).abs() < 1e-9);
    assert_eq!(get("excitation.frame.amplitude"), 0.01);
}

#[test]
fn a_sigkilled_run_resumes_to_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_sweep(
        dir.path(),
        "resume",
        "seed = 1\nreplicates = 4\n[set]\n\"solver.steps\" = 30000\n\"spectral.enabled\" = false\n\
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
