//! Ranking the designs of a results table: statistics over replicates (polars, lazy), opt-in
//! design limits, the Pareto front, and paired differences under common random numbers.
//!
//! A replicate whose value of a metric is missing or not finite (NaN, ±∞) failed for that
//! metric: it is left out of the metric's statistics, counted in [`DesignRank::missing`], and
//! makes the design infeasible when the metric is the ranking's, a limit's or an objective's.

use std::collections::BTreeMap;

use polars::prelude::*;

use crate::sweep::{COLUMNS, IDENTITY, is_result};

mod scenarios;
pub use scenarios::{
    Aggregate, Conditions, ScenarioRank, ScenarioSetup, check_keys, label, plan_order,
};

/// Per-job quantities derived for the limits and the Pareto front.
pub const DERIVED: [&str; 3] = ["deform_peak_xy_m", "deform_peak_max_m", "force_rms_n"];

/// Opt-in design limits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// Band for the natural frequency of the mode dominant in z (Hz).
    pub fz_band_hz: Option<(f64, f64)>,
    /// Largest mean peak horizontal (x, y) mount deformation (m).
    pub max_deform_xy_m: Option<f64>,
    /// Largest mean steady temperature rise of a mount (K).
    pub max_temp_rise_k: Option<f64>,
}

/// Mean, sample standard deviation, 95 % confidence interval of the mean (Student t), and the
/// worst (largest) replicate, over the replicates that finished.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    pub n: usize,
    pub mean: f64,
    /// None with fewer than two replicates.
    pub std: Option<f64>,
    pub ci95: Option<(f64, f64)>,
    pub max: f64,
}

impl Stat {
    /// From the mean, the sample standard deviation and the count.
    pub fn new(n: usize, mean: f64, std: Option<f64>, max: f64) -> Self {
        let ci95 = std.filter(|_| n >= 2).map(|s| {
            let half = t_975(n - 1) * s / (n as f64).sqrt();
            (mean - half, mean + half)
        });
        Self {
            n,
            mean,
            std: std.filter(|_| n >= 2),
            ci95,
            max,
        }
    }
}

/// A limit a design breaks, and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub limit: String,
    /// The design's value and the bound it passes.
    pub value: f64,
    pub bound: f64,
}

impl Violation {
    pub fn describe(&self) -> String {
        if self.value.is_nan() && self.bound.is_nan() {
            return self.limit.clone();
        }
        format!(
            "{}: {:.4} vs {:.4} (by {:.3})",
            self.limit,
            self.value,
            self.bound,
            (self.value - self.bound).abs()
        )
    }
}

/// Mean and 95 % CI of the per-replicate differences to the first design (paired by replicate,
/// under common random numbers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    pub pairs: usize,
    pub mean: f64,
    pub ci95: Option<(f64, f64)>,
}

impl Paired {
    /// Whether the difference is distinguishable from zero at 95 %.
    pub fn significant(&self) -> bool {
        self.ci95.is_some_and(|(lo, hi)| lo > 0.0 || hi < 0.0)
    }
}

/// One design's line in the ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRank {
    pub rank: usize,
    pub design_id: String,
    pub params: Vec<(String, f64)>,
    /// Replicates in the table, and those that failed (diverged or error).
    pub replicates: usize,
    pub failed: usize,
    pub feasible: bool,
    pub violations: Vec<Violation>,
    pub pareto: bool,
    /// Statistics of every metric (and the derived quantities) with at least one value.
    pub stats: BTreeMap<String, Stat>,
    /// Replicates that finished (status ok) without a finite value, by metric.
    pub missing: BTreeMap<String, usize>,
    /// Against the first design, for the next few (`by` metric).
    pub vs_first: Option<Paired>,
    /// With scenarios: each of the design's scenarios, in plan order (empty without).
    pub scenarios: Vec<ScenarioRank>,
    /// With scenarios: the index in `scenarios` of the one with the largest mean `by`.
    pub worst_scenario: Option<usize>,
}

/// A ranking of a table's designs.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking {
    pub by: String,
    pub param_keys: Vec<String>,
    pub designs: Vec<DesignRank>,
    /// Whether replicate r had the same seed in every design (common random numbers).
    pub common_seeds: bool,
    /// The operating conditions the designs were aggregated over (None: every swept key is a
    /// design key, as without scenarios).
    pub scenarios: Option<ScenarioSetup>,
}

