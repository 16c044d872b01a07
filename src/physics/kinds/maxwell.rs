//! The generalised Maxwell (Prony) rubber of docs/physics.md §11: the Kelvin law plus branches,
//! each a spring kⱼ in series with a dashpot of relaxation time τⱼ, whose force Fⱼ is an
//! internal state: Ḟⱼ = kⱼ v − Fⱼ/τⱼ, f = f_Kelvin + Σ Fⱼ.
//! K*(ω) = c₁ + iωk₁ + Σ kⱼ iωτⱼ/(1 + iωτⱼ); dissipation Fⱼ²/(kⱼτⱼ), stored Fⱼ²/(2kⱼ).
//!
//! A flat loss factor η over a band [f_lo, f_hi] is fitted ([`fit_loss_factor`]): n branches
//! whose corner frequencies 1/(2πτⱼ) are evenly spaced on a log axis from f_lo to f_hi, at most
//! a decade apart (n = max(2, ⌈log₁₀(f_hi/f_lo)⌉ + 1)), their stiffnesses the least-squares
//! solution of Im K* = η Re K* at 64 frequencies evenly spaced on a log axis over the band.

use realfft::num_complex::Complex64;

use super::kelvin::elastic_energy;
use super::{Dissipation, Element, MAX_STATES, States};
use crate::physics::mounts::KelvinLaw;
use crate::simd::{Real, gather};

/// One Prony branch: a spring in series with a dashpot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branch {
    /// Spring stiffness kⱼ (N/m).
    pub stiffness_n_m: f64,
    /// Relaxation time τⱼ (s): the branch's dashpot is kⱼτⱼ (N s/m).
    pub tau_s: f64,
}

/// Kelvin rubber with Prony branches, along one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maxwell<V = f64> {
    /// The law of today, in d and v.
    pub rubber: KelvinLaw<V>,
    /// How many branches are in use (the first of the arrays below).
    pub branches: usize,
    /// kⱼ (N/m).
    pub stiffness: [V; MAX_STATES],
    /// 1/τⱼ (1/s).
    pub rate: [V; MAX_STATES],
    /// 1/kⱼ (m/N), 0 for a lane's unused branch so that it adds nothing.
    pub compliance: [V; MAX_STATES],
}

impl Maxwell {
    /// Rubber `rubber` with `branches` (at most [`MAX_STATES`], each kⱼ > 0 and τⱼ > 0: the
    /// model's checks see to it).
    pub fn new(rubber: KelvinLaw, branches: &[Branch]) -> Self {
        assert!(
            branches.len() <= MAX_STATES,
            "at most {MAX_STATES} branches"
        );
        let mut m = Maxwell {
            rubber,
            branches: branches.len(),
            stiffness: [0.0; MAX_STATES],
            rate: [0.0; MAX_STATES],
            compliance: [0.0; MAX_STATES],
        };
        for (j, b) in branches.iter().enumerate() {
            assert!(b.stiffness_n_m > 0.0 && b.tau_s > 0.0, "{b:?}");
            m.stiffness[j] = b.stiffness_n_m;
            m.rate[j] = 1.0 / b.tau_s;
            m.compliance[j] = 1.0 / b.stiffness_n_m;
        }
        m
    }

    /// The branches, as given.
    pub fn branch_list(&self) -> Vec<Branch> {
        (0..self.branches)
            .map(|j| Branch {
                stiffness_n_m: self.stiffness[j],
                tau_s: 1.0 / self.rate[j],
            })
            .collect()
    }

    /// K*(ω) = c₁ + iωk₁ + Σ kⱼ iωτⱼ/(1 + iωτⱼ) (N/m) at `omega` (rad/s).
    pub fn complex_stiffness(&self, omega: f64) -> Complex64 {
        let mut k = Complex64::new(self.rubber.c1, omega * self.rubber.k1);
        for b in self.branch_list() {
            let iwt = Complex64::new(0.0, omega * b.tau_s);
            k += b.stiffness_n_m * iwt / (1.0 + iwt);
        }
        k
    }

    /// The longest relaxation time τⱼ (s).
    pub fn slowest_time_s(&self) -> f64 {
        self.branch_list()
            .iter()
            .map(|b| b.tau_s)
            .fold(0.0, f64::max)
    }

    /// The largest 1/τⱼ (1/s).
    pub fn fastest_rate(&self) -> f64 {
        self.rate[..self.branches]
            .iter()
            .copied()
            .fold(0.0, f64::max)
    }
}

impl<V: Real> Maxwell<V> {
    /// The same axis of several jobs, lane i from `jobs[i]` (padded with the last); a lane with
    /// fewer branches than another has zero ones (stiffness, rate and compliance 0: its force
    /// stays 0).
    pub fn side_by_side(jobs: &[Maxwell]) -> Self {
        let rubber: Vec<KelvinLaw> = jobs.iter().map(|m| m.rubber).collect();
        Maxwell {
            rubber: super::kelvin::kelvin_side_by_side(&rubber),
            branches: jobs.iter().map(|m| m.branches).max().unwrap_or(0),
            stiffness: gather(jobs, |m: &Maxwell| m.stiffness),
            rate: gather(jobs, |m: &Maxwell| m.rate),
            compliance: gather(jobs, |m: &Maxwell| m.compliance),
        }
    }
}

