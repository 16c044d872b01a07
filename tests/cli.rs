//! The binary end to end: exit codes, messages, JSON keys, the trace file.

use std::path::Path;
use std::process::Output;

mod common;
use common::{mountsweep, text};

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
        (
            &["--set", "spectral.band_hz=0"],
            &["`spectral.band_hz`", "> 0", "got 0"],
        ),
        (
            &["--set", "spectral.band_hz=-50"],
            &["`spectral.band_hz`", "got -50"],
        ),
        (
            &["--set", "spectral.band_hz=\"low\""],
            &["`spectral.band_hz`", "expected a number"],
        ),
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
            &["--set", "excitation.frame.kind=tarmac"],
            &["`excitation.frame.kind`", "`uniform`", "`file`"],
        ),
        (
            &["--set", "excitation.frame.kind=file"],
            &["`excitation.frame.file.path`", "needs the path"],
        ),
        (
            &["--set", "excitation.frame.kind=psd"],
            &["`excitation.frame.psd`", "at least one table"],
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

/// The stops' and the static position's bad input (docs/physics.md §13): a negative gap, a
/// stiffness or a gap without the other, a load the mounts cannot carry within the travel —
/// exit 2, naming the file and line or the `--set`, and the key.
#[test]
fn bad_stops_and_statics_exit_2_naming_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| std::fs::write(dir.path().join(name), body).unwrap();
    write("gap.toml", "[mounts.2.z]\ngap_m = -0.002\nstop_c1 = 5e6\n");
    write(
        "alone.toml",
        "[mounts]\nstop_c1 = 5e6\n\n[mounts.x]\nstop_k1 = 100.0\n",
    );
    write(
        "heavy.toml",
        "[statics]\ngravity = true\n\n[body]\nmass = 9000.0\n\n[mounts]\nc2 = 1e8\nc3 = 0.0\n",
    );
    assert_bad_input(
        &simulate(&["--model", "gap.toml"], dir.path()),
        &["gap.toml:2", "`mounts.2.z.gap_m`", "≥ 0", "got -0.002"],
    );
    assert_bad_input(
        &simulate(&["--model", "alone.toml"], dir.path()),
        &[
            "alone.toml:2: `mounts.stop_c1`: a travel limit needs a gap",
            "`gap_m`",
            "alone.toml:5: `mounts.x.stop_k1`",
        ],
    );
    assert_bad_input(
        &simulate(&["--set", "mounts.y.gap_m=0.003"], dir.path()),
        &[
            "--set mounts.y.gap_m=0.003",
            "`mounts.y.gap_m`",
            "`stop_c1`",
        ],
    );
    assert_bad_input(
        &simulate(&["--model", "heavy.toml"], dir.path()),
        &[
            "heavy.toml:2: `statics.gravity`",
            "no static equilibrium",
            "body.mass",
            "mounts.c1, mounts.c2, mounts.c3",
        ],
    );
    // Within the travel: a soft mount's 16 mm sag past a 1 cm limit.
    assert_bad_input(
        &simulate(
            &[
                "--set",
                "statics.gravity=true",
                "--set",
                "mounts.c1=2.5e5",
                "--set",
                "solver.divergence_limit=0.01",
            ],
            dir.path(),
        ),
        &[
            "`statics.gravity`",
            "beyond the travel",
            "solver.divergence_limit = 0.01",
        ],
    );
    assert_bad_input(
        &simulate(&["--set", "statics.torque=\"most\""], dir.path()),
        &["`statics.torque`", "most"],
    );
}

/// A stop that is hit is said on stderr, and the static position is in the summary.
#[test]
fn a_stop_that_is_hit_warns_and_the_static_position_is_printed() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(
        &[
            "--set",
            "statics.gravity=true",
            "--set",
            "mounts.z.gap_m=0.002",
            "--set",
            "mounts.z.stop_c1=5e6",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("warning: mount 1: a stop was hit"), "{err}");
    assert!(
        err.contains("% of the time, peak stop force"),
        "one line: {err}"
    );
    let summary = text(&out.stdout);
    assert!(summary.contains("static position"), "{summary}");
    assert!(summary.contains("-3.4348"), "the sag in mm: {summary}");
    let plain = simulate(&[], dir.path());
    assert!(!text(&plain.stderr).contains("stop was hit"));
    assert!(!text(&plain.stdout).contains("static position"));
}

