//! What is optimised: the [`Problem`] seam (a design in the unit cube → a cheap screen, then an
//! expensive [`Evaluation`] in batches), the ranking of results by Deb's feasibility rules
//! ([`Rank`]) and the unit-cube lattice that gives every design one exact key ([`snap`]).
//!
//! Convention: the objective is **minimised** (a maximised metric is negated by the caller) and
//! a constraint value `g ≤ 0` is satisfied.

use std::cmp::Ordering;

/// A design space mapped to the unit cube `[0, 1]^D`, evaluated in batches.
///
/// Two implementations: the analytic test problems of the solver's tests and the physics
/// (factors → model keys, replicate means over common seeds) in the CLI.
pub trait Problem {
    /// Number of factors `D`.
    fn dims(&self) -> usize;

    /// The cheap deterministic constraint, checked before any expensive job (in mountsweep the
    /// bounce-frequency band from the modal analysis). A rejected design costs no budget.
    fn screen(&self, x: &[f64]) -> Screen;

    /// Evaluates designs that passed [`Problem::screen`], one [`Evaluation`] per design in the
    /// order given. The batch is the unit of parallelism: an implementation may run it in any
    /// order or in parallel, but must return results in input order. `iteration` is the
    /// search's iteration (0: the initial designs), for the record.
    fn evaluate_batch(&mut self, iteration: usize, xs: &[Vec<f64>]) -> Vec<Evaluation>;
}

/// The verdict of the cheap screen.
#[derive(Clone, Debug, PartialEq)]
pub enum Screen {
    /// The design may be evaluated.
    Feasible,
    /// The design violates the cheap constraint; `reason` is shown to the user.
    Rejected { reason: String },
}

/// The expensive result of one design.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Value to minimise (in mountsweep the replicate mean of a results column). NaN or ±∞ marks
    /// a failed evaluation (a diverged or failed job).
    pub objective: f64,
    /// Constraint values `g_i`; `g_i ≤ 0` is satisfied (e.g. `mean deformation − limit`). A NaN
    /// marks a failed evaluation.
    pub constraints: Vec<f64>,
}

impl Evaluation {
    /// An evaluation that failed: it ranks below every other one.
    pub fn failed(constraints: usize) -> Self {
        Self {
            objective: f64::NAN,
            constraints: vec![f64::NAN; constraints],
        }
    }

    /// Whether the evaluation failed (objective not finite or a constraint NaN).
    pub fn is_failed(&self) -> bool {
        !self.objective.is_finite() || self.constraints.iter().any(|g| g.is_nan())
    }

    /// Total violation `Σ max(0, g_i)` (0 for a feasible design).
    pub fn violation(&self) -> f64 {
        // A sequential sum in constraint order, so the value is reproducible bit for bit.
        self.constraints.iter().map(|&g| g.max(0.0)).sum()
    }

    /// Whether the design meets every constraint and did not fail.
    pub fn is_feasible(&self) -> bool {
        !self.is_failed() && self.constraints.iter().all(|&g| g <= 0.0)
    }

    /// Where the design stands under Deb's rules.
    pub fn rank(&self) -> Rank {
        if self.is_failed() {
            Rank::Unusable
        } else if self.is_feasible() {
            Rank::Feasible {
                objective: self.objective,
            }
        } else {
            Rank::Infeasible {
                violation: self.violation(),
            }
        }
    }
}

/// What became of one candidate: evaluated, or rejected by the screen before any job ran.
#[derive(Clone, Debug, PartialEq)]
pub enum Trial {
    /// Passed the screen and was evaluated (or its stored result was replayed).
    Evaluated(Evaluation),
    /// Rejected by [`Problem::screen`]; costs no budget.
    Rejected { reason: String },
}

impl Trial {
    /// Where the candidate stands under Deb's rules; a rejected one is [`Rank::Unusable`].
    pub fn rank(&self) -> Rank {
        match self {
            Trial::Evaluated(e) => e.rank(),
            Trial::Rejected { .. } => Rank::Unusable,
        }
    }
}

/// Deb's feasibility rules as an order: every feasible design beats every infeasible one;
/// feasible ones compare by objective, infeasible ones by total violation; failed evaluations
/// and screen rejections are worst. So a search started from infeasible designs first seeks
/// feasibility.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rank {
    /// All constraints met; smaller objective is better.
    Feasible { objective: f64 },
    /// Some constraint violated; smaller total violation is better.
    Infeasible { violation: f64 },
    /// Failed evaluation or rejected by the screen.
    Unusable,
}

