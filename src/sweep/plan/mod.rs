//! The plan: a sweep file expanded, lazily, into seeded jobs with content-derived keys.
//!
//! Nothing here depends on order, thread or shard: a job's seed is a hash of the master seed
//! and its replicate (and its design, with `seed_scope = "independent"`), its `design_id` a
//! hash of its parameters, its `job_key` a hash of the model fingerprint, design, replicate
//! and seed. Adding a value to an axis therefore leaves every existing job's seed and key as
//! they were. Hashes are BLAKE3, stable across Rust releases and machines.

use std::sync::Arc;

use toml::Value;

use super::axis::Axis;
use super::design::Factor;
use super::file::{Base, SeedScope, SweepError, SweepFile};
use crate::explore::sample::Sampler;
use crate::model::{Model, ModelError, ModelSource, Place, Problem, SignalCache};

mod check;
mod fills;
mod identity;

use crate::explore::sample::Method;
use check::Warnings;
pub use fills::never_filled;
use identity::PlanInputs;
pub use identity::{
    FINGERPRINT_FORMAT, design_id, fingerprint as model_fingerprint, job_key, job_seed,
};

/// Version of the results table: its columns and, since 4, the numerics behind them (4: the
/// engine force's own cosine; 5: 32-bit uniform draws, and later the `t_fail_s` column; 6: the
/// band-limited coherence of road, psd and file jobs and the step's fused multiply-adds; 7: the
/// work integrals, the temperatures' integration, the statistics' sums of squares and the
/// frame's interpolation fused as well); part of every job key, so results of another version
/// are rerun, never mixed in.
pub const SCHEMA_VERSION: u32 = 7;

/// One job of a plan: which design, which replicate, its seed and keys.
#[derive(Debug, Clone, PartialEq)]
pub struct JobSpec {
    /// Position in the plan: design index × replicates + replicate.
    pub index: u64,
    pub design: u64,
    pub replicate: u32,
    /// (key, value) of every swept parameter, in the plan's column order.
    pub params: Vec<(String, f64)>,
    pub design_id: String,
    pub seed: u64,
    pub job_key: String,
    /// Sampled designs: the row's position in the design matrix (SALib's order).
    pub sample_index: Option<u64>,
    /// Searched designs: the iteration of the search that evaluated it (0: the initial set).
    pub iteration: Option<u32>,
}

/// A checked sweep, ready to enumerate. The only way to one is [`Plan::expand`].
#[derive(Debug, Clone)]
pub struct Plan {
    pub(crate) file: SweepFile,
    base: ModelSource,
    /// Hex BLAKE3 of the base model with `[set]`, the fingerprint's format tag and the schema.
    pub(crate) fingerprint: String,
    /// The base model with `[set]` as a model file (TOML): what the fingerprint hashes, and
    /// what a results table keeps so that it can be reproduced without the files it came
    /// from. Read back as a model file it gives the same fingerprint.
    pub(crate) model_toml: String,
    /// Hex BLAKE3 of the fingerprint, the axes, the replicates and the seeds.
    pub(crate) plan_hash: String,
    /// Designs per axis, last axis fastest.
    radix: Vec<u64>,
    designs: u64,
    /// Sampled designs: the design matrix, row by row, and its factors.
    sampled: Option<(Sampler, Vec<Factor>)>,
    /// The measured signal of kind `file`, read once for every design.
    signals: Arc<SignalCache>,
    /// Values far outside what a truck's mounts can be, in the base model or an axis value or
    /// factor bound on it, each where it came from: warned about, then run as given.
    pub(crate) warnings: Vec<String>,
}

