//! One job: a checked model and a seed in, a result out — the heat ledger, the flux
//! statistics, the motion statistics, the modes and the energy audit.

use std::time::Instant;

use serde_json::{Value, json};

use crate::integrate::{Divergence, Ending, HeatLedger, Heating, Observer, Outcome, Run, Sample};
use crate::modal::{self, Modes};
use crate::model::Model;
use crate::observe::{Curves, FluxStats, MotionStats, Trace};
use crate::physics::AXES;
use crate::physics::eom::Dynamics;
use crate::physics::excitation::{Frame, RandomStream};
use crate::spectral::{CoherenceSummary, Conditioning, HeatCoherence};

/// What a job is asked to record besides its result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct JobOptions {
    /// Keep every K-th sample of the time series (`--trace-every`), or none.
    pub trace_every: Option<u64>,
    /// Keep thinned curves and the coherence spectra for pictures (`--plot`).
    pub curves: bool,
}

/// How a job ended (CONTRACT.md `status`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    Ok,
    /// Stopped at `t_fail_s`: the state turned non-finite or a deformation passed the limit.
    Diverged {
        t_fail_s: f64,
        why: Divergence,
    },
}

/// The energy balance at the end of a job (J): what went in against where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyAudit {
    /// ½ q̇ᵀ M q̇ at T.
    pub kinetic_j: f64,
    /// Σ ∫₀ᵈ f_el at T: the elastic energy stored in the mounts.
    pub elastic_j: f64,
    /// Work done by the frame and by the engine's loads.
    pub input_j: f64,
}

/// The result of one job.
#[derive(Debug, Clone)]
pub struct JobResult {
    pub status: Status,
    pub seed: u64,
    /// Steps asked for (N) and step (s).
    pub steps: u64,
    pub dt_s: f64,
    /// Wall time of the integration (s).
    pub elapsed_s: f64,
    pub ledger: HeatLedger,
    pub flux: FluxStats,
    pub motion: MotionStats,
    pub modes: Modes,
    pub energy: EnergyAudit,
    /// Steady temperature rise per mount P_av,i/(αᵢSᵢ) (K), when the model has `[thermal]`.
    pub temperature_rise_k: Option<[f64; 4]>,
    /// Temperature rise per mount at the end of the run (K), with heat capacities.
    pub temperature_final_rise_k: Option<[f64; 4]>,
    /// Partial coherence of the heat flux with the inputs, when spectral analysis is on and
    /// the job finished.
    pub coherence: Option<CoherenceSummary>,
    pub warnings: Vec<String>,
    pub trace: Option<Trace>,
    /// With [`JobOptions::curves`]: heat and flux against time.
    pub curves: Option<Curves>,
    /// With [`JobOptions::curves`] and spectral analysis: γ²(f) and the bin frequencies (Hz).
    pub spectra: Option<(Vec<f64>, Conditioning)>,
}

struct Observers {
    flux: FluxStats,
    motion: MotionStats,
    trace: Option<Trace>,
    curves: Option<Curves>,
    spectral: Option<HeatCoherence>,
}

impl Observer for Observers {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_>) {
        self.flux.observe(s);
        self.motion.observe(s);
        if let Some(c) = &mut self.spectral {
            c.observe(s);
        }
        if let Some(t) = &mut self.trace {
            t.observe(s);
        }
        if let Some(c) = &mut self.curves {
            c.observe(s);
        }
    }
}

