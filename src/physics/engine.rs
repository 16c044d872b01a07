//! The engine's loads on the powertrain: the second-order inertial force of the reciprocating
//! masses (paper eqs 28–29), the drive-torque reaction (paper eq 30) and the firing-torque
//! pulsation about the crank axis (docs/physics.md §12), and the orders they excite.

use super::mounts::generalised_force;
use crate::simd::{Real, cos, gather};

/// F_in(t) = 4 m_r r ω² λ cos(2ωt) along the cylinder axis (−sin γ, 0, cos γ) at point E,
/// of one job or of several side by side.
///
/// In a run-up the crank speed changes linearly, ω(t) = ω₀ + (ω₁ − ω₀) t/T, and the force
/// uses the instantaneous speed and phase: F_in = 4 m_r r λ ω(t)² cos 2φ(t), with
/// φ(t) = ω₀ t + (ω₁ − ω₀) t²/(2T). A constant speed is the run-up with ω₁ = ω₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialForce<V = f64> {
    /// 4 m_r r λ (kg m): the amplitude is this times ω². The paper's eq 28 drops r, which its
    /// own legend lists; we keep it.
    pub mass_factor: V,
    /// Crank speed ω₀ = 2π n / 60 (rad/s) at the start; the force turns at 2ω.
    pub crank_rad_s: V,
    /// The crank's acceleration (ω₁ − ω₀)/T (rad/s²), 0 at constant speed.
    pub accel_rad_s2: V,
    /// J_Eᵀ (−sin γ, 0, cos γ): the generalised force of a unit force at E (1, m).
    pub unit_generalised: [V; 6],
}

impl InertialForce {
    /// From engine speed (rpm), reciprocating mass (kg), crank radius (m), rod ratio λ,
    /// point E (m) and cylinder angle γ (rad).
    pub fn new(
        speed_rpm: f64,
        reciprocating_mass_kg: f64,
        crank_radius_m: f64,
        rod_ratio: f64,
        point_m: [f64; 3],
        angle_rad: f64,
    ) -> Self {
        let omega = 2.0 * std::f64::consts::PI * speed_rpm / 60.0;
        let direction = [-angle_rad.sin(), 0.0, angle_rad.cos()];
        Self {
            mass_factor: 4.0 * reciprocating_mass_kg * crank_radius_m * rod_ratio,
            crank_rad_s: omega,
            accel_rad_s2: 0.0,
            unit_generalised: generalised_force(point_m, direction),
        }
    }

    /// The same engine running up linearly to `to_rpm` over `duration_s`.
    pub fn ramp_to(self, to_rpm: f64, duration_s: f64) -> Self {
        let to = 2.0 * std::f64::consts::PI * to_rpm / 60.0;
        Self {
            accel_rad_s2: (to - self.crank_rad_s) / duration_s,
            ..self
        }
    }

    /// 4 m_r r ω₀² λ (N), the amplitude at the start.
    pub fn amplitude_n(&self) -> f64 {
        self.mass_factor * self.crank_rad_s * self.crank_rad_s
    }
}

impl<V: Real> InertialForce<V> {
    /// The engines of several jobs, lane i from `jobs[i]` (padded with the last).
    pub fn side_by_side(jobs: &[InertialForce]) -> Self {
        let [mass_factor, crank_rad_s, accel_rad_s2] = gather(jobs, |e: &InertialForce| {
            [e.mass_factor, e.crank_rad_s, e.accel_rad_s2]
        });
        Self {
            mass_factor,
            crank_rad_s,
            accel_rad_s2,
            unit_generalised: gather(jobs, |e: &InertialForce| e.unit_generalised),
        }
    }

    /// F_in at time `t_s` (N).
    #[inline(always)]
    pub fn force(&self, t_s: f64) -> V {
        let (w, cos_2phase) = crank_at(self.crank_rad_s, self.accel_rad_s2, V::splat(t_s));
        self.mass_factor * w * w * cos_2phase
    }

    /// Whether every lane's crank turns alike (the same speed and acceleration, bit for bit),
    /// so that its state at a time is one number for all of them.
    pub fn cranks_alike(&self) -> bool {
        let (w, a) = (self.crank_rad_s.lane(0), self.accel_rad_s2.lane(0));
        (0..V::LANES).all(|i| {
            self.crank_rad_s.lane(i).to_bits() == w.to_bits()
                && self.accel_rad_s2.lane(i).to_bits() == a.to_bits()
        })
    }
}

