//! The engine's loads on the powertrain: the second-order inertial force of the reciprocating
//! masses (paper eqs 28–29) and the drive-torque reaction (paper eq 30).

use super::mounts::generalised_force;

/// F_in(t) = 4 m_r r ω² λ cos(2ωt) along the cylinder axis (−sin γ, 0, cos γ) at point E.
///
/// In a run-up the crank speed changes linearly, ω(t) = ω₀ + (ω₁ − ω₀) t/T, and the force
/// uses the instantaneous speed and phase: F_in = 4 m_r r λ ω(t)² cos 2φ(t), with
/// φ(t) = ω₀ t + (ω₁ − ω₀) t²/(2T).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialForce {
    /// 4 m_r r ω² λ (N) at the start. The paper's eq 28 drops r, which its own legend lists;
    /// we keep it.
    pub amplitude_n: f64,
    /// Crank speed ω = 2π n / 60 (rad/s) at the start; the force turns at 2ω.
    pub crank_rad_s: f64,
    /// J_Eᵀ (−sin γ, 0, cos γ): the generalised force of a unit force at E (1, m).
    pub unit_generalised: [f64; 6],
    /// 4 m_r r λ (kg m): the amplitude is this times ω².
    pub mass_factor: f64,
    /// A run-up: the crank acceleration (ω₁ − ω₀)/T (rad/s²).
    pub ramp: Option<f64>,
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
            amplitude_n: 4.0 * reciprocating_mass_kg * crank_radius_m * omega * omega * rod_ratio,
            crank_rad_s: omega,
            unit_generalised: generalised_force(point_m, direction),
            mass_factor: 4.0 * reciprocating_mass_kg * crank_radius_m * rod_ratio,
            ramp: None,
        }
    }

    /// The same engine running up linearly to `to_rpm` over `duration_s`.
    pub fn ramp_to(self, to_rpm: f64, duration_s: f64) -> Self {
        let to = 2.0 * std::f64::consts::PI * to_rpm / 60.0;
        Self {
            ramp: Some((to - self.crank_rad_s) / duration_s),
            ..self
        }
    }

    /// F_in at time `t_s` (N).
    #[inline(always)]
    pub fn force(&self, t_s: f64) -> f64 {
        match self.ramp {
            None => self.amplitude_n * (2.0 * self.crank_rad_s * t_s).cos(),
            Some(accel) => {
                let w = self.crank_rad_s + accel * t_s;
                let phase = self.crank_rad_s * t_s + 0.5 * accel * t_s * t_s;
                self.mass_factor * w * w * (2.0 * phase).cos()
            }
        }
    }
}

/// M(t) = −Mₑ i₀ i_m (1 − m/2 + m·U) on the roll coordinate, U uniform on [0, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveTorque {
    /// Mₑ i₀ i_m (N m).
    pub mean_nm: f64,
    /// Modulation m (the paper's 0.1 gives the factor 0.95 + 0.1 U).
    pub modulation: f64,
}

impl DriveTorque {
    /// The torque (N m) for the uniform draw `u`.
    #[inline(always)]
    pub fn torque(&self, u: f64) -> f64 {
        -self.mean_nm * (1.0 - 0.5 * self.modulation + self.modulation * u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_give_the_hand_computed_amplitude() {
        // 4 · 2.6 kg · 0.065 m · (136.136 s⁻¹)² · 0.283 = 0.676 · 18532.9 · 0.283 = 3545.5 N.
        let f = InertialForce::new(1300.0, 2.6, 0.065, 0.283, [0.3, 0.0, 0.1], 0.0);
        assert!((f.amplitude_n - 3545.5).abs() < 0.1, "{}", f.amplitude_n);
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
