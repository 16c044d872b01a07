//! A job's result: the heat ledger, the flux and motion statistics, the modes and the energy
//! audit, made from how the run ended and what the observers saw; and its JSON.

use serde_json::{Value, json};

use super::observers::Seen;
use crate::integrate::{Divergence, HeatLedger, Outcome, Status};
use crate::modal::{self, Modes};
use crate::model::Model;
use crate::observe::{Curves, FluxStats, MotionStats, Trace};
use crate::physics::AXES;
use crate::spectral::{CoherenceSummary, Conditioning};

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
    /// With [`super::JobOptions::curves`]: heat and flux against time.
    pub curves: Option<Curves>,
    /// With [`super::JobOptions::curves`] and spectral analysis: γ²(f) and the bin frequencies (Hz).
    pub spectra: Option<(Vec<f64>, Conditioning)>,
}

/// A job's result from its outcome and what its observers saw.
pub(super) fn finish(
    model: &Model,
    seed: u64,
    outcome: &Outcome,
    seen: Seen,
    modes: Modes,
    elapsed_s: f64,
) -> JobResult {
    let mut warnings = model.warnings.clone();
    if let Status::Diverged { t_fail_s, why } = outcome.status {
        // A step's time carries the sum's rounding (0.31120000000000003): shown to 0.1 µs.
        let t_fail_s = (t_fail_s * 1e7).round() / 1e7;
        warnings.push(match why {
            Divergence::NonFinite => {
                format!("diverged at t = {t_fail_s} s: the state is not finite")
            }
            Divergence::Deformation { m } => format!(
                "diverged at t = {t_fail_s} s: a mount deformation of {m:.3e} m passed the limit \
                 of {} m",
                model.divergence_limit_m
            ),
        });
    }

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
        status: outcome.status,
        seed,
        steps: model.steps,
        dt_s: model.dt_s,
        elapsed_s,
        ledger: outcome.ledger,
        flux: seen.flux,
        motion: seen.motion,
        modes,
        energy,
        temperature_rise_k,
        temperature_final_rise_k: match (&outcome.temperatures_c, &model.thermal) {
            (Some(t), Some(th)) => Some(t.map(|t| t - th.ambient_c)),
            _ => None,
        },
        coherence: seen.coherence,
        warnings,
        trace: seen.trace,
        curves: seen.curves,
        spectra: seen.spectra,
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