/// Why a table could not be ranked (bad input, exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum RankError {
    #[error("not a mountsweep results table: {0}")]
    NotResults(String),
    #[error("the table has no rows")]
    Empty,
    #[error("--by {0}: no such metric; the metrics are {1}")]
    UnknownMetric(String, String),
    #[error("scenario key `{0}` is not a parameter of the table; its parameters are {1}")]
    UnknownScenario(String, String),
    #[error(
        "every parameter of the table ({0}) is a scenario key: no design keys are left to rank"
    )]
    NoDesignKeys(String),
    #[error("{0}")]
    Polars(#[from] PolarsError),
}

/// The unit of a metric, from its name's suffix (`heat_j` → J).
pub fn unit(metric: &str) -> &'static str {
    let suffixes = [
        ("_j", "J"),
        ("_w", "W"),
        ("_hz", "Hz"),
        ("_m", "m"),
        ("_n", "N"),
        ("_k", "K"),
    ];
    suffixes
        .iter()
        .find(|(s, _)| metric.ends_with(s))
        .map_or("", |(_, u)| u)
}

/// How many designs after the first get a paired comparison.
pub const PAIRED: usize = 5;

/// Ranks the designs of `table` by the mean of `by` (ascending), feasible ones first.
pub fn rank(table: DataFrame, by: &str, limits: &Limits) -> Result<Ranking, RankError> {
    rank_over(table, by, limits, None)
}

/// [`rank`], with the designs' operating conditions aggregated when `conditions` names them:
/// a design is then a combination of the other swept keys, its metrics per replicate the
/// aggregate over its scenarios, and it is feasible only if every limit holds in every
/// scenario.
pub fn rank_over(
    table: DataFrame,
    by: &str,
    limits: &Limits,
    conditions: Option<&Conditions>,
) -> Result<Ranking, RankError> {
    let (param_keys, metrics) = columns(&table, by)?;
    let names: Vec<String> = table
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let jobs = with_derived(table.lazy(), &names);
    let common_seeds = common_seeds(&jobs)?;
    let (param_keys, mut out, per_replicate, scenario) = match conditions {
        None => {
            let (mut designs, per_replicate) = summarise(jobs, &param_keys, &metrics, by, limits)?;
            for d in &mut designs {
                d.violations = violations_with_failures(d, by, limits);
                d.feasible = d.violations.is_empty() && d.stats.contains_key(by);
            }
            (param_keys, designs, per_replicate, None)
        }
        Some(c) => {
            let over = scenarios::over_scenarios(jobs, &param_keys, &metrics, by, limits, c)?;
            (
                over.design_keys,
                over.designs,
                over.per_replicate,
                Some(over.setup),
            )
        }
    };

    // Feasible first, then by the mean of `by`; ties by design id, so the order is total.
    let key = |d: &DesignRank| d.stats.get(by).map_or(f64::INFINITY, |s| s.mean);
    out.sort_by(|a, b| {
        b.feasible
            .cmp(&a.feasible)
            .then(key(a).total_cmp(&key(b)))
            .then(a.design_id.cmp(&b.design_id))
    });
    for (i, d) in out.iter_mut().enumerate() {
        d.rank = i + 1;
    }
    mark_pareto(&mut out);
    if common_seeds && !out.is_empty() {
        pair_with_first(&mut out, &per_replicate, by)?;
    }
    Ok(Ranking {
        by: by.to_string(),
        param_keys,
        designs: out,
        common_seeds,
        scenarios: scenario,
    })
}

/// The parameter columns and the metrics (with the derived ones) of a results table.
fn columns(table: &DataFrame, by: &str) -> Result<(Vec<String>, Vec<String>), RankError> {
    let names: Vec<String> = table
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    for need in ["design_id", "replicate", "seed", "status", "heat_j"] {
        if !names.iter().any(|n| n == need) {
            return Err(RankError::NotResults(format!("no column `{need}`")));
        }
    }
    if table.height() == 0 {
        return Err(RankError::Empty);
    }
    let param_keys: Vec<String> = names
        .iter()
        .filter(|n| !IDENTITY.contains(&n.as_str()) && !is_result(n))
        .cloned()
        .collect();
    let metrics: Vec<String> = COLUMNS
        .iter()
        .filter(|c| names.iter().any(|n| n == c.name))
        .map(|c| c.name.to_string())
        .chain(DERIVED.iter().map(|d| d.to_string()))
        .collect();
    if !metrics.iter().any(|m| m == by) {
        return Err(RankError::UnknownMetric(by.to_string(), metrics.join(", ")));
    }
    Ok((param_keys, metrics))
}

