//! The Morris method: the construction of one trajectory from its random choices (SALib's
//! `sample.morris` scheme, used by `super::sample`), and the elementary effects of outputs
//! in trajectory order as SALib 1.6.0's `analyze.morris` computes them (unscaled, no
//! groups): μ, μ*, σ and a seeded bootstrap confidence on μ*.
//!
//! Trajectory t occupies rows t(D+1) … t(D+1)+D; between consecutive rows exactly one
//! factor i moves by ±Δ (Δ = p/(2(p − 1)) in unit-cube units), and its elementary effect
//! is EE = (y(x_i high) − y(x_i low))/Δ: (y_{k+1} − y_k)/Δ when x_i stepped up, the reverse
//! when it stepped down. Effects are therefore in output units per unit-cube step, not per
//! physical unit of the factor.

use super::stats::{self, Bootstrap};
use rand_chacha::ChaCha8Rng;

/// Morris step in unit-cube units, Δ = p/(2(p − 1)) for p grid levels (2/3 for p = 4).
pub fn delta(levels: u32) -> f64 {
    f64::from(levels) / (2.0 * (f64::from(levels) - 1.0))
}

/// The random choices of one Morris trajectory, in SALib's terms (`_generate_trajectory`):
/// the order factors move in (P*), their directions (D*) and the start (x*).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Trajectory {
    /// `order[s]` is the factor that moves between rows s and s + 1.
    pub(super) order: Vec<usize>,
    /// Whether factor i steps up (from x*_i to x*_i + Δ) or down (from x*_i + Δ to x*_i).
    pub(super) up: Vec<bool>,
    /// Grid index of x*_i, in 0..p/2, so that x*_i + Δ ≤ 1.
    pub(super) start: Vec<u32>,
}

impl Trajectory {
    /// Draws the choices in SALib's order: permutation, then signs, then starts.
    pub(super) fn draw(rng: &mut ChaCha8Rng, dims: usize, levels: u32) -> Self {
        let mut order: Vec<usize> = (0..dims).collect();
        stats::shuffle(rng, &mut order);
        let up = (0..dims).map(|_| stats::below(rng, 2) == 1).collect();
        let half = u64::from(levels / 2);
        let start = (0..dims).map(|_| stats::below(rng, half) as u32).collect();
        Self { order, up, start }
    }

    /// Row k (0..=D) of the trajectory: the factors `order[..k]` have moved. The start grid is
    /// numpy's `linspace(0, 1 − Δ, p/2)` bit for bit, and a moved value is x* + Δ, as in
    /// SALib's B* = x* + Δ/2·((2·B·P*ᵀ − J)·D* + J), whose factor Δ/2·{0, 2} is exact.
    pub(super) fn row(&self, k: usize, levels: u32) -> Vec<f64> {
        let delta = delta(levels);
        let half = levels / 2;
        let top = 1.0 - delta;
        let mut moved = vec![false; self.up.len()];
        for &f in &self.order[..k] {
            moved[f] = true;
        }
        (0..self.up.len())
            .map(|f| {
                let s = self.start[f];
                let x_star = if s + 1 == half {
                    top
                } else {
                    f64::from(s) * (top / f64::from(half - 1))
                };
                if self.up[f] == moved[f] {
                    x_star + delta
                } else {
                    x_star
                }
            })
            .collect()
    }
}

/// Why a Morris design and its outputs cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MorrisError {
    #[error("no factors: elementary effects need D ≥ 1")]
    NoFactors,
    #[error(
        "{rows} design rows and {outputs} outputs: need equal counts, a whole number of \
         trajectories of {per} rows and at least 2 trajectories"
    )]
    BadLength {
        rows: usize,
        outputs: usize,
        per: usize,
    },
    #[error("row {row} has {got} coordinates, expected {dims}")]
    BadRow { row: usize, got: usize, dims: usize },
    #[error("output {row} is {value}: elementary effects need finite outputs")]
    NonFinite { row: usize, value: f64 },
    #[error("trajectory {trajectory}, step {step}: {changed} coordinates changed, expected 1")]
    BadStep {
        trajectory: usize,
        step: usize,
        changed: usize,
    },
    #[error("trajectory {trajectory}: factor {factor} moves more than once")]
    Repeated { trajectory: usize, factor: usize },
    #[error("levels = {levels}: Morris needs an even number of grid levels, at least 2")]
    BadLevels { levels: u32 },
    #[error("bootstrap with {resamples} resamples at level {conf_level}: need ≥ 2 and (0, 1)")]
    BadBootstrap { resamples: usize, conf_level: f64 },
}

