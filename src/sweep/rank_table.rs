//! The rank vocabulary a sweep file speaks: the `[rank]` table (design limits, the metric,
//! the scenarios and how they are aggregated) and what parsing it needs to know of ranking —
//! which columns a limit may name, their units, which swept keys may be scenarios and their
//! order. Below both the sweep file and the ranking, so that [`mod@crate::rank`] imports it and
//! the sweep file never imports the ranking.

use toml::{Table, Value};

use super::axis::Axis;
use super::parse::{Parser, nearest, number};
use super::row::{COLUMNS, is_result};

/// Per-job quantities derived for the limits and the Pareto front.
pub const DERIVED: [&str; 3] = ["deform_peak_xy_m", "deform_peak_max_m", "force_rms_n"];

/// A bound on the replicate mean of one result column or derived quantity, in its unit: the
/// mean must be at least `min` and at most `max`.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnLimit {
    pub column: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// The columns a [`ColumnLimit`] may name: every result column that measures a design, and
/// the [`DERIVED`] quantities.
pub fn limit_columns() -> Vec<&'static str> {
    COLUMNS
        .iter()
        .filter(|c| c.metric)
        .map(|c| c.name)
        .chain(DERIVED)
        .collect()
}

/// Why `column` cannot carry a limit, with the nearest one that can; None when it can.
pub fn limit_column_problem(column: &str) -> Option<String> {
    let names = limit_columns();
    if names.contains(&column) {
        return None;
    }
    if is_result(column) {
        return Some(format!(
            "`{column}` describes how a job ended, not the design: it cannot be limited"
        ));
    }
    let near = names
        .iter()
        .max_by(|a, b| strsim::jaro_winkler(column, a).total_cmp(&strsim::jaro_winkler(column, b)))
        .expect("there are result columns");
    Some(format!(
        "`{column}` is not a result column; did you mean `{near}`? (a limit bounds the \
         replicate mean of a result column or of {})",
        DERIVED.join(", ")
    ))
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

/// How a design's metric is taken over its scenarios, replicate by replicate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Aggregate {
    /// The plain mean over the scenarios (default).
    #[default]
    Mean,
    /// The mean with `[rank] weights`: a duty cycle.
    Weighted,
    /// The largest over the scenarios: the worst condition.
    Worst,
}

impl Aggregate {
    /// The names of the sweep file and the flag.
    pub const NAMES: [&'static str; 3] = ["mean", "weighted", "worst"];

    pub fn name(self) -> &'static str {
        match self {
            Aggregate::Mean => "mean",
            Aggregate::Weighted => "weighted",
            Aggregate::Worst => "worst",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [Aggregate::Mean, Aggregate::Weighted, Aggregate::Worst]
            .into_iter()
            .find(|a| a.name() == s)
    }
}

/// What is wrong with naming `keys` the scenarios of a sweep with these axes, as (key,
/// message) pairs: a key not swept or named twice, a key on a `zip` axis whose other keys are
/// design keys, or no design key left.
pub fn check_keys(axes: &[Axis], keys: &[String]) -> Vec<(String, String)> {
    let mut problems = Vec::new();
    let swept: Vec<&str> = axes
        .iter()
        .flat_map(|a| a.keys.iter().map(String::as_str))
        .collect();
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].contains(k) {
            problems.push((k.clone(), "named twice".to_string()));
        } else if !swept.contains(&k.as_str()) {
            let hint = swept
                .iter()
                .max_by(|a, b| strsim::jaro_winkler(k, a).total_cmp(&strsim::jaro_winkler(k, b)))
                .map_or("the sweep has no axes".to_string(), |near| {
                    format!(
                        "did you mean `{near}`? The swept keys are {}",
                        swept.join(", ")
                    )
                });
            problems.push((k.clone(), format!("not a swept key; {hint}")));
        }
    }
    for axis in axes {
        let named: Vec<&String> = axis.keys.iter().filter(|k| keys.contains(k)).collect();
        if !named.is_empty() && named.len() < axis.keys.len() {
            let others: Vec<&str> = axis
                .keys
                .iter()
                .filter(|k| !keys.contains(k))
                .map(String::as_str)
                .collect();
            problems.push((
                named[0].clone(),
                format!(
                    "is on a zip axis with {}, which move with it: name every key of that axis a \
                     scenario, or none",
                    others.join(", ")
                ),
            ));
        }
    }
    if problems.is_empty() && !swept.is_empty() && swept.iter().all(|k| keys.iter().any(|s| s == k))
    {
        problems.push((
            keys[0].clone(),
            format!(
                "every swept key ({}) is a scenario: leave at least one design key to rank",
                swept.join(", ")
            ),
        ));
    }
    problems
}