/// The jobs with non-finite values made null (a NaN or ±∞ is no value: never averaged,
/// counted as missing) and the [`DERIVED`] quantities.
fn with_derived(jobs: LazyFrame, names: &[String]) -> LazyFrame {
    // Null where either is missing or NaN: a comparison with NaN decides nothing.
    let larger = |a: Expr, b: Expr| {
        when(a.clone().gt_eq(b.clone()))
            .then(a.clone())
            .when(b.clone().gt(a))
            .then(b)
            .otherwise(lit(NULL).cast(DataType::Float64))
    };
    let square = |c: &str| col(c) * col(c);
    let finite = |c: &str| {
        when(col(c).is_finite())
            .then(col(c))
            .otherwise(lit(NULL).cast(DataType::Float64))
            .alias(c)
    };
    let measured: Vec<Expr> = COLUMNS
        .iter()
        .filter(|c| names.iter().any(|n| n == c.name))
        .map(|c| finite(c.name))
        .collect();
    jobs.with_columns(measured).with_columns([
        larger(col("deform_peak_x_m"), col("deform_peak_y_m")).alias("deform_peak_xy_m"),
        larger(
            larger(col("deform_peak_x_m"), col("deform_peak_y_m")),
            col("deform_peak_z_m"),
        )
        .alias("deform_peak_max_m"),
        (square("force_rms_x_n") + square("force_rms_y_n") + square("force_rms_z_n"))
            .sqrt()
            .alias("force_rms_n"),
    ])
}

/// Whether replicate r had the same seed in every design (common random numbers).
fn common_seeds(jobs: &LazyFrame) -> Result<bool, RankError> {
    let seeds = jobs
        .clone()
        .select([col("replicate"), col("seed")])
        .unique(None, UniqueKeepStrategy::First)
        .collect()?;
    let r = seeds.column("replicate")?.cast(&DataType::UInt32)?;
    let r = r.u32()?;
    let distinct: std::collections::HashSet<u32> = r.iter().flatten().collect();
    Ok(distinct.len() == seeds.height())
}