const CONTRACT_KEYS: [&str; 25] = [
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
    "accel_rms_m_s2",
    "work_in_j",
    "power_in_w",
    "share_in",
    "coherence",
    "warnings",
];

fn json_of(out: &Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// Kind `vehicle` adds the truck's object and the road as an input; the frame's channels are
/// then transfers, with works but no share, and the shares of road, engine and torque sum to 1.
#[test]
fn a_vehicle_jobs_json_has_the_truck_and_the_road_as_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let j = json_of(&simulate(
        &[
            "--json",
            "--set",
            "excitation.frame.kind=\"vehicle\"",
            "--set",
            "solver.steps=20000",
        ],
        dir.path(),
    ));
    let mut keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut want = CONTRACT_KEYS.to_vec();
    want.push("vehicle");
    want.sort();
    assert_eq!(keys, want);
    let v = &j["vehicle"];
    let mut truck: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    truck.sort();
    assert_eq!(
        truck,
        [
            "damping_ratios",
            "natural_frequencies_hz",
            "powertrain_kinetic_j",
            "road_work_j",
            "suspension_elastic_j",
            "suspension_heat_j",
            "truck_kinetic_j",
            "tyre_elastic_j"
        ]
    );
    assert_eq!(v["natural_frequencies_hz"].as_array().unwrap().len(), 13);
    let contacts: f64 = ["fl", "fr", "rl", "rr"]
        .iter()
        .map(|c| v["road_work_j"][c].as_f64().unwrap())
        .sum();
    assert_eq!(j["work_in_j"]["road"].as_f64().unwrap(), contacts);
    assert!(contacts > 0.0);
    let share = |k: &str| j["share_in"][k].as_f64().unwrap();
    assert!((share("road") + share("engine") + share("torque") - 1.0).abs() < 1e-12);
    for frame in ["x0", "y0", "z0", "roll0", "pitch0", "yaw0"] {
        assert!(j["share_in"][frame].is_null(), "{frame}");
        assert!(j["work_in_j"][frame].is_number(), "{frame}");
    }
    let a = &j["accel_rms_m_s2"];
    assert!(a["z0"].as_f64().unwrap() > 0.0 && a["z"].as_f64().unwrap() > 0.0);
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

/// A CSV of two white inputs and y = x₁ + 0.5·x₂ + noise, from a fixed xorshift stream.
fn write_signals_csv(path: &Path, rows: usize) {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut body = String::from("a,b,y\n");
    for _ in 0..rows {
        let (a, b, e) = (next(), next(), next());
        body.push_str(&format!("{a},{b},{}\n", a + 0.5 * b + e));
    }
    std::fs::write(path, body).unwrap();
}

#[test]
fn analyze_reports_partial_coherence_of_a_csv_and_of_the_same_parquet() {
    let dir = tempfile::tempdir().unwrap();
    write_signals_csv(&dir.path().join("s.csv"), 8192);
    let out = mountsweep(
        &[
            "analyze",
            "s.csv",
            "--fs",
            "1000",
            "--nperseg",
            "256",
            "--json",
        ],
        dir.path(),
    );
    let j = json_of(&out);
    assert_eq!(j["inputs"], serde_json::json!(["a", "b"]));
    assert_eq!(j["nperseg"], 256);
    assert_eq!(j["averages"], 63);
    // Uniform inputs of equal variance: γ²(a) = 1/(1 + 0.25 + 1) = 0.444 and
    // γ²(b·a) = 0.25/1.25 = 0.2; RMS over bins sits a little above the mean.
    let rms_a = j["partial"]["a"]["rms"].as_f64().unwrap();
    let rms_b = j["partial"]["b"]["rms"].as_f64().unwrap();
    assert!((0.42..0.50).contains(&rms_a), "{rms_a}");
    assert!((0.18..0.25).contains(&rms_b), "{rms_b}");

    // The same columns with the output first, named by --output.
    let text = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
    let moved: String = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},{}\n", f[2], f[0], f[1])
        })
        .collect();
    std::fs::write(dir.path().join("moved.csv"), moved).unwrap();
    let j2 = json_of(&mountsweep(
        &[
            "analyze",
            "moved.csv",
            "--fs",
            "1000",
            "--nperseg",
            "256",
            "--output",
            "y",
            "--json",
        ],
        dir.path(),
    ));
    assert_eq!(j, j2);

    // Parquet with the same values gives the same answer.
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 3];
    for line in text.lines().skip(1) {
        for (c, v) in line.split(',').enumerate() {
            cols[c].push(v.parse().unwrap());
        }
    }
    let columns = ["a", "b", "y"]
        .iter()
        .zip(&cols)
        .map(|(n, v)| polars::prelude::Column::new((*n).into(), v.as_slice()))
        .collect();
    let mut df = polars::prelude::DataFrame::new(8192, columns).unwrap();
    let file = std::fs::File::create(dir.path().join("s.parquet")).unwrap();
    polars_io::parquet::write::ParquetWriter::new(file)
        .finish(&mut df)
        .unwrap();
    let j3 = json_of(&mountsweep(
        &[
            "analyze",
            "s.parquet",
            "--fs",
            "1000",
            "--nperseg",
            "256",
            "--json",
        ],
        dir.path(),
    ));
    assert_eq!(j, j3);

    let human = mountsweep(
        &["analyze", "s.csv", "--fs", "1000", "--nperseg", "256"],
        dir.path(),
    );
    assert_eq!(human.status.code(), Some(0));
    assert!(text_of(&human).contains("multiple"));
}