thread_local! {
    /// The spectral estimators of this thread's last jobs, kept for the next ones (STYLE.md:
    /// no allocation per job in a sweep's hot path). Each is reset before reuse, so a job's
    /// numbers do not depend on what ran before it on the thread.
    static WORKSPACE: std::cell::RefCell<Vec<HeatCoherence>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A spectral estimator for a job of `model`, from this thread's workspace when one fits.
pub(crate) fn spectral_estimator(model: &Model) -> Option<HeatCoherence> {
    model
        .nperseg
        .map(|n| HeatCoherence::reuse(WORKSPACE.with_borrow_mut(|w| w.pop()), n, model.dt_s))
}

/// Gives an estimator back to this thread's workspace (at most one batch's worth is kept).
pub(crate) fn keep_estimator(c: HeatCoherence) {
    WORKSPACE.with_borrow_mut(|w| {
        if w.len() < 8 {
            w.push(c);
        }
    });
}

/// The dynamics of a checked model.
pub fn dynamics(model: &Model) -> Dynamics {
    let inv = nalgebra::Matrix3::from_fn(|r, c| model.inertia_kg_m2[r][c])
        .try_inverse()
        .expect("a validated inertia tensor is positive definite");
    Dynamics {
        mounts: model.mounts,
        inv_mass: 1.0 / model.mass_kg,
        inv_inertia: [0, 1, 2].map(|r| [inv[(r, 0)], inv[(r, 1)], inv[(r, 2)]]),
        engine: model.engine,
        torque: model.torque,
    }
}

/// The lumped mount temperatures of `model`, when it gives heat capacities.
pub fn heating(model: &Model) -> Option<Heating> {
    model.thermal.as_ref().and_then(|th| {
        th.heat_capacity_j_k.map(|c| Heating {
            capacity_j_k: c,
            conductance_w_k: [0, 1, 2, 3].map(|i| th.alpha_w_m2k[i] * th.area_m2[i]),
            ambient_c: th.ambient_c,
        })
    })
}

/// What jobs must share to be advanced side by side: the step, the number of steps, the
/// frame's kind (and the uniform kind's sample interval), and whether the engine, the torque
/// and the heat capacities are there — the branches of the step loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shape {
    dt_bits: u64,
    steps: u64,
    frame: (u8, u64, usize),
    engine: bool,
    torque: bool,
    heating: bool,
}

impl Shape {
    pub fn of(model: &Model) -> Self {
        Self {
            dt_bits: model.dt_s.to_bits(),
            steps: model.steps,
            frame: model.frame.shape(),
            engine: model.engine.is_some(),
            torque: model.torque.is_some(),
            heating: heating(model).is_some(),
        }
    }
}

/// Runs one job of `model` with the random stream seeded by `seed`.
pub fn run(model: &Model, seed: u64, options: JobOptions) -> JobResult {
    let started = Instant::now();
    let mut rng = RandomStream::new(seed);
    let frame = Frame::new(
        model.frame.clone(),
        model.dt_s,
        model.steps as f64 * model.dt_s,
        &mut rng,
    );
    let run = Run {
        dynamics: dynamics(model),
        frame,
        rngs: vec![rng],
        divergence_limits_m: vec![model.divergence_limit_m],
        dt_s: model.dt_s,
        steps: model.steps,
        heating: heating(model),
    };
    let mut observers = Observers {
        flux: FluxStats::default(),
        motion: MotionStats::default(),
        trace: options.trace_every.map(|k| Trace::new(k, model.steps)),
        curves: options.curves.then(|| Curves::new(model.steps, 4000)),
        spectral: spectral_estimator(model),
    };
    let outcome = run.integrate(&mut observers).remove(0);
    let spectra = match (&outcome.ending, &observers.spectral, options.curves) {
        (Ending::Completed, Some(c), true) => {
            let s = c.spectra();
            let freqs = (0..s.bins()).map(|k| s.frequency_hz(k)).collect();
            Some((freqs, c.conditioning()))
        }
        _ => None,
    };
    let mut result = finish(
        model,
        seed,
        &outcome,
        observers.flux,
        observers.motion,
        observers.spectral,
        started.elapsed().as_secs_f64(),
    );
    result.trace = observers.trace;
    result.curves = observers.curves;
    result.spectra = spectra;
    result
}

