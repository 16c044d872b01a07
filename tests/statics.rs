//! The static position and the stops (docs/physics.md §13) against closed forms written here:
//! the sag under the weight (linear, and the exact root of the nonlinear law), the roll under
//! the mean drive torque, the bounce frequency at the operating point; and the energy balance
//! with statics and stops, at the integrator's order.

use mountsweep::job::{self, JobOptions, JobResult, Status};
use mountsweep::model::Model;

mod common;
use common::model;

const MASS_KG: f64 = 1680.0;
const G: f64 = 9.80665;
const C1: f64 = 1.2e6;
const C2: f64 = 2.5e5;
const C3: f64 = 6.0e4;
/// The mean drive torque Mₑ i₀ i_m (N m).
const TORQUE_NM: f64 = 428.0 * 3.83;

fn position(sets: &[&str]) -> [f64; 6] {
    model("paper-classic", sets)
        .statics()
        .expect("a static position")
        .q
}

/// The mount law's elastic force and stiffness.
fn law(d: f64) -> (f64, f64) {
    (
        C1 * d + C2 * d * d + C3 * d * d * d,
        C1 + 2.0 * C2 * d + 3.0 * C3 * d * d,
    )
}

/// The root of 4 f(d) = −M g by bisection on [−1 cm, 0], where f is increasing.
fn sag_root() -> f64 {
    let (mut lo, mut hi) = (-0.01, 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 4.0 * law(mid).0 + MASS_KG * G > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// The preset's four equal mounts, symmetric about C in x and y, sag straight down: z_s is
/// M g / Σ c₁,z = 3.43 mm for the linear law, and for the nonlinear one the root of
/// 4 (c₁d + c₂d² + c₃d³) = −M g, which c₂ deepens by about c₂|d|/c₁ = 7e-4 of it.
#[test]
fn the_sag_is_the_weight_over_the_vertical_rates() {
    let linear = position(&["statics.gravity=true", "mounts.c2=0", "mounts.c3=0"]);
    let closed = -MASS_KG * G / (4.0 * C1);
    assert!(close(linear[2], closed, 1e-12), "{linear:?} vs {closed}");
    assert!((closed * 1e3 + 3.43).abs() < 5e-3, "{closed}");
    for k in [0, 1, 3, 4, 5] {
        assert!(linear[k].abs() < 1e-15, "{linear:?}");
    }

    let nonlinear = position(&["statics.gravity=true"]);
    let root = sag_root();
    assert!(
        close(nonlinear[2], root, 1e-12),
        "{} vs {root}",
        nonlinear[2]
    );
    // One Newton step of the scalar law from the linear sag: what c₂ and c₃ change, to first
    // order in them.
    let (f, k) = law(closed);
    let first_order = closed - (4.0 * f + MASS_KG * G) / (4.0 * k);
    assert!(close(root, first_order, 1e-6), "{root} vs {first_order}");
    let deeper = root / closed - 1.0;
    assert!((6.5e-4..7.5e-4).contains(&deeper), "{deeper}");
}

/// Under the mean drive torque T about x the mounts' lateral rates c₁ at height c couple roll
/// and y: y_s = −c φ_s, and the body rolls about the mounts' plane, φ_s = −T / (4 c₁ b²)
/// = 2.13 mrad, where T / K_φφ about C (K_φφ = 4c₁(b² + c²)) would say 2.01 mrad.
#[test]
fn the_roll_under_the_mean_torque_is_the_torque_over_the_roll_rate() {
    let (b, c) = (0.4, 0.1);
    let q = position(&["statics.torque=\"mean\"", "mounts.c2=0", "mounts.c3=0"]);
    let roll = -TORQUE_NM / (4.0 * C1 * b * b);
    assert!(close(q[3], roll, 1e-12), "{q:?} vs {roll}");
    assert!(close(q[1], -c * roll, 1e-12), "{q:?}");
    let about_c = TORQUE_NM / (4.0 * C1 * (b * b + c * c));
    assert!((about_c * 1e3 - 2.0).abs() < 0.01, "{about_c}");
    assert!(close(-roll / about_c, (b * b + c * c) / (b * b), 1e-12));
    // Mounts at C's height: no coupling, the roll is T / K_φφ.
    let flat = "mounts.positions=[[0.5,0.4,0],[0.5,-0.4,0],[-0.5,0.4,0],[-0.5,-0.4,0]]";
    let q = position(&[
        "statics.torque=\"mean\"",
        "mounts.c2=0",
        "mounts.c3=0",
        flat,
    ]);
    assert!(close(q[3], roll, 1e-12) && q[1].abs() < 1e-15, "{q:?}");

    // With the weight too and the nonlinear law, the vertical rates are those at the sag,
    // f'(d₀) = c₁ + 2c₂d₀ + 3c₃d₀²; the roll's own nonlinearity is of order c₃(bφ)²/c₁.
    let q = position(&["statics.gravity=true", "statics.torque=\"mean\""]);
    let (_, k_sag) = law(sag_root());
    let roll = -TORQUE_NM / (4.0 * k_sag * b * b);
    assert!(close(q[3], roll, 1e-6), "{} vs {roll}", q[3]);
    assert!(close(q[2], sag_root(), 1e-4), "{} vs {}", q[2], sag_root());
}

/// The modes are linearised at the static position: the bounce mode of the symmetric layout is
/// √(4 f'(d_s) / M) / 2π with the stiffness at the sag, not c₁'s.
#[test]
fn the_modes_are_those_at_the_static_position() {
    let r = job::simulate(
        &model(
            "paper-classic",
            &[
                "statics.gravity=true",
                "solver.steps=100",
                "spectral.enabled=false",
            ],
        ),
        1,
        JobOptions::default(),
    );
    let (_, k) = law(sag_root());
    let bounce = (4.0 * k / MASS_KG).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(
        close(r.modes.vertical_hz(), bounce, 1e-12),
        "{}",
        r.modes.vertical_hz()
    );
    let unloaded = (4.0 * C1 / MASS_KG).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(r.modes.vertical_hz() < unloaded - 1e-4);
    let at = r.modes.statics.expect("the static position");
    for m in &at.mounts {
        assert!(close(m.force_n[2], -MASS_KG * G / 4.0, 1e-12), "{m:?}");
    }
}

/// A still frame and no loads: the powertrain stays at its static position exactly, the
/// weight carried by the static forces.
#[test]
fn at_rest_the_powertrain_stays_where_it_rests() {
    let m = model(
        "paper-classic",
        &[
            "statics.gravity=true",
            "excitation.frame.kind=\"none\"",
            "engine.enabled=false",
            "torque.enabled=false",
            "solver.steps=2000",
            "spectral.enabled=false",
        ],
    );
    let r = job::simulate(&m, 1, JobOptions::default());
    assert_eq!(r.status, Status::Ok);
    assert_eq!(r.ledger.work_j, 0.0);
    assert_eq!(r.motion.deformation_peak_m(), [0.0; 3]);
}

fn run(m: &Model) -> JobResult {
    job::simulate(m, 3, JobOptions::default())
}

/// (Σ inputs' work − kinetic energy − A(T)) / (kinetic energy + A(T)), for one 4 s run at step
/// `dt`, and the run.
fn balance(sets: &[&str], dt: f64) -> (f64, JobResult) {
    let steps = (4.0 / dt).round() as u64;
    let mut all: Vec<String> = vec![
        format!("solver.dt={dt:e}"),
        format!("solver.steps={steps}"),
        "spectral.enabled=false".into(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    let r = run(&model("paper-classic", &refs));
    assert_eq!(r.status, Status::Ok, "{sets:?}");
    let inputs: f64 = r.ledger.input_work_j().iter().sum();
    let held = r.energy.kinetic_j + r.ledger.work_j;
    // A(T) is the heat and the elastic energy above the static position, stops included.
    let stored = r.ledger.work_j - r.ledger.heat_j();
    let elastic = r.energy.elastic_j;
    assert!(
        (stored - elastic).abs() < 1e-6 * r.ledger.heat_j(),
        "{stored} vs {elastic}"
    );
    ((inputs - held) / held.abs(), r)
}

/// With the weight, the held torque and stops that are hit, the inputs' work still equals the
/// kinetic energy plus A(T) at the integrator's order: the residual falls by about 16 each time
/// Δt halves (at Δt = 1e-4 s the contacts are resolved by a few steps only, so the order is
/// judged from 5e-5 s to 2.5e-5 s), and its extrapolation to Δt → 0 vanishes. The stops'
/// smoothing keeps RK4's order through every contact.
#[test]
fn the_balance_closes_with_statics_and_stops_at_the_integrators_order() {
    let cases: [(&str, Vec<&str>); 2] = [
        (
            "sine",
            vec![
                "excitation.frame.kind=\"sine\"",
                "excitation.frame.amplitudes=[1e-3, 2e-3, 3e-3, 1e-3, 2e-3, 1e-3]",
                "excitation.frame.frequencies_hz=[7, 9.5, 11, 13, 17, 23]",
            ],
        ),
        (
            "psd",
            vec![
                "excitation.frame.kind=\"psd\"",
                "excitation.frame.psd.z0=[[0.5, 2.0], [100.0, 2.0]]",
            ],
        ),
    ];
    let layout = [
        "statics.gravity=true",
        "statics.torque=\"mean\"",
        "mounts.1.angles_deg=[30, 0, 0]",
        "mounts.2.angles_deg=[-30, 0, 0]",
        "mounts.gap_m=0.003",
        "mounts.stop_c1=4e6",
        "mounts.stop_k1=3000",
        "mounts.3.x.gap_m=0",
    ];
    for (kind, mut sets) in cases {
        sets.extend(layout);
        let (coarse, r) = balance(&sets, 1e-4);
        let (mid, _) = balance(&sets, 5e-5);
        let (fine, _) = balance(&sets, 2.5e-5);
        let limit = (16.0 * fine - mid) / 15.0;
        let frac = r.snub.as_ref().expect("stops").time_frac();
        eprintln!(
            "{kind}: relative residual {coarse:.2e} at Δt = 1e-4 s, {mid:.2e} at 5e-5 s, \
             {fine:.2e} at 2.5e-5 s (ratios {:.1}, {:.1}), {limit:.1e} extrapolated; in \
             contact {frac:?}",
            coarse / mid,
            mid / fine
        );
        assert!(
            frac.iter()
                .all(|f| f.is_some_and(|f| (0.01..0.9).contains(&f))),
            "{frac:?}"
        );
        assert!(coarse.abs() < 1e-7, "{kind}: {coarse:e}");
        assert!(
            limit.abs() < 1e-9_f64.max(5e-3 * mid.abs()),
            "{kind}: {limit:e}"
        );
        assert!(
            (13.0..19.0).contains(&(mid / fine)),
            "{kind}: {mid:e} → {fine:e} is not the integrator's error"
        );
        assert!(r.warnings.iter().any(|w| w.contains("a stop was hit")));
    }
}

/// A stop far beyond the motion is never touched: the run is the run without it, bit for
/// bit, but for the stop's own columns.
#[test]
fn a_stop_never_touched_changes_nothing() {
    let base = [
        "solver.steps=20000",
        "excitation.frame.sample_interval=1e-3",
    ];
    let plain = run(&model("paper-classic", &base));
    let mut sets = base.to_vec();
    sets.extend([
        "mounts.gap_m=0.2",
        "mounts.stop_c1=1e7",
        "mounts.stop_k1=100",
    ]);
    let stopped = run(&model("paper-classic", &sets));
    assert_eq!(plain.ledger, stopped.ledger);
    assert_eq!(plain.flux, stopped.flux);
    let snub = stopped.snub.expect("stops");
    assert_eq!(snub.time_frac(), [Some(0.0); 4]);
    assert_eq!(snub.force_peak_n(), [Some(0.0); 4]);
    assert!(plain.snub.is_none());
}
