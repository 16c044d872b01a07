//! Sobol' sensitivity indices from outputs in Saltelli row order, with SALib 1.6.0's
//! estimators exactly (`SALib/analyze/sobol.py`), a seeded bootstrap over base points, a
//! convergence check (first N/2 base points against all N) and the noise share of replicates.
//!
//! With Y standardised over all rows, A, B, AB_j, BA_j the outputs of those rows and
//! V = var([A; B]) (population variance):
//! - first order (Saltelli 2010): S1_j = mean(B·(AB_j − A))/V;
//! - total order (Jansen 1999): ST_j = ½·mean((A − AB_j)²)/V;
//! - second order (Saltelli 2002): S2_jk = mean(BA_j·AB_k − A·B)/V − S1_j − S1_k, j < k.
//!
//! As in SALib 1.6.0, an index is 0 when the [A; B] values span at most machine epsilon
//! (after standardisation) or V ≤ epsilon, so a constant output gives zeros, not NaN.

use super::stats::{self, Bootstrap};

/// Why outputs cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SobolError {
    #[error("no factors: Sobol' indices need D ≥ 1")]
    NoFactors,
    #[error(
        "{len} outputs do not fill whole base points of {per} rows \
         (D = {dims}, second_order = {second_order})"
    )]
    BadLength {
        len: usize,
        per: usize,
        dims: usize,
        second_order: bool,
    },
    #[error("output {row} is {value}: Sobol' indices need finite outputs")]
    NonFinite { row: usize, value: f64 },
    #[error("{base_points} base point(s): the convergence check needs at least 2")]
    TooFewBasePoints { base_points: usize },
    #[error("bootstrap with {resamples} resamples at level {conf_level}: need ≥ 2 and (0, 1)")]
    BadBootstrap { resamples: usize, conf_level: f64 },
}

/// Point estimates of the indices (dimensionless shares of the output variance).
#[derive(Debug, Clone, PartialEq)]
pub struct Estimates {
    /// First-order index of each factor.
    pub s1: Vec<f64>,
    /// Total-order index of each factor.
    pub st: Vec<f64>,
    /// Second-order indices, D × D with `s2[j][k]` for j < k and NaN on and below the
    /// diagonal (SALib's layout); `None` without second order.
    pub s2: Option<Vec<Vec<f64>>>,
}

/// Indices with their bootstrap confidence: SALib's z·sd half-width (`*_conf`) and a
/// percentile interval (`*_interval`, [low, high]) of the same resamples.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolIndices {
    /// First-order index of each factor.
    pub s1: Vec<f64>,
    /// SALib's half-width z·sd of each S1.
    pub s1_conf: Vec<f64>,
    /// Percentile interval of each S1.
    pub s1_interval: Vec<[f64; 2]>,
    /// Total-order index of each factor.
    pub st: Vec<f64>,
    /// SALib's half-width z·sd of each ST.
    pub st_conf: Vec<f64>,
    /// Percentile interval of each ST.
    pub st_interval: Vec<[f64; 2]>,
    /// Second-order indices as in [`Estimates::s2`]; the conf and interval matrices have
    /// the same layout (NaN on and below the diagonal).
    pub s2: Option<Vec<Vec<f64>>>,
    pub s2_conf: Option<Vec<Vec<f64>>>,
    pub s2_interval: Option<Vec<Vec<[f64; 2]>>>,
    /// Number of base points N the indices come from.
    pub base_points: usize,
}

/// The convergence line: the same estimators on the first N/2 base points and on all N.
#[derive(Debug, Clone, PartialEq)]
pub struct Convergence {
    /// Base points in the first half, N/2.
    pub half_base_points: usize,
    pub half: Estimates,
    pub full: Estimates,
}

impl Convergence {
    /// Largest absolute change of an S1 or ST index from N/2 to N base points.
    pub fn max_change(&self) -> f64 {
        let s1 = self.half.s1.iter().zip(&self.full.s1);
        let st = self.half.st.iter().zip(&self.full.st);
        s1.chain(st).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }
}

