//! Fixed-step classical Runge–Kutta (docs/physics.md §4) with the heat integrals as extra states
//! (docs/physics.md §5), divergence detection, and the observers that watch each step.
//!
//! The state is y = (q, q̇, A, A_d,ij, W₀ₖ, W_E, W_M, T₁…T₄), the temperatures when the
//! model has heat capacities; for kind `vehicle` also the truck's frame and wheels, the
//! road's work at each contact, the dampers' heat and the torque counter-moment's work
//! ([`crate::physics::vehicle`]). The work integrals do not feed back into the motion, so carrying
//! them through RK4 is the RK4 quadrature of their powers with the stage weights 1, 2, 2, 1:
//! the heat is exact to the integrator's order. The method is one [`Tableau`], read by the
//! single stage loop of [`Run::integrate`].
//!
//! The loop is generic over [`Real`]: a [`Run<f64>`] is one job, a `Run<Lanes<L>>` is L jobs
//! of the same shape (same Δt, N, and engine and heat capacities on or off) advanced in step.
//! Each lane has its own random stream; its draws are put into the lanes and used from there.
//! A job that diverges is retired: its outcome is taken at that step, its observers are told,
//! and its lane runs on unobserved, so the others are not disturbed.

use crate::physics::engine::ForcesAhead;
use crate::physics::eom::{Dynamics, Loads, Rates};
use crate::physics::excitation::Frame;
use crate::physics::frame::FrameState;
use crate::physics::random::LaneStreams;
use crate::physics::thermal::{Coupling, Heating, factors_in_lanes};
use crate::physics::vehicle::{
    Chassis, ChassisLedger, ChassisRates, ChassisState, mounts_on_frame,
};
use crate::simd::Real;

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

/// The inputs whose work the ledger keeps (docs/physics.md §8), named as the columns and keys
/// name them.
pub const INPUTS: [&str; 8] = [
    "x0", "y0", "z0", "roll0", "pitch0", "yaw0", "engine", "torque",
];

/// The work integrals of a job, integrated with the motion (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeatLedger<V = f64> {
    /// A(T) = ∫ P dt, elastic and damping (paper eq 38).
    pub work_j: V,
    /// ∫ (k₁v + k₂v|v|) v dt of mount i along axis j.
    pub dissipated_j: [[V; 3]; 4],
    /// Work W₀ₖ = ∫ P₀ₖ dt each frame channel put in, x₀ … ψ₀ (docs/physics.md §8).
    pub frame_work_j: [V; 6],
    /// Work of the engine's inertial force W_E = ∫ Q_engine·q̇ dt.
    pub engine_work_j: V,
    /// Work of the drive torque W_M = ∫ Q_torque·q̇ dt.
    pub torque_work_j: V,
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

    /// Every input's work, in the order of [`INPUTS`]: the six frame channels, the engine,
    /// the torque.
    pub fn input_work_j(&self) -> [f64; 8] {
        let f = &self.frame_work_j;
        [
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            f[5],
            self.engine_work_j,
            self.torque_work_j,
        ]
    }

    /// A_d per axis x, y, z.
    pub fn by_axis_j(&self) -> [f64; 3] {
        let d = &self.dissipated_j;
        [0, 1, 2].map(|j| d[0][j] + d[1][j] + d[2][j] + d[3][j])
    }
}

impl<V: Real> HeatLedger<V> {
    /// self += w · (rates' powers), each term one fused multiply-add.
    #[inline(always)]
    fn add(&mut self, w: f64, r: &Rates<V>) {
        let w = V::splat(w);
        self.work_j = r.power_w.mul_add(w, self.work_j);
        for i in 0..4 {
            for j in 0..3 {
                self.dissipated_j[i][j] = r.dissipation_w[i][j].mul_add(w, self.dissipated_j[i][j]);
            }
        }
        for k in 0..6 {
            self.frame_work_j[k] = r.frame_power_w[k].mul_add(w, self.frame_work_j[k]);
        }
        self.engine_work_j = r.engine_power_w.mul_add(w, self.engine_work_j);
        self.torque_work_j = r.torque_power_w.mul_add(w, self.torque_work_j);
    }

