//! Inclined mounts (docs/physics.md §2, orientation) against oracles built here: the numbers of
//! the build before orientation existed (fixtures), invariance under rotating the whole
//! layout, the symmetry of a right angle, and an independent generalised eigen-solve.

use std::path::{Path, PathBuf};

use mountsweep::job::{self, JobOptions, JobResult, assemble};
use mountsweep::model::Model;
use mountsweep::physics::modal;

mod common;
use common::{model, mountsweep, text};

type M3 = [[f64; 3]; 3];

/// a b.
fn mul(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            for k in 0..3 {
                out[r][c] += a[r][k] * b[k][c];
            }
        }
    }
    out
}

fn transpose(a: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = a[c][r];
        }
    }
    out
}

fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2])
}

/// R_z(γ) R_y(β) R_x(α), each written out by hand (degrees).
fn rotation([a, b, g]: [f64; 3]) -> M3 {
    let (ca, sa) = (a.to_radians().cos(), a.to_radians().sin());
    let (cb, sb) = (b.to_radians().cos(), b.to_radians().sin());
    let (cg, sg) = (g.to_radians().cos(), g.to_radians().sin());
    let rx = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
    let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
    let rz = [[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]];
    mul(&rz, &mul(&ry, &rx))
}

/// The angles [α, β, γ] (degrees) of R = R_z(γ) R_y(β) R_x(α), for |β| < 90°.
fn angles_of(r: &M3) -> [f64; 3] {
    let beta = (-r[2][0]).asin();
    let alpha = r[2][1].atan2(r[2][2]);
    let gamma = r[1][0].atan2(r[0][0]);
    [alpha, beta, gamma].map(f64::to_degrees)
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The paper's four mount points.
const POSITIONS: [[f64; 3]; 4] = [
    [0.5, 0.4, 0.1],
    [0.5, -0.4, 0.1],
    [-0.5, 0.4, 0.1],
    [-0.5, -0.4, 0.1],
];

/// Rates that differ along u, v, w, so that an orientation is visible in the modes.
const RATES: [&str; 3] = ["mounts.x.c1=4e5", "mounts.y.c1=7e5", "mounts.z.c1=1.6e6"];

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/orientation")
}

/// `simulate --json ARGS` as a JSON value, the wall time left out.
fn simulate_json(args: &[&str], dir: &Path) -> serde_json::Value {
    let mut all = vec!["simulate", "--json"];
    all.extend_from_slice(args);
    let out = mountsweep(&all, dir);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    let mut json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    json["elapsed_s"] = serde_json::Value::Null;
    json
}

/// The cases of `tests/fixtures/orientation/`: each file's first line is the arguments of
/// `simulate --json` (one per line up to a blank line), the rest the JSON the build before
/// `angles_deg` existed printed for them.
fn fixture_cases() -> Vec<(String, Vec<String>, serde_json::Value)> {
    let mut cases = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(fixtures())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    names.sort();
    for path in names {
        let body = std::fs::read_to_string(&path).unwrap();
        let (args, json) = body
            .split_once("\n\n")
            .expect("arguments, a blank line, JSON");
        let mut json: serde_json::Value = serde_json::from_str(json).unwrap();
        json["elapsed_s"] = serde_json::Value::Null;
        let args = args.lines().map(str::to_string).collect();
        cases.push((path.display().to_string(), args, json));
    }
    assert!(cases.len() >= 3, "the fixtures are there");
    cases
}

/// With every angle zero — the key absent, or given as zeros for all or for one mount — a job
/// prints what the build before orientation printed, every number bit for bit (JSON floats
/// round-trip exactly).
#[test]
fn zero_angles_give_the_unrotated_builds_numbers_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for (name, args, expected) in fixture_cases() {
        for extra in [
            vec![],
            vec!["--set", "mounts.angles_deg=[0, 0, 0]"],
            vec!["--set", "mounts.2.angles_deg=[0.0, -0.0, 0.0]"],
        ] {
            let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
            all.extend_from_slice(&extra);
            let got = simulate_json(&all, dir.path());
            // Keys added since (the layout's modal measures) are not the old build's.
            let want = expected.as_object().unwrap();
            for (key, value) in want {
                assert!(
                    got[key] == *value,
                    "{name} {extra:?}: `{key}`:\n{}\n!=\n{value}",
                    got[key]
                );
            }
        }
    }
}

