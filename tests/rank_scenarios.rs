//! Ranking over operating conditions (scenario keys), against a table worked by hand here:
//! three designs (`mounts.k1` = 1, 2, 3) × two scenarios (`excitation.frame.amplitude` =
//! 0.005, 0.02) × three replicates; then the binary on it and on the shipped grid, and the bad
//! `[rank]` tables.

use mountsweep::rank::{self, Aggregate, Conditions, Limits, Ranking};
use mountsweep::sweep::store::{Kind, TableMeta, frame, write_table};
use mountsweep::sweep::{COLUMNS, JobRow, RowStatus};

mod common;
use common::{mountsweep, text};

const AMP: &str = "excitation.frame.amplitude";
const LO: f64 = 0.005;
const HI: f64 = 0.02;

fn keys() -> Vec<String> {
    vec!["mounts.k1".to_string(), AMP.to_string()]
}

/// A row of design `k1` in scenario `amp`, replicate `r` (seed 100 + r: common random
/// numbers), every metric 1.0 but the heat and the vertical frequency.
fn row(k1: f64, amp: f64, r: u32, status: &str, heat: f64, fz: f64) -> JobRow {
    let metrics = COLUMNS
        .iter()
        .map(|c| match c.name {
            "f_z_hz" => Some(fz),
            _ if status != "ok" => None,
            "heat_j" => Some(heat),
            _ => Some(1.0),
        })
        .collect();
    JobRow {
        plan_index: 0,
        job_key: format!("{k1}-{amp}-{r}"),
        design_id: format!("{k1}-{amp}"),
        replicate: r,
        seed: 100 + r as u64,
        status: RowStatus::parse(status).expect("a status word"),
        error: None,
        elapsed_s: 0.1,
        params: vec![k1, amp],
        metrics,
        sample_index: None,
        iteration: None,
    }
}

/// Heat per replicate in (0.005, 0.02):
///
/// | design | k1 | 0.005      | 0.02       | mean of the two  | 0.9/0.1 weighted     | worst      |
/// |--------|----|------------|------------|------------------|----------------------|------------|
/// | a      | 1  | 24, 26, 28 | 20, 22, 24 | 22, 24, 26 → 24  | 23.6, 25.6, 27.6 → 25.6 | 24, 26, 28 → 26 |
/// | b      | 2  | 11, 11, 31 | 25, 30, 29 | 18, 20.5, 30 → 22.8333 | 12.4, 12.9, 30.8 → 18.7 | 25, 30, 31 → 28.6667 |
/// | c      | 3  | 4, 5, 6    | 50, 52, 54 | 27, 28.5, 30 → 28.5 | 8.6, 9.7, 10.8 → 9.7 | 50, 52, 54 → 52 |
///
/// so the orders are b, a, c (mean), c, b, a (weighted) and a, b, c (worst). b's worst is
/// per replicate: its third replicate's worst is the smooth road (31 > 29), and the mean of
/// its worst replicates (28.6667) is not the worse scenario's mean (28). The vertical mode is
/// at 10 Hz but for c on the rough road (12 Hz).
fn table() -> Vec<JobRow> {
    let heat = [
        (1.0, [24.0, 26.0, 28.0], [20.0, 22.0, 24.0]),
        (2.0, [11.0, 11.0, 31.0], [25.0, 30.0, 29.0]),
        (3.0, [4.0, 5.0, 6.0], [50.0, 52.0, 54.0]),
    ];
    let mut rows = Vec::new();
    for (k1, lo, hi) in heat {
        for r in 0..3 {
            rows.push(row(k1, LO, r as u32, "ok", lo[r], 10.0));
            let fz = if k1 == 3.0 { 12.0 } else { 10.0 };
            rows.push(row(k1, HI, r as u32, "ok", hi[r], fz));
        }
    }
    rows
}

fn conditions(aggregate: Aggregate, weights: Option<Vec<f64>>) -> Conditions {
    Conditions {
        keys: vec![AMP.to_string()],
        aggregate,
        scenarios: Some(vec![vec![LO], vec![HI]]),
        weights,
    }
}

fn ranked(rows: &[JobRow], c: &Conditions, limits: &Limits) -> Ranking {
    let df = frame(rows, &keys()).unwrap();
    rank::rank_over(df, "heat_j", limits, Some(c)).unwrap()
}

