//! Design matrices on the unit cube [0, 1)^D, produced lazily row by row: Owen-scrambled
//! Sobol', Latin hypercube, independent uniform, Saltelli's cross-sampled matrix and Morris
//! trajectories, each a pure function of (method, D, n, master seed).
//!
//! Row order is SALib's, so a results table sorted by row index can be fed to SALib's
//! `analyze.sobol` / `analyze.morris`. For Sobol', Saltelli, random and Morris a row depends
//! only on its index (and a Saltelli row only on its base point), so raising `n` (or the
//! number of trajectories) keeps every earlier row bit for bit: a resumed sweep re-uses the
//! jobs it has (refinement). A Latin hypercube is a joint construction over all n rows, so
//! it is precomputed and changes entirely when n changes.

use super::morris::Trajectory;
use super::stats;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// Largest index `sobol_burley` supports (its sequences hold 2^16 points).
pub const SOBOL_MAX_POINTS: u64 = 1 << 16;
/// Number of dimensions `sobol_burley` provides.
pub const SOBOL_MAX_DIMS: usize = sobol_burley::NUM_DIMENSIONS as usize;
/// Candidates drawn by the maximin Latin hypercube; the one with the largest minimum
/// pairwise distance wins (ties: the first).
pub const MAXIMIN_CANDIDATES: u32 = 100;
/// Largest n for a maximin Latin hypercube: the criterion is O(candidates · n² · D).
pub const MAXIMIN_MAX_POINTS: u64 = 4096;
/// Largest n for a classic Latin hypercube (it is held in memory, n·D doubles).
pub const LHS_MAX_POINTS: u64 = 1 << 24;
/// Most rows of a random design or of Morris trajectories: as many as a sweep's plan may hold
/// jobs (`sweep::MAX_JOBS`), so that a size beyond is refused here, naming `n` or
/// `trajectories`, before a row is drawn.
pub const STREAM_MAX_ROWS: u64 = 1 << 22;

/// How a Latin hypercube is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LhsCriterion {
    /// One random permutation of strata per column, jittered uniformly in each stratum.
    Classic,
    /// The best of [`MAXIMIN_CANDIDATES`] classic designs by minimum pairwise distance.
    Maximin,
}

/// A sampling method and its options, as given by the `[design]` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Owen-scrambled Sobol' points; n a power of 2.
    Sobol,
    /// Latin hypercube with n strata per factor.
    Lhs { criterion: LhsCriterion },
    /// Independent uniform points.
    Random,
    /// Saltelli's A, AB_j, (BA_j if `second_order`), B rows from n Sobol' base points; n a power of 2.
    Saltelli { second_order: bool },
    /// Morris elementary-effect trajectories on a grid of `levels` values (even, ≥ 2).
    /// `n` is not used: the number of base points is `trajectories`. Not precomputed: a row
    /// re-draws its trajectory's choices from that trajectory's stream, O(D).
    Morris { trajectories: u64, levels: u32 },
}

/// Why a design cannot be sampled; each variant carries the numbers to show the user.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SampleError {
    #[error("a design needs at least one factor")]
    NoFactors,
    #[error("n = 0: {method} needs at least one base point")]
    NoPoints { method: &'static str },
    #[error(
        "n = {n}: {method} needs a power of 2 base points (nearest: {below} or {above}); set \
         n = {below} or n = {above}"
    )]
    NotPowerOfTwo {
        method: &'static str,
        n: u64,
        below: u64,
        above: u64,
    },
    #[error("n = {n}: {method} allows at most {max} base points; lower n to {max} or less")]
    TooManyPoints {
        method: &'static str,
        n: u64,
        max: u64,
    },
    #[error("{dims} factors: {method} allows at most {max}")]
    TooManyFactors {
        method: &'static str,
        dims: usize,
        max: usize,
    },
    #[error("levels = {levels}: Morris needs an even number of grid levels, at least 2")]
    BadLevels { levels: u32 },
    #[error(
        "trajectories = {trajectories}: Morris with {dims} factors allows at most {max} \
         trajectories ({max} × (factors + 1) rows); lower trajectories to {max} or less"
    )]
    TooManyTrajectories {
        trajectories: u64,
        dims: usize,
        max: u64,
    },
    #[error("trajectories = 0: Morris needs at least one trajectory")]
    NoTrajectories,
}