/// The crank's speed ω = ω₀ + αt (rad/s) and cos 2φ, φ = ω₀t + αt²/2, at times `t_s` (s),
/// lane by lane: [`InertialForce::force`] and [`ForcesAhead`] both read it, so that they do
/// the same operations.
#[inline(always)]
fn crank_at<V: Real>(crank_rad_s: V, accel_rad_s2: V, t_s: V) -> (V, V) {
    let w = crank_rad_s + accel_rad_s2 * t_s;
    let phase = crank_rad_s * t_s + accel_rad_s2 * (t_s * 0.5) * t_s;
    (w, cos(phase * 2.0))
}

/// F_in at the stage times of the steps ahead, for lanes whose cranks turn alike
/// ([`InertialForce::cranks_alike`]): the crank's speed and cos 2φ are computed for
/// `V::LANES` stage times at once, one time in each lane, rather than for one time in every
/// lane. A step n evaluates the force at its two later stage times, (n + f₀)Δt and
/// (n + f₁)Δt (for RK4, f = ½ and 1); each force is the one [`InertialForce::force`] gives
/// there, bit for bit, since each lane does the same operations on the same numbers.
#[derive(Debug, Clone)]
pub struct ForcesAhead<V = f64> {
    /// The lanes' 4 m_r r λ (kg m), as [`InertialForce`]'s.
    mass_factor: V,
    /// The cranks' common ω₀ (rad/s) and α (rad/s²).
    crank_rad_s: f64,
    accel_rad_s2: f64,
    /// Δt (s).
    dt_s: f64,
    /// f₀ and f₁, fractions of Δt.
    fractions: [f64; 2],
    /// The index 2n + (0 or 1) of the stage time in lane 0.
    first: u64,
    /// ω (rad/s) at the stage times first, first + 1, … one a lane.
    speed_rad_s: V,
    /// cos 2φ at the same times.
    cos_2phase: V,
}

impl<V: Real> ForcesAhead<V> {
    /// The forces of `engine` in steps of `dt_s` at fractions `fractions` of each, from step
    /// 0; none when its lanes' cranks do not turn alike.
    pub fn new(engine: &InertialForce<V>, dt_s: f64, fractions: [f64; 2]) -> Option<Self> {
        engine.cranks_alike().then(|| {
            let mut ahead = Self {
                mass_factor: engine.mass_factor,
                crank_rad_s: engine.crank_rad_s.lane(0),
                accel_rad_s2: engine.accel_rad_s2.lane(0),
                dt_s,
                fractions,
                first: 0,
                speed_rad_s: V::splat(0.0),
                cos_2phase: V::splat(0.0),
            };
            ahead.compute_from(0);
            ahead
        })
    }

    /// F_in at (n + f_which)Δt in step `n`, `which` 0 or 1 (N).
    #[inline(always)]
    pub fn force(&mut self, n: u64, which: usize) -> V {
        let index = 2 * n + which as u64;
        let lanes = V::LANES as u64;
        if index.wrapping_sub(self.first) >= lanes {
            self.compute_from(index - index % lanes);
        }
        let j = (index - self.first) as usize;
        let w = V::splat(self.speed_rad_s.lane(j));
        self.mass_factor * w * w * V::splat(self.cos_2phase.lane(j))
    }

    /// The crank at stage times `first`, `first` + 1, … in the lanes.
    #[inline(always)]
    fn compute_from(&mut self, first: u64) {
        self.first = first;
        let mut t_s = V::splat(0.0);
        for j in 0..V::LANES {
            let at = first + j as u64;
            let fraction = self.fractions[(at % 2) as usize];
            t_s.set_lane(j, ((at / 2) as f64 + fraction) * self.dt_s);
        }
        let (crank, accel) = (V::splat(self.crank_rad_s), V::splat(self.accel_rad_s2));
        (self.speed_rad_s, self.cos_2phase) = crank_at(crank, accel, t_s);
    }
}

/// The order of the crank at which an engine of `cylinders` cylinders and `strokes` strokes
/// fires: N/2 for a four-stroke (each cylinder fires every second turn, N·n/120 Hz), N for a
/// two-stroke.
pub fn firing_order(cylinders: u32, strokes: u32) -> f64 {
    2.0 * f64::from(cylinders) / f64::from(strokes)
}

