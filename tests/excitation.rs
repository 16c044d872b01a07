//! The synthesised frame motions (kinds `psd` and `road`) against what they stand for: the
//! mean power a flat acceleration PSD puts into a linear mount system, the Welch spectrum of the
//! synthesised signals against their tables, the quarter-vehicle's algebraic response against
//! a time-domain simulation of the same two masses, and time-step convergence.

use std::f64::consts::PI;

use mountsweep::job::{self, JobOptions};
use mountsweep::model::Model;
use mountsweep::physics::random::RandomStream;
use mountsweep::physics::road::{QuarterCar, Road};
use mountsweep::physics::synthesis::{self, PsdTable};
use mountsweep::spectral::welch_record;
use mountsweep::sweep::{Plan, SweepFile};

mod common;

fn model(sets: &[&str]) -> Model {
    common::model("paper-classic", sets)
}

/// Mean power dissipated by mass M on vertical stiffness K and damping C under base
/// acceleration with one-sided PSD G over [f₁, f₂]: C ∫ G ω² M² / |K − Mω² + iCω|² df
/// (relative velocity per base acceleration), by the midpoint rule on 2·10⁶ points.
fn base_excited_power(m: f64, k: f64, c: f64, g: f64, f1: f64, f2: f64) -> f64 {
    let n = 2_000_000;
    let h = (f2 - f1) / n as f64;
    (0..n)
        .map(|i| {
            let w = 2.0 * PI * (f1 + (i as f64 + 0.5) * h);
            let re = k - m * w * w;
            let im = c * w;
            c * g * w * w * m * m / (re * re + im * im) * h
        })
        .sum()
}

