//! The model: a model file or preset, with `--set` overrides, checked into a [`Model`] that can
//! run.
//!
//! Loading goes text → TOML tree → overrides → serde tree ([`ModelFile`]) → validation
//! ([`Model`]); every failure names where the offending key came from (file and line, a
//! `--set` argument, or a preset) and what was expected. [`Model`] is defined here, beside the
//! [`ModelSource`] it comes from; `check/` validates it, one file per table of a model file.

mod check;
pub mod file;
pub mod keys;
mod presets;
pub mod signals;

use std::fmt;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

pub use check::SignalCache;
pub use file::ModelFile;
pub use presets::{PRESETS, preset};

use crate::physics::engine::{DriveTorque, FiringTorque, InertialForce};
use crate::physics::excitation::FrameMotion;
use crate::physics::kinds::{AxisElement, MountKind};
use crate::physics::mounts::Mount;
use crate::physics::statics::StaticPosition;
use crate::physics::thermal::Coupling;

/// Where a key's value came from, for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Place {
    /// A file, at a line when the key stands in it.
    File { path: PathBuf, line: Option<usize> },
    /// A `--set KEY=VALUE` argument.
    Set(String),
    /// A built-in preset.
    Preset(String),
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::File {
                path,
                line: Some(l),
            } => write!(f, "{}:{l}", path.display()),
            Place::File { path, line: None } => write!(f, "{}", path.display()),
            Place::Set(arg) => write!(f, "--set {}", crate::format::shortened(arg)),
            Place::Preset(name) => write!(f, "preset `{name}`"),
        }
    }
}

/// One thing wrong with a model, at one key.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub place: Place,
    pub key: String,
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.place, self.message)
        } else {
            write!(f, "{}: `{}`: {}", self.place, self.key, self.message)
        }
    }
}

/// Why a model could not be loaded: bad input, reported to the user with exit status 2.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("cannot read model file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{place}: TOML syntax error: {message}")]
    Syntax { place: Place, message: String },
    #[error("unknown preset `{name}`; the presets are {}", PRESETS.join(", "))]
    UnknownPreset { name: String },
    #[error("`{arg}`: expected KEY=VALUE, e.g. --set mounts.k1=620")]
    SetSyntax { arg: String },
    #[error("{}", .0.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Problem>),
}

/// A checked model: everything a job needs, in SI units, with per-mount, per-axis
/// coefficients resolved. The only way to one is the checker ([`ModelSource::build`],
/// [`ModelFile::check`]); its values are read through the getters.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Powertrain mass M (kg).
    pub(crate) mass_kg: f64,
    /// Inertia tensor about the centre of gravity (kg m²), products entered with a minus sign.
    pub(crate) inertia_kg_m2: [[f64; 3]; 3],
    pub(crate) mounts: [Mount; 4],
    /// Each mount's kind and its elements along its axes (docs/physics.md §11).
    pub(crate) elements: [MountElements; 4],
    /// The static position, with `[statics]` (docs/physics.md §13); the mounts then carry its
    /// preloads.
    pub(crate) statics: Option<StaticPosition>,
    /// The mean drive torque the static position holds (N m about x, y, z), with
    /// `statics.torque = "mean"`.
    pub(crate) held_torque_nm: Option<[f64; 3]>,
    /// The engine's inertial force, when enabled.
    pub(crate) engine: Option<InertialForce>,
    /// The drive-torque reaction, when enabled.
    pub(crate) torque: Option<DriveTorque>,
    /// The firing-torque pulsation, when the torque is enabled and a harmonic has an amplitude.
    pub(crate) firing: Option<FiringTorque>,
    /// Direction of the crankshaft, a unit vector: the torque-roll axis is computed for it.
    pub(crate) crank_axis: [f64; 3],
    pub(crate) frame: FrameMotion,
    /// Integration step Δt (s).
    pub(crate) dt_s: f64,
    /// Number of steps N.
    pub(crate) steps: u64,
    /// Deformation beyond which a job has diverged (m).
    pub(crate) divergence_limit_m: f64,
    /// Welch segment length when spectral analysis is on.
    pub(crate) nperseg: Option<usize>,
    /// Highest frequency the spectral analysis reports (Hz); `None` for the full band.
    pub(crate) band_hz: Option<f64>,
    pub(crate) thermal: Option<Thermal>,
    /// Things the user should know about this model that do not stop it running.
    pub(crate) warnings: Vec<String>,
    /// Values far outside what a truck's powertrain mounts can be, as (key, message): likely
    /// unit slips, warned about but run as given.
    pub(crate) implausible: Vec<(String, String)>,
}

