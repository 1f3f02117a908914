//! The method code over any [`Arith`] (symbolic expressions, the emission graph, `f64`): `M_r`
//! and `h_r` assembled from the groups, `J_inxᵀ τ − h_r`, and the solve `M_r p̈ = b`.

use super::*;

/// The arithmetic the equation-forming methods below are written in, over values `V` of some
/// algebra: symbolic expressions ([`Ctx`]) or the printer's emission graph. Each method is one
/// operation, so running a method on the emission graph unrolls it into straight-line code.
pub trait Arith {
    type V: Copy;
    fn add(&mut self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(&mut self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(&mut self, a: Self::V, b: Self::V) -> Self::V;
    fn recip(&mut self, a: Self::V) -> Self::V;
    /// `Σ xs` (non-empty) as a balanced tree: depth log₂ n, not n, for the emitted code's
    /// dependency chains.
    fn sum(&mut self, xs: &[Self::V]) -> Self::V {
        match xs.len() {
            0 => panic!("sum of no terms"),
            1 => xs[0],
            n => {
                let a = self.sum(&xs[..n / 2]);
                let b = self.sum(&xs[n / 2..]);
                self.add(a, b)
            }
        }
    }
}

/// An [`Arith`] that also has a value for every symbolic expression (and a zero).
pub trait Algebra: Arith {
    fn zero(&mut self) -> Self::V;
    /// The value of expression `e` (the lowering of `e`, for the printer).
    fn expr(&mut self, e: ExprId) -> Self::V;
}

impl Arith for Ctx {
    type V = ExprId;
    fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        Ctx::add(self, a, b)
    }
    fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        Ctx::sub(self, a, b)
    }
    fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        Ctx::mul(self, a, b)
    }
    /// Exact for monomials only (the engine has no rational functions); panics otherwise.
    fn recip(&mut self, a: ExprId) -> ExprId {
        Ctx::recip(self, a).expect("symbolic reciprocal of a monomial")
    }
}

impl Algebra for Ctx {
    fn zero(&mut self) -> ExprId {
        ExprId::ZERO
    }
    fn expr(&mut self, e: ExprId) -> ExprId {
        e
    }
}

/// `M_r = Σ_g K_g b_g b_gᵀ` and `h_r = Σ_g b_g s_g − Σ_f Sᵀ Q_f` from the grouped projection:
/// the upper triangle formed group by group, then mirrored; the forces subtracted last. Size:
/// the number of independent speeds.
pub fn reduced_dynamics<A: Algebra>(a: &mut A, proj: &Projection) -> (Vec<Vec<A::V>>, Vec<A::V>) {
    let nu = proj.groups.first().map_or(0, |g| g.base.len());
    let mut mr_terms = vec![vec![Vec::new(); nu]; nu];
    let mut hr_terms = vec![Vec::new(); nu];
    for g in &proj.groups {
        let k = a.expr(g.inertia);
        let b: Vec<A::V> = g.base.iter().map(|&e| a.expr(e)).collect();
        let s = a.expr(g.bias);
        for j in 0..nu {
            let kb = a.mul(k, b[j]);
            for i in 0..=j {
                let t = a.mul(b[i], kb);
                mr_terms[i][j].push(t);
            }
            let t = a.mul(b[j], s);
            hr_terms[j].push(t);
        }
    }
    // each sum over the groups as a balanced tree ([`Arith::sum`])
    let zero = a.zero();
    let mut mr = vec![vec![zero; nu]; nu];
    for j in 0..nu {
        for i in 0..=j {
            mr[i][j] = a.sum(&mr_terms[i][j]);
            mr[j][i] = mr[i][j];
        }
    }
    let hr = hr_terms.iter().map(|t| a.sum(t)).collect();
    (mr, net_of_forces(a, proj, hr))
}

/// `h_r − Σ_f (Sᵀ Q_f)`: the bias net of the generalized forces (unchanged without any).
fn net_of_forces<A: Algebra>(a: &mut A, proj: &Projection, hr: Vec<A::V>) -> Vec<A::V> {
    hr.into_iter()
        .enumerate()
        .map(|(j, h)| {
            let q: Vec<A::V> =
                proj.forces.iter().map(|f| f.components[j]).filter(|e| !e.is_zero()).map(|e| a.expr(e)).collect();
            if q.is_empty() {
                return h;
            }
            let q = a.sum(&q);
            a.sub(h, q)
        })
        .collect()
}

