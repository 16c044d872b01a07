//! Inputs an engineer gets wrong by a unit, through the binary (issue 19): values far outside
//! what a truck's mounts can be warn (stderr and `warnings`) and still run; a diverged job's
//! row says when it stopped and `rank` says it in words; model tables written at the top of a
//! sweep file are pointed to `[set]`; a table left without a required key names where it was
//! made.

use std::path::Path;

mod common;
use common::{mountsweep, read, text};

/// Short jobs with a frame sample every 1 ms: the paper's model warns about nothing else.
const SHORT: [&str; 6] = [
    "--set",
    "solver.steps=2000",
    "--set",
    "spectral.enabled=false",
    "--set",
    "excitation.frame.sample_interval=1e-3",
];

fn simulate_json(dir: &Path, sets: &[&str]) -> (serde_json::Value, String) {
    let mut args = vec!["simulate", "--json"];
    args.extend_from_slice(&SHORT);
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let out = mountsweep(&args, dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{sets:?}: {err}");
    (serde_json::from_slice(&out.stdout).unwrap(), err)
}

#[test]
fn values_far_outside_a_trucks_warn_and_still_run() {
    let dir = tempfile::tempdir().unwrap();
    let (j, err) = simulate_json(dir.path(), &[]);
    assert_eq!(
        j["warnings"],
        serde_json::json!([]),
        "the paper's model is plausible"
    );
    assert!(err.is_empty(), "{err}");
    let road = "excitation.frame.kind=road";
    let thermal = ["thermal.alpha=10", "thermal.area=0.02"];
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        (vec!["mounts.c1=1200"], "mounts.c1", "kN/m"),
        (vec!["mounts.z.c1=5e8"], "mounts.z.c1", "above 1e8 N/m"),
        (vec!["mounts.1.k1=2e6"], "mounts.1.k1", "above 1e6 N s/m"),
        (vec!["body.mass=1.68"], "body.mass", "tonnes"),
        (vec!["engine.speed_rpm=136"], "engine.speed_rpm", "rad/s"),
        (
            vec!["excitation.frame.amplitude=5"],
            "excitation.frame.amplitude",
            "mm",
        ),
        (
            vec![
                "mounts.positions=[[500, 400, 100], [500, -400, 100], [-500, 400, 100], [-500, -400, 100]]",
            ],
            "mounts.positions",
            "mm",
        ),
        (
            vec![road, "excitation.frame.road.speed_kmh=288"],
            "excitation.frame.road.speed_kmh",
            "above 150 km/h",
        ),
        (
            vec![thermal[0], "thermal.area=200"],
            "thermal.area",
            "above 1 m²",
        ),
        (
            vec!["thermal.alpha=5000", thermal[1]],
            "thermal.alpha",
            "W/(m² K)",
        ),
        (
            vec![thermal[0], thermal[1], "thermal.ambient_c=333"],
            "thermal.ambient_c",
            "above 80 °C",
        ),
        (
            vec![thermal[0], thermal[1], "thermal.ambient_c=-60"],
            "thermal.ambient_c",
            "below -50 °C",
        ),
    ];
    for (sets, key, needle) in cases {
        let (j, err) = simulate_json(dir.path(), &sets);
        let warnings: Vec<&str> = j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        let w = warnings
            .iter()
            .find(|w| w.contains(&format!("`{key}`")))
            .unwrap_or_else(|| panic!("{sets:?}: no warning names {key}: {warnings:?}"));
        // Where the value came from: the --set that gave it.
        let given = sets.iter().rev().find(|s| s.starts_with(key)).unwrap();
        assert!(w.starts_with(&format!("--set {given}: `{key}`:")), "{w}");
        assert!(w.contains("far from what a truck's powertrain"), "{w}");
        assert!(w.contains(needle), "{sets:?}: {w}");
        assert!(err.contains(&format!("warning: {w}")), "{err}");
    }

    // In a sweep: `plan` and `run` warn, naming the sweep file's line; the jobs run.
    std::fs::write(
        dir.path().join("s.toml"),
        "name = \"s\"\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
         \"excitation.frame.sample_interval\" = 1e-3\n[[axis]]\nkey = \"mounts.c1\"\n\
         values = [1.2e6, 1200.0]\n",
    )
    .unwrap();
    let plan = mountsweep(&["plan", "s.toml", "--json"], dir.path());
    assert_eq!(plan.status.code(), Some(0), "{}", text(&plan.stderr));
    let j: serde_json::Value = serde_json::from_slice(&plan.stdout).unwrap();
    let w = j["warnings"][0].as_str().unwrap();
    assert!(
        w.starts_with("s.toml:6: `mounts.c1`: 1200 N/m is below"),
        "{w}"
    );
    assert!(text(&plan.stderr).contains(&format!("warning: {w}")));
    let run = mountsweep(&["run", "s.toml", "--quiet"], dir.path());
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    assert!(text(&run.stderr).contains(&format!("warning: {w}")));
}

