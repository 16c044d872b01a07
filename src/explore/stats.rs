//! Small statistics and seeded random numbers shared by the samplers and the sensitivity
//! estimators: seeded ChaCha8 streams keyed by BLAKE3, unbiased integers and uniforms,
//! means and variances, percentiles, the normal quantile, and the bootstrap options.
//!
//! Every random stream here is a pure function of a domain tag and a u64 seed, so results
//! do not depend on threads, call order elsewhere, or the platform.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Options of a seeded bootstrap over base points (Sobol') or trajectories (Morris).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bootstrap {
    /// Number of resamples (default: 1000; at least 2, since the spread is a sample sd).
    pub resamples: usize,
    /// Confidence level of the intervals, in (0, 1) (default: 0.95).
    pub conf_level: f64,
    /// Seed of the resampling stream (default: 0; 0 is a seed like any other).
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Self {
            resamples: 1000,
            conf_level: 0.95,
            seed: 0,
        }
    }
}

impl Bootstrap {
    /// SALib's half-width multiplier z = Φ⁻¹(0.5 + conf_level/2) (1.959964 for 0.95).
    pub fn z(&self) -> f64 {
        norm_ppf(0.5 + self.conf_level / 2.0)
    }

    /// The lower and upper percentiles (in [0, 1]) of the percentile interval,
    /// (1 − conf_level)/2 and (1 + conf_level)/2: 0.025 and 0.975 by default.
    pub fn percentiles(&self) -> [f64; 2] {
        [(1.0 - self.conf_level) / 2.0, (1.0 + self.conf_level) / 2.0]
    }

    /// Whether the options can be used: at least 2 resamples and a level inside (0, 1).
    pub fn is_valid(&self) -> bool {
        self.resamples >= 2 && self.conf_level > 0.0 && self.conf_level < 1.0
    }
}

/// A ChaCha8 generator keyed by BLAKE3's key derivation of `seed` under the domain `tag`
/// (e.g. "mountsweep.sample.lhs.v1"), so that two uses of one master seed never share a
/// stream. Callers pick a sub-stream with `set_stream` where rows must be independent.
pub fn chacha(tag: &str, seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::from_seed(key(tag, seed))
}

/// The 32-byte ChaCha8 key behind [`chacha`]: BLAKE3 `derive_key(tag, seed as 8 LE bytes)`.
pub fn key(tag: &str, seed: u64) -> [u8; 32] {
    blake3::derive_key(tag, &seed.to_le_bytes())
}

/// A uniform double in [0, 1) from the top 53 bits of one 64-bit word.
pub fn uniform(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// An unbiased integer in 0..n (n ≥ 1), by Lemire's multiply-and-reject.
pub fn below(rng: &mut impl Rng, n: u64) -> u64 {
    assert!(n >= 1, "below(0) has no values");
    let mut m = u128::from(rng.next_u64()) * u128::from(n);
    if (m as u64) < n {
        // Reject the few low products that would make some values more likely.
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (m >> 64) as u64
}

/// Fisher–Yates shuffle, from the last element down (each ordering equally likely).
pub fn shuffle<T>(rng: &mut impl Rng, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = below(rng, i as u64 + 1) as usize;
        items.swap(i, j);
    }
}

/// Arithmetic mean (NaN for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Variance with `ddof` degrees of freedom removed, two-pass as numpy computes it:
/// Σ(x − x̄)²/(n − ddof). ddof 0 is the population variance, 1 the sample variance.
pub fn variance(x: &[f64], ddof: usize) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - ddof as f64)
}