/// `J_inxᵀ τ − h_r` (the right-hand side of `M_r p̈ = J_inxᵀ τ − h_r`), `jx` one row per wheel:
/// `h_r`, the last of the terms to be known, is subtracted last.
pub fn torque_balance<A: Arith>(a: &mut A, jx: &[Vec<A::V>], tau: &[A::V], hr: &[A::V]) -> Vec<A::V> {
    (0..hr.len())
        .map(|k| {
            let terms: Vec<A::V> = jx.iter().zip(tau).map(|(row, &t)| a.mul(row[k], t)).collect();
            let s = a.sum(&terms);
            a.sub(s, hr[k])
        })
        .collect()
}

/// `x = M⁻¹ b` for symmetric positive definite `M`: by the adjugate for 3×3, `x = (adj M / det
/// M) b`: the six cofactors are independent and there is one division, so the chain of dependent
/// operations is much shorter than an unrolled `LDLᵀ`'s (three divisions one after the other),
/// which is what the time of `rhs` follows; `M_r` is well conditioned (its eigenvalues are at
/// least the platform's mass and inertia), so the two agree to rounding. Other sizes:
/// [`solve_ldlt`].
pub fn solve_spd<A: Arith>(a: &mut A, m: &[Vec<A::V>], b: &[A::V]) -> Vec<A::V> {
    if b.len() != 3 {
        return solve_ldlt(a, m, b);
    }
    let cofactor = |a: &mut A, (i, j): (usize, usize), (k, l): (usize, usize)| {
        let x = a.mul(m[i][j], m[k][l]);
        let y = a.mul(m[i][l], m[k][j]);
        a.sub(x, y)
    };
    // adj(M)[r][c] = C[c][r] = C[r][c] (M symmetric), C[r][c] from the minors of rows ≠ r.
    let c00 = cofactor(a, (1, 1), (2, 2));
    let c01 = cofactor(a, (1, 2), (2, 0));
    let c02 = cofactor(a, (1, 0), (2, 1));
    let c11 = cofactor(a, (0, 0), (2, 2));
    let c12 = cofactor(a, (0, 2), (1, 0));
    let c22 = cofactor(a, (0, 0), (1, 1));
    let adj = [[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]];
    let dot = |a: &mut A, u: &[A::V; 3], v: &[A::V]| {
        let t0 = a.mul(u[0], v[0]);
        let t1 = a.mul(u[1], v[1]);
        let t2 = a.mul(u[2], v[2]);
        let s = a.add(t0, t1);
        a.add(s, t2)
    };
    let m0 = [m[0][0], m[0][1], m[0][2]];
    let det = dot(a, &m0, &adj[0]);
    let inv_det = a.recip(det);
    // M⁻¹ = adj(M)/det M, ready before b (the bias comes last): x = M⁻¹ b.
    let inv = adj.map(|row| row.map(|c| a.mul(c, inv_det)));
    inv.iter().map(|row| dot(a, row, b)).collect()
}

/// `x = M⁻¹ b` for symmetric positive definite `M` by `LDLᵀ` (reads the lower triangle), any size:
/// `c_ij = m_ij − Σ_{k<j} l_ik c_jk`, `d_j = m_jj − Σ_{k<j} l_jk c_jk`, `l_ij = c_ij / d_j`; then
/// `L y = b` forward and `D Lᵀ x = y` backward. One reciprocal per pivot.
pub fn solve_ldlt<A: Arith>(a: &mut A, m: &[Vec<A::V>], b: &[A::V]) -> Vec<A::V> {
    let n = b.len();
    let (mut c, mut l) = (vec![Vec::new(); n], vec![Vec::new(); n]);
    let mut inv = Vec::with_capacity(n);
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            let t = a.mul(l[j][k], c[j][k]);
            d = a.sub(d, t);
        }
        inv.push(a.recip(d));
        for i in j + 1..n {
            let mut cij = m[i][j];
            for k in 0..j {
                let t = a.mul(l[i][k], c[j][k]);
                cij = a.sub(cij, t);
            }
            c[i].push(cij);
            let lij = a.mul(cij, inv[j]);
            l[i].push(lij);
        }
    }
    let mut y = b.to_vec();
    for i in 1..n {
        for k in 0..i {
            let t = a.mul(l[i][k], y[k]);
            y[i] = a.sub(y[i], t);
        }
    }
    let mut x = y.clone();
    for i in (0..n).rev() {
        x[i] = a.mul(y[i], inv[i]);
        for k in i + 1..n {
            let t = a.mul(l[k][i], x[k]);
            x[i] = a.sub(x[i], t);
        }
    }
    x
}
