//! Fixed-step classical Runge–Kutta (MODEL.md §4) with the heat integrals as extra states
//! (MODEL.md §5), divergence detection, and the observers that watch each step.
//!
//! The state is y = (q, q̇, A, A_d,ij, W_frame, W_loads). The extra states do not feed back
//! into the motion, so carrying them through RK4 is the RK4 quadrature of their powers with
//! the stage weights 1, 2, 2, 1: the heat is exact to the integrator's order.
//!
//! The loop is generic over [`Real`]: a [`Run<f64>`] is one job, a `Run<Lanes<L>>` is L jobs
//! of the same shape (same Δt, N, and engine and heat capacities on or off) advanced in step.
//! Each lane has its own random stream; its draws are put into the lanes and used from there. A job that diverges is retired: its outcome is taken at that step, its
//! observers are told, and its lane runs on unobserved, so the others are not disturbed.

use crate::lanes::{Real, gather};
use crate::physics::eom::{Dynamics, Loads, Rates};
use crate::physics::excitation::{Frame, FrameState, RandomStream};

/// What an observer sees at the start tₙ of each step n = 0 … N−1: the state there and the
/// first stage's evaluation of the right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a, V = f64> {
    pub n: u64,
    pub t_s: f64,
    pub q: &'a [V; 6],
    pub qd: &'a [V; 6],
    pub frame: &'a FrameState<V>,
    pub loads: Loads<V>,
    pub rates: &'a Rates<V>,
    /// The work integrals up to tₙ.
    pub ledger: &'a HeatLedger<V>,
}

/// Something that watches a job (or a batch of jobs) step by step (flux statistics, peaks,
/// spectra, a trace).
pub trait Observer<V = f64> {
    fn observe(&mut self, sample: &Sample<'_, V>);

    /// Lane `lane`'s job has ended (diverged) before this step's sample; what the observer
    /// holds of it now is its result, and later samples of that lane are not the job's.
    fn retire(&mut self, _lane: usize) {}
}

/// The work integrals of a job, integrated with the motion (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeatLedger<V = f64> {
    /// A(T) = ∫ P dt, elastic and damping (paper eq 38).
    pub work_j: V,
    /// ∫ (k₁v + k₂v|v|) v dt of mount i along axis j.
    pub dissipated_j: [[V; 3]; 4],
    /// Work done by the frame on the mounts, ∫ −Σ fᵢ·(Jᵢq̇₀) dt.
    pub frame_work_j: V,
    /// Work done by the engine's inertial force and the drive torque, ∫ Q·q̇ dt.
    pub load_work_j: V,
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
}

impl<V: Real> HeatLedger<V> {
    /// self += w · (rates' powers).
    #[inline(always)]
    fn add(&mut self, w: f64, r: &Rates<V>) {
        self.work_j += r.power_w * w;
        for i in 0..4 {
            for j in 0..3 {
                self.dissipated_j[i][j] += r.dissipation_w[i][j] * w;
            }
        }
        self.frame_work_j += r.frame_power_w * w;
        self.load_work_j += r.load_power_w * w;
    }

    /// Lane `i`'s ledger.
    pub fn lane(&self, i: usize) -> HeatLedger {
        HeatLedger {
            work_j: self.work_j.lane(i),
            dissipated_j: self.dissipated_j.map(|m| m.map(|x| x.lane(i))),
            frame_work_j: self.frame_work_j.lane(i),
            load_work_j: self.load_work_j.lane(i),
        }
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

/// Everything a run needs besides the observer: the dynamics, the frame, one random stream and
/// one divergence bound per lane, the step.
#[derive(Debug, Clone)]
pub struct Run<V = f64> {
    pub dynamics: Dynamics<V>,
    pub frame: Frame<V>,
    /// `V::LANES` of them, lane i's first.
    pub rngs: Vec<RandomStream>,
    /// Divergence bound on any mount deformation (m), per lane.
    pub divergence_limits_m: Vec<f64>,
    /// Δt (s).
    pub dt_s: f64,
    /// N.
    pub steps: u64,
    /// Lumped mount temperatures integrated alongside, when the model has heat capacities.
    pub heating: Option<Heating<V>>,
}

/// C·dT/dt = Pᵢ(t) − α·S·(T − T_amb) per mount (MODEL.md §5 made transient), Pᵢ the mount's
/// dissipated power; T starts at T_amb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heating<V = f64> {
    /// Cᵢ (J/K).
    pub capacity_j_k: [V; 4],
    /// αᵢSᵢ (W/K).
    pub conductance_w_k: [V; 4],
    /// T_amb (°C).
    pub ambient_c: V,
}

impl<V: Real> Heating<V> {
    /// The heating of several jobs, lane i from `jobs[i]` (padded with the last).
    pub fn side_by_side(jobs: &[Heating]) -> Self {
        let [ambient_c] = gather(jobs, |h: &Heating| [h.ambient_c]);
        Self {
            capacity_j_k: gather(jobs, |h: &Heating| h.capacity_j_k),
            conductance_w_k: gather(jobs, |h: &Heating| h.conductance_w_k),
            ambient_c,
        }
    }

