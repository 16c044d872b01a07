//! The model step of the search ([`super::solver::Cmaes`]): linear models of the objective and
//! of every constraint, fitted by least squares to the evaluated designs nearest the incumbent,
//! minimised by a linear program over the unit cube intersected with a trust region around the
//! incumbent. A linear program's optimum is a vertex, so where a face of the cube binds the
//! step lands on it exactly, where a sampled search only approaches it: an optimum pressed
//! against a factor's range is reached rather than circled.
//!
//! Everything here is sequential arithmetic in a fixed order, so a step is a pure function of
//! its inputs, bit for bit.

use super::problem::{Evaluation, LATTICE_BITS, snap};

/// Cost of one unit of a model constraint's excess in the linear program, against an objective
/// gradient of unit length: the step meets the constraint models where it can, and otherwise
/// violates them least, and only then lowers the objective.
const EXCESS_COST: f64 = 1e4;

/// The model step from `incumbent` (whose result is `at`): the vertex of
/// `[0, 1]^D ∩ {‖x − incumbent‖∞ ≤ radius}` that minimises the linear model of the objective
/// subject to the linear models of the constraints. An infeasible incumbent gets the step that
/// least violates the models.
///
/// The models are fitted to the `2D + 1` designs of `evaluated` nearest the incumbent (a linear
/// model needs `D`; the rest average out curvature); failed evaluations are left out. `None`
/// when fewer than `D` designs are usable besides the incumbent. The step is snapped to the
/// lattice; it may be the incumbent itself, which the caller does not propose again.
pub fn step(
    incumbent: &[f64],
    at: &Evaluation,
    evaluated: &[(Vec<f64>, Evaluation)],
    radius: f64,
) -> Option<Vec<f64>> {
    let n = incumbent.len();
    let near = nearest(incumbent, at, evaluated)?;
    let points: Vec<&[f64]> = near.iter().map(|(x, _)| x.as_slice()).collect();
    let model = |value: &dyn Fn(&Evaluation) -> f64| -> Vec<f64> {
        let values: Vec<f64> = near.iter().map(|(_, e)| value(e)).collect();
        gradient(&points, &values, incumbent, value(at))
    };

    // The step d = lo + y with 0 ≤ y ≤ hi − lo keeps to the cube and the trust region.
    let lo: Vec<f64> = incumbent.iter().map(|&u| (-radius).max(-u)).collect();
    let hi: Vec<f64> = incumbent.iter().map(|&u| radius.min(1.0 - u)).collect();
    let upper: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| h - l).collect();
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    // Snapping the step to the lattice moves each coordinate by up to half a lattice step, so
    // a unit-length row by up to this much: the constraint models are met with this margin, or
    // a step aimed at a constraint's boundary would land beyond it half the time.
    let margin = 0.5 * (n as f64).sqrt() / (1u64 << LATTICE_BITS) as f64;
    for j in 0..at.constraints.len() {
        // g_j + ∇g_j·d ≤ −margin·‖∇g_j‖, as a unit-length row over y.
        let a = model(&|e| e.constraints[j]);
        let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            let a: Vec<f64> = a.iter().map(|v| v / norm).collect();
            let shift: f64 = a.iter().zip(&lo).map(|(v, l)| v * l).sum();
            rhs.push(-at.constraints[j] / norm - margin - shift);
            rows.push(a);
        }
    }
    let mut cost = model(&|e| e.objective);
    let norm = cost.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm > 0.0 {
        cost.iter_mut().for_each(|v| *v /= norm);
    }
    let y = linear_program(&cost, &rows, &rhs, &upper);
    let x: Vec<f64> = (0..n).map(|i| incumbent[i] + lo[i] + y[i]).collect();
    Some(snap(&x))
}

