//! LU decomposition with partial pivoting of a small fixed-size matrix, on the stack.
//! (nalgebra's `LU` needs typenum bounds on a generic `Const<N>`; for the 4 × 4 iteration
//! matrix this is the whole of what is needed.) It can factorise a leading block only, for a
//! system that uses fewer components than it is sized for.

use nalgebra::{SMatrix, SVector};

pub struct Lu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
    /// The factorised leading block is `n × n`.
    n: usize,
}

impl<const N: usize> Lu<N> {
    /// Factorises `a`; `None` if it is singular to working precision.
    #[cfg(test)]
    pub fn new(a: SMatrix<f64, N, N>) -> Option<Self> {
        Self::leading(a, N)
    }

    /// Factorises the leading `n × n` block of `a` (the rest is ignored; solutions are zero
    /// there); `None` if it is singular to working precision.
    pub fn leading(mut a: SMatrix<f64, N, N>, n: usize) -> Option<Self> {
        let n = n.min(N);
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let mut piv = k;
            for i in k + 1..n {
                if a[(i, k)].abs() > a[(piv, k)].abs() {
                    piv = i;
                }
            }
            if a[(piv, k)] == 0.0 || !a[(piv, k)].is_finite() {
                return None;
            }
            if piv != k {
                a.swap_rows(piv, k);
                perm.swap(piv, k);
            }
            let inv = 1.0 / a[(k, k)];
            for i in k + 1..n {
                let l = a[(i, k)] * inv;
                a[(i, k)] = l;
                for j in k + 1..n {
                    a[(i, j)] -= l * a[(k, j)];
                }
            }
        }
        Some(Self { lu: a, perm, n })
    }

    /// Solves `A x = b` (on the leading block: `x` is zero past it).
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let n = self.n;
        let mut x = SVector::<f64, N>::zeros();
        for i in 0..n {
            let mut s = b[self.perm[i]];
            for j in 0..i {
                s -= self.lu[(i, j)] * x[j];
            }
            x[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for j in i + 1..n {
                s -= self.lu[(i, j)] * x[j];
            }
            x[i] = s / self.lu[(i, i)];
        }
        x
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

    /// The leading block alone: the same solution as the smaller system, zero past it.
    #[test]
    fn solves_a_leading_block() {
        let a = Matrix3::new(0.0, 2.0, 9.0, 1.0, 1.0, 9.0, 9.0, 9.0, 0.0);
        let lu = Lu::leading(a, 2).expect("regular block");
        let got = lu.solve(&Vector3::new(4.0, 3.0, 7.0));
        assert_eq!(got, Vector3::new(1.0, 2.0, 0.0));
    }
}
