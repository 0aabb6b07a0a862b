//! LU decomposition with partial pivoting of a small fixed-size matrix, on the stack.
//! (nalgebra's `LU` needs typenum bounds on a generic `Const<N>`; for the 4 × 4 iteration
//! matrix this is the whole of what is needed.)

use nalgebra::{SMatrix, SVector};

/// The factors in rows: `lu[i]` is row i of L (below the diagonal, unit diagonal implied) and
/// of U (on and above it), rows in pivot order. Plain arrays let the compiler see every bound,
/// so the loops over the fixed size unroll without index checks, and a row swap is a swap of
/// two arrays.
pub(crate) struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    perm: [usize; N],
    /// The leading block factorised; past it the matrix is diagonal.
    n: usize,
    /// For a band factorisation, its lower bandwidth and the upper one of U (with the fill
    /// that pivoting makes); `perm[k]` is then the row swapped with row k at step k.
    band: Option<(usize, usize)>,
}

impl<const N: usize> Lu<N> {
    /// The factors of the identity: a workspace for [`Self::refactor_banded`].
    pub(crate) fn identity() -> Self {
        let mut lu = [[0.0; N]; N];
        for (i, row) in lu.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        Self {
            lu,
            perm,
            n: N,
            band: None,
        }
    }

    /// Factorises `shift·I − jac` in place as a band matrix of `lower` and `upper` bandwidths
    /// in its leading `n × n` block, with partial pivoting within the band (LAPACK's `dgbtf2`:
    /// the multipliers stay where they were computed, the row swaps are replayed on the
    /// right-hand side); past the block the matrix is its diagonal. Only the band, with the
    /// room pivoting fills, and the padding's diagonal are read and written: nothing of size
    /// N × N is built, copied or cleared, and a workspace from an earlier factorisation gives
    /// the same factors as a fresh one. `false` if it is singular.
    pub(crate) fn refactor_banded(
        &mut self,
        jac: &SMatrix<f64, N, N>,
        shift: f64,
        n: usize,
        lower: usize,
        upper: usize,
    ) -> bool {
        let n = n.min(N);
        let width = lower + upper + 1;
        let a = &mut self.lu;
        for (i, row) in a.iter_mut().enumerate().take(n) {
            let first = i.saturating_sub(lower);
            let band_end = (i + upper + 1).min(n);
            for (j, x) in row.iter_mut().enumerate().take(band_end).skip(first) {
                let d = if i == j { shift } else { 0.0 };
                *x = d - jac[(i, j)];
            }
            // The fill that row swaps can bring: zero, as in the full matrix.
            for x in row
                .iter_mut()
                .take((i + lower + upper + 1).min(n))
                .skip(band_end)
            {
                *x = 0.0;
            }
        }
        for (i, row) in a.iter_mut().enumerate().skip(n) {
            row[i] = shift - jac[(i, i)];
        }
        for k in 0..n {
            let last = (k + lower).min(n - 1);
            let mut piv = k;
            for i in k + 1..=last {
                if a[i][k].abs() > a[piv][k].abs() {
                    piv = i;
                }
            }
            if a[piv][k] == 0.0 || !a[piv][k].is_finite() {
                return false;
            }
            self.perm[k] = piv;
            let end = (k + width).min(n);
            if piv != k {
                let (upper_rows, lower_rows) = a.split_at_mut(piv);
                upper_rows[k][k..end].swap_with_slice(&mut lower_rows[0][k..end]);
            }
            let pivot_row = a[k];
            let inv = 1.0 / pivot_row[k];
            for row in a[k + 1..=last].iter_mut() {
                let l = row[k] * inv;
                row[k] = l;
                for (x, p) in row[k + 1..end].iter_mut().zip(&pivot_row[k + 1..end]) {
                    *x -= l * p;
                }
            }
        }
        for (i, row) in a.iter().enumerate().skip(n) {
            if row[i] == 0.0 || !row[i].is_finite() {
                return false;
            }
        }
        self.n = n;
        self.band = Some((lower, width));
        true
    }