/// The base model with `[set]` as a model file (TOML), and its fingerprint, which covers the
/// bytes of a measured signal the model reads: a changed file must not reuse old results, and
/// one that cannot be read has no fingerprint.
fn fingerprint_of(file: &SweepFile, base: &ModelSource) -> Result<(String, String), SweepError> {
    let model_file = base
        .model_file()
        .map_err(|e| SweepError::Invalid(check::model_problem(e, file.place("base"))))?;
    let canonical = toml::to_string(&model_file).expect("a model file serialises to TOML");
    let signal = match model_file.excitation.frame.file.and_then(|f| f.path) {
        Some(path) => {
            let bytes = std::fs::read(&path).map_err(|e| {
                SweepError::Invalid(vec![Problem {
                    place: base.place_of("excitation.frame.file.path"),
                    key: "excitation.frame.file.path".into(),
                    message: format!("cannot read {path}: {e}"),
                }])
            })?;
            Some(blake3::hash(&bytes))
        }
        None => None,
    };
    let fingerprint = identity::fingerprint(&canonical, signal.as_ref());
    Ok((canonical, fingerprint))
}

/// The most jobs one plan may hold (2²² = 4 194 304), and the most a search's budget ×
/// replicates or its finalists × validation seeds may make. A run holds every job key of its
/// share (packed, about 50 bytes a job) and every finished row in memory until the table is
/// written (about 2.5 KB a job), so this keeps the largest plan within about 10 GB, what a
/// workstation holds: a size beyond it is refused at plan time, before any job runs, naming
/// the key that made it.
pub const MAX_JOBS: u64 = 1 << 22;

/// The problem of a count beyond [`MAX_JOBS`] at `key`, `what` saying how it is made.
fn too_many(file: &SweepFile, key: &str, what: String) -> Problem {
    Problem {
        place: file.place(key),
        key: key.into(),
        message: format!(
            "{what}: more than the {MAX_JOBS} jobs a plan may hold (each job's key and row are \
             held in memory until the table is written); lower it, or split the sweep into \
             several files"
        ),
    }
}

/// The number of designs: the sampler's rows, none yet for a search (it makes its designs as
/// it goes), or the product of the axis lengths; an error naming the key when designs ×
/// replicates, or a search's budget × replicates or validation, is beyond [`MAX_JOBS`].
fn count_designs(
    file: &SweepFile,
    radix: &[u64],
    sampled: Option<&(Sampler, Vec<Factor>)>,
) -> Result<u64, SweepError> {
    let r = file.replicates as u64;
    let times_r = |n: u64| n.checked_mul(r).filter(|&j| j <= MAX_JOBS);
    let (designs, key, what) = match (sampled, &file.optimize) {
        (Some((sampler, _)), _) => {
            let rows = sampler.rows();
            let key = match sampler.method() {
                Method::Morris { .. } => "design.trajectories",
                _ => "design.n",
            };
            (rows, key, format!("{rows} design rows × {r} replicates"))
        }
        (None, Some(o)) => {
            let validation = u64::from(o.validate).saturating_mul(o.finalists as u64);
            if validation > MAX_JOBS {
                return Err(SweepError::Invalid(vec![too_many(
                    file,
                    "optimize.validate",
                    format!(
                        "{} validation seeds × {} finalists = {validation} jobs",
                        o.validate, o.finalists
                    ),
                )]));
            }
            if times_r(o.budget).is_none() {
                return Err(SweepError::Invalid(vec![too_many(
                    file,
                    "optimize.budget",
                    format!("a budget of {} designs × {r} replicates", o.budget),
                )]));
            }
            return Ok(0);
        }
        (None, None) => {
            let product = radix.iter().try_fold(1u64, |acc, &n| acc.checked_mul(n));
            let lengths: Vec<String> = radix.iter().map(|n| n.to_string()).collect();
            let what = match lengths.len() {
                0 => format!("1 design × {r} replicates"),
                _ => format!("{} designs × {r} replicates", lengths.join(" × ")),
            };
            (product.unwrap_or(u64::MAX), "axis", what)
        }
    };
    if times_r(designs).is_some() {
        return Ok(designs);
    }
    // The replicates alone, or the designs, whichever is beyond the limit on its own.
    let key = if designs <= MAX_JOBS {
        "replicates"
    } else {
        key
    };
    Err(SweepError::Invalid(vec![too_many(file, key, what)]))
}

