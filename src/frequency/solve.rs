//! The 6×6 complex linear solve of the harmonic response: Gaussian elimination with partial
//! pivoting, on the stack (six unknowns do not need a factorisation kept or a library).

use super::Complex;

/// Why a system could not be solved: a pivot vanished against the matrix's largest entry, at
/// an undamped resonance or for a powertrain that is free to move in some direction.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "the dynamic stiffness matrix is singular (pivot {pivot:e} in column {column} against a \
     largest entry of {scale:e}): an undamped resonance, or a direction no mount holds"
)]
pub struct Singular {
    /// The column (0–5) whose pivot vanished.
    pub column: usize,
    /// Its modulus.
    pub pivot: f64,
    /// The largest modulus in the matrix.
    pub scale: f64,
}

/// A pivot at or below this fraction of the matrix's largest entry counts as zero.
const PIVOT_FLOOR: f64 = 1e-13;

/// x with A x = b for the 6×6 complex `a`, by Gaussian elimination with partial pivoting (the
/// row of the largest modulus in each column).
pub fn solve6(mut a: [[Complex; 6]; 6], mut b: [Complex; 6]) -> Result<[Complex; 6], Singular> {
    let scale = a.iter().flatten().map(|z| z.norm()).fold(0.0, f64::max);
    for col in 0..6 {
        let (pivot_row, pivot) = (col..6)
            .map(|r| (r, a[r][col].norm()))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .expect("rows remain below the diagonal");
        // A NaN pivot (a non-finite matrix) is as unusable as a vanishing one.
        if pivot.is_nan() || pivot <= PIVOT_FLOOR * scale {
            return Err(Singular {
                column: col,
                pivot,
                scale,
            });
        }
        a.swap(col, pivot_row);
        b.swap(col, pivot_row);
        for r in col + 1..6 {
            let factor = a[r][col] / a[col][col];
            if factor == Complex::new(0.0, 0.0) {
                continue;
            }
            for c in col..6 {
                let above = a[col][c];
                a[r][c] -= factor * above;
            }
            let above = b[col];
            b[r] -= factor * above;
        }
    }
    let mut x = [Complex::new(0.0, 0.0); 6];
    for r in (0..6).rev() {
        let mut sum = b[r];
        for c in r + 1..6 {
            sum -= a[r][c] * x[c];
        }
        x[r] = sum / a[r][r];
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex {
        Complex::new(re, im)
    }

    /// A x for a known x, solved back, on a matrix that needs row swaps (a zero first pivot).
    #[test]
    fn solves_back_a_known_solution_through_row_swaps() {
        let mut a = [[c(0.0, 0.0); 6]; 6];
        for r in 0..6 {
            for col in 0..6 {
                let (i, j) = (r as f64, col as f64);
                a[r][col] = c(
                    (1.3 * i - 0.7 * j).sin() + if r == col { 3.0 } else { 0.0 },
                    0.2 * (i * j).cos(),
                );
            }
        }
        a[0][0] = c(0.0, 0.0);
        let x: [Complex; 6] = std::array::from_fn(|k| c(k as f64 - 2.5, 0.5 * k as f64));
        let b: [Complex; 6] = std::array::from_fn(|r| (0..6).map(|k| a[r][k] * x[k]).sum());
        let got = solve6(a, b).expect("regular");
        for k in 0..6 {
            assert!(
                (got[k] - x[k]).norm() < 1e-12,
                "{k}: {} vs {}",
                got[k],
                x[k]
            );
        }
    }

    #[test]
    fn a_singular_matrix_is_an_error_not_infinities() {
        let mut a = [[c(0.0, 0.0); 6]; 6];
        for k in 0..5 {
            a[k][k] = c(1.0, 1.0);
        }
        let e = solve6(a, [c(1.0, 0.0); 6]).unwrap_err();
        assert_eq!(e.column, 5);
    }
}