/// A sweep (lanes side by side, products of inertia) writes the table the build before
/// orientation wrote, every result column bit for bit, with the key absent and with all
/// angles given as zeros.
#[test]
fn zero_angles_give_the_unrotated_builds_table_bit_for_bit() {
    let expected = common::read(&fixtures().join("sweep.parquet"));
    let sweep = std::fs::read_to_string(fixtures().join("sweep.toml")).unwrap();
    let zeros = sweep.replace(
        "[set]\n",
        "[set]\n\"mounts.angles_deg\" = [0.0, 0.0, 0.0]\n",
    );
    assert_ne!(zeros, sweep);
    for file in [sweep, zeros] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("sweep.toml"), &file).unwrap();
        let out = mountsweep(
            &[
                "run",
                "sweep.toml",
                "--out",
                "t.parquet",
                "--quiet",
                "--threads",
                "2",
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let got = common::read(&dir.path().join("t.parquet"));
        let mut compared = 0;
        for column in mountsweep::COLUMNS.iter().map(|c| c.name) {
            let Ok(want) = expected.column(column) else {
                continue;
            };
            let have = got.column(column).unwrap();
            assert!(
                have.equals_missing(want),
                "{column}: {have:?} against {want:?}"
            );
            compared += 1;
        }
        assert!(compared > 60, "{compared} columns compared");
    }
}

/// The layout and the body turned together by Q: positions Q rᵢ, each mount's axes Q Rᵢ, the
/// inertia tensor Q I Qᵀ. Nothing physical changed, so every frequency must stay.
#[test]
fn rotating_the_whole_layout_and_the_inertia_together_keeps_every_frequency() {
    let own: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [25.0, 0.0, 0.0],
        [0.0, -30.0, 10.0],
        [-15.0, 20.0, 40.0],
    ];
    let products = [3.0, -5.0, 2.0];
    let principal = [85.0, 35.0, 72.0];
    // The tensor with the products entered with a minus sign (docs/schema.md `body.products`).
    let tensor: M3 = [
        [principal[0], -products[0], -products[1]],
        [-products[0], principal[1], -products[2]],
        [-products[1], -products[2], principal[2]],
    ];
    let frequencies = |q: &M3| -> [f64; 6] {
        let inertia = mul(q, &mul(&tensor, &transpose(q)));
        let positions: Vec<String> = POSITIONS.iter().map(|p| list(&apply(q, *p))).collect();
        let mut sets: Vec<String> = RATES.iter().map(|s| s.to_string()).collect();
        sets.push(format!("mounts.positions=[{}]", positions.join(", ")));
        sets.push(format!(
            "body.inertia={}",
            list(&[inertia[0][0], inertia[1][1], inertia[2][2]])
        ));
        sets.push(format!(
            "body.products={}",
            list(&[-inertia[0][1], -inertia[0][2], -inertia[1][2]])
        ));
        for (i, a) in own.iter().enumerate() {
            let turned = mul(q, &rotation(*a));
            sets.push(format!(
                "mounts.{}.angles_deg={}",
                i + 1,
                list(&angles_of(&turned))
            ));
        }
        let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
        let m = model("paper-classic", &refs);
        modal::modes(&assemble::powertrain(&m)).frequencies_hz
    };
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let before = frequencies(&identity);
    for q in [[15.0, -25.0, 40.0], [0.0, 0.0, 90.0], [-70.0, 10.0, 5.0]] {
        let after = frequencies(&rotation(q));
        for k in 0..6 {
            assert!(
                (after[k] - before[k]).abs() <= 1e-9 * before[k],
                "Q = {q:?}: {after:?} against {before:?}"
            );
        }
    }
    // The inclined mounts matter: the same layout with its mounts along the body axes differs.
    let plain = model("paper-classic", &RATES);
    let plain = modal::modes(&assemble::powertrain(&plain)).frequencies_hz;
    assert!((0..6).any(|k| (plain[k] - before[k]).abs() > 1e-3 * before[k]));
}

fn run(m: &Model) -> JobResult {
    job::simulate(m, 5, JobOptions::default())
}