impl Plan {
    /// Builds the base model, applies `[set]`, and checks every axis value against the base
    /// model (one axis at a time) and the first design as a whole, so that bad values are bad
    /// input before anything runs.
    pub fn expand(file: SweepFile) -> Result<Plan, SweepError> {
        let signals = Arc::new(SignalCache::default());
        let mut warnings = Warnings::default();
        let base = check::base_model(&file, &signals, &mut warnings)?;
        let mut problems = Vec::new();
        check::axis_values(&file, &base, &signals, &mut warnings, &mut problems);
        check::factor_bounds(&file, &base, &signals, &mut warnings, &mut problems);
        let sampled = check::sampler(&file, &mut problems);
        if !problems.is_empty() {
            return Err(SweepError::Invalid(problems));
        }
        let (model_toml, fingerprint) = fingerprint_of(&file, &base)?;
        let radix: Vec<u64> = file.axes.iter().map(|a| a.len() as u64).collect();
        let designs = count_designs(&file, &radix, sampled.as_ref())?;
        let plan_hash = identity::plan_hash(&PlanInputs {
            fingerprint: &fingerprint,
            axes: &file.axes,
            sampled: sampled.as_ref().map(|(s, f)| (s, f.as_slice())),
            optimize: file.optimize.as_ref().map(|o| (o, file.factors.as_slice())),
            replicates: file.replicates,
            seed: file.seed,
            seed_scope: file.seed_scope,
        });
        let plan = Plan {
            file,
            base,
            fingerprint,
            model_toml,
            plan_hash,
            radix,
            designs,
            sampled,
            signals,
            warnings: warnings.0,
        };
        // The first design as a whole (combinations beyond it become error rows).
        let first = if plan.jobs() > 0 {
            match plan.design_model(0) {
                Ok(model) => Some(model),
                Err(e) => {
                    return Err(SweepError::Invalid(check::model_problem(
                        e,
                        plan.file.place("axis"),
                    )));
                }
            }
        } else {
            // A search: the centre of its factors (a design it may never run, but of the
            // same tables as every design it does).
            let centre = vec![0.5; plan.file.factors.len()];
            plan.model_of(&plan.params_at(&centre)).ok()
        };
        // The columns it judges by, which a model may never fill whatever the seed.
        if let Some(model) = first {
            let problems = fills::unfilled(&plan, &model);
            if !problems.is_empty() {
                return Err(SweepError::Invalid(problems));
            }
        }
        Ok(plan)
    }

    /// The sweep file the plan was expanded from.
    pub fn file(&self) -> &SweepFile {
        &self.file
    }

    /// Hex BLAKE3 of the base model with `[set]`, the fingerprint's format tag and the
    /// schema: the model part of every job key.
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// The base model with `[set]` as a model file (TOML): what the fingerprint hashes.
    pub fn model_toml(&self) -> &str {
        &self.model_toml
    }

    /// Hex BLAKE3 of the fingerprint, the axes or factors, the replicates and the seeds.
    pub fn plan_hash(&self) -> &str {
        &self.plan_hash
    }

    /// Values far outside what a truck's mounts can be, each where it came from.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of designs: the product of the axis lengths.
    pub fn designs(&self) -> u64 {
        self.designs
    }

    pub fn replicates(&self) -> u32 {
        self.file.replicates
    }

    /// Number of jobs: designs × replicates.
    pub fn jobs(&self) -> u64 {
        self.designs * self.file.replicates as u64
    }

    pub fn axes(&self) -> &[Axis] {
        &self.file.axes
    }

    /// The swept keys, axis by axis or factor by factor: the parameter columns of the results
    /// table.
    pub fn param_keys(&self) -> Vec<String> {
        if !self.file.factors.is_empty() {
            return self
                .file
                .factors
                .iter()
                .flat_map(|f| f.keys.clone())
                .collect();
        }
        self.file.axes.iter().flat_map(|a| a.keys.clone()).collect()
    }

    /// The sampler and factors of a sampled plan.
    pub fn sampled(&self) -> Option<(&Sampler, &[Factor])> {
        self.sampled.as_ref().map(|(s, f)| (s, f.as_slice()))
    }

