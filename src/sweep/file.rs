//! The sweep file: what to vary, how often, from which seed.
//!
//! Parsed by hand from the TOML tree rather than by serde, so that every problem names the
//! file, the line and the key, and all problems are reported at once. The top level is
//! parsed here; the axes, the sampled and searched designs and the `[rank]` table each in
//! their own file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::axis::Axis;
use super::design::{DesignTable, Factor, OptimizeTable};
use super::parse::{Parser, nearest, place_in};
use super::rank_table::RankTable;
use crate::model::keys;
use crate::model::{Place, Problem};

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
#[non_exhaustive]
pub enum SweepError {
    #[error("cannot read sweep file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}", .0.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Problem>),
}

/// The longest `name` (bytes): the longest file made from it, the temporary name of the
/// validation table `optimize` writes (`.NAME.validate.parquet.tmp-PID`, with a PID of up to
/// ten digits), then fits in the 255 bytes a file name may have.
pub const MAX_NAME_BYTES: usize =
    crate::fsutil::FILE_NAME_MAX - ".".len() - ".validate.parquet".len() - TMP_SUFFIX_MAX;

/// The longest suffix a temporary name adds: `.tmp-` and a PID of up to ten digits.
const TMP_SUFFIX_MAX: usize = ".tmp-".len() + 10;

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
        let mut p = Parser::new(path, keys::key_lines(text));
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

    /// Whether the file gives `key` (a dotted sweep key, `optimize.minimize`).
    pub fn has_key(&self, key: &str) -> bool {
        self.lines.contains_key(key)
    }

    /// The folder relative paths in the sweep file are resolved against.
    pub fn folder(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

impl Parser {
    fn sweep(&mut self, t: &Table) -> SweepFile {
        self.unknown_top_keys(t);
        let name = self.name(t);
        let base = self.base(t);
        let (seed, replicates, seed_scope) = self.seeds(t);
        let set = self.set(t);
        let axes = self.axes(t);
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

    /// A key at the top that is no sweep key: a model key belongs under `[set]`.
    fn unknown_top_keys(&mut self, t: &Table) {
        for (k, v) in t {
            if !TOP_KEYS.contains(&k.as_str()) {
                let message = model_key_at_top(k, v).unwrap_or_else(|| {
                    format!("unknown key; did you mean `{}`?", nearest(k, &TOP_KEYS))
                });
                self.fail(k, k, message);
            }
        }
    }

    /// `name`, by default the file's stem.
    fn name(&mut self, t: &Table) -> String {
        let stem = self
            .path
            .file_stem()
            .map_or("sweep".to_string(), |s| s.to_string_lossy().into_owned());
        match t.get("name") {
            None => stem,
            Some(Value::String(s)) if valid_name(s) && s.len() > MAX_NAME_BYTES => {
                self.fail(
                    "name",
                    "name",
                    format!(
                        "{} bytes long; a name may have at most {MAX_NAME_BYTES}, so that the \
                         files made from it (the longest `.NAME.validate.parquet.tmp-PID`) fit \
                         the {} bytes a file name may have",
                        s.len(),
                        crate::fsutil::FILE_NAME_MAX
                    ),
                );
                stem
            }
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(v) => {
                self.fail(
                    "name",
                    "name",
                    format!("expected a file name of letters, digits, `-`, `_` or `.`, got {v}"),
                );
                stem
            }
        }
    }

    /// `base`: a preset (default: paper-classic) or a model file beside the sweep file.
    fn base(&mut self, t: &Table) -> Base {
        match t.get("base") {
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
        }
    }

    /// `seed` (default 0), `replicates` (default 1) and `seed_scope` (default common).
    fn seeds(&mut self, t: &Table) -> (u64, u32, SeedScope) {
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
        (seed, replicates, seed_scope)
    }

    /// `[set]`: fixed overrides of the base as dotted keys, a signal's path resolved beside
    /// the sweep file.
    fn set(&mut self, t: &Table) -> Vec<(String, Value)> {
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
        set
    }

    /// The `[[axis]]` entries, each key on one axis only.
    fn axes(&mut self, t: &Table) -> Vec<Axis> {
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
        axes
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

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('.')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}
