//! Small dense linear algebra over fixed-size arrays (const generics), enough for the runtime:
//! Cholesky for the symmetric positive definite matrices (M_r, the DLS matrix, AᵀA), an LU
//! determinant, and matrix–vector helpers. Row-major `[[f64; C]; R]`.

/// `y = A x` for an R×C matrix.
pub fn mat_vec<const R: usize, const C: usize>(a: &[[f64; C]; R], x: &[f64; C]) -> [f64; R] {
    let mut y = [0.0; R];
    for (yi, row) in y.iter_mut().zip(a) {
        *yi = dot(row, x);
    }
    y
}

/// `y = Aᵀ x` for an R×C matrix.
pub fn mat_t_vec<const R: usize, const C: usize>(a: &[[f64; C]; R], x: &[f64; R]) -> [f64; C] {
    let mut y = [0.0; C];
    for (row, &xi) in a.iter().zip(x) {
        for (yj, &aij) in y.iter_mut().zip(row) {
            *yj += aij * xi;
        }
    }
    y
}

pub fn dot<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Lower-triangular Cholesky factor L of an SPD matrix, A = L Lᵀ.
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const K: usize> {
    l: [[f64; K]; K],
}

impl<const K: usize> Cholesky<K> {
    /// Factorises `a` (only the lower triangle is read). `None` unless every pivot is positive
    /// and finite.
    pub fn new(a: &[[f64; K]; K]) -> Option<Self> {
        let mut l = [[0.0; K]; K];
        for j in 0..K {
            let mut s = a[j][j];
            for k in 0..j {
                s -= l[j][k] * l[j][k];
            }
            if !(s > 0.0 && s.is_finite()) {
                return None;
            }
            let ljj = s.sqrt();
            l[j][j] = ljj;
            for i in j + 1..K {
                let mut s = a[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s / ljj;
            }
        }
        Some(Self { l })
    }

    /// Solves A x = b.
    pub fn solve(&self, b: &[f64; K]) -> [f64; K] {
        let l = &self.l;
        let mut y = [0.0; K];
        for i in 0..K {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [0.0; K];
        for i in (0..K).rev() {
            let mut s = y[i];
            for k in i + 1..K {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
        x
    }
}

/// Determinant by LU with partial pivoting.
pub fn det<const K: usize>(a: &[[f64; K]; K]) -> f64 {
    let mut m = *a;
    let mut d = 1.0;
    for c in 0..K {
        let mut p = c;
        for r in c + 1..K {
            if m[r][c].abs() > m[p][c].abs() {
                p = r;
            }
        }
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            d = -d;
        }
        d *= m[c][c];
        for r in c + 1..K {
            let f = m[r][c] / m[c][c];
            for k in c..K {
                m[r][k] -= f * m[c][k];
            }
        }
    }
    d
}

/// Gram matrix `Aᵀ A` (C×C) of an R×C matrix.
pub fn gram<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> [[f64; C]; C] {
    let mut g = [[0.0; C]; C];
    for row in a {
        for i in 0..C {
            for j in 0..C {
                g[i][j] += row[i] * row[j];
            }
        }
    }
    g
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
    fn transpose_product() {
        let a = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]];
        assert_eq!(mat_t_vec(&a, &[1.0, 0.0, 1.0]), [6.0, 8.0]);
        assert_eq!(gram(&a), [[35.0, 44.0], [44.0, 56.0]]);
    }
}
