//! The hydraulic mount of docs/physics.md §11 (lumped; Kim & Singh, Christopherson & Jazar),
//! along the mount's w axis: the rubber carries the Kelvin law and pumps fluid with its piston
//! area A_p from the upper chamber (compliance C₁) through the inertia track (inertia I_t,
//! resistance R_t + R_q|Q|) into the lower chamber (C₂); a decoupler plate (I_d, R_d) passes
//! flow Q_d beside the track until its swept volume V_d reaches the gap ± g_d A_d, where a stiff
//! stop closes it.
//!
//! ```text
//! C₁ ṗ₁ = A_p v − Q − Q_d,   C₂ ṗ₂ = Q + Q_d,   I_t Q̇ + R_t Q + R_q Q|Q| = p₁ − p₂,
//! I_d Q̇_d + R_d Q_d + k_s [ρ(V_d − V_g) − ρ(−V_d − V_g)] = p₁ − p₂,   V̇_d = Q_d,
//! f = f_Kelvin(d, v) + A_p p₁,
//! ```
//!
//! V_g = g_d A_d and ρ the [smoothed ramp](super::smooth_ramp) over a tenth of V_g. Pressures
//! are relative to the static ones (cavitation is not modelled). States: [p₁, p₂, Q, Q_d, V_d].

use realfft::num_complex::Complex64;

use super::kelvin::elastic_energy;
use super::{Dissipation, Element, MAX_STATES, States, smooth_ramp, smooth_ramp_energy};
use crate::physics::mounts::KelvinLaw;
use crate::simd::{Real, gather};

/// The decoupler: a plate free within a gap, then stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decoupler<V = f64> {
    /// V_g = g_d A_d, the volume the plate sweeps from its middle to a stop (m³).
    pub gap_volume: V,
    /// I_d, the inertia of the plate and the fluid it moves (kg/m⁴).
    pub inertia: V,
    /// R_d, its flow resistance (N s/m⁵).
    pub resistance: V,
    /// k_s, the stop's stiffness against swept volume (N/m⁵).
    pub stop_stiffness: V,
    /// The width over which the stop's ramp is smoothed (m³): a tenth of V_g.
    pub stop_width: V,
}

/// The hydraulic mount's element along its w axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydraulic<V = f64> {
    /// The rubber's law of today, in d and v.
    pub rubber: KelvinLaw<V>,
    /// A_p, the effective piston area of the rubber (m²).
    pub piston_area: V,
    /// C₁, the upper chamber's volume compliance (m⁵/N).
    pub upper_compliance: V,
    /// C₂, the lower chamber's (bellows') volume compliance (m⁵/N).
    pub lower_compliance: V,
    /// I_t, the inertia of the fluid in the track (kg/m⁴).
    pub track_inertia: V,
    /// R_t, the track's linear resistance (N s/m⁵).
    pub track_resistance: V,
    /// R_q, its quadratic resistance (N s²/m⁸).
    pub track_resistance_quadratic: V,
    /// The decoupler; `None` when its gap is 0 (no plate).
    pub decoupler: Option<Decoupler<V>>,
}

/// Indices of the states.
const P1: usize = 0;
const P2: usize = 1;
const Q: usize = 2;
const QD: usize = 3;
const VD: usize = 4;

impl<V: Real> Hydraulic<V> {
    /// The same mount of several jobs, lane i from `jobs[i]` (padded with the last); their
    /// decouplers all present or all absent.
    pub fn side_by_side(jobs: &[Hydraulic]) -> Self {
        assert!(
            jobs.iter()
                .all(|h| h.decoupler.is_some() == jobs[0].decoupler.is_some()),
            "a batch's hydraulic mounts all have a decoupler or none has"
        );
        let rubber: Vec<KelvinLaw> = jobs.iter().map(|h| h.rubber).collect();
        let [a, c1, c2, it, rt, rq] = gather(jobs, |h: &Hydraulic| {
            [
                h.piston_area,
                h.upper_compliance,
                h.lower_compliance,
                h.track_inertia,
                h.track_resistance,
                h.track_resistance_quadratic,
            ]
        });
        let decoupler = jobs[0].decoupler.map(|_| {
            let [gap_volume, inertia, resistance, stop_stiffness, stop_width] =
                gather(jobs, |h: &Hydraulic| {
                    let d = h.decoupler.expect("checked above");
                    [
                        d.gap_volume,
                        d.inertia,
                        d.resistance,
                        d.stop_stiffness,
                        d.stop_width,
                    ]
                });
            Decoupler {
                gap_volume,
                inertia,
                resistance,
                stop_stiffness,
                stop_width,
            }
        });
        Hydraulic {
            rubber: super::kelvin::kelvin_side_by_side(&rubber),
            piston_area: a,
            upper_compliance: c1,
            lower_compliance: c2,
            track_inertia: it,
            track_resistance: rt,
            track_resistance_quadratic: rq,
            decoupler,
        }
    }

