//! Where the energy enters (docs/physics.md §8): the input works by channel against the energy
//! balance and against runs with one input alone.

use mountsweep::job::{self, JobOptions, JobResult, Status};
use mountsweep::model::Model;

mod common;
use common::model;

fn run(m: &Model, seed: u64) -> JobResult {
    job::simulate(m, seed, JobOptions::default())
}

fn frame_signal() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/frame-signal.csv");
    format!(
        "excitation.frame.file.path={:?}",
        path.display().to_string()
    )
}

/// The frame kinds, each as `--set` arguments.
fn frame_kinds() -> Vec<(&'static str, Vec<String>)> {
    vec![
        (
            "uniform",
            vec!["excitation.frame.sample_interval=1e-3".into()],
        ),
        (
            "sine",
            vec![
                "excitation.frame.kind=\"sine\"".into(),
                "excitation.frame.amplitudes=[1e-3, 2e-3, 3e-3, 1e-3, 2e-3, 1e-3]".into(),
                "excitation.frame.frequencies_hz=[7, 9.5, 11, 13, 17, 23]".into(),
            ],
        ),
        ("none", vec!["excitation.frame.kind=\"none\"".into()]),
        (
            "psd",
            vec![
                "excitation.frame.kind=\"psd\"".into(),
                "excitation.frame.psd.z0=[[0.5, 0.8], [100.0, 0.8]]".into(),
                "excitation.frame.psd.roll0=[[1.0, 0.5], [50.0, 0.5]]".into(),
            ],
        ),
        ("road", vec!["excitation.frame.kind=\"road\"".into()]),
        (
            "vehicle",
            vec![
                "excitation.frame.kind=\"vehicle\"".into(),
                "excitation.frame.road.class=\"E\"".into(),
            ],
        ),
        (
            "file",
            vec![
                "excitation.frame.kind=\"file\"".into(),
                "excitation.frame.file.quantity=\"acceleration\"".into(),
                frame_signal(),
            ],
        ),
    ]
}

/// (Σ inputs' work − what holds it) / what holds it, for one 4 s run at step `dt`: kinetic
/// energy + A(T), and for kind `vehicle` the truck's kinetic and elastic energy and its
/// dampers' heat too (the inputs then being the road's four contacts, the engine and the
/// torque).
fn balance(preset: &str, sets: &[String], dt: f64) -> f64 {
    let steps = (4.0 / dt).round() as u64;
    let mut all: Vec<String> = vec![
        format!("solver.dt={dt:e}"),
        format!("solver.steps={steps}"),
        "spectral.enabled=false".into(),
    ];
    all.extend(sets.iter().cloned());
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    let r = run(&model(preset, &refs), 3);
    assert_eq!(r.status, Status::Ok, "{preset} {sets:?}");
    let (inputs, held) = match r.energy.truck {
        Some(t) => {
            let road: f64 = t.road_work_j.iter().sum();
            let truck = t.stored.kinetic_j + t.stored.suspension_j + t.stored.tyres_j;
            (
                road + r.ledger.engine_work_j + r.ledger.torque_work_j,
                r.energy.kinetic_j + r.ledger.work_j + truck + t.suspension_heat_j,
            )
        }
        None => (
            r.ledger.input_work_j().iter().sum(),
            r.energy.kinetic_j + r.ledger.work_j,
        ),
    };
    assert_eq!(r.energy.input_j, inputs, "{preset} {sets:?}");
    assert!((r.energy.held_j(r.ledger.work_j) - held).abs() <= 1e-12 * held.abs());
    (inputs - held) / held.abs()
}

/// The balance holds in the equations of motion exactly; RK4 keeps the kinetic energy, a
/// quadratic invariant, to its truncation error O(Δt⁴) only (up to 2e-6 relative at the
/// default step for the hydraulic mounts under per-millisecond uniform samples). So the test
/// runs each case at Δt and Δt/2: the residual must fall at fourth order, and its Richardson
/// extrapolation to Δt → 0 must be below 1e-9 — a missing or double-counted input would leave
/// a residual that does not converge.
#[test]
fn the_inputs_works_add_up_to_kinetic_energy_plus_the_mounts_work() {
    for preset in ["paper-classic", "paper-hydraulic"] {
        for (kind, sets) in frame_kinds() {
            let coarse = balance(preset, &sets, 1e-4);
            let fine = balance(preset, &sets, 5e-5);
            let limit = (16.0 * fine - coarse) / 15.0;
            eprintln!(
                "{preset} {kind}: relative residual {coarse:.2e} at Δt = 1e-4 s, {fine:.2e} at \
                 5e-5 s (ratio {:.1}), {limit:.1e} extrapolated",
                coarse / fine
            );
            assert!(limit.abs() < 1e-9, "{preset} {kind}: {limit:e}");
            assert!(
                coarse.abs() < 1e-12 || (12.0..20.0).contains(&(coarse / fine)),
                "{preset} {kind}: {coarse:e} → {fine:e} is not the integrator's error"
            );
        }
    }
}

