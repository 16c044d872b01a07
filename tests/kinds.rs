//! Mount kinds on the simulated dynamic-stiffness rig (docs/physics.md §11), against closed
//! forms written out here from the equations, not taken from the library: the linear hydraulic
//! mount's K*(ω) and its invariants, the decoupler's two regimes, the Maxwell rubber's K* and
//! its fitted loss factor, and the work per cycle π X² Im K*. Then `characterize` and the
//! refusal of time-domain jobs on other kinds, through the binary.

mod common;

use std::f64::consts::PI;

use common::{mountsweep, text};
use mountsweep::physics::kinds::rig::{Point, test_point};
use mountsweep::physics::kinds::{AxisElement, Branch, Decoupler, Hydraulic, Maxwell};
use mountsweep::physics::mounts::KelvinLaw;

/// A complex number as (re, im), so that the closed forms here need nothing of the library.
#[derive(Clone, Copy, Debug)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let n = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / n,
            (self.1 * o.0 - self.0 * o.1) / n,
        )
    }
    fn norm(self) -> f64 {
        self.0.hypot(self.1)
    }
    fn angle_deg(self) -> f64 {
        self.1.atan2(self.0).to_degrees()
    }
}

const KR: f64 = 1.2e6;
const BR: f64 = 620.0;
const AP: f64 = 5e-3;
const C2: f64 = 2e-9;
const IT: f64 = 7.96e6;

fn c1() -> f64 {
    AP * AP / KR
}

fn linear_rubber() -> KelvinLaw {
    KelvinLaw {
        c1: KR,
        c2: 0.0,
        c3: 0.0,
        k1: BR,
        k2: 0.0,
    }
}

/// The linear hydraulic mount: R_q = 0, no decoupler.
fn linear_hydraulic(track_resistance: f64) -> Hydraulic {
    Hydraulic {
        rubber: linear_rubber(),
        piston_area: AP,
        upper_compliance: c1(),
        lower_compliance: C2,
        track_inertia: IT,
        track_resistance,
        track_resistance_quadratic: 0.0,
        decoupler: None,
    }
}

/// K* = k_r + iωb_r + A_p² iωZ/(1 + iωC₁Z), Z = iωI_t + R_t + 1/(iωC₂), with the track's
/// impedance `between` (a decoupler beside it changes it).
fn hydraulic_closed_form(f: f64, between: C) -> C {
    let w = 2.0 * PI * f;
    let iw = C(0.0, w);
    let z = between.add(C(1.0, 0.0).div(iw.mul(C(C2, 0.0))));
    let fluid = C(AP * AP, 0.0)
        .mul(iw)
        .mul(z)
        .div(C(1.0, 0.0).add(iw.mul(C(c1(), 0.0)).mul(z)));
    C(KR, w * BR).add(fluid)
}

fn track(f: f64, r: f64) -> C {
    C(r, 2.0 * PI * f * IT)
}

fn point(e: &AxisElement, f: f64, x: f64) -> Point {
    test_point(e, 0.0, f, x)
}

fn frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

#[test]
fn the_linear_hydraulic_mount_reproduces_its_closed_form_over_1_to_200_hz() {
    let r = 4.2e8;
    let e = AxisElement::Hydraulic(linear_hydraulic(r));
    for f in frequencies(1.0, 200.0, 30) {
        let p = point(&e, f, 1e-3);
        let k = hydraulic_closed_form(f, track(f, r));
        assert!(
            (p.stiffness_n_m / k.norm() - 1.0).abs() < 1e-3,
            "{f} Hz: |K*| {} against {}",
            p.stiffness_n_m,
            k.norm()
        );
        assert!(
            (p.loss_angle_deg - k.angle_deg()).abs() < 0.1,
            "{f} Hz: {}° against {}°",
            p.loss_angle_deg,
            k.angle_deg()
        );
        // The work per cycle of a linear element: π X² Im K*, and all of it heat.
        let work = PI * 1e-6 * k.1;
        assert!((p.energy_per_cycle_j / work - 1.0).abs() < 1e-3, "{f} Hz");
        assert!((p.heat_per_cycle_j / work - 1.0).abs() < 1e-3, "{f} Hz");
    }
}

