//! The layout's modal measures (docs/physics.md §6) against closed forms worked here: the
//! torque-roll axis, the elastic centre of the paper's layout and of an inclined pair, each
//! coordinate's decoupling and mode; and the columns in a table, in `rank`'s limits.

use mountsweep::job::assemble;
use mountsweep::physics::modal::{self, Modes};

mod common;
use common::{model, mountsweep, text};

fn modes(sets: &[&str]) -> Modes {
    modal::modes(&assemble::powertrain(&model("paper-classic", sets)))
}

/// The inertia [[8.493, −1.187, −0.368], [−1.187, 3.505, 1.476], [−0.368, 1.476, 7.147]] kg m²
/// (products entered with a minus sign) with the crank along y: solved by Cramer's rule here,
/// e = (0.128, 0.973, −0.194), 13.4° off the crank.
#[test]
fn torque_roll_axis_of_a_full_tensor_with_the_crank_along_y() {
    let tensor = [
        [8.493, -1.187, -0.368],
        [-1.187, 3.505, 1.476],
        [-0.368, 1.476, 7.147],
    ];
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let mut e = [0.0; 3];
    for (k, ek) in e.iter_mut().enumerate() {
        let mut m = tensor;
        for (r, row) in m.iter_mut().enumerate() {
            row[k] = if r == 1 { 1.0 } else { 0.0 };
        }
        *ek = det(&m) / det(&tensor);
    }
    let norm = e.iter().map(|x| x * x).sum::<f64>().sqrt();
    let e = e.map(|x| x / norm);
    let m = modes(&[
        "body.inertia=[8.493, 3.505, 7.147]",
        "body.products=[1.187, 0.368, -1.476]",
        "engine.crank_axis=[0, 2.5, 0]",
    ]);
    for k in 0..3 {
        assert!(
            (m.torque_roll_axis[k] - e[k]).abs() < 1e-12,
            "{:?}",
            m.torque_roll_axis
        );
    }
    let rounded = m.torque_roll_axis.map(|x| (x * 1000.0).round() / 1000.0);
    assert_eq!(rounded, [0.128, 0.973, -0.194]);
    let off = m.torque_roll_axis[1].acos().to_degrees();
    assert!((off - 13.4).abs() < 0.05, "{off}°");
    // Without products the TRA is the crank, and the paper's roll mode turns about it.
    let plain = modes(&[]);
    assert_eq!(plain.torque_roll_axis, [1.0, 0.0, 0.0]);
    assert!(plain.tra_roll_angle_deg() < 1e-6);
}

/// The angle between the TRA and the roll mode's rotation axis, from the mode shape and the
/// TRA by hand.
#[test]
fn tra_roll_angle_is_the_angle_to_the_roll_modes_axis() {
    let m = modes(&[
        "body.products=[6.0, -9.0, 4.0]",
        "mounts.1.angles_deg=[30, 0, 0]",
        "mounts.2.angles_deg=[-30, 0, 0]",
    ]);
    let roll = (0..6)
        .max_by(|&a, &b| m.energy_pct[a][3].total_cmp(&m.energy_pct[b][3]))
        .unwrap();
    let w = &m.shapes[roll][3..6];
    let e = m.torque_roll_axis;
    let dot = (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]).abs()
        / (w.iter().map(|x| x * x).sum::<f64>().sqrt());
    let expected = dot.acos().to_degrees();
    assert!(expected > 1.0, "the case shows an angle: {expected}");
    assert!((m.tra_roll_angle_deg() - expected).abs() < 1e-9);
}