/// The q-th quantile (q in [0, 1]) with numpy's default linear interpolation between order
/// statistics. Sorts `x` in place; NaNs sort last.
pub fn percentile(x: &mut [f64], q: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (x.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(x.len() - 1);
    let t = pos - lo as f64;
    x[lo] + (x[hi] - x[lo]) * t
}

/// The standard normal quantile Φ⁻¹(p) for p in (0, 1), by Wichura's algorithm AS 241
/// (PPND16, relative error about 1e-16), so z matches scipy's `norm.ppf` to rounding.
// The coefficients are Wichura's published ones, kept digit for digit.
#[allow(clippy::excessive_precision)]
pub fn norm_ppf(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return match p {
            0.0 => f64::NEG_INFINITY,
            1.0 => f64::INFINITY,
            _ => f64::NAN,
        };
    }
    fn poly(c: &[f64; 8], r: f64) -> f64 {
        c.iter().rev().fold(0.0, |acc, &k| acc * r + k)
    }
    const A: [f64; 8] = [
        3.387_132_872_796_366_608,
        133.141_667_891_784_377_45,
        1_971.590_950_306_551_442_7,
        13_731.693_765_509_461_125,
        45_921.953_931_549_871_457,
        67_265.770_927_008_700_853,
        33_430.575_583_588_128_105,
        2_509.080_928_730_122_672_7,
    ];
    const B: [f64; 8] = [
        1.0,
        42.313_330_701_600_911_252,
        687.187_007_492_057_908_3,
        5_394.196_021_424_751_107_7,
        21_213.794_301_586_595_867,
        39_307.895_800_092_710_61,
        28_729.085_735_721_942_674,
        5_226.495_278_852_545_925,
    ];
    const C: [f64; 8] = [
        1.423_437_110_749_683_577_34,
        4.630_337_846_156_545_295_9,
        5.769_497_221_460_691_405_5,
        3.647_848_324_763_204_605_04,
        1.270_458_252_452_368_382_58,
        0.241_780_725_177_450_611_77,
        0.022_723_844_989_269_184_583_3,
        7.745_450_142_783_414_076_4e-4,
    ];
    const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_758_821_87,
        1.676_384_830_183_803_849_4,
        0.689_767_334_985_100_004_55,
        0.148_103_976_427_480_074_59,
        0.015_198_666_563_616_457_196_6,
        5.475_938_084_995_344_946e-4,
        1.050_750_071_644_416_843_24e-9,
    ];
    const E: [f64; 8] = [
        6.657_904_643_501_103_777_2,
        5.463_784_911_164_114_369_9,
        1.784_826_539_917_291_335_8,
        0.296_560_571_828_504_891_23,
        0.026_532_189_526_576_123_093,
        0.001_242_660_947_388_078_438_6,
        2.711_555_568_743_487_578_15e-5,
        2.010_334_399_292_288_132_65e-7,
    ];
    const F: [f64; 8] = [
        1.0,
        0.599_832_206_555_887_937_69,
        0.136_929_880_922_735_805_31,
        0.014_875_361_290_850_614_852_5,
        7.868_691_311_456_132_591e-4,
        1.846_318_317_510_054_681_8e-5,
        1.421_511_758_316_445_888_7e-7,
        2.044_263_103_389_939_785_64e-15,
    ];
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180_625 - q * q;
        return q * poly(&A, r) / poly(&B, r);
    }
    let r = if q < 0.0 { p } else { 1.0 - p };
    let r = (-r.ln()).sqrt();
    let x = if r <= 5.0 {
        poly(&C, r - 1.6) / poly(&D, r - 1.6)
    } else {
        poly(&E, r - 5.0) / poly(&F, r - 5.0)
    };
    if q < 0.0 { -x } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_ppf_matches_scipy() {
        // Values printed by scipy 1.17.1 `norm.ppf`.
        let cases = [
            (0.975, 1.959963984540054),
            (0.995, 2.5758293035489004),
            (0.95, 1.6448536269514722),
            (0.6, 0.2533471031357997),
            (1e-10, -6.361340902404056),
            (0.02, -2.053748910631823),
            (0.99999, 4.264890793923841),
        ];
        for (p, z) in cases {
            let got = norm_ppf(p);
            assert!((got - z).abs() <= 4e-15 * z.abs(), "p = {p}: {got} vs {z}");
        }
        assert_eq!(norm_ppf(0.5), 0.0);
    }

    #[test]
    fn below_is_in_range_and_covers_it() {
        let mut rng = chacha("test", 1);
        let mut seen = [0u32; 7];
        for _ in 0..7000 {
            seen[below(&mut rng, 7) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| (850..1150).contains(&c)), "{seen:?}");
    }

    #[test]
    fn percentile_interpolates_like_numpy() {
        // numpy.percentile([1, 2, 3, 4], [25, 50, 97.5]) = 1.75, 2.5, 3.925
        let mut x = [4.0, 1.0, 3.0, 2.0];
        assert!((percentile(&mut x, 0.25) - 1.75).abs() < 1e-15);
        assert!((percentile(&mut x, 0.5) - 2.5).abs() < 1e-15);
        assert!((percentile(&mut x, 0.975) - 3.925).abs() < 1e-15);
    }

    #[test]
    fn variance_ddof() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(variance(&x, 0), 1.25);
        assert!((variance(&x, 1) - 5.0 / 3.0).abs() < 1e-15);
    }
}
