//! The equations of motion M_mass q̈ = Q_mounts + Q_engine + Q_torque (docs/physics.md §4) and the
//! powers that the heat ledger integrates (docs/physics.md §5).
//!
//! Q_mounts = −Σᵢ Jᵢᵀ Rᵢ fᵢ (Rᵢ the orientation of an inclined mount, fᵢ along its own axes) is
//! the generalised force that virtual work gives for the kinematics of paper eqs 20–22
//! **(decision, docs/physics.md §2)**, so the model conserves energy exactly when the damping is
//! zero.
//!
//! About a static position (docs/physics.md §13) each law is evaluated at the static plus the
//! dynamic deformation, less its static force: the weight and a held mean torque are carried
//! by those static forces, so they leave the equations in δ = q − q_s, and the dynamics keep
//! only the drive torque's departure from the held mean. A mount's stop adds its force along
//! its axis, its damping counted as that mount's heat.
//!
//! Generic over [`Real`]: one job, or several of the same shape side by side.

use super::engine::{DriveTorque, FiringTorque, InertialForce};
use super::frame::FrameState;
use super::mounts::{Mount, generalised_force};
use super::statics::StaticPosition;
use crate::simd::{Real, gather};

/// The powertrain as the equations of motion and the modal analysis take it: a rigid body on
/// four mounts, with the loads that act on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Powertrain {
    /// Mass M (kg).
    pub mass_kg: f64,
    /// Inertia tensor about the centre of gravity (kg m²), products entered with a minus sign;
    /// positive definite.
    pub inertia_kg_m2: [[f64; 3]; 3],
    pub mounts: [Mount; 4],
    /// The engine's inertial force, when it runs.
    pub engine: Option<InertialForce>,
    /// The drive-torque reaction, when it acts.
    pub torque: Option<DriveTorque>,
    /// The firing-torque pulsation on top of the drive torque, when it has an amplitude.
    pub firing: Option<FiringTorque>,
    /// Direction of the crankshaft, a unit vector (default: x): the torque-roll axis is
    /// computed for it.
    pub crank_axis: [f64; 3],
    /// The static position the mounts' preloads hold, with `[statics]` (docs/physics.md §13).
    pub statics: Option<StaticPosition>,
    /// The mean drive torque the static position holds, about x, y, z (N m), with
    /// `statics.torque = "mean"`: taken out of the dynamics' torque.
    pub held_torque_nm: Option<[f64; 3]>,
}

/// The powertrain's dynamics, with everything that does not change during a job precomputed.
#[derive(Debug, Clone)]
pub struct Dynamics<V = f64> {
    pub mounts: [Mount<V>; 4],
    /// 1/M for the three translations (1/kg).
    pub inv_mass: V,
    /// The inverse of the 3×3 inertia tensor (1/(kg m²)).
    pub inv_inertia: [[V; 3]; 3],
    /// The engine's inertial force, when it runs.
    pub engine: Option<InertialForce<V>>,
    /// The drive torque, when it acts.
    pub torque: Option<DriveTorque<V>>,
    /// The firing-torque pulsation, added to the drive torque at every stage time.
    pub firing: Option<FiringTorque<V>>,
    /// The mean torque the static position holds (N m about x, y, z), taken out of the
    /// dynamics' torque; `None` without `statics.torque = "mean"`.
    pub held_torque_nm: Option<[V; 3]>,
}

/// The external loads at one stage: the engine's inertial force and the drive torque.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Loads<V = f64> {
    /// F_in (N) along the cylinder axis.
    pub f_in_n: V,
    /// M (N m) about the crankshaft (roll).
    pub torque_nm: V,
}