/// The paper's layout: its elastic centre is at the mounts' height above C. A symmetric pair
/// at y = ±t inclined ±β about x (compression axes w leaning inwards), rates k_a along w and
/// k_s across, the other pair without stiffness: z_e = t (k_a − k_s) sin β cos β /
/// (k_a sin²β + k_s cos²β) above the pair, 0.297 m for t = 0.4 m, k_s/k_a = 0.25, β = 30°.
#[test]
fn elastic_centre_of_the_paper_layout_and_of_an_inclined_pair() {
    let paper = modes(&[]).elastic_centre_m.unwrap();
    for (got, want) in paper.iter().zip([0.0, 0.0, 0.1]) {
        assert!((got - want).abs() < 1e-12, "{paper:?}");
    }
    let (t, ka, ks, beta) = (0.4f64, 1.0e6f64, 0.25e6f64, 30f64.to_radians());
    let (s, c) = (beta.sin(), beta.cos());
    let z_e = t * (ka - ks) * s * c / (ka * s * s + ks * c * c);
    assert!((z_e - 0.297).abs() < 5e-4, "{z_e}");
    for height in [0.0, 0.1] {
        let positions = format!(
            "mounts.positions=[[0.3, 0.4, {height}], [0.3, -0.4, {height}], [-0.5, 0.4, 0.0], \
             [-0.5, -0.4, 0.0]]"
        );
        let m = modes(&[
            &positions,
            "mounts.1.angles_deg=[30, 0, 0]",
            "mounts.2.angles_deg=[-30, 0, 0]",
            "mounts.1.c1=2.5e5",
            "mounts.2.c1=2.5e5",
            "mounts.1.z.c1=1e6",
            "mounts.2.z.c1=1e6",
            "mounts.3.c1=0",
            "mounts.4.c1=0",
        ]);
        let centre = m.elastic_centre_m.unwrap();
        assert!(
            centre[0].abs() < 1e-12 && centre[1].abs() < 1e-12,
            "{centre:?}"
        );
        assert!(
            (centre[2] - (height + z_e)).abs() < 1e-12,
            "{centre:?} against {}",
            height + z_e
        );
    }
    // Without lateral stiffness the plane has no elastic centre.
    let none = modes(&["mounts.y.c1=0"]);
    assert_eq!(none.elastic_centre_m, None);
}

/// Each coordinate's decoupling and frequency are the column maximum of `modal_energy_pct` and
/// its mode's frequency; the paper's bounce and yaw modes are pure, its x–pitch pair is not.
#[test]
fn decoupling_and_each_coordinates_mode_follow_the_energy_shares() {
    for sets in [
        vec![],
        vec![
            "body.products=[3.0, -5.0, 2.0]",
            "mounts.3.angles_deg=[0, 25, 10]",
            "mounts.x.c1=6e5",
        ],
    ] {
        let m = modes(&sets);
        let mut least = f64::INFINITY;
        for k in 0..6 {
            let shares: Vec<f64> = (0..6).map(|r| m.energy_pct[r][k]).collect();
            let best = shares.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let mode = shares.iter().position(|&x| x == best).unwrap();
            assert_eq!(m.decoupling_pct(k), best);
            assert_eq!(m.frequency_of(k), m.frequencies_hz[mode]);
            least = least.min(best);
        }
        assert_eq!(m.decoupling_min_pct(), least);
        assert_eq!(m.frequency_of(2), m.vertical_hz());
    }
    let paper = modes(&[]);
    assert!((paper.decoupling_pct(2) - 100.0).abs() < 1e-9);
    assert!((paper.decoupling_pct(5) - 100.0).abs() < 1e-9);
    // Mounts 0.1 m above C couple x with pitch a little and y with roll more.
    assert!(paper.decoupling_pct(0) < 99.9 && paper.decoupling_pct(4) < 99.9);
    assert!(paper.decoupling_pct(1) < 99.0 && paper.decoupling_pct(3) < 99.0);
    let lateral_roll = paper.decoupling_pct(1).min(paper.decoupling_pct(3));
    assert_eq!(paper.decoupling_min_pct(), lateral_roll);
}

