//! The equations of motion M_mass q̈ = Q_mounts + Q_engine + Q_torque (MODEL.md §4) and the
//! powers that the heat ledger integrates (MODEL.md §5).
//!
//! Q_mounts = −Σᵢ Jᵢᵀ fᵢ is the generalised force that virtual work gives for the kinematics
//! of paper eqs 20–22 **(decision, MODEL.md §2)**, so the model conserves energy exactly when
//! the damping is zero.

use super::engine::{DriveTorque, InertialForce};
use super::excitation::FrameState;
use super::mounts::{Mount, generalised_force};

/// The powertrain's dynamics, with everything that does not change during a job precomputed.
#[derive(Debug, Clone)]
pub struct Dynamics {
    pub mounts: [Mount; 4],
    /// 1/M for the three translations (1/kg).
    pub inv_mass: f64,
    /// The inverse of the 3×3 inertia tensor (1/(kg m²)).
    pub inv_inertia: [[f64; 3]; 3],
    pub engine: Option<InertialForce>,
    pub torque: Option<DriveTorque>,
}

/// The external loads at one stage: the engine's inertial force and the drive torque.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Loads {
    /// F_in (N) along the cylinder axis.
    pub f_in_n: f64,
    /// M (N m) about the crankshaft (roll).
    pub torque_nm: f64,
}

/// One evaluation of the right-hand side: accelerations, mount states and powers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rates {
    /// q̈ (m/s², rad/s²).
    pub qdd: [f64; 6],
    /// Deformation dᵢⱼ of mount i along axis j (m).
    pub deformation_m: [[f64; 3]; 4],
    /// Force fᵢⱼ = elastic + damping in mount i along axis j (N); the frame receives +fᵢⱼ.
    pub force_n: [[f64; 3]; 4],
    /// Heat flux P = Σ fᵢⱼ vᵢⱼ, elastic and damping (W, paper eq 39).
    pub power_w: f64,
    /// Dissipated power (k₁v + k₂v|v|)·v of mount i along axis j (W).
    pub dissipation_w: [[f64; 3]; 4],
    /// Power the frame puts in, −Σ fᵢ·(Jᵢ q̇₀) (W).
    pub frame_power_w: f64,
    /// Power of the engine's inertial force and of the drive torque, Q·q̇ (W).
    pub load_power_w: f64,
}

impl Dynamics {
    /// Evaluates the right-hand side at state (q, q̇) with the frame at `frame` and the loads
    /// `loads`, writing into `out`.
    #[inline(always)]
    pub fn rates(
        &self,
        q: &[f64; 6],
        qd: &[f64; 6],
        frame: &FrameState,
        loads: Loads,
        out: &mut Rates,
    ) {
        let mut dq = [0.0; 6];
        let mut dv = [0.0; 6];
        for k in 0..6 {
            dq[k] = q[k] - frame.q0[k];
            dv[k] = qd[k] - frame.qd0[k];
        }
        let mut qf = [0.0; 6];
        let mut power = 0.0;
        let mut frame_power = 0.0;
        for (i, mount) in self.mounts.iter().enumerate() {
            let d = mount.deformation(&dq);
            let v = mount.deformation(&dv);
            let v0 = mount.deformation(&frame.qd0);
            let mut f = [0.0; 3];
            for j in 0..3 {
                let law = &mount.axes[j];
                let damping = law.damping(v[j]);
                f[j] = law.elastic(d[j]) + damping;
                out.dissipation_w[i][j] = damping * v[j];
                power += f[j] * v[j];
                frame_power -= f[j] * v0[j];
            }
            out.deformation_m[i] = d;
            out.force_n[i] = f;
            let g = generalised_force(mount.position_m, f);
            for k in 0..6 {
                qf[k] -= g[k];
            }
        }
        if let Some(engine) = &self.engine {
            for k in 0..6 {
                qf[k] += loads.f_in_n * engine.unit_generalised[k];
            }
        }
        let mut load_power = 0.0;
        if let Some(engine) = &self.engine {
            for k in 0..6 {
                load_power += loads.f_in_n * engine.unit_generalised[k] * qd[k];
            }
        }
        qf[3] += loads.torque_nm;
        load_power += loads.torque_nm * qd[3];

        for k in 0..3 {
            out.qdd[k] = qf[k] * self.inv_mass;
        }
        for r in 0..3 {
            let row = &self.inv_inertia[r];
            out.qdd[3 + r] = row[0] * qf[3] + row[1] * qf[4] + row[2] * qf[5];
        }
        out.power_w = power;
        out.frame_power_w = frame_power;
        out.load_power_w = load_power;
    }
}