#[test]
fn a_flat_acceleration_psd_dissipates_m_g_over_4() {
    let g = 0.8;
    let m = model(&[
        "excitation.frame.kind=\"psd\"",
        "excitation.frame.psd.z0=[[0.5, 0.8], [100.0, 0.8]]",
        "engine.enabled=false",
        "torque.enabled=false",
        "mounts.c2=0",
        "mounts.c3=0",
        "mounts.k2=0",
        "mounts.k1=6200",
        "spectral.enabled=false",
    ]);
    let seeds: Vec<(&Model, u64)> = (1..=8).map(|s| (&m, s)).collect();
    let t = m.steps() as f64 * m.dt_s();
    let powers: Vec<f64> = job::run_jobs(
        &seeds,
        JobOptions::default(),
        &mut job::Workspace::default(),
    )
    .iter()
    .map(|r| r.ledger.heat_j() / t)
    .collect();
    let n = powers.len() as f64;
    let mean = powers.iter().sum::<f64>() / n;
    let sd = (powers.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = sd / n.sqrt();
    // Symmetric mounts, z₀ only: pure heave on 4 c₁ and 4 k₁.
    let band = base_excited_power(1680.0, 4.0 * 1.2e6, 4.0 * 6200.0, g, 0.5, 100.0);
    let ideal = 1680.0 * g / 4.0;
    assert!((band - ideal).abs() < 0.02 * ideal, "{band} vs {ideal}");
    eprintln!(
        "psd power: {mean:.2} ± {se:.2} W over 8 seeds; band theory {band:.2} W; M·G/4 {ideal} W"
    );
    assert!(
        se < 0.03 * band,
        "too few seeds for a meaningful check: se {se}"
    );
    assert!(
        (mean - band).abs() < 4.0 * se + 0.005 * band,
        "mean {mean} W ± {se} (8 seeds) vs {band} W (M·G/4 = {ideal} W)"
    );
}

/// Welch's estimate of `signal` against `theory` over bins in [lo, hi], in groups of 16 bins:
/// each group's mean ratio within 5 standard errors of 1 (relative error of one bin ≈ 1/√n_d).
fn matches_spectrum(signal: Vec<f64>, fs: f64, theory: impl Fn(f64) -> f64, lo: f64, hi: f64) {
    let nperseg = 1024;
    let s = welch_record(&[signal], nperseg, fs);
    let ratios: Vec<f64> = (1..s.bins())
        .filter(|&k| (lo..=hi).contains(&s.frequency_hz(k)))
        .map(|k| s.get(k, 0, 0).re / theory(s.frequency_hz(k)))
        .collect();
    assert!(ratios.len() >= 32, "{} bins", ratios.len());
    let tolerance = 5.0 / ((s.averages * 16) as f64).sqrt();
    for group in ratios.chunks(16).filter(|g| g.len() == 16) {
        let mean = group.iter().sum::<f64>() / 16.0;
        assert!(
            (mean - 1.0).abs() < tolerance,
            "ratio {mean} (± {tolerance})"
        );
    }
}

#[test]
fn the_synthesised_velocity_has_the_tables_spectrum() {
    let table = PsdTable {
        points: vec![(2.0, 0.5), (20.0, 2.0), (80.0, 0.2)],
    };
    let mut tables: [Option<PsdTable>; 6] = Default::default();
    tables[2] = Some(table.clone());
    let interval = 1e-3;
    let grid = synthesis::psd_grid(
        &tables,
        (2.0, 80.0),
        interval,
        400.0,
        &mut RandomStream::new(3),
    );
    let v: Vec<f64> = grid.qd0.iter().map(|r| r[2]).collect();
    // Velocity PSD = G_a/ω²; away from the band edges by a few Welch bins.
    matches_spectrum(
        v,
        1.0 / interval,
        |f| table.at(f) / (2.0 * PI * f).powi(2),
        5.0,
        75.0,
    );
    assert!(
        grid.q0.iter().all(|r| r[0] == 0.0 && r[5] == 0.0),
        "other channels still"
    );
}

fn road() -> Road {
    let m = model(&["excitation.frame.kind=\"road\""]);
    match m.frame().clone() {
        mountsweep::physics::excitation::FrameMotion::Road { road, .. } => road,
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_road_profile_has_the_iso_8608_class_c_spectrum() {
    let r = road();
    assert_eq!(r.gd_n0_m3, 256e-6, "class C by default");
    assert!((r.speed_m_s - 60.0 / 3.6).abs() < 1e-12);
    let interval = 1e-3;
    let profile = synthesis::road_profile(&r, interval, 400.0, &mut RandomStream::new(5));
    // G_d(f) = G_d(n₀) n₀² v / f², computed here from the standard's numbers.
    let v = 60.0 / 3.6;
    let theory = |f: f64| 256e-6 * 0.01 * v / (f * f);
    matches_spectrum(profile, 1.0 / interval, theory, 2.0, 40.0);
}

/// The quarter-vehicle's two masses integrated in time (RK4, 20 µs) under r = sin ωt: the
/// sprung mass's steady amplitude against |H(f)|.
#[test]
fn the_quarter_vehicle_matches_its_frequency_response() {
    let q = road().quarter;
    let QuarterCar {
        sprung_mass_kg: ms,
        unsprung_mass_kg: mu,
        tyre_stiffness_n_m: kt,
        suspension_stiffness_n_m: ks,
        suspension_damping_n_s_m: cs,
    } = q;
    for f in [0.7, 1.6, 4.0, 10.9, 25.0] {
        let w = 2.0 * PI * f;
        let rates = |t: f64, y: [f64; 4]| {
            let [zs, vs, zu, vu] = y;
            let r = (w * t).sin();
            let fs = ks * (zs - zu) + cs * (vs - vu);
            [vs, -fs / ms, vu, (fs - kt * (zu - r)) / mu]
        };
        let h = 2e-5;
        let mut y = [0.0; 4];
        let mut t = 0.0;
        let settle = 12.0;
        let mut peak: f64 = 0.0;
        while t < settle + 4.0 {
            let k1 = rates(t, y);
            let k2 = rates(t + h / 2.0, std::array::from_fn(|i| y[i] + h / 2.0 * k1[i]));
            let k3 = rates(t + h / 2.0, std::array::from_fn(|i| y[i] + h / 2.0 * k2[i]));
            let k4 = rates(t + h, std::array::from_fn(|i| y[i] + h * k3[i]));
            for i in 0..4 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
            if t > settle {
                peak = peak.max(y[0].abs());
            }
        }
        let gain = q.response(f).norm();
        assert!(
            (peak - gain).abs() < 2e-3 * gain + 1e-6,
            "{f} Hz: simulated {peak}, |H| = {gain}"
        );
    }
}

/// Kind `vehicle` with the powertrain locked to the frame (mounts a thousand times stiffer
/// than the road's modes can feel) is the truck `road` assumes: the default frame keeps the
/// corners' mass, centre and inertia, and a rigid frame with a dynamic index of 1 moves as
/// the least-squares plane through four independent quarter-vehicles. So its integrated
/// frame must follow the `road` kind's, computed in the frequency domain from the same road
/// (the same seed draws the same profiles), once the start from rest has died away.
#[test]
fn the_vehicle_with_the_powertrain_locked_moves_as_the_road_kinds_frame() {
    let steps = 100_000; // 10 s
    let sets = |kind: &str| {
        vec![
            format!("excitation.frame.kind=\"{kind}\""),
            "mounts.c1=1e10".into(),
            "mounts.c2=0".into(),
            "mounts.c3=0".into(),
            "engine.enabled=false".into(),
            "torque.enabled=false".into(),
            "spectral.enabled=false".into(),
            format!("solver.steps={steps}"),
        ]
    };
    let frame = |kind: &str| {
        let sets = sets(kind);
        let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
        let options = JobOptions {
            trace_every: Some(10),
            curves: false,
        };
        let r = job::simulate(&model(&refs), 11, options);
        assert!(r.is_ok(), "{kind}");
        r.trace.expect("a trace").columns
    };
    let (road, vehicle) = (frame("road"), frame("vehicle"));
    // From 4 s on: the slowest mode (1.63 Hz, ζ = 0.17) has decayed by e⁻⁷ by then. Each
    // kind starts its signals at 0 in its own way (`road` takes off the frame's first value,
    // `vehicle` each contact's), which leaves constant offsets apart: means are taken off.
    let from = 4_000;
    let centred = |x: &[f64]| {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| v - mean).collect::<Vec<f64>>()
    };
    for (column, name) in [(9, "z0"), (10, "roll0"), (11, "pitch0")] {
        let (a, b) = (
            &centred(&road[column][from..]),
            &centred(&vehicle[column][from..]),
        );
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        let diff =
            (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        eprintln!("{name}: RMS {rms:.4e}, RMS difference {diff:.2e}");
        assert!(rms > 0.0);
        // The mounts are stiff, not rigid: the difference is small, not zero.
        assert!(
            diff < 3e-4 * rms,
            "{name}: {diff:e} against an RMS of {rms:e}"
        );
    }
}

/// Coupling the truck in beside `road` left the prescribed frame's numbers where they were:
/// `simulate --json` of two road jobs equals, key by key, what a build from before kind
/// `vehicle` printed (tests/fixtures/road-before-vehicle.json, made by
/// tests/fixtures/make_road_fixture.py). Keys added since are not in the fixture. It was equal
/// bit for bit until schema 7 fused more of the step's multiply-adds, which moved the last
/// digits (1e-14 relative in the heat, up to 1e-11 in a partial coherence's minimum near
/// 2e-8); a change in what the road does would move them by far more than the 1e-9 allowed.
#[test]
fn the_road_kind_is_unchanged_by_the_vehicle_kind() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/road-before-vehicle.json"
    );
    let fixture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for case in fixture.as_array().unwrap() {
        let seed = case["seed"].to_string();
        let mut args = vec![
            "simulate",
            "--json",
            "--preset",
            case["preset"].as_str().unwrap(),
            "--seed",
            &seed,
        ];
        for s in case["set"].as_array().unwrap() {
            args.extend(["--set", s.as_str().unwrap()]);
        }
        let out = common::mountsweep(&args, dir.path());
        assert!(out.status.success(), "{}", common::text(&out.stderr));
        let now: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let before = case["json"].as_object().unwrap();
        assert!(before.len() > 20);
        for (key, value) in before {
            let at = format!("{} seed {seed}: {key}", case["preset"]);
            assert_close(&now[key], value, &at);
        }
    }
}

/// `now` has every key and element `before` has, with the same text, and every number to
/// 1e-9 relative (keys added since are not compared).
fn assert_close(now: &serde_json::Value, before: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (now, before) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(b.abs()),
                "{at}: {a:e}, before {b:e}"
            );
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{at}");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (key, y) in b {
                assert_close(&a[key], y, &format!("{at}.{key}"));
            }
        }
        _ => assert_eq!(now, before, "{at}"),
    }
}