/// The scenario keys in axis order and each scenario's values of them, in the order `plan`
/// enumerates designs (last axis fastest). `keys` must have passed [`check_keys`].
pub fn plan_order(axes: &[Axis], keys: &[String]) -> (Vec<String>, Vec<Vec<f64>>) {
    let axes: Vec<&Axis> = axes
        .iter()
        .filter(|a| a.keys.iter().any(|k| keys.contains(k)))
        .collect();
    let ordered: Vec<String> = axes.iter().flat_map(|a| a.keys.clone()).collect();
    let mut list: Vec<Vec<f64>> = vec![Vec::new()];
    for axis in axes {
        list = list
            .into_iter()
            .flat_map(|head| {
                axis.values.iter().map(move |v| {
                    let mut s = head.clone();
                    s.extend(v);
                    s
                })
            })
            .collect();
    }
    (ordered, list)
}

/// How far the weights of `[rank]` may sum from 1.
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-9;

/// The `[rank]` table: design limits and the ranking metric `mountsweep rank --sweep` uses
/// (its flags override them).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RankTable {
    /// Band for the natural frequency of the mode dominant in z (Hz).
    pub fz_band_hz: Option<(f64, f64)>,
    /// Largest mean peak horizontal mount deformation (mm).
    pub max_deform_xy_mm: Option<f64>,
    /// Largest mean steady temperature rise of a mount (K).
    pub max_temp_rise_k: Option<f64>,
    /// `[rank.limits]`: bounds on the replicate mean of any result column.
    pub limits: Vec<ColumnLimit>,
    /// Metric to rank by.
    pub by: Option<String>,
    /// Swept keys that are operating conditions, not design choices (empty: none).
    pub scenarios: Vec<String>,
    /// How a design's metrics are taken over its scenarios (default: mean).
    pub aggregate: Option<Aggregate>,
    /// With `aggregate = "weighted"`: one weight per scenario, in plan order (last axis
    /// fastest), from a list or from a table keyed by the scenarios' values; they sum to 1.
    pub weights: Option<Vec<f64>>,
}

/// The keys of `[rank]`.
const RANK_KEYS: [&str; 8] = [
    "fz_band_hz",
    "max_deform_xy_mm",
    "max_temp_rise_k",
    "limits",
    "by",
    "scenarios",
    "aggregate",
    "weights",
];

impl Parser {
    /// The `[rank]` table.
    pub(super) fn rank_table(&mut self, t: &Table, axes: &[Axis]) -> RankTable {
        let mut out = RankTable::default();
        for (k, v) in t {
            self.rank_entry(&mut out, k, v, axes);
        }
        if let Some(v) = t.get("weights") {
            out.weights = self.weights(v, axes, &out);
        }
        if out.scenarios.is_empty() {
            for k in ["aggregate", "weights"]
                .into_iter()
                .filter(|k| t.contains_key(*k))
            {
                let at = format!("rank.{k}");
                self.fail(
                    &at,
                    &at,
                    "needs `rank.scenarios`: the swept keys to aggregate over",
                );
            }
        } else if out.aggregate == Some(Aggregate::Weighted) && !t.contains_key("weights") {
            self.fail(
                "rank.aggregate",
                "rank.aggregate",
                "\"weighted\" needs `rank.weights`, one per scenario in plan order",
            );
        }
        out
    }