    /// Factorises the leading `n × n` block of `m`, whose other rows and columns are zero but
    /// for the diagonal (a system padded to a fixed size); `None` if it is singular.
    #[inline(always)]
    pub fn leading(m: SMatrix<f64, N, N>, n: usize) -> Option<Self> {
        let n = n.min(N);
        let mut a = [[0.0; N]; N];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = m[(i, j)];
            }
        }
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let mut piv = k;
            for i in k + 1..n {
                if a[i][k].abs() > a[piv][k].abs() {
                    piv = i;
                }
            }
            if a[piv][k] == 0.0 || !a[piv][k].is_finite() {
                return None;
            }
            if piv != k {
                a.swap(piv, k);
                perm.swap(piv, k);
            }
            let pivot_row = a[k];
            let inv = 1.0 / pivot_row[k];
            for row in a[k + 1..n].iter_mut() {
                let l = row[k] * inv;
                row[k] = l;
                for (x, p) in row[k + 1..n].iter_mut().zip(&pivot_row[k + 1..n]) {
                    *x -= l * p;
                }
            }
        }
        for (i, row) in a.iter().enumerate().skip(n) {
            if row[i] == 0.0 || !row[i].is_finite() {
                return None;
            }
        }
        Some(Self {
            lu: a,
            perm,
            n,
            band: None,
        })
    }

    /// Solves `A x = b`.
    #[inline(always)]
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        if let Some((lower, width)) = self.band {
            return self.solve_banded(b, lower, width);
        }
        // The full size with its bound known at compile time (unrolled for the drive's 4 × 4).
        if self.n == N {
            self.solve_leading(b, N)
        } else {
            self.solve_leading(b, self.n)
        }
    }

    fn solve_banded(&self, b: &SVector<f64, N>, lower: usize, width: usize) -> SVector<f64, N> {
        let n = self.n;
        let mut x = [0.0; N];
        x[..n].copy_from_slice(&b.as_slice()[..n]);
        for k in 0..n {
            x.swap(k, self.perm[k]);
            let xk = x[k];
            let last = (k + lower).min(n - 1);
            for (xi, row) in x[k + 1..=last].iter_mut().zip(&self.lu[k + 1..=last]) {
                *xi -= row[k] * xk;
            }
        }
        for i in (0..n).rev() {
            let end = (i + width).min(n);
            let mut s = x[i];
            for (u, xj) in self.lu[i][i + 1..end].iter().zip(&x[i + 1..end]) {
                s -= u * xj;
            }
            x[i] = s / self.lu[i][i];
        }
        for i in n..N {
            x[i] = b[i] / self.lu[i][i];
        }
        SVector::from(x)
    }

    #[inline(always)]
    fn solve_leading(&self, b: &SVector<f64, N>, n: usize) -> SVector<f64, N> {
        let mut x = [0.0; N];
        for i in 0..n {
            let mut s = b[self.perm[i]];
            for (l, xj) in self.lu[i][..i].iter().zip(&x[..i]) {
                s -= l * xj;
            }
            x[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for (u, xj) in self.lu[i][i + 1..n].iter().zip(&x[i + 1..n]) {
                s -= u * xj;
            }
            x[i] = s / self.lu[i][i];
        }
        for i in n..N {
            x[i] = b[i] / self.lu[i][i];
        }
        SVector::from(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solves_a_pivoting_system() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 4.0, -1.0, 3.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let lu = Lu::leading(a, 3).expect("regular");
        let got = lu.solve(&(a * x));
        assert!((got - x).norm() < 1e-12, "{got}");
        assert!(
            Lu::leading(Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0), 3).is_none()
        );
    }

    /// A system padded to a fixed size: the leading block is solved as itself, the padding by
    /// its diagonal, and the answer is the unpadded system's.
    #[test]
    fn solves_the_leading_block_of_a_padded_system() {
        let small = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 4.0, -1.0, 3.0);
        let mut padded = nalgebra::Matrix4::<f64>::zeros();
        padded.fixed_view_mut::<3, 3>(0, 0).copy_from(&small);
        padded[(3, 3)] = 4.0;
        let x = nalgebra::Vector4::new(1.0, -2.0, 0.5, 0.0);
        let b = padded * x;
        let got = Lu::leading(padded, 3).expect("regular").solve(&b);
        assert!((got - x).norm() < 1e-12, "{got}");
        let direct = Lu::leading(small, 3)
            .expect("regular")
            .solve(&b.fixed_rows::<3>(0).into());
        assert!((got.fixed_rows::<3>(0) - direct).norm() < 1e-15);
    }

    /// A tridiagonal system that needs pivoting, padded: the band factorisation gives what the
    /// full one gives.
    #[test]
    fn a_band_factorisation_solves_what_the_full_one_does() {
        let mut m = nalgebra::SMatrix::<f64, 8, 8>::zeros();
        let n = 6;
        for i in 0..n {
            m[(i, i)] = if i % 2 == 0 { 1e-3 } else { 3.0 };
            if i + 1 < n {
                m[(i, i + 1)] = 2.0 + i as f64;
                m[(i + 1, i)] = -1.5 + 0.1 * i as f64;
            }
        }
        m[(6, 6)] = 2.0;
        m[(7, 7)] = 5.0;
        let b =
            nalgebra::SVector::<f64, 8>::from_fn(|i, _| if i < n { 1.0 + i as f64 } else { 0.0 });
        let mut fresh = Lu::identity();
        assert!(fresh.refactor_banded(&(-m), 0.0, n, 1, 1));
        let band = fresh.solve(&b);
        let full = Lu::leading(m, n).expect("regular").solve(&b);
        assert!(
            (band - full).norm() < 1e-12 * full.norm(),
            "{band} against {full}"
        );
        assert!((m * band - b).norm() < 1e-12 * b.norm());
        // A workspace that held other factors (a full matrix, other pivots) first: the same
        // factors to the bit.
        let mut used = Lu::identity();
        let other = nalgebra::SMatrix::<f64, 8, 8>::from_fn(|i, j| 1.0 + (i * 8 + j) as f64 % 7.0);
        assert!(used.refactor_banded(&other, 50.0, n, 1, 1));
        assert!(used.refactor_banded(&(-m), 0.0, n, 1, 1));
        assert_eq!(used.solve(&b), band);
        // The shift is the iteration matrix's: shift·I − J.
        let mut shifted = Lu::identity();
        assert!(shifted.refactor_banded(&(nalgebra::SMatrix::identity() * 2.0 - m), 2.0, n, 1, 1));
        assert!((shifted.solve(&b) - band).norm() < 1e-12 * band.norm());
        let singular = nalgebra::SMatrix::<f64, 8, 8>::zeros();
        assert!(!Lu::identity().refactor_banded(&singular, 0.0, n, 1, 1));
    }
}