impl<V: Real> Element<V> for Maxwell<V> {
    fn states(&self) -> usize {
        self.branches
    }

    #[inline(always)]
    fn rates(&self, _d: V, v: V, s: &States<V>) -> States<V> {
        let mut out = [V::default(); MAX_STATES];
        for j in 0..self.branches {
            out[j] = self.stiffness[j] * v - s[j] * self.rate[j];
        }
        out
    }

    #[inline(always)]
    fn force(&self, d: V, v: V, s: &States<V>) -> V {
        let mut f = self.rubber.elastic(d) + self.rubber.damping(v);
        for j in 0..self.branches {
            f += s[j];
        }
        f
    }

    #[inline(always)]
    fn dissipation(&self, _d: V, v: V, s: &States<V>) -> Dissipation<V> {
        let mut p = self.rubber.damping(v) * v;
        for j in 0..self.branches {
            p += s[j] * s[j] * self.compliance[j] * self.rate[j];
        }
        Dissipation {
            rubber_w: p,
            fluid_w: V::default(),
        }
    }

    #[inline(always)]
    fn stored_energy(&self, d: V, s: &States<V>) -> V {
        let mut e = elastic_energy(&self.rubber, d);
        for j in 0..self.branches {
            e += s[j] * s[j] * self.compliance[j] * 0.5;
        }
        e
    }
}

/// Why a loss factor could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The band needs more branches than an axis carries.
    #[error(
        "the band spans {decades:.1} decades; one branch a decade allows at most {} decades",
        MAX_STATES - 1
    )]
    TooWide { decades: f64 },
    /// The Kelvin damping gives more loss than η somewhere in the band, or a loss growing too
    /// steeply for the branches to hold η within ±10 %.
    #[error(
        "k1 = {k1} N s/m gives a loss factor above {loss_factor} in the band, or too steep for \
         branches to hold it within 10 %; set k1 to 0 (the branches give the loss)"
    )]
    TooMuchDamping { k1: f64, loss_factor: f64 },
}

/// Frequencies at which the fit is made, on a log axis over the band.
const FIT_POINTS: usize = 64;