    /// k_s [ρ(V_d − V_g) − ρ(−V_d − V_g)], the stops' pressure on the plate (Pa).
    #[inline(always)]
    fn stop_pressure(d: &Decoupler<V>, vd: V) -> V {
        let open = smooth_ramp(vd - d.gap_volume, d.stop_width);
        let closed = smooth_ramp(-vd - d.gap_volume, d.stop_width);
        d.stop_stiffness * (open - closed)
    }
}

impl<V: Real> Element<V> for Hydraulic<V> {
    fn states(&self) -> usize {
        if self.decoupler.is_some() { 5 } else { 3 }
    }

    #[inline(always)]
    fn rates(&self, _d: V, v: V, s: &States<V>) -> States<V> {
        let mut out = [V::default(); MAX_STATES];
        let dp = s[P1] - s[P2];
        let through = match &self.decoupler {
            Some(_) => s[Q] + s[QD],
            None => s[Q],
        };
        out[P1] = (self.piston_area * v - through) / self.upper_compliance;
        out[P2] = through / self.lower_compliance;
        let loss = self
            .track_resistance_quadratic
            .mul_add(s[Q].abs(), self.track_resistance);
        out[Q] = (dp - loss * s[Q]) / self.track_inertia;
        if let Some(d) = &self.decoupler {
            let stop = Self::stop_pressure(d, s[VD]);
            out[QD] = (dp - d.resistance * s[QD] - stop) / d.inertia;
            out[VD] = s[QD];
        }
        out
    }

    #[inline(always)]
    fn force(&self, d: V, v: V, s: &States<V>) -> V {
        self.rubber.elastic(d) + self.rubber.damping(v) + self.piston_area * s[P1]
    }

    #[inline(always)]
    fn dissipation(&self, _d: V, v: V, s: &States<V>) -> Dissipation<V> {
        let q = s[Q];
        let track = q
            * q
            * self
                .track_resistance_quadratic
                .mul_add(q.abs(), self.track_resistance);
        let plate = match &self.decoupler {
            Some(d) => d.resistance * s[QD] * s[QD],
            None => V::default(),
        };
        Dissipation {
            rubber_w: self.rubber.damping(v) * v,
            fluid_w: track + plate,
        }
    }

    #[inline(always)]
    fn stored_energy(&self, d: V, s: &States<V>) -> V {
        let half = |c: V, x: V| c * x * x * 0.5;
        let mut e = elastic_energy(&self.rubber, d)
            + half(self.upper_compliance, s[P1])
            + half(self.lower_compliance, s[P2])
            + half(self.track_inertia, s[Q]);
        if let Some(dc) = &self.decoupler {
            let stops = smooth_ramp_energy(s[VD] - dc.gap_volume, dc.stop_width)
                + smooth_ramp_energy(-s[VD] - dc.gap_volume, dc.stop_width);
            e += half(dc.inertia, s[QD]) + dc.stop_stiffness * stops;
        }
        e
    }
}

impl Hydraulic {
    /// K*(ω) (N/m) at `omega` (rad/s) of the linear mount with the decoupler locked:
    /// k_r + iωb_r + A_p² iωZ/(1 + iωC₁Z), Z = iωI_t + R_t + 1/(iωC₂).
    pub fn complex_stiffness(&self, omega: f64) -> Complex64 {
        self.through(omega, self.track(omega))
    }

    /// K*(ω) with the decoupler free (an amplitude that never reaches its stops): the plate's
    /// path iωI_d + R_d beside the track's; the locked K* without a decoupler.
    pub fn complex_stiffness_free(&self, omega: f64) -> Complex64 {
        let track = self.track(omega);
        match &self.decoupler {
            None => self.through(omega, track),
            Some(d) => {
                let plate = Complex64::new(d.resistance, omega * d.inertia);
                self.through(omega, track * plate / (track + plate))
            }
        }
    }

    /// iωI_t + R_t, the track's impedance (N s/m⁵).
    fn track(&self, omega: f64) -> Complex64 {
        Complex64::new(self.track_resistance, omega * self.track_inertia)
    }

    /// K* for the path `between` the chambers (N s/m⁵).
    fn through(&self, omega: f64, between: Complex64) -> Complex64 {
        let iw = Complex64::new(0.0, omega);
        let z = between + 1.0 / (iw * self.lower_compliance);
        let a2 = self.piston_area * self.piston_area;
        Complex64::new(self.rubber.c1, omega * self.rubber.k1)
            + a2 * iw * z / (1.0 + iw * self.upper_compliance * z)
    }