fn text_of(out: &Output) -> String {
    text(&out.stdout)
}

#[test]
fn analyze_rejects_bad_signals_with_the_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| std::fs::write(dir.path().join(name), body).unwrap();
    let rows =
        |f: &dyn Fn(usize) -> String| -> String { (0..40).map(f).collect::<Vec<_>>().join("\n") };
    write(
        "cell.csv",
        &format!("a,y\n{}\n1.0,oops\n", rows(&|i| format!("{i},{i}"))),
    );
    write(
        "nan.csv",
        &format!("a,y\n1.0,NaN\n{}\n", rows(&|i| format!("{i},{i}"))),
    );
    write(
        "inf.csv",
        &format!("a,y\n{}\ninf,1\n", rows(&|i| format!("{i},{i}"))),
    );
    write("one.csv", &format!("a\n{}\n", rows(&|i| format!("{i}"))));
    write("short.csv", "a,y\n1,2\n3,4\n");
    write("ragged.csv", "a,y\n1,2\n3\n");
    let analyze = |args: &[&str]| {
        let mut all = vec!["analyze"];
        all.extend(args);
        all.extend(["--fs", "100", "--nperseg", "16"]);
        mountsweep(&all, dir.path())
    };
    assert_bad_input(
        &analyze(&["cell.csv"]),
        &["cell.csv:42", "column `y`", "`oops` is not a number"],
    );
    assert_bad_input(
        &analyze(&["nan.csv"]),
        &["nan.csv:2", "column `y`", "not a finite number"],
    );
    assert_bad_input(
        &analyze(&["inf.csv"]),
        &["inf.csv:42", "column `a`", "not a finite"],
    );
    assert_bad_input(&analyze(&["one.csv"]), &["at least two columns", "got 1"]);
    assert_bad_input(
        &analyze(&["short.csv"]),
        &["2 samples", "needs at least 16"],
    );
    assert_bad_input(&analyze(&["ragged.csv"]), &["ragged.csv:3"]);
    assert_bad_input(&analyze(&["absent.csv"]), &["cannot read absent.csv"]);
    assert_bad_input(&analyze(&["nan.csv", "--output", "zz"]), &["nan.csv:2"]);
    write(
        "good.csv",
        &format!("a,y\n{}\n", rows(&|i| format!("{i},{}", i * i % 7))),
    );
    assert_bad_input(
        &analyze(&["good.csv", "--output", "zz"]),
        &["--output zz", "no such column", "a, y"],
    );
    assert_bad_input(
        &mountsweep(&["analyze", "good.csv", "--fs", "0"], dir.path()),
        &["--fs", "got 0"],
    );
    assert_bad_input(
        &mountsweep(
            &["analyze", "good.csv", "--fs", "10", "--nperseg", "8"],
            dir.path(),
        ),
        &["--nperseg", "at least 16"],
    );
}

#[test]
fn simulate_reports_coherence_of_the_eight_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let j = json_of(&mountsweep(
        &[
            "simulate",
            "--set",
            "solver.steps=8192",
            "--set",
            "spectral.nperseg=1024",
            "--json",
        ],
        dir.path(),
    ));
    let c = &j["coherence"];
    assert_eq!(
        c["inputs"],
        serde_json::json!([
            "x0", "y0", "z0", "roll0", "pitch0", "yaw0", "f_in", "torque"
        ])
    );
    assert_eq!(c["nperseg"], 1024);
    assert_eq!(c["averages"], 15);
    assert_eq!(c["bins_used"]["x0"], 512);
    for name in ["x0", "torque"] {
        let rms = c["partial"][name]["rms"].as_f64().unwrap();
        assert!(rms > 0.0 && rms < 1.0);
    }
}