/// Inclined mounts (docs/physics.md §2) change where the forces act, not the bookkeeping: the
/// balance closes as for the mounts along the body axes, at the integrator's order, for every
/// frame kind (the truck's frame receiving Rᵢ fᵢ in vehicle axes).
#[test]
fn the_balance_closes_as_well_with_inclined_mounts() {
    let inclined = [
        "mounts.1.angles_deg=[30, 0, 0]",
        "mounts.2.angles_deg=[-30, 0, 0]",
        "mounts.3.angles_deg=[10, -20, 35]",
        "mounts.4.angles_deg=[0, 45, -90]",
        "mounts.y.c1=6e5",
        "mounts.x.k1=900",
    ];
    for preset in ["paper-classic", "paper-hydraulic"] {
        for (kind, mut sets) in frame_kinds() {
            sets.extend(inclined.iter().map(|s| s.to_string()));
            let coarse = balance(preset, &sets, 1e-4);
            let fine = balance(preset, &sets, 5e-5);
            let limit = (16.0 * fine - coarse) / 15.0;
            eprintln!(
                "inclined, {preset} {kind}: relative residual {coarse:.2e} at Δt = 1e-4 s, \
                 {fine:.2e} at 5e-5 s (ratio {:.1}), {limit:.1e} extrapolated",
                coarse / fine
            );
            // The hydraulic mounts under per-millisecond samples leave, after one Richardson
            // step, the next order's term: a few thousandths of the residual at Δt (7e-10 of
            // the heat for the mounts along the body axes, 4e-9 for these).
            assert!(
                limit.abs() < 1e-9_f64.max(5e-3 * coarse.abs()),
                "{preset} {kind}: {limit:e}"
            );
            assert!(
                coarse.abs() < 1e-12 || (12.0..20.0).contains(&(coarse / fine)),
                "{preset} {kind}: {coarse:e} → {fine:e} is not the integrator's error"
            );
        }
    }
}

/// Linear mounts, no engine or torque, sines of amplitude `amps` (m, rad) at `freqs` (Hz).
fn linear_sines(amps: [f64; 6], freqs: [f64; 6], steps: u64) -> Model {
    let sets = [
        "mounts.c2=0".to_string(),
        "mounts.c3=0".into(),
        "mounts.k2=0".into(),
        "engine.enabled=false".into(),
        "torque.enabled=false".into(),
        "spectral.enabled=false".into(),
        "excitation.frame.kind=\"sine\"".into(),
        format!("excitation.frame.amplitudes={amps:?}"),
        format!("excitation.frame.frequencies_hz={freqs:?}"),
        format!("solver.steps={steps}"),
    ];
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    model("paper-classic", &refs)
}

/// For independent inputs on linear mounts the cross terms average out, so each channel's
/// input power in a run with two sines equals its power in a run with that channel alone
/// (which is, on average, the heat it causes: the stored energy only oscillates). x₀ and θ₀ are coupled through the mounts' height (the x–pitch modes), so the
/// channels do act on each other; the frequencies are incommensurate.
#[test]
fn on_linear_mounts_each_channels_power_is_the_heat_it_causes_alone() {
    let (fx, fp) = (7.0, 7.0 * std::f64::consts::SQRT_2);
    let (ax, ap) = (2e-4, 3e-3);
    let (n1, n2) = (200_000u64, 1_000_000u64);
    let window_s = (n2 - n1) as f64 * 1e-4;
    let rate = |f: &dyn Fn(&JobResult) -> f64, amps: [f64; 6], freqs: [f64; 6]| {
        let early = run(&linear_sines(amps, freqs, n1), 1);
        let late = run(&linear_sines(amps, freqs, n2), 1);
        (f(&late) - f(&early)) / window_s
    };
    let both_amps = [ax, 0.0, 0.0, 0.0, ap, 0.0];
    let both_freqs = [fx, 0.0, 0.0, 0.0, fp, 0.0];
    let channel = |k: usize| move |r: &JobResult| r.ledger.input_work_j()[k];

    let x_in_both = rate(&channel(0), both_amps, both_freqs);
    let pitch_in_both = rate(&channel(4), both_amps, both_freqs);
    let x_alone = rate(&channel(0), [ax, 0.0, 0.0, 0.0, 0.0, 0.0], both_freqs);
    let pitch_alone = rate(&channel(4), [0.0, 0.0, 0.0, 0.0, ap, 0.0], both_freqs);
    for (name, joint, alone) in [
        ("x0", x_in_both, x_alone),
        ("pitch0", pitch_in_both, pitch_alone),
    ] {
        let rel = (joint - alone) / alone;
        eprintln!("{name}: {joint:.6e} W with both, {alone:.6e} W alone ({rel:+.2e})");
        assert!(rel.abs() < 1e-3, "{name}: {joint} W vs {alone} W alone");
    }

    // The still channels, the engine and the torque put in nothing, exactly.
    let r = run(&linear_sines(both_amps, both_freqs, n1), 1);
    let w = r.ledger.input_work_j();
    for k in [1, 2, 3, 5, 6, 7] {
        assert_eq!(w[k], 0.0, "input {k}");
    }
}