/// The shipped sweeps' first job (the file one reads sweeps/frame-signal.csv) at Δt and at Δt/2: the heat moves by less than 0.1 %.
#[test]
fn synthesised_kinds_converge_in_the_time_step() {
    for sweep in [
        "sweeps/psd.toml",
        "sweeps/road.toml",
        "sweeps/vehicle.toml",
        "sweeps/file.toml",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(sweep);
        let text = std::fs::read_to_string(&path).unwrap();
        // The sweep's first job without spectra, then through the checker at Δt/2 over 2N steps.
        let mut file = SweepFile::parse(&path, &text).unwrap();
        let set = |file: &mut SweepFile, key: &str, value: toml::Value| {
            file.set.push((key.to_string(), value))
        };
        set(&mut file, "spectral.enabled", toml::Value::Boolean(false));
        let plan = Plan::expand(file.clone()).unwrap();
        let spec = plan.job(0);
        let m = plan.model(&spec).unwrap();
        let coarse = job::simulate(&m, spec.seed, JobOptions::default());
        set(&mut file, "solver.dt", toml::Value::Float(m.dt_s() / 2.0));
        let steps = i64::try_from(2 * m.steps()).unwrap();
        set(&mut file, "solver.steps", toml::Value::Integer(steps));
        let m = Plan::expand(file).unwrap().model(&spec).unwrap();
        let fine = job::simulate(&m, spec.seed, JobOptions::default());
        let change = (fine.ledger.heat_j() - coarse.ledger.heat_j()) / coarse.ledger.heat_j();
        assert!(coarse.is_ok() && fine.is_ok());
        eprintln!("{sweep}: heat change at Δt/2 {:+.5} %", 100.0 * change);
        assert!(change.abs() < 1e-3, "{sweep}: {:.4} %", 100.0 * change);
    }
}