/// A road job's analysis is band-limited by default, worked by hand: the road's top
/// frequency 2.83 cycles/m × (60/3.6) m/s = 47.17 Hz is above the engine's second order
/// (2 × 1300/60 = 43.3 Hz); fₛ = 10 kHz, so D = 32 (10000/32 = 312.5 ≥ 4 × 47.17 > 10000/64),
/// and the bins of 10000/4096 = 2.44 Hz up to 47.17 Hz are 1 … 19. Set at or above fₛ/2 the
/// band is the full one, as for the paper's uniform excitation.
#[test]
fn a_road_jobs_coherence_is_band_limited_by_default_and_full_band_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let road = [
        "simulate",
        "--set",
        "excitation.frame.kind=\"road\"",
        "--set",
        "solver.steps=65536",
        "--json",
    ];
    let j = json_of(&mountsweep(&road, dir.path()));
    let c = &j["coherence"];
    let band = c["band_hz"].as_f64().unwrap();
    assert!((band - 2.83 * 60.0 / 3.6).abs() < 1e-9, "{band}");
    assert_eq!(c["decimation"], 32);
    assert_eq!(c["nperseg"], 4096);
    assert_eq!(c["bins_used"]["multiple"], 19);
    assert_eq!(c["bins_used"]["x0"], 0, "x0 is still under a road");
    let mut full = road.to_vec();
    full.extend(["--set", "spectral.band_hz=5000.0"]);
    let j = json_of(&mountsweep(&full, dir.path()));
    let c = &j["coherence"];
    assert_eq!(c["band_hz"], serde_json::Value::Null);
    assert_eq!(c["decimation"], 1);
    assert_eq!(c["bins_used"]["multiple"], 2048);
    // The paper's preset keeps the full band.
    let j = json_of(&mountsweep(
        &["simulate", "--set", "solver.steps=8192", "--json"],
        dir.path(),
    ));
    assert_eq!(j["coherence"]["decimation"], 1);
    assert_eq!(j["coherence"]["band_hz"], serde_json::Value::Null);
    // One decimated segment needs the segment's last decimated sample, (4096/32 − 1)·32 =
    // 4064, and the filter's half length after it: 4064 + 155 + 1 = 4220 steps for the
    // road's 311 taps. One step fewer is refused, naming the keys.
    let short = |steps: &str| {
        let mut args = road.to_vec();
        args.extend(["--set", steps]);
        mountsweep(&args, dir.path())
    };
    let j = json_of(&short("solver.steps=4220"));
    assert_eq!(j["coherence"]["averages"], 1);
    assert_bad_input(
        &short("solver.steps=4219"),
        &[
            "`spectral.nperseg`",
            "needs 4220 steps",
            "solver.steps",
            "spectral.band_hz",
        ],
    );
    // A bad band in a model file names the file and the line.
    std::fs::write(
        dir.path().join("band.toml"),
        "[solver]\nsteps = 8192\n\n[spectral]\nband_hz = -3.0\n",
    )
    .unwrap();
    assert_bad_input(
        &simulate(&["--model", "band.toml"], dir.path()),
        &["band.toml:5", "`spectral.band_hz`", "got -3"],
    );
}

#[test]
fn check_dt_shows_the_uniform_kinds_growth_and_a_smooth_excitations_convergence() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "--set",
        "solver.steps=40000",
        "--set",
        "spectral.enabled=false",
        "--check-dt",
        "--json",
    ];
    let uniform = json_of(&mountsweep(
        &[&["simulate"][..], &base].concat(),
        dir.path(),
    ));
    let r = uniform["dt_check"]["relative_change"].as_f64().unwrap();
    // Halving Δt halves Δtₑ: the heat grows like 1/Δtₑ², about fourfold.
    assert!(r > 2.0 && r < 5.0, "{r}");
    assert!(uniform["warnings"].to_string().contains("not converged"));
    let sine_args = [
        "--set",
        "excitation.frame.kind=sine",
        "--set",
        "excitation.frame.frequencies_hz=[3, 4, 5, 6, 7, 8]",
        "--set",
        "excitation.frame.amplitude=0.002",
    ];
    let sine = json_of(&mountsweep(
        &[&["simulate"][..], &base, &sine_args].concat(),
        dir.path(),
    ));
    let r = sine["dt_check"]["relative_change"].as_f64().unwrap();
    assert!(r.abs() < 1e-3, "{r}");
    assert!(!sine["warnings"].to_string().contains("not converged"));
    assert_eq!(sine["dt_check"]["dt_s"], 5e-5);
}

