//! The binary end to end: exit codes, messages, JSON keys, the trace file.

use std::path::Path;
use std::process::{Command, Output};

fn mountsweep(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A short job, so the tests stay quick on a loaded machine.
const SHORT: [&str; 4] = [
    "--set",
    "solver.steps=2000",
    "--set",
    "spectral.enabled=false",
];

fn simulate(extra: &[&str], dir: &Path) -> Output {
    let mut args = vec!["simulate"];
    args.extend(SHORT);
    args.extend(extra);
    mountsweep(&args, dir)
}

/// Exit status 2, nothing on stdout, and a message holding every one of `needles`.
fn assert_bad_input(out: &Output, needles: &[&str]) {
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(out.stdout.is_empty(), "stdout: {}", text(&out.stdout));
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected {n:?} in: {err}");
    }
}

#[test]
fn every_validation_error_exits_2_with_the_key_and_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (&["--set", "body.mass=0"], &["`body.mass`", "> 0", "got 0"]),
        (&["--set", "body.mass=-1680"], &["`body.mass`", "got -1680"]),
        (
            &["--set", "body.inertia=[85, -35, 72]"],
            &["`body.inertia`", "item 2", "got -35"],
        ),
        (
            &["--set", "body.inertia=[85, 0, 72]"],
            &["`body.inertia`", "got 0"],
        ),
        (&["--set", "solver.dt=0"], &["`solver.dt`", "got 0"]),
        (
            &["--set", "solver.dt=-1e-4"],
            &["`solver.dt`", "got -0.0001"],
        ),
        (&["--set", "solver.steps=0"], &["`solver.steps`", "got 0"]),
        (&["--set", "solver.steps=-5"], &["`solver.steps`", "got -5"]),
        (
            &["--set", "mounts.c1=nan"],
            &["`mounts.c1`", "finite", "NaN"],
        ),
        (
            &["--set", "mounts.z.k1=inf"],
            &["`mounts.z.k1`", "finite", "inf"],
        ),
        (
            &["--set", "mounts.3.y.k2=-1"],
            &["`mounts.3.y.k2`", "got -1"],
        ),
        (
            &["--set", "body.inertia=[85, 35]"],
            &["`body.inertia`", "expected 3 numbers, got 2"],
        ),
        (
            &["--set", "excitation.frame.amplitudes=[0.01, 0.01]"],
            &["`excitation.frame.amplitudes`", "expected 6 numbers, got 2"],
        ),
        (
            &["--set", "mounts.positions=[[0.5, 0.4, 0.1]]"],
            &["`mounts.positions`", "expected 4 mount positions, got 1"],
        ),
        (
            &["--set", "mounts.k11=5"],
            &["`mounts.k11`", "unknown key", "`mounts.k1`"],
        ),
        (
            &["--set", "engine.speed=1300"],
            &["`engine.speed`", "`engine.speed_rpm`"],
        ),
        (
            &["--set", "body.mass=heavy"],
            &["`body.mass`", "expected a number"],
        ),
        (
            &["--set", "body.mass=[1"],
            &["`body.mass`", "not a TOML value"],
        ),
        (&["--set", "body.mass"], &["expected KEY=VALUE"]),
        (
            &["--set", "excitation.frame.kind=psd"],
            &["`excitation.frame.kind`", "`uniform`"],
        ),
        (
            &["--set", "excitation.frame.sample_interval=1.5e-4"],
            &[
                "`excitation.frame.sample_interval`",
                "whole multiple of solver.dt",
            ],
        ),
        (
            &["--set", "excitation.frame.kind=sine"],
            &["`excitation.frame.frequencies_hz`", "needs 6 frequencies"],
        ),
        (
            &["--set", "body.products=[100, 0, 0]"],
            &["`body.products`", "positive definite"],
        ),
        (
            &[
                "--set",
                "spectral.enabled=true",
                "--set",
                "spectral.nperseg=8",
            ],
            &["`spectral.nperseg`", "at least 16"],
        ),
        (
            &[
                "--set",
                "spectral.enabled=true",
                "--set",
                "spectral.nperseg=4096",
            ],
            &["`spectral.nperseg`", "longer than the record"],
        ),
        (
            &["--preset", "paper-rubber"],
            &["unknown preset `paper-rubber`", "paper-classic"],
        ),
        (&["--model", "missing.toml"], &["missing.toml"]),
        (
            &["--trace", "no/such/folder/t.parquet"],
            &["--trace", "does not exist"],
        ),
        (&["--trace", "t.csv"], &["--trace", ".parquet"]),
    ];
    for (args, needles) in cases {
        let out = simulate(args, dir.path());
        assert_bad_input(&out, needles);
    }
    // Bad input writes nothing.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn model_file_errors_name_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| std::fs::write(dir.path().join(name), body).unwrap();
    write(
        "typo.toml",
        "[body]\nmass = 1680.0\n\n[mounts]\nk1 = 620.0\nkk2 = 1.0\n",
    );
    write("syntax.toml", "[body]\nmass = = 3\n");
    write(
        "values.toml",
        "[body]\ninertia = [85.0, 35.0]\n\n[mounts.2.z]\nc1 = -5.0\n",
    );
    write("type.toml", "[solver]\nsteps = \"many\"\n");
    assert_bad_input(
        &simulate(&["--model", "typo.toml"], dir.path()),
        &["typo.toml:6", "`mounts.kk2`", "`mounts.k2`"],
    );
    assert_bad_input(
        &simulate(&["--model", "syntax.toml"], dir.path()),
        &["syntax.toml:2", "TOML syntax error"],
    );
    // Every problem at once, each at its own line.
    assert_bad_input(
        &simulate(&["--model", "values.toml"], dir.path()),
        &[
            "values.toml:2: `body.inertia`: expected 3 numbers",
            "values.toml:5: `mounts.2.z.c1`",
        ],
    );
    assert_bad_input(
        &mountsweep(&["simulate", "--model", "type.toml"], dir.path()),
        &["type.toml:2", "`solver.steps`"],
    );
}