impl Model {
    /// Powertrain mass M (kg).
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Inertia tensor about the centre of gravity (kg m²), products of inertia entered with a
    /// minus sign.
    pub fn inertia_kg_m2(&self) -> &[[f64; 3]; 3] {
        &self.inertia_kg_m2
    }

    /// The four mounts: positions from the centre of gravity (m) and each axis' Kelvin law.
    pub fn mounts(&self) -> &[Mount; 4] {
        &self.mounts
    }

    /// Mount `i`'s kind and its elements along u, v, w (docs/physics.md §11), `i` in 0 … 3.
    pub fn elements(&self, i: usize) -> &MountElements {
        &self.elements[i]
    }

    /// Why a time-domain job cannot run this model, as (key, message): a mount of a kind the
    /// step does not integrate yet. `None` for Kelvin mounts, today's model.
    pub fn time_domain_problem(&self) -> Option<(String, String)> {
        let e = self.elements.iter().find(|e| e.kind != MountKind::Kelvin)?;
        Some((
            e.kind_key.clone(),
            format!(
                "kind {} is supported by characterize; time-domain jobs on it are not yet",
                e.kind.name()
            ),
        ))
    }

    /// The static position, with `[statics]`: q_s and each mount's static deformation and
    /// force.
    pub fn statics(&self) -> Option<&StaticPosition> {
        self.statics.as_ref()
    }

    /// The engine's inertial force, when enabled.
    pub fn engine(&self) -> Option<&InertialForce> {
        self.engine.as_ref()
    }

    /// The drive-torque reaction, when enabled.
    pub fn torque(&self) -> Option<&DriveTorque> {
        self.torque.as_ref()
    }

    /// The firing-torque pulsation, when the torque is enabled and a harmonic has an amplitude.
    pub fn firing(&self) -> Option<&FiringTorque> {
        self.firing.as_ref()
    }

    /// How the frame moves.
    pub fn frame(&self) -> &FrameMotion {
        &self.frame
    }

    /// Integration step Δt (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Number of integration steps N (the run lasts N·Δt s).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Deformation beyond which a job has diverged (m).
    pub fn divergence_limit_m(&self) -> f64 {
        self.divergence_limit_m
    }

    /// Welch segment length (samples) when spectral analysis is on.
    pub fn nperseg(&self) -> Option<usize> {
        self.nperseg
    }

    /// Highest frequency the spectral analysis reports (Hz); `None` for the full band.
    pub fn band_hz(&self) -> Option<f64> {
        self.band_hz
    }

    /// Convection of each mount, when the model has a `[thermal]` table.
    pub fn thermal(&self) -> Option<&Thermal> {
        self.thermal.as_ref()
    }

    /// Things the user should know about this model that do not stop it running.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Values far outside what a truck's powertrain mounts can be, as (key, message): likely
    /// unit slips, warned about but run as given.
    pub fn implausible(&self) -> &[(String, String)] {
        &self.implausible
    }

    /// The same model run for `steps` steps instead of its own, for timing a job's fixed cost
    /// against its steps' (the `plan` command's estimate). Only for timing: the new length is not
    /// checked, and past the run a frame grid was made for its motion holds the last sample.
    #[doc(hidden)]
    pub fn with_steps(&self, steps: u64) -> Model {
        Model {
            steps,
            ..self.clone()
        }
    }
}

/// One mount's kind and its elements along its axes u, v, w (docs/physics.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct MountElements {
    pub kind: MountKind,
    /// The key that gave the kind (`mounts.2.kind`, or `mounts.kind` for the default too).
    pub kind_key: String,
    /// The elements along u, v, w: a Kelvin mount's are its [`Mount`] laws.
    pub axes: [AxisElement; 3],
}

/// Convection of each mount (docs/physics.md §5).
#[derive(Debug, Clone, PartialEq)]
pub struct Thermal {
    /// Heat-transfer coefficient αᵢ (W/(m² K)).
    pub alpha_w_m2k: [f64; 4],
    /// Convection area Sᵢ (m²).
    pub area_m2: [f64; 4],
    /// Heat capacity Cᵢ (J/K), for the transient C·dT/dt = Pᵢ − αS(T − T_amb).
    pub heat_capacity_j_k: Option<[f64; 4]>,
    /// Ambient and starting temperature (default: 20 °C).
    pub ambient_c: f64,
    /// Coefficients that follow the temperatures (docs/physics.md §9), with heat capacities.
    pub coupling: Option<Coupling>,
}

/// A model description on its way to a [`Model`]: the TOML tree and where each key came from.
#[derive(Debug, Clone)]
pub struct ModelSource {
    table: Table,
    origin: Origin,
    /// Keys overridden after loading, with the place of each.
    overrides: Vec<(String, Place)>,
}