/// Mount 1 turned 90° about z has u along the vehicle's y and v along its −x: its `x` law
/// acts laterally, its `y` law fore and aft. That is the unturned mount with its x and y
/// coefficients swapped, so the heat along its own u equals that mount's y heat, and v's its x
/// heat. (c₂ = 0: v is the vehicle's −x, and only an odd law is blind to the sign.)
#[test]
fn a_mount_turned_a_right_angle_about_z_swaps_its_x_and_y_heat() {
    let common = [
        "solver.steps=20000",
        "spectral.enabled=false",
        "mounts.c2=0",
        "excitation.frame.amplitudes=[0.001, 0.002, 0.0015, 0.001, 0.002, 0.001]",
    ];
    let with = |sets: &[&str]| {
        let all: Vec<&str> = common.iter().chain(sets).copied().collect();
        run(&model("paper-classic", &all))
    };
    let turned = with(&[
        "mounts.1.angles_deg=[0, 0, 90]",
        "mounts.1.x.c1=8e5",
        "mounts.1.x.k1=300",
        "mounts.1.y.c1=1.6e6",
        "mounts.1.y.k1=1500",
    ]);
    let swapped = with(&[
        "mounts.1.y.c1=8e5",
        "mounts.1.y.k1=300",
        "mounts.1.x.c1=1.6e6",
        "mounts.1.x.k1=1500",
    ]);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    let (t, s) = (&turned.ledger.dissipated_j, &swapped.ledger.dissipated_j);
    assert!(t[0][0] > 0.0 && t[0][1] > 0.0);
    assert!(
        (t[0][0] - t[0][1]).abs() > 0.05 * t[0][0],
        "the two axes' heats differ, or the test shows nothing: {:?}",
        t[0]
    );
    assert!(close(t[0][0], s[0][1]), "{:?} against {:?}", t[0], s[0]);
    assert!(close(t[0][1], s[0][0]), "{:?} against {:?}", t[0], s[0]);
    assert!(close(t[0][2], s[0][2]));
    for i in 1..4 {
        for j in 0..3 {
            assert!(close(t[i][j], s[i][j]), "mount {} axis {j}", i + 1);
        }
    }
    assert!(close(turned.ledger.heat_j(), swapped.ledger.heat_j()));
    for k in 0..6 {
        assert!(close(
            turned.modes.frequencies_hz[k],
            swapped.modes.frequencies_hz[k]
        ));
    }
}

