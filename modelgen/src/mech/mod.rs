//! Generic planar multibody mechanics on the expression store.
//!
//! A [`System`] is a list of generalized coordinates, kinetic-energy terms
//! (translating masses and rotating inertias, positions and angles as
//! expressions of the coordinates), velocity constraints linear in the
//! rates, and non-conservative generalized forces (one [`GeneralizedForce`] per force law).
//! From it this module forms the kinetic energy, the Lagrangian mass
//! matrix and bias `M(q)`, `G(q, q̇)`, solves the constraints for the dependent
//! rates (`q̇ = S(q) u`) and projects the dynamics onto the independent speeds
//! `u` (Kane / Lagrange–d'Alembert): `M_r u̇ + h_r = Sᵀ(B τ + Q)`. Nothing here knows about
//! casters.
//!
//! Files: this one (coordinates, bodies, constraints, `T`, `M`, `G`, the constraint solve),
//! `force.rs` (the generalized forces and their projection `Sᵀ Q`), `projection.rs` (the
//! projection onto the speeds, grouped and plain), `solve.rs` (the method code over any
//! [`Arith`]: `M_r` and `h_r` assembled, the torque balance, the `M_r` solve).

use crate::expr::{Ctx, ExprId, Mono, SymId, SymKind};
use crate::handle::{Expr, Scope};
use crate::planar::V2;
use crate::rational::Rational;
use std::collections::{BTreeMap, HashMap};

mod force;
mod projection;
mod solve;

pub use force::*;
pub use projection::*;
pub use solve::*;

/// A generalized coordinate and the symbol of its rate.
#[derive(Clone, Debug)]
pub struct Coord {
    pub q: SymId,
    pub qdot: SymId,
}

impl Coord {
    /// The coordinate `name`, with the rate symbol `{name}_dot`.
    pub fn new(s: Scope, name: &str) -> Coord {
        let q = s.symbol(name, SymKind::Coordinate);
        let qdot = s.symbol(&format!("{name}_dot"), SymKind::Rate);
        Coord { q, qdot }
    }

    /// The rate `q̇` as an expression (what a force law such as viscous friction reads).
    pub fn rate<'c>(&self, s: Scope<'c>) -> Expr<'c> {
        s.sym(self.qdot)
    }
}

/// `ė = Σ_k ∂e/∂q_k q̇_k`: the rate of `e` along the coordinates.
pub fn rate<'c>(coords: &[Coord], e: Expr<'c>) -> Expr<'c> {
    let s = e.scope();
    let v = s.with(|ctx| {
        let q: Vec<SymId> = coords.iter().map(|c| c.q).collect();
        let qd: Vec<ExprId> = coords.iter().map(|c| ctx.sym(c.qdot)).collect();
        ctx.time_derivative(e.id(), &q, &qd)
    });
    s.of(v)
}

/// `v = Σ_k ∂p/∂q_k q̇_k`: the velocity of a point along the coordinates, in the same frame.
pub fn rate_of<'c>(coords: &[Coord], p: V2<Expr<'c>>) -> V2<Expr<'c>> {
    p.map(|e| rate(coords, e))
}

/// One contribution `½ m |v|²` or `½ I ω²` to the kinetic energy.
#[derive(Clone, Debug)]
pub enum KineticTerm {
    /// A point mass at `position` (world frame). `frame_angle` is the yaw of a
    /// frame attached to the body, in which its velocity may be expressed.
    Translation { name: String, mass: ExprId, position: V2<ExprId>, frame_angle: Option<ExprId> },
    /// A rotating inertia about a vertical (or spin) axis with angle `angle`.
    Rotation { name: String, inertia: ExprId, angle: ExprId },
}

impl KineticTerm {
    /// A body of mass `m` at `p_N` (world frame), whose own frame has yaw `frame_angle`.
    pub fn point_mass(name: impl Into<String>, m: Expr, p_N: V2<Expr>, frame_angle: Expr) -> KineticTerm {
        KineticTerm::Translation {
            name: name.into(),
            mass: m.id(),
            position: p_N.map(Expr::id),
            frame_angle: Some(frame_angle.id()),
        }
    }