/// A checked design: the method, its size and its seed. Rows are computed on demand.
#[derive(Debug, Clone)]
pub struct Sampler {
    method: Method,
    dims: usize,
    n: u64,
    state: State,
}

/// What a method needs to produce a row, derived once from the master seed.
#[derive(Debug, Clone)]
enum State {
    /// The 32-bit `sobol_burley` seed (Sobol' and Saltelli).
    Sobol { seed32: u32 },
    /// The key of a ChaCha8 generator whose stream i gives row or trajectory i (random,
    /// Morris).
    Streams { key: [u8; 32] },
    /// The whole Latin hypercube, row-major n × D.
    Matrix { values: Vec<f64> },
}

impl Sampler {
    /// Checks the options and derives the method's seed from `seed` with the tag
    /// [`Sampler::id`]. `n` is the number of base points (rows for sobol, lhs and random);
    /// Morris ignores it and uses its `trajectories`.
    pub fn new(method: Method, dims: usize, n: u64, seed: u64) -> Result<Self, SampleError> {
        if dims == 0 {
            return Err(SampleError::NoFactors);
        }
        let name = method_name(&method);
        let state = match method {
            Method::Sobol | Method::Saltelli { .. } => {
                let sobol_dims = if matches!(method, Method::Sobol) {
                    dims
                } else {
                    2 * dims
                };
                check_power_of_two(name, n)?;
                check_max(name, n, SOBOL_MAX_POINTS)?;
                if sobol_dims > SOBOL_MAX_DIMS {
                    let max = SOBOL_MAX_DIMS * dims / sobol_dims;
                    return Err(SampleError::TooManyFactors {
                        method: name,
                        dims,
                        max,
                    });
                }
                let key = stats::key(id(&method), seed);
                let seed32 = u32::from_le_bytes([key[0], key[1], key[2], key[3]]);
                State::Sobol { seed32 }
            }
            Method::Random => {
                check_nonzero(name, n)?;
                check_max(name, n, STREAM_MAX_ROWS)?;
                State::Streams {
                    key: stats::key(id(&method), seed),
                }
            }
            Method::Lhs { criterion } => {
                check_nonzero(name, n)?;
                let max = match criterion {
                    LhsCriterion::Classic => LHS_MAX_POINTS,
                    LhsCriterion::Maximin => MAXIMIN_MAX_POINTS,
                };
                check_max(name, n, max)?;
                let rng = stats::chacha(id(&method), seed);
                State::Matrix {
                    values: latin_hypercube(rng, criterion, n as usize, dims),
                }
            }
            Method::Morris {
                trajectories,
                levels,
            } => {
                if trajectories == 0 {
                    return Err(SampleError::NoTrajectories);
                }
                if levels < 2 || levels % 2 != 0 {
                    return Err(SampleError::BadLevels { levels });
                }
                let max = (STREAM_MAX_ROWS / (dims as u64 + 1)).max(1);
                if trajectories > max {
                    return Err(SampleError::TooManyTrajectories {
                        trajectories,
                        dims,
                        max,
                    });
                }
                State::Streams {
                    key: stats::key(id(&method), seed),
                }
            }
        };
        Ok(Self {
            method,
            dims,
            n,
            state,
        })
    }

