//! The static position (docs/physics.md §13): where the powertrain rests on its mounts under its
//! weight and, when asked, the mean drive torque — the q_s that solves
//! Σᵢ Jᵢᵀ Rᵢ f_el(Rᵢᵀ Jᵢ q_s) = W with the nonlinear elastic laws, by Newton's method.
//!
//! The dynamics then run about q_s, each law evaluated at the static plus the dynamic
//! deformation ([`super::mounts::Preload`]), and the modal analysis is linearised there.

use nalgebra::{Matrix6, Vector6};

use super::mounts::{Mount, Preload, generalised_force};

/// Standard gravity g (m/s²).
pub const GRAVITY_M_S2: f64 = 9.80665;

/// Newton steps before the solve gives up.
const MAX_ITERATIONS: usize = 60;

/// The residual, relative to the load, at which the solve stops early: a few roundings of the
/// mounts' forces.
const CONVERGED: f64 = 1e-14;

/// The residual, relative to the load, below which a solve that can go no further (rounding
/// stalls its line search) is still an equilibrium.
const ACCEPTED: f64 = 1e-9;

/// The static position of a powertrain on its mounts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticPosition {
    /// q_s = (x, y, z, φ, θ, ψ) of the centre of gravity (m, rad).
    pub q: [f64; 6],
    /// Each mount's static deformation and elastic force along its own axes u, v, w.
    pub mounts: [Preload; 4],
    /// The load W the mounts carry there (N, N m).
    pub load: [f64; 6],
    /// Newton steps taken.
    pub iterations: usize,
}

/// Why there is no static position.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NoEquilibrium {
    /// Newton's method found no point where the mounts' elastic forces balance the load.
    #[error(
        "no static equilibrium: after {iterations} Newton steps the mounts' elastic forces \
         still miss the load by {residual:.3e} of it"
    )]
    NotFound { residual: f64, iterations: usize },
    /// An equilibrium whose deformation passes the travel.
    #[error(
        "the static equilibrium deforms a mount by {deformation_m:.4e} m, beyond the travel \
         (solver.divergence_limit = {travel_m} m)"
    )]
    BeyondTravel { deformation_m: f64, travel_m: f64 },
}

/// The load W (N, N m) of a powertrain of mass `mass_kg` under gravity (−M g along z, when
/// `gravity`) and a held torque `torque_nm` about x, y, z.
pub fn load(mass_kg: f64, gravity: bool, torque_nm: [f64; 3]) -> [f64; 6] {
    let weight = if gravity {
        -mass_kg * GRAVITY_M_S2
    } else {
        0.0
    };
    [0.0, 0.0, weight, torque_nm[0], torque_nm[1], torque_nm[2]]
}

/// Σᵢ Jᵢᵀ Rᵢ f_el(Rᵢᵀ Jᵢ q) − W, and each mount's deformation and elastic force at q.
fn residual(mounts: &[Mount; 4], q: &[f64; 6], load: &[f64; 6]) -> (Vector6<f64>, [Preload; 4]) {
    let mut r = Vector6::from_column_slice(load) * -1.0;
    let preloads = mounts.each_ref().map(|m| {
        let d = m.local_deformation(q);
        let f = [0, 1, 2].map(|j| m.axes[j].elastic(d[j]));
        let g = generalised_force(m.position_m, m.to_vehicle(f));
        for k in 0..6 {
            r[k] += g[k];
        }
        Preload {
            deformation_m: d,
            force_n: f,
        }
    });
    (r, preloads)
}

/// The tangent stiffness Σᵢ Jᵢᵀ Rᵢ diag(c₁ + 2c₂d + 3c₃d²) Rᵢᵀ Jᵢ at the deformations `at`.
fn tangent(mounts: &[Mount; 4], at: &[Preload; 4]) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    for (m, p) in mounts.iter().zip(at) {
        for (j, row) in m.local_jacobian().iter().enumerate() {
            let r = Vector6::from_row_slice(row);
            k += m.axes[j].stiffness_at(p.deformation_m[j]) * r * r.transpose();
        }
    }
    k
}

/// The largest |deformation| of any mount axis (m).
fn largest(at: &[Preload; 4]) -> f64 {
    at.iter()
        .flat_map(|p| p.deformation_m)
        .fold(0.0f64, |m, d| m.max(d.abs()))
}