#[derive(Debug, Clone)]
enum Origin {
    File {
        path: PathBuf,
        lines: std::collections::BTreeMap<String, usize>,
    },
    Preset(String),
}

impl ModelSource {
    /// A built-in preset (`paper-classic`, `paper-hydraulic`).
    pub fn preset(name: &str) -> Result<Self, ModelError> {
        let file = preset(name).ok_or_else(|| ModelError::UnknownPreset {
            name: name.to_string(),
        })?;
        let table = Table::try_from(file).expect("a preset serialises to a TOML table");
        Ok(Self {
            table,
            origin: Origin::Preset(name.to_string()),
            overrides: Vec::new(),
        })
    }

    /// A model file on disk.
    pub fn file(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::text(path, &text)
    }

    /// A model file's text, named `path` in messages.
    pub fn text(path: &Path, text: &str) -> Result<Self, ModelError> {
        let table: Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e.span().map(|s| keys::line_of(text, s.start));
            ModelError::Syntax {
                place: Place::File {
                    path: path.to_path_buf(),
                    line,
                },
                message: e.message().trim().to_string(),
            }
        })?;
        let mut table = table;
        let folder = path.parent().unwrap_or(Path::new(""));
        if let Some(Value::Table(t)) = table.get_mut("excitation")
            && let Some(Value::Table(t)) = t.get_mut("frame")
            && let Some(Value::Table(t)) = t.get_mut("file")
            && let Some(v) = t.get_mut("path")
        {
            *v = keys::beside(v, folder);
        }
        Ok(Self {
            table,
            origin: Origin::File {
                path: path.to_path_buf(),
                lines: keys::key_lines(text),
            },
            overrides: Vec::new(),
        })
    }

    /// Applies one `--set KEY=VALUE` argument.
    pub fn set_arg(&mut self, arg: &str) -> Result<(), ModelError> {
        let (key, value) = arg
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, _)| !k.is_empty())
            .ok_or_else(|| ModelError::SetSyntax {
                arg: arg.to_string(),
            })?;
        let place = Place::Set(arg.to_string());
        let value = keys::parse_value(value).map_err(|message| {
            ModelError::Invalid(vec![Problem {
                place: place.clone(),
                key: key.to_string(),
                message,
            }])
        })?;
        self.set(key, value, place)
    }

    /// Sets `key` to `value`, remembering `place` for messages about it.
    pub fn set(&mut self, key: &str, value: Value, place: Place) -> Result<(), ModelError> {
        keys::set_key(&mut self.table, key, value).map_err(|problem| {
            let message = match problem {
                keys::SetProblem::Unknown => keys::unknown_key_problem(key),
                keys::SetProblem::NotATable(at) => {
                    format!("`{at}` is a value, not a table")
                }
            };
            ModelError::Invalid(vec![Problem {
                place: place.clone(),
                key: key.to_string(),
                message,
            }])
        })?;
        self.overrides.push((key.to_string(), place));
        Ok(())
    }

    /// The place a key's value came from: the last override of it (or of a table holding
    /// it), else its line in the file, else the file or preset itself.
    pub fn place_of(&self, key: &str) -> Place {
        let covers = |k: &str| key == k || key.starts_with(&format!("{k}."));
        if let Some((_, place)) = self.overrides.iter().rev().find(|(k, _)| covers(k)) {
            return place.clone();
        }
        if let Origin::File { path, lines } = &self.origin
            && let Some(line) = keys::line_of_key(lines, key)
        {
            return Place::File {
                path: path.clone(),
                line: Some(line),
            };
        }
        // A table the file does not hold, made by overrides of keys inside it (a [thermal]
        // from `[set] "thermal.alpha"`): where the first of them was given.
        let inside = format!("{key}.");
        if !key.is_empty()
            && let Some((_, place)) = self.overrides.iter().find(|(k, _)| k.starts_with(&inside))
        {
            return place.clone();
        }
        match &self.origin {
            Origin::Preset(name) => Place::Preset(name.clone()),
            Origin::File { path, lines } => Place::File {
                path: path.clone(),
                line: keys::line_of_key(lines, key),
            },
        }
    }

    /// Where a checker's problem of `key` came from: the place of `key`, unless the preset
    /// gave it and the problem is of its relation to another key the message names that an
    /// override gave (`spectral.nperseg` longer than a record shortened by `--set
    /// solver.steps=…`): then that override, the value the user changed.
    fn blamed(&self, key: &str, message: &str) -> Place {
        let own = self.place_of(key);
        if !matches!(own, Place::Preset(_)) {
            return own;
        }
        let named = |k: &str| {
            message.match_indices(k).any(|(i, _)| {
                let after = message[i + k.len()..].chars().next();
                !after.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
            })
        };
        self.overrides
            .iter()
            .rev()
            .find(|(k, _)| k != key && named(k))
            .map_or(own, |(_, place)| place.clone())
    }

    /// The TOML tree as it stands.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// The serde tree, with every unknown key and wrongly typed value reported.
    pub fn model_file(&self) -> Result<ModelFile, ModelError> {
        let unknown: Vec<Problem> = keys::present_keys(&self.table)
            .into_iter()
            .filter(|k| !keys::is_valid_key(k) && !is_inside_leaf(k))
            .map(|k| Problem {
                place: self.place_of(&k),
                message: keys::unknown_key_problem(&k),
                key: k,
            })
            .collect();
        if !unknown.is_empty() {
            return Err(ModelError::Invalid(unknown));
        }
        let value = Value::Table(self.table.clone());
        serde_path_to_error::deserialize::<_, ModelFile>(value).map_err(|e| {
            let key = dotted(&e.path().to_string());
            let message = e.inner().message().trim().to_string();
            if let Some(field) = missing_field(&message) {
                // Named by the key left out, at the place that made the table without it.
                let full = if key.is_empty() {
                    field.to_string()
                } else {
                    format!("{key}.{field}")
                };
                let unit = keys::unit(&full);
                let unit = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" ({unit})")
                };
                return ModelError::Invalid(vec![Problem {
                    place: self.place_of(&key),
                    message: format!(
                        "missing: a `[{key}]` table needs `{field}`{unit} too; give `{full}` a \
                         value"
                    ),
                    key: full,
                }]);
            }
            ModelError::Invalid(vec![Problem {
                place: self.place_of(&key),
                key,
                message: plain_types(&message),
            }])
        })
    }

    /// Loads and validates: the model, ready to run.
    pub fn build(&self) -> Result<Model, ModelError> {
        self.build_with(&SignalCache::default())
    }

    /// [`build`](Self::build), with a measured signal read once for every model that shares
    /// `signals`.
    pub fn build_with(&self, signals: &SignalCache) -> Result<Model, ModelError> {
        let file = self.model_file()?;
        let mut model = file.check_with(signals).map_err(|problems| {
            ModelError::Invalid(
                problems
                    .into_iter()
                    .map(|(key, message)| Problem {
                        place: self.blamed(&key, &message),
                        key,
                        message,
                    })
                    .collect(),
            )
        })?;
        // Implausible values warn where they came from, after the model's own warnings.
        for (key, message) in &model.implausible {
            let w = Problem {
                place: self.place_of(key),
                key: key.clone(),
                message: message.clone(),
            };
            model.warnings.push(w.to_string());
        }
        Ok(model)
    }

    /// The implausible values of `model` (built from this source), each as its [`Problem`]:
    /// where it came from, its key and why it is unlikely.
    pub fn implausible(&self, model: &Model) -> Vec<Problem> {
        model
            .implausible
            .iter()
            .map(|(key, message)| Problem {
                place: self.place_of(key),
                key: key.clone(),
                message: message.clone(),
            })
            .collect()
    }
}