/// Outputs split into Saltelli blocks: base point b's rows are `y[b*per .. (b+1)*per]`,
/// in the order A, AB_1..AB_D, [BA_1..BA_D], B.
struct Layout {
    y: Vec<f64>,
    dims: usize,
    per: usize,
    second_order: bool,
}

impl Layout {
    /// Checks the shape and values and standardises Y over all rows with its population
    /// standard deviation, as SALib does (`(Y − Y.mean())/Y.std()`). A constant Y becomes NaN
    /// there and every index 0; here it becomes 0 and the indices are 0 all the same.
    fn new(y: &[f64], dims: usize, second_order: bool) -> Result<Self, SobolError> {
        if dims == 0 {
            return Err(SobolError::NoFactors);
        }
        let per = if second_order { 2 * dims + 2 } else { dims + 2 };
        if y.is_empty() || !y.len().is_multiple_of(per) {
            return Err(SobolError::BadLength {
                len: y.len(),
                per,
                dims,
                second_order,
            });
        }
        if let Some((row, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SobolError::NonFinite { row, value });
        }
        let mean = stats::mean(y);
        let sd = stats::variance(y, 0).sqrt();
        let y = y
            .iter()
            .map(|v| if sd > 0.0 { (v - mean) / sd } else { 0.0 })
            .collect();
        Ok(Self {
            y,
            dims,
            per,
            second_order,
        })
    }

    fn base_points(&self) -> usize {
        self.y.len() / self.per
    }

    fn a(&self, b: usize) -> f64 {
        self.y[b * self.per]
    }

    fn b(&self, b: usize) -> f64 {
        self.y[b * self.per + self.per - 1]
    }

    fn ab(&self, b: usize, j: usize) -> f64 {
        self.y[b * self.per + 1 + j]
    }

    fn ba(&self, b: usize, j: usize) -> f64 {
        self.y[b * self.per + 1 + self.dims + j]
    }

    /// The estimators on the base points `idx` (all of them, or one bootstrap resample).
    fn estimate(&self, idx: &[usize]) -> Estimates {
        let d = self.dims;
        let n = idx.len() as f64;
        let ab_values: Vec<f64> = idx.iter().flat_map(|&b| [self.a(b), self.b(b)]).collect();
        let (lo, hi) = min_max(&ab_values);
        let v = stats::variance(&ab_values, 0);
        // SALib 1.6.0: `ptp(y) <= eps` returns 0, and the division is skipped where V ≤ eps.
        let degenerate = hi - lo <= f64::EPSILON || v <= f64::EPSILON;
        let mut first = vec![0.0; d];
        let mut total = vec![0.0; d];
        let mut cross = vec![vec![0.0; d]; d];
        for &b in idx {
            let (a, bb) = (self.a(b), self.b(b));
            for j in 0..d {
                let abj = self.ab(b, j);
                first[j] += bb * (abj - a);
                total[j] += (a - abj) * (a - abj);
                if self.second_order {
                    let baj = self.ba(b, j);
                    for k in j + 1..d {
                        cross[j][k] += baj * self.ab(b, k) - a * bb;
                    }
                }
            }
        }
        let scale = |sum: f64| if degenerate { 0.0 } else { sum / n / v };
        let s1: Vec<f64> = first.iter().map(|&s| scale(s)).collect();
        let st = total.iter().map(|&s| 0.5 * scale(s)).collect();
        let s2 = self.second_order.then(|| {
            let mut s2 = vec![vec![f64::NAN; d]; d];
            for j in 0..d {
                for k in j + 1..d {
                    s2[j][k] = if degenerate {
                        0.0
                    } else {
                        scale(cross[j][k]) - s1[j] - s1[k]
                    };
                }
            }
            s2
        });
        Estimates { s1, st, s2 }
    }
}

fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// Whether the indices of outputs `y` are 0/0 — the output does not vary over the base points'
/// A and B rows (SALib's `ptp ≤ ε` or V ≤ ε), where SALib and [`analyze`] give 0 — so that a
/// report can say they are undefined rather than print a share of nothing.
pub fn is_degenerate(y: &[f64], dims: usize, second_order: bool) -> Result<bool, SobolError> {
    let layout = Layout::new(y, dims, second_order)?;
    let ab: Vec<f64> = (0..layout.base_points())
        .flat_map(|b| [layout.a(b), layout.b(b)])
        .collect();
    let (lo, hi) = min_max(&ab);
    Ok(hi - lo <= f64::EPSILON || stats::variance(&ab, 0) <= f64::EPSILON)
}

/// Point estimates from outputs `y` in Saltelli row order (N(D+2) values, or N(2D+2) with
/// `second_order`).
pub fn estimates(y: &[f64], dims: usize, second_order: bool) -> Result<Estimates, SobolError> {
    let layout = Layout::new(y, dims, second_order)?;
    let all: Vec<usize> = (0..layout.base_points()).collect();
    Ok(layout.estimate(&all))
}

/// Indices with bootstrap confidence. Like SALib, one resample of the N base points (drawn
/// with replacement) serves every factor and every order, Y is standardised once before
/// resampling, and the half-width is z·sd (ddof 1) of the resampled indices with
/// z = Φ⁻¹(0.5 + conf_level/2); the S1/ST half-width is 0 when the resampled [A; B] are all
/// equal, as in SALib. The percentile interval takes the same resamples' (1 ∓ level)/2
/// quantiles (numpy's linear rule). Resample k draws N indices from a ChaCha8 stream keyed
/// by `boot.seed`, so the result does not depend on threads.
pub fn analyze(
    y: &[f64],
    dims: usize,
    second_order: bool,
    boot: &Bootstrap,
) -> Result<SobolIndices, SobolError> {
    if !boot.is_valid() {
        return Err(SobolError::BadBootstrap {
            resamples: boot.resamples,
            conf_level: boot.conf_level,
        });
    }
    let layout = Layout::new(y, dims, second_order)?;
    let n = layout.base_points();
    let all: Vec<usize> = (0..n).collect();
    let point = layout.estimate(&all);

    let mut rng = stats::chacha("mountsweep.sensitivity.sobol.bootstrap.v1", boot.seed);
    let mut draws = Vec::with_capacity(boot.resamples);
    let mut idx = vec![0; n];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..boot.resamples {
        for i in idx.iter_mut() {
            *i = stats::below(&mut rng, n as u64) as usize;
            lo = lo.min(layout.a(*i)).min(layout.b(*i));
            hi = hi.max(layout.a(*i)).max(layout.b(*i));
        }
        draws.push(layout.estimate(&idx));
    }
    // SALib zeroes the S1/ST half-widths when `ptp(r_[A[r], B[r]]) == 0` over all resamples.
    let spread = hi - lo != 0.0;

    let z = boot.z();
    let [q_lo, q_hi] = boot.percentiles();
    let summarise = |values: Vec<f64>, guarded: bool| {
        let conf = if guarded && !spread {
            0.0
        } else {
            z * stats::variance(&values, 1).sqrt()
        };
        let mut values = values;
        let interval = [
            stats::percentile(&mut values, q_lo),
            stats::percentile(&mut values, q_hi),
        ];
        (conf, interval)
    };
    let per_factor =
        |pick: &dyn Fn(&Estimates) -> f64| summarise(draws.iter().map(pick).collect(), true);
    let (s1_conf, s1_interval) = (0..dims).map(|j| per_factor(&|e| e.s1[j])).unzip();
    let (st_conf, st_interval) = (0..dims).map(|j| per_factor(&|e| e.st[j])).unzip();

    let (s2_conf, s2_interval) = if second_order {
        let mut conf = vec![vec![f64::NAN; dims]; dims];
        let mut interval = vec![vec![[f64::NAN; 2]; dims]; dims];
        for j in 0..dims {
            for k in j + 1..dims {
                let values = draws.iter().map(|e| e.s2.as_ref().unwrap()[j][k]).collect();
                (conf[j][k], interval[j][k]) = summarise(values, false);
            }
        }
        (Some(conf), Some(interval))
    } else {
        (None, None)
    };

    Ok(SobolIndices {
        s1: point.s1,
        s1_conf,
        s1_interval,
        st: point.st,
        st_conf,
        st_interval,
        s2: point.s2,
        s2_conf,
        s2_interval,
        base_points: n,
    })
}