#[test]
fn bad_psd_and_road_settings_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let psd = "excitation.frame.kind=\"psd\"";
    let road = "excitation.frame.kind=\"road\"";
    let vehicle = "excitation.frame.kind=\"vehicle\"";
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[
                "--set",
                psd,
                "--set",
                "excitation.frame.psd.z0=[[10.0, 1.0], [5.0, 1.0]]",
            ],
            &["`excitation.frame.psd.z0`", "point 2", "must increase"],
        ),
        (
            &[
                "--set",
                psd,
                "--set",
                "excitation.frame.psd.x0=[[10.0, -1.0], [20.0, 1.0]]",
            ],
            &["`excitation.frame.psd.x0`", "point 1", "G ≥ 0"],
        ),
        (
            &[
                "--set",
                psd,
                "--set",
                "excitation.frame.psd.z0=[[10.0, 1.0]]",
            ],
            &["`excitation.frame.psd.z0`", "at least 2 points"],
        ),
        (
            &[
                "--set",
                psd,
                "--set",
                "excitation.frame.psd.z0=[[10.0, 1.0], [800.0, 1.0]]",
            ],
            &["`excitation.frame.psd.band_hz`", "Nyquist", "500 Hz"],
        ),
        (
            &["--set", road, "--set", "excitation.frame.road.class=\"Z\""],
            &["`excitation.frame.road.class`", "\"A\" … \"H\"", "\"Z\""],
        ),
        (
            &[
                "--set",
                road,
                "--set",
                "excitation.frame.road.gd_n0=1e-4",
                "--set",
                "excitation.frame.road.class=\"B\"",
            ],
            &["`excitation.frame.road.gd_n0`", "not both"],
        ),
        (
            &["--set", road, "--set", "excitation.frame.road.speed_kmh=0"],
            &["`excitation.frame.road.speed_kmh`", "got 0"],
        ),
        (
            &[
                "--set",
                road,
                "--set",
                "excitation.frame.road.powertrain_position_m=9",
            ],
            &["`excitation.frame.road.powertrain_position_m`", "wheelbase"],
        ),
        (
            &["--set", "excitation.frame.road.sped_kmh=40"],
            &["excitation.frame.road.sped_kmh", "speed_kmh"],
        ),
        // A default band that fails is the fault of what it was made from.
        (
            &["--set", road, "--set", "solver.steps=100"],
            &["`solver.steps`", "too short for the default band"],
        ),
        (
            &[
                "--set",
                road,
                "--set",
                "excitation.frame.road.speed_kmh=1e300",
            ],
            &["`excitation.frame.road.speed_kmh`", "default band"],
        ),
        (
            &[
                "--set",
                vehicle,
                "--set",
                "excitation.frame.road.frame_mass_kg=0",
            ],
            &["`excitation.frame.road.frame_mass_kg`", "> 0", "got 0"],
        ),
        (
            &[
                "--set",
                vehicle,
                "--set",
                "excitation.frame.road.frame_inertia=[9000.0, -1.0]",
            ],
            &["`excitation.frame.road.frame_inertia`", "item 2", "got -1"],
        ),
        (
            &[
                "--set",
                vehicle,
                "--set",
                "excitation.frame.road.frame_inertia=[9000.0]",
            ],
            &["`excitation.frame.road.frame_inertia`", "2 numbers"],
        ),
        // The default frame is the sprung mass less the powertrain: none is left.
        (
            &["--set", vehicle, "--set", "body.mass=12000"],
            &["`body.mass`", "body.mass = 12000 kg", "10000 kg", "-2000"],
        ),
        // Given a frame, a heavy powertrain is no longer a problem of the frame's.
        (
            &[
                "--set",
                vehicle,
                "--set",
                "body.mass=12000",
                "--set",
                "excitation.frame.road.frame_mass_kg=0",
            ],
            &["`excitation.frame.road.frame_mass_kg`", "got 0"],
        ),
        // A grid too large to hold is refused before it is made.
        (
            &[
                "--set",
                vehicle,
                "--set",
                "solver.steps=10000000",
                "--set",
                "excitation.frame.sample_interval=1e-7",
            ],
            &[
                "`excitation.frame.sample_interval`",
                "grid points",
                "4194304",
            ],
        ),
        // Enough mass left, but not enough pitch inertia for a powertrain this far forward.
        (
            &[
                "--set",
                vehicle,
                "--set",
                "body.mass=6000",
                "--set",
                "excitation.frame.road.powertrain_position_m=0",
            ],
            &["`body.mass`", "pitch inertia"],
        ),
        // Without suspension damping the wheels' warp mode is undamped, whatever the mounts.
        (
            &[
                "--set",
                vehicle,
                "--set",
                "excitation.frame.road.suspension_damping=0",
            ],
            &["`excitation.frame.road.suspension_damping`", "warp mode"],
        ),
        // Undamped mounts leave the powertrain's modes in x, y and yaw undamped: the frame
        // does not move in them.
        (
            &[
                "--set",
                vehicle,
                "--set",
                "mounts.k1=0",
                "--set",
                "mounts.k2=0",
            ],
            &["`mounts.k1`", "Hz", "practically undamped"],
        ),
    ];
    for (args, needles) in cases {
        let out = simulate(args, dir.path());
        assert_bad_input(&out, needles);
    }
    // A model file with the same mistake names the file and the line.
    std::fs::write(
        dir.path().join("m.toml"),
        "[excitation.frame]\nkind = \"psd\"\n\n[excitation.frame.psd]\nz0 = [[10.0, 1.0], [5.0, 1.0]]\n",
    )
    .unwrap();
    let out = simulate(&["--model", "m.toml"], dir.path());
    assert_bad_input(&out, &["m.toml", ":5", "excitation.frame.psd.z0"]);
    std::fs::write(
        dir.path().join("v.toml"),
        "[excitation.frame]\nkind = \"vehicle\"\n\n[excitation.frame.road]\nclass = \"C\"\n\
         frame_mass_kg = -8000.0\n",
    )
    .unwrap();
    let out = simulate(&["--model", "v.toml"], dir.path());
    assert_bad_input(
        &out,
        &[
            "v.toml",
            ":6",
            "excitation.frame.road.frame_mass_kg",
            "got -8000",
        ],
    );
}

