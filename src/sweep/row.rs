//! One row of the results table: a job's identity and its reduced result (CONTRACT.md
//! "Results table").

use crate::job::{JobResult, Status};
use crate::spectral::INPUTS;

/// The result columns after the parameters, in table order (all f64, null when absent).
/// After CONTRACT.md's columns come two for the design limits of `rank`: `f_z_hz`, the natural
/// frequency of the mode with the most of its kinetic energy in z (the paper's 9–11 Hz
/// vertical resonance), and `temp_rise_max_k`, the largest steady temperature rise of a mount
/// (null without `[thermal]`); then each mount's steady rise P_av,i/(αᵢSᵢ) and, with heat
/// capacities, its rise at the end of the run.
pub const METRICS: [&str; 44] = [
    "work_total_j",
    "heat_j",
    "heat_mount1_j",
    "heat_mount2_j",
    "heat_mount3_j",
    "heat_mount4_j",
    "heat_x_j",
    "heat_y_j",
    "heat_z_j",
    "flux_min_w",
    "flux_max_w",
    "flux_mean_w",
    "flux_rms_w",
    "coh_rms_x0",
    "coh_rms_y0",
    "coh_rms_z0",
    "coh_rms_roll0",
    "coh_rms_pitch0",
    "coh_rms_yaw0",
    "coh_rms_f_in",
    "coh_rms_torque",
    "coh_rms_multiple",
    "f1_hz",
    "f2_hz",
    "f3_hz",
    "f4_hz",
    "f5_hz",
    "f6_hz",
    "deform_peak_x_m",
    "deform_peak_y_m",
    "deform_peak_z_m",
    "force_rms_x_n",
    "force_rms_y_n",
    "force_rms_z_n",
    "f_z_hz",
    "temp_rise_max_k",
    "temp_rise_mount1_k",
    "temp_rise_mount2_k",
    "temp_rise_mount3_k",
    "temp_rise_mount4_k",
    "temp_final_mount1_k",
    "temp_final_mount2_k",
    "temp_final_mount3_k",
    "temp_final_mount4_k",
];

/// The columns of a results table that identify a job rather than describe a design or a
/// result; every other column is a swept parameter or one of [`METRICS`].
pub const IDENTITY: [&str; 8] = [
    "job_key",
    "design_id",
    "replicate",
    "seed",
    "status",
    "error",
    "elapsed_s",
    "plan_index",
];

/// A job's row.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRow {
    /// Position in the plan the row was made for (rewritten when a later plan reuses it).
    pub plan_index: u64,
    pub job_key: String,
    pub design_id: String,
    pub replicate: u32,
    pub seed: u64,
    /// `ok`, `diverged` or `error`.
    pub status: String,
    pub error: Option<String>,
    pub elapsed_s: f64,
    /// Values of the swept parameters, in the plan's column order.
    pub params: Vec<f64>,
    /// Values of [`METRICS`], `None` where there is no result.
    pub metrics: Vec<Option<f64>>,
}

impl JobRow {
    /// The row of a finished job (ok or diverged).
    pub fn from_result(spec: &super::JobSpec, r: &JobResult) -> Self {
        let ok = r.is_ok();
        let v = |x: f64| (ok && x.is_finite()).then_some(x);
        let l = &r.ledger;
        let mut m: Vec<Option<f64>> = Vec::with_capacity(METRICS.len());
        m.push(v(l.work_j));
        m.push(v(l.heat_j()));
        m.extend(l.by_mount_j().map(v));
        m.extend(l.by_axis_j().map(v));
        m.extend([
            v(r.flux.min_w),
            v(r.flux.max_w),
            v(r.flux.mean_w()),
            v(r.flux.rms_w()),
        ]);
        match &r.coherence {
            Some(c) => {
                debug_assert_eq!(c.inputs.len(), INPUTS.len());
                m.extend(c.partial.iter().map(|p| p.and_then(|p| v(p.rms))));
                m.push(c.multiple.and_then(|p| v(p.rms)));
            }
            None => m.extend([None; 9]),
        }
        // The modes do not depend on the integration: valid for a diverged job too.
        m.extend(r.modes.frequencies_hz.map(Some));
        m.extend(r.motion.deformation_peak_m().map(v));
        m.extend(r.motion.force_rms_n().map(v));
        let vertical = (0..6)
            .max_by(|&a, &b| r.modes.energy_pct[a][2].total_cmp(&r.modes.energy_pct[b][2]))
            .expect("six modes");
        m.push(Some(r.modes.frequencies_hz[vertical]));
        m.push(
            r.temperature_rise_k
                .and_then(|t| v(t.iter().copied().fold(f64::NEG_INFINITY, f64::max))),
        );
        match r.temperature_rise_k {
            Some(t) => m.extend(t.map(v)),
            None => m.extend([None; 4]),
        }
        match r.temperature_final_rise_k {
            Some(t) => m.extend(t.map(v)),
            None => m.extend([None; 4]),
        }
        debug_assert_eq!(m.len(), METRICS.len());
        let (status, error) = match r.status {
            Status::Ok => ("ok", None),
            // CONTRACT.md: `error` is null unless the status is `error`.
            Status::Diverged { .. } => ("diverged", None),
        };
        Self::new(spec, status, error, r.elapsed_s, m)
    }

    /// The row of a job that could not run: its model was invalid, or it panicked.
    pub fn from_error(spec: &super::JobSpec, message: String, elapsed_s: f64) -> Self {
        Self::new(
            spec,
            "error",
            Some(message),
            elapsed_s,
            vec![None; METRICS.len()],
        )
    }

    fn new(
        spec: &super::JobSpec,
        status: &str,
        error: Option<String>,
        elapsed_s: f64,
        metrics: Vec<Option<f64>>,
    ) -> Self {
        Self {
            plan_index: spec.index,
            job_key: spec.job_key.clone(),
            design_id: spec.design_id.clone(),
            replicate: spec.replicate,
            seed: spec.seed,
            status: status.to_string(),
            error,
            elapsed_s,
            params: spec.params.iter().map(|(_, v)| *v).collect(),
            metrics,
        }
    }

    pub fn failed(&self) -> bool {
        self.status != "ok"
    }
}