/// The new columns are in a sweep's table, `rank --limit` judges by them and
/// `[rank.limits]` names them.
#[test]
fn layout_columns_are_in_the_table_and_rank_limits_them() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "name = \"s\"\nbase = \"paper-classic\"\nseed = 1\n\n[set]\n\"solver.steps\" = 4000\n\
         \"spectral.enabled\" = false\n\"mounts.1.angles_deg\" = [20.0, 0.0, 0.0]\n\n\
         [[axis]]\nkey = \"mounts.z.c1\"\nvalues = [1.2e6, 6e5]\n\n\
         [rank.limits]\ndecoupling_min_pct = { min = 10.0 }\n",
    )
    .unwrap();
    let out = mountsweep(
        &["run", "s.toml", "--out", "s.parquet", "--quiet"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = common::read(&dir.path().join("s.parquet"));
    let m = model(
        "paper-classic",
        &["mounts.1.angles_deg=[20.0, 0.0, 0.0]", "mounts.z.c1=1.2e6"],
    );
    let expected = modal::modes(&assemble::powertrain(&m));
    let value = |c: &str| table.column(c).unwrap().f64().unwrap().get(0).unwrap();
    assert_eq!(value("decoupling_min_pct"), expected.decoupling_min_pct());
    assert_eq!(value("f_roll_hz"), expected.frequency_of(3));
    assert_eq!(value("tra_roll_angle_deg"), expected.tra_roll_angle_deg());
    assert_eq!(
        value("elastic_centre_z_m"),
        expected.elastic_centre_m.unwrap()[2]
    );
    // A bound between the two designs' minimum decouplings rules out one of them.
    let other = model(
        "paper-classic",
        &["mounts.1.angles_deg=[20.0, 0.0, 0.0]", "mounts.z.c1=6e5"],
    );
    let other = modal::modes(&assemble::powertrain(&other)).decoupling_min_pct();
    let mine = expected.decoupling_min_pct();
    assert!((mine - other).abs() > 1.0, "{mine} {other}");
    let bound = format!("decoupling_min_pct>={}", (mine + other) / 2.0);
    let out = mountsweep(
        &["rank", "s.parquet", "--limit", &bound, "--json"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let feasible: Vec<bool> = json["designs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["feasible"].as_bool().unwrap())
        .collect();
    assert_eq!(feasible.iter().filter(|f| **f).count(), 1, "{json}");
    let out = mountsweep(&["rank", "s.parquet", "--sweep", "s.toml"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
}

/// The shipped V-layout (`sweeps/inclined.toml`): every design's elastic centre is the closed
/// form of its inclination β, z = h + t (k_a − k_s) sin β cos β / (k_a sin² β + k_s cos² β),
/// with the mounts at h = 0.1 m and t = 0.4 m from the centre line, k_a = 1.2e6 N/m along w
/// and k_s = 3e5 N/m across; at β = −4.9° it is on the crank axis through the centre of
/// gravity, as the sweep file says.
#[test]
fn the_shipped_inclined_sweep_moves_the_elastic_centre_as_the_closed_form_says() {
    let file = mountsweep::SweepFile::load(std::path::Path::new("sweeps/inclined.toml")).unwrap();
    let plan = mountsweep::Plan::expand(file).unwrap();
    let (h, t, ka, ks) = (0.1f64, 0.4f64, 1.2e6f64, 3.0e5f64);
    assert_eq!(plan.designs(), 8);
    for d in 0..plan.designs() {
        let params = plan.design_params(d);
        let beta_deg = params
            .iter()
            .find(|(k, _)| k == "mounts.1.alpha_deg")
            .unwrap()
            .1;
        let (s, c) = (beta_deg.to_radians().sin(), beta_deg.to_radians().cos());
        let want = h + t * (ka - ks) * s * c / (ka * s * s + ks * c * c);
        let m = modal::modes(&assemble::powertrain(&plan.design_model(d).unwrap()));
        let centre = m.elastic_centre_m.unwrap();
        assert!(
            (centre[2] - want).abs() < 1e-9 && centre[1].abs() < 1e-9,
            "β = {beta_deg}°: {centre:?} against z = {want}"
        );
        if beta_deg == -4.9 {
            assert!(centre[2].abs() < 1e-4, "{centre:?}");
        }
    }
}
