//! The sweep file (CONTRACT.md "Sweep file"): what to vary, how often, from which seed.
//!
//! Parsed by hand from the TOML tree rather than by serde, so that every problem names the
//! file, the line and the key, and all problems are reported at once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::design::{DesignTable, Factor, OptimizeTable};
use crate::model::keys;
use crate::model::{Place, Problem};
use crate::rank::Aggregate;

/// How far the weights of `[rank]` may sum from 1.
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-9;

/// Where the base model comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    Preset(String),
    /// A model file, resolved against the sweep file's folder.
    File(PathBuf),
}

/// How replicate seeds relate across designs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeedScope {
    /// Replicate r has the same random excitation for every design (common random numbers):
    /// comparisons between designs are paired.
    Common,
    /// Every design and replicate has its own excitation.
    Independent,
}

impl SeedScope {
    pub fn name(self) -> &'static str {
        match self {
            SeedScope::Common => "common",
            SeedScope::Independent => "independent",
        }
    }
}

/// One axis of the grid: one key (values, linspace, logspace) or several moving together (zip).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The dotted model keys this axis sets.
    pub keys: Vec<String>,
    /// `values[position][k]` is the value of `keys[k]` at that position.
    pub values: Vec<Vec<f64>>,
    /// Line of the axis in the sweep file.
    pub line: Option<usize>,
}

impl Axis {
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// The most values a `linspace` or `logspace` axis may have: every value is checked on the
/// model before anything runs, and a grid's designs are counted in 64 bits, so a longer axis
/// cannot be planned.
pub const MAX_AXIS_VALUES: u64 = 100_000;

/// A parsed sweep file. Its model keys are known to exist; whether their values make a valid
/// model is checked by [`Plan::expand`](super::Plan::expand).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepFile {
    pub path: PathBuf,
    /// Default output name: `results/<name>.parquet`.
    pub name: String,
    pub base: Base,
    /// Master seed.
    pub seed: u64,
    pub replicates: u32,
    pub seed_scope: SeedScope,
    /// `[set]`: fixed overrides of the base, in file order.
    pub set: Vec<(String, Value)>,
    pub axes: Vec<Axis>,
    /// `[[factor]]`: the factors of a sampled (`[design]`) or searched (`[optimize]`) sweep.
    pub factors: Vec<Factor>,
    /// `[design]`: how the factors' unit cube is sampled, instead of axes.
    pub design: Option<DesignTable>,
    /// `[optimize]`: the search `mountsweep optimize` runs over the factors.
    pub optimize: Option<OptimizeTable>,
    /// `[rank]`: limits for `mountsweep rank --sweep`.
    pub rank: RankTable,
    /// The file's text as it was read: kept in the results table's metadata, so a table says
    /// which sweep made it without the file.
    pub text: String,
    lines: BTreeMap<String, usize>,
}

/// Why a sweep could not be planned: bad input (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("cannot read sweep file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}", .0.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Problem>),
}

const TOP_KEYS: [&str; 11] = [
    "name",
    "base",
    "seed",
    "replicates",
    "seed_scope",
    "set",
    "axis",
    "design",
    "factor",
    "optimize",
    "rank",
];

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
    pub limits: Vec<crate::rank::ColumnLimit>,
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

impl SweepFile {
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Checks the text of a sweep file, named `path` in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Self, SweepError> {
        let table: Table = text.parse().map_err(|e: toml::de::Error| {
            SweepError::Invalid(vec![Problem {
                place: Place::File {
                    path: path.to_path_buf(),
                    line: e.span().map(|s| keys::line_of(text, s.start)),
                },
                key: String::new(),
                message: format!("TOML syntax error: {}", e.message().trim()),
            }])
        })?;
        let mut p = Parser {
            path: path.to_path_buf(),
            lines: keys::key_lines(text),
            problems: Vec::new(),
        };
        let mut file = p.sweep(&table);
        file.text = text.to_string();
        if p.problems.is_empty() {
            Ok(file)
        } else {
            Err(SweepError::Invalid(p.problems))
        }
    }