/// Branches giving `rubber` (c₁, k₁) a loss factor `loss_factor` over `band_hz` (module doc).
pub fn fit_loss_factor(
    rubber: &KelvinLaw,
    loss_factor: f64,
    band_hz: [f64; 2],
) -> Result<Vec<Branch>, FitError> {
    let [lo, hi] = band_hz;
    let decades = (hi / lo).log10();
    if decades > (MAX_STATES - 1) as f64 {
        return Err(FitError::TooWide { decades });
    }
    let n = ((decades.ceil() as usize) + 1).max(2);
    let taus: Vec<f64> = (0..n)
        .map(|j| {
            let f = lo * (hi / lo).powf(j as f64 / (n - 1) as f64);
            1.0 / (2.0 * std::f64::consts::PI * f)
        })
        .collect();
    // Im K* − η Re K* = 0 is linear in the kⱼ: rows a·k = η c₁ − ω k₁.
    let mut a = nalgebra::DMatrix::<f64>::zeros(FIT_POINTS, n);
    let mut b = nalgebra::DVector::<f64>::zeros(FIT_POINTS);
    for i in 0..FIT_POINTS {
        let f = lo * (hi / lo).powf(i as f64 / (FIT_POINTS - 1) as f64);
        let w = 2.0 * std::f64::consts::PI * f;
        for (j, tau) in taus.iter().enumerate() {
            let wt = w * tau;
            a[(i, j)] = (wt - loss_factor * wt * wt) / (1.0 + wt * wt);
        }
        b[i] = loss_factor * rubber.c1 - w * rubber.k1;
    }
    let normal = a.transpose() * &a;
    let k = normal
        .lu()
        .solve(&(a.transpose() * b))
        .expect("distinct relaxation times make the normal matrix regular");
    let branches: Vec<Branch> = k
        .iter()
        .zip(taus)
        .map(|(&stiffness_n_m, tau_s)| Branch {
            stiffness_n_m,
            tau_s,
        })
        .collect();
    let refused = FitError::TooMuchDamping {
        k1: rubber.k1,
        loss_factor,
    };
    if branches
        .iter()
        .any(|b| b.stiffness_n_m.is_nan() || b.stiffness_n_m <= 0.0)
    {
        return Err(refused);
    }
    // The fit is a least-squares one: it is kept only where it holds η to its stated ±10 %.
    let fit = Maxwell::new(*rubber, &branches);
    let flat = (0..=200).all(|i| {
        let f = lo * (hi / lo).powf(i as f64 / 200.0);
        let k = fit.complex_stiffness(2.0 * std::f64::consts::PI * f);
        (k.im / k.re / loss_factor - 1.0).abs() < 0.1
    });
    if flat { Ok(branches) } else { Err(refused) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rubber(c1: f64, k1: f64) -> KelvinLaw {
        KelvinLaw {
            c1,
            c2: 0.0,
            c3: 0.0,
            k1,
            k2: 0.0,
        }
    }

    /// η = Im K*/Re K* of the branches, written out from the branch equations on their own.
    fn loss_factor(m: &Maxwell, f: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut re, mut im) = (m.rubber.c1, w * m.rubber.k1);
        for b in m.branch_list() {
            let wt = w * b.tau_s;
            re += b.stiffness_n_m * wt * wt / (1.0 + wt * wt);
            im += b.stiffness_n_m * wt / (1.0 + wt * wt);
        }
        im / re
    }

    #[test]
    fn a_fitted_loss_factor_stays_within_ten_percent_over_its_band() {
        for (eta, band) in [
            (0.1, [2.0, 100.0]),
            (0.05, [1.0, 1000.0]),
            (0.15, [5.0, 20.0]),
            (0.3, [2.0, 100.0]),
        ] {
            let r = rubber(1.2e6, 0.0);
            let branches = fit_loss_factor(&r, eta, band).unwrap();
            let decades = (band[1] / band[0]).log10();
            assert_eq!(branches.len(), (decades.ceil() as usize + 1).max(2));
            let m = Maxwell::new(r, &branches);
            for i in 0..=200 {
                let f = band[0] * (band[1] / band[0]).powf(i as f64 / 200.0);
                let got = loss_factor(&m, f);
                assert!(
                    (got / eta - 1.0).abs() < 0.1,
                    "η {eta} {band:?} at {f} Hz: {got}"
                );
            }
        }
    }

    #[test]
    fn a_fit_refuses_a_band_too_wide_and_damping_too_large() {
        let r = rubber(1.2e6, 0.0);
        assert!(matches!(
            fit_loss_factor(&r, 0.1, [0.01, 1e6]),
            Err(FitError::TooWide { .. })
        ));
        // k1 = 62 000 N s/m alone is η = 3 at 10 Hz.
        assert!(matches!(
            fit_loss_factor(&rubber(1.2e6, 62_000.0), 0.1, [2.0, 100.0]),
            Err(FitError::TooMuchDamping { .. })
        ));
    }

    #[test]
    fn a_batch_of_axes_is_each_axis_bit_for_bit_fewer_branches_padded_with_none() {
        use crate::simd::Lanes;
        let three = Maxwell::new(
            rubber(1.2e6, 0.0),
            &fit_loss_factor(&rubber(1.2e6, 0.0), 0.1, [2.0, 100.0]).unwrap(),
        );
        let one = Maxwell::new(
            rubber(4.0e5, 50.0),
            &[Branch {
                stiffness_n_m: 1e5,
                tau_s: 0.02,
            }],
        );
        let jobs = [three, one];
        let batch = Maxwell::<Lanes<2>>::side_by_side(&jobs);
        assert_eq!(batch.branches, 3);
        let s: States<f64> = [120.0, -40.0, 7.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        // The one-branch lane carries its unused states at 0, as the step would.
        let lanes: [Lanes<2>; MAX_STATES] =
            std::array::from_fn(|k| Lanes::new([s[k], if k == 0 { s[k] } else { 0.0 }]));
        let (d, v) = (Lanes::new([1e-3, 1e-3]), Lanes::new([0.04, 0.04]));
        let rates = batch.rates(d, v, &lanes);
        for (i, job) in jobs.iter().enumerate() {
            let s = lanes.map(|x| x.0[i]);
            let alone = job.rates(1e-3, 0.04, &s);
            for k in 0..MAX_STATES {
                assert_eq!(
                    rates[k].0[i].to_bits(),
                    alone[k].to_bits(),
                    "lane {i} state {k}"
                );
            }
            let f = batch.force(d, v, &lanes).0[i];
            assert_eq!(f.to_bits(), job.force(1e-3, 0.04, &s).to_bits());
            let p = batch.dissipation(d, v, &lanes).total().0[i];
            assert_eq!(
                p.to_bits(),
                job.dissipation(1e-3, 0.04, &s).total().to_bits()
            );
            let e = batch.stored_energy(d, &lanes).0[i];
            assert_eq!(e.to_bits(), job.stored_energy(1e-3, &s).to_bits());
        }
    }

    #[test]
    fn the_work_in_is_the_heat_plus_the_stored_energy() {
        let m = Maxwell::new(
            rubber(1.0e6, 300.0),
            &[
                Branch {
                    stiffness_n_m: 2e5,
                    tau_s: 0.01,
                },
                Branch {
                    stiffness_n_m: 1e5,
                    tau_s: 0.1,
                },
            ],
        );
        crate::physics::kinds::rig::tests::energy_closes(
            &crate::physics::kinds::AxisElement::Maxwell(m),
            1e-3,
            7.0,
        );
    }
}
