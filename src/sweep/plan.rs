//! The plan: a sweep file expanded, lazily, into seeded jobs with content-derived keys.
//!
//! Nothing here depends on order, thread or shard: a job's seed is a hash of the master seed
//! and its replicate (and its design, with `seed_scope = "independent"`), its `design_id` a
//! hash of its parameters, its `job_key` a hash of the model fingerprint, design, replicate
//! and seed. Adding a value to an axis therefore leaves every existing job's seed and key as
//! they were. Hashes are BLAKE3, stable across Rust releases and machines.

use toml::Value;

use super::design::Factor;
use super::file::{Axis, Base, SeedScope, SweepError, SweepFile};
use crate::explore::sample::{Method, SampleError, Sampler};
use std::sync::Arc;

use crate::model::{Model, ModelError, ModelSource, Place, Problem, SignalCache};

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
    pub file: SweepFile,
    base: ModelSource,
    /// Hex BLAKE3 of the base model with `[set]`, the mountsweep version and the schema.
    pub fingerprint: String,
    /// The base model with `[set]` as a model file (TOML): what the fingerprint hashes, and
    /// what a results table keeps so that it can be reproduced without the files it came
    /// from. Read back as a model file it gives the same fingerprint.
    pub model_toml: String,
    /// Hex BLAKE3 of the fingerprint, the axes, the replicates and the seeds.
    pub plan_hash: String,
    /// Designs per axis, last axis fastest.
    radix: Vec<u64>,
    designs: u64,
    /// Sampled designs: the design matrix, row by row, and its factors.
    sampled: Option<(Sampler, Vec<Factor>)>,
    /// The measured signal of kind `file`, read once for every design.
    signals: Arc<SignalCache>,
    /// Values far outside what a truck's mounts can be, in the base model or an axis value or
    /// factor bound on it, each where it came from: warned about, then run as given.
    pub warnings: Vec<String>,
}

fn hex(hash: &blake3::Hash) -> String {
    hash.to_hex()[..32].to_string()
}