/// One evaluation of the right-hand side: accelerations, mount states and powers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rates<V = f64> {
    /// q̈ (m/s², rad/s²).
    pub qdd: [V; 6],
    /// Deformation dᵢⱼ of mount i along its own axis j, u, v, w (m).
    pub deformation_m: [[V; 3]; 4],
    /// Force fᵢⱼ = elastic + damping of mount i along vehicle axis j, x, y, z (N): R times
    /// the force along its own axes; the frame receives +fᵢⱼ.
    pub force_n: [[V; 3]; 4],
    /// Heat flux P = Σ fᵢⱼ vᵢⱼ, elastic and damping (W, paper eq 39).
    pub power_w: V,
    /// Dissipated power (k₁v + k₂v|v|)·v of mount i along its own axis j (W).
    pub dissipation_w: [[V; 3]; 4],
    /// Power each frame channel k puts in, P₀ₖ = (Q_mounts)ₖ q̇₀ₖ (W, docs/physics.md §8), channels
    /// x₀, y₀, z₀, φ₀, θ₀, ψ₀.
    pub frame_power_w: [V; 6],
    /// Power of the engine's inertial force, P_E = Q_engine·q̇ (W).
    pub engine_power_w: V,
    /// Power of the drive torque, P_M = Q_torque·q̇ (W); with a held mean torque T̄, that of
    /// its departure from it, (Q_torque − T̄)·q̇.
    pub torque_power_w: V,
    /// The largest |stop force| over mount i's axes (N): > 0 while a stop is in contact; 0
    /// for a mount without stops.
    pub stop_force_n: [V; 4],
}

impl Dynamics {
    /// The dynamics of `powertrain`: its mounts and loads, and the inverse mass and inertia
    /// the equations of motion use.
    pub fn of(powertrain: &Powertrain) -> Self {
        let inv = nalgebra::Matrix3::from_fn(|r, c| powertrain.inertia_kg_m2[r][c])
            .try_inverse()
            .expect("a validated inertia tensor is positive definite");
        Dynamics {
            mounts: powertrain.mounts,
            inv_mass: 1.0 / powertrain.mass_kg,
            inv_inertia: [0, 1, 2].map(|r| [inv[(r, 0)], inv[(r, 1)], inv[(r, 2)]]),
            engine: powertrain.engine,
            torque: powertrain.torque,
            firing: powertrain.firing.clone(),
            held_torque_nm: powertrain.held_torque_nm,
        }
    }
}

impl<V: Real> Dynamics<V> {
    /// The dynamics of several jobs of the same shape (all with an engine or all without),
    /// lane i from `jobs[i]`, padded with the last.
    pub fn side_by_side(jobs: &[Dynamics]) -> Self {
        assert!(
            jobs.iter()
                .all(|d| d.engine.is_some() == jobs[0].engine.is_some()
                    && d.torque.is_some() == jobs[0].torque.is_some()
                    && d.firing.is_some() == jobs[0].firing.is_some()
                    && d.held_torque_nm.is_some() == jobs[0].held_torque_nm.is_some()),
            "a batch's jobs share their shape"
        );
        let [inv_mass] = gather(jobs, |d: &Dynamics| [d.inv_mass]);
        let inertia = gather(jobs, |d: &Dynamics| {
            let m = &d.inv_inertia;
            [
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
            ]
        });
        let mounts: [Mount<V>; 4] = std::array::from_fn(|i| {
            let column: Vec<Mount> = jobs.iter().map(|d| d.mounts[i]).collect();
            Mount::side_by_side(&column)
        });
        Self {
            mounts,
            inv_mass,
            inv_inertia: [0, 1, 2]
                .map(|r| [inertia[3 * r], inertia[3 * r + 1], inertia[3 * r + 2]]),
            engine: jobs[0].engine.map(|_| {
                let engines: Vec<InertialForce> = jobs.iter().filter_map(|d| d.engine).collect();
                InertialForce::side_by_side(&engines)
            }),
            torque: jobs[0].torque.map(|_| {
                let torques: Vec<DriveTorque> = jobs.iter().filter_map(|d| d.torque).collect();
                DriveTorque::side_by_side(&torques)
            }),
            firing: jobs[0].firing.as_ref().map(|_| {
                let firings: Vec<FiringTorque> =
                    jobs.iter().filter_map(|d| d.firing.clone()).collect();
                FiringTorque::side_by_side(&firings)
            }),
            held_torque_nm: jobs[0].held_torque_nm.map(|_| {
                gather(jobs, |d: &Dynamics| {
                    d.held_torque_nm.expect("checked above")
                })
            }),
        }
    }

