//! `orders` against independent oracles: the time-domain steady state of `simulate` for linear
//! Kelvin mounts (its first harmonic extracted here from the trace, its heat from the flux),
//! the modal analysis for where the transmitted force peaks, and the binary end to end.

use mountsweep::job::{self, JobOptions, assemble};
use mountsweep::model::Model;
use mountsweep::physics::mounts::jacobian;
use mountsweep::{OrderReport, OrderRequest, RpmGrid};

mod common;

/// The speed of the comparisons (rpm): the crank turns at 25 Hz, so orders 1.5, 2 and 3 make
/// whole cycles in every 0.08 s, 800 steps of 1e-4 s.
const RPM: f64 = 1500.0;

/// The last part of the run analysed (steps): 4 s, whole cycles of every order compared.
const WINDOW: usize = 40_000;

/// Linear Kelvin mounts (c₂ = c₃ = k₂ = 0) on a still frame, no mean torque, the engine at
/// [`RPM`], run 24 s: the slowest mode of the classic damping decays as e^{−0.74 t}, to 4e-7
/// of its start by the time the window opens.
fn linear(sets: &[&str]) -> Model {
    let mut all = vec![
        "mounts.c2=0",
        "mounts.c3=0",
        "mounts.k2=0",
        "excitation.frame.kind=\"none\"",
        "torque.engine_torque=0",
        "spectral.enabled=false",
        "engine.speed_rpm=1500",
        "solver.steps=240000",
    ];
    all.extend_from_slice(sets);
    common::model("paper-classic", &all)
}

/// The time-domain steady state over the window: per order asked, the peak amplitude of the
/// force each mount passes to the frame per axis and of their sum; and the mean heat flux.
struct Steady {
    mount_force_n: Vec<[[f64; 3]; 4]>,
    frame_force_n: Vec<[f64; 3]>,
    mean_flux_w: f64,
}

/// Runs `model` with every step traced and takes the first harmonic at each of `orders` by a
/// rectangular DFT over [`WINDOW`] (whole cycles): mount forces c₁d + k₁ḋ from the traced q
/// (the frame is still, so Δq = q), ḋ by central differences.
fn steady(model: &Model, orders: &[f64]) -> Steady {
    let options = JobOptions {
        trace_every: Some(1),
        curves: false,
    };
    let r = job::simulate(model, 0, options);
    assert!(r.is_ok(), "the job runs to the end");
    let cols = &r.trace.as_ref().expect("traced").columns;
    let n = cols[0].len();
    let dt = model.dt_s();
    let start = n - WINDOW - 1;
    let mounts = model.mounts();
    let q_at = |s: usize| -> [f64; 6] { std::array::from_fn(|k| cols[1 + k][s]) };
    // Each mount's force along each axis at each sample of the window.
    let mut force: Vec<[[f64; 3]; 4]> = Vec::with_capacity(WINDOW);
    for s in start..start + WINDOW {
        let (q, before, after) = (q_at(s), q_at(s - 1), q_at(s + 1));
        let f = std::array::from_fn(|i| {
            let j = jacobian(mounts[i].position_m);
            std::array::from_fn(|a| {
                let d: f64 = (0..6).map(|k| j[a][k] * q[k]).sum();
                let v: f64 = (0..6)
                    .map(|k| j[a][k] * (after[k] - before[k]))
                    .sum::<f64>()
                    / (2.0 * dt);
                let law = &mounts[i].axes[a];
                law.c1 * d + law.k1 * v
            })
        });
        force.push(f);
    }
    let mut mount_force_n = Vec::new();
    let mut frame_force_n = Vec::new();
    for &order in orders {
        let w = order * 2.0 * std::f64::consts::PI * RPM / 60.0;
        let amplitude = |x: &dyn Fn(usize) -> f64| -> f64 {
            let (mut re, mut im) = (0.0, 0.0);
            for k in 0..WINDOW {
                let t = (start + k) as f64 * dt;
                re += x(k) * (w * t).cos();
                im -= x(k) * (w * t).sin();
            }
            2.0 * (re * re + im * im).sqrt() / WINDOW as f64
        };
        mount_force_n.push(std::array::from_fn(|i| {
            std::array::from_fn(|a| amplitude(&|k| force[k][i][a]))
        }));
        frame_force_n.push(std::array::from_fn(|a| {
            amplitude(&|k| (0..4).map(|i| force[k][i][a]).sum())
        }));
    }
    let flux = &cols[15];
    let mean_flux_w = flux[start..start + WINDOW].iter().sum::<f64>() / WINDOW as f64;
    Steady {
        mount_force_n,
        frame_force_n,
        mean_flux_w,
    }
}

