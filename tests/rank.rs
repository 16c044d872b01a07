//! Ranking against small tables whose answers are worked by hand here.

use mountsweep::rank::{self, Limits};
use mountsweep::sweep::store::{Kind, TableMeta, frame, write_table};
use mountsweep::sweep::{COLUMNS, JobRow, RowStatus};

mod common;
use common::{mountsweep, text};

/// A row of design `id` (parameter `k1 = param`), replicate `r` with seed 100 + r, with every
/// metric 1.0 but those given.
fn row(id: &str, param: f64, r: u32, status: &str, set: &[(&str, f64)]) -> JobRow {
    let metrics = COLUMNS
        .iter()
        .map(|c| {
            if status != "ok" && c.name != "f_z_hz" {
                return None;
            }
            Some(
                set.iter()
                    .find(|(k, _)| *k == c.name)
                    .map_or(1.0, |(_, v)| *v),
            )
        })
        .collect();
    JobRow {
        plan_index: 0,
        job_key: format!("{id}-{r}"),
        design_id: id.to_string(),
        replicate: r,
        seed: 100 + r as u64,
        status: RowStatus::parse(status).expect("a status word"),
        error: (status == "error").then(|| "boom".to_string()),
        elapsed_s: 0.1,
        params: vec![param],
        metrics,
        sample_index: None,
        iteration: None,
    }
}