    /// An inertia `i` turning with `angle`.
    pub fn rotor(name: impl Into<String>, i: Expr, angle: Expr) -> KineticTerm {
        KineticTerm::Rotation { name: name.into(), inertia: i.id(), angle: angle.id() }
    }
}

/// A velocity constraint `expr = 0`, linear in the rates.
#[derive(Clone, Debug)]
pub struct Constraint {
    pub name: String,
    pub expr: ExprId,
}

impl Constraint {
    pub fn new(name: impl Into<String>, expr: Expr) -> Constraint {
        Constraint { name: name.into(), expr: expr.id() }
    }
}

pub struct System {
    pub coords: Vec<Coord>,
    pub terms: Vec<KineticTerm>,
    pub constraints: Vec<Constraint>,
    /// The non-conservative generalized forces `Q`, one term per force law (none: the ideal model).
    pub forces: Vec<GeneralizedForce>,
    /// Indices into `coords` of the independent coordinates; their rates are the speeds `u`.
    pub independent: Vec<usize>,
}

impl System {
    pub fn q_syms(&self) -> Vec<SymId> {
        self.coords.iter().map(|c| c.q).collect()
    }

    pub fn qdot_exprs(&self, ctx: &mut Ctx) -> Vec<ExprId> {
        self.coords.iter().map(|c| ctx.sym(c.qdot)).collect()
    }

    pub fn dependent(&self) -> Vec<usize> {
        (0..self.coords.len()).filter(|i| !self.independent.contains(i)).collect()
    }

    /// Time derivative of `e` in terms of the rate symbols.
    pub fn rate_of(&self, ctx: &mut Ctx, e: ExprId) -> ExprId {
        let q = self.q_syms();
        let qd = self.qdot_exprs(ctx);
        ctx.time_derivative(e, &q, &qd)
    }
}

/// `T(q, q̇) = Σ ½ m |ṙ|² + Σ ½ I θ̇²`.
pub fn kinetic_energy(ctx: &mut Ctx, sys: &System) -> ExprId {
    ctx.scoped(|s| {
        let half = s.num(Rational::new(1, 2));
        let parts: Vec<Expr> = sys
            .terms
            .iter()
            .map(|t| match t {
                KineticTerm::Translation { mass, position, .. } => {
                    let v = rate_of(&sys.coords, position.map(|e| s.of(e)));
                    half * (s.of(*mass) * v.dot(v))
                }
                KineticTerm::Rotation { inertia, angle, .. } => {
                    let w = rate(&sys.coords, s.of(*angle));
                    half * (s.of(*inertia) * (w * w))
                }
            })
            .collect();
        s.sum(parts).id()
    })
}

/// `M(q) = ∂²T/∂q̇²`.
pub fn mass_matrix(ctx: &mut Ctx, sys: &System, t: ExprId) -> Vec<Vec<ExprId>> {
    let n = sys.coords.len();
    let mut m = vec![vec![ExprId::ZERO; n]; n];
    for a in 0..n {
        let dta = ctx.diff(t, sys.coords[a].qdot);
        for b in 0..n {
            m[a][b] = ctx.diff(dta, sys.coords[b].qdot);
        }
    }
    m
}

/// `G(q, q̇) = (∂(M q̇)/∂q) q̇ − ∂T/∂q`, i.e. `d/dt(∂T/∂q̇)` at `q̈ = 0` minus `∂T/∂q`.
pub fn bias_forces(ctx: &mut Ctx, sys: &System, t: ExprId) -> Vec<ExprId> {
    sys.coords
        .iter()
        .map(|c| {
            let p = ctx.diff(t, c.qdot);
            let dp = sys.rate_of(ctx, p);
            let dq = ctx.diff(t, c.q);
            ctx.sub(dp, dq)
        })
        .collect()
}

/// True for a single term built of symbols only (exactly invertible).
fn is_monomial(ctx: &Ctx, e: ExprId) -> bool {
    let t = ctx.terms(e);
    t.len() == 1 && t[0].0.iter().all(|&(a, _)| matches!(ctx.atom(a), crate::expr::Atom::Sym(_)))
}

