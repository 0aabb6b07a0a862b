//! LU decomposition with partial pivoting of a small fixed-size matrix, on the stack.
//! (nalgebra's `LU` needs typenum bounds on a generic `Const<N>`; for the 4 × 4 iteration
//! matrix this is the whole of what is needed.)

use nalgebra::{SMatrix, SVector};

/// The factors in rows: `lu[i]` is row i of L (below the diagonal, unit diagonal implied) and
/// of U (on and above it), rows in pivot order. Plain arrays let the compiler see every bound,
/// so the loops over the fixed size unroll without index checks, and a row swap is a swap of
/// two arrays.
pub struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factorises `a`; `None` if it is singular to working precision.
    pub fn new(m: SMatrix<f64, N, N>) -> Option<Self> {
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
        for k in 0..N {
            let mut piv = k;
            for i in k + 1..N {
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
            for row in a.iter_mut().skip(k + 1) {
                let l = row[k] * inv;
                row[k] = l;
                for (x, p) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *x -= l * p;
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// Solves `A x = b`.
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut x = [0.0; N];
        for i in 0..N {
            let mut s = b[self.perm[i]];
            for (l, xj) in self.lu[i][..i].iter().zip(&x[..i]) {
                s -= l * xj;
            }
            x[i] = s;
        }
        for i in (0..N).rev() {
            let mut s = x[i];
            for (u, xj) in self.lu[i][i + 1..].iter().zip(&x[i + 1..]) {
                s -= u * xj;
            }
            x[i] = s / self.lu[i][i];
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
        let lu = Lu::new(a).expect("regular");
        let got = lu.solve(&(a * x));
        assert!((got - x).norm() < 1e-12, "{got}");
        assert!(Lu::new(Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0)).is_none());
    }
}