/// Morris statistics per factor, in output units per unit-cube step.
#[derive(Debug, Clone, PartialEq)]
pub struct MorrisIndices {
    /// Mean elementary effect μ (effects of opposite sign cancel).
    pub mu: Vec<f64>,
    /// Mean absolute elementary effect μ* (Campolongo 2007): the screening measure.
    pub mu_star: Vec<f64>,
    /// Standard deviation of the effects σ (ddof 1): non-linearity and interactions.
    pub sigma: Vec<f64>,
    /// SALib's bootstrap half-width z·sd of μ*.
    pub mu_star_conf: Vec<f64>,
    /// Percentile interval [low, high] of the same bootstrap μ* values.
    pub mu_star_interval: Vec<[f64; 2]>,
    /// Number of trajectories r.
    pub trajectories: usize,
}

/// Elementary effects `ee[factor][trajectory]` of unit-cube rows `x` (the sampler's
/// rows, r(D+1) of them) and outputs `y` in the same order, for a grid of `levels`.
pub fn elementary_effects(
    x: &[Vec<f64>],
    y: &[f64],
    levels: u32,
) -> Result<Vec<Vec<f64>>, MorrisError> {
    if levels < 2 || !levels.is_multiple_of(2) {
        return Err(MorrisError::BadLevels { levels });
    }
    let dims = x.first().map_or(0, Vec::len);
    if dims == 0 {
        return Err(MorrisError::NoFactors);
    }
    let per = dims + 1;
    if x.len() != y.len() || !x.len().is_multiple_of(per) || x.len() / per < 2 {
        return Err(MorrisError::BadLength {
            rows: x.len(),
            outputs: y.len(),
            per,
        });
    }
    if let Some((row, r)) = x.iter().enumerate().find(|(_, r)| r.len() != dims) {
        return Err(MorrisError::BadRow {
            row,
            got: r.len(),
            dims,
        });
    }
    if let Some((row, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(MorrisError::NonFinite { row, value });
    }
    let delta = delta(levels);
    let r = x.len() / per;
    let mut ee = vec![vec![f64::NAN; r]; dims];
    for t in 0..r {
        let mut seen = vec![false; dims];
        for step in 0..dims {
            let (k, next) = (t * per + step, t * per + step + 1);
            let changed: Vec<usize> = (0..dims).filter(|&c| x[next][c] != x[k][c]).collect();
            let &[factor] = changed.as_slice() else {
                return Err(MorrisError::BadStep {
                    trajectory: t,
                    step,
                    changed: changed.len(),
                });
            };
            if std::mem::replace(&mut seen[factor], true) {
                return Err(MorrisError::Repeated {
                    trajectory: t,
                    factor,
                });
            }
            // SALib subtracts the output at the factor's low value from the one at its high.
            let (high, low) = if x[next][factor] > x[k][factor] {
                (next, k)
            } else {
                (k, next)
            };
            ee[factor][t] = (y[high] - y[low]) / delta;
        }
    }
    Ok(ee)
}

/// μ, μ*, σ and the bootstrap on μ*. The bootstrap resamples the r trajectories with
/// replacement, one index set per resample shared by all factors (SALib draws one per
/// factor; the distribution of each factor's μ* is the same), from a ChaCha8 stream keyed
/// by `boot.seed`. With 2 trajectories σ rests on 2 effects; SALib's sd of a single effect
/// would be NaN, which is why at least 2 are required.
pub fn analyze(
    x: &[Vec<f64>],
    y: &[f64],
    levels: u32,
    boot: &Bootstrap,
) -> Result<MorrisIndices, MorrisError> {
    if !boot.is_valid() {
        return Err(MorrisError::BadBootstrap {
            resamples: boot.resamples,
            conf_level: boot.conf_level,
        });
    }
    let ee = elementary_effects(x, y, levels)?;
    let r = ee[0].len();
    let abs: Vec<Vec<f64>> = ee
        .iter()
        .map(|e| e.iter().map(|v| v.abs()).collect())
        .collect();
    let mu = ee.iter().map(|e| stats::mean(e)).collect();
    let mu_star = abs.iter().map(|e| stats::mean(e)).collect();
    let sigma = ee.iter().map(|e| stats::variance(e, 1).sqrt()).collect();

    let mut rng = stats::chacha("mountsweep.sensitivity.morris.bootstrap.v1", boot.seed);
    let mut resampled = vec![Vec::with_capacity(boot.resamples); ee.len()];
    let mut idx = vec![0; r];
    for _ in 0..boot.resamples {
        for i in idx.iter_mut() {
            *i = stats::below(&mut rng, r as u64) as usize;
        }
        for (f, a) in abs.iter().enumerate() {
            resampled[f].push(idx.iter().map(|&t| a[t]).sum::<f64>() / r as f64);
        }
    }
    let z = boot.z();
    let [q_lo, q_hi] = boot.percentiles();
    let mu_star_conf = resampled
        .iter()
        .map(|m| z * stats::variance(m, 1).sqrt())
        .collect();
    let mu_star_interval = resampled
        .iter_mut()
        .map(|m| [stats::percentile(m, q_lo), stats::percentile(m, q_hi)])
        .collect();
    Ok(MorrisIndices {
        mu,
        mu_star,
        sigma,
        mu_star_conf,
        mu_star_interval,
        trajectories: r,
    })
}

#[cfg(test)]
mod tests {
    use super::super::sample::{Method, Sampler, to_physical};
    use super::Trajectory;
    use super::*;
    use std::f64::consts::PI;

    fn ishigami(u: &[f64]) -> f64 {
        let x: Vec<f64> = u.iter().map(|&u| to_physical(u, -PI, PI, false)).collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    fn design(d: usize, r: u64, levels: u32, seed: u64) -> Vec<Vec<f64>> {
        let s = Sampler::new(
            Method::Morris {
                trajectories: r,
                levels,
            },
            d,
            0,
            seed,
        )
        .unwrap();
        (0..s.rows()).map(|i| s.row(i)).collect()
    }

    const BOOT: Bootstrap = Bootstrap {
        resamples: 500,
        conf_level: 0.95,
        seed: 5,
    };

    /// x₂ enters only as 7·sin²(x₂). With p = 4 the unit grid {0, 1/3, 2/3, 1} is
    /// {−π, −π/3, π/3, π}, and a step of Δ = 2/3 (4π/3) goes −π ↔ π/3 or −π/3 ↔ π: sin² goes
    /// 0 ↔ 3/4 every time. So |EE| = 7·(3/4)/(2/3) = 7.875 on every trajectory, whatever the
    /// seed and the other factors, and μ*(x₂) = 7.875 up to the rounding of sin(π).
    #[test]
    fn ishigami_mu_star_x2_is_exact() {
        for seed in [0, 1, 99, 12345] {
            let x = design(3, 20, 4, seed);
            let y: Vec<f64> = x.iter().map(|u| ishigami(u)).collect();
            let m = analyze(&x, &y, 4, &BOOT).unwrap();
            assert!(
                (m.mu_star[1] - 7.875).abs() < 1e-12,
                "seed {seed}: {}",
                m.mu_star[1]
            );
            assert!(m.mu_star_conf[1] < 1e-12, "every effect has the same size");
            let ee = elementary_effects(&x, &y, 4).unwrap();
            assert!(ee[1].iter().all(|e| (e.abs() - 7.875).abs() < 1e-12));
        }
    }

    #[test]
    fn linear_model_effects_are_slopes() {
        // y = 3u₁ − 2u₂ + 0·u₃: EE = the slope in unit-cube units, σ = 0, whatever the path.
        let x = design(3, 15, 6, 2);
        let y: Vec<f64> = x.iter().map(|u| 3.0 * u[0] - 2.0 * u[1]).collect();
        let m = analyze(&x, &y, 6, &BOOT).unwrap();
        for (got, want) in m.mu.iter().zip([3.0, -2.0, 0.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((m.mu_star[1] - 2.0).abs() < 1e-12);
        assert!(m.sigma.iter().all(|s| s.abs() < 1e-12));
        assert_eq!(m.mu_star[2], 0.0);
    }

    /// μ, μ*, σ against SALib 1.6.0 `analyze.morris` on identical (X, Y)
    /// (tests/fixtures/make_salib_fixture.py).
    #[test]
    fn matches_salib_point_estimates() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/salib_morris.json"
        );
        let text = std::fs::read_to_string(path).expect("SALib fixture");
        let fixture: serde_json::Value = serde_json::from_str(&text).unwrap();
        let floats = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let mut worst: f64 = 0.0;
        for case in fixture["cases"].as_array().unwrap() {
            let name = case["name"].as_str().unwrap();
            let d = case["dims"].as_u64().unwrap() as usize;
            let levels = case["levels"].as_u64().unwrap() as u32;
            let x: Vec<Vec<f64>> = floats(&case["x"]).chunks(d).map(<[f64]>::to_vec).collect();
            let m = analyze(&x, &floats(&case["y"]), levels, &BOOT).unwrap();
            for (what, got) in [("mu", &m.mu), ("mu_star", &m.mu_star), ("sigma", &m.sigma)] {
                for (j, (g, w)) in got.iter().zip(floats(&case[what])).enumerate() {
                    worst = worst.max((g - w).abs());
                    assert!(
                        (g - w).abs() <= 1e-12,
                        "{name} {what}[{j}]: {g} vs SALib {w}"
                    );
                }
            }
        }
        println!("largest difference from SALib 1.6.0: {worst:.1e}");
    }

    #[test]
    fn bootstrap_is_seeded_and_brackets_mu_star() {
        let x = design(3, 30, 4, 8);
        let y: Vec<f64> = x.iter().map(|u| ishigami(u)).collect();
        let a = analyze(&x, &y, 4, &BOOT).unwrap();
        assert_eq!(a, analyze(&x, &y, 4, &BOOT).unwrap());
        let b = analyze(&x, &y, 4, &Bootstrap { seed: 6, ..BOOT }).unwrap();
        assert_ne!(a.mu_star_conf, b.mu_star_conf);
        let [lo, hi] = a.mu_star_interval[0];
        assert!(lo < a.mu_star[0] && a.mu_star[0] < hi);
        assert!(a.mu_star_conf[0] > 0.0);
    }

    #[test]
    fn bad_inputs() {
        let x = design(2, 3, 4, 1);
        let y = vec![1.0; x.len()];
        assert!(matches!(
            elementary_effects(&x, &y[1..], 4),
            Err(MorrisError::BadLength { .. })
        ));
        assert!(matches!(
            elementary_effects(&x[..3], &y[..3], 4),
            Err(MorrisError::BadLength { .. })
        ));
        assert_eq!(
            elementary_effects(&x, &y, 5).unwrap_err(),
            MorrisError::BadLevels { levels: 5 }
        );
        let mut bad = x.clone();
        bad[1] = bad[0].clone();
        assert_eq!(
            elementary_effects(&bad, &y, 4).unwrap_err(),
            MorrisError::BadStep {
                trajectory: 0,
                step: 0,
                changed: 0
            }
        );
        let mut y_nan = y.clone();
        y_nan[4] = f64::INFINITY;
        assert!(matches!(
            elementary_effects(&x, &y_nan, 4),
            Err(MorrisError::NonFinite { row: 4, .. })
        ));
    }

    #[test]
    fn morris_steps_one_factor_by_delta() {
        for (levels, d) in [(4, 3), (6, 5), (2, 2), (8, 4)] {
            let step = delta(levels);
            let r = 30;
            let rows = design(d, r, levels, 4);
            let grid = f64::from(levels - 1);
            for t in 0..r as usize {
                let tr = &rows[t * (d + 1)..(t + 1) * (d + 1)];
                let mut moved = vec![0; d];
                for k in 0..d {
                    let changed: Vec<usize> =
                        (0..d).filter(|&c| tr[k][c] != tr[k + 1][c]).collect();
                    assert_eq!(
                        changed.len(),
                        1,
                        "levels {levels}, trajectory {t}, step {k}"
                    );
                    let c = changed[0];
                    assert!(((tr[k + 1][c] - tr[k][c]).abs() - step).abs() < 1e-15);
                    moved[c] += 1;
                }
                assert!(moved.iter().all(|&m| m == 1), "each factor moves once");
                for x in tr.iter().flatten() {
                    assert!((0.0..=1.0).contains(x));
                    assert!(
                        (x * grid - (x * grid).round()).abs() < 1e-12,
                        "{x} is off the grid"
                    );
                }
            }
        }
    }

    /// The Morris construction against SALib 1.6.0's: `make_salib_fixture.py` replays the
    /// draws of SALib's `_generate_trajectory` (permutation, signs, starts), and from the
    /// same choices our `Trajectory::row` must rebuild SALib's matrix bit for bit. The RNGs
    /// differ, so whole matrices from a seed cannot be compared.
    #[test]
    fn morris_matches_salib_given_the_same_choices() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/salib_morris.json"
        );
        let text = std::fs::read_to_string(path).expect("SALib fixture");
        let fixture: serde_json::Value = serde_json::from_str(&text).unwrap();
        for case in fixture["cases"].as_array().unwrap() {
            let d = case["dims"].as_u64().unwrap() as usize;
            let levels = case["levels"].as_u64().unwrap() as u32;
            let x: Vec<f64> = case["x"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let ints = |v: &serde_json::Value| -> Vec<u64> {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_u64().unwrap())
                    .collect()
            };
            for (t, ch) in case["choices"].as_array().unwrap().iter().enumerate() {
                let tr = Trajectory {
                    order: ints(&ch["order"]).into_iter().map(|f| f as usize).collect(),
                    up: ch["up"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|b| b.as_bool().unwrap())
                        .collect(),
                    start: ints(&ch["start"]).into_iter().map(|s| s as u32).collect(),
                };
                for k in 0..=d {
                    let at = (t * (d + 1) + k) * d;
                    assert_eq!(tr.row(k, levels), x[at..at + d], "trajectory {t} row {k}");
                }
            }
        }
    }
}