/// The designs by k1 (a = 1, b = 2, c = 3) in rank order.
fn order(r: &Ranking) -> Vec<char> {
    r.designs
        .iter()
        .map(|d| (b'a' + d.params[0].1 as u8 - 1) as char)
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * b.abs().max(1.0)
}

/// t(0.975, 2) · s / √3: the half-width of a 95 % CI over three replicates.
fn half(s: f64) -> f64 {
    4.302653 * s / 3f64.sqrt()
}

#[test]
fn the_mean_over_scenarios_is_taken_per_replicate_and_designs_are_design_keys_only() {
    let r = ranked(
        &table(),
        &conditions(Aggregate::Mean, None),
        &Limits::default(),
    );
    assert_eq!(order(&r), ['b', 'a', 'c']);
    assert_eq!(r.param_keys, ["mounts.k1"]);
    let a = &r.designs[1];
    assert_eq!(a.params, [("mounts.k1".to_string(), 1.0)]);
    assert_eq!(
        a.design_id,
        mountsweep::sweep::plan::design_id(&[("mounts.k1".to_string(), 1.0)])
    );
    assert_eq!((a.replicates, a.failed), (3, 0));
    let h = a.stats["heat_j"];
    assert_eq!(h.n, 3);
    assert!(close(h.mean, 24.0) && close(h.std.unwrap(), 2.0), "{h:?}");
    // 24 ± 4.302653 · 2 / √3 = 24 ± 4.968276.
    let (lo, hi) = h.ci95.unwrap();
    assert!((lo - 19.031724).abs() < 1e-5 && (hi - 28.968276).abs() < 1e-5);
    assert_eq!(h.max, 26.0);
    let b = r.designs[0].stats["heat_j"];
    assert!(
        close(b.mean, 22.833333333333332) && close(b.std.unwrap(), 6.331139971074194),
        "{b:?}"
    );
    // Every metric is aggregated the same way: the 1.0 everywhere stays 1.0.
    assert!(close(a.stats["force_rms_x_n"].mean, 1.0));
    // Each scenario keeps its own statistics, in plan order; a's worst is the smooth road.
    assert_eq!(a.scenarios.len(), 2);
    assert_eq!(a.scenarios[0].params, [(AMP.to_string(), LO)]);
    assert!(close(a.scenarios[0].stats["heat_j"].mean, 26.0));
    assert!(close(a.scenarios[1].stats["heat_j"].mean, 22.0));
    assert_eq!(a.worst_scenario, Some(0));
    assert_eq!(r.designs[0].worst_scenario, Some(1));
    let setup = r.scenarios.as_ref().unwrap();
    assert_eq!(setup.keys, [AMP]);
    assert_eq!(setup.scenarios.len(), 2);
    assert!(r.designs.iter().all(|d| d.feasible));
}

#[test]
fn a_weighted_mean_is_a_duty_cycle_and_reorders_the_designs() {
    let r = ranked(
        &table(),
        &conditions(Aggregate::Weighted, Some(vec![0.9, 0.1])),
        &Limits::default(),
    );
    assert_eq!(order(&r), ['c', 'b', 'a']);
    let [c, b, a] = [0, 1, 2].map(|i| r.designs[i].stats["heat_j"]);
    assert!(close(c.mean, 9.7) && close(c.std.unwrap(), 1.1), "{c:?}");
    assert!(close(b.mean, 18.7) && close(b.max, 30.8), "{b:?}");
    assert!(close(a.mean, 25.6) && close(a.std.unwrap(), 2.0), "{a:?}");
    let (lo, hi) = c.ci95.unwrap();
    assert!(close(lo, 9.7 - half(1.1)) && close(hi, 9.7 + half(1.1)));
    // Paired by replicate on the weighted values: a − c = 15, 15.9, 16.8 → 15.9 ± 2.235724.
    let p = r.designs[2].vs_first.unwrap();
    assert_eq!(p.pairs, 3);
    assert!(close(p.mean, 15.9));
    let (lo, hi) = p.ci95.unwrap();
    assert!((hi - lo - 2.0 * 2.235724).abs() < 1e-5, "{lo} {hi}");
    assert!(p.significant());
    // b − c = 3.8, 3.2, 20: mean 9, s = 9.531, half-width 23.68: not distinguishable.
    let p = r.designs[1].vs_first.unwrap();
    assert!(close(p.mean, 9.0) && !p.significant());
}