    /// One key `k` of `[rank]` with its value, into `out` (the weights are read after the
    /// rest, which they depend on).
    fn rank_entry(&mut self, out: &mut RankTable, k: &str, v: &Value, axes: &[Axis]) {
        let at = format!("rank.{k}");
        let positive = |v: &Value| number(v).filter(|x| x.is_finite() && *x > 0.0);
        match k {
            "fz_band_hz" => match v {
                Value::Array(a) if a.len() == 2 => match (positive(&a[0]), positive(&a[1])) {
                    (Some(lo), Some(hi)) if lo < hi => out.fz_band_hz = Some((lo, hi)),
                    _ => self.fail(
                        &at,
                        &at,
                        format!("expected [low, high] in Hz, 0 < low < high, got {v}"),
                    ),
                },
                _ => self.fail(&at, &at, format!("expected [low, high] in Hz, got {v}")),
            },
            "max_deform_xy_mm" | "max_temp_rise_k" => match positive(v) {
                Some(x) if k == "max_deform_xy_mm" => out.max_deform_xy_mm = Some(x),
                Some(x) => out.max_temp_rise_k = Some(x),
                None => self.fail(&at, &at, format!("expected a number > 0, got {v}")),
            },
            "limits" => match v {
                Value::Table(l) => out.limits = self.column_limits(l),
                _ => self.fail(
                    &at,
                    &at,
                    format!(
                        "expected a table of result columns, e.g. [rank.limits] \
                         force_rms_z_n = 5000.0, got {v}"
                    ),
                ),
            },
            "by" => match v {
                Value::String(s) => out.by = Some(s.clone()),
                _ => self.fail(&at, &at, format!("expected a metric name, got {v}")),
            },
            "scenarios" => match v {
                Value::Array(a) if a.iter().all(Value::is_str) => {
                    out.scenarios = a
                        .iter()
                        .filter_map(|s| s.as_str().map(String::from))
                        .collect();
                    for (key, message) in check_keys(axes, &out.scenarios) {
                        self.fail(&at, &at, format!("`{key}` {message}"));
                    }
                }
                _ => self.fail(&at, &at, format!("expected a list of swept keys, got {v}")),
            },
            "aggregate" => match v.as_str().and_then(Aggregate::parse) {
                Some(a) => out.aggregate = Some(a),
                None => self.fail(
                    &at,
                    &at,
                    format!(
                        "expected one of \"{}\", got {v}",
                        Aggregate::NAMES.join("\", \"")
                    ),
                ),
            },
            "weights" => {}
            _ => {
                let near = nearest(k, &RANK_KEYS);
                self.fail(
                    &at,
                    &at,
                    format!("unknown key; did you mean `rank.{near}`?"),
                );
            }
        }
    }

    /// `[rank.limits]`: `COLUMN = MAX` (the replicate mean at most MAX, in the column's unit)
    /// or `COLUMN = { min = …, max = … }` (either or both), for any result column or derived
    /// quantity.
    fn column_limits(&mut self, t: &Table) -> Vec<ColumnLimit> {
        let mut out = Vec::new();
        for (column, v) in t {
            let at = format!("rank.limits.{column}");
            if let Some(problem) = limit_column_problem(column) {
                self.fail(&at, &at, problem);
                continue;
            }
            let unit = unit(column);
            let form = format!(
                "expected the largest mean ({column} = 5.0, in {}) or {{ min = …, max = … }}",
                if unit.is_empty() { "its unit" } else { unit }
            );
            let (min, max) = match v {
                Value::Table(b) => {
                    let mut bounds = [None, None];
                    for (k, x) in b {
                        let side = match k.as_str() {
                            "min" => 0,
                            "max" => 1,
                            _ => {
                                self.fail(
                                    &format!("{at}.{k}"),
                                    &format!("{at}.{k}"),
                                    format!(
                                        "unknown key; did you mean `{at}.{}`? A limit has min, \
                                         max or both",
                                        ["min", "max"]
                                            .into_iter()
                                            .min_by_key(|m| strsim::levenshtein(k, m))
                                            .expect("two names")
                                    ),
                                );
                                continue;
                            }
                        };
                        match number(x).filter(|x| x.is_finite()) {
                            Some(x) => bounds[side] = Some(x),
                            None => self.fail(
                                &format!("{at}.{k}"),
                                &format!("{at}.{k}"),
                                format!("expected a finite number, got {x}"),
                            ),
                        }
                    }
                    if b.is_empty() {
                        self.fail(&at, &at, format!("{form}, got an empty table"));
                    }
                    (bounds[0], bounds[1])
                }
                other => match number(other).filter(|x| x.is_finite()) {
                    Some(x) => (None, Some(x)),
                    None => {
                        self.fail(&at, &at, format!("{form}, got {other}"));
                        continue;
                    }
                },
            };
            if let (Some(lo), Some(hi)) = (min, max)
                && lo >= hi
            {
                self.fail(
                    &at,
                    &at,
                    format!("expected min < max, got min = {lo} and max = {hi}"),
                );
                continue;
            }
            if min.is_some() || max.is_some() {
                out.push(ColumnLimit {
                    column: column.clone(),
                    min,
                    max,
                });
            }
        }
        out
    }