/// The order of the crank at which the second-order inertial force turns (it goes as cos 2φ).
pub const INERTIAL_ORDER: f64 = 2.0;

/// One harmonic of the torque pulsation, T cos(k φ(t) + φ_k) with φ the crank's phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueHarmonic<V = f64> {
    /// The order k: multiples of the crank's turning frequency n/60 (1).
    pub order: V,
    /// The amplitude T (N m, peak).
    pub amplitude_nm: V,
    /// The phase φ_k against the crank's phase (rad).
    pub phase_rad: V,
}

/// The torque pulsation of the firing (docs/physics.md §12), Σ_k T_k cos(k φ(t) + φ_k), on the
/// roll coordinate where the drive torque acts, of one job or of several side by side. The
/// crank turns as in [`InertialForce`]: φ(t) = ω₀t + αt²/2 in a run-up.
#[derive(Debug, Clone, PartialEq)]
pub struct FiringTorque<V = f64> {
    /// Crank speed ω₀ = 2π n / 60 (rad/s) at the start.
    pub crank_rad_s: V,
    /// The crank's acceleration (ω₁ − ω₀)/T (rad/s²), 0 at constant speed.
    pub accel_rad_s2: V,
    /// The harmonics, at least one; lanes side by side have as many each.
    pub harmonics: Vec<TorqueHarmonic<V>>,
}

impl FiringTorque {
    /// The pulsation of an engine at `speed_rpm` with `harmonics`.
    pub fn new(speed_rpm: f64, harmonics: Vec<TorqueHarmonic>) -> Self {
        Self {
            crank_rad_s: 2.0 * std::f64::consts::PI * speed_rpm / 60.0,
            accel_rad_s2: 0.0,
            harmonics,
        }
    }

    /// The same engine running up linearly to `to_rpm` over `duration_s`.
    pub fn ramp_to(self, to_rpm: f64, duration_s: f64) -> Self {
        let to = 2.0 * std::f64::consts::PI * to_rpm / 60.0;
        Self {
            accel_rad_s2: (to - self.crank_rad_s) / duration_s,
            ..self
        }
    }
}

impl<V: Real> FiringTorque<V> {
    /// The pulsations of several jobs, lane i from `jobs[i]` (padded with the last).
    ///
    /// # Panics
    /// If the jobs' pulsations have different numbers of harmonics.
    pub fn side_by_side(jobs: &[FiringTorque]) -> Self {
        let count = jobs[0].harmonics.len();
        assert!(
            jobs.iter().all(|f| f.harmonics.len() == count),
            "a batch's firing torques have as many harmonics"
        );
        let [crank_rad_s, accel_rad_s2] =
            gather(jobs, |f: &FiringTorque| [f.crank_rad_s, f.accel_rad_s2]);
        let harmonics = (0..count)
            .map(|h| {
                let [order, amplitude_nm, phase_rad] = gather(jobs, |f: &FiringTorque| {
                    let t = &f.harmonics[h];
                    [t.order, t.amplitude_nm, t.phase_rad]
                });
                TorqueHarmonic {
                    order,
                    amplitude_nm,
                    phase_rad,
                }
            })
            .collect();
        Self {
            crank_rad_s,
            accel_rad_s2,
            harmonics,
        }
    }

    /// Σ_k T_k cos(k φ(t) + φ_k) at time `t_s` (N m).
    #[inline(always)]
    pub fn torque(&self, t_s: f64) -> V {
        let t = V::splat(t_s);
        let phase = self.crank_rad_s * t + self.accel_rad_s2 * (t * 0.5) * t;
        let mut sum = V::splat(0.0);
        for h in &self.harmonics {
            sum = h
                .amplitude_nm
                .mul_add(cos(phase.mul_add(h.order, h.phase_rad)), sum);
        }
        sum
    }
}

/// M(t) = −Mₑ i₀ i_m (1 − m/2 + m·U) on the roll coordinate, U uniform on [0, 1), of one job
/// or of several side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveTorque<V = f64> {
    /// Mₑ i₀ i_m (N m).
    pub mean_nm: V,
    /// Modulation m (the paper's 0.1 gives the factor 0.95 + 0.1 U).
    pub modulation: V,
}