#[test]
fn bad_signal_files_exit_2_naming_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    let good_rows: String = (0..40)
        .map(|j| format!("{},{}\n", j as f64 * 0.01, 0.0))
        .collect();
    write(
        "unsorted.csv",
        "t_s,z0\n0.00,0\n0.02,0\n0.01,0\n0.03,0\n0.04,0\n",
    );
    write(
        "repeat.csv",
        "t_s,z0\n0.00,0\n0.01,0\n0.01,0\n0.02,0\n0.03,0\n",
    );
    write("nan.csv", "t_s,z0\n0.00,0\n0.01,NaN\n0.02,0\n0.03,0\n");
    write("word.csv", "t_s,z0\n0.00,0\n0.01,abc\n0.02,0\n0.03,0\n");
    write(
        "channel.csv",
        &format!("t_s,z0,bounce\n{}", good_rows.replace('\n', ",0\n")),
    );
    write("few.csv", "t_s,z0\n0.00,0\n0.01,0\n0.02,0\n");
    write(
        "uneven.csv",
        "t_s,z0\n0.00,0\n0.01,0\n0.025,0\n0.03,0\n0.04,0\n",
    );
    write("notime.csv", &format!("time,z0\n{good_rows}"));
    write("short.csv", &format!("t_s,z0\n{good_rows}"));
    let file = |name: &str| {
        vec![
            "--set".to_string(),
            "excitation.frame.kind=\"file\"".to_string(),
            "--set".to_string(),
            format!("excitation.frame.file.path=\"{name}\""),
            "--set".to_string(),
            "solver.steps=5000".to_string(),
        ]
    };
    let cases: &[(&str, &[&str])] = &[
        ("unsorted.csv", &["unsorted.csv", "line 4", "sort by time"]),
        ("repeat.csv", &["repeat.csv", "line 4", "repeats"]),
        ("nan.csv", &["nan.csv:3", "`z0`", "not a finite number"]),
        ("word.csv", &["word.csv:3", "`abc` is not a number"]),
        (
            "channel.csv",
            &["channel.csv", "`bounce` is not a frame channel", "x0 y0 z0"],
        ),
        ("few.csv", &["few.csv", "3 samples", "at least 4"]),
        ("uneven.csv", &["uneven.csv", "line 4", "evenly spaced"]),
        (
            "notime.csv",
            &["notime.csv", "no time column `t_s`", "time_column"],
        ),
        (
            "short.csv",
            &["short.csv", "lasts 0.39 s", "shorter than the run"],
        ),
        ("missing.csv", &["cannot read missing.csv"]),
    ];
    for (name, needles) in cases {
        let args = file(name);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = simulate(&refs, dir.path());
        let mut all = vec!["`excitation.frame.file.path`"];
        all.extend_from_slice(needles);
        assert_bad_input(&out, &all);
    }
    let mut args = file("short.csv");
    args.extend([
        "--set".into(),
        "excitation.frame.file.quantity=\"jerk\"".into(),
    ]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    assert_bad_input(
        &simulate(&refs, dir.path()),
        &["`excitation.frame.file.quantity`", "\"jerk\""],
    );
    // A model file's relative path is beside the model file, wherever it is run from.
    std::fs::create_dir(dir.path().join("m")).unwrap();
    write("m/sig.csv", &format!("t_s,z0_m\n{}", good_rows));
    write(
        "m/model.toml",
        "[excitation.frame]\nkind = \"file\"\n[excitation.frame.file]\npath = \"sig.csv\"\n[solver]\nsteps = 5000\n",
    );
    let out = mountsweep(
        &[
            "simulate",
            "--model",
            "m/model.toml",
            "--set",
            "spectral.enabled=false",
        ],
        dir.path(),
    );
    assert!(!out.status.success());
    assert_bad_input(&out, &["m/sig.csv", "shorter than the run"]);
}