fn at_rpm(model: &Model, grid: &str) -> OrderReport {
    let request = OrderRequest {
        rpm: RpmGrid::parse(grid).unwrap(),
        orders: None,
    };
    mountsweep::orders(model, &request).unwrap()
}

/// Every order's mount and frame forces within 0.5 % of the time domain's (components above
/// 1 % of the largest), and the heat of all orders together within 0.5 % of the mean flux.
fn assert_orders_match_the_time_domain(model: &Model, orders: &[f64]) {
    let report = at_rpm(model, &format!("{RPM}:{RPM}:1"));
    let got: Vec<f64> = report.orders.iter().map(|c| c.order).collect();
    assert_eq!(got, orders, "the orders the model excites");
    let time = steady(model, orders);
    let mut heat_w = 0.0;
    for (o, curve) in report.orders.iter().enumerate() {
        let p = &curve.points[0];
        heat_w += p.power_w;
        let largest = p
            .mount_force_n
            .iter()
            .flatten()
            .fold(0.0f64, |a, b| a.max(*b));
        let pairs = p
            .mount_force_n
            .iter()
            .flatten()
            .zip(time.mount_force_n[o].iter().flatten())
            .chain(p.frame_force_n.iter().zip(&time.frame_force_n[o]));
        let mut compared = 0;
        for (f, t) in pairs {
            if *f > 0.01 * largest {
                compared += 1;
                assert!(
                    (f - t).abs() <= 5e-3 * t,
                    "order {}: orders {f} N, time domain {t} N",
                    curve.order
                );
            } else {
                assert!(
                    *t < 0.02 * largest,
                    "order {}: {t} N where orders has {f}",
                    curve.order
                );
            }
        }
        assert!(
            compared >= 4,
            "order {}: too little to compare",
            curve.order
        );
    }
    assert!(
        (heat_w - time.mean_flux_w).abs() <= 5e-3 * time.mean_flux_w,
        "heat: orders {heat_w} W, time domain {} W",
        time.mean_flux_w
    );
}

/// The paper's inline four: its second-order force and a firing pulsation at the same order
/// 2, at a phase, so the two add as complex amplitudes the way the time domain adds them.
#[test]
fn an_inline_four_equals_the_time_domain_steady_state() {
    let model = linear(&[
        "torque.firing_amplitude_nm=400",
        "torque.firing_phase_rad=0.7",
    ]);
    assert_orders_match_the_time_domain(&model, &[2.0]);
}

/// An inline six has no free force: its firing order 3 and a half order from the table, two
/// orders at once in the time domain, each matched on its own, their heats summed.
#[test]
fn an_inline_six_with_two_torque_orders_equals_the_time_domain_steady_state() {
    let model = linear(&[
        "engine.cylinders=6",
        "torque.firing_amplitude_nm=600",
        "torque.harmonics=[[1.5, 150.0, -0.4]]",
    ]);
    assert!(model.engine().is_none(), "an inline six has no free force");
    assert_orders_match_the_time_domain(&model, &[1.5, 3.0]);
}