    /// The method and its options.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Number of factors D (columns).
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The sampler's name and version, also its seed-derivation tag; it belongs in the plan
    /// hash, since a new version may move every point.
    pub fn id(&self) -> &'static str {
        id(&self.method)
    }

    /// Number of base points: n, or the number of Morris trajectories.
    pub fn base_points(&self) -> u64 {
        match self.method {
            Method::Morris { trajectories, .. } => trajectories,
            _ => self.n,
        }
    }

    /// Rows per base point: D + 2 or 2D + 2 for Saltelli, D + 1 for Morris, else 1.
    pub fn rows_per_base_point(&self) -> u64 {
        let d = self.dims as u64;
        match self.method {
            Method::Saltelli {
                second_order: false,
            } => d + 2,
            Method::Saltelli { second_order: true } => 2 * d + 2,
            Method::Morris { .. } => d + 1,
            _ => 1,
        }
    }

    /// Number of rows: N(D+2) or N(2D+2) for Saltelli, r(D+1) for Morris, else N.
    pub fn rows(&self) -> u64 {
        self.base_points() * self.rows_per_base_point()
    }

    /// The base point (Saltelli) or trajectory (Morris) that row `i` belongs to; `i` for the
    /// other methods.
    pub fn base_point_of(&self, i: u64) -> u64 {
        i / self.rows_per_base_point()
    }

    /// The unit-cube point of row `i` (D coordinates in [0, 1]; Morris reaches 1 exactly,
    /// the others stay below 1). Panics if `i >= self.rows()`.
    pub fn row(&self, i: u64) -> Vec<f64> {
        assert!(
            i < self.rows(),
            "row {i} of a design with {} rows",
            self.rows()
        );
        let d = self.dims;
        match (&self.state, self.method) {
            (&State::Sobol { seed32 }, Method::Sobol) => {
                (0..d).map(|c| sobol_coord(i, c, seed32)).collect()
            }
            (&State::Sobol { seed32 }, Method::Saltelli { second_order }) => {
                let per = self.rows_per_base_point();
                let (b, k) = (i / per, (i % per) as usize);
                // Columns 0..D of the 2D-dimensional point are A, D..2D are B.
                let from_b = |c: usize| match k {
                    0 => false,
                    k if k <= d => c == k - 1,
                    k if second_order && k <= 2 * d => c != k - d - 1,
                    _ => true,
                };
                (0..d)
                    .map(|c| sobol_coord(b, if from_b(c) { d + c } else { c }, seed32))
                    .collect()
            }
            (State::Streams { key }, Method::Random) => {
                let mut rng = ChaCha8Rng::from_seed(*key);
                rng.set_stream(i);
                (0..d).map(|_| stats::uniform(&mut rng)).collect()
            }
            (State::Streams { key }, Method::Morris { levels, .. }) => {
                let per = d as u64 + 1;
                let mut rng = ChaCha8Rng::from_seed(*key);
                rng.set_stream(i / per);
                let tr = Trajectory::draw(&mut rng, d, levels);
                tr.row((i % per) as usize, levels)
            }
            (State::Matrix { values }, _) => {
                let start = i as usize * d;
                values[start..start + d].to_vec()
            }
            _ => unreachable!("state built for another method"),
        }
    }
}

/// Maps a unit-cube coordinate to a factor value: `lo + u(hi − lo)`, or log-uniform
/// `lo·(hi/lo)^u` (then 0 < lo < hi, checked by the sweep-file parser). Units are the
/// factor's own.
pub fn to_physical(u: f64, lo: f64, hi: f64, log: bool) -> f64 {
    if log {
        lo * (hi / lo).powf(u)
    } else {
        lo + u * (hi - lo)
    }
}

/// The name and version of a method, used as its BLAKE3 domain tag.
fn id(method: &Method) -> &'static str {
    match method {
        Method::Sobol => "mountsweep.sample.sobol.v1",
        Method::Saltelli { .. } => "mountsweep.sample.saltelli.v1",
        Method::Random => "mountsweep.sample.random.v1",
        Method::Lhs {
            criterion: LhsCriterion::Classic,
        } => "mountsweep.sample.lhs.v1",
        Method::Lhs {
            criterion: LhsCriterion::Maximin,
        } => "mountsweep.sample.lhs-maximin.v1",
        Method::Morris { .. } => "mountsweep.sample.morris.v1",
    }
}

/// The method's name as written in a sweep file, for messages.
fn method_name(method: &Method) -> &'static str {
    match method {
        Method::Sobol => "sobol",
        Method::Saltelli { .. } => "saltelli",
        Method::Random => "random",
        Method::Lhs { .. } => "lhs",
        Method::Morris { .. } => "morris",
    }
}

fn check_nonzero(method: &'static str, n: u64) -> Result<(), SampleError> {
    if n == 0 {
        Err(SampleError::NoPoints { method })
    } else {
        Ok(())
    }
}

fn check_power_of_two(method: &'static str, n: u64) -> Result<(), SampleError> {
    check_nonzero(method, n)?;
    if n.is_power_of_two() {
        return Ok(());
    }
    let below = 1u64 << (63 - n.leading_zeros());
    let above = below.saturating_mul(2);
    Err(SampleError::NotPowerOfTwo {
        method,
        n,
        below,
        above,
    })
}

fn check_max(method: &'static str, n: u64, max: u64) -> Result<(), SampleError> {
    if n > max {
        Err(SampleError::TooManyPoints { method, n, max })
    } else {
        Ok(())
    }
}