    /// dT/dt (K/s) of every mount at temperatures `t` under the powers of `r`.
    #[inline(always)]
    fn rates(&self, t: &[V; 4], r: &Rates<V>) -> [V; 4] {
        let mut out = [V::splat(0.0); 4];
        for i in 0..4 {
            let d = &r.dissipation_w[i];
            let p = d[0] + d[1] + d[2];
            out[i] = (p - self.conductance_w_k[i] * (t[i] - self.ambient_c)) / self.capacity_j_k[i];
        }
        out
    }

    /// One RK4 step of the temperatures with the step's four stage evaluations.
    #[inline(always)]
    fn step(&self, t: &mut [V; 4], dt: f64, stages: [&Rates<V>; 4]) {
        let mut stage = *t;
        let k1 = self.rates(t, stages[0]);
        for i in 0..4 {
            stage[i] = t[i] + k1[i] * (0.5 * dt);
        }
        let k2 = self.rates(&stage, stages[1]);
        for i in 0..4 {
            stage[i] = t[i] + k2[i] * (0.5 * dt);
        }
        let k3 = self.rates(&stage, stages[2]);
        for i in 0..4 {
            stage[i] = t[i] + k3[i] * dt;
        }
        let k4 = self.rates(&stage, stages[3]);
        for i in 0..4 {
            t[i] += (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (dt / 6.0);
        }
    }
}

/// F_in at `t_s` (N), 0 without an engine.
#[inline(always)]
fn engine_force<V: Real>(dynamics: &Dynamics<V>, t_s: f64) -> V {
    match &dynamics.engine {
        Some(e) => e.force(t_s),
        None => V::splat(0.0),
    }
}

/// Lane `i`'s outcome from the batch's state (not inlined: it runs once per job).
#[allow(clippy::too_many_arguments)]
fn end_of<V: Real>(
    i: usize,
    ending: Ending,
    steps_done: u64,
    ledger: &HeatLedger<V>,
    q: &[V; 6],
    qd: &[V; 6],
    frame: &FrameState<V>,
    temps: &Option<[V; 4]>,
) -> Outcome {
    Outcome {
        ending,
        steps_done,
        ledger: ledger.lane(i),
        q: q.map(|x| x.lane(i)),
        qd: qd.map(|x| x.lane(i)),
        frame: frame.lane(i),
        temperatures_c: temps.map(|t| t.map(|x| x.lane(i))),
    }
}

impl<V: Real> Run<V> {
    /// Integrates every lane from rest at q = q̇ = 0 (MODEL.md §4), calling `observer` at the
    /// start of every step; one outcome per lane.
    #[inline(always)]
    pub fn integrate<O: Observer<V>>(mut self, observer: &mut O) -> Vec<Outcome> {
        assert_eq!(self.rngs.len(), V::LANES, "one random stream per lane");
        assert_eq!(self.divergence_limits_m.len(), V::LANES);
        let dt = self.dt_s;
        let dyn_ = &self.dynamics;
        let zero = V::splat(0.0);
        let mut q = [zero; 6];
        let mut qd = [zero; 6];
        let mut ledger = HeatLedger::<V>::default();
        let mut frame_state = FrameState::<V>::default();
        let (mut r1, mut r2, mut r3, mut r4) = (
            Rates::<V>::default(),
            Rates::<V>::default(),
            Rates::<V>::default(),
            Rates::<V>::default(),
        );
        let mut stage_q = [zero; 6];
        let mut stage_qd = [zero; 6];
        // F_in at the start of the step; the end of step n is the start of step n+1, at the
        // same time computed the same way, so it is carried over rather than recomputed.
        let mut f_start = engine_force(dyn_, 0.0);
        let mut temps = self.heating.map(|h| [h.ambient_c; 4]);
        let mut outcomes: Vec<Option<Outcome>> = vec![None; V::LANES];
        let mut running = V::LANES;
        let limits = V::from_fn(|i| self.divergence_limits_m[i]);
        // Everything called from here is inlined (`inline(always)`, no closures), so that it
        // is compiled with the instruction set of the kernel that calls `integrate`.

        for n in 0..self.steps {
            let t0 = n as f64 * dt;
            let th = (n as f64 + 0.5) * dt;
            let t1 = (n + 1) as f64 * dt;
            self.frame.begin_step(n, &mut self.rngs);
            let mut u = zero;
            for (i, rng) in self.rngs.iter_mut().enumerate() {
                u.set_lane(i, rng.uniform());
            }
            let torque = match &dyn_.torque {
                Some(m) => m.torque(u),
                None => zero,
            };
            let f_half = engine_force(dyn_, th);
            let f_end = engine_force(dyn_, t1);

            // Stage 1 at tₙ: also the sample the observers and the divergence check see.
            self.frame.at(t0, 0.0, &mut frame_state);
            let loads = Loads {
                f_in_n: f_start,
                torque_nm: torque,
            };
            dyn_.rates(&q, &qd, &frame_state, loads, &mut r1);
            // A tree of maxima: shorter dependency chains than a fold, the same value.
            let mut by_mount = [zero; 4];
            for (m, d) in by_mount.iter_mut().zip(&r1.deformation_m) {
                *m = d[0].abs().max(d[1].abs()).max(d[2].abs());
            }
            let peak = by_mount[0]
                .max(by_mount[1])
                .max(by_mount[2].max(by_mount[3]));
            let scan = peak.any_greater(limits);
            for i in (0..V::LANES).filter(|_| scan) {
                let m = peak.lane(i);
                if outcomes[i].is_none() && m > self.divergence_limits_m[i] {
                    let ending = Ending::Diverged {
                        t_s: t0,
                        reason: Divergence::Deformation { m },
                    };
                    outcomes[i] =
                        Some(end_of(i, ending, n, &ledger, &q, &qd, &frame_state, &temps));
                    observer.retire(i);
                    running -= 1;
                }
            }
            if running == 0 {
                break;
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
                torque_nm: torque,
            };
            for k in 0..6 {
                stage_q[k] = q[k] + qd[k] * (0.5 * dt);
                stage_qd[k] = qd[k] + r1.qdd[k] * (0.5 * dt);
            }
            let k2_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r2);

            // Stage 3 at tₙ + Δt/2 from k₂.
            for k in 0..6 {
                stage_q[k] = q[k] + k2_q[k] * (0.5 * dt);
                stage_qd[k] = qd[k] + r2.qdd[k] * (0.5 * dt);
            }
            let k3_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r3);