/// The least move from `incumbent` (whose result is `at`) after which the linear models of
/// the constraints keep `g_j ≤ −backoff[j]`: projections onto each model's tightened boundary
/// in turn (Kaczmarz sweeps), clamped to the cube. A design that keeps the limits with a
/// margin at the least cost a first-order model can promise, when the incumbent lies on a
/// limit. `None` under the conditions of [`step`], or when no constraint needs a move.
pub fn margin_step(
    incumbent: &[f64],
    at: &Evaluation,
    evaluated: &[(Vec<f64>, Evaluation)],
    backoff: &[f64],
) -> Option<Vec<f64>> {
    let near = nearest(incumbent, at, evaluated)?;
    let points: Vec<&[f64]> = near.iter().map(|(x, _)| x.as_slice()).collect();
    let models: Vec<(Vec<f64>, f64)> = (0..at.constraints.len())
        .map(|j| {
            let values: Vec<f64> = near.iter().map(|(_, e)| e.constraints[j]).collect();
            let g = gradient(&points, &values, incumbent, at.constraints[j]);
            (
                g,
                at.constraints[j] + backoff.get(j).copied().unwrap_or(0.0),
            )
        })
        .collect();
    let value = |x: &[f64], (g, g0): &(Vec<f64>, f64)| -> f64 {
        g0 + g
            .iter()
            .zip(x.iter().zip(incumbent))
            .map(|(a, (u, v))| a * (u - v))
            .sum::<f64>()
    };
    if models.iter().all(|m| value(incumbent, m) <= 0.0) {
        return None;
    }
    let mut x = incumbent.to_vec();
    for _sweep in 0..50 {
        for m in &models {
            let excess = value(&x, m);
            let norm2: f64 = m.0.iter().map(|a| a * a).sum();
            if excess > 0.0 && norm2 > 0.0 {
                for (xi, a) in x.iter_mut().zip(&m.0) {
                    *xi = (*xi - excess * a / norm2).clamp(0.0, 1.0);
                }
            }
        }
    }
    Some(snap(&x))
}

/// The `2D + 1` designs of `evaluated` nearest `incumbent` that did not fail, the incumbent
/// left out; `None` when fewer than `D` are usable or the incumbent's own result `at` failed.
fn nearest<'a>(
    incumbent: &[f64],
    at: &Evaluation,
    evaluated: &'a [(Vec<f64>, Evaluation)],
) -> Option<Vec<&'a (Vec<f64>, Evaluation)>> {
    let n = incumbent.len();
    let squared = |x: &[f64]| -> f64 {
        x.iter()
            .zip(incumbent)
            .map(|(a, b)| (a - b) * (a - b))
            .sum()
    };
    let mut near: Vec<&(Vec<f64>, Evaluation)> = evaluated
        .iter()
        .filter(|(x, e)| !e.is_failed() && x.as_slice() != incumbent)
        .collect();
    if near.len() < n || at.is_failed() {
        return None;
    }
    // A stable sort: equidistant designs keep the order they were told in.
    near.sort_by(|a, b| squared(&a.0).total_cmp(&squared(&b.0)));
    near.truncate(2 * n + 1);
    Some(near)
}

/// The gradient of the linear model `v(x) ≈ v₀ + g·(x − x₀)` through `(x₀, v₀)` that fits
/// `values` at `points` best in least squares. A vanishing ridge keeps the normal equations
/// solvable when the points do not span every direction (that direction's slope is then 0).
fn gradient(points: &[&[f64]], values: &[f64], x0: &[f64], v0: f64) -> Vec<f64> {
    let n = x0.len();
    let mut normal = vec![0.0; n * n];
    let mut right = vec![0.0; n];
    for (x, v) in points.iter().zip(values) {
        let d: Vec<f64> = x.iter().zip(x0).map(|(a, b)| a - b).collect();
        for i in 0..n {
            right[i] += d[i] * (v - v0);
            for j in 0..n {
                normal[i * n + j] += d[i] * d[j];
            }
        }
    }
    let trace: f64 = (0..n).map(|i| normal[i * n + i]).sum();
    for i in 0..n {
        normal[i * n + i] += 1e-10 * trace / n as f64 + f64::MIN_POSITIVE;
    }
    solve(normal, right)
}

/// Solves the `n × n` system `a x = b` (row-major) by Gaussian elimination with partial
/// pivoting; a zero pivot leaves that unknown 0.
pub(super) fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .expect("k < n");
        for j in 0..n {
            a.swap(k * n + j, p * n + j);
        }
        b.swap(k, p);
        if a[k * n + k] == 0.0 {
            continue;
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        if a[k * n + k] != 0.0 {
            let s: f64 = (k + 1..n).map(|j| a[k * n + j] * x[j]).sum();
            x[k] = (b[k] - s) / a[k * n + k];
        }
    }
    x
}