/// Coordinate `dim` of Sobol' point `index` (both checked against the crate's limits by
/// `Sampler::new`), widened from the crate's f32 (24 significant bits) to f64.
fn sobol_coord(index: u64, dim: usize, seed32: u32) -> f64 {
    f64::from(sobol_burley::sample(index as u32, dim as u32, seed32))
}

/// Builds a Latin hypercube (row-major n × D): per column a random permutation of the n
/// strata, then a uniform jitter inside each stratum. Maximin draws
/// [`MAXIMIN_CANDIDATES`] such designs, candidate c from stream c, and keeps the first with
/// the largest minimum pairwise Euclidean distance.
fn latin_hypercube(rng: ChaCha8Rng, criterion: LhsCriterion, n: usize, dims: usize) -> Vec<f64> {
    let classic = |stream: u64| {
        let mut rng = rng.clone();
        rng.set_stream(stream);
        let mut values = vec![0.0; n * dims];
        let mut strata: Vec<usize> = (0..n).collect();
        for c in 0..dims {
            stats::shuffle(&mut rng, &mut strata);
            for (r, &s) in strata.iter().enumerate() {
                values[r * dims + c] = (s as f64 + stats::uniform(&mut rng)) / n as f64;
            }
        }
        values
    };
    match criterion {
        LhsCriterion::Classic => classic(0),
        LhsCriterion::Maximin => {
            let mut best = (f64::NEG_INFINITY, Vec::new());
            for c in 0..u64::from(MAXIMIN_CANDIDATES) {
                let values = classic(c);
                let score = min_distance_sq(&values, dims);
                if score > best.0 {
                    best = (score, values);
                }
            }
            best.1
        }
    }
}