/// The static position of `mounts` (without preloads) under `load`, by Newton's method from
/// q = 0 with a halving line search on |residual|; refused when no equilibrium is found or it
/// deforms a mount by more than `travel_m`.
pub fn solve(
    mounts: &[Mount; 4],
    load: &[f64; 6],
    travel_m: f64,
) -> Result<StaticPosition, NoEquilibrium> {
    let scale = Vector6::from_column_slice(load).norm();
    let mut q = [0.0; 6];
    let (mut r, mut at) = residual(mounts, &q, load);
    let mut iterations = 0;
    while r.norm() > CONVERGED * scale && iterations < MAX_ITERATIONS {
        let Some(step) = tangent(mounts, &at).lu().solve(&r) else {
            break;
        };
        // Halve the step until the residual falls; a trial far past the travel is not one.
        let mut lambda = 1.0;
        let mut taken = None;
        for _ in 0..40 {
            let trial: [f64; 6] = std::array::from_fn(|k| q[k] - lambda * step[k]);
            let (r_trial, at_trial) = residual(mounts, &trial, load);
            let finite = r_trial.iter().all(|x| x.is_finite());
            if finite && largest(&at_trial) <= 10.0 * travel_m && r_trial.norm() < r.norm() {
                taken = Some((trial, r_trial, at_trial));
                break;
            }
            lambda *= 0.5;
        }
        let Some((trial, r_trial, at_trial)) = taken else {
            break;
        };
        (q, r, at) = (trial, r_trial, at_trial);
        iterations += 1;
    }
    let residual = if scale > 0.0 { r.norm() / scale } else { 0.0 };
    // A load too large for a number leaves a residual that is not one.
    if residual.is_nan() || residual > ACCEPTED {
        return Err(NoEquilibrium::NotFound {
            residual,
            iterations,
        });
    }
    let deformation_m = largest(&at);
    if deformation_m > travel_m {
        return Err(NoEquilibrium::BeyondTravel {
            deformation_m,
            travel_m,
        });
    }
    Ok(StaticPosition {
        q,
        mounts: at,
        load: *load,
        iterations,
    })
}

/// `mounts` with the static state of `position` as their preloads.
pub fn preloaded(mounts: &[Mount; 4], position: &StaticPosition) -> [Mount; 4] {
    let mut out = *mounts;
    for (m, p) in out.iter_mut().zip(&position.mounts) {
        m.preload = Some(*p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::mounts::{KelvinLaw, rotation};

    fn mounts(law: KelvinLaw, angles: [f64; 3]) -> [Mount; 4] {
        [
            [0.5, 0.4, 0.1],
            [0.5, -0.4, 0.1],
            [-0.5, 0.4, 0.1],
            [-0.5, -0.4, 0.1],
        ]
        .map(|p| Mount {
            position_m: p,
            axes: [law; 3],
            rotation: rotation(angles),
            stops: [None; 3],
            preload: None,
        })
    }

    const LAW: KelvinLaw = KelvinLaw {
        c1: 1.2e6,
        c2: 2.5e5,
        c3: 6.0e4,
        k1: 0.0,
        k2: 0.0,
    };

    /// The residual at the solution is the load's rounding, and the tangent there is the
    /// derivative of the residual (central differences).
    #[test]
    fn the_solution_balances_the_load_and_the_tangent_is_its_derivative() {
        let m = mounts(LAW, [10.0, -20.0, 35.0]);
        let w = load(1680.0, true, [-1639.24, 0.0, 0.0]);
        let s = solve(&m, &w, 0.5).unwrap();
        let (r, at) = residual(&m, &s.q, &w);
        assert!(r.norm() < 1e-12 * 16_475.0, "{r}");
        let k = tangent(&m, &at);
        for c in 0..6 {
            let h = 1e-7;
            let mut plus = s.q;
            let mut minus = s.q;
            plus[c] += h;
            minus[c] -= h;
            let dr = (residual(&m, &plus, &w).0 - residual(&m, &minus, &w).0) / (2.0 * h);
            for row in 0..6 {
                assert!((dr[row] - k[(row, c)]).abs() < 1e-5 * k.norm(), "{row} {c}");
            }
        }
    }

    #[test]
    fn no_load_rests_at_zero_and_an_unbearable_one_is_refused() {
        let m = mounts(LAW, [0.0; 3]);
        let s = solve(&m, &[0.0; 6], 0.5).unwrap();
        assert_eq!(s.q, [0.0; 6]);
        // A softening law whose largest force, c₁²/(4c₂) per mount, is below a quarter of
        // the weight.
        let soft = KelvinLaw {
            c2: 1e8,
            c3: 0.0,
            ..LAW
        };
        let e = solve(&mounts(soft, [0.0; 3]), &load(1680.0, true, [0.0; 3]), 0.5);
        assert!(matches!(e, Err(NoEquilibrium::NotFound { .. })), "{e:?}");
        // A soft linear law sags 16 mm: past a 10 mm travel.
        let weak = KelvinLaw {
            c1: 2.5e5,
            c2: 0.0,
            c3: 0.0,
            ..LAW
        };
        let e = solve(&mounts(weak, [0.0; 3]), &load(1680.0, true, [0.0; 3]), 0.01);
        assert!(
            matches!(e, Err(NoEquilibrium::BeyondTravel { deformation_m, .. })
                if (deformation_m - 16_475.172 / 1e6).abs() < 1e-6),
            "{e:?}"
        );
    }
}
