//! Sampled and searched design spaces in a sweep file: the `[design]` table, the `[[factor]]`
//! entries and the `[optimize]` table, parsed with the same file:line:key diagnostics as the
//! rest of the sweep file.

use toml::{Table, Value};

use super::parse::{Parser, nearest, number};
use crate::explore::sample::{LhsCriterion, Method};
use crate::model::keys;

/// One factor of a sampled or searched design: the model keys it sets (together) and its
/// range; a unit-cube coordinate u maps to lo + u(hi − lo), or lo·(hi/lo)^u on a log scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    pub keys: Vec<String>,
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    /// Line of the `[[factor]]` in the sweep file.
    pub line: Option<usize>,
}

impl Factor {
    /// The factor's value at unit-cube coordinate `u`.
    pub fn value(&self, u: f64) -> f64 {
        crate::explore::sample::to_physical(u, self.lo, self.hi, self.log)
    }

    /// A name for tables and pictures: the key; keys that differ in one part only, that part
    /// joined (`mounts.1+2.z.c1`); else the first key and how many move with it.
    pub fn name(&self) -> String {
        if self.keys.len() == 1 {
            return self.keys[0].clone();
        }
        let parts: Vec<Vec<&str>> = self.keys.iter().map(|k| k.split('.').collect()).collect();
        let n = parts[0].len();
        let differ: Vec<usize> = (0..n)
            .filter(|&i| parts.iter().any(|p| p.len() != n || p[i] != parts[0][i]))
            .collect();
        if parts.iter().all(|p| p.len() == n) && differ.len() == 1 {
            let i = differ[0];
            let joined: Vec<&str> = parts.iter().map(|p| p[i]).collect();
            let mut out = parts[0].clone();
            let joined = joined.join("+");
            out[i] = &joined;
            return out.join(".");
        }
        format!("{} (+{} more)", self.keys[0], self.keys.len() - 1)
    }
}

/// The `[design]` table: how the unit cube is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignTable {
    pub method: Method,
    /// Base points (for Morris: trajectories).
    pub n: u64,
}

/// Whether the search makes the objective small or large.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Minimize,
    Maximize,
}

/// The `[optimize]` table: the search `mountsweep optimize` runs over the factors.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeTable {
    /// The results column whose replicate mean is the objective (default: `heat_j`).
    pub objective: String,
    pub sense: Sense,
    /// Designs evaluated in all, the initial ones included (default: 200).
    pub budget: u64,
    /// Designs of the space-filling start (default: 32).
    pub initial: u64,
    /// Fresh seeds for the final check of the best designs (default: 16; 0: none).
    pub validate: u32,
    /// How many of the best designs are validated (default: 3).
    pub finalists: usize,
}

impl Default for OptimizeTable {
    fn default() -> Self {
        Self {
            objective: "heat_j".into(),
            sense: Sense::Minimize,
            budget: 200,
            initial: 32,
            validate: 16,
            finalists: 3,
        }
    }
}

const DESIGN_KEYS: [&str; 6] = [
    "method",
    "n",
    "second_order",
    "trajectories",
    "levels",
    "criterion",
];
const FACTOR_KEYS: [&str; 4] = ["key", "keys", "range", "scale"];
const OPTIMIZE_KEYS: [&str; 7] = [
    "objective",
    "minimize",
    "maximize",
    "budget",
    "initial",
    "validate",
    "finalists",
];
const METHODS: [&str; 5] = ["sobol", "lhs", "random", "saltelli", "morris"];

impl Parser {
    fn whole(&mut self, at: &str, v: &Value, min: i64) -> Option<u64> {
        match v {
            Value::Integer(i) if *i >= min => Some(*i as u64),
            _ => {
                self.fail(at, at, format!("expected a whole number ≥ {min}, got {v}"));
                None
            }
        }
    }