    /// `[rank] weights`: a list in plan order or a table keyed by the scenarios' values
    /// (comma-separated, in the order of the scenario keys on the axes), each ≥ 0, summing to 1.
    /// Checked only when the scenarios are; weights without `aggregate = "weighted"` are an
    /// error, not ignored, since a duty cycle that silently does nothing changes the ranking.
    fn weights(&mut self, v: &Value, axes: &[Axis], r: &RankTable) -> Option<Vec<f64>> {
        let at = "rank.weights";
        if r.scenarios.is_empty() || self.problems.iter().any(|p| p.key == "rank.scenarios") {
            return None;
        }
        if r.aggregate != Some(Aggregate::Weighted) {
            let got = r
                .aggregate
                .map_or("not set (the default is \"mean\")".to_string(), |a| {
                    format!("\"{}\"", a.name())
                });
            self.fail(
                at,
                at,
                format!(
                    "weights are given but `rank.aggregate` is {got}: set aggregate = \"weighted\" \
                     or remove the weights"
                ),
            );
            return None;
        }
        let (keys, list) = plan_order(axes, &r.scenarios);
        let names: Vec<String> = list
            .iter()
            .map(|s| {
                s.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        let weights: Vec<f64> = match v {
            Value::Array(items) => self.weights_list(items, &keys, &list, &names)?,
            Value::Table(t) => self.weights_table(t, &keys, &list, &names)?,
            _ => {
                self.fail(
                    at,
                    at,
                    format!("expected a list of numbers or a table keyed by scenario, got {v}"),
                );
                return None;
            }
        };
        if let Some((i, w)) = weights.iter().enumerate().find(|(_, w)| **w < 0.0) {
            self.fail(
                at,
                at,
                format!(
                    "weight {} ({}) is negative, {w}: weights are ≥ 0",
                    i + 1,
                    names[i]
                ),
            );
            return None;
        }
        let sum: f64 = weights.iter().sum();
        if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
            self.fail(
                at,
                at,
                format!("the weights sum to {sum}, expected 1 (within {WEIGHT_SUM_TOLERANCE:e})"),
            );
            return None;
        }
        Some(weights)
    }

    /// `[rank] weights` as a list: one number per scenario of `keys`, in plan order (`list`,
    /// named `names` in messages).
    fn weights_list(
        &mut self,
        items: &[Value],
        keys: &[String],
        list: &[Vec<f64>],
        names: &[String],
    ) -> Option<Vec<f64>> {
        let at = "rank.weights";
        if items.len() != list.len() {
            self.fail(
                at,
                at,
                format!(
                    "expected {} weights, one per scenario of {} in plan order ({}), got {}",
                    list.len(),
                    keys.join(", "),
                    names.join("; "),
                    items.len()
                ),
            );
            return None;
        }
        let mut out = Vec::new();
        for (i, item) in items.iter().enumerate() {
            match number(item).filter(|x| x.is_finite()) {
                Some(x) => out.push(x),
                None => {
                    self.fail(
                        at,
                        at,
                        format!("item {}: expected a number, got {item}", i + 1),
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    /// `[rank] weights` as a table keyed by each scenario's values (`"0.5,80"`), every
    /// scenario of `list` given once.
    fn weights_table(
        &mut self,
        t: &Table,
        keys: &[String],
        list: &[Vec<f64>],
        names: &[String],
    ) -> Option<Vec<f64>> {
        let at = "rank.weights";
        let mut out = vec![None; list.len()];
        for (name, item) in t {
            let values: Option<Vec<f64>> = name.split(',').map(|x| x.trim().parse().ok()).collect();
            let found = values.filter(|x| x.len() == keys.len()).and_then(|x| {
                list.iter().position(|s| {
                    s.iter().zip(&x).all(|(a, b)| {
                        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
                    })
                })
            });
            let Some(i) = found else {
                self.fail(
                    at,
                    at,
                    format!(
                        "`{name}` is not a scenario of {}; the scenarios are {}",
                        keys.join(", "),
                        names.join("; ")
                    ),
                );
                return None;
            };
            match number(item).filter(|x| x.is_finite()) {
                Some(x) => out[i] = Some(x),
                None => {
                    self.fail(at, at, format!("`{name}`: expected a number, got {item}"));
                    return None;
                }
            }
        }
        let missing: Vec<&str> = out
            .iter()
            .zip(names)
            .filter(|(w, _)| w.is_none())
            .map(|(_, n)| n.as_str())
            .collect();
        if !missing.is_empty() {
            self.fail(
                at,
                at,
                format!(
                    "expected a weight for every scenario; missing: {}",
                    missing.join("; ")
                ),
            );
            return None;
        }
        Some(out.into_iter().flatten().collect())
    }
}