/// The shipped CSV signal and the same numbers as Parquet drive the same job, bit for bit.
#[test]
fn a_parquet_signal_gives_what_its_csv_gives() {
    let dir = tempfile::tempdir().unwrap();
    let csv = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/frame-signal.csv");
    let text = std::fs::read_to_string(csv).unwrap();
    let names: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for line in text.lines().skip(1) {
        for (c, v) in line.split(',').enumerate() {
            cols[c].push(v.parse().unwrap());
        }
    }
    let height = cols[0].len();
    let columns = names
        .iter()
        .zip(&cols)
        .map(|(n, v)| polars::prelude::Column::new((*n).into(), v.as_slice()))
        .collect();
    let mut df = polars::prelude::DataFrame::new(height, columns).unwrap();
    let file = std::fs::File::create(dir.path().join("s.parquet")).unwrap();
    polars_io::parquet::write::ParquetWriter::new(file)
        .finish(&mut df)
        .unwrap();
    let heat = |path: &str| {
        let out = simulate(
            &[
                "--set",
                "excitation.frame.kind=\"file\"",
                "--set",
                &format!("excitation.frame.file.path={path:?}"),
                "--set",
                "excitation.frame.file.quantity=\"acceleration\"",
                "--json",
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text_of(&out));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        j["heat_j"].as_f64().unwrap()
    };
    let (a, b) = (heat(csv), heat("s.parquet"));
    assert!(a > 0.0);
    assert_eq!(a.to_bits(), b.to_bits());
}

#[test]
fn a_closed_stdout_ends_every_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("s.toml"),
        "name = \"s\"\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
         [[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0, 900.0]\n",
    )
    .unwrap();
    let run = mountsweep(&["run", "s.toml", "--quiet"], d);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    write_signals_csv(&d.join("sig.csv"), 600);
    let commands: &[&[&str]] = &[
        &["rank", "results/s.parquet", "--json"],
        &["rank", "results/s.parquet"],
        &["plan", "s.toml", "--json"],
        &["plan", "s.toml", "--job", "1"],
        &[
            "simulate",
            "--set",
            "solver.steps=2000",
            "--set",
            "spectral.enabled=false",
        ],
        &["simulate", "--print-model"],
        &[
            "analyze",
            "sig.csv",
            "--fs",
            "100",
            "--nperseg",
            "64",
            "--json",
        ],
        &["slurm", "s.toml", "--shards", "2"],
    ];
    for args in commands {
        // The reader is gone before the command writes: `| head -c 0`.
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mountsweep"))
            .args(*args)
            .current_dir(d)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.contains("Broken pipe"), "{args:?}: {err}");
    }
}