/// `min cᵀy` subject to `rows·y ≤ rhs` and `0 ≤ y ≤ upper`, with every row elastic: a row may
/// be exceeded by `v ≥ 0` at a cost of [`EXCESS_COST`] per unit, so the program is always
/// feasible and an infeasible one returns the least excess. Dense tableau simplex with
/// Bland's rule (no cycling); the sizes here are a few dozen.
fn linear_program(c: &[f64], rows: &[Vec<f64>], rhs: &[f64], upper: &[f64]) -> Vec<f64> {
    let (n, m) = (c.len(), rows.len());
    // Columns: y (n), excess v (m), slack s (m), bound slack t (n); the right-hand side last.
    let cols = n + 2 * m + n;
    let cost = |k: usize| {
        if k < n {
            c[k]
        } else if k < n + m {
            EXCESS_COST
        } else {
            0.0
        }
    };
    let mut t = vec![vec![0.0; cols + 1]; m + n];
    let mut basis = vec![0; m + n];
    for j in 0..m {
        // rows_j·y − v_j + s_j = rhs_j, started at y = 0 with s_j = rhs_j or v_j = −rhs_j.
        let row = &mut t[j];
        row[..n].copy_from_slice(&rows[j]);
        row[n + j] = -1.0;
        row[n + m + j] = 1.0;
        row[cols] = rhs[j];
        if rhs[j] < 0.0 {
            row.iter_mut().for_each(|v| *v = -*v);
            basis[j] = n + j;
        } else {
            basis[j] = n + m + j;
        }
    }
    for i in 0..n {
        // y_i + t_i = upper_i.
        let row = &mut t[m + i];
        row[i] = 1.0;
        row[n + 2 * m + i] = 1.0;
        row[cols] = upper[i];
        basis[m + i] = n + 2 * m + i;
    }
    // Reduced costs c_k − c_Bᵀ B⁻¹ A_k, kept up to date by the pivots.
    let mut reduced: Vec<f64> = (0..cols)
        .map(|k| {
            cost(k)
                - t.iter()
                    .zip(&basis)
                    .map(|(r, &b)| cost(b) * r[k])
                    .sum::<f64>()
        })
        .collect();
    const EPS: f64 = 1e-12;
    for _ in 0..50 * (cols + m + n) {
        let Some(enter) = (0..cols).find(|&k| reduced[k] < -EPS) else {
            break;
        };
        let mut leave: Option<(usize, f64)> = None;
        for (r, row) in t.iter().enumerate() {
            if row[enter] > EPS {
                let ratio = row[cols] / row[enter];
                let better = leave
                    .is_none_or(|(l, best)| ratio < best || (ratio == best && basis[r] < basis[l]));
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        // Unbounded cannot happen (every variable is bounded); stop rather than loop.
        let Some((r, _)) = leave else { break };
        let p = t[r][enter];
        t[r].iter_mut().for_each(|v| *v /= p);
        let pivot = t[r].clone();
        for (q, row) in t.iter_mut().enumerate() {
            let f = row[enter];
            if q != r && f != 0.0 {
                row.iter_mut().zip(&pivot).for_each(|(v, p)| *v -= f * p);
            }
        }
        let f = reduced[enter];
        reduced
            .iter_mut()
            .zip(&pivot)
            .for_each(|(v, p)| *v -= f * p);
        basis[r] = enter;
    }
    let mut y = vec![0.0; n];
    for (row, &b) in t.iter().zip(&basis) {
        if b < n {
            // Rounding may leave a bound a hair outside its range.
            y[b] = row[cols].clamp(0.0, upper[b]);
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feasible(objective: f64, constraints: &[f64]) -> Evaluation {
        Evaluation {
            objective,
            constraints: constraints.to_vec(),
        }
    }

    #[test]
    fn the_linear_program_finds_vertices_and_the_least_excess() {
        // Box only: the far corner.
        assert_eq!(
            linear_program(&[-1.0, -1.0], &[], &[], &[1.0, 2.0]),
            [1.0, 2.0]
        );
        // y₀ + y₁ ≤ 1 cuts it: y₀ (the steeper) takes the whole allowance.
        let y = linear_program(&[-2.0, -1.0], &[vec![1.0, 1.0]], &[1.0], &[1.0, 1.0]);
        assert_eq!(y, [1.0, 0.0]);
        let y = linear_program(&[-1.0, -2.0], &[vec![1.0, 1.0]], &[0.5], &[1.0, 1.0]);
        assert_eq!(y, [0.0, 0.5]);
        // y₀ ≥ 3 cannot be met within y₀ ≤ 1: the least excess, against the objective.
        let y = linear_program(&[1.0], &[vec![-1.0]], &[-3.0], &[1.0]);
        assert_eq!(y, [1.0]);
    }

    #[test]
    fn a_linear_function_is_fitted_exactly() {
        let f = |x: &[f64]| 3.0 - 2.0 * x[0] + 0.5 * x[1];
        let x0 = [0.4, 0.6];
        let pts: Vec<Vec<f64>> = vec![vec![0.5, 0.6], vec![0.4, 0.3], vec![0.9, 0.1]];
        let refs: Vec<&[f64]> = pts.iter().map(|p| p.as_slice()).collect();
        let values: Vec<f64> = pts.iter().map(|p| f(p)).collect();
        let g = gradient(&refs, &values, &x0, f(&x0));
        assert!(
            (g[0] + 2.0).abs() < 1e-8 && (g[1] - 0.5).abs() < 1e-8,
            "{g:?}"
        );
    }

    #[test]
    fn a_margin_step_is_the_least_move_that_keeps_the_tightened_constraints() {
        // g = 0.5 − x₀ − x₁ ≤ 0, incumbent on the boundary at (0.25, 0.25): a margin of 0.1
        // is x₀ + x₁ = 0.6, nearest at (0.3, 0.3) (the normal's direction).
        let eval = |x: &[f64]| feasible(x[0] * x[0], &[0.5 - x[0] - x[1]]);
        let x0 = vec![0.25, 0.25];
        let evaluated: Vec<(Vec<f64>, Evaluation)> = [[0.7, 0.5], [0.6, 0.1], [0.1, 0.6]]
            .iter()
            .map(|x| (x.to_vec(), eval(x)))
            .collect();
        let x = margin_step(&x0, &eval(&x0), &evaluated, &[0.1]).unwrap();
        assert!(
            (x[0] - 0.3).abs() < 1e-6 && (x[1] - 0.3).abs() < 1e-6,
            "{x:?}"
        );
        // Near a face the move slides along it: from (0.95, 0.0) toward +x₀ and +x₁ it is
        // clamped at x₀ = 1 and takes the rest in x₁.
        let eval = |x: &[f64]| feasible(0.0, &[1.05 - x[0] - x[1]]);
        let x0 = vec![0.95, 0.1];
        let evaluated: Vec<(Vec<f64>, Evaluation)> = [[0.5, 0.5], [0.9, 0.4], [0.2, 0.9]]
            .iter()
            .map(|x| (x.to_vec(), eval(x)))
            .collect();
        let x = margin_step(&x0, &eval(&x0), &evaluated, &[0.2]).unwrap();
        assert_eq!(x[0], 1.0);
        assert!((x[0] + x[1] - 1.25).abs() < 1e-5, "{x:?}");
        // Already inside by the margin: no move.
        assert_eq!(
            margin_step(&[0.7, 0.7], &eval(&[0.7, 0.7]), &evaluated, &[0.2]),
            None
        );
    }

    #[test]
    fn the_step_lands_on_the_face_where_the_constraint_is_loosest() {
        // Minimise x₁ subject to 0.5 − x₁ − 0.3·x₀ ≤ 0: the optimum (1, 0.2) is on the face
        // x₀ = 1, and the exact models take the step there from anywhere within reach.
        let eval = |x: &[f64]| feasible(x[1], &[0.5 - x[1] - 0.3 * x[0]]);
        let x0 = vec![0.6, 0.32];
        let evaluated: Vec<(Vec<f64>, Evaluation)> = [[0.7, 0.5], [0.6, 0.6], [0.5, 0.4]]
            .iter()
            .map(|x| (x.to_vec(), eval(x)))
            .collect();
        // Met within the lattice: a little inside the constraint, never beyond it.
        let x = step(&x0, &eval(&x0), &evaluated, 0.5).unwrap();
        assert_eq!(x[0], 1.0);
        assert!(x[1] > 0.2 && x[1] - 0.2 < 2e-6, "{x:?}");
        // A small trust region: its side toward the face, on the constraint.
        let x = step(&x0, &eval(&x0), &evaluated, 0.1).unwrap();
        assert!(
            (x[0] - 0.7).abs() < 1e-6 && x[1] > 0.29 && x[1] - 0.29 < 2e-6,
            "{x:?}"
        );
        // An infeasible incumbent: the step first meets the constraint.
        let below = vec![0.6, 0.1];
        let x = step(&below, &eval(&below), &evaluated, 0.5).unwrap();
        assert!(eval(&x).constraints[0] <= 0.0, "{x:?}");
        // Too few designs for a model.
        assert_eq!(step(&x0, &eval(&x0), &evaluated[..1], 0.5), None);
    }
}
