//! Small dense linear algebra for the runtime, on `nalgebra`'s fixed-size (stack, const-generic)
//! matrices: Cholesky for the symmetric positive definite matrices (M_r, the DLS matrix, AᵀA),
//! the determinant, and matrix–vector helpers. The generated code stays dependency-free and
//! works on row-major `[[f64; C]; R]` arrays; these functions take and return such arrays and
//! convert at the boundary (nalgebra stores column-major; the conversion is a copy the optimiser
//! folds into the surrounding loops).

use nalgebra::{SMatrix, SVector};

/// Row-major array → nalgebra matrix.
#[inline]
pub fn to_na<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| a[i][j])
}

/// nalgebra matrix → row-major array.
#[inline]
pub fn from_na<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> [[f64; C]; R] {
    let mut a = [[0.0; C]; R];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m[(i, j)];
        }
    }
    a
}

/// `y = A x` for an R×C matrix.
#[inline]
pub fn mat_vec<const R: usize, const C: usize>(a: &[[f64; C]; R], x: &[f64; C]) -> [f64; R] {
    (to_na(a) * SVector::from(*x)).into()
}

/// `y = Aᵀ x` for an R×C matrix.
#[inline]
pub fn mat_t_vec<const R: usize, const C: usize>(a: &[[f64; C]; R], x: &[f64; R]) -> [f64; C] {
    to_na(a).tr_mul(&SVector::from(*x)).into()
}

#[inline]
pub fn dot<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    SVector::from(*a).dot(&SVector::from(*b))
}

/// Cholesky factorisation A = L Lᵀ of an SPD matrix (`nalgebra::Cholesky`).
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const K: usize> {
    c: nalgebra::Cholesky<f64, nalgebra::Const<K>>,
}

impl<const K: usize> Cholesky<K> {
    /// Factorises `a` (only the lower triangle is read). `None` unless every pivot is positive
    /// and finite.
    #[inline]
    pub fn new(a: &[[f64; K]; K]) -> Option<Self> {
        Self::from_na(to_na(a))
    }

    /// The same from a nalgebra matrix.
    #[inline]
    pub fn from_na(a: SMatrix<f64, K, K>) -> Option<Self> {
        // nalgebra refuses a pivot that is not > 0 (so also NaN); an infinite one it would keep.
        let c = nalgebra::Cholesky::new(a)?;
        c.l_dirty().diagonal().iter().all(|d| d.is_finite()).then_some(Self { c })
    }

    /// Solves A x = b.
    #[inline]
    pub fn solve(&self, b: &[f64; K]) -> [f64; K] {
        self.c.solve(&SVector::from(*b)).into()
    }

    /// Solves A X = B for the C columns of B.
    #[inline]
    pub fn solve_na<const C: usize>(&self, b: &SMatrix<f64, K, C>) -> SMatrix<f64, K, C> {
        self.c.solve(b)
    }
}

/// Determinant (nalgebra: closed form up to 3×3, LU with partial pivoting above).
#[inline]
pub fn det<const K: usize>(a: &[[f64; K]; K]) -> f64
where
    nalgebra::Const<K>: nalgebra::DimMin<nalgebra::Const<K>, Output = nalgebra::Const<K>>,
{
    to_na(a).determinant()
}

/// Gram matrix `Aᵀ A` (C×C) of an R×C matrix.
#[inline]
pub fn gram<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> [[f64; C]; C] {
    let m = to_na(a);
    from_na(&m.tr_mul(&m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        let a = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let x = [1.0, -2.0, 0.5];
        let b = mat_vec(&a, &x);
        let sol = Cholesky::new(&a).unwrap().solve(&b);
        for k in 0..3 {
            assert!((sol[k] - x[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        assert!(Cholesky::new(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
        assert!(Cholesky::new(&[[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
    }

    #[test]
    fn determinant_with_pivoting() {
        let a = [[0.0, 2.0, 1.0], [1.0, 0.0, 0.0], [3.0, 1.0, 4.0]];
        // expansion along row 2: det = -1 * (2*4 - 1*1) = -7
        assert!((det(&a) + 7.0).abs() < 1e-14);
        assert_eq!(det(&[[1.0, 2.0], [2.0, 4.0]]), 0.0);
    }

    #[test]
    fn determinant_of_larger_matrices_and_round_trip() {
        let a = [[2.0, 0.0, 0.0, 1.0], [0.0, 3.0, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [1.0, 0.0, 0.0, 2.0]];
        // block structure: det = 3 * 4 * (2*2 - 1*1) = 36
        assert!((det(&a) - 36.0).abs() < 1e-12);
        assert_eq!(from_na(&to_na(&a)), a);
        assert!(Cholesky::new(&[[f64::INFINITY, 0.0], [0.0, 1.0]]).is_none());
    }

    #[test]
    fn transpose_product() {
        let a = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]];
        assert_eq!(mat_t_vec(&a, &[1.0, 0.0, 1.0]), [6.0, 8.0]);
        assert_eq!(gram(&a), [[35.0, 44.0], [44.0, 56.0]]);
    }
}