/// `rank` orders designs by an input's work like by any metric: the frame's z₀ work grows with
/// the square of its amplitude (the mounts are nearly linear at these deformations), so the
/// smaller amplitude ranks first and the ratio of the works is about 100.
#[test]
fn rank_orders_designs_by_an_inputs_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("w.toml"),
        "name = \"w\"\nbase = \"paper-classic\"\nseed = 3\nreplicates = 2\n[set]\n\
         \"solver.steps\" = 4000\n\"spectral.enabled\" = false\n\
         \"excitation.frame.sample_interval\" = 1e-3\n\
         [[axis]]\nkey = \"excitation.frame.amplitude\"\nvalues = [0.01, 0.001]\n",
    )
    .unwrap();
    let out = common::mountsweep(&["run", "w.toml", "--quiet"], dir.path());
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let out = common::mountsweep(
        &[
            "rank",
            "results/w.parquet",
            "--by",
            "work_in_z0_j",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let designs = j["designs"].as_array().unwrap();
    let amplitude = |d: &serde_json::Value| d["params"]["excitation.frame.amplitude"].as_f64();
    assert_eq!(amplitude(&designs[0]), Some(0.001));
    let work = |d: &serde_json::Value| d["work_in_z0_j"]["mean"].as_f64().unwrap();
    let ratio = work(&designs[1]) / work(&designs[0]);
    // Linear in the frame's amplitude squared, up to the cubic law's small share.
    assert!((ratio / 100.0 - 1.0).abs() < 0.05, "ratio {ratio}");
}

/// Each `work_in_*_j` column holds its own input's work: a sine on z₀ alone, through the
/// binary, puts everything in `work_in_z0_j` (equal to `simulate --json`'s) and exactly 0 in
/// the other frame columns.
#[test]
fn each_work_column_holds_its_own_input() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "excitation.frame.kind=\"sine\"",
        "excitation.frame.amplitudes=[0, 0, 0.001, 0, 0, 0]",
        "excitation.frame.frequencies_hz=[0, 0, 9, 0, 0, 0]",
        "solver.steps=20000",
        "spectral.enabled=false",
    ];
    let mut sweep =
        String::from("name = \"z\"\nbase = \"paper-classic\"\nseed = 4\nreplicates = 1\n[set]\n");
    for s in sets {
        let (k, v) = s.split_once('=').unwrap();
        sweep.push_str(&format!("\"{k}\" = {v}\n"));
    }
    sweep.push_str("[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0]\n");
    std::fs::write(dir.path().join("z.toml"), sweep).unwrap();
    let out = common::mountsweep(&["run", "z.toml", "--quiet"], dir.path());
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let table = common::read(&dir.path().join("results/z.parquet"));
    let cell = |name: &str| table.column(name).unwrap().f64().unwrap().get(0).unwrap();

    let mut args = vec!["simulate", "--json", "--seed"];
    let seed = table
        .column("seed")
        .unwrap()
        .u64()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string();
    args.push(&seed);
    for s in &sets {
        args.extend(["--set", s]);
    }
    args.extend(["--set", "mounts.k1=620"]);
    let out = common::mountsweep(&args, dir.path());
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    assert!(cell("work_in_z0_j") > 0.0);
    for input in [
        "x0", "y0", "z0", "roll0", "pitch0", "yaw0", "engine", "torque",
    ] {
        let column = cell(&format!("work_in_{input}_j"));
        assert_eq!(
            column.to_bits(),
            j["work_in_j"][input].as_f64().unwrap().to_bits(),
            "{input}"
        );
        if input != "z0" && input != "engine" && input != "torque" {
            assert_eq!(column, 0.0, "{input}");
        }
    }
}