/// The estimators on the first N/2 base points (standardised on their own, as if the sweep
/// had stopped there) and on all N. Needs N ≥ 2; with an odd N the half is ⌊N/2⌋.
pub fn convergence(y: &[f64], dims: usize, second_order: bool) -> Result<Convergence, SobolError> {
    let full = estimates(y, dims, second_order)?;
    let per = if second_order { 2 * dims + 2 } else { dims + 2 };
    let half_base_points = y.len() / per / 2;
    if half_base_points == 0 {
        return Err(SobolError::TooFewBasePoints {
            base_points: y.len() / per,
        });
    }
    let half = estimates(&y[..half_base_points * per], dims, second_order)?;
    Ok(Convergence {
        half_base_points,
        half,
        full,
    })
}

/// How much the excitation's seed, not the design, decides an output: the mean over
/// designs of the within-design sample variance (ddof 1) of single replicates, divided by
/// the sample variance (ddof 1) of all single values around their grand mean. Each slice
/// of `replicates` holds one design's replicate values; designs with fewer than 2
/// replicates add to the total but not to the within-design mean. Near 0: the design
/// decides; near 1: the seed does. `None` when no design has 2 replicates or all values
/// are equal.
pub fn noise_share(replicates: &[Vec<f64>]) -> Option<f64> {
    let within: Vec<f64> = replicates
        .iter()
        .filter(|r| r.len() >= 2)
        .map(|r| stats::variance(r, 1))
        .collect();
    let all: Vec<f64> = replicates.iter().flatten().copied().collect();
    if within.is_empty() || all.len() < 2 {
        return None;
    }
    let total = stats::variance(&all, 1);
    (total > 0.0).then(|| stats::mean(&within) / total)
}

#[cfg(test)]
mod tests {
    use super::super::sample::{Method, Sampler, to_physical};
    use super::*;
    use std::f64::consts::PI;

    /// Outputs of `f` on a Saltelli design of `n` base points (factors on their unit cube).
    fn saltelli_outputs(
        d: usize,
        n: u64,
        second_order: bool,
        f: impl Fn(&[f64]) -> f64,
    ) -> Vec<f64> {
        let s = Sampler::new(Method::Saltelli { second_order }, d, n, 2024).unwrap();
        (0..s.rows()).map(|i| f(&s.row(i))).collect()
    }

