//! Fixed-step classical Runge–Kutta (MODEL.md §4) with the heat integrals as extra states
//! (MODEL.md §5), divergence detection, and the observers that watch each step.
//!
//! The state is y = (q, q̇, A, A_d,ij, W_frame, W_loads). The extra states do not feed back
//! into the motion, so carrying them through RK4 is the RK4 quadrature of their powers with
//! the stage weights 1, 2, 2, 1: the heat is exact to the integrator's order.

use crate::physics::eom::{Dynamics, Loads, Rates};
use crate::physics::excitation::{Frame, FrameState, RandomStream};

/// What an observer sees at the start tₙ of each step n = 0 … N−1: the state there and the
/// first stage's evaluation of the right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub n: u64,
    pub t_s: f64,
    pub q: &'a [f64; 6],
    pub qd: &'a [f64; 6],
    pub frame: &'a FrameState,
    pub loads: Loads,
    pub rates: &'a Rates,
    /// The work integrals up to tₙ.
    pub ledger: &'a HeatLedger,
}

/// Something that watches a job step by step (flux statistics, peaks, spectra, a trace).
pub trait Observer {
    fn observe(&mut self, sample: &Sample<'_>);
}

/// The work integrals of a job, integrated with the motion (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeatLedger {
    /// A(T) = ∫ P dt, elastic and damping (paper eq 38).
    pub work_j: f64,
    /// ∫ (k₁v + k₂v|v|) v dt of mount i along axis j.
    pub dissipated_j: [[f64; 3]; 4],
    /// Work done by the frame on the mounts, ∫ −Σ fᵢ·(Jᵢq̇₀) dt.
    pub frame_work_j: f64,
    /// Work done by the engine's inertial force and the drive torque, ∫ Q·q̇ dt.
    pub load_work_j: f64,
}

impl HeatLedger {
    /// A_d(T): the heat, summed over mounts then axes.
    pub fn heat_j(&self) -> f64 {
        self.by_mount_j().iter().sum()
    }

    /// A_d per mount, mounts 1–4.
    pub fn by_mount_j(&self) -> [f64; 4] {
        self.dissipated_j.map(|m| m[0] + m[1] + m[2])
    }

    /// A_d per axis x, y, z.
    pub fn by_axis_j(&self) -> [f64; 3] {
        let d = &self.dissipated_j;
        [0, 1, 2].map(|j| d[0][j] + d[1][j] + d[2][j] + d[3][j])
    }

    /// self += w · (rates' powers).
    #[inline(always)]
    fn add(&mut self, w: f64, r: &Rates) {
        self.work_j += w * r.power_w;
        for i in 0..4 {
            for j in 0..3 {
                self.dissipated_j[i][j] += w * r.dissipation_w[i][j];
            }
        }
        self.frame_work_j += w * r.frame_power_w;
        self.load_work_j += w * r.load_power_w;
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ending {
    /// All N steps were taken.
    Completed,
    /// The run stopped at `t_s`, the state non-finite or a deformation beyond the limit.
    Diverged { t_s: f64, reason: Divergence },
}

/// Why a run was stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Divergence {
    NonFinite,
    /// The largest mount deformation (m) passed the limit.
    Deformation {
        m: f64,
    },
}

/// The end of a run: how it ended, the ledger and the last state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub ending: Ending,
    /// Steps completed before the end.
    pub steps_done: u64,
    pub ledger: HeatLedger,
    pub q: [f64; 6],
    pub qd: [f64; 6],
    /// The frame at the time of the last state (at T for a completed run).
    pub frame: FrameState,
    /// Mount temperatures at the end (°C), with [`Run::heating`].
    pub temperatures_c: Option<[f64; 4]>,
}

/// Everything one run needs besides the observer: the dynamics, the excitations and the step.
#[derive(Debug, Clone)]
pub struct Run {
    pub dynamics: Dynamics,
    pub frame: Frame,
    pub rng: RandomStream,
    /// Δt (s).
    pub dt_s: f64,
    /// N.
    pub steps: u64,
    /// Divergence bound on any mount deformation (m).
    pub divergence_limit_m: f64,
    /// Lumped mount temperatures integrated alongside, when the model has heat capacities.
    pub heating: Option<Heating>,
}

/// C·dT/dt = Pᵢ(t) − α·S·(T − T_amb) per mount (MODEL.md §5 made transient), Pᵢ the mount's
/// dissipated power; T starts at T_amb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heating {
    /// Cᵢ (J/K).
    pub capacity_j_k: [f64; 4],
    /// αᵢSᵢ (W/K).
    pub conductance_w_k: [f64; 4],
    /// T_amb (°C).
    pub ambient_c: f64,
}

impl Heating {
    /// dT/dt (K/s) of every mount at temperatures `t` under the powers of `r`.
    #[inline(always)]
    fn rates(&self, t: &[f64; 4], r: &Rates) -> [f64; 4] {
        [0, 1, 2, 3].map(|i| {
            let p: f64 = r.dissipation_w[i].iter().sum();
            (p - self.conductance_w_k[i] * (t[i] - self.ambient_c)) / self.capacity_j_k[i]
        })
    }