#[test]
fn the_worst_case_is_the_largest_per_replicate_not_the_worst_scenario_mean() {
    let r = ranked(
        &table(),
        &conditions(Aggregate::Worst, None),
        &Limits::default(),
    );
    assert_eq!(order(&r), ['a', 'b', 'c']);
    let b = &r.designs[1];
    let h = b.stats["heat_j"];
    // max(11, 25), max(11, 30), max(31, 29) = 25, 30, 31: mean 28.6667, s = 3.214550.
    assert!(close(h.mean, 86.0 / 3.0) && close(h.max, 31.0), "{h:?}");
    assert!(close(h.std.unwrap(), 3.2145502536643185));
    assert!(close(b.scenarios[1].stats["heat_j"].mean, 28.0));
    // c − a: 26 in every replicate.
    let p = r.designs[2].vs_first.unwrap();
    assert!(close(p.mean, 26.0) && p.significant());
    // The Pareto front is that of the aggregates: only the heat differs, so a alone.
    let pareto: Vec<bool> = r.designs.iter().map(|d| d.pareto).collect();
    assert_eq!(pareto, [true, false, false]);
}

#[test]
fn limits_hold_in_every_scenario_and_the_violation_names_it() {
    let limits = Limits {
        fz_band_hz: Some((9.0, 11.0)),
        ..Limits::default()
    };
    let r = ranked(&table(), &conditions(Aggregate::Mean, None), &limits);
    // c's aggregate would sit at 11 Hz, inside the band; its rough road is at 12 Hz.
    assert_eq!(order(&r), ['b', 'a', 'c']);
    let c = &r.designs[2];
    assert!(!c.feasible && !c.pareto);
    assert!(close(c.stats["f_z_hz"].mean, 11.0));
    assert_eq!(c.violations.len(), 1);
    assert_eq!(
        c.violations[0].limit,
        "vertical natural frequency above the band (Hz) in excitation.frame.amplitude=0.02"
    );
    assert_eq!((c.violations[0].value, c.violations[0].bound), (12.0, 11.0));
    assert!(c.scenarios[0].feasible && !c.scenarios[1].feasible);
    assert!(r.designs[0].feasible && r.designs[1].feasible);
}

#[test]
fn a_missing_scenario_or_a_failed_job_in_one_makes_a_design_infeasible() {
    let mut rows = table();
    // d (k1 = 4) never ran on the rough road; e (k1 = 5) diverged there in replicate 1.
    for r in 0..3 {
        rows.push(row(4.0, LO, r, "ok", 1.0, 10.0));
        rows.push(row(5.0, LO, r, "ok", 1.0, 10.0));
        let status = if r == 1 { "diverged" } else { "ok" };
        rows.push(row(5.0, HI, r, status, 3.0, 10.0));
    }
    let r = ranked(
        &rows,
        &conditions(Aggregate::Mean, None),
        &Limits::default(),
    );
    let find = |k1: f64| r.designs.iter().find(|d| d.params[0].1 == k1).unwrap();
    let d = find(4.0);
    assert!(!d.feasible);
    assert_eq!((d.replicates, d.failed), (3, 3));
    assert!(!d.stats.contains_key("heat_j"), "no replicate is complete");
    assert_eq!(
        d.violations[0].describe(),
        "no jobs in excitation.frame.amplitude=0.02: the scenario is missing"
    );
    let e = find(5.0);
    assert!(!e.feasible);
    assert_eq!((e.replicates, e.failed), (3, 1));
    assert_eq!(
        e.violations[0].limit,
        "replicates that failed in excitation.frame.amplitude=0.02 (of 3)"
    );
    assert_eq!(e.violations[0].value, 1.0);
    // The complete replicates 0 and 2 are still averaged: (1 + 3) / 2 = 2.
    assert_eq!(e.stats["heat_j"].n, 2);
    assert!(close(e.stats["heat_j"].mean, 2.0));
    // The infeasible ones go last; the three complete designs keep their order.
    assert_eq!(&order(&r)[..3], ['b', 'a', 'c']);
}