    /// Lane `i`'s ledger.
    pub fn lane(&self, i: usize) -> HeatLedger {
        HeatLedger {
            work_j: self.work_j.lane(i),
            dissipated_j: self.dissipated_j.map(|m| m.map(|x| x.lane(i))),
            frame_work_j: self.frame_work_j.map(|x| x.lane(i)),
            engine_work_j: self.engine_work_j.lane(i),
            torque_work_j: self.torque_work_j.lane(i),
        }
    }
}

/// How a job ended (docs/schema.md `status`, for the jobs that ran).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    /// All N steps were taken.
    Ok,
    /// Stopped at `t_fail_s`: the state turned non-finite or a deformation passed the limit.
    Diverged { t_fail_s: f64, why: Divergence },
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
    pub status: Status,
    /// Steps completed before the end.
    pub steps_done: u64,
    pub ledger: HeatLedger,
    pub q: [f64; 6],
    pub qd: [f64; 6],
    /// The frame at the time of the last state (at T for a completed run).
    pub frame: FrameState,
    /// Mount temperatures at the end (°C), with [`Run::heating`].
    pub temperatures_c: Option<[f64; 4]>,
    /// With [`Run::coupling`]: whether mount i's stiffness (`[i][0]`) or damping (`[i][1]`)
    /// factor was held at the floor at some stage.
    pub floored: [[bool; 2]; 4],
    /// With [`Run::chassis`]: the truck at the end.
    pub truck: Option<TruckEnd>,
}

/// The truck's part of a run's end (kind `vehicle`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruckEnd {
    /// The frame's and the wheels' last state.
    pub state: ChassisState,
    /// The road's work and the dampers' heat up to it.
    pub ledger: ChassisLedger,
    /// The road under the contacts at the time of the last state (m).
    pub road_m: [f64; 4],
}

/// Everything a run needs besides the observer: the dynamics, the frame, one random stream and
/// one divergence bound per lane, the step.
#[derive(Debug, Clone)]
pub struct Run<V = f64> {
    pub dynamics: Dynamics<V>,
    pub frame: Frame<V>,
    /// The lanes' random streams, `V::LANES` of them.
    pub streams: LaneStreams,
    /// Divergence bound on any mount deformation (m), per lane.
    pub divergence_limits_m: Vec<f64>,
    /// Δt (s).
    pub dt_s: f64,
    /// N.
    pub steps: u64,
    /// Lumped mount temperatures integrated alongside, when the model has heat capacities.
    pub heating: Option<Heating<V>>,
    /// Coefficients that follow the temperatures (docs/physics.md §9), one per lane; needs
    /// [`heating`](Self::heating).
    pub coupling: Option<Vec<Coupling>>,
    /// The truck integrated with the powertrain (kind `vehicle`); then [`frame`](Self::frame)
    /// gives the road under the contacts.
    pub chassis: Option<Chassis<V>>,
}

/// An explicit Runge–Kutta method as data: stage s is evaluated at tₙ + c_s·Δt from
/// yₙ + a_s·Δt·k_{s−1} (a diagonal tableau), and yₙ₊₁ = yₙ + Δt/d · Σ b_s k_s.
struct Tableau {
    c: [f64; 4],
    /// a_s for stages 2, 3, 4.
    a: [f64; 3],
    b: [f64; 4],
    /// d: the weights' common denominator, divided once (Δt/d) so that the weights stay exact.
    d: f64,
}

/// Classical fourth-order Runge–Kutta (docs/physics.md §4).
const RK4: Tableau = Tableau {
    c: [0.0, 0.5, 0.5, 1.0],
    a: [0.5, 0.5, 1.0],
    b: [1.0, 2.0, 2.0, 1.0],
    d: 6.0,
};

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
    status: Status,
    steps_done: u64,
    ledger: &HeatLedger<V>,
    q: &[V; 6],
    qd: &[V; 6],
    frame: &FrameState<V>,
    temps: &Option<[V; 4]>,
    floored: [[bool; 2]; 4],
    truck: Option<(&ChassisState<V>, &ChassisLedger<V>, &FrameState<V>)>,
) -> Outcome {
    Outcome {
        status,
        steps_done,
        ledger: ledger.lane(i),
        q: q.map(|x| x.lane(i)),
        qd: qd.map(|x| x.lane(i)),
        frame: frame.lane(i),
        temperatures_c: temps.map(|t| t.map(|x| x.lane(i))),
        floored,
        truck: truck.map(|(state, ledger, road)| TruckEnd {
            state: state.lane(i),
            ledger: ledger.lane(i),
            road_m: [0, 1, 2, 3].map(|c| road.q0[c].lane(i)),
        }),
    }
}