/// Lightly damped mounts: the transmitted force of order 2 peaks where 2·n/60 is a natural
/// frequency of the modal analysis, for every mode the order's load excites.
#[test]
fn the_force_peaks_at_the_modal_frequencies() {
    let model = common::model(
        "paper-classic",
        &["mounts.k1=20", "mounts.c2=0", "mounts.c3=0", "mounts.k2=0"],
    );
    let modes = assemble::modes(&model);
    let mut checked = 0;
    for f in modes.frequencies_hz {
        let centre = 60.0 * f / 2.0;
        let grid = format!("{}:{}:2001", centre * 0.995, centre * 1.005);
        let points = &at_rpm(&model, &grid).orders[0].points;
        let force: Vec<f64> = points.iter().map(|p| p.frame_force_total_n).collect();
        let top = (0..force.len())
            .max_by(|&a, &b| force[a].total_cmp(&force[b]))
            .unwrap();
        let edges = force[0].max(force[force.len() - 1]);
        // A mode this load does not move shows no peak of its own in its window.
        if top == 0 || top + 1 == force.len() || force[top] < 3.0 * edges {
            continue;
        }
        checked += 1;
        let rpm = points[top].rpm;
        assert!(
            (rpm - centre).abs() <= 2e-4 * centre,
            "mode at {f} Hz: peak at {rpm} rpm, the modal analysis says {centre} rpm"
        );
    }
    assert!(
        checked >= 2,
        "at least two modes excited by order 2, got {checked}"
    );
}

