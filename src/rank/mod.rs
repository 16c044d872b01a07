//! Ranking the designs of a results table: statistics over replicates (polars, lazy), opt-in
//! design limits, the Pareto front, and paired differences under common random numbers.
//!
//! A replicate whose value of a metric is missing or not finite (NaN, ±∞) failed for that
//! metric: it is left out of the metric's statistics, counted in [`DesignRank::missing`], and
//! makes the design infeasible when the metric is the ranking's, a limit's or an objective's.
//!
//! This file holds the ranking's vocabulary (what sweep files share of it is re-exported from
//! [`crate::sweep::rank_table`]) and its one entry, [`rank_over`]; the phases live
//! beside it: reading the table into per-design statistics (`table`), the limits and how
//! replicates failed (`limits`), the Pareto front (`pareto`), Student-t statistics and paired
//! differences (`stats`), operating conditions (`scenarios`) and the warnings about designs
//! at the end of their swept range (`edges`).

use std::collections::BTreeMap;

use polars::prelude::*;

pub use crate::sweep::rank_table::{
    Aggregate, ColumnLimit, DERIVED, check_keys, limit_column_problem, limit_columns, plan_order,
    unit,
};

mod edges;
mod limits;
mod pareto;
mod scenarios;
mod stats;
mod table;

pub use edges::{EDGE_SHARE, SweptRange, edge_warnings};
pub use limits::{FailedReplicate, Violation, describe_failures};
pub use pareto::OBJECTIVES;
pub use scenarios::{Conditions, ScenarioRank, ScenarioSetup, label};
pub use stats::{Paired, Stat, t_975};

/// Opt-in design limits.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Limits {
    /// Band for the natural frequency of the mode dominant in z (Hz).
    pub fz_band_hz: Option<(f64, f64)>,
    /// Largest mean peak horizontal (x, y) mount deformation (m).
    pub max_deform_xy_m: Option<f64>,
    /// Largest mean steady temperature rise of a mount (K).
    pub max_temp_rise_k: Option<f64>,
    /// Bounds on the replicate mean of any result column (`[rank.limits]`, `--limit`).
    pub columns: Vec<ColumnLimit>,
}

/// Merges `over` into `base`: for each column, a bound `over` gives replaces `base`'s on the
/// same side (the command line's `--limit` over the sweep file's `[rank.limits]`).
pub fn merge_column_limits(base: &[ColumnLimit], over: &[ColumnLimit]) -> Vec<ColumnLimit> {
    let mut out: Vec<ColumnLimit> = base.to_vec();
    for o in over {
        match out.iter_mut().find(|l| l.column == o.column) {
            Some(l) => {
                l.min = o.min.or(l.min);
                l.max = o.max.or(l.max);
            }
            None => out.push(o.clone()),
        }
    }
    out
}

/// One design's line in the ranking.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DesignRank {
    pub rank: usize,
    pub design_id: String,
    pub params: Vec<(String, f64)>,
    /// Replicates in the table, and those that failed (diverged or error).
    pub replicates: usize,
    pub failed: usize,
    /// How each failed replicate failed, by replicate.
    pub failures: Vec<FailedReplicate>,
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
#[non_exhaustive]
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
#[non_exhaustive]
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
    let (param_keys, metrics) = table::columns(&table, by)?;
    let names: Vec<String> = table
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let jobs = table::with_derived(table.lazy(), &names);
    let common_seeds = table::common_seeds(&jobs)?;
    let (param_keys, mut out, per_replicate, scenario) = match conditions {
        None => {
            let (mut designs, per_replicate) =
                table::summarise(jobs, &param_keys, &metrics, by, limits)?;
            for d in &mut designs {
                d.violations = limits::violations_with_failures(d, by, limits);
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
    pareto::mark_pareto(&mut out);
    if common_seeds && !out.is_empty() {
        stats::pair_with_first(&mut out, &per_replicate, by)?;
    }
    Ok(Ranking {
        by: by.to_string(),
        param_keys,
        designs: out,
        common_seeds,
        scenarios: scenario,
    })
}