/// Every design of `jobs` (grouped by `design_id`) with its parameters, its counts of
/// replicates and failures and the statistics of each metric over the replicates that
/// finished; not yet checked against limits nor ordered. Also the `by` value of each design
/// and replicate that finished, for the paired differences.
fn summarise(
    jobs: LazyFrame,
    param_keys: &[String],
    metrics: &[String],
    by: &str,
    limits: &Limits,
) -> Result<(Vec<DesignRank>, DataFrame), RankError> {
    // Every design, with its parameters and its counts of replicates and failures.
    let mut per_design: Vec<Expr> = param_keys.iter().map(|k| col(k.as_str()).first()).collect();
    per_design.push(col("replicate").count().alias("__replicates"));
    per_design.push(
        col("status")
            .neq(lit("ok"))
            .cast(DataType::UInt32)
            .sum()
            .alias("__failed"),
    );
    let designs = jobs
        .clone()
        .group_by([col("design_id")])
        .agg(per_design)
        .sort(["design_id"], SortMultipleOptions::default())
        .collect()?;

    // Statistics over the replicates that finished.
    let mut aggs = Vec::new();
    for m in metrics {
        let c = || col(m.as_str());
        aggs.push(c().mean().alias(format!("{m}__mean")));
        aggs.push(c().std(1).alias(format!("{m}__std")));
        aggs.push(c().max().alias(format!("{m}__max")));
        aggs.push(c().count().alias(format!("{m}__n")));
    }
    let ok = jobs.filter(col("status").eq(lit("ok")));
    let stats = ok
        .clone()
        .group_by([col("design_id")])
        .agg(aggs)
        .collect()?;
    let per_replicate = ok
        .select([col("design_id"), col("replicate"), col(by)])
        .collect()?;

    // Each column is taken out of its frame once, then read by index.
    let stats_row: BTreeMap<String, usize> = {
        let ids = stats.column("design_id")?.str()?.clone();
        ids.iter()
            .enumerate()
            .filter_map(|(i, id)| id.map(|id| (id.to_string(), i)))
            .collect()
    };
    let param_values: Vec<Vec<Option<f64>>> = param_keys
        .iter()
        .map(|k| floats(&designs, k))
        .collect::<Result<_, _>>()?;
    let replicate_counts = floats(&designs, "__replicates")?;
    let failure_counts = floats(&designs, "__failed")?;
    let metric_stats: Vec<[Vec<Option<f64>>; 4]> = metrics
        .iter()
        .map(|m| {
            Ok([
                floats(&stats, &format!("{m}__n"))?,
                floats(&stats, &format!("{m}__mean"))?,
                floats(&stats, &format!("{m}__std"))?,
                floats(&stats, &format!("{m}__max"))?,
            ])
        })
        .collect::<Result<_, RankError>>()?;
    let ids = designs.column("design_id")?.str()?.clone();
    let mut out = Vec::with_capacity(designs.height());
    for (i, id) in ids.iter().enumerate() {
        let id = id.unwrap_or_default().to_string();
        let params = param_keys
            .iter()
            .zip(&param_values)
            .map(|(k, v)| (k.clone(), v[i].unwrap_or(f64::NAN)))
            .collect();
        let replicates = replicate_counts[i].unwrap_or(0.0) as usize;
        let failed = failure_counts[i].unwrap_or(0.0) as usize;
        let mut design_stats = BTreeMap::new();
        let mut missing = BTreeMap::new();
        let finished = replicates.saturating_sub(failed);
        for (m, [n, mean, std, max]) in metrics.iter().zip(&metric_stats) {
            let row = stats_row.get(&id).copied();
            let n = row.and_then(|r| n[r]).unwrap_or(0.0) as usize;
            // A metric no replicate has (spectra off, no [thermal]) is not asked for, unless
            // the ranking judges by it.
            if finished > n && (n > 0 || judged(m, by, limits)) {
                missing.insert(m.clone(), finished - n);
            }
            if let (Some(row), true) = (row, n > 0)
                && let (Some(mean), Some(max)) = (mean[row], max[row])
            {
                design_stats.insert(m.clone(), Stat::new(n, mean, std[row], max));
            }
        }
        out.push(DesignRank {
            rank: 0,
            design_id: id,
            params,
            replicates,
            failed,
            feasible: false,
            violations: Vec::new(),
            pareto: false,
            stats: design_stats,
            missing,
            vs_first: None,
            scenarios: Vec::new(),
            worst_scenario: None,
        });
    }
    Ok((out, per_replicate))
}

