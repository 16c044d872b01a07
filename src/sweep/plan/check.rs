//! The checks of [`Plan::expand`](super::Plan::expand) before a plan exists: the base model
//! with `[set]` as a whole, every axis value and factor bound alone on it, and the sampler of
//! a `[design]`; each problem placed where the sweep file says it, all reported at once.

use std::sync::Arc;

use toml::Value;

use crate::explore::sample::{Method, SampleError, Sampler};
use crate::model::{Model, ModelError, ModelSource, Place, Problem, SignalCache};
use crate::sweep::design::Factor;
use crate::sweep::file::{Base, SweepError, SweepFile};

/// Values far outside what a truck's mounts can be, each once, in the order met.
#[derive(Debug, Default)]
pub(super) struct Warnings(pub(super) Vec<String>);

impl Warnings {
    /// The implausible values of `model`, built from `source`.
    fn add(&mut self, source: &ModelSource, model: &Model) {
        for w in source.implausible(model) {
            let w = w.to_string();
            if !self.0.contains(&w) {
                self.0.push(w);
            }
        }
    }
}

/// The problems of a model error: a checker's own, or the error placed at `place`.
pub(super) fn model_problem(e: ModelError, place: Place) -> Vec<Problem> {
    match e {
        ModelError::Invalid(p) => p,
        other => vec![Problem {
            place,
            key: "base".into(),
            message: other.to_string(),
        }],
    }
}

/// The base model with `[set]` applied, checked whole.
pub(super) fn base_model(
    file: &SweepFile,
    signals: &Arc<SignalCache>,
    warnings: &mut Warnings,
) -> Result<ModelSource, SweepError> {
    let mut base = match &file.base {
        Base::Preset(name) => ModelSource::preset(name),
        Base::File(path) => ModelSource::file(path),
    }
    .map_err(|e| SweepError::Invalid(model_problem(e, file.place("base"))))?;
    let mut problems = Vec::new();
    for (key, value) in &file.set {
        let place = file.place(&format!("set.{key}"));
        if let Err(e) = base.set(key, value.clone(), place.clone()) {
            problems.extend(model_problem(e, place));
        }
    }
    if problems.is_empty() {
        match base.build_with(signals) {
            Ok(model) => {
                warnings.add(&base, &model);
                // A mount kind the step does not integrate yet: refused, never run as Kelvin.
                if let Some((key, message)) = model.time_domain_problem() {
                    problems.push(Problem {
                        place: base.place_of(&key),
                        key,
                        message,
                    });
                }
            }
            Err(e) => {
                for mut p in model_problem(e, file.place("set")) {
                    explain_swept(file, &mut p);
                    problems.push(p);
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(base)
    } else {
        Err(SweepError::Invalid(problems))
    }
}

/// A key the axes or factors sweep still needs a value in the base model: says so on a
/// "missing" problem of such a key.
fn explain_swept(file: &SweepFile, p: &mut Problem) {
    let swept = file
        .axes
        .iter()
        .position(|a| a.keys.contains(&p.key))
        .map(|i| format!("axis {}", i + 1))
        .or_else(|| {
            file.factors
                .iter()
                .position(|f| f.keys.contains(&p.key))
                .map(|i| format!("factor {}", i + 1))
        });
    if let Some(on) = swept
        && p.message.starts_with("missing")
    {
        p.message.push_str(&format!(
            " in [set] as well: {on} sweeps it, but the base model ([set]) is checked whole \
             before the swept values replace its value"
        ));
    }
}

/// The model of `base` with `values` of `keys`, checked: its warnings kept, its problems
/// added to `problems` unless already there.
fn check_values(
    base: &ModelSource,
    keys: &[String],
    values: impl Iterator<Item = f64>,
    place: &Place,
    signals: &Arc<SignalCache>,
    warnings: &mut Warnings,
    problems: &mut Vec<Problem>,
) {
    let mut source = base.clone();
    for (key, v) in keys.iter().zip(values) {
        let _ = source.set(key, Value::Float(v), place.clone());
    }
    match source.build_with(signals) {
        Ok(model) => warnings.add(&source, &model),
        Err(e) => {
            for p in model_problem(e, place.clone()) {
                if !problems.contains(&p) {
                    problems.push(p);
                }
            }
        }
    }
}

/// Each axis value alone on the base model.
pub(super) fn axis_values(
    file: &SweepFile,
    base: &ModelSource,
    signals: &Arc<SignalCache>,
    warnings: &mut Warnings,
    problems: &mut Vec<Problem>,
) {
    for (i, axis) in file.axes.iter().enumerate() {
        let place = file.place(&format!("axis.{i}"));
        for position in &axis.values {
            let values = position.iter().copied();
            check_values(
                base, &axis.keys, values, &place, signals, warnings, problems,
            );
        }
    }
}

/// Each factor's bounds alone on the base model.
pub(super) fn factor_bounds(
    file: &SweepFile,
    base: &ModelSource,
    signals: &Arc<SignalCache>,
    warnings: &mut Warnings,
    problems: &mut Vec<Problem>,
) {
    for (i, factor) in file.factors.iter().enumerate() {
        let place = file.place(&format!("factor.{i}"));
        for bound in [factor.lo, factor.hi] {
            let values = std::iter::repeat(bound);
            check_values(
                base,
                &factor.keys,
                values,
                &place,
                signals,
                warnings,
                problems,
            );
        }
    }
}

/// The sampler of a `[design]` and its factors; a problem pointing at the option that is
/// wrong when it cannot sample.
pub(super) fn sampler(
    file: &SweepFile,
    problems: &mut Vec<Problem>,
) -> Option<(Sampler, Vec<Factor>)> {
    let d = file.design.as_ref()?;
    match Sampler::new(d.method, file.factors.len(), d.n, file.seed) {
        Ok(sampler) => Some((sampler, file.factors.clone())),
        Err(e) => {
            // Point at the option that is wrong, not at the table.
            let key = match (&e, d.method) {
                (SampleError::NoFactors | SampleError::TooManyFactors { .. }, _) => "factor",
                (SampleError::BadLevels { .. }, _) => "design.levels",
                (_, Method::Morris { .. }) => "design.trajectories",
                _ => "design.n",
            };
            problems.push(Problem {
                place: file.place(key),
                key: key.into(),
                message: e.to_string(),
            });
            None
        }
    }
}