    /// Evaluates the right-hand side at state (q, q̇) with the frame at `frame` and the loads
    /// `loads`, writing into `out`. With `factors`, mount i's elastic force is scaled by
    /// `factors[i][0]` and its damping force by `factors[i][1]` (the temperature-dependent
    /// coefficients of docs/physics.md §9).
    #[inline(always)]
    pub fn rates(
        &self,
        q: &[V; 6],
        qd: &[V; 6],
        frame: &FrameState<V>,
        loads: Loads<V>,
        factors: Option<&[[V; 2]; 4]>,
        out: &mut Rates<V>,
    ) {
        let zero = V::splat(0.0);
        let mut dq = [zero; 6];
        let mut dv = [zero; 6];
        for k in 0..6 {
            dq[k] = q[k] - frame.q0[k];
            dv[k] = qd[k] - frame.qd0[k];
        }
        let mut qf = [zero; 6];
        let mut power = zero;
        for (i, mount) in self.mounts.iter().enumerate() {
            if mount.has_stops() {
                out.stop_force_n[i] = zero;
            }
            // Along the mount's own axes (docs/physics.md §2): its laws act there.
            let d = mount.local_deformation(&dq);
            let v = mount.local_deformation(&dv);
            let mut f = [zero; 3];
            for j in 0..3 {
                let law = &mount.axes[j];
                let mut elastic = match &mount.preload {
                    None => law.elastic(d[j]),
                    Some(p) => law.elastic(d[j] + p.deformation_m[j]),
                };
                let mut damping = law.damping(v[j]);
                if let Some(scale) = factors {
                    // c(T)·(d, d², d³) and k(T)·(v, v|v|): each law scaled as a whole.
                    elastic = elastic * scale[i][0];
                    damping = damping * scale[i][1];
                }
                if let Some(p) = &mount.preload {
                    // The static force carries the weight, whatever the temperature: what is
                    // left moves the powertrain about its static position.
                    elastic -= p.force_n[j];
                }
                if let Some(stop) = &mount.stops[j] {
                    if stop.touched(d[j]) {
                        let (push, resist) = stop.force(d[j], v[j]);
                        elastic += push;
                        damping += resist;
                        out.stop_force_n[i] = out.stop_force_n[i].max((push + resist).abs());
                    } else {
                        // What the force is out of contact, +0 (it turns a −0 into +0), so
                        // that a lane is the same whether its batch's others touched or not.
                        elastic += zero;
                        damping += zero;
                    }
                }
                f[j] = elastic + damping;
                out.dissipation_w[i][j] = damping * v[j];
                power = f[j].mul_add(v[j], power);
            }
            out.deformation_m[i] = d;
            let f = mount.to_vehicle(f);
            out.force_n[i] = f;
            let g = generalised_force(mount.position_m, f);
            for k in 0..6 {
                qf[k] -= g[k];
            }
        }
        // Each frame channel's power into the mounts (docs/physics.md §8): the force the frame puts
        // into the mounts along channel k times the frame's velocity there,
        // −Σᵢ fᵢ·(Jᵢq̇₀) = Q_mounts·q̇₀ split by channel. A still channel gives exactly 0.
        for k in 0..6 {
            out.frame_power_w[k] = qf[k] * frame.qd0[k];
        }
        let mut engine_power = zero;
        if let Some(engine) = &self.engine {
            let direction = &engine.unit_generalised;
            for k in 0..6 {
                qf[k] = loads.f_in_n.mul_add(direction[k], qf[k]);
            }
            for k in 0..6 {
                engine_power += loads.f_in_n * direction[k] * qd[k];
            }
        }
        qf[3] += loads.torque_nm;
        let mut torque_power = loads.torque_nm * qd[3];
        if let Some(held) = &self.held_torque_nm {
            for r in 0..3 {
                qf[3 + r] -= held[r];
                torque_power -= held[r] * qd[3 + r];
            }
        }

        for k in 0..3 {
            out.qdd[k] = qf[k] * self.inv_mass;
        }
        for r in 0..3 {
            let row = &self.inv_inertia[r];
            out.qdd[3 + r] = row[2].mul_add(qf[5], row[1].mul_add(qf[4], row[0] * qf[3]));
        }
        out.power_w = power;
        out.engine_power_w = engine_power;
        out.torque_power_w = torque_power;
    }
}