/// A column of `df` as floats.
fn floats(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>, RankError> {
    Ok(df
        .column(name)?
        .cast(&DataType::Float64)?
        .f64()?
        .iter()
        .collect())
}

/// The limits a design breaks, after the failed replicates if there are any.
fn violations_with_failures(d: &DesignRank, by: &str, limits: &Limits) -> Vec<Violation> {
    let mut v = violations(&d.stats, limits);
    // A replicate without a finite value of a metric the ranking judges by.
    for (m, k) in &d.missing {
        if judged(m, by, limits) {
            v.push(Violation {
                limit: format!("replicates without a finite {m} (of {})", d.replicates),
                value: *k as f64,
                bound: 0.0,
            });
        }
    }
    if d.failed > 0 {
        v.insert(
            0,
            Violation {
                limit: format!("replicates that failed (of {})", d.replicates),
                value: d.failed as f64,
                bound: 0.0,
            },
        );
    }
    v
}

/// Whether `metric` decides a design's feasibility or place: the ranking's, a limit's, an
/// objective of the Pareto front.
fn judged(metric: &str, by: &str, limits: &Limits) -> bool {
    metric == by
        || OBJECTIVES.contains(&metric)
        || (limits.fz_band_hz.is_some() && metric == "f_z_hz")
        || (limits.max_deform_xy_m.is_some() && metric == "deform_peak_xy_m")
        || (limits.max_temp_rise_k.is_some() && metric == "temp_rise_max_k")
}

fn violations(stats: &BTreeMap<String, Stat>, limits: &Limits) -> Vec<Violation> {
    let mut v = Vec::new();
    if let (Some((lo, hi)), Some(s)) = (limits.fz_band_hz, stats.get("f_z_hz")) {
        if s.mean < lo {
            v.push(Violation {
                limit: "vertical natural frequency below the band (Hz)".into(),
                value: s.mean,
                bound: lo,
            });
        } else if s.mean > hi {
            v.push(Violation {
                limit: "vertical natural frequency above the band (Hz)".into(),
                value: s.mean,
                bound: hi,
            });
        }
    }
    if let (Some(max), Some(s)) = (limits.max_deform_xy_m, stats.get("deform_peak_xy_m"))
        && s.mean > max
    {
        v.push(Violation {
            limit: "horizontal peak deformation (m)".into(),
            value: s.mean,
            bound: max,
        });
    }
    if let Some(max) = limits.max_temp_rise_k {
        match stats.get("temp_rise_max_k") {
            Some(s) if s.mean > max => v.push(Violation {
                limit: "mount temperature rise (K)".into(),
                value: s.mean,
                bound: max,
            }),
            Some(_) => {}
            None => v.push(Violation {
                limit: "mount temperature rise (K): no [thermal] in the model".into(),
                value: f64::NAN,
                bound: max,
            }),
        }
    }
    v
}

/// The objectives of the Pareto front, all to be made small.
pub const OBJECTIVES: [&str; 3] = ["heat_j", "force_rms_n", "deform_peak_max_m"];

/// Marks the designs that no other design dominates (as good in every objective, better in
/// one), among the feasible designs with every objective.
fn mark_pareto(designs: &mut [DesignRank]) {
    let point = |d: &DesignRank| -> Option<[f64; 3]> {
        let mut p = [0.0; 3];
        for (k, o) in OBJECTIVES.iter().enumerate() {
            p[k] = d.stats.get(*o)?.mean;
        }
        Some(p)
    };
    let points: Vec<Option<[f64; 3]>> = designs
        .iter()
        .map(|d| if d.feasible { point(d) } else { None })
        .collect();
    for i in 0..designs.len() {
        let Some(p) = points[i] else { continue };
        let dominated = points
            .iter()
            .flatten()
            .any(|q| q.iter().zip(&p).all(|(a, b)| a <= b) && q.iter().zip(&p).any(|(a, b)| a < b));
        designs[i].pareto = !dominated;
    }
}

fn pair_with_first(
    designs: &mut [DesignRank],
    per_replicate: &DataFrame,
    by: &str,
) -> Result<(), RankError> {
    let ids = per_replicate.column("design_id")?.str()?.clone();
    let reps = per_replicate.column("replicate")?.cast(&DataType::UInt32)?;
    let reps = reps.u32()?.clone();
    let vals = per_replicate.column(by)?.cast(&DataType::Float64)?;
    let vals = vals.f64()?.clone();
    let mut by_design: BTreeMap<&str, BTreeMap<u32, f64>> = BTreeMap::new();
    for ((id, r), v) in ids.iter().zip(reps.iter()).zip(vals.iter()) {
        if let (Some(id), Some(r), Some(v)) = (id, r, v) {
            by_design.entry(id).or_default().insert(r, v);
        }
    }
    let Some(first) = by_design.get(designs[0].design_id.as_str()).cloned() else {
        return Ok(());
    };
    for d in designs.iter_mut().skip(1).take(PAIRED) {
        let Some(other) = by_design.get(d.design_id.as_str()) else {
            continue;
        };
        let diffs: Vec<f64> = first
            .iter()
            .filter_map(|(r, a)| other.get(r).map(|b| b - a))
            .collect();
        if diffs.is_empty() {
            continue;
        }
        let n = diffs.len();
        let mean = diffs.iter().sum::<f64>() / n as f64;
        let ci95 = (n >= 2).then(|| {
            let var = diffs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let half = t_975(n - 1) * var.sqrt() / (n as f64).sqrt();
            (mean - half, mean + half)
        });
        d.vs_first = Some(Paired {
            pairs: n,
            mean,
            ci95,
        });
    }
    Ok(())
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom: a table to 30, then the
/// Cornish–Fisher expansion about the normal quantile (error below 1e-5 there).
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
        2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
        2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
        2.048407, 2.045230, 2.042272,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => TABLE[df - 1],
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let n = df as f64;
            let z3 = z.powi(3);
            let z5 = z.powi(5);
            let z7 = z.powi(7);
            z + (z3 + z) / (4.0 * n)
                + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
                + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n * n * n)
        }
    }
}