#[test]
fn without_a_list_the_scenarios_are_the_tables_combinations_ascending() {
    let c = Conditions {
        keys: vec![AMP.to_string()],
        aggregate: Aggregate::Mean,
        scenarios: None,
        weights: None,
    };
    let r = ranked(&table(), &c, &Limits::default());
    assert_eq!(order(&r), ['b', 'a', 'c']);
    let setup = r.scenarios.unwrap();
    assert_eq!(
        setup.scenarios,
        [vec![(AMP.to_string(), LO)], vec![(AMP.to_string(), HI)]]
    );
    let df = frame(&table(), &keys()).unwrap();
    let bad = Conditions {
        keys: keys(),
        ..c.clone()
    };
    let e = rank::rank_over(df.clone(), "heat_j", &Limits::default(), Some(&bad)).unwrap_err();
    assert!(e.to_string().contains("no design keys"), "{e}");
    let bad = Conditions {
        keys: vec!["mounts.k2".into()],
        ..c
    };
    let e = rank::rank_over(df, "heat_j", &Limits::default(), Some(&bad)).unwrap_err();
    assert!(
        e.to_string().contains("`mounts.k2` is not a parameter"),
        "{e}"
    );
}

fn meta() -> TableMeta {
    TableMeta {
        plan_hash: "p".into(),
        model_fingerprint: "f".into(),
        version: "test".into(),
        shard: "0/1".into(),
        jobs: 18,
        ..TableMeta::default()
    }
}

/// The hand-worked table as `dir/t.parquet` and a sweep file `dir/NAME.toml` with its axes
/// and `rank` as its `[rank]` table.
fn setup(dir: &std::path::Path) {
    write_table(
        &dir.join("t.parquet"),
        &table(),
        &keys(),
        &meta(),
        Kind::Table,
    )
    .unwrap();
}

const AXES: &str = "[[axis]]\nkey = \"mounts.k1\"\nvalues = [1.0, 2.0, 3.0]\n\n[[axis]]\n\
                    key = \"excitation.frame.amplitude\"\nvalues = [0.005, 0.02]\n\n[rank]\n";

fn sweep(dir: &std::path::Path, name: &str, rank: &str) -> String {
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), format!("{AXES}{rank}")).unwrap();
    file
}