/// The binary: JSON with the documented fields, CSV with a row per order and speed, and bad
/// input that exits 2 naming the flag.
#[test]
fn the_command_prints_json_csv_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::mountsweep(&["orders", "--rpm", "600:2400:7", "--json"], dir.path());
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["amplitudes"], "peak");
    assert_eq!(j["orders"][0]["order"], 2.0);
    assert_eq!(j["orders"][0]["sources"][0], "inertial_force");
    assert_eq!(j["orders"][0]["points"].as_array().unwrap().len(), 7);
    for key in [
        "rpm",
        "frequency_hz",
        "translation_m",
        "rotation_rad",
        "mount_force_n",
        "frame_force_n",
        "frame_force_total_n",
        "frame_moment_nm",
        "mount_power_w",
        "power_w",
        "force_isolation",
        "moment_isolation",
    ] {
        assert!(!j["orders"][0]["points"][0][key].is_null(), "{key}");
    }
    let sets = [
        "orders",
        "--rpm",
        "600:2400:4",
        "--csv",
        "--set",
        "engine.cylinders=6",
        "--set",
        "torque.harmonics=[[3, 500], [6, 100]]",
    ];
    let out = common::mountsweep(&sets, dir.path());
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let csv = common::text(&out.stdout);
    assert_eq!(csv.lines().count(), 1 + 2 * 4, "{csv}");
    assert!(csv.starts_with("order,rpm,frequency_hz,"));
    // Torque alone applies no force: its force isolation is empty, its moment one is not.
    let first = csv.lines().nth(1).unwrap();
    let cells: Vec<&str> = first.split(',').collect();
    assert_eq!(cells[cells.len() - 2], "", "{first}");
    assert!(
        cells[cells.len() - 1].parse::<f64>().unwrap() > 0.0,
        "{first}"
    );
    for (args, says) in [
        (
            vec!["orders", "--rpm", "900:600:3"],
            "--rpm 900:600:3: HI is below LO",
        ),
        (
            vec!["orders", "--rpm", "600:900:3", "--orders", "3"],
            "the model excites no order 3",
        ),
        (
            vec![
                "orders",
                "--rpm",
                "600:900:3",
                "--set",
                "engine.cylinders=5",
            ],
            "`engine.cylinders`: expected 4 or 6",
        ),
        (
            vec![
                "orders",
                "--rpm",
                "600:900:3",
                "--set",
                "torque.harmonics=[[0, 5]]",
            ],
            "`torque.harmonics`: row 1: expected an order > 0",
        ),
        (
            vec![
                "orders",
                "--rpm",
                "600:900:3",
                "--set",
                "engine.enabled=false",
            ],
            "the model excites no engine order",
        ),
    ] {
        let out = common::mountsweep(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = common::text(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}

/// K*(ω) of the hydraulic mount written out (docs/physics.md §11, decoupler locked):
/// k_r + iωb_r + A_p² iωZ/(1 + iωC₁Z), Z = iωI_t + R_t + 1/(iωC₂), as (re, im).
#[allow(clippy::too_many_arguments)]
fn hydraulic_k(
    w: f64,
    kr: f64,
    br: f64,
    ap: f64,
    c1: f64,
    c2: f64,
    it: f64,
    rt: f64,
) -> (f64, f64) {
    let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
    let div = |(a, b): (f64, f64), (c, d): (f64, f64)| {
        let n = c * c + d * d;
        ((a * c + b * d) / n, (b * c - a * d) / n)
    };
    // 1/(iωC₂) = −i/(ωC₂).
    let z = (rt, w * it - 1.0 / (w * c2));
    let iwz = mul((0.0, w), z);
    let ratio = div(iwz, (1.0 - w * c1 * z.1, w * c1 * z.0));
    (kr + ap * ap * ratio.0, w * br + ap * ap * ratio.1)
}

/// A hydraulic mount enters `orders` by its exact K*: at one speed, the response of
/// `truck-hydraulic` equals that of Kelvin mounts whose vertical c₁ and k₁ are Re K* and
/// Im K*/ω of the closed form there.
#[test]
fn a_hydraulic_mount_answers_an_order_with_its_closed_form_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let rpm = 1290.0;
    let w = 2.0 * std::f64::consts::PI * 2.0 * rpm / 60.0;
    // The preset's values (docs/physics.md §11): the paper's rubber, A_p = 5e-3 m²,
    // C₁ = A_p²/c₁, C₂ = 2e-9 m⁵/N, I_t = 7.96e6 kg/m⁴, R_t = 4.2e8 N s/m⁵.
    let ap = 5e-3;
    let (re, im) = hydraulic_k(w, 1.2e6, 620.0, ap, ap * ap / 1.2e6, 2e-9, 7.96e6, 4.2e8);
    let speed = format!("{rpm}:{rpm}:1");
    let args = |extra: &[String]| {
        let mut a: Vec<String> = ["orders", "--rpm", &speed, "--orders", "2", "--json"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend_from_slice(extra);
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let out = common::mountsweep(&a, dir.path());
        assert!(out.status.success(), "{}", common::text(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (
            j["orders"][0]["points"][0].clone(),
            common::text(&out.stderr).to_string(),
        )
    };
    let (hydraulic, notes) = run(args(&["--preset".into(), "truck-hydraulic".into()]));
    assert!(
        notes.contains("mount 1 hydraulic"),
        "the kind is said: {notes}"
    );
    let (kelvin, _) = run(args(&[
        "--set".into(),
        format!("mounts.z.c1={re}"),
        "--set".into(),
        format!("mounts.z.k1={}", im / w),
    ]));
    let close = |a: &serde_json::Value, b: &serde_json::Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1e-30),
            "{what}: {a} vs {b}"
        );
    };
    for m in 0..4 {
        for axis in 0..3 {
            close(
                &hydraulic["mount_force_n"][m][axis],
                &kelvin["mount_force_n"][m][axis],
                &format!("mount {} axis {axis}", m + 1),
            );
        }
    }
    close(&hydraulic["power_w"], &kelvin["power_w"], "power");
    close(
        &hydraulic["translation_m"][2],
        &kelvin["translation_m"][2],
        "bounce",
    );
    // And it differs from the rubber alone: at 43 Hz the fluid about doubles the stiffness,
    // and so the force the mount passes on.
    let (rubber, _) = run(args(&[]));
    let (h, r) = (
        hydraulic["mount_force_n"][0][2].as_f64().unwrap(),
        rubber["mount_force_n"][0][2].as_f64().unwrap(),
    );
    assert!(h > 1.5 * r, "{h} N vs the rubber's {r} N");
}