/// The six frequencies (Hz, ascending) of K φ = ω² M φ for M and K built here from the raw
/// numbers, by the eigenvalues of the unsymmetric M⁻¹K (a Schur decomposition: not the
/// symmetric Cholesky route of the code under test).
fn independent_frequencies(
    mass: f64,
    tensor: &M3,
    layout: &[([f64; 3], [f64; 3], [f64; 3])],
) -> [f64; 6] {
    let mut m = nalgebra::Matrix6::<f64>::zeros();
    for k in 0..3 {
        m[(k, k)] = mass;
        for c in 0..3 {
            m[(3 + k, 3 + c)] = tensor[k][c];
        }
    }
    let mut k = nalgebra::Matrix6::<f64>::zeros();
    for (r, angles, rates) in layout {
        // Tᵢ from paper eqs 20–22 as docs/physics.md §2 writes them: ΔX = Δx + bΔψ − cΔθ,
        // ΔY = Δy − aΔψ + cΔφ, ΔZ = Δz + aΔθ − bΔφ.
        let [a, b, c] = *r;
        let t = nalgebra::Matrix3x6::new(
            1.0, 0.0, 0.0, 0.0, -c, b, //
            0.0, 1.0, 0.0, c, 0.0, -a, //
            0.0, 0.0, 1.0, -b, a, 0.0,
        );
        let rot = rotation(*angles);
        let rot = nalgebra::Matrix3::from_fn(|i, j| rot[i][j]);
        let diag = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(*rates));
        k += t.transpose() * rot * diag * rot.transpose() * t;
    }
    let inv = m.try_inverse().unwrap();
    let eig = (inv * k).complex_eigenvalues();
    let mut out: Vec<f64> = eig
        .iter()
        .map(|l| {
            assert!(l.im.abs() <= 1e-9 * l.re.abs(), "{l}");
            l.re.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out.try_into().unwrap()
}

/// An inclined 4-mount layout (a V at the front, rear mounts turned and tilted, rates differing
/// along u, v, w and between mounts) on a body with products of inertia.
#[test]
fn inclined_layout_with_products_matches_an_independent_eigen_solve() {
    let layout = [
        ([0.55, 0.35, 0.05], [35.0, 0.0, 0.0], [3.0e5, 3.0e5, 1.2e6]),
        (
            [0.55, -0.35, 0.05],
            [-35.0, 0.0, 0.0],
            [3.0e5, 3.0e5, 1.2e6],
        ),
        ([-0.6, 0.3, 0.15], [0.0, 20.0, 30.0], [5.0e5, 8.0e5, 1.0e6]),
        (
            [-0.6, -0.3, 0.15],
            [10.0, -15.0, -60.0],
            [6.0e5, 4.0e5, 1.5e6],
        ),
    ];
    let products = [4.0, -6.0, 2.5];
    let principal = [85.0, 35.0, 72.0];
    let mut sets = vec![
        format!(
            "mounts.positions=[{}]",
            layout
                .iter()
                .map(|(r, _, _)| list(r))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        format!("body.products={}", list(&products)),
    ];
    for (i, (_, angles, rates)) in layout.iter().enumerate() {
        sets.push(format!("mounts.{}.angles_deg={}", i + 1, list(angles)));
        for (axis, c1) in ["x", "y", "z"].into_iter().zip(rates) {
            sets.push(format!("mounts.{}.{axis}.c1={c1:e}", i + 1));
        }
    }
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let m = model("paper-classic", &refs);
    let modes = modal::modes(&assemble::powertrain(&m));
    let tensor: M3 = [
        [principal[0], -products[0], -products[1]],
        [-products[0], principal[1], -products[2]],
        [-products[1], -products[2], principal[2]],
    ];
    let expected = independent_frequencies(1680.0, &tensor, &layout);
    for k in 0..6 {
        assert!(
            (modes.frequencies_hz[k] - expected[k]).abs() <= 1e-9 * expected[k],
            "{:?} against {expected:?}",
            modes.frequencies_hz
        );
    }
    // A wrong sense of rotation (Rᵀ for R) would be another layout: the test can tell.
    let flipped: Vec<_> = layout
        .iter()
        .map(|(r, a, c)| (*r, transpose(&rotation(*a)), *c))
        .map(|(r, rt, c)| (r, angles_of(&rt), c))
        .collect();
    let wrong = independent_frequencies(1680.0, &tensor, &flipped);
    assert!((0..6).any(|k| (wrong[k] - expected[k]).abs() > 1e-4 * expected[k]));
}

/// A V-layout's pair swept by one zipped axis of the single-angle keys: each design's modes
/// are those of the same model given the angles as vectors.
#[test]
fn single_angle_keys_sweep_a_v_layout() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("v.toml"),
        "name = \"v\"\nbase = \"paper-classic\"\nseed = 2\n\n[set]\n\"solver.steps\" = 4000\n\
         \"spectral.enabled\" = false\n\"mounts.z.c1\" = 2e6\n\n[[axis]]\n\
         zip = { \"mounts.1.alpha_deg\" = [0.0, 25.0], \"mounts.2.alpha_deg\" = [0.0, -25.0] }\n",
    )
    .unwrap();
    let out = mountsweep(
        &["run", "v.toml", "--out", "v.parquet", "--quiet"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = common::read(&dir.path().join("v.parquet"));
    let f1 = table.column("f1_hz").unwrap().f64().unwrap().clone();
    for (row, beta) in [0.0, 25.0].into_iter().enumerate() {
        let m = model(
            "paper-classic",
            &[
                "mounts.z.c1=2e6",
                &format!("mounts.1.angles_deg=[{beta}, 0, 0]"),
                &format!("mounts.2.angles_deg=[{}, 0, 0]", -beta),
            ],
        );
        let expected = modal::modes(&assemble::powertrain(&m)).frequencies_hz[0];
        assert_eq!(f1.get(row), Some(expected), "β = {beta}");
    }
    assert_ne!(f1.get(0), f1.get(1));
}