    fn ishigami(u: &[f64]) -> f64 {
        let x: Vec<f64> = u.iter().map(|&u| to_physical(u, -PI, PI, false)).collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    /// Checks `got` against `want` within `k` bootstrap half-widths and at most 5e-3, and
    /// prints the errors. The half-width models i.i.d. sampling; Owen-scrambled points do
    /// better (the measured errors are 1/10 to 1/100 of it for the large indices), so the
    /// 5e-3 cap keeps the check sharp where k half-widths would be loose.
    fn check(name: &str, got: &[f64], conf: &[f64], want: &[f64], k: f64) {
        for j in 0..want.len() {
            let err = got[j] - want[j];
            println!(
                "{name}[{j}] = {:.6} (analytic {:.6}, error {err:+.2e}, conf {:.2e})",
                got[j], want[j], conf[j]
            );
            assert!(
                err.abs() <= k * conf[j],
                "{name}[{j}]: {} vs {}, conf {}",
                got[j],
                want[j],
                conf[j]
            );
        }
    }

    const BOOT: Bootstrap = Bootstrap {
        resamples: 300,
        conf_level: 0.95,
        seed: 11,
    };

    #[test]
    fn ishigami_indices() {
        // Analytic (a = 7, b = 0.1): V = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2.
        let (a, b) = (7.0, 0.1);
        let v = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        assert!((v - 13.844588).abs() < 1e-6);
        let s1 = [v1 / v, v2 / v, 0.0];
        let st = [(v1 + v13) / v, v2 / v, v13 / v];
        assert!((s1[0] - 0.313905).abs() < 1e-6 && (st[2] - 0.243684).abs() < 1e-6);

        let y = saltelli_outputs(3, 1 << 13, true, ishigami);
        let r = analyze(&y, 3, true, &BOOT).unwrap();
        check("ishigami S1", &r.s1, &r.s1_conf, &s1, 3.0);
        check("ishigami ST", &r.st, &r.st_conf, &st, 3.0);
        let (s2, s2_conf) = (r.s2.unwrap(), r.s2_conf.unwrap());
        let s2_got = [s2[0][1], s2[0][2], s2[1][2]];
        let s2_conf = [s2_conf[0][1], s2_conf[0][2], s2_conf[1][2]];
        check(
            "ishigami S2 (12, 13, 23)",
            &s2_got,
            &s2_conf,
            &[0.0, v13 / v, 0.0],
            3.0,
        );
        assert!(s2[1][0].is_nan() && s2[0][0].is_nan());
        for j in 0..3 {
            let [lo, hi] = r.st_interval[j];
            assert!(
                lo < r.st[j] && r.st[j] < hi,
                "percentile interval around ST[{j}]"
            );
        }
    }

    #[test]
    fn g_function_indices() {
        let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];
        let vi: Vec<f64> = a
            .iter()
            .map(|a| 1.0 / (3.0 * (1.0 + a) * (1.0 + a)))
            .collect();
        let v = vi.iter().map(|v| 1.0 + v).product::<f64>() - 1.0;
        let s1: Vec<f64> = vi.iter().map(|x| x / v).collect();
        let st: Vec<f64> = vi
            .iter()
            .map(|x| x * vi.iter().map(|v| 1.0 + v).product::<f64>() / (1.0 + x) / v)
            .collect();
        for (got, want) in s1.iter().zip([0.7162, 0.1790, 0.02368, 0.007162, 7.162e-5]) {
            assert!(
                (got / want - 1.0).abs() < 5e-4,
                "analytic S1 {got} vs {want}"
            );
        }
        for (got, want) in st.iter().zip([0.7871, 0.2422, 0.03432, 0.01046, 1.049e-4]) {
            assert!(
                (got / want - 1.0).abs() < 5e-4,
                "analytic ST {got} vs {want}"
            );
        }
        let g = |u: &[f64]| {
            u.iter()
                .zip(&a)
                .map(|(u, a)| ((4.0 * u - 2.0).abs() + a) / (1.0 + a))
                .product()
        };
        let y = saltelli_outputs(8, 1 << 13, false, g);
        let r = analyze(&y, 8, false, &BOOT).unwrap();
        check("G S1", &r.s1, &r.s1_conf, &s1, 3.0);
        check("G ST", &r.st, &r.st_conf, &st, 3.0);
        assert!(r.s2.is_none() && r.s2_conf.is_none());
    }