/// Transmitted force: force_rms_n = √(x² + y² + z²); give it through x alone.
fn force(f: f64) -> [(&'static str, f64); 3] {
    [
        ("force_rms_x_n", f),
        ("force_rms_y_n", 0.0),
        ("force_rms_z_n", 0.0),
    ]
}

fn table() -> Vec<JobRow> {
    let mut rows = Vec::new();
    let f = |heat: f64, force_n: f64, deform: f64, fz: f64| -> Vec<(&'static str, f64)> {
        let mut v = vec![
            ("heat_j", heat),
            ("deform_peak_x_m", deform),
            ("deform_peak_y_m", deform / 2.0),
            ("deform_peak_z_m", deform / 4.0),
            ("f_z_hz", fz),
        ];
        v.extend(force(force_n));
        v
    };
    // A: heat 10, 12, 14 → mean 12, s = 2; force 5, deformation 1 mm.
    for (r, h) in [10.0, 12.0, 14.0].into_iter().enumerate() {
        rows.push(row("a", 1.0, r as u32, "ok", &f(h, 5.0, 0.001, 10.0)));
    }
    // B: heat 11, 11.5, 12.5 → mean 11.6667; more force than A, the same deformation.
    for (r, h) in [11.0, 11.5, 12.5].into_iter().enumerate() {
        rows.push(row("b", 2.0, r as u32, "ok", &f(h, 6.0, 0.001, 10.0)));
    }
    // D: B + 2 in every replicate, worse than A in all three → dominated; vertical mode
    // at 8.5 Hz.
    for (r, h) in [13.0, 13.5, 14.5].into_iter().enumerate() {
        rows.push(row("d", 3.0, r as u32, "ok", &f(h, 6.0, 0.002, 8.5)));
    }
    // E: the same means as A → a tie, neither dominates.
    for (r, h) in [11.0, 12.0, 13.0].into_iter().enumerate() {
        rows.push(row("e", 4.0, r as u32, "ok", &f(h, 5.0, 0.001, 10.0)));
    }
    // C: lowest heat, but one replicate diverged.
    rows.push(row("c", 5.0, 0, "ok", &f(1.0, 1.0, 0.0001, 10.0)));
    rows.push(row("c", 5.0, 1, "ok", &f(3.0, 1.0, 0.0001, 10.0)));
    rows.push(row("c", 5.0, 2, "diverged", &[]));
    rows
}

/// Metadata for a hand-made results table.
fn meta() -> TableMeta {
    TableMeta {
        plan_hash: "p".into(),
        model_fingerprint: "f".into(),
        version: "test".into(),
        shard: "0/1".into(),
        jobs: 15,
        ..TableMeta::default()
    }
}

/// The hand-worked table as `dir/t.parquet`, as `mountsweep run` would write it.
fn write_hand_table(dir: &std::path::Path) {
    let keys = ["mounts.k1".to_string()];
    write_table(
        &dir.join("t.parquet"),
        &table(),
        &keys,
        &meta(),
        Kind::Table,
    )
    .unwrap();
}

fn ranked(limits: &Limits) -> rank::Ranking {
    let df = frame(&table(), &["mounts.k1".to_string()]).unwrap();
    rank::rank(df, "heat_j", limits).unwrap()
}

#[test]
fn statistics_order_and_flags_match_the_hand_worked_table() {
    let r = ranked(&Limits::default());
    let order: Vec<&str> = r.designs.iter().map(|d| d.design_id.as_str()).collect();
    // Feasible by mean heat: b 11.667, a 12 = e 12 (tie broken by id), d 13.667; then c.
    assert_eq!(order, ["b", "a", "e", "d", "c"]);
    let a = &r.designs[1];
    let heat = a.stats["heat_j"];
    assert_eq!(heat.n, 3);
    assert!((heat.mean - 12.0).abs() < 1e-12);
    assert!((heat.std.unwrap() - 2.0).abs() < 1e-12);
    // t(0.975, 2) = 4.302653: 12 ± 4.302653 · 2 / √3 = 12 ± 4.968276.
    let (lo, hi) = heat.ci95.unwrap();
    assert!(
        (lo - 7.031724).abs() < 1e-5 && (hi - 16.968276).abs() < 1e-5,
        "{lo} {hi}"
    );
    assert_eq!(heat.max, 14.0);
    assert_eq!(a.params, [("mounts.k1".to_string(), 1.0)]);
    assert!((a.stats["force_rms_n"].mean - 5.0).abs() < 1e-12);

    let c = &r.designs[4];
    assert_eq!((c.replicates, c.failed), (3, 1));
    assert!(!c.feasible);
    assert!(c.violations[0].limit.contains("failed"));
    // The diverged replicate is not averaged in: (1 + 3) / 2.
    assert_eq!(c.stats["heat_j"].mean, 2.0);
    assert_eq!(c.stats["heat_j"].n, 2);
}

#[test]
fn the_pareto_front_keeps_ties_and_drops_the_dominated() {
    let r = ranked(&Limits::default());
    let pareto = |id: &str| r.designs.iter().find(|d| d.design_id == id).unwrap().pareto;
    assert!(pareto("a") && pareto("b") && pareto("e"));
    assert!(
        !pareto("d"),
        "d is worse than a in heat, force and deformation"
    );
    assert!(!pareto("c"), "an infeasible design is not on the front");
}

#[test]
fn limits_make_designs_infeasible_and_say_by_how_much() {
    let r = ranked(&Limits {
        fz_band_hz: Some((9.0, 11.0)),
        max_deform_xy_m: Some(0.0015),
        max_temp_rise_k: None,
        ..Limits::default()
    });
    let d = r.designs.iter().find(|d| d.design_id == "d").unwrap();
    assert!(!d.feasible);
    assert_eq!(d.violations.len(), 2);
    assert!((d.violations[0].value - 8.5).abs() < 1e-12 && d.violations[0].bound == 9.0);
    assert!((d.violations[1].value - 0.002).abs() < 1e-12);
    // Infeasible ones go below the feasible ones, in order of heat among themselves.
    let order: Vec<&str> = r.designs.iter().map(|d| d.design_id.as_str()).collect();
    assert_eq!(order, ["b", "a", "e", "c", "d"]);
    assert_eq!(r.designs.iter().filter(|d| d.feasible).count(), 3);
}

#[test]
fn paired_differences_follow_the_replicates() {
    let r = ranked(&Limits::default());
    assert!(r.common_seeds);
    // a − b per replicate: −1, 0.5, 1.5 → mean 1/3, s = 1.258306, half-width
    // 4.302653 · 1.258306 / √3 = 3.125804: not distinguishable.
    let p = r.designs[1].vs_first.unwrap();
    assert_eq!(p.pairs, 3);
    assert!((p.mean - 1.0 / 3.0).abs() < 1e-12);
    let (lo, hi) = p.ci95.unwrap();
    assert!((hi - lo - 2.0 * 3.125804).abs() < 1e-5, "{lo} {hi}");
    assert!(!p.significant());
    // d − b: 2 in every replicate → mean 2, no spread: distinguishable, though the unpaired
    // intervals of b (11.667 ± 1.897) and d (13.667 ± 1.897) overlap.
    let d = r.designs[3].vs_first.unwrap();
    assert_eq!(r.designs[3].design_id, "d");
    assert!((d.mean - 2.0).abs() < 1e-12);
    assert!(d.significant());
}

#[test]
fn rank_through_the_binary_and_its_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    write_hand_table(dir.path());
    let out = mountsweep(
        &["rank", "t.parquet", "--json", "--csv", "all.csv"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let first = &j["designs"][0];
    assert_eq!(first["rank"], 1);
    assert_eq!(first["design_id"], "b");
    assert_eq!(first["params"]["mounts.k1"], 2.0);
    assert_eq!(first["replicates"], 3);
    assert_eq!(first["failed"], 0);
    assert_eq!(first["feasible"], true);
    assert_eq!(first["pareto"], true);
    for k in ["mean", "std", "ci95_low", "ci95_high", "max"] {
        assert!(first["heat_j"][k].is_number(), "{k}");
    }
    let csv = std::fs::read_to_string(dir.path().join("all.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6, "a header and every design");
    let human = mountsweep(&["rank", "t.parquet", "--top", "2"], dir.path());
    let s = text(&human.stdout);
    assert!(s.contains("… 3 more"), "{s}");
    assert!(s.contains("NOT distinguishable"), "{s}");

    let keys = ["mounts.k1".to_string()];
    write_table(
        &dir.path().join("empty.parquet"),
        &[],
        &keys,
        &meta(),
        Kind::Table,
    )
    .unwrap();
    std::fs::write(dir.path().join("x.csv"), "a,b\n1,2\n").unwrap();
    let trace = mountsweep(
        &[
            "simulate",
            "--set",
            "solver.steps=100",
            "--set",
            "spectral.enabled=false",
            "--trace",
            "trace.parquet",
        ],
        dir.path(),
    );
    assert_eq!(trace.status.code(), Some(0));
    let cases: [(&[&str], &str); 5] = [
        (&["rank", "empty.parquet"], "no rows"),
        (
            &["rank", "t.parquet", "--by", "heat"],
            "--by heat: no such metric",
        ),
        (&["rank", "trace.parquet"], "not a mountsweep results table"),
        (&["rank", "x.csv"], "not a readable Parquet file"),
        (&["rank", "missing.parquet"], "cannot read missing.parquet"),
    ];
    for (args, needle) in cases {
        let out = mountsweep(args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn limits_come_from_the_sweep_files_rank_table_and_flags_win() {
    let dir = tempfile::tempdir().unwrap();
    write_hand_table(dir.path());
    std::fs::write(
        dir.path().join("s.toml"),
        "[rank]\nfz_band_hz = [9.0, 11.0]\nmax_deform_xy_mm = 1.5\n",
    )
    .unwrap();
    let feasible = |args: &[&str]| -> Vec<String> {
        let out = mountsweep(args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        j["designs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["feasible"] == true)
            .map(|d| d["design_id"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        feasible(&["rank", "t.parquet", "--json", "--sweep", "s.toml"]),
        ["b", "a", "e"]
    );
    // A wider band from the flag lets d's 8.5 Hz in; its 2 mm still breaks the 1.5 mm limit.
    assert_eq!(
        feasible(&[
            "rank",
            "t.parquet",
            "--json",
            "--sweep",
            "s.toml",
            "--fz-band",
            "8,11"
        ]),
        ["b", "a", "e"]
    );
    assert_eq!(
        feasible(&["rank", "t.parquet", "--json", "--fz-band", "8,11"]),
        ["b", "a", "e", "d"]
    );
    std::fs::write(
        dir.path().join("bad.toml"),
        "[rank]\nfz_band = [9.0, 11.0]\n",
    )
    .unwrap();
    let out = mountsweep(&["rank", "t.parquet", "--sweep", "bad.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad.toml:2") && err.contains("rank.fz_band_hz"),
        "{err}"
    );
}

/// `rank ARGS` on the hand-worked table in `dir`: its JSON and its stderr.
fn rank_json(dir: &std::path::Path, args: &[&str]) -> (serde_json::Value, String) {
    let mut all = vec!["rank", "t.parquet", "--json"];
    all.extend_from_slice(args);
    let out = mountsweep(&all, dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    (serde_json::from_slice(&out.stdout).unwrap(), err)
}

fn feasible_ids(j: &serde_json::Value) -> Vec<String> {
    j["designs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["feasible"] == true)
        .map(|d| d["design_id"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn limits_on_any_column_from_the_sweep_file_and_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    write_hand_table(dir.path());
    // Force RMS: a 5, b 6, d 6, e 5 N; a limit of 5.5 N leaves a and e.
    let (j, _) = rank_json(dir.path(), &["--limit", "force_rms_n<=5.5"]);
    assert_eq!(feasible_ids(&j), ["a", "e"]);
    let b = j["designs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["design_id"] == "b")
        .unwrap();
    let v = &b["violations"][0];
    assert_eq!(v["limit"], "force_rms_n above its limit (N)");
    assert_eq!(
        (v["value"].as_f64(), v["bound"].as_f64()),
        (Some(6.0), Some(5.5))
    );
    // A lower bound: b's mean heat 11.667 J is below 11.8 J.
    let (j, _) = rank_json(dir.path(), &["--limit", "heat_j>=11.8"]);
    assert_eq!(feasible_ids(&j), ["a", "e", "d"]);

    // The same from [rank.limits]; a flag replaces the same side of the file's limit only.
    std::fs::write(
        dir.path().join("s.toml"),
        "[rank.limits]\nforce_rms_n = 5.5\nheat_j = { min = 11.8, max = 13.0 }\n",
    )
    .unwrap();
    let (j, _) = rank_json(dir.path(), &["--sweep", "s.toml"]);
    assert_eq!(feasible_ids(&j), ["a", "e"]);
    let (j, _) = rank_json(
        dir.path(),
        &["--sweep", "s.toml", "--limit", "force_rms_n<=6.5"],
    );
    // b is below the file's 11.8 J, d above its 13 J.
    assert_eq!(feasible_ids(&j), ["a", "e"]);
    let (j, _) = rank_json(
        dir.path(),
        &[
            "--sweep",
            "s.toml",
            "--limit",
            "force_rms_n<=6.5",
            "--limit",
            "heat_j>=11",
        ],
    );
    assert_eq!(feasible_ids(&j), ["b", "a", "e"]);

    // The table shows each limited column's mean.
    let out = mountsweep(&["rank", "t.parquet", "--limit", "heat_x_j<=2"], dir.path());
    let s = text(&out.stdout);
    assert!(s.contains("heat_x_j") && s.contains("1.0000e0"), "{s}");
}

#[test]
fn bad_limits_exit_2_naming_the_file_line_and_key_or_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    write_hand_table(dir.path());
    let files = [
        ("force_rms_q_n = 3.0", "did you mean `force_rms_n`?"),
        ("heat_j = \"much\"", "expected the largest mean"),
        ("heat_j = { min = 5.0, max = 2.0 }", "expected min < max"),
        (
            "heat_j = { mn = 5.0 }",
            "did you mean `rank.limits.heat_j.min`?",
        ),
        ("t_fail_s = 1.0", "cannot be limited"),
    ];
    for (line, needle) in files {
        std::fs::write(
            dir.path().join("bad.toml"),
            format!("# limits\n[rank.limits]\n{line}\n"),
        )
        .unwrap();
        let out = mountsweep(
            &["rank", "t.parquet", "--sweep", "bad.toml", "--csv", "x.csv"],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{line}: {err}");
        let column = line.split(' ').next().unwrap();
        assert!(err.contains("bad.toml:3:"), "{line}: {err}");
        assert!(
            err.contains(&format!("`rank.limits.{column}")),
            "{line}: {err}"
        );
        assert!(err.contains(needle), "{line}: {err}");
        assert!(out.stdout.is_empty());
        assert!(!dir.path().join("x.csv").exists(), "nothing is written");
        // The sweep file's parser is the same for plan and run.
        let plan = mountsweep(&["plan", "bad.toml"], dir.path());
        assert_eq!(plan.status.code(), Some(2), "{line}");
        assert!(text(&plan.stderr).contains("bad.toml:3:"), "{line}");
    }
    std::fs::write(
        dir.path().join("bad.toml"),
        "[rank]
limits = 5000.0
",
    )
    .unwrap();
    let out = mountsweep(&["rank", "t.parquet", "--sweep", "bad.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad.toml:2: `rank.limits`: expected a table of result columns"),
        "{err}"
    );
    let flags = [
        ("force_rms_q_n<=3", "did you mean `force_rms_n`?"),
        ("heat_j=3", "expected COLUMN<=VALUE or COLUMN>=VALUE"),
        ("heat_j<=lots", "`lots` is not a finite number"),
        ("t_fail_s>=1", "cannot be limited"),
    ];
    for (flag, needle) in flags {
        let out = mountsweep(
            &["rank", "t.parquet", "--limit", flag, "--csv", "x.csv"],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        assert!(err.contains(&format!("--limit {flag}:")), "{flag}: {err}");
        assert!(err.contains(needle), "{flag}: {err}");
        assert!(out.stdout.is_empty());
        assert!(!dir.path().join("x.csv").exists(), "nothing is written");
    }
}

#[test]
fn the_best_design_at_the_end_of_a_swept_range_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    write_hand_table(dir.path());
    // The best, b, has k1 = 2 of 1 … 5: inside.
    let (j, err) = rank_json(dir.path(), &[]);
    assert_eq!(j["warnings"], serde_json::json!([]));
    assert!(!err.contains("warning"), "{err}");
    // With force at most 5.5 N the best is a, at k1 = 1: the lower end.
    let (j, err) = rank_json(dir.path(), &["--limit", "force_rms_n<=5.5"]);
    let w = j["warnings"][0].as_str().unwrap();
    assert!(
        w.contains("mounts.k1 = 1 at the lower end") && w.contains("(1 … 5)"),
        "{w}"
    );
    assert!(err.contains(&format!("warning: {w}")), "{err}");
    // A sweep file's axis is the range: 1 … 10 puts k1 = 1 at its lower end, 0.5 … 10 not.
    for (values, warned) in [("[1.0, 2.0, 10.0]", true), ("[0.5, 1.0, 10.0]", false)] {
        std::fs::write(
            dir.path().join("s.toml"),
            format!("[[axis]]\nkey = \"mounts.k1\"\nvalues = {values}\n"),
        )
        .unwrap();
        let (j, _) = rank_json(
            dir.path(),
            &["--sweep", "s.toml", "--limit", "force_rms_n<=5.5"],
        );
        let w = j["warnings"].as_array().unwrap();
        assert_eq!(!w.is_empty(), warned, "{values}: {w:?}");
        if warned {
            assert!(
                w[0].as_str()
                    .unwrap()
                    .contains("of its swept range (1 … 10)")
            );
        }
    }
    // A factor's range: within 2 % of an end counts.
    std::fs::write(
        dir.path().join("f.toml"),
        "[design]\nmethod = \"lhs\"\nn = 4\n[[factor]]\nkey = \"mounts.k1\"\nrange = [0.95, 50.0]\n",
    )
    .unwrap();
    let (j, _) = rank_json(
        dir.path(),
        &["--sweep", "f.toml", "--limit", "force_rms_n<=5.5"],
    );
    let w = j["warnings"][0].as_str().unwrap();
    assert!(w.contains("within 2 % of the lower end"), "{w}");
}