    /// The parameters at unit-cube point `u` of the factors (sampled and searched designs).
    pub fn params_at(&self, u: &[f64]) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (factor, &u) in self.file.factors.iter().zip(u) {
            let v = factor.value(u);
            for k in &factor.keys {
                out.push((k.clone(), v));
            }
        }
        out
    }

    /// The parameters of design `d` (0 ≤ d < designs), last axis fastest, or row `d` of the
    /// design matrix.
    pub fn design_params(&self, d: u64) -> Vec<(String, f64)> {
        if let Some((sampler, _)) = &self.sampled {
            return self.params_at(&sampler.row(d));
        }
        let mut rest = d;
        let mut positions = vec![0u64; self.radix.len()];
        for (i, &n) in self.radix.iter().enumerate().rev() {
            positions[i] = rest % n;
            rest /= n;
        }
        let mut out = Vec::new();
        for (axis, &p) in self.file.axes.iter().zip(&positions) {
            for (k, &v) in axis.keys.iter().zip(&axis.values[p as usize]) {
                out.push((k.clone(), v));
            }
        }
        out
    }

    /// Job `index` (0 ≤ index < jobs), computed on demand.
    pub fn job(&self, index: u64) -> JobSpec {
        let r = self.file.replicates as u64;
        let (design, replicate) = (index / r, (index % r) as u32);
        let mut spec = self.spec(
            design,
            replicate,
            self.design_params(design),
            self.file.seed,
        );
        spec.index = index;
        spec.sample_index = self.sampled.is_some().then_some(design);
        spec
    }

    /// The job of replicate `replicate` of the design with `params`, its seeds drawn from
    /// `master` (the sweep's seed, or another stream for a validation): for designs that no
    /// enumeration makes, like a search's. Its `index` and `design` are 0 until the caller
    /// numbers it.
    pub fn spec(
        &self,
        design: u64,
        replicate: u32,
        params: Vec<(String, f64)>,
        master: u64,
    ) -> JobSpec {
        let design_id = design_id(&params);
        let seed = job_seed(
            master,
            replicate,
            (self.file.seed_scope == SeedScope::Independent).then_some(design_id.as_str()),
        );
        let job_key = job_key(&self.fingerprint, &design_id, replicate, seed);
        JobSpec {
            index: 0,
            design,
            replicate,
            params,
            design_id,
            seed,
            job_key,
            sample_index: None,
            iteration: None,
        }
    }

    /// Every job in plan order, one at a time.
    pub fn iter(&self) -> impl Iterator<Item = JobSpec> + '_ {
        (0..self.jobs()).map(|i| self.job(i))
    }

    /// The checked model of a job: the base with `[set]` and the job's parameters.
    pub fn model(&self, job: &JobSpec) -> Result<Model, ModelError> {
        self.model_of(&job.params)
    }

    /// The checked model of design `d`, which its replicates share.
    pub fn design_model(&self, d: u64) -> Result<Model, ModelError> {
        self.model_of(&self.design_params(d))
    }

    /// The checked model of a design with `params`.
    pub fn model_of(&self, params: &[(String, f64)]) -> Result<Model, ModelError> {
        let mut source = self.base.clone();
        for (k, v) in params {
            source.set(k, Value::Float(*v), Place::Set(format!("{k}={v}")))?;
        }
        source.build_with(&self.signals)
    }

    /// The `mountsweep simulate` command that reproduces `job` on its own.
    pub fn simulate_command(&self, job: &JobSpec) -> String {
        let mut cmd = String::from("mountsweep simulate");
        match &self.file.base {
            Base::Preset(p) => cmd.push_str(&format!(" --preset {p}")),
            Base::File(f) => cmd.push_str(&format!(" --model {}", f.display())),
        }
        for (k, v) in &self.file.set {
            cmd.push_str(&format!(" --set '{k}={v}'"));
        }
        for (k, v) in &job.params {
            cmd.push_str(&format!(" --set {k}={v:?}"));
        }
        cmd.push_str(&format!(" --seed {}", job.seed));
        cmd
    }
}