            // Stage 4 at tₙ + Δt from k₃.
            self.frame.at(t1, 1.0, &mut frame_state);
            let loads = Loads {
                f_in_n: f_end,
                torque_nm: torque,
            };
            for k in 0..6 {
                stage_q[k] = q[k] + k3_q[k] * dt;
                stage_qd[k] = qd[k] + r3.qdd[k] * dt;
            }
            let k4_q = stage_qd;
            dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, &mut r4);

            let w = dt / 6.0;
            let mut sum = zero;
            for k in 0..6 {
                q[k] += (qd[k] + k2_q[k] * 2.0 + k3_q[k] * 2.0 + k4_q[k]) * w;
                qd[k] += (r1.qdd[k] + r2.qdd[k] * 2.0 + r3.qdd[k] * 2.0 + r4.qdd[k]) * w;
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

            let scan = !sum.all_finite();
            for i in (0..V::LANES).filter(|_| scan) {
                if outcomes[i].is_none() && !sum.lane(i).is_finite() {
                    let ending = Ending::Diverged {
                        t_s: t1,
                        reason: Divergence::NonFinite,
                    };
                    outcomes[i] = Some(end_of(
                        i,
                        ending,
                        n + 1,
                        &ledger,
                        &q,
                        &qd,
                        &frame_state,
                        &temps,
                    ));
                    observer.retire(i);
                    running -= 1;
                }
            }
            if running == 0 {
                break;
            }
        }
        (0..V::LANES)
            .map(|i| {
                outcomes[i].unwrap_or_else(|| {
                    end_of(
                        i,
                        Ending::Completed,
                        self.steps,
                        &ledger,
                        &q,
                        &qd,
                        &frame_state,
                        &temps,
                    )
                })
            })
            .collect()
    }
}