    /// The slowest decay time (s) of the fluid's oscillation through the track, or through the
    /// free decoupler (the plate's mean position, which moves no force, left out).
    pub fn slowest_time_s(&self) -> f64 {
        let chambers = 1.0 / self.upper_compliance + 1.0 / self.lower_compliance;
        let mut rate = decay_rate(self.track_inertia, self.track_resistance, chambers);
        if let Some(d) = &self.decoupler {
            rate = rate.min(decay_rate(d.inertia, d.resistance, chambers));
        }
        1.0 / rate
    }

    /// An upper estimate of the fastest rate of the states (1/s) driven at `amplitude_m` and
    /// `omega` (rad/s): the oscillation of the chambers against the track's and the plate's
    /// inertia (with the stop's stiffness) plus the resistances' rates.
    pub fn fastest_rate(&self, amplitude_m: f64, omega: f64) -> f64 {
        let chambers = 1.0 / self.upper_compliance + 1.0 / self.lower_compliance;
        let flow = self.piston_area * amplitude_m * omega;
        let mut spring = chambers / self.track_inertia;
        let mut damping = (self.track_resistance + 2.0 * self.track_resistance_quadratic * flow)
            / self.track_inertia;
        if let Some(d) = &self.decoupler {
            spring += (chambers + d.stop_stiffness) / d.inertia;
            damping += d.resistance / d.inertia;
        }
        spring.sqrt() + damping
    }
}

/// The slower decay rate (1/s) of I ẍ + R ẋ + K x = 0: R/(2I) when it oscillates, else the
/// slow real root 2K/(R + √(R² − 4IK)).
fn decay_rate(inertia: f64, resistance: f64, stiffness: f64) -> f64 {
    let disc = resistance * resistance - 4.0 * inertia * stiffness;
    if disc < 0.0 {
        resistance / (2.0 * inertia)
    } else {
        2.0 * stiffness / (resistance + disc.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kinds::AxisElement;
    use crate::physics::kinds::rig::tests::energy_closes;
    use crate::simd::Lanes;

    /// The truck-hydraulic preset's mount, with a quadratic track loss.
    pub(crate) fn mount() -> Hydraulic {
        let c1 = 2.5e-5 / 1.2e6;
        Hydraulic {
            rubber: KelvinLaw {
                c1: 1.2e6,
                c2: 2.5e5,
                c3: 6.0e4,
                k1: 620.0,
                k2: 1.0,
            },
            piston_area: 5e-3,
            upper_compliance: c1,
            lower_compliance: 2e-9,
            track_inertia: 7.96e6,
            track_resistance: 4.2e8,
            track_resistance_quadratic: 1e13,
            decoupler: Some(Decoupler {
                gap_volume: 5e-7,
                inertia: 1e4,
                resistance: 8.8e6,
                stop_stiffness: 100.0 / c1,
                stop_width: 5e-8,
            }),
        }
    }

    #[test]
    fn the_work_in_is_the_heat_plus_the_stored_energy_through_the_stops() {
        // 2 mm: the plate strikes its stops every half cycle.
        energy_closes(&AxisElement::Hydraulic(mount()), 2e-3, 7.3);
        let mut free = mount();
        free.decoupler = None;
        energy_closes(&AxisElement::Hydraulic(free), 1e-3, 7.3);
    }

    #[test]
    fn a_batch_of_mounts_is_each_mount_bit_for_bit() {
        let mut other = mount();
        other.track_inertia = 9e6;
        if let Some(d) = other.decoupler.as_mut() {
            d.gap_volume = 2e-7;
        }
        let jobs = [mount(), other];
        let batch = Hydraulic::<Lanes<2>>::side_by_side(&jobs);
        let s: States<f64> = [3e5, -1e5, 2e-4, -3e-4, 4.9e-7, 0.0, 0.0, 0.0];
        let lanes = s.map(|x| Lanes::new([x, x * 0.5]));
        let (d, v) = (1e-3, 0.05);
        let (dl, vl) = (Lanes::new([d, d]), Lanes::new([v, v]));
        let rates = batch.rates(dl, vl, &lanes);
        let force = batch.force(dl, vl, &lanes);
        let heat = batch.dissipation(dl, vl, &lanes).total();
        let stored = batch.stored_energy(dl, &lanes);
        for (i, job) in jobs.iter().enumerate() {
            let s = lanes.map(|x| x.0[i]);
            let one = job.rates(d, v, &s);
            for k in 0..MAX_STATES {
                assert_eq!(
                    rates[k].0[i].to_bits(),
                    one[k].to_bits(),
                    "lane {i} state {k}"
                );
            }
            assert_eq!(force.0[i].to_bits(), job.force(d, v, &s).to_bits());
            assert_eq!(
                heat.0[i].to_bits(),
                job.dissipation(d, v, &s).total().to_bits()
            );
            assert_eq!(stored.0[i].to_bits(), job.stored_energy(d, &s).to_bits());
        }
    }
}