impl Plan {
    /// Builds the base model, applies `[set]`, and checks every axis value against the base
    /// model (one axis at a time) and the first design as a whole, so that bad values are bad
    /// input before anything runs.
    pub fn expand(file: SweepFile) -> Result<Plan, SweepError> {
        let model_problem = |e: ModelError, place: Place| match e {
            ModelError::Invalid(p) => p,
            other => vec![Problem {
                place,
                key: "base".into(),
                message: other.to_string(),
            }],
        };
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
        let signals = Arc::new(SignalCache::default());
        let mut warnings: Vec<String> = Vec::new();
        let mut warn = |source: &ModelSource, model: &Model| {
            for w in source.implausible(model) {
                let w = w.to_string();
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
        };
        if problems.is_empty() {
            match base.build_with(&signals) {
                Ok(model) => warn(&base, &model),
                Err(e) => {
                    for mut p in model_problem(e, file.place("set")) {
                        // A key the axes sweep still needs a value in the base model.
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
                                " in [set] as well: {on} sweeps it, but the base model ([set]) is \
                                 checked whole before the swept values replace its value"
                            ));
                        }
                        problems.push(p);
                    }
                }
            }
        }
        if !problems.is_empty() {
            return Err(SweepError::Invalid(problems));
        }
        // Each value alone on the base model.
        for (i, axis) in file.axes.iter().enumerate() {
            let place = file.place(&format!("axis.{i}"));
            for position in &axis.values {
                let mut source = base.clone();
                for (key, &v) in axis.keys.iter().zip(position) {
                    let _ = source.set(key, Value::Float(v), place.clone());
                }
                match source.build_with(&signals) {
                    Ok(model) => warn(&source, &model),
                    Err(e) => {
                        for p in model_problem(e, place.clone()) {
                            if !problems.contains(&p) {
                                problems.push(p);
                            }
                        }
                    }
                }
            }
        }
        // Each factor's bounds alone on the base model.
        for (i, factor) in file.factors.iter().enumerate() {
            let place = file.place(&format!("factor.{i}"));
            for bound in [factor.lo, factor.hi] {
                let mut source = base.clone();
                for key in &factor.keys {
                    let _ = source.set(key, Value::Float(bound), place.clone());
                }
                match source.build_with(&signals) {
                    Ok(model) => warn(&source, &model),
                    Err(e) => {
                        for p in model_problem(e, place.clone()) {
                            if !problems.contains(&p) {
                                problems.push(p);
                            }
                        }
                    }
                }
            }
        }
        let sampled = match &file.design {
            Some(d) => match Sampler::new(d.method, file.factors.len(), d.n, file.seed) {
                Ok(sampler) => Some((sampler, file.factors.clone())),
                Err(e) => {
                    // Point at the option that is wrong, not at the table.
                    let key = match (&e, d.method) {
                        (SampleError::NoFactors | SampleError::TooManyFactors { .. }, _) => {
                            "factor"
                        }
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
            },
            None => None,
        };
        if !problems.is_empty() {
            return Err(SweepError::Invalid(problems));
        }

        let canonical = toml::to_string(
            &base
                .model_file()
                .map_err(|e| SweepError::Invalid(model_problem(e, file.place("base"))))?,
        )
        .expect("a model file serialises to TOML");
        let mut h = blake3::Hasher::new();
        h.update(b"mountsweep model fingerprint\0");
        h.update(canonical.as_bytes());
        h.update(crate::VERSION.as_bytes());
        h.update(&SCHEMA_VERSION.to_le_bytes());
        // A measured signal is part of the model: a changed file must not reuse old results,
        // and one that cannot be read has no fingerprint.
        let signal = base
            .model_file()
            .ok()
            .and_then(|m| m.excitation.frame.file)
            .and_then(|f| f.path);
        if let Some(path) = signal {
            let bytes = std::fs::read(&path).map_err(|e| {
                SweepError::Invalid(vec![Problem {
                    place: base.place_of("excitation.frame.file.path"),
                    key: "excitation.frame.file.path".into(),
                    message: format!("cannot read {path}: {e}"),
                }])
            })?;
            h.update(b"signal\0");
            h.update(blake3::hash(&bytes).as_bytes());
        }
        let fingerprint = hex(&h.finalize());

        let radix: Vec<u64> = file.axes.iter().map(|a| a.len() as u64).collect();
        let designs = match (&sampled, &file.optimize) {
            (Some((sampler, _)), _) => Some(sampler.rows()),
            // A search makes its designs as it goes.
            (None, Some(_)) => Some(0),
            (None, None) => radix.iter().try_fold(1u64, |acc, &n| acc.checked_mul(n)),
        }
        .filter(|d| d.checked_mul(file.replicates as u64).is_some())
        .ok_or_else(|| {
            SweepError::Invalid(vec![Problem {
                place: file.place("axis"),
                key: "axis".into(),
                message: "the product of the axes is too large to count".into(),
            }])
        })?;

        let mut h = blake3::Hasher::new();
        h.update(b"mountsweep plan\0");
        h.update(fingerprint.as_bytes());
        for axis in &file.axes {
            for k in &axis.keys {
                h.update(k.as_bytes());
                h.update(b"\0");
            }
            for position in &axis.values {
                for v in position {
                    h.update(&v.to_bits().to_le_bytes());
                }
            }
            h.update(b"\x01");
        }
        if let Some((sampler, factors)) = &sampled {
            // The sampler's name and version: another sampler is another plan.
            h.update(sampler.id().as_bytes());
            h.update(format!("{:?}", sampler.method()).as_bytes());
            h.update(&sampler.base_points().to_le_bytes());
            hash_factors(&mut h, factors);
        }
        if let Some(o) = &file.optimize {
            h.update(b"optimize\0");
            h.update(format!("{o:?}").as_bytes());
            hash_factors(&mut h, &file.factors);
        }
        h.update(&file.replicates.to_le_bytes());
        h.update(&file.seed.to_le_bytes());
        h.update(file.seed_scope.name().as_bytes());
        let plan_hash = hex(&h.finalize());

        let plan = Plan {
            file,
            base,
            fingerprint,
            model_toml: canonical,
            plan_hash,
            radix,
            designs,
            sampled,
            signals,
            warnings,
        };
        // The first design as a whole (combinations beyond it become error rows).
        if plan.jobs() > 0
            && let Err(e) = plan.design_model(0)
        {
            return Err(SweepError::Invalid(model_problem(
                e,
                plan.file.place("axis"),
            )));
        }
        Ok(plan)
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

fn hash_factors(h: &mut blake3::Hasher, factors: &[Factor]) {
    for f in factors {
        for k in &f.keys {
            h.update(k.as_bytes());
            h.update(b"\0");
        }
        h.update(&f.lo.to_bits().to_le_bytes());
        h.update(&f.hi.to_bits().to_le_bytes());
        h.update(&[f.log as u8]);
    }
}

/// Hex BLAKE3 of a design's parameters, sorted by key, values by their bits.
pub fn design_id(params: &[(String, f64)]) -> String {
    let mut sorted: Vec<&(String, f64)> = params.iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep design\0");
    for (k, v) in sorted {
        h.update(k.as_bytes());
        h.update(b"=");
        h.update(&v.to_bits().to_le_bytes());
        h.update(b";");
    }
    hex(&h.finalize())
}

/// A replicate's seed: from the master seed and the replicate, and the design when seeds are
/// independent.
pub fn job_seed(master: u64, replicate: u32, design_id: Option<&str>) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep seed\0");
    h.update(&master.to_le_bytes());
    h.update(&replicate.to_le_bytes());
    if let Some(d) = design_id {
        h.update(d.as_bytes());
    }
    let bytes = h.finalize();
    u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("eight bytes"))
}

/// Hex BLAKE3 of (model fingerprint, design, replicate, seed).
pub fn job_key(fingerprint: &str, design_id: &str, replicate: u32, seed: u64) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep job\0");
    h.update(fingerprint.as_bytes());
    h.update(design_id.as_bytes());
    h.update(&replicate.to_le_bytes());
    h.update(&seed.to_le_bytes());
    hex(&h.finalize())
}