/// Smallest squared Euclidean distance between two rows (infinite for a single row).
fn min_distance_sq(values: &[f64], dims: usize) -> f64 {
    let rows: Vec<&[f64]> = values.chunks_exact(dims).collect();
    let mut min = f64::INFINITY;
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            let d2 = a
                .iter()
                .zip(b.iter())
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>();
            min = min.min(d2);
        }
    }
    min
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_rows(s: &Sampler) -> Vec<Vec<f64>> {
        (0..s.rows()).map(|i| s.row(i)).collect()
    }

    const SALTELLI1: Method = Method::Saltelli {
        second_order: false,
    };
    const SALTELLI2: Method = Method::Saltelli { second_order: true };
    const CLASSIC: Method = Method::Lhs {
        criterion: LhsCriterion::Classic,
    };
    const MAXIMIN: Method = Method::Lhs {
        criterion: LhsCriterion::Maximin,
    };

    /// First rows of every sampler for D = 3, n = 8, seed 42, pinned when v1 was written. A
    /// change here moves every design of existing sweeps: bump the sampler's version tag.
    #[test]
    #[rustfmt::skip]
    fn golden_first_rows() {
        let morris = Method::Morris { trajectories: 2, levels: 4 };
        let cases: [(Method, [[f64; 3]; 3]); 6] = [
            (Method::Sobol, [[0.9791284799575806, 0.3549354076385498, 0.030905961990356445],
                             [0.023116230964660645, 0.703479528427124, 0.5513279438018799],
                             [0.5722663402557373, 0.7876272201538086, 0.8486330509185791]]),
            (Method::Random, [[0.6449912176203283, 0.4613759763473959, 0.26256923403826427],
                              [0.4853290214227425, 0.37823658788328074, 0.2794309292663122],
                              [0.9448213097542388, 0.7481472791635994, 0.9221821353935458]]),
            (CLASSIC, [[0.10151808811569261, 0.40033059021506373, 0.40023070047838105],
                       [0.1691708681017431, 0.2957645991158405, 0.9639196720319761],
                       [0.32644141819992656, 0.04601595592825404, 0.8304477401892271]]),
            (MAXIMIN, [[0.7997691103048177, 0.29050235774449706, 0.6236251437130885],
                       [0.3697317143002552, 0.8709292361231087, 0.08496402372663131],
                       [0.09552348054740435, 0.24797595045961174, 0.2752929799519638]]),
            (SALTELLI2, [[0.36703062057495117, 0.4354056119918823, 0.3949131965637207],
                         [0.5821535587310791, 0.4354056119918823, 0.3949131965637207],
                         [0.36703062057495117, 0.7885894775390625, 0.3949131965637207]]),
            (morris, [[1.0, 0.33333333333333337, 0.0],
                      [1.0, 0.33333333333333337, 0.6666666666666666],
                      [1.0, 1.0, 0.6666666666666666]]),
        ];
        for (method, rows) in cases {
            let s = Sampler::new(method, 3, 8, 42).unwrap();
            for (i, want) in rows.iter().enumerate() {
                assert_eq!(s.row(i as u64), want, "{method:?} row {i}");
            }
        }
    }

    #[test]
    fn bad_options_are_errors_with_numbers() {
        let err = Sampler::new(SALTELLI1, 3, 100, 0).unwrap_err();
        assert_eq!(
            err,
            SampleError::NotPowerOfTwo {
                method: "saltelli",
                n: 100,
                below: 64,
                above: 128
            }
        );
        assert!(err.to_string().contains("nearest: 64 or 128"), "{err}");
        assert!(matches!(
            Sampler::new(Method::Sobol, 0, 8, 0),
            Err(SampleError::NoFactors)
        ));
        assert!(matches!(
            Sampler::new(Method::Sobol, 2, 0, 0),
            Err(SampleError::NoPoints { .. })
        ));
        assert!(matches!(
            Sampler::new(Method::Sobol, 2, 1 << 17, 0),
            Err(SampleError::TooManyPoints { max: 65536, .. })
        ));
        assert_eq!(
            Sampler::new(SALTELLI1, 129, 8, 0).unwrap_err(),
            SampleError::TooManyFactors {
                method: "saltelli",
                dims: 129,
                max: 128
            }
        );
        assert!(Sampler::new(SALTELLI1, 128, 8, 0).is_ok());
        assert!(Sampler::new(Method::Sobol, 257, 8, 0).is_err());
        assert!(Sampler::new(MAXIMIN, 2, 5000, 0).is_err());
        for levels in [0, 1, 3, 5] {
            let m = Method::Morris {
                trajectories: 4,
                levels,
            };
            assert_eq!(
                Sampler::new(m, 2, 0, 0).unwrap_err(),
                SampleError::BadLevels { levels }
            );
        }
        let m = Method::Morris {
            trajectories: 0,
            levels: 4,
        };
        assert_eq!(
            Sampler::new(m, 2, 0, 0).unwrap_err(),
            SampleError::NoTrajectories
        );
        // LHS and random take any n.
        assert!(Sampler::new(CLASSIC, 2, 7, 0).is_ok());
        assert!(Sampler::new(Method::Random, 2, 7, 0).is_ok());
    }

    #[test]
    fn row_counts_and_base_points() {
        let s = Sampler::new(SALTELLI1, 3, 16, 1).unwrap();
        assert_eq!(
            (s.rows(), s.base_point_of(4), s.base_point_of(5)),
            (80, 0, 1)
        );
        let s = Sampler::new(SALTELLI2, 3, 16, 1).unwrap();
        assert_eq!(
            (s.rows(), s.base_point_of(7), s.base_point_of(8)),
            (128, 0, 1)
        );
        let s = Sampler::new(
            Method::Morris {
                trajectories: 5,
                levels: 4,
            },
            3,
            999,
            1,
        )
        .unwrap();
        assert_eq!(
            (s.rows(), s.base_point_of(3), s.base_point_of(4)),
            (20, 0, 1)
        );
        let s = Sampler::new(Method::Sobol, 3, 16, 1).unwrap();
        assert_eq!((s.rows(), s.base_point_of(9)), (16, 9));
    }

    #[test]
    fn saltelli_rows_cross_a_and_b_in_salib_order() {
        let d = 4;
        let s = Sampler::new(SALTELLI2, d, 32, 9).unwrap();
        let step = 2 * d + 2;
        for b in 0..32 {
            let r: Vec<Vec<f64>> = (0..step).map(|k| s.row((b * step + k) as u64)).collect();
            let (a, bb) = (&r[0], &r[step - 1]);
            for j in 0..d {
                let (ab, ba) = (&r[1 + j], &r[1 + d + j]);
                for c in 0..d {
                    // AB_j is A with column j from B; BA_j is B with column j from A.
                    assert_eq!(ab[c], if c == j { bb[c] } else { a[c] });
                    assert_eq!(ba[c], if c == j { a[c] } else { bb[c] });
                }
            }
            assert!(
                a.iter().zip(bb).all(|(x, y)| x != y),
                "A and B share a coordinate"
            );
        }
        // Without second order the rows are the same minus the BA block.
        let s1 = Sampler::new(SALTELLI1, d, 32, 9).unwrap();
        for b in 0..32u64 {
            for k in 0..=d as u64 {
                assert_eq!(s1.row(b * (d as u64 + 2) + k), s.row(b * step as u64 + k));
            }
            assert_eq!(
                s1.row(b * (d as u64 + 2) + d as u64 + 1),
                s.row((b + 1) * step as u64 - 1)
            );
        }
    }

    #[test]
    fn raising_n_keeps_earlier_rows() {
        for method in [Method::Sobol, SALTELLI1, SALTELLI2, Method::Random] {
            let small = all_rows(&Sampler::new(method, 3, 256, 5).unwrap());
            let large = all_rows(&Sampler::new(method, 3, 512, 5).unwrap());
            assert_eq!(small[..], large[..small.len()], "{method:?}");
        }
        let m = |trajectories| Method::Morris {
            trajectories,
            levels: 6,
        };
        let small = all_rows(&Sampler::new(m(5), 3, 0, 5).unwrap());
        let large = all_rows(&Sampler::new(m(10), 3, 0, 5).unwrap());
        assert_eq!(small[..], large[..small.len()]);
        // Another seed moves the points.
        let other = all_rows(&Sampler::new(Method::Sobol, 3, 256, 6).unwrap());
        assert_ne!(
            other[0],
            all_rows(&Sampler::new(Method::Sobol, 3, 256, 5).unwrap())[0]
        );
    }

    #[test]
    fn sobol_prefixes_are_stratified() {
        // Every power-of-two prefix of the shuffled, scrambled sequence puts one point in each
        // 1/n slice of every coordinate: the property that makes raising n a refinement.
        let s = Sampler::new(Method::Sobol, 8, 1024, 3).unwrap();
        let rows = all_rows(&s);
        for n in [2usize, 4, 16, 128, 1024] {
            for c in 0..8 {
                let mut seen = vec![false; n];
                for r in &rows[..n] {
                    seen[(r[c] * n as f64) as usize] = true;
                }
                assert!(seen.iter().all(|&x| x), "n = {n}, column {c}");
            }
        }
    }

    #[test]
    fn lhs_has_one_point_per_stratum() {
        for method in [CLASSIC, MAXIMIN] {
            let n = 50;
            let rows = all_rows(&Sampler::new(method, 5, n, 8).unwrap());
            for c in 0..5 {
                let mut strata: Vec<usize> =
                    rows.iter().map(|r| (r[c] * n as f64) as usize).collect();
                strata.sort();
                assert_eq!(
                    strata,
                    (0..n as usize).collect::<Vec<_>>(),
                    "{method:?} column {c}"
                );
            }
        }
        // Maximin keeps the best of its candidates, the first being the classic design.
        let flat = |m| all_rows(&Sampler::new(m, 5, 50, 8).unwrap()).concat();
        assert!(min_distance_sq(&flat(MAXIMIN), 5) > min_distance_sq(&flat(CLASSIC), 5));
    }

    #[test]
    fn random_rows_depend_on_index_only() {
        let a = Sampler::new(Method::Random, 4, 10, 77).unwrap();
        let b = Sampler::new(Method::Random, 4, 1000, 77).unwrap();
        assert_eq!(a.row(9), b.row(9));
        assert_ne!(a.row(8), a.row(9));
        let rows = all_rows(&b);
        let mean = rows.iter().flatten().sum::<f64>() / 4000.0;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }

    #[test]
    fn physical_values() {
        assert_eq!(to_physical(0.0, 0.8e6, 2.0e6, false), 0.8e6);
        assert_eq!(to_physical(0.5, 0.8e6, 2.0e6, false), 1.4e6);
        assert_eq!(to_physical(0.0, 620.0, 62000.0, true), 620.0);
        assert!((to_physical(0.5, 620.0, 62000.0, true) - 6200.0).abs() < 1e-9);
        assert!((to_physical(1.0, 620.0, 62000.0, true) - 62000.0).abs() < 1e-9);
    }
}