#[test]
fn the_hydraulic_invariants_hold_static_high_frequency_and_track_resonance() {
    // By hand: K(0) = k_r + A_p²/(C₁+C₂), K(∞) = k_r + A_p²/C₁ (without the rubber's damping).
    let k0 = KR + AP * AP / (c1() + C2);
    let kinf = KR + AP * AP / c1();
    let mut h = linear_hydraulic(4.2e8);
    h.rubber.k1 = 0.0;
    let e = AxisElement::Hydraulic(h);
    let slow = point(&e, 0.01, 1e-3);
    assert!(
        (slow.stiffness_n_m / k0 - 1.0).abs() < 1e-3,
        "{slow:?} {k0}"
    );
    let fast = point(&e, 3000.0, 1e-4);
    assert!(
        (fast.stiffness_n_m / kinf - 1.0).abs() < 1e-3,
        "{fast:?} {kinf}"
    );
    // A lightly damped track: |K*| peaks at ω² = (C₁+C₂)/(I_t C₁ C₂).
    let resonance = ((c1() + C2) / (IT * c1() * C2)).sqrt() / (2.0 * PI);
    let e = AxisElement::Hydraulic(linear_hydraulic(2e7));
    let scan = frequencies(0.8 * resonance, 1.2 * resonance, 81);
    let peak = scan
        .iter()
        .map(|&f| (point(&e, f, 1e-3).stiffness_n_m, f))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let spacing = (1.2f64 / 0.8).powf(1.0 / 80.0);
    assert!(
        (peak.1 / resonance).ln().abs() <= spacing.ln() * 1.01,
        "peak at {} Hz, resonance {resonance} Hz",
        peak.1
    );
}

/// The truck-hydraulic preset's decoupler on the linear mount.
fn with_decoupler() -> Hydraulic {
    let mut h = linear_hydraulic(4.2e8);
    h.decoupler = Some(Decoupler {
        gap_volume: 5e-7,
        inertia: 1e4,
        resistance: 8.8e6,
        stop_stiffness: 100.0 / c1(),
        stop_width: 5e-8,
    });
    h
}

#[test]
fn the_decoupler_softens_small_amplitudes_and_locks_at_large_ones() {
    let e = AxisElement::Hydraulic(with_decoupler());
    for f in [10.0, 20.0, 43.0] {
        let small = point(&e, f, 5e-5);
        let large = point(&e, f, 2e-3);
        let locked = hydraulic_closed_form(f, track(f, 4.2e8));
        // Free: the plate's path iωI_d + R_d beside the track's.
        let plate = C(8.8e6, 2.0 * PI * f * 1e4);
        let t = track(f, 4.2e8);
        let free = hydraulic_closed_form(f, t.mul(plate).div(t.add(plate)));
        assert!(
            small.stiffness_n_m < 0.75 * large.stiffness_n_m,
            "{f} Hz: {small:?} {large:?}"
        );
        assert!(
            (small.stiffness_n_m / free.norm() - 1.0).abs() < 1e-3,
            "{f} Hz: {} against the free decoupler's {}",
            small.stiffness_n_m,
            free.norm()
        );
        assert!(
            (large.stiffness_n_m / locked.norm() - 1.0).abs() < 0.1,
            "{f} Hz: {} against the locked decoupler's {}",
            large.stiffness_n_m,
            locked.norm()
        );
        // Nonlinear, yet settled: the work per cycle is the heat per cycle.
        assert!(
            (large.energy_per_cycle_j / large.heat_per_cycle_j - 1.0).abs() < 1e-3,
            "{f} Hz: {large:?}"
        );
    }
}

#[test]
fn a_maxwell_mount_has_its_closed_form_and_its_fitted_loss_factor() {
    let branches = [
        Branch {
            stiffness_n_m: 2e5,
            tau_s: 0.08,
        },
        Branch {
            stiffness_n_m: 1.5e5,
            tau_s: 0.011,
        },
        Branch {
            stiffness_n_m: 2.5e5,
            tau_s: 0.0016,
        },
    ];
    let e = AxisElement::Maxwell(Maxwell::new(linear_rubber(), &branches));
    for f in frequencies(1.0, 200.0, 12) {
        let w = 2.0 * PI * f;
        let mut k = C(KR, w * BR);
        for b in &branches {
            let iwt = C(0.0, w * b.tau_s);
            k = k.add(C(b.stiffness_n_m, 0.0).mul(iwt).div(C(1.0, 0.0).add(iwt)));
        }
        let p = point(&e, f, 1e-3);
        assert!((p.stiffness_n_m / k.norm() - 1.0).abs() < 1e-4, "{f} Hz");
        assert!((p.loss_angle_deg - k.angle_deg()).abs() < 0.01, "{f} Hz");
        assert!((p.energy_per_cycle_j / (PI * 1e-6 * k.1) - 1.0).abs() < 1e-4);
    }
    // The truck-rubber preset: tan of the loss angle within ±10 % of 0.1 over 2–100 Hz, on the
    // rig.
    let model = common::model("truck-rubber", &["mounts.c2=0", "mounts.c3=0"]);
    for axis in [0, 2] {
        let e = &model.elements(0).axes[axis];
        for f in frequencies(2.0, 100.0, 15) {
            let eta = point(e, f, 1e-3).loss_angle_deg.to_radians().tan();
            assert!(
                (eta / 0.1 - 1.0).abs() < 0.1,
                "axis {axis}, {f} Hz: η {eta}"
            );
        }
    }
}