const CONTRACT_KEYS: [&str; 20] = [
    "status",
    "t_fail_s",
    "seed",
    "steps",
    "dt_s",
    "elapsed_s",
    "work_total_j",
    "heat_j",
    "heat_by_mount_j",
    "heat_by_axis_j",
    "flux_min_w",
    "flux_max_w",
    "flux_mean_w",
    "flux_rms_w",
    "natural_frequencies_hz",
    "modal_energy_pct",
    "deformation_peak_m",
    "deformation_rms_m",
    "transmitted_force_rms_n",
    "warnings",
];

fn json_of(out: &Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn json_has_exactly_the_contract_keys() {
    let dir = tempfile::tempdir().unwrap();
    let j = json_of(&simulate(&["--json", "--seed", "9"], dir.path()));
    let mut keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut want = CONTRACT_KEYS.to_vec();
    want.sort();
    assert_eq!(keys, want);
    assert_eq!(j["status"], "ok");
    assert_eq!(j["seed"], 9);
    assert_eq!(j["steps"], 2000);
    assert_eq!(j["heat_by_mount_j"].as_array().unwrap().len(), 4);
    assert_eq!(j["modal_energy_pct"].as_array().unwrap().len(), 6);
    let heat = j["heat_j"].as_f64().unwrap();
    let by_mount: f64 = j["heat_by_mount_j"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!((heat - by_mount).abs() <= 1e-12 * heat);
    // The paper's uniform excitation at Δtₑ = 0.1 ms warns, on stderr and in the JSON.
    assert!(j["warnings"][0].as_str().unwrap().contains("1/Δtₑ²"));
}

#[test]
fn a_printed_model_runs_the_same_job_as_its_preset() {
    let dir = tempfile::tempdir().unwrap();
    let printed = simulate(
        &[
            "--preset",
            "paper-hydraulic",
            "--set",
            "mounts.1.z.k1=1000",
            "--print-model",
        ],
        dir.path(),
    );
    assert_eq!(printed.status.code(), Some(0));
    std::fs::write(dir.path().join("m.toml"), &printed.stdout).unwrap();
    let strip = |out: Output| {
        let mut j = json_of(&out);
        j.as_object_mut().unwrap().remove("elapsed_s");
        j
    };
    let from_file = strip(mountsweep(
        &["simulate", "--model", "m.toml", "--json"],
        dir.path(),
    ));
    let from_preset = strip(simulate(
        &[
            "--preset",
            "paper-hydraulic",
            "--set",
            "mounts.1.z.k1=1000",
            "--json",
        ],
        dir.path(),
    ));
    assert_eq!(from_file, from_preset);
}

#[test]
fn a_diverging_job_reports_diverged_and_no_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let j = json_of(&simulate(&["--set", "solver.dt=1.0", "--json"], dir.path()));
    assert_eq!(j["status"], "diverged");
    assert!(j["t_fail_s"].as_f64().unwrap() > 0.0);
    assert!(j["heat_j"].is_null());
    assert!(j["flux_rms_w"].is_null());
    let human = simulate(&["--set", "solver.dt=1.0"], dir.path());
    assert_eq!(human.status.code(), Some(0));
    assert!(text(&human.stdout).contains("DIVERGED"));
}

#[test]
fn the_trace_holds_every_kth_step_of_the_time_series() {
    use polars_io::SerReader;
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(
        &["--trace", "t.parquet", "--trace-every", "7", "--json"],
        dir.path(),
    );
    let j = json_of(&out);
    let file = std::fs::File::open(dir.path().join("t.parquet")).unwrap();
    let df = polars_io::parquet::read::ParquetReader::new(file)
        .finish()
        .unwrap();
    // Steps 0, 7, …, 1995 of 2000.
    assert_eq!(df.height(), 2000_usize.div_ceil(7));
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    for c in ["t_s", "z_m", "z0_m", "f_in_n", "torque_nm", "flux_w"] {
        assert!(names.iter().any(|n| n == c), "{c} in {names:?}");
    }
    let column = |name: &str| -> Vec<f64> {
        df.column(name)
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect()
    };
    let t = column("t_s");
    assert!((t[3] - 21.0 * 1e-4).abs() < 1e-15);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let flux = column("flux_w");
    assert!(max(&flux) <= j["flux_max_w"].as_f64().unwrap());
    assert!(min(&flux) >= j["flux_min_w"].as_f64().unwrap());
    // The torque is −Mₑi₀i_m(0.95 + 0.1U): within its band at every sample.
    let torque = column("torque_nm");
    let m = 428.0 * 3.83;
    assert!(min(&torque) >= -1.05 * m && max(&torque) <= -0.95 * m);
}

#[test]
fn the_summary_is_a_readable_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(&[], dir.path());
    assert_eq!(out.status.code(), Some(0));
    let s = text(&out.stdout);
    for needle in [
        "heat (J)",
        "heat flux P(t) (W)",
        "f (Hz)",
        "deformation peak (mm)",
    ] {
        assert!(s.contains(needle), "{needle} in:\n{s}");
    }
    assert!(text(&out.stderr).contains("warning:"));
}