impl<V: Real> DriveTorque<V> {
    /// The torques of several jobs, lane i from `jobs[i]` (padded with the last).
    pub fn side_by_side(jobs: &[DriveTorque]) -> Self {
        let [mean_nm, modulation] = gather(jobs, |m: &DriveTorque| [m.mean_nm, m.modulation]);
        Self {
            mean_nm,
            modulation,
        }
    }

    /// The torque (N m) for the uniform draw `u`.
    #[inline(always)]
    pub fn torque(&self, u: V) -> V {
        -self.mean_nm * (V::splat(1.0) - self.modulation * 0.5 + self.modulation * u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Lanes;

    /// Every force of the steps ahead, taken in the order the step takes them, is
    /// [`InertialForce::force`] at (n + c)Δt bit for bit: one job, and lanes whose cranks ramp
    /// alike but whose reciprocating masses differ.
    fn forces_ahead_equal_the_force_at_each_time<V: Real>() {
        let dt = 1.0 / 1024.0;
        let jobs: Vec<InertialForce> = (0..V::LANES)
            .map(|i| {
                InertialForce::new(
                    1300.0,
                    2.0 + 0.3 * i as f64,
                    0.065,
                    0.283,
                    [0.3, 0.0, 0.1],
                    0.1,
                )
                .ramp_to(2500.0, 0.7)
            })
            .collect();
        let engine = InertialForce::<V>::side_by_side(&jobs);
        let fractions = [0.5, 1.0];
        let mut ahead = ForcesAhead::<V>::new(&engine, dt, fractions).expect("cranks alike");
        // From step 0, and from a step far on that is not on a block's edge.
        for n in (0..101u64).chain((1 << 21) - 3..(1 << 21) + 37) {
            for (which, c) in fractions.into_iter().enumerate() {
                let t_s = (n as f64 + c) * dt;
                let (got, want) = (ahead.force(n, which), engine.force(t_s));
                for i in 0..V::LANES {
                    assert_eq!(
                        got.lane(i).to_bits(),
                        want.lane(i).to_bits(),
                        "step {n}, stage time {c}, lane {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn forces_ahead_are_the_force_at_each_stage_time() {
        forces_ahead_equal_the_force_at_each_time::<f64>();
        forces_ahead_equal_the_force_at_each_time::<Lanes<2>>();
        forces_ahead_equal_the_force_at_each_time::<Lanes<4>>();
        forces_ahead_equal_the_force_at_each_time::<Lanes<8>>();
    }

    #[test]
    fn cranks_at_different_speeds_are_not_alike() {
        let at = |rpm| InertialForce::new(rpm, 2.6, 0.065, 0.283, [0.3, 0.0, 0.1], 0.0);
        let two = InertialForce::<Lanes<2>>::side_by_side(&[at(1300.0), at(1300.0)]);
        assert!(two.cranks_alike());
        let two =
            InertialForce::<Lanes<2>>::side_by_side(&[at(1300.0), at(1300.0).ramp_to(2000.0, 1.0)]);
        assert!(!two.cranks_alike());
        let two = InertialForce::<Lanes<2>>::side_by_side(&[at(1300.0), at(1301.0)]);
        assert!(!two.cranks_alike());
    }

    #[test]
    fn paper_defaults_give_the_hand_computed_amplitude() {
        // 4 · 2.6 kg · 0.065 m · (136.136 s⁻¹)² · 0.283 = 0.676 · 18532.9 · 0.283 = 3545.5 N.
        let f = InertialForce::new(1300.0, 2.6, 0.065, 0.283, [0.3, 0.0, 0.1], 0.0);
        assert!(
            (f.amplitude_n() - 3545.5).abs() < 0.1,
            "{}",
            f.amplitude_n()
        );
        // Vertical force at E = (0.3, 0, 0.1): heave 1 and pitch moment a_E = 0.3.
        assert_eq!(f.unit_generalised, [0.0, 0.0, 1.0, 0.0, 0.3, 0.0]);
    }

    #[test]
    fn torque_factor_spans_the_papers_band() {
        let m = DriveTorque {
            mean_nm: 428.0 * 3.83,
            modulation: 0.1,
        };
        assert!((m.torque(0.0) + 0.95 * 428.0 * 3.83).abs() < 1e-9);
        assert!((m.torque(1.0) + 1.05 * 428.0 * 3.83).abs() < 1e-9);
    }
}