    /// One RK4 step of the temperatures with the step's four stage evaluations.
    #[inline(always)]
    fn step(&self, t: &mut [f64; 4], dt: f64, stages: [&Rates; 4]) {
        let k1 = self.rates(t, stages[0]);
        let t2 = [0, 1, 2, 3].map(|i| t[i] + 0.5 * dt * k1[i]);
        let k2 = self.rates(&t2, stages[1]);
        let t3 = [0, 1, 2, 3].map(|i| t[i] + 0.5 * dt * k2[i]);
        let k3 = self.rates(&t3, stages[2]);
        let t4 = [0, 1, 2, 3].map(|i| t[i] + dt * k3[i]);
        let k4 = self.rates(&t4, stages[3]);
        for i in 0..4 {
            t[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

impl Run {
    /// Integrates from rest at q = q̇ = 0 (MODEL.md §4), calling `observer` at the start of
    /// every step.
    pub fn integrate<O: Observer>(mut self, observer: &mut O) -> Outcome {
        let dt = self.dt_s;
        let dyn_ = &self.dynamics;
        let mut q = [0.0f64; 6];
        let mut qd = [0.0f64; 6];
        let mut ledger = HeatLedger::default();
        let mut frame_state = FrameState::default();
        let (mut r1, mut r2, mut r3, mut r4) = (
            Rates::default(),
            Rates::default(),
            Rates::default(),
            Rates::default(),
        );
        let mut stage_q = [0.0f64; 6];
        let mut stage_qd = [0.0f64; 6];
        let force_at = |t: f64| dyn_.engine.as_ref().map_or(0.0, |e| e.force(t));
        // F_in at the start of the step; the end of step n is the start of step n+1, at the
        // same time computed the same way, so it is carried over rather than recomputed.
        let mut f_start = force_at(0.0);
        let mut temps = self.heating.map(|h| [h.ambient_c; 4]);

        for n in 0..self.steps {
            let t0 = n as f64 * dt;
            let th = (n as f64 + 0.5) * dt;
            let t1 = (n + 1) as f64 * dt;
            self.frame.begin_step(n, &mut self.rng);
            let u = self.rng.uniform();
            let torque_nm = dyn_.torque.as_ref().map_or(0.0, |m| m.torque(u));
            let f_half = force_at(th);
            let f_end = force_at(t1);

            // Stage 1 at tₙ: also the sample the observers and the divergence check see.
            self.frame.at(t0, 0.0, &mut frame_state);
            let loads = Loads {
                f_in_n: f_start,
                torque_nm,
            };
            dyn_.rates(&q, &qd, &frame_state, loads, &mut r1);
            let peak = r1
                .deformation_m
                .iter()
                .flatten()
                .fold(0.0f64, |m, d| m.max(d.abs()));
            if peak > self.divergence_limit_m {
                return Outcome {
                    ending: Ending::Diverged {
                        t_s: t0,
                        reason: Divergence::Deformation { m: peak },
                    },
                    steps_done: n,
                    ledger,
                    q,
                    qd,
                    frame: frame_state,
                    temperatures_c: temps,
                };
            }
            observer.observe(&Sample {
                n,
                t_s: t0,
                q: &q,
                qd: &qd,
                frame: &frame_state,
                loads,
                rates: &r1,
                ledger: &ledger,
            });

            // Stage 2 at tₙ + Δt/2 from k₁.
            self.frame.at(th, 0.5, &mut frame_state);
            let loads = Loads {
                f_in_n: f_half,
                torque_nm,
            };
            for k in 0..6 {
                stage_q[k] = q[k] + 0.5 * dt * qd[k];
                stage_qd[k] = qd[k] + 0.5 * dt * r1.qdd[k];
            }
            let k2_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r2);

            // Stage 3 at tₙ + Δt/2 from k₂.
            for k in 0..6 {
                stage_q[k] = q[k] + 0.5 * dt * k2_q[k];
                stage_qd[k] = qd[k] + 0.5 * dt * r2.qdd[k];
            }
            let k3_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r3);

            // Stage 4 at tₙ + Δt from k₃.
            self.frame.at(t1, 1.0, &mut frame_state);
            let loads = Loads {
                f_in_n: f_end,
                torque_nm,
            };
            for k in 0..6 {
                stage_q[k] = q[k] + dt * k3_q[k];
                stage_qd[k] = qd[k] + dt * r3.qdd[k];
            }
            let k4_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r4);

            let w = dt / 6.0;
            let mut sum = 0.0;
            for k in 0..6 {
                q[k] += w * (qd[k] + 2.0 * k2_q[k] + 2.0 * k3_q[k] + k4_q[k]);
                qd[k] += w * (r1.qdd[k] + 2.0 * r2.qdd[k] + 2.0 * r3.qdd[k] + r4.qdd[k]);
                sum += q[k] + qd[k];
            }
            ledger.add(w, &r1);
            ledger.add(2.0 * w, &r2);
            ledger.add(2.0 * w, &r3);
            ledger.add(w, &r4);
            if let (Some(h), Some(t)) = (&self.heating, &mut temps) {
                h.step(t, dt, [&r1, &r2, &r3, &r4]);
            }
            f_start = f_end;

            if !sum.is_finite() {
                return Outcome {
                    ending: Ending::Diverged {
                        t_s: t1,
                        reason: Divergence::NonFinite,
                    },
                    steps_done: n + 1,
                    ledger,
                    q,
                    qd,
                    frame: frame_state,
                    temperatures_c: temps,
                };
            }
        }
        Outcome {
            ending: Ending::Completed,
            steps_done: self.steps,
            ledger,
            q,
            qd,
            frame: frame_state,
            temperatures_c: temps,
        }
    }
}