#[test]
fn a_diverged_job_says_when_in_the_table_and_in_rank() {
    let dir = tempfile::tempdir().unwrap();
    // A stiffness typed in kN/m: the soft design diverges, within a second.
    std::fs::write(
        dir.path().join("d.toml"),
        "name = \"d\"\nreplicates = 2\n[set]\n\"solver.steps\" = 20000\n\
         \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.c1\"\n\
         values = [1200.0, 1.2e6, 1.5e6]\n",
    )
    .unwrap();
    let run = mountsweep(&["run", "d.toml", "--quiet"], dir.path());
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let df = read(&dir.path().join("results/d.parquet"));
    let status: Vec<String> = df
        .column("status")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap().to_string())
        .collect();
    let t_fail: Vec<Option<f64>> = df
        .column("t_fail_s")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .collect();
    assert_eq!(status.iter().filter(|s| *s == "diverged").count(), 2);
    for (s, t) in status.iter().zip(&t_fail) {
        match s.as_str() {
            "diverged" => assert!(t.is_some_and(|t| t > 0.0 && t < 2.0), "{t:?}"),
            _ => assert_eq!(*t, None, "an ok row has no t_fail_s"),
        }
    }
    // rank: in words, with the times.
    let out = mountsweep(&["rank", "results/d.parquet"], dir.path());
    let s = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let times: Vec<f64> = t_fail.iter().flatten().copied().collect();
    let line = s
        .lines()
        .find(|l| l.contains("replicates diverged"))
        .unwrap_or_else(|| panic!("{s}"));
    assert!(
        line.trim().starts_with("2 of 2 replicates diverged, at 0."),
        "{line}"
    );
    let round = |t: f64| format!("{:.2e}", t).parse::<f64>().unwrap().to_string();
    for t in &times {
        assert!(line.contains(&round(*t)), "{line} lacks {t}");
    }
    assert!(!s.contains("2.0000 vs 0.0000"), "{s}");
    let j = mountsweep(&["rank", "results/d.parquet", "--json"], dir.path());
    let j: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    let last = j["designs"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(last["feasible"], false);
    assert_eq!(
        last["violations"][0]["detail"].as_str().unwrap(),
        line.trim()
    );
}

/// `mountsweep plan FILE` on a sweep file with `body`: exit 2 and its stderr; nothing written.
fn refused(dir: &Path, body: &str) -> String {
    std::fs::write(dir.join("bad.toml"), body).unwrap();
    for cmd in ["plan", "run"] {
        let out = mountsweep(&[cmd, "bad.toml"], dir);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {}", text(&out.stderr));
        assert!(out.stdout.is_empty());
    }
    assert!(!dir.join("results").exists(), "nothing is written");
    text(&mountsweep(&["plan", "bad.toml"], dir).stderr)
}

#[test]
fn model_tables_at_the_top_of_a_sweep_file_are_sent_to_set() {
    let dir = tempfile::tempdir().unwrap();
    let err = refused(
        dir.path(),
        "name = \"t\"\nreplicates = 2\n\n[thermal]\nalpha = 10.0\narea = 0.02\n",
    );
    assert!(
        err.contains(
            "bad.toml:4: `thermal`: belongs under `[set]` as `\"thermal.alpha\"`, `\"thermal.area\"`"
        ),
        "{err}"
    );
    assert!(!err.contains("replicates"), "{err}");
    // A typo inside it gets the nearest model key.
    let err = refused(dir.path(), "[mounts]\nk11 = 620.0\n");
    assert!(
        err.contains("`\"mounts.k1\"` (for `mounts.k11`, no model key)"),
        "{err}"
    );
    // A dotted model key at the top.
    let err = refused(dir.path(), "replicates = 2\n\"mounts.k1\" = 6200.0\n");
    assert!(
        err.contains("bad.toml:2: `mounts.k1`: belongs under `[set]` as `\"mounts.k1\" = …`"),
        "{err}"
    );
    // What is no model table keeps the nearest sweep key.
    let err = refused(dir.path(), "replicate = 2\n");
    assert!(err.contains("did you mean `replicates`?"), "{err}");

    // Under [set], tables on the way to a key are that key: [set.thermal] and unquoted dots.
    std::fs::write(
        dir.path().join("ok.toml"),
        "name = \"ok\"\n[set]\n\"solver.steps\" = 2000\nspectral.enabled = false\n\
         [set.thermal]\nalpha = 10.0\narea = 0.02\n",
    )
    .unwrap();
    let out = mountsweep(&["run", "ok.toml", "--quiet"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let df = read(&dir.path().join("results/ok.parquet"));
    let rise = df.column("temp_rise_max_k").unwrap().f64().unwrap().get(0);
    assert!(
        rise.is_some_and(|t| t > 0.0),
        "the [thermal] of [set] applies: {rise:?}"
    );
}

#[test]
fn a_table_left_without_a_required_key_names_where_it_was_made() {
    let dir = tempfile::tempdir().unwrap();
    // The area only on an axis: the base model of [set] has a [thermal] without it.
    let err = refused(
        dir.path(),
        "name = \"t\"\n[set]\n\"solver.steps\" = 2000\n\"thermal.alpha\" = 10.0\n\
         [[axis]]\nkey = \"thermal.area\"\nvalues = [0.01, 0.02]\n",
    );
    assert!(
        err.contains("bad.toml:4: `thermal.area`: missing: a `[thermal]` table needs `area` (m²)"),
        "{err}"
    );
    assert!(err.contains("axis 1 sweeps it"), "{err}");
    assert!(!err.contains("preset"), "{err}");

    // From --set, and from a model file's own [thermal].
    let out = mountsweep(&["simulate", "--set", "thermal.alpha=10"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("--set thermal.alpha=10: `thermal.area`: missing"),
        "{}",
        text(&out.stderr)
    );
    std::fs::write(
        dir.path().join("m.toml"),
        "[body]\nmass = 1680.0\n\n[thermal]\nalpha = 10.0\n",
    )
    .unwrap();
    let out = mountsweep(&["simulate", "--model", "m.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("m.toml:4: `thermal.area`: missing"),
        "{}",
        text(&out.stderr)
    );
}