impl<V: Real> Run<V> {
    /// Integrates every lane from rest at q = q̇ = 0 (docs/physics.md §4), calling `observer` at
    /// the start of every step; one outcome per lane.
    #[inline(always)]
    pub fn integrate<O: Observer<V>>(self, observer: &mut O) -> Vec<Outcome> {
        // One instance of the step for each combination of coupling and truck, so that a job
        // without them carries no trace of them in the inner loop (a run-time test there cost
        // much of the step's speed).
        match (self.coupling.is_some(), self.chassis.is_some()) {
            (false, false) => self.integrate_as::<O, false, false>(observer),
            (true, false) => self.integrate_as::<O, true, false>(observer),
            (false, true) => self.integrate_as::<O, false, true>(observer),
            (true, true) => self.integrate_as::<O, true, true>(observer),
        }
    }

    /// [`integrate`](Self::integrate), with `COUPLED` = whether [`Run::coupling`] is set and
    /// `TRUCK` = whether [`Run::chassis`] is.
    #[inline(always)]
    fn integrate_as<O: Observer<V>, const COUPLED: bool, const TRUCK: bool>(
        mut self,
        observer: &mut O,
    ) -> Vec<Outcome> {
        assert_eq!(self.streams.lanes(), V::LANES, "a stream for every lane");
        assert_eq!(self.divergence_limits_m.len(), V::LANES);
        assert!(
            self.coupling
                .as_ref()
                .is_none_or(|c| c.len() == V::LANES && self.heating.is_some()),
            "one coupling per lane, with heating"
        );
        let dt = self.dt_s;
        let dyn_ = &self.dynamics;
        let zero = V::splat(0.0);
        let mut q = [zero; 6];
        let mut qd = [zero; 6];
        let mut ledger = HeatLedger::<V>::default();
        let mut frame_state = FrameState::<V>::default();
        let mut r = [Rates::<V>::default(); 4];
        // The stages' slopes of q (the stage velocities) and of the temperatures.
        let mut k_q = [[zero; 6]; 4];
        let mut k_t = [[zero; 4]; 4];
        let mut stage_q = [zero; 6];
        let mut stage_qd = [zero; 6];
        let mut stage_t = [zero; 4];
        // The stage's coefficient factors (stiffness, damping) of each mount, with coupling.
        let mut factors = [[zero; 2]; 4];
        let mut floored = vec![[[false; 2]; 4]; V::LANES];
        // F_in at the start of the step; the end of step n is the start of step n+1, at the
        // same time computed the same way, so it is carried over rather than recomputed.
        let mut f_start = engine_force(dyn_, 0.0);
        // The force at the step's later stage times, several at once when the lanes' cranks
        // turn alike: the tableau's two times after the step's start.
        let fractions = [RK4.c[1], RK4.c[3]];
        debug_assert!(
            (1..4).all(|s| RK4.c[s] == RK4.c[s - 1] || fractions.contains(&RK4.c[s])),
            "every later stage time is one of the two"
        );
        let mut forces = dyn_
            .engine
            .as_ref()
            .and_then(|e| ForcesAhead::<V>::new(e, dt, fractions));
        let mut temps = self.heating.map(|h| [h.ambient_c; 4]);
        let mut outcomes: Vec<Option<Outcome>> = vec![None; V::LANES];
        let mut running = V::LANES;
        let limits = V::from_fn(|i| self.divergence_limits_m[i]);
        // The truck's state, each stage's state (whose velocities are the stage's slopes of
        // the positions) and rates, its ledger, and the road under the contacts.
        let mut body = ChassisState::<V>::default();
        let mut stage_body = [ChassisState::<V>::default(); 4];
        let mut body_rates = [ChassisRates::<V>::default(); 4];
        let mut body_ledger = ChassisLedger::<V>::default();
        let mut road = FrameState::<V>::default();
        let positions = dyn_.mounts.each_ref().map(|m| &m.position_m);
        // Everything called from here is inlined (`inline(always)`, no closures), so that it
        // is compiled with the instruction set of the kernel that calls `integrate`.

        'steps: for n in 0..self.steps {
            self.frame.begin_step(n, &mut self.streams);
            let u: V = self.streams.uniform();
            let torque = match &dyn_.torque {
                Some(m) => m.torque(u),
                None => zero,
            };
            let mut loads = Loads {
                f_in_n: f_start,
                torque_nm: torque,
            };

            for s in 0..4 {
                let c = RK4.c[s];
                let t_s = (n as f64 + c) * dt;
                if s == 0 {
                    stage_q = q;
                    stage_qd = qd;
                    if let Some(t) = &temps {
                        stage_t = *t;
                    }
                } else {
                    let h = RK4.a[s - 1] * dt;
                    for k in 0..6 {
                        stage_q[k] = k_q[s - 1][k].mul_add(V::splat(h), q[k]);
                        stage_qd[k] = r[s - 1].qdd[k].mul_add(V::splat(h), qd[k]);
                    }
                    if let Some(t) = &temps {
                        for i in 0..4 {
                            stage_t[i] = k_t[s - 1][i].mul_add(V::splat(h), t[i]);
                        }
                    }
                }
                // Stages at the same time share the frame and the loads (for a truck, the
                // road under it: its frame is a state like the powertrain).
                if s == 0 || c != RK4.c[s - 1] {
                    let at = if TRUCK { &mut road } else { &mut frame_state };
                    self.frame.at(t_s, c, at);
                    if s > 0 {
                        loads.f_in_n = match &mut forces {
                            Some(ahead) => ahead.force(n, usize::from(c == fractions[1])),
                            None => engine_force(dyn_, t_s),
                        };
                    }
                    // The firing pulsation follows the crank through the step; the drive
                    // torque's draw is held over it.
                    if let Some(firing) = &dyn_.firing {
                        loads.torque_nm = torque + firing.torque(t_s);
                    }
                }
                if TRUCK {
                    stage_body[s] = if s == 0 {
                        body
                    } else {
                        let h = V::splat(RK4.a[s - 1] * dt);
                        let (slope, rate) = (&stage_body[s - 1], &body_rates[s - 1]);
                        let mut b = body;
                        for k in 0..3 {
                            b.p[k] = slope.pd[k].mul_add(h, body.p[k]);
                            b.pd[k] = rate.pdd[k].mul_add(h, body.pd[k]);
                        }
                        for c in 0..4 {
                            b.zu[c] = slope.zud[c].mul_add(h, body.zu[c]);
                            b.zud[c] = rate.zudd[c].mul_add(h, body.zud[c]);
                        }
                        b
                    };
                    Chassis::frame_state(&stage_body[s], &mut frame_state);
                }
                k_q[s] = stage_qd;
                if COUPLED && let Some(couplings) = &self.coupling {
                    for i in 0..4 {
                        factors[i] = factors_in_lanes(couplings, stage_t[i], i, &mut floored);
                    }
                }
                let scale = if COUPLED { Some(&factors) } else { None };
                dyn_.rates(&stage_q, &stage_qd, &frame_state, loads, scale, &mut r[s]);
                if TRUCK && let Some(chassis) = &self.chassis {
                    let mounts = mounts_on_frame(positions, &r[s].force_n);
                    chassis.rates(
                        &stage_body[s],
                        &road,
                        mounts,
                        loads.torque_nm,
                        &mut body_rates[s],
                    );
                }
                if let Some(h) = &self.heating {
                    k_t[s] = h.rates(&stage_t, &r[s]);
                }

                if s == 0 {
                    // The first stage at tₙ is also the sample the observers and the
                    // divergence check see. A tree of maxima: shorter dependency chains than a
                    // fold, the same value.
                    let mut by_mount = [zero; 4];
                    for (m, d) in by_mount.iter_mut().zip(&r[0].deformation_m) {
                        *m = d[0].abs().max(d[1].abs()).max(d[2].abs());
                    }
                    let peak = by_mount[0]
                        .max(by_mount[1])
                        .max(by_mount[2].max(by_mount[3]));
                    let scan = peak.any_greater(limits);
                    for i in (0..V::LANES).filter(|_| scan) {
                        let m = peak.lane(i);
                        if outcomes[i].is_none() && m > self.divergence_limits_m[i] {
                            let status = Status::Diverged {
                                t_fail_s: t_s,
                                why: Divergence::Deformation { m },
                            };
                            outcomes[i] = Some(end_of(
                                i,
                                status,
                                n,
                                &ledger,
                                &q,
                                &qd,
                                &frame_state,
                                &temps,
                                floored[i],
                                TRUCK.then_some((&body, &body_ledger, &road)),
                            ));
                            observer.retire(i);
                            running -= 1;
                        }
                    }
                    if running == 0 {
                        break 'steps;
                    }
                    observer.observe(&Sample {
                        n,
                        t_s,
                        q: &q,
                        qd: &qd,
                        frame: &frame_state,
                        loads,
                        rates: &r[0],
                        ledger: &ledger,
                    });
                }
            }

            let w = dt / RK4.d;
            let mut sum = zero;
            for k in 0..6 {
                let mut dq = k_q[0][k] * RK4.b[0];
                let mut dqd = r[0].qdd[k] * RK4.b[0];
                for s in 1..4 {
                    dq = k_q[s][k].mul_add(V::splat(RK4.b[s]), dq);
                    dqd = r[s].qdd[k].mul_add(V::splat(RK4.b[s]), dqd);
                }
                q[k] = dq.mul_add(V::splat(w), q[k]);
                qd[k] = dqd.mul_add(V::splat(w), qd[k]);
                sum += q[k] + qd[k];
            }
            for s in 0..4 {
                ledger.add(RK4.b[s] * w, &r[s]);
            }
            if TRUCK {
                let step = |x: &mut V, slope: [V; 4]| {
                    let mut d = slope[0] * RK4.b[0];
                    for s in 1..4 {
                        d = slope[s].mul_add(V::splat(RK4.b[s]), d);
                    }
                    *x = d.mul_add(V::splat(w), *x);
                };
                for k in 0..3 {
                    step(&mut body.p[k], stage_body.map(|b| b.pd[k]));
                    step(&mut body.pd[k], body_rates.map(|r| r.pdd[k]));
                }
                for c in 0..4 {
                    step(&mut body.zu[c], stage_body.map(|b| b.zud[c]));
                    step(&mut body.zud[c], body_rates.map(|r| r.zudd[c]));
                }
                for s in 0..4 {
                    body_ledger.add(RK4.b[s] * w, &body_rates[s]);
                }
                sum += body.sum();
                // The frame at the new state, as the outcome and the next step see it.
                Chassis::frame_state(&body, &mut frame_state);
            }
            if let Some(t) = &mut temps {
                for i in 0..4 {
                    let mut dt_i = k_t[0][i] * RK4.b[0];
                    for s in 1..4 {
                        dt_i = k_t[s][i].mul_add(V::splat(RK4.b[s]), dt_i);
                    }
                    t[i] = dt_i.mul_add(V::splat(w), t[i]);
                }
            }
            f_start = loads.f_in_n;

            let scan = !sum.all_finite();
            for i in (0..V::LANES).filter(|_| scan) {
                if outcomes[i].is_none() && !sum.lane(i).is_finite() {
                    let status = Status::Diverged {
                        t_fail_s: (n + 1) as f64 * dt,
                        why: Divergence::NonFinite,
                    };
                    outcomes[i] = Some(end_of(
                        i,
                        status,
                        n + 1,
                        &ledger,
                        &q,
                        &qd,
                        &frame_state,
                        &temps,
                        floored[i],
                        TRUCK.then_some((&body, &body_ledger, &road)),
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
                        Status::Ok,
                        self.steps,
                        &ledger,
                        &q,
                        &qd,
                        &frame_state,
                        &temps,
                        floored[i],
                        TRUCK.then_some((&body, &body_ledger, &road)),
                    )
                })
            })
            .collect()
    }
}