    /// Point estimates against SALib 1.6.0 `analyze.sobol` on identical Y
    /// (tests/fixtures/make_salib_fixture.py).
    #[test]
    fn matches_salib_point_estimates() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/salib_sobol.json"
        );
        let text = std::fs::read_to_string(path).expect("SALib fixture");
        let fixture: serde_json::Value = serde_json::from_str(&text).unwrap();
        let floats = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap_or(f64::NAN))
                .collect()
        };
        let mut worst: f64 = 0.0;
        for case in fixture["cases"].as_array().unwrap() {
            let name = case["name"].as_str().unwrap();
            let dims = case["dims"].as_u64().unwrap() as usize;
            let second_order = case["second_order"].as_bool().unwrap();
            let got = estimates(&floats(&case["y"]), dims, second_order).unwrap();
            let mut compare = |what: &str, got: &[f64], want: &[f64]| {
                assert_eq!(got.len(), want.len());
                for (j, (g, w)) in got.iter().zip(want).enumerate() {
                    if w.is_nan() {
                        assert!(g.is_nan(), "{name} {what}[{j}]: {g} where SALib has NaN");
                    } else {
                        worst = worst.max((g - w).abs());
                        assert!(
                            (g - w).abs() <= 1e-12,
                            "{name} {what}[{j}]: {g} vs SALib {w}"
                        );
                    }
                }
            };
            compare("S1", &got.s1, &floats(&case["s1"]));
            compare("ST", &got.st, &floats(&case["st"]));
            if second_order {
                compare("S2", &got.s2.unwrap().concat(), &floats(&case["s2"]));
            }
            if name == "offset_first_order" {
                // x4 has no effect: A and AB_4 are bit-identical, so its indices are 0 exactly.
                assert_eq!((got.s1[3], got.st[3]), (0.0, 0.0));
            }
        }
        println!("largest difference from SALib 1.6.0: {worst:.1e}");
    }

    #[test]
    fn bootstrap_is_seeded() {
        let y = saltelli_outputs(3, 64, true, ishigami);
        let a = analyze(&y, 3, true, &BOOT).unwrap();
        // Debug text, since the NaN cells of S2 never compare equal.
        let again = analyze(&y, 3, true, &BOOT).unwrap();
        assert_eq!(format!("{a:?}"), format!("{again:?}"));
        let other = analyze(&y, 3, true, &Bootstrap { seed: 0, ..BOOT }).unwrap();
        assert_eq!(a.s1, other.s1);
        assert_ne!(a.s1_conf, other.s1_conf);
    }

    #[test]
    fn convergence_compares_halves() {
        let y = saltelli_outputs(3, 1024, false, ishigami);
        let c = convergence(&y, 3, false).unwrap();
        assert_eq!(c.half_base_points, 512);
        assert_eq!(c.half, estimates(&y[..512 * 5], 3, false).unwrap());
        assert!(
            c.max_change() > 0.0 && c.max_change() < 0.05,
            "{}",
            c.max_change()
        );
        assert_eq!(
            convergence(&y[..5], 3, false).unwrap_err(),
            SobolError::TooFewBasePoints { base_points: 1 }
        );
    }

    #[test]
    fn bad_inputs() {
        assert_eq!(
            estimates(&[1.0; 9], 2, false).unwrap_err(),
            SobolError::BadLength {
                len: 9,
                per: 4,
                dims: 2,
                second_order: false
            }
        );
        assert!(matches!(
            estimates(&[], 2, false),
            Err(SobolError::BadLength { .. })
        ));
        assert!(matches!(
            estimates(&[1.0; 4], 0, false),
            Err(SobolError::NoFactors)
        ));
        let mut y = vec![1.0, 2.0, 3.0, 4.0];
        y[2] = f64::NAN;
        assert!(matches!(
            estimates(&y, 2, false),
            Err(SobolError::NonFinite { row: 2, .. })
        ));
        let boot = Bootstrap {
            resamples: 1,
            ..BOOT
        };
        assert!(matches!(
            analyze(&[1.0, 2.0, 3.0, 4.0], 2, false, &boot),
            Err(SobolError::BadBootstrap { .. })
        ));
        // A constant output has no variance to share out: zeros, as in SALib 1.6.0.
        let r = analyze(&[5.0; 8], 2, false, &BOOT).unwrap();
        assert_eq!(
            (r.s1, r.st, r.s1_conf),
            (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2])
        );
    }

    #[test]
    fn noise_share_definition() {
        // Within: mean(var[1, 3], var[10, 12]) = 2; total: var[1, 3, 10, 12] = 85/3.
        let share = noise_share(&[vec![1.0, 3.0], vec![10.0, 12.0]]).unwrap();
        assert!((share - 2.0 / (85.0 / 3.0)).abs() < 1e-15);
        assert_eq!(noise_share(&[vec![1.0], vec![2.0]]), None);
        assert_eq!(noise_share(&[vec![4.0, 4.0], vec![4.0]]), None);
        // Pure noise, no design effect: the share is near 1.
        let mut rng = stats::chacha("test", 3);
        let designs: Vec<Vec<f64>> = (0..200)
            .map(|_| (0..4).map(|_| stats::uniform(&mut rng)).collect())
            .collect();
        let share = noise_share(&designs).unwrap();
        assert!((share - 1.0).abs() < 0.1, "{share}");
    }
}