    /// Unknown keys of table `t`, found at `at` in the file and named `table.key` (for
    /// `[[factor]]`: `factor.key`, the index is only for the line).
    fn unknown_keys(&mut self, t: &Table, at: &str, table: &str, known: &[&str]) {
        for k in t.keys() {
            if !known.contains(&k.as_str()) {
                let near = nearest(k, known);
                self.fail(
                    &format!("{at}.{k}"),
                    &format!("{table}.{k}"),
                    format!("unknown key; did you mean `{table}.{near}`?"),
                );
            }
        }
    }

    /// The `[design]` table.
    pub(super) fn design_table(&mut self, t: &Table) -> Option<DesignTable> {
        self.unknown_keys(t, "design", "design", &DESIGN_KEYS);
        let method = match t.get("method") {
            Some(Value::String(m)) if METHODS.contains(&m.as_str()) => m.as_str(),
            Some(v) => {
                let near = match v {
                    Value::String(m) => format!("; did you mean \"{}\"?", nearest(m, &METHODS)),
                    _ => String::new(),
                };
                self.fail(
                    "design.method",
                    "design.method",
                    format!("expected one of {}, got {v}{near}", METHODS.join(", ")),
                );
                return None;
            }
            None => {
                self.fail(
                    "design",
                    "design.method",
                    format!("a [design] needs `method` ({})", METHODS.join(", ")),
                );
                return None;
            }
        };
        let only = |p: &mut Self, key: &str, methods: &[&str]| {
            if t.contains_key(key) && !methods.contains(&method) {
                let at = format!("design.{key}");
                p.fail(
                    &at,
                    &at,
                    format!(
                        "`{key}` belongs to method {}, not {method}; remove it",
                        methods.join(" or ")
                    ),
                );
            }
        };
        only(self, "second_order", &["saltelli"]);
        only(self, "trajectories", &["morris"]);
        only(self, "levels", &["morris"]);
        only(self, "criterion", &["lhs"]);
        only(self, "n", &["sobol", "lhs", "random", "saltelli"]);
        let n = match (method, t.get("n")) {
            ("morris", _) => 0,
            (_, Some(v)) => self.whole("design.n", v, 1)?,
            (_, None) => {
                self.fail(
                    "design",
                    "design.n",
                    "a [design] needs `n`, the number of points",
                );
                return None;
            }
        };
        let method = self.method(method, t)?;
        Some(DesignTable { method, n })
    }

    /// The sampling method named `method` with its options from `[design]` (`t`).
    fn method(&mut self, method: &str, t: &Table) -> Option<Method> {
        let method = match method {
            "sobol" => Method::Sobol,
            "random" => Method::Random,
            "saltelli" => Method::Saltelli {
                second_order: match t.get("second_order") {
                    None => false,
                    Some(Value::Boolean(b)) => *b,
                    Some(v) => {
                        self.fail(
                            "design.second_order",
                            "design.second_order",
                            format!("expected true or false, got {v}"),
                        );
                        return None;
                    }
                },
            },
            "lhs" => Method::Lhs {
                criterion: match t.get("criterion") {
                    None => LhsCriterion::Classic,
                    Some(Value::String(c)) if c == "classic" => LhsCriterion::Classic,
                    Some(Value::String(c)) if c == "maximin" => LhsCriterion::Maximin,
                    Some(v) => {
                        self.fail(
                            "design.criterion",
                            "design.criterion",
                            format!("expected \"classic\" or \"maximin\", got {v}"),
                        );
                        return None;
                    }
                },
            },
            _ => {
                let trajectories = match t.get("trajectories") {
                    None => 20,
                    Some(v) => self.whole("design.trajectories", v, 2)?,
                };
                let levels = match t.get("levels") {
                    None => 4,
                    Some(v) => self.whole("design.levels", v, 2)?,
                };
                if levels % 2 != 0 || levels > u32::MAX as u64 {
                    self.fail(
                        "design.levels",
                        "design.levels",
                        format!("expected an even number of grid levels, got {levels}"),
                    );
                    return None;
                }
                Method::Morris {
                    trajectories,
                    levels: levels as u32,
                }
            }
        };
        Some(method)
    }