/// Solves the constraints for the dependent rates: returns `S` (rows: all
/// coordinates, columns: independent speeds) with `q̇ = S u`.
pub fn solve_constraints(ctx: &mut Ctx, sys: &System) -> Result<Vec<Vec<ExprId>>, String> {
    let dep = sys.dependent();
    let ind = &sys.independent;
    let nc = sys.constraints.len();
    if nc != dep.len() {
        return Err(format!("{} constraints for {} dependent rates", nc, dep.len()));
    }
    // Augmented rows [A_dep | −A_ind].
    let mut rows: Vec<Vec<ExprId>> = Vec::with_capacity(nc);
    for c in &sys.constraints {
        let mut row = Vec::with_capacity(dep.len() + ind.len());
        for &j in &dep {
            row.push(ctx.diff(c.expr, sys.coords[j].qdot));
        }
        for &j in ind {
            let a = ctx.diff(c.expr, sys.coords[j].qdot);
            row.push(ctx.neg(a));
        }
        rows.push(row);
    }
    // Gauss–Jordan with monomial pivots (exact: no rational functions needed).
    let nd = dep.len();
    let mut used = vec![false; nc];
    let mut pivot_of = vec![0usize; nd];
    for col in 0..nd {
        let pr = (0..nc).find(|&r| !used[r] && !rows[r][col].is_zero() && is_monomial(ctx, rows[r][col])).ok_or_else(
            || {
                format!(
                    "constraints: no invertible pivot for the rate of {}",
                    ctx.sym_info(sys.coords[dep[col]].q).name
                )
            },
        )?;
        used[pr] = true;
        pivot_of[col] = pr;
        let inv = ctx.recip(rows[pr][col]).expect("monomial pivot");
        let prow: Vec<ExprId> = rows[pr].iter().map(|&x| ctx.mul(x, inv)).collect();
        rows[pr] = prow.clone();
        for r in 0..nc {
            if r != pr && !rows[r][col].is_zero() {
                let f = rows[r][col];
                for k in 0..prow.len() {
                    let t = ctx.mul(f, prow[k]);
                    rows[r][k] = ctx.sub(rows[r][k], t);
                }
            }
        }
    }
    let n = sys.coords.len();
    let mut s = vec![vec![ExprId::ZERO; ind.len()]; n];
    for (k, &i) in ind.iter().enumerate() {
        s[i][k] = ctx.int(1);
    }
    for (col, &j) in dep.iter().enumerate() {
        for k in 0..ind.len() {
            s[j][k] = rows[pivot_of[col]][nd + k];
        }
    }
    Ok(s)
}

/// `q̇ = S u`: every coordinate rate as an expression of the independent speeds `u`.
pub fn rates_from_speeds(ctx: &mut Ctx, sys: &System, s: &[Vec<ExprId>]) -> Vec<ExprId> {
    let u: Vec<ExprId> = sys.independent.iter().map(|&i| ctx.sym(sys.coords[i].qdot)).collect();
    s.iter()
        .map(|row| {
            let parts: Vec<ExprId> = row.iter().zip(&u).map(|(&sk, &uk)| ctx.mul(sk, uk)).collect();
            ctx.sum(parts)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain `f64` arithmetic, to run the method code numerically.
    struct F64;

    impl Arith for F64 {
        type V = f64;
        fn add(&mut self, a: f64, b: f64) -> f64 {
            a + b
        }
        fn sub(&mut self, a: f64, b: f64) -> f64 {
            a - b
        }
        fn mul(&mut self, a: f64, b: f64) -> f64 {
            a * b
        }
        fn recip(&mut self, a: f64) -> f64 {
            1.0 / a
        }
    }

    #[test]
    fn ldlt_solves_spd_systems_of_any_size() {
        for n in 1..=6 {
            // M = AᵀA + n I is symmetric positive definite.
            let a: Vec<Vec<f64>> =
                (0..n).map(|i| (0..n).map(|j| ((3 * i + 7 * j) % 5) as f64 - 2.0).collect()).collect();
            let m: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| (0..n).map(|k| a[k][i] * a[k][j]).sum::<f64>() + if i == j { n as f64 } else { 0.0 })
                        .collect()
                })
                .collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let x = solve_ldlt(&mut F64, &m, &b);
            for i in 0..n {
                let r: f64 = (0..n).map(|j| m[i][j] * x[j]).sum::<f64>() - b[i];
                assert!(r.abs() < 1e-12, "n = {n}: residual {r}");
            }
        }
    }
}