fn json(dir: &std::path::Path, args: &[&str]) -> serde_json::Value {
    let out = mountsweep(args, dir);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        text(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn k1s(j: &serde_json::Value) -> Vec<f64> {
    j["designs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["params"]["mounts.k1"].as_f64().unwrap())
        .collect()
}

#[test]
fn the_binary_takes_scenarios_from_the_sweep_file_and_flags_override_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d);
    // Weights keyed by the scenario's value (a table; `[0.9, 0.1]` would do the same).
    let s = sweep(
        d,
        "s",
        "scenarios = [\"excitation.frame.amplitude\"]\naggregate = \"weighted\"\n\
         weights = { \"0.005\" = 0.9, \"0.02\" = 0.1 }\nfz_band_hz = [9.0, 11.0]\n",
    );
    let j = json(d, &["rank", "t.parquet", "--sweep", &s, "--json"]);
    // c is lowest under the duty cycle but breaks the band on the rough road.
    assert_eq!(k1s(&j), [2.0, 1.0, 3.0]);
    assert_eq!(j["aggregate"], "weighted");
    assert_eq!(j["scenario_keys"], serde_json::json!([AMP]));
    assert_eq!(j["weights"], serde_json::json!([0.9, 0.1]));
    let c = &j["designs"][2];
    assert_eq!(c["feasible"], false);
    assert!(
        c["violations"][0]["limit"]
            .as_str()
            .unwrap()
            .ends_with("in excitation.frame.amplitude=0.02")
    );
    assert!(c["params"].get(AMP).is_none(), "design keys only");
    let scen = c["scenarios"].as_array().unwrap();
    assert_eq!(scen.len(), 2);
    assert_eq!(scen[1]["params"][AMP], 0.02);
    assert_eq!(scen[1]["feasible"], false);
    assert!((scen[1]["heat_j"]["mean"].as_f64().unwrap() - 52.0).abs() < 1e-12);
    assert_eq!(c["worst_scenario"][AMP], 0.02);
    assert!((c["heat_j"]["mean"].as_f64().unwrap() - 9.7).abs() < 1e-9);

    // --aggregate wins over the file; --scenario needs no sweep file.
    let j = json(
        d,
        &[
            "rank",
            "t.parquet",
            "--sweep",
            &s,
            "--aggregate",
            "worst",
            "--json",
        ],
    );
    assert_eq!(k1s(&j), [1.0, 2.0, 3.0]);
    let j = json(d, &["rank", "t.parquet", "--scenario", AMP, "--json"]);
    assert_eq!(k1s(&j), [2.0, 1.0, 3.0]);
    assert_eq!(j["aggregate"], "mean");

    // The table: design keys, the worst scenario; the CSV one row per design.
    let out = mountsweep(&["rank", "t.parquet", "--sweep", &s, "--csv", "all.csv"], d);
    let table = text(&out.stdout);
    assert!(
        table.contains("3 designs from 18 jobs, 2 feasible"),
        "{table}"
    );
    assert!(
        table.contains("each design over 2 scenarios (excitation.frame.amplitude = 0.005, 0.02)")
    );
    assert!(table.contains("worst scenario"), "{table}");
    let header = table.lines().nth(2).unwrap();
    assert!(
        header.contains("mounts.k1") && !header.contains(" excitation.frame.amplitude "),
        "{header}"
    );
    assert!(table.contains(
        "breaks vertical natural frequency above the band (Hz) in excitation.frame.amplitude=0.02"
    ));
    let csv = std::fs::read_to_string(d.join("all.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "a header and every design");
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for col in [
        "worst_scenario",
        "heat_j_mean@excitation.frame.amplitude=0.005",
        "heat_j_ci95_high@excitation.frame.amplitude=0.02",
        "failed@excitation.frame.amplitude=0.02",
        "feasible@excitation.frame.amplitude=0.02",
    ] {
        assert!(head.contains(&col), "{col}: {head:?}");
    }
    assert!(!head.contains(&AMP));

    // The scenario chart.
    let out = mountsweep(&["rank", "t.parquet", "--sweep", &s, "--plot", "pics"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(d.join("pics/by_scenario.png").is_file());
    assert!(!d.join("pics/by_excitation_frame_amplitude.png").exists());
}

#[test]
fn bad_rank_tables_exit_2_naming_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d);
    let scen = "scenarios = [\"excitation.frame.amplitude\"]\n";
    // The [rank] table starts on line 9, its first key on line 10.
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "unswept",
            "scenarios = [\"mounts.k2\"]\n".into(),
            vec![
                "unswept.toml:10",
                "`rank.scenarios`",
                "`mounts.k2` not a swept key",
            ],
        ),
        (
            "count",
            format!("{scen}aggregate = \"weighted\"\nweights = [0.5, 0.3, 0.2]\n"),
            vec![
                "count.toml:12",
                "`rank.weights`",
                "expected 2 weights",
                "got 3",
            ],
        ),
        (
            "sum",
            format!("{scen}aggregate = \"weighted\"\nweights = [0.7, 0.2]\n"),
            vec![
                "sum.toml:12",
                "`rank.weights`",
                "sum to 0.8999",
                "expected 1",
            ],
        ),
        (
            "negative",
            format!("{scen}aggregate = \"weighted\"\nweights = [1.5, -0.5]\n"),
            vec![
                "negative.toml:12",
                "`rank.weights`",
                "weight 2 (0.02) is negative",
            ],
        ),
        (
            "every",
            "scenarios = [\"mounts.k1\", \"excitation.frame.amplitude\"]\n".into(),
            vec!["every.toml:10", "`rank.scenarios`", "every swept key"],
        ),
        (
            "unweighted",
            format!("{scen}weights = [0.5, 0.5]\n"),
            vec![
                "unweighted.toml:11",
                "`rank.weights`",
                "set aggregate = \"weighted\"",
            ],
        ),
        (
            "noweights",
            format!("{scen}aggregate = \"weighted\"\n"),
            vec![
                "noweights.toml:11",
                "`rank.aggregate`",
                "needs `rank.weights`",
            ],
        ),
        (
            "unknownvalue",
            format!(
                "{scen}aggregate = \"weighted\"\nweights = {{ \"0.005\" = 0.5, \"0.03\" = 0.5 }}\n"
            ),
            vec!["unknownvalue.toml:12", "`0.03` is not a scenario"],
        ),
        (
            "aggregate",
            format!("{scen}aggregate = \"max\"\n"),
            vec!["aggregate.toml:11", "`rank.aggregate`", "\"worst\""],
        ),
        (
            "noscenarios",
            "aggregate = \"worst\"\n".into(),
            vec!["noscenarios.toml:10", "needs `rank.scenarios`"],
        ),
    ];
    for (name, body, needles) in cases {
        let file = sweep(d, name, &body);
        for args in [
            vec!["rank", "t.parquet", "--sweep", file.as_str()],
            vec!["plan", file.as_str()],
        ] {
            let out = mountsweep(&args, d);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{name} {args:?}: {err}");
            for n in &needles {
                assert!(err.contains(n), "{name} {args:?}: `{n}` not in {err}");
            }
            assert!(out.stdout.is_empty(), "{name}");
        }
    }
    // Flags: a key that is not swept, weights for other scenarios, --aggregate with nothing to
    // aggregate over.
    let s = sweep(
        d,
        "good",
        &format!("{scen}aggregate = \"weighted\"\nweights = [0.5, 0.5]\n"),
    );
    let cases: [(&[&str], &[&str]); 4] = [
        (
            &["--sweep", &s, "--scenario", "mounts.k2"],
            &["--scenario mounts.k2", "not a swept key", "good.toml"],
        ),
        (
            &["--sweep", &s, "--scenario", "mounts.k1"],
            &[
                "good.toml:12",
                "`rank.weights` are for the scenarios of excitation.frame.amplitude",
            ],
        ),
        (
            &["--aggregate", "worst"],
            &["--aggregate worst: no scenario keys"],
        ),
        (
            &["--scenario", "mounts.k2"],
            &["scenario key `mounts.k2` is not a parameter of the table"],
        ),
    ];
    for (flags, needles) in cases {
        let mut args = vec!["rank", "t.parquet"];
        args.extend_from_slice(flags);
        let out = mountsweep(&args, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
        }
    }
}

/// The shipped grid, shortened: its `[rank]` table names the amplitude a scenario, so its 100
/// jobs' designs rank as 25 (c1, k1) pairs over 4 roads, weighted 0.4, 0.3, 0.2, 0.1.
#[test]
fn the_shipped_grid_ranks_mount_designs_over_its_amplitudes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/grid.toml")).unwrap();
    let short = grid.replace(
        "\"solver.steps\" = 131072",
        "\"solver.steps\" = 4096\n\"spectral.enabled\" = false",
    );
    assert_ne!(short, grid);
    std::fs::write(d.join("grid.toml"), short).unwrap();
    let out = mountsweep(&["run", "grid.toml", "--quiet"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j = json(
        d,
        &[
            "rank",
            "results/grid.parquet",
            "--sweep",
            "grid.toml",
            "--json",
        ],
    );
    let designs = j["designs"].as_array().unwrap();
    assert_eq!(designs.len(), 25);
    assert_eq!(j["weights"], serde_json::json!([0.4, 0.3, 0.2, 0.1]));
    for d in designs {
        let params = d["params"].as_object().unwrap();
        assert_eq!(params.len(), 2, "{params:?}");
        assert!(params.contains_key("mounts.c1") && params.contains_key("mounts.k1"));
        let scen = d["scenarios"].as_array().unwrap();
        let amps: Vec<f64> = scen
            .iter()
            .map(|s| s["params"][AMP].as_f64().unwrap())
            .collect();
        assert_eq!(amps, [0.002, 0.005, 0.01, 0.02], "plan order");
        // With every replicate complete, the mean of the weighted heats is the weighted mean of
        // the scenarios' mean heats.
        let weighted: f64 = scen
            .iter()
            .zip([0.4, 0.3, 0.2, 0.1])
            .map(|(s, w)| w * s["heat_j"]["mean"].as_f64().unwrap())
            .sum();
        let mean = d["heat_j"]["mean"].as_f64().unwrap();
        assert!((mean - weighted).abs() < 1e-9 * mean, "{mean} {weighted}");
        assert_eq!(
            d["worst_scenario"][AMP], 0.02,
            "the roughest road heats most"
        );
    }
}