#[test]
fn a_kelvin_mount_is_c1_plus_i_omega_k1_and_its_work_pi_x2_im_k() {
    let e = AxisElement::Kelvin(linear_rubber());
    for f in [1.0, 8.5, 43.0, 200.0] {
        let p = point(&e, f, 2e-3);
        let w = 2.0 * PI * f;
        assert!((p.stiffness_n_m / KR.hypot(w * BR) - 1.0).abs() < 1e-9);
        assert!((p.energy_per_cycle_j / (PI * 4e-6 * w * BR) - 1.0).abs() < 1e-9);
    }
}

fn json(args: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let out = mountsweep(args, dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn characterize_prints_the_points_and_the_exact_k_for_a_linear_mount() {
    let v = json(&[
        "characterize",
        "--preset",
        "truck-hydraulic",
        "--mount",
        "2",
        "--freq-hz",
        "5:40:4",
        "--amplitude-m",
        "1e-4,1e-3",
        "--json",
    ]);
    assert_eq!(v["mount"], 2);
    assert_eq!(v["axis"], "z");
    assert_eq!(v["kind"], "hydraulic");
    assert_eq!(v["linear"], false);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 8);
    assert_eq!(points[0]["frequency_hz"], 5.0);
    assert!((points[3]["frequency_hz"].as_f64().unwrap() - 40.0).abs() < 1e-12);
    assert_eq!(points[4]["amplitude_m"], 1e-3);
    assert!(points[0].get("exact_stiffness_n_m").is_none());
    // The rubber across the hydraulic mount, linear: the exact K* beside.
    let v = json(&[
        "characterize",
        "--preset",
        "truck-hydraulic",
        "--mount",
        "1",
        "--axis",
        "x",
        "--set",
        "mounts.c2=0",
        "--set",
        "mounts.c3=0",
        "--set",
        "mounts.k2=0",
        "--freq-hz",
        "10",
        "--amplitude-m",
        "1e-3",
        "--json",
    ]);
    assert_eq!(v["kind"], "kelvin");
    let p = &v["points"][0];
    let (got, exact) = (
        p["stiffness_n_m"].as_f64().unwrap(),
        p["exact_stiffness_n_m"].as_f64().unwrap(),
    );
    assert!((got / exact - 1.0).abs() < 1e-9);
    assert!((exact - KR.hypot(2.0 * PI * 10.0 * BR)).abs() < 1e-6);
}

#[test]
fn characterize_csv_has_a_header_and_a_row_a_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = mountsweep(
        &[
            "characterize",
            "--preset",
            "truck-rubber",
            "--mount",
            "3",
            "--freq-hz",
            "2,20",
            "--amplitude-m",
            "1e-3",
            "--csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = text(&out.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "frequency_hz,amplitude_m,stiffness_n_m,loss_angle_deg,energy_per_cycle_j"
    );
    assert_eq!(lines.len(), 3);
    assert!(lines[2].starts_with("20,0.001,"));
}

/// Exit status 2, every needle on stderr, nothing on stdout or in the folder.
fn assert_refused(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = mountsweep(args, dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in\n{err}");
    }
    assert!(out.stdout.is_empty(), "{args:?}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "{args:?}"
    );
}

#[test]
fn characterize_refuses_bad_input_naming_it() {
    let base = ["characterize", "--preset", "truck-hydraulic"];
    let with =
        |more: &[&'static str]| -> Vec<&'static str> { base.iter().chain(more).copied().collect() };
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (with(&["--mount", "5"]), vec!["--mount"]),
        (with(&[]), vec!["--mount"]),
        (
            with(&["--mount", "1", "--freq-hz", "0"]),
            vec!["--freq-hz", "`0`"],
        ),
        (
            with(&["--mount", "1", "--freq-hz", "10:1:5"]),
            vec!["--freq-hz", "above"],
        ),
        (
            with(&["--mount", "1", "--freq-hz", "1:10:x"]),
            vec!["--freq-hz", "`x`"],
        ),
        (
            with(&["--mount", "1", "--amplitude-m", "-1e-3"]),
            vec!["--amplitude-m"],
        ),
        (with(&["--mount", "1", "--axis", "w"]), vec!["--axis"]),
        (
            with(&[
                "--mount",
                "1",
                "--set",
                "mounts.hydraulic.piston_area_m2=-1",
            ]),
            vec!["`mounts.hydraulic.piston_area_m2`", "> 0"],
        ),
        (
            with(&["--mount", "1", "--set", "mounts.2.kind=rubber"]),
            vec!["mounts.2.kind", "rubber", "kelvin"],
        ),
        (
            with(&[
                "--mount",
                "1",
                "--set",
                "mounts.1.hydraulic.track_inertia=1",
            ]),
            vec!["unknown key", "mounts.1.hydraulic.track_inertia_kg_m4"],
        ),
        (
            with(&[
                "--mount",
                "1",
                "--plot",
                "pictures",
                "--set",
                "mounts.k1=-1",
            ]),
            vec!["`mounts.k1`"],
        ),
    ];
    for (args, needles) in cases {
        assert_refused(&args, &needles);
    }
}

#[test]
fn time_domain_jobs_refuse_other_kinds_rather_than_run_them_as_kelvin() {
    assert_refused(
        &["simulate", "--preset", "truck-hydraulic"],
        &[
            "preset `truck-hydraulic`: `mounts.kind`: kind hydraulic is supported by \
             characterize; time-domain jobs on it are not yet",
        ],
    );
    assert_refused(
        &[
            "simulate",
            "--set",
            "mounts.3.kind=maxwell",
            "--set",
            "mounts.3.loss_factor=0.1",
            "--set",
            "mounts.k1=0",
        ],
        &[
            "--set mounts.3.kind=maxwell: `mounts.3.kind`: kind maxwell is supported by characterize",
        ],
    );
    // A sweep on such a base is refused before anything runs.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "base = \"truck-rubber\"\n[[axis]]\nkey = \"mounts.c1\"\nvalues = [1e6, 2e6]\n",
    )
    .unwrap();
    let out = mountsweep(&["run", "s.toml", "--out", "t.parquet"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("kind maxwell is supported by characterize"),
        "{err}"
    );
    assert!(!dir.path().join("t.parquet").exists());
}

#[test]
fn a_printed_truck_preset_reads_back_to_the_same_mount() {
    let dir = tempfile::tempdir().unwrap();
    for preset in ["truck-hydraulic", "truck-rubber"] {
        let printed = mountsweep(
            &["simulate", "--preset", preset, "--print-model"],
            dir.path(),
        );
        assert!(printed.status.success(), "{}", text(&printed.stderr));
        let file = dir.path().join(format!("{preset}.toml"));
        std::fs::write(&file, &printed.stdout).unwrap();
        let test = [
            "characterize",
            "--mount",
            "4",
            "--freq-hz",
            "9",
            "--amplitude-m",
            "1e-3",
        ];
        let from_file = mountsweep(
            &[&test[..], &["--model", file.to_str().unwrap()]].concat(),
            dir.path(),
        );
        let from_preset = mountsweep(&[&test[..], &["--preset", preset]].concat(), dir.path());
        assert!(from_file.status.success(), "{}", text(&from_file.stderr));
        // The table's first line names the model; the numbers are the same.
        let numbers = |o: &std::process::Output| {
            text(&o.stdout)
                .lines()
                .skip(1)
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(numbers(&from_file), numbers(&from_preset), "{preset}");
    }
}

/// With `[statics]` the rig drives a mount about its static deformation: a small amplitude
/// measures the tangent stiffness c₁ + 2c₂d_s + 3c₃d_s² there, d_s solving the symmetric
/// layout's c₁d + c₂d² + c₃d³ = −M g/4 (found here by bisection).
#[test]
fn characterize_with_gravity_measures_the_tangent_stiffness_at_the_sag() {
    let dir = tempfile::tempdir().unwrap();
    let (c1, c2, c3) = (1.2e6, 5e7, 6.0e4);
    let weight_per_mount = 1680.0 * 9.80665 / 4.0;
    let f = |d: f64| c1 * d + c2 * d * d + c3 * d * d * d + weight_per_mount;
    let (mut lo, mut hi) = (-0.01, 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    let d_s = 0.5 * (lo + hi);
    let tangent = c1 + 2.0 * c2 * d_s + 3.0 * c3 * d_s * d_s;
    let out = common::mountsweep(
        &[
            "characterize",
            "--set",
            "statics.gravity=true",
            "--set",
            &format!("mounts.c2={c2}"),
            "--set",
            "mounts.k1=0",
            "--set",
            "mounts.k2=0",
            "--mount",
            "1",
            "--freq-hz",
            "2",
            "--amplitude-m",
            "1e-5",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let got_d = j["static_deformation_m"].as_f64().unwrap();
    assert!((got_d - d_s).abs() < 1e-9, "{got_d} vs {d_s}");
    let k = j["points"][0]["stiffness_n_m"].as_f64().unwrap();
    assert!(
        (k / tangent - 1.0).abs() < 1e-3,
        "{k} vs the tangent {tangent}"
    );
    // The sag matters: the tangent is well below c₁.
    assert!(tangent < 0.8 * c1);
}