impl Rank {
    /// The total order of Deb's rules (`Less` = better). Objectives and violations are never
    /// NaN here ([`Evaluation::rank`] sends those to `Unusable`); an infinite violation is
    /// allowed and ranks last among the infeasible.
    pub fn cmp_deb(&self, other: &Rank) -> Ordering {
        use Rank::*;
        match (self, other) {
            (Feasible { objective: a }, Feasible { objective: b }) => a.total_cmp(b),
            (Infeasible { violation: a }, Infeasible { violation: b }) => a.total_cmp(b),
            (Unusable, Unusable) => Ordering::Equal,
            (Feasible { .. }, _) | (Infeasible { .. }, Unusable) => Ordering::Less,
            _ => Ordering::Greater,
        }
    }

    /// Strictly better under Deb's rules (ties keep the incumbent).
    pub fn better_than(&self, other: &Rank) -> bool {
        self.cmp_deb(other) == Ordering::Less
    }
}

/// Bits of the unit-cube lattice: every proposed design has coordinates `k · 2^-20`,
/// `k ∈ 0..=2^20`. Far finer than any stopping tolerance (`1e-4`), and it makes "the same
/// design" exact: identical lattice points are identical f64s, hence identical job keys, and a
/// resumed run recognises them without a floating-point tolerance.
pub const LATTICE_BITS: u32 = 20;

const LATTICE_SCALE: f64 = (1u64 << LATTICE_BITS) as f64;

/// Clamps `x` into `[0, 1]^D` and rounds every coordinate to the nearest lattice point
/// ([`LATTICE_BITS`]). Panics on a NaN coordinate (a solver bug).
pub fn snap(x: &[f64]) -> Vec<f64> {
    x.iter()
        .map(|&u| {
            assert!(!u.is_nan(), "a solver proposed a NaN coordinate");
            // Both operations are exact or correctly rounded, so the lattice is portable.
            (u.clamp(0.0, 1.0) * LATTICE_SCALE).round() / LATTICE_SCALE
        })
        .collect()
}

/// The exact identity of a design: its lattice indices. Equal keys ⇔ equal snapped points.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PointKey(Vec<u32>);

impl PointKey {
    /// The key of the lattice point nearest to `x` (clamped into the cube).
    pub fn of(x: &[f64]) -> Self {
        PointKey(
            snap(x)
                .iter()
                .map(|&u| (u * LATTICE_SCALE) as u32)
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(objective: f64, constraints: &[f64]) -> Evaluation {
        Evaluation {
            objective,
            constraints: constraints.to_vec(),
        }
    }

    #[test]
    fn deb_rules_order_feasible_then_violation_then_failures() {
        let feasible_low = eval(1.0, &[-1.0, 0.0]);
        let feasible_high = eval(5.0, &[-1.0]);
        let slightly_infeasible = eval(-100.0, &[0.1, -3.0]);
        let very_infeasible = eval(-200.0, &[0.5, 0.5]);
        let failed = eval(f64::NAN, &[-1.0]);
        let failed_constraint = eval(0.0, &[f64::NAN]);
        let order = [
            feasible_low.rank(),
            feasible_high.rank(),
            slightly_infeasible.rank(),
            very_infeasible.rank(),
            failed.rank(),
        ];
        for w in order.windows(2) {
            assert!(w[0].better_than(&w[1]), "{:?} should beat {:?}", w[0], w[1]);
            assert!(!w[1].better_than(&w[0]));
        }
        assert_eq!(failed_constraint.rank(), Rank::Unusable);
        assert_eq!(eval(f64::INFINITY, &[]).rank(), Rank::Unusable);
        assert_eq!(
            Trial::Rejected {
                reason: "band".into()
            }
            .rank(),
            Rank::Unusable
        );
        assert!(!Rank::Unusable.better_than(&Rank::Unusable));
        assert_eq!(very_infeasible.violation(), 1.0);
    }

    #[test]
    fn snapping_is_idempotent_and_keys_are_exact() {
        let x = [0.1, 0.7, 1.3, -0.2, 0.5];
        let s = snap(&x);
        assert_eq!(snap(&s), s);
        assert_eq!(s[2], 1.0);
        assert_eq!(s[3], 0.0);
        assert_eq!(s[4], 0.5);
        assert!((s[0] - 0.1).abs() <= 0.5 / LATTICE_SCALE);
        assert_eq!(PointKey::of(&x), PointKey::of(&s));
        // Points closer than half a lattice step are the same design.
        let y = [0.1 + 0.2 / LATTICE_SCALE, 0.7, 1.0, 0.0, 0.5];
        assert_eq!(PointKey::of(&y), PointKey::of(&x));
        let z = [0.1 + 1.0 / LATTICE_SCALE, 0.7, 1.0, 0.0, 0.5];
        assert_ne!(PointKey::of(&z), PointKey::of(&x));
    }
}