/// A job's result from its outcome and what its observers saw; `spectral` goes back to the
/// thread's workspace.
pub(crate) fn finish(
    model: &Model,
    seed: u64,
    outcome: &Outcome,
    flux: FluxStats,
    motion: MotionStats,
    spectral: Option<HeatCoherence>,
    elapsed_s: f64,
) -> JobResult {
    let coherence = match (&outcome.ending, &spectral) {
        (Ending::Completed, Some(c)) => Some(c.summary()),
        _ => None,
    };
    if let Some(c) = spectral {
        keep_estimator(c);
    }

    let mut warnings = model.warnings.clone();
    let status = match outcome.ending {
        Ending::Completed => Status::Ok,
        Ending::Diverged { t_s, reason } => {
            warnings.push(match reason {
                Divergence::NonFinite => format!("diverged at t = {t_s} s: the state is not finite"),
                Divergence::Deformation { m } => format!(
                    "diverged at t = {t_s} s: a mount deformation of {m:.3e} m passed the limit of {} m",
                    model.divergence_limit_m
                ),
            });
            Status::Diverged {
                t_fail_s: t_s,
                why: reason,
            }
        }
    };

    let mass = modal::mass_matrix(model);
    let qd = nalgebra::Vector6::from_row_slice(&outcome.qd);
    let kinetic_j = 0.5 * qd.dot(&(mass * qd));
    let mut dq = [0.0; 6];
    for k in 0..6 {
        dq[k] = outcome.q[k] - outcome.frame.q0[k];
    }
    let elastic_j = model
        .mounts
        .iter()
        .map(|m| {
            let d = m.deformation(&dq);
            (0..3).map(|j| m.axes[j].elastic_energy(d[j])).sum::<f64>()
        })
        .sum();
    let energy = EnergyAudit {
        kinetic_j,
        elastic_j,
        input_j: outcome.ledger.frame_work_j + outcome.ledger.load_work_j,
    };

    let t_total = model.steps as f64 * model.dt_s;
    let temperature_rise_k = model.thermal.as_ref().map(|th| {
        let by_mount = outcome.ledger.by_mount_j();
        [0, 1, 2, 3].map(|i| by_mount[i] / t_total / (th.alpha_w_m2k[i] * th.area_m2[i]))
    });

    JobResult {
        status,
        seed,
        steps: model.steps,
        dt_s: model.dt_s,
        elapsed_s,
        ledger: outcome.ledger,
        flux,
        motion,
        modes: modal::modes(model),
        energy,
        temperature_rise_k,
        temperature_final_rise_k: match (&outcome.temperatures_c, &model.thermal) {
            (Some(t), Some(th)) => Some(t.map(|t| t - th.ambient_c)),
            _ => None,
        },
        coherence,
        warnings,
        trace: None,
        curves: None,
        spectra: None,
    }
}

impl JobResult {
    pub fn is_ok(&self) -> bool {
        self.status == Status::Ok
    }

    /// The `simulate --json` object, with exactly CONTRACT.md's keys (and
    /// `temperature_rise_k` when the model has `[thermal]`). A diverged job's results are null:
    /// numbers from a run that did not finish are not results; so is `coherence` when spectral
    /// analysis is off.
    pub fn json(&self) -> Value {
        let ok = self.is_ok();
        let num = |x: f64| {
            if ok && x.is_finite() {
                json!(x)
            } else {
                Value::Null
            }
        };
        let by_axis = |v: [f64; 3]| {
            let mut m = serde_json::Map::new();
            for (j, name) in AXES.iter().enumerate() {
                m.insert(name.to_string(), num(v[j]));
            }
            Value::Object(m)
        };
        let (status, t_fail) = match self.status {
            Status::Ok => ("ok", Value::Null),
            Status::Diverged { t_fail_s, .. } => ("diverged", json!(t_fail_s)),
        };
        let l = &self.ledger;
        let mut out = json!({
            "status": status,
            "t_fail_s": t_fail,
            "seed": self.seed,
            "steps": self.steps,
            "dt_s": self.dt_s,
            "elapsed_s": self.elapsed_s,
            "work_total_j": num(l.work_j),
            "heat_j": num(l.heat_j()),
            "heat_by_mount_j": l.by_mount_j().map(num),
            "heat_by_axis_j": by_axis(l.by_axis_j()),
            "flux_min_w": num(self.flux.min_w),
            "flux_max_w": num(self.flux.max_w),
            "flux_mean_w": num(self.flux.mean_w()),
            "flux_rms_w": num(self.flux.rms_w()),
            "natural_frequencies_hz": self.modes.frequencies_hz,
            "modal_energy_pct": self.modes.energy_pct,
            "deformation_peak_m": by_axis(self.motion.deformation_peak_m()),
            "deformation_rms_m": by_axis(self.motion.deformation_rms_m()),
            "transmitted_force_rms_n": by_axis(self.motion.force_rms_n()),
            "coherence": self.coherence.as_ref().map_or(Value::Null, |c| c.json()),
            "warnings": self.warnings,
        });
        if let Some(t) = self.temperature_rise_k {
            out["temperature_rise_k"] = json!(t.map(num));
        }
        if let Some(t) = self.temperature_final_rise_k {
            out["temperature_final_rise_k"] = json!(t.map(num));
        }
        out
    }
}