/// A key below a valid leaf (`[body.mass]` written as a table): reported by serde as a wrong
/// type at that leaf rather than as an unknown key.
fn is_inside_leaf(key: &str) -> bool {
    keys::valid_keys()
        .iter()
        .any(|k| key.starts_with(&format!("{k}.")))
}

/// The field of serde's "missing field `area`".
fn missing_field(message: &str) -> Option<&str> {
    message
        .strip_prefix("missing field `")?
        .split('`')
        .next()
        .filter(|f| !f.is_empty())
}

/// serde's type names in words a model-file author uses.
fn plain_types(message: &str) -> String {
    shortened_quotes(message)
        .replace("invalid type: ", "wrong type: ")
        .replace("expected f64", "expected a number")
        .replace("expected u64", "expected a whole number")
        .replace("expected a boolean", "expected true or false")
}

/// `message` with every double-quoted text in it [shortened](crate::format::shortened): a value of 300
/// digits given as a word is quoted in a line.
fn shortened_quotes(message: &str) -> String {
    let parts: Vec<&str> = message.split('"').collect();
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // Odd pieces lie between a pair of quotes; a last unpaired one is left whole.
            if i % 2 == 1 && i + 1 < parts.len() {
                crate::format::shortened(p)
            } else {
                p.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\"")
}

/// `mounts.positions[2][0]` → `mounts.positions`: the dotted key of a serde path.
fn dotted(path: &str) -> String {
    let mut out = String::new();
    for c in path.chars() {
        if c == '[' {
            break;
        }
        out.push(c);
    }
    if out == "." { String::new() } else { out }
}
