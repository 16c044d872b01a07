//! The Pareto front of the feasible designs over heat, transmitted force and deformation.
//!
//! The front is found by a sort-based skyline in O(n log n): the points sorted by the first
//! objective, each compared against the staircase of the points before it in the other two
//! (the least third objective seen up to each second one), so that a million designs take a
//! second where comparing every pair took hours.

use std::collections::BTreeMap;

use super::DesignRank;

/// The objectives of the Pareto front, all to be made small.
pub const OBJECTIVES: [&str; 3] = ["heat_j", "force_rms_n", "deform_peak_max_m"];

/// Marks the designs that no other design dominates (as good in every objective, better in
/// one), among the feasible designs with every objective.
pub(super) fn mark_pareto(designs: &mut [DesignRank]) {
    let point = |d: &DesignRank| -> Option<[f64; 3]> {
        let mut p = [0.0; 3];
        for (k, o) in OBJECTIVES.iter().enumerate() {
            p[k] = d.stats.get(*o)?.mean;
        }
        Some(p)
    };
    let points: Vec<Option<[f64; 3]>> = designs
        .iter()
        .map(|d| if d.feasible { point(d) } else { None })
        .collect();
    let front = non_dominated(&points);
    for (d, on_front) in designs.iter_mut().zip(front) {
        d.pareto = on_front;
    }
}

/// Which of `points` no other point dominates (`None`: not a candidate, never on the front
/// and dominating nothing). A point with a NaN objective is incomparable to every other, so
/// on the front, as the pairwise definition has it; equal points do not dominate each other.
fn non_dominated(points: &[Option<[f64; 3]>]) -> Vec<bool> {
    let mut front = vec![false; points.len()];
    // -0.0 and 0.0 are one value to `<=`; the sort below tells them apart unless made one.
    let comparable = |p: &[f64; 3]| p.iter().all(|v| !v.is_nan());
    let mut order: Vec<(usize, [f64; 3])> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match p {
            Some(p) if comparable(p) => order.push((i, p.map(|v| v + 0.0))),
            Some(_) => front[i] = true,
            None => {}
        }
    }
    order.sort_by(|(_, a), (_, b)| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // The staircase of the points of smaller first objective: for each second objective y,
    // the least third objective z among points with that y, kept only where it is less than
    // every z at smaller y (so z falls as y grows).
    let mut before = Staircase::default();
    let mut start = 0;
    while start < order.len() {
        // The points of one first objective: among them only the other two decide.
        let x = order[start].1[0];
        let end = start + order[start..].partition_point(|(_, p)| p[0] == x);
        let mut same_x = Staircase::default();
        for run in order[start..end].chunk_by(|(_, a), (_, b)| a == b) {
            let [_, y, z] = run[0].1;
            // An equal point is no better, so only distinct ones before it in (y, z) count.
            let dominated = before.covers(y, z) || same_x.covers(y, z);
            for (i, _) in run {
                front[*i] = !dominated;
            }
            same_x.insert(y, z);
        }
        for (_, p) in &order[start..end] {
            before.insert(p[1], p[2]);
        }
        start = end;
    }
    front
}

/// Points (y, z), none of which is at or below another in both: what a new point is compared
/// against.
#[derive(Default)]
struct Staircase {
    /// z by y, z strictly falling as y grows.
    steps: BTreeMap<Ordered, f64>,
}

impl Staircase {
    /// Whether some point has y' ≤ y and z' ≤ z.
    fn covers(&self, y: f64, z: f64) -> bool {
        self.steps
            .range(..=Ordered(y))
            .next_back()
            .is_some_and(|(_, &z_at)| z_at <= z)
    }

    /// Adds (y, z), dropping the steps it covers.
    fn insert(&mut self, y: f64, z: f64) {
        if self.covers(y, z) {
            return;
        }
        let covered: Vec<Ordered> = self
            .steps
            .range(Ordered(y)..)
            .take_while(|(_, z_at)| **z_at >= z)
            .map(|(k, _)| *k)
            .collect();
        for k in covered {
            self.steps.remove(&k);
        }
        self.steps.insert(Ordered(y), z);
    }
}

/// A number that is not NaN, ordered as numbers are.
#[derive(Clone, Copy, PartialEq)]
struct Ordered(f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition, pair by pair.
    fn brute_force(points: &[Option<[f64; 3]>]) -> Vec<bool> {
        points
            .iter()
            .map(|p| {
                let Some(p) = p else { return false };
                !points.iter().flatten().any(|q| {
                    q.iter().zip(p).all(|(a, b)| a <= b) && q.iter().zip(p).any(|(a, b)| a < b)
                })
            })
            .collect()
    }

    /// A small generator, so that the cases are the same in every run.
    fn next(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    #[test]
    fn the_skyline_is_the_pairwise_front_with_ties_repeats_and_gaps() {
        let mut state = 0x9e37_79b9_7f4a_7c15;
        for case in 0..300 {
            let n = 1 + (next(&mut state) % 60) as usize;
            // Few distinct values, so that ties in one, two or all three objectives abound.
            let levels = 1 + case % 7;
            let value = |s: &mut u64| (next(s) % levels) as f64 - 2.0;
            let points: Vec<Option<[f64; 3]>> = (0..n)
                .map(|_| {
                    let p = [value(&mut state), value(&mut state), value(&mut state)];
                    match next(&mut state) % 10 {
                        0 => None,
                        1 => Some([p[0], f64::NAN, p[2]]),
                        2 => Some([-0.0, p[1], p[2]]),
                        _ => Some(p),
                    }
                })
                .collect();
            assert_eq!(
                non_dominated(&points),
                brute_force(&points),
                "case {case}: {points:?}"
            );
        }
    }

    #[test]
    fn a_point_on_a_plane_of_others_is_dominated_only_by_a_better_one() {
        let points = [
            Some([1.0, 1.0, 1.0]),
            Some([1.0, 1.0, 1.0]),
            Some([1.0, 2.0, 0.5]),
            Some([1.0, 2.0, 1.0]),
            Some([0.5, 3.0, 3.0]),
        ];
        assert_eq!(non_dominated(&points), [true, true, true, false, true]);
    }
}