#[test]
fn analyze_refuses_an_estimator_too_large_for_memory_and_says_how_to_pass_fewer_columns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1500 columns: the estimator would take about 12 GB at --nperseg 256.
    let columns = 1500;
    let mut body = (0..columns)
        .map(|c| format!("c{c}"))
        .collect::<Vec<_>>()
        .join(",");
    body.push('\n');
    for r in 0..300 {
        let row: Vec<String> = (0..columns)
            .map(|c| (((r * 7 + c * 13) % 101) as f64 / 101.0).to_string())
            .collect();
        body.push_str(&row.join(","));
        body.push('\n');
    }
    std::fs::write(d.join("wide.csv"), body).unwrap();
    let started = std::time::Instant::now();
    let out = mountsweep(
        &["analyze", "wide.csv", "--fs", "100", "--nperseg", "256"],
        d,
    );
    assert_bad_input(
        &out,
        &["wide.csv", "1500 columns", "GB", "--inputs", "limit"],
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
    let fewer = mountsweep(
        &[
            "analyze",
            "wide.csv",
            "--fs",
            "100",
            "--nperseg",
            "256",
            "--inputs",
            "c3,c1",
            "--output",
            "c9",
            "--json",
        ],
        d,
    );
    assert_eq!(fewer.status.code(), Some(0), "{}", text(&fewer.stderr));
    let j = json_of(&fewer);
    assert_eq!(j["inputs"], serde_json::json!(["c3", "c1"]), "{j}");
    assert_bad_input(
        &mountsweep(
            &[
                "analyze",
                "wide.csv",
                "--fs",
                "100",
                "--nperseg",
                "256",
                "--inputs",
                "zz",
            ],
            d,
        ),
        &["--inputs zz", "no such column"],
    );
}

#[test]
fn analyze_names_a_short_record_and_a_cell_that_is_not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("one.csv"), "a,y\n1,2\n").unwrap();
    let out = mountsweep(&["analyze", "one.csv", "--fs", "100"], d);
    assert_bad_input(&out, &["1 samples", "at least 16"]);
    assert!(!text(&out.stderr).contains("at most 1"));
    let mut bytes = b"a,b,y\n".to_vec();
    for i in 0..40 {
        bytes.extend(format!("{i},{i},{i}\n").as_bytes());
    }
    bytes.extend(b"1,\xff\xfe,3\n");
    std::fs::write(d.join("latin.csv"), bytes).unwrap();
    let out = mountsweep(
        &["analyze", "latin.csv", "--fs", "100", "--nperseg", "16"],
        d,
    );
    assert_bad_input(&out, &["latin.csv:42", "column `b`", "not UTF-8"]);
}

#[test]
fn a_long_trace_streams_to_parquet_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 4 million rows of 16 columns are 512 MB held whole; the process may map 150 MB.
    let exe = env!("CARGO_BIN_EXE_mountsweep");
    let out = std::process::Command::new("sh")
        .args([
            "-c",
            &format!(
                "ulimit -v 150000; exec '{exe}' simulate --set solver.steps=4000000 \
                 --set spectral.enabled=false --trace t.parquet --trace-every 1 --json"
            ),
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    use polars_io::SerReader;
    let file = std::fs::File::open(d.join("t.parquet")).unwrap();
    let rows = polars_io::parquet::read::ParquetReader::new(file)
        .num_rows()
        .unwrap();
    assert_eq!(rows, 4_000_000);
}

#[test]
fn whole_numbers_and_steps_are_refused_in_the_same_words() {
    let dir = tempfile::tempdir().unwrap();
    for v in ["18446744073709551616", "-1", "0", "2.5", "\"ten\""] {
        let out = simulate(&["--set", &format!("solver.steps={v}")], dir.path());
        assert_bad_input(
            &out,
            &[
                "`solver.steps`",
                "expected a whole number ≥ 1 (and at most 9223372036854775807)",
            ],
        );
        assert!(!text(&out.stderr).contains("untagged"));
    }
    let out = simulate(&["--set", "solver.dt=5e-324"], dir.path());
    assert_bad_input(&out, &["`solver.dt`", "at least 1e-9 s", "got 5e-324"]);
    assert!(text(&out.stderr).lines().all(|l| l.len() < 300));
}