/// A CSV signal of `rows` (t, z0) into `dir`.
fn write_signal(dir: &std::path::Path, name: &str, rows: impl Iterator<Item = (f64, f64)>) {
    let mut text = String::from("t_s,z0\n");
    for (t, z) in rows {
        text.push_str(&format!("{t:.6},{z:e}\n"));
    }
    std::fs::write(dir.join(name), text).unwrap();
}

/// A sampled 6 Hz vertical sine, as displacement and as acceleration, against kind `sine`
/// with its exact velocity: the heat within 0.1 %.
#[test]
fn a_measured_sine_gives_the_heat_of_the_sine_kind() {
    let dir = tempfile::tempdir().unwrap();
    let (amp, f, h) = (0.001, 6.0, 5e-4);
    let w = 2.0 * PI * f;
    // 4.0 s: 24 whole cycles, 8001 samples.
    let n = 8001;
    write_signal(
        dir.path(),
        "d.csv",
        (0..n).map(|j| (j as f64 * h, amp * (w * j as f64 * h).sin())),
    );
    write_signal(
        dir.path(),
        "a.csv",
        (0..n - 1).map(|j| (j as f64 * h, -amp * w * w * (w * j as f64 * h).sin())),
    );
    let common = [
        "engine.enabled=false",
        "torque.enabled=false",
        "solver.steps=39000",
        "spectral.enabled=false",
    ];
    let with = |extra: Vec<String>| {
        let mut sets: Vec<String> = common.iter().map(|s| s.to_string()).collect();
        sets.extend(extra);
        let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
        let m = model(&refs);
        job::simulate(&m, 1, JobOptions::default()).ledger.heat_j()
    };
    let sine = with(vec![
        "excitation.frame.kind=\"sine\"".into(),
        format!("excitation.frame.amplitudes=[0, 0, {amp}, 0, 0, 0]"),
        format!("excitation.frame.frequencies_hz=[0, 0, {f}, 0, 0, 0]"),
    ]);
    for (file, quantity) in [("d.csv", "displacement"), ("a.csv", "acceleration")] {
        let path = dir.path().join(file);
        let heat = with(vec![
            "excitation.frame.kind=\"file\"".into(),
            format!(
                "excitation.frame.file.path={:?}",
                path.display().to_string()
            ),
            format!("excitation.frame.file.quantity=\"{quantity}\""),
        ]);
        let change = (heat - sine) / sine;
        eprintln!(
            "{quantity}: heat {heat:.6e} J vs sine {sine:.6e} J ({:+.4} %)",
            100.0 * change
        );
        assert!(change.abs() < 1e-3, "{quantity}: {heat} vs {sine}");
    }
}

/// The firing torque in the time domain (docs/physics.md §12.1): the traced torque of an inline
/// six in a run-up is Σ T_k cos(k φ(t) + φ_k) with φ = ω₀t + (ω₁ − ω₀)t²/(2T), on top of the
/// drive torque (here without modulation), and the six has no free force.
#[test]
fn the_firing_torque_follows_the_crank_through_a_run_up() {
    let model = model(&[
        "engine.cylinders=6",
        "engine.speed_rpm=[800, 2000]",
        "torque.modulation=0",
        "torque.firing_amplitude_nm=600",
        "torque.firing_phase_rad=0.3",
        "torque.harmonics=[[1.5, 100.0]]",
        "solver.steps=20000",
        "spectral.enabled=false",
    ]);
    let options = JobOptions {
        trace_every: Some(7),
        curves: false,
    };
    let r = job::simulate(&model, 3, options);
    let cols = &r.trace.as_ref().unwrap().columns;
    let duration = 20000.0 * 1e-4;
    let (w0, w1) = (2.0 * PI * 800.0 / 60.0, 2.0 * PI * 2000.0 / 60.0);
    let mean = -428.0 * 3.83;
    for (s, &t) in cols[0].iter().enumerate() {
        let phase = w0 * t + (w1 - w0) * t * t / (2.0 * duration);
        let want = mean + 600.0 * (3.0 * phase + 0.3).cos() + 100.0 * (1.5 * phase).cos();
        let got = cols[14][s];
        assert!(
            (got - want).abs() < 1e-9 * 2000.0,
            "t = {t}: {got} vs {want}"
        );
        assert_eq!(cols[13][s], 0.0, "an inline six has no free force");
        // The speed the run is at, linear from 800 to 2000 rpm over the run.
        let rpm = 800.0 + 1200.0 * t / duration;
        assert!(
            (cols[16][s] - rpm).abs() < 1e-9,
            "t = {t}: {} rpm",
            cols[16][s]
        );
    }
}