    /// The `[[factor]]` entries; a key on two factors is an error.
    pub(super) fn factors(&mut self, v: &Value) -> Vec<Factor> {
        let Value::Array(items) = v else {
            self.fail(
                "factor",
                "factor",
                format!("expected [[factor]] tables, got {v}"),
            );
            return Vec::new();
        };
        let mut out: Vec<Factor> = Vec::new();
        for (i, item) in items.iter().enumerate() {
            if let Some(f) = self.factor(i, item, &out) {
                out.push(f);
            }
        }
        out
    }

    /// `[[factor]]` number `i` (from 0), whose keys are on none of the factors before it
    /// (`before`).
    fn factor(&mut self, i: usize, item: &Value, before: &[Factor]) -> Option<Factor> {
        let at = format!("factor.{i}");
        let Value::Table(t) = item else {
            self.fail(&at, "factor", "expected a table");
            return None;
        };
        self.unknown_keys(t, &at, "factor", &FACTOR_KEYS);
        let keys_here = self.factor_keys(&at, t)?;
        let mut bad_key = false;
        for k in &keys_here {
            if !keys::is_valid_key(k) {
                self.fail(&at, k, keys::unknown_key_problem(k));
                bad_key = true;
            } else if let Some(j) = before.iter().position(|f| f.keys.contains(k)) {
                self.fail(
                    &at,
                    k,
                    format!("the same key is on factor {} and factor {}", j + 1, i + 1),
                );
                bad_key = true;
            }
        }
        let log = match t.get("scale") {
            None => false,
            Some(Value::String(s)) if s == "linear" => false,
            Some(Value::String(s)) if s == "log" => true,
            Some(v) => {
                let at = format!("{at}.scale");
                self.fail(
                    &at,
                    "factor.scale",
                    format!("expected \"linear\" or \"log\", got {v}"),
                );
                return None;
            }
        };
        let range_at = format!("{at}.range");
        let range = match t.get("range") {
            Some(Value::Array(r)) if r.len() == 2 => match (number(&r[0]), number(&r[1])) {
                (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() => Some((lo, hi)),
                _ => None,
            },
            _ => None,
        };
        let Some((lo, hi)) = range else {
            self.fail(
                &range_at,
                "factor.range",
                format!(
                    "expected range = [low, high] of finite numbers, got {}",
                    t.get("range")
                        .map_or("nothing".to_string(), |v| v.to_string())
                ),
            );
            return None;
        };
        if lo >= hi {
            self.fail(
                &range_at,
                "factor.range",
                format!("expected low < high, got [{lo}, {hi}]"),
            );
            return None;
        }
        if log && lo <= 0.0 {
            self.fail(
                &range_at,
                "factor.range",
                format!("a log scale needs bounds > 0, got [{lo}, {hi}]"),
            );
            return None;
        }
        // A value is lo·(hi/lo)^u: a ratio beyond the doubles would make every value ∞.
        if log && !(hi / lo).is_finite() {
            self.fail(
                &range_at,
                "factor.range",
                format!(
                    "a log scale needs high/low within the floating-point range (at most \
                     {:e}), got [{lo:e}, {hi:e}], a ratio of {:e}; narrow the range",
                    f64::MAX,
                    hi / lo
                ),
            );
            return None;
        }
        if bad_key {
            return None;
        }
        Some(Factor {
            keys: keys_here,
            lo,
            hi,
            log,
            line: self.line(&at),
        })
    }

    /// The keys of a `[[factor]]` at `at`: `key`, or a non-empty list `keys`.
    fn factor_keys(&mut self, at: &str, t: &Table) -> Option<Vec<String>> {
        match (t.get("key"), t.get("keys")) {
            (Some(Value::String(k)), None) => Some(vec![k.clone()]),
            (None, Some(Value::Array(ks))) if !ks.is_empty() => ks
                .iter()
                .map(|k| match k {
                    Value::String(k) => Some(k.clone()),
                    _ => None,
                })
                .collect::<Option<Vec<_>>>()
                .or_else(|| {
                    self.fail(&format!("{at}.keys"), "factor.keys", "expected dotted keys");
                    None
                }),
            (Some(_), Some(_)) => {
                self.fail(at, "factor.key", "give `key` or `keys`, not both");
                None
            }
            (None, None) => {
                self.fail(at, "factor.key", "a factor needs `key` (or `keys`)");
                None
            }
            (Some(v), None) | (None, Some(v)) => {
                self.fail(
                    at,
                    "factor.key",
                    format!("expected a dotted model key (or a list of them), got {v}"),
                );
                None
            }
        }
    }

    /// The `[optimize]` table.
    pub(super) fn optimize_table(&mut self, t: &Table) -> OptimizeTable {
        self.unknown_keys(t, "optimize", "optimize", &OPTIMIZE_KEYS);
        let mut out = OptimizeTable::default();
        let word = |p: &mut Self, key: &str| -> Option<String> {
            match t.get(key)? {
                Value::String(s) => Some(s.clone()),
                v => {
                    let at = format!("optimize.{key}");
                    p.fail(&at, &at, format!("expected a column name, got {v}"));
                    None
                }
            }
        };
        let objective = word(self, "objective");
        let minimize = word(self, "minimize");
        let maximize = word(self, "maximize");
        let named = match (objective, minimize, maximize) {
            (None, None, None) => None,
            (Some(o), None, None) => Some(("objective", o)),
            (None, Some(m), None) => Some(("minimize", m)),
            (None, None, Some(m)) => {
                out.sense = Sense::Maximize;
                Some(("maximize", m))
            }
            _ => {
                // At the second of the keys given: maximize, or else minimize.
                let at = if t.contains_key("maximize") {
                    "optimize.maximize"
                } else {
                    "optimize.minimize"
                };
                self.fail(
                    at,
                    at,
                    "give one of `objective` (minimised), `minimize` or `maximize`",
                );
                None
            }
        };
        // Checked here, where the key is known, so the message names the line it is on.
        if let Some((key, column)) = named {
            if crate::sweep::result_column(&column).is_some() {
                out.objective = column;
            } else {
                let names: Vec<&str> = crate::sweep::COLUMNS.iter().map(|c| c.name).collect();
                let at = format!("optimize.{key}");
                self.fail(
                    &at,
                    &at,
                    format!(
                        "{column:?} is not a numeric result column; did you mean \"{}\"? The \
                         columns are {}",
                        nearest(&column, &names),
                        names.join(", ")
                    ),
                );
            }
        }
        if let Some(v) = t.get("budget") {
            out.budget = self.whole("optimize.budget", v, 1).unwrap_or(out.budget);
        }
        if let Some(v) = t.get("initial") {
            out.initial = self.whole("optimize.initial", v, 1).unwrap_or(out.initial);
        }
        if let Some(v) = t.get("validate") {
            match self.whole("optimize.validate", v, 0) {
                Some(n) if n <= u64::from(u32::MAX) => out.validate = n as u32,
                // Refused, never replaced by the default: a count silently changed is a
                // search validated on other seeds than asked.
                Some(n) => self.fail(
                    "optimize.validate",
                    "optimize.validate",
                    format!("expected at most {} validation seeds, got {n}", u32::MAX),
                ),
                None => {}
            }
        }
        if let Some(v) = t.get("finalists") {
            out.finalists = self.whole("optimize.finalists", v, 1).unwrap_or(3) as usize;
        }
        if out.budget < out.initial {
            self.fail(
                "optimize.budget",
                "optimize.budget",
                format!(
                    "the budget ({}) is below the initial designs ({}); raise `budget` or lower \
                     `initial`",
                    out.budget, out.initial
                ),
            );
        }
        out
    }
}