    /// The place of a key of the sweep file (`axis.2.values`, `set`, `replicates`).
    pub fn place(&self, key: &str) -> Place {
        place_in(&self.path, &self.lines, key)
    }

    /// The folder relative paths in the sweep file are resolved against.
    pub fn folder(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

fn place_in(path: &Path, lines: &BTreeMap<String, usize>, key: &str) -> Place {
    Place::File {
        path: path.to_path_buf(),
        line: keys::line_of_key(lines, key),
    }
}

pub(super) struct Parser {
    path: PathBuf,
    lines: BTreeMap<String, usize>,
    problems: Vec<Problem>,
}

impl Parser {
    /// The line of a key of the file.
    pub(super) fn line(&self, at: &str) -> Option<usize> {
        self.lines.get(at).copied()
    }

    /// `at` is where in the sweep file (for the line), `key` what the message names.
    pub(super) fn fail(&mut self, at: &str, key: &str, message: impl Into<String>) {
        self.problems.push(Problem {
            place: place_in(&self.path, &self.lines, at),
            key: key.to_string(),
            message: message.into(),
        });
    }

    fn sweep(&mut self, t: &Table) -> SweepFile {
        for (k, v) in t {
            if !TOP_KEYS.contains(&k.as_str()) {
                let message = model_key_at_top(k, v).unwrap_or_else(|| {
                    format!("unknown key; did you mean `{}`?", nearest(k, &TOP_KEYS))
                });
                self.fail(k, k, message);
            }
        }
        let stem = self
            .path
            .file_stem()
            .map_or("sweep".to_string(), |s| s.to_string_lossy().into_owned());
        let name = match t.get("name") {
            None => stem,
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(v) => {
                self.fail(
                    "name",
                    "name",
                    format!("expected a file name of letters, digits, `-`, `_` or `.`, got {v}"),
                );
                stem
            }
        };
        let base = match t.get("base") {
            None => Base::Preset("paper-classic".into()),
            Some(Value::String(s)) if crate::model::PRESETS.contains(&s.as_str()) => {
                Base::Preset(s.clone())
            }
            Some(Value::String(s)) if s.ends_with(".toml") => {
                let dir = self.path.parent().unwrap_or(Path::new("."));
                let file = dir.join(s);
                if !file.is_file() {
                    self.fail(
                        "base",
                        "base",
                        format!("model file {} does not exist", file.display()),
                    );
                }
                Base::File(file)
            }
            Some(v) => {
                self.fail(
                    "base",
                    "base",
                    format!(
                        "expected a preset ({}) or a model file ending in .toml, got {v}",
                        crate::model::PRESETS.join(", ")
                    ),
                );
                Base::Preset("paper-classic".into())
            }
        };
        let seed = match t.get("seed") {
            None => 0,
            Some(Value::Integer(i)) if *i >= 0 => *i as u64,
            Some(v) => {
                self.fail(
                    "seed",
                    "seed",
                    format!("expected a whole number ≥ 0, got {v}"),
                );
                0
            }
        };
        let replicates = match t.get("replicates") {
            None => 1,
            Some(Value::Integer(i)) if *i >= 1 && *i <= u32::MAX as i64 => *i as u32,
            Some(v) => {
                self.fail(
                    "replicates",
                    "replicates",
                    format!("expected a whole number ≥ 1, got {v}"),
                );
                1
            }
        };
        let seed_scope = match t.get("seed_scope") {
            None => SeedScope::Common,
            Some(Value::String(s)) if s == "common" => SeedScope::Common,
            Some(Value::String(s)) if s == "independent" => SeedScope::Independent,
            Some(v) => {
                self.fail(
                    "seed_scope",
                    "seed_scope",
                    format!("expected \"common\" or \"independent\", got {v}"),
                );
                SeedScope::Common
            }
        };
        let mut set = Vec::new();
        match t.get("set") {
            None => {}
            Some(Value::Table(s)) => {
                for (k, v) in flatten(s) {
                    let k = &k;
                    let v = &v;
                    let at = format!("set.{k}");
                    if !keys::is_valid_key(k) {
                        self.fail(&at, k, keys::unknown_key_problem(k));
                    } else if k == keys::SIGNAL_PATH_KEY {
                        set.push((
                            k.clone(),
                            keys::beside(v, self.path.parent().unwrap_or(Path::new(""))),
                        ));
                    } else {
                        set.push((k.clone(), v.clone()));
                    }
                }
            }
            Some(v) => self.fail(
                "set",
                "set",
                format!("expected a table of dotted keys, got {v}"),
            ),
        }
        let mut axes = Vec::new();
        match t.get("axis") {
            None => {}
            Some(Value::Array(items)) => {
                for (i, item) in items.iter().enumerate() {
                    if let Some(axis) = self.axis(i, item) {
                        axes.push(axis);
                    }
                }
            }
            Some(v) => self.fail("axis", "axis", format!("expected [[axis]] tables, got {v}")),
        }
        self.check_repeats(&axes);
        let factors = t.get("factor").map_or_else(Vec::new, |v| self.factors(v));
        let design = match t.get("design") {
            None => None,
            Some(Value::Table(d)) => self.design_table(d),
            Some(v) => {
                self.fail("design", "design", format!("expected a table, got {v}"));
                None
            }
        };
        let optimize = match t.get("optimize") {
            None => None,
            Some(Value::Table(o)) => Some(self.optimize_table(o)),
            Some(v) => {
                self.fail("optimize", "optimize", format!("expected a table, got {v}"));
                None
            }
        };
        self.check_design_space(t, &set, &factors);
        let rank = match t.get("rank") {
            None => RankTable::default(),
            Some(Value::Table(r)) => self.rank_table(r, &axes),
            Some(v) => {
                self.fail("rank", "rank", format!("expected a table, got {v}"));
                RankTable::default()
            }
        };
        SweepFile {
            path: self.path.clone(),
            name,
            base,
            seed,
            replicates,
            seed_scope,
            set,
            axes,
            factors,
            design,
            optimize,
            rank,
            text: String::new(),
            lines: self.lines.clone(),
        }
    }

    /// One way of saying what varies: axes, or factors that a `[design]` samples or an
    /// `[optimize]` searches; and a factor's key is not also fixed in `[set]`.
    fn check_design_space(&mut self, t: &Table, set: &[(String, Value)], factors: &[Factor]) {
        let has = |k: &str| t.contains_key(k);
        if has("axis") && (has("design") || has("factor")) {
            self.fail(
                if has("design") { "design" } else { "factor" },
                "axis",
                "a sweep file has either [[axis]] (a grid) or [design] and [[factor]] (sampled \
                 designs), not both",
            );
        }
        if has("design") && has("optimize") {
            self.fail(
                "optimize",
                "optimize",
                "a sweep file has either [design] (sampled designs) or [optimize] (a search), \
                 not both: put them in two files with the same [[factor]]s",
            );
        }
        if (has("design") || has("optimize")) && !has("factor") {
            let table = if has("design") { "design" } else { "optimize" };
            self.fail(
                table,
                "factor",
                format!("a [{table}] needs [[factor]] entries: key and range of each"),
            );
        }
        if has("factor") && !has("design") && !has("optimize") {
            self.fail(
                "factor",
                "factor",
                "[[factor]] entries need a [design] table (how to sample them) or an \
                 [optimize] table (how to search them)",
            );
        }
        for (i, f) in factors.iter().enumerate() {
            for k in &f.keys {
                if set.iter().any(|(s, _)| s == k) {
                    self.fail(
                        &format!("factor.{i}"),
                        k,
                        "the key is both fixed in [set] and varied by this factor; remove one",
                    );
                }
            }
        }
    }

    fn rank_table(&mut self, t: &Table, axes: &[Axis]) -> RankTable {
        const KEYS: [&str; 8] = [
            "fz_band_hz",
            "max_deform_xy_mm",
            "max_temp_rise_k",
            "limits",
            "by",
            "scenarios",
            "aggregate",
            "weights",
        ];
        let mut out = RankTable::default();
        for (k, v) in t {
            let at = format!("rank.{k}");
            let positive = |v: &Value| number(v).filter(|x| x.is_finite() && *x > 0.0);
            match k.as_str() {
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
                        for (key, message) in crate::rank::check_keys(axes, &out.scenarios) {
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
                    let near = nearest(k, &KEYS);
                    self.fail(
                        &at,
                        &at,
                        format!("unknown key; did you mean `rank.{near}`?"),
                    );
                }
            }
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

    /// `[rank.limits]`: `COLUMN = MAX` (the replicate mean at most MAX, in the column's unit)
    /// or `COLUMN = { min = …, max = … }` (either or both), for any result column or derived
    /// quantity.
    fn column_limits(&mut self, t: &Table) -> Vec<crate::rank::ColumnLimit> {
        let mut out = Vec::new();
        for (column, v) in t {
            let at = format!("rank.limits.{column}");
            if let Some(problem) = crate::rank::limit_column_problem(column) {
                self.fail(&at, &at, problem);
                continue;
            }
            let unit = crate::rank::unit(column);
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
                out.push(crate::rank::ColumnLimit {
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
        let (keys, list) = crate::rank::plan_order(axes, &r.scenarios);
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
            Value::Array(items) => {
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
                out
            }
            Value::Table(t) => {
                let mut out = vec![None; list.len()];
                for (name, item) in t {
                    let values: Option<Vec<f64>> =
                        name.split(',').map(|x| x.trim().parse().ok()).collect();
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
                    .zip(&names)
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
                out.into_iter().flatten().collect()
            }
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

    fn axis(&mut self, i: usize, item: &Value) -> Option<Axis> {
        let at = format!("axis.{i}");
        let line = self.lines.get(&at).copied();
        let Value::Table(t) = item else {
            self.fail(&at, "axis", "expected a table");
            return None;
        };
        const AXIS_KEYS: [&str; 5] = ["key", "values", "linspace", "logspace", "zip"];
        for k in t.keys() {
            if !AXIS_KEYS.contains(&k.as_str()) {
                let near = nearest(k, &AXIS_KEYS);
                self.fail(
                    &format!("{at}.{k}"),
                    &format!("axis.{k}"),
                    format!("unknown key; did you mean `{near}`?"),
                );
            }
        }
        let kinds: Vec<&str> = ["values", "linspace", "logspace", "zip"]
            .into_iter()
            .filter(|k| t.contains_key(*k))
            .collect();
        if kinds.len() != 1 {
            // Named by the axis's model key when it has one, and by the keys that clash.
            let name = match t.get("key") {
                Some(Value::String(k)) => k.clone(),
                _ => "axis".to_string(),
            };
            let at_kind = kinds.get(1).map_or(at.clone(), |k| format!("{at}.{k}"));
            self.fail(
                &at_kind,
                &name,
                format!(
                    "expected exactly one of `values`, `linspace`, `logspace` or `zip`, got {}",
                    if kinds.is_empty() {
                        "none".to_string()
                    } else {
                        kinds
                            .iter()
                            .map(|k| format!("`axis.{k}`"))
                            .collect::<Vec<_>>()
                            .join(" and ")
                    }
                ),
            );
            return None;
        }
        let kind = kinds[0];
        let kind_at = format!("{at}.{kind}");
        if kind == "zip" {
            if t.contains_key("key") {
                self.fail(&at, "axis.key", "a `zip` axis names its keys inside `zip`");
            }
            let Some(Value::Table(z)) = t.get("zip") else {
                self.fail(
                    &kind_at,
                    "axis.zip",
                    "expected a table of keys to lists of numbers",
                );
                return None;
            };
            if z.is_empty() {
                self.fail(&kind_at, "axis.zip", "expected at least one key");
                return None;
            }
            let mut keys_out = Vec::new();
            let mut columns = Vec::new();
            for (k, v) in z {
                let at_k = format!("{kind_at}.{k}");
                if !keys::is_valid_key(k) {
                    self.fail(&at_k, k, keys::unknown_key_problem(k));
                    continue;
                }
                if let Some(values) = self.numbers(&at_k, k, v) {
                    keys_out.push(k.clone());
                    columns.push(values);
                }
            }
            if columns.len() != z.len() {
                return None;
            }
            let n = columns[0].len();
            if columns.iter().any(|c| c.len() != n) {
                let lens: Vec<String> = keys_out
                    .iter()
                    .zip(&columns)
                    .map(|(k, c)| format!("`{k}` has {}", c.len()))
                    .collect();
                self.fail(
                    &kind_at,
                    "axis.zip",
                    format!("the lists must have the same length: {}", lens.join(", ")),
                );
                return None;
            }
            let values = (0..n)
                .map(|p| columns.iter().map(|c| c[p]).collect())
                .collect();
            return Some(Axis {
                keys: keys_out,
                values,
                line,
            });
        }
        let key = match t.get("key") {
            Some(Value::String(k)) if keys::is_valid_key(k) => k.clone(),
            Some(Value::String(k)) => {
                self.fail(&format!("{at}.key"), k, keys::unknown_key_problem(k));
                return None;
            }
            Some(v) => {
                self.fail(
                    &format!("{at}.key"),
                    "axis.key",
                    format!("expected a dotted model key, got {v}"),
                );
                return None;
            }
            None => {
                self.fail(
                    &at,
                    "axis.key",
                    format!("an axis with `{kind}` needs `key`"),
                );
                return None;
            }
        };
        let values = match kind {
            "values" => self.numbers(&kind_at, &key, &t["values"])?,
            _ => self.space(&kind_at, &key, kind, &t[kind])?,
        };
        Some(Axis {
            keys: vec![key],
            values: values.into_iter().map(|v| vec![v]).collect(),
            line,
        })
    }

    /// A non-empty list of finite numbers.
    fn numbers(&mut self, at: &str, key: &str, v: &Value) -> Option<Vec<f64>> {
        let Value::Array(items) = v else {
            self.fail(at, key, format!("expected a list of numbers, got {v}"));
            return None;
        };
        if items.is_empty() {
            self.fail(at, key, "expected at least one value, got an empty list");
            return None;
        }
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            match number(item) {
                Some(x) if x.is_finite() => out.push(x),
                Some(x) => {
                    self.fail(
                        at,
                        key,
                        format!("item {}: expected a finite number, got {x}", i + 1),
                    );
                    return None;
                }
                None => {
                    self.fail(
                        at,
                        key,
                        format!("item {}: expected a number, got {item}", i + 1),
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    /// `linspace` or `logspace` = [start, stop, count], both ends included.
    fn space(&mut self, at: &str, key: &str, kind: &str, v: &Value) -> Option<Vec<f64>> {
        let form = format!("expected `{kind} = [start, stop, count]`");
        let Value::Array(items) = v else {
            self.fail(at, key, format!("{form}, got {v}"));
            return None;
        };
        if items.len() != 3 {
            self.fail(at, key, format!("{form}, got {} items", items.len()));
            return None;
        }
        let (Some(a), Some(b)) = (number(&items[0]), number(&items[1])) else {
            self.fail(at, key, format!("{form}: start and stop must be numbers"));
            return None;
        };
        if !a.is_finite() || !b.is_finite() {
            self.fail(
                at,
                key,
                format!("{form}: start and stop must be finite, got {a} and {b}"),
            );
            return None;
        }
        let count = match &items[2] {
            Value::Integer(n) if *n >= 1 && *n as u64 <= MAX_AXIS_VALUES => *n as usize,
            Value::Integer(n) if *n >= 1 => {
                self.fail(
                    at,
                    key,
                    format!(
                        "{form}: count must be at most {MAX_AXIS_VALUES} (each value is checked \
                         on the model before the sweep runs), got {n}"
                    ),
                );
                return None;
            }
            other => {
                self.fail(
                    at,
                    key,
                    format!("{form}: count must be a whole number ≥ 1, got {other}"),
                );
                return None;
            }
        };
        if kind == "logspace" && (a <= 0.0 || b <= 0.0) {
            self.fail(
                at,
                key,
                format!("logspace bounds must be > 0, got {a} and {b}"),
            );
            return None;
        }
        Some(spaced(a, b, count, kind == "logspace"))
    }

    /// A key on two axes has no meaning; a key in `[set]` and on an axis takes the axis's values.
    fn check_repeats(&mut self, axes: &[Axis]) {
        let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, axis) in axes.iter().enumerate() {
            for k in &axis.keys {
                if let Some(first) = seen.insert(k, i) {
                    self.fail(
                        &format!("axis.{i}"),
                        k,
                        format!("the same key is on axis {} and axis {}", first + 1, i + 1),
                    );
                }
            }
        }
    }
}

/// `[set]` as dotted keys: a table that is no model key is the tables on the way to one
/// (`[set.thermal] alpha = …` and `thermal.alpha = …` unquoted both mean "thermal.alpha").
fn flatten(t: &Table) -> Vec<(String, Value)> {
    fn walk(prefix: &str, t: &Table, out: &mut Vec<(String, Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                Value::Table(inner) if !keys::is_valid_key(&key) => walk(&key, inner, out),
                _ => out.push((key, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", t, &mut out);
    out
}

/// The message for a model key or table written at the top of a sweep file (`[thermal]`,
/// `"mounts.k1" = …`), where only sweep keys stand: where it belongs instead, with its keys as
/// `[set]` writes them. None for a key that is nothing of the model's.
fn model_key_at_top(k: &str, v: &Value) -> Option<String> {
    if keys::is_valid_key(k) {
        return Some(format!(
            "belongs under `[set]` as `\"{k}\" = …` (a fixed value) or on an `[[axis]]` as \
             `key = \"{k}\"` (values to sweep): a sweep file names model keys only there"
        ));
    }
    let inside = format!("{k}.");
    let example = keys::valid_keys().iter().find(|v| v.starts_with(&inside))?;
    let given: Vec<String> = match v {
        Value::Table(t) => keys::present_keys(t)
            .into_iter()
            .map(|leaf| {
                let key = format!("{k}.{leaf}");
                if keys::is_valid_key(&key) {
                    format!("`\"{key}\"`")
                } else {
                    let near = keys::nearest_keys(&key)[0];
                    format!("`\"{near}\"` (for `{key}`, no model key)")
                }
            })
            .collect(),
        _ => Vec::new(),
    };
    let given = if given.is_empty() {
        format!("`\"{example}\"`")
    } else {
        given.join(", ")
    };
    Some(format!(
        "belongs under `[set]` as {given}: a sweep file sets a model table's keys in [set], \
         dotted and quoted, or sweeps them on an `[[axis]]`"
    ))
}

pub(super) fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `count` values from `a` to `b` inclusive, evenly or geometrically spaced; the ends exact.
pub fn spaced(a: f64, b: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![a];
    }
    let last = (count - 1) as f64;
    (0..count)
        .map(|i| {
            if i == 0 {
                a
            } else if i == count - 1 {
                b
            } else if log {
                10f64.powf(a.log10() + (b.log10() - a.log10()) * i as f64 / last)
            } else {
                a + (b - a) * i as f64 / last
            }
        })
        .collect()
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('.')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}

pub(super) fn nearest<'a>(key: &str, options: &[&'a str]) -> &'a str {
    options
        .iter()
        .copied()
        .max_by(|a, b| strsim::jaro_winkler(key, a).total_cmp(&strsim::jaro_winkler(key, b)))
        .expect("a non-empty list")
}
