//! Symbolic partial derivatives of the reduced model's terms, the raw material of the exact
//! Jacobians (FMI directional derivatives, Model Exchange).
//!
//! The projection keeps two kinds of intermediate symbols: the dependent rates
//! `θ̇s_i`, `θ̇x_i` (defined as `S(q) ṗ`) and the group speeds `u_g = b_g·ṗ`. A partial
//! derivative with respect to a coordinate or an independent speed must go through them:
//! `de/dv = ∂e/∂v + Σ_s ∂e/∂s · ∂def_s/∂v` (the definitions hold no intermediates). Every
//! partial is an exact polynomial of the expression store, built by the memoised
//! [`Ctx::diff`](crate::expr::Ctx::diff); nothing is approximated.

use crate::expr::{Atom, Ctx, ExprId, SymId};
use crate::model::Model;

/// The partials of one projection group `(K_g, b_g, s_g)`; `K_g` holds parameters only.
pub struct GroupPartials {
    /// `∂b_g,i/∂q_k`, `[i][k]` over the independent speeds `i` and every coordinate `k`.
    pub d_base_dq: Vec<Vec<ExprId>>,
    /// `d s_g/d q_k`.
    pub d_bias_dq: Vec<ExprId>,
    /// `d s_g/d ṗ_k`.
    pub d_bias_dpdot: Vec<ExprId>,
}

/// Everything the Jacobian emitters need, as expressions of `q`, `ṗ` and the parameters
/// (with the intermediate symbols still in place: the emitter binds them to their nodes).
pub struct Partials {
    pub groups: Vec<GroupPartials>,
    /// `∂S_jk/∂q_m` for every coordinate row `j` of `q̇ = S ṗ`: `[j][k][m]`.
    pub d_s_dq: Vec<Vec<Vec<ExprId>>>,
    /// `g_cs` rows `[wheel; steer]` (eq. 7) and their partials `[row][m]`, `[row][k]`.
    pub g_cs: Vec<ExprId>,
    pub d_g_cs_dq: Vec<Vec<ExprId>>,
    pub d_g_cs_dpdot: Vec<Vec<ExprId>>,
    /// `∂(Σ_f Sᵀ Q_f)_i/∂q_m` `[i][m]` and `∂(Σ_f Sᵀ Q_f)_i/∂ṗ_k` `[i][k]`, the generalized
    /// forces' part of `−∂h_r` (empty without forces).
    pub d_force_dq: Vec<Vec<ExprId>>,
    pub d_force_dpdot: Vec<Vec<ExprId>>,
}

impl Model {
    /// Symbols of the generalized coordinates `q`, in state order.
    pub fn coordinate_syms(&self) -> Vec<SymId> {
        self.robot.system.q_syms()
    }

    /// Symbols of the independent speeds `ṗ = (Ẋ, Ẏ, φ̇)`.
    pub fn speed_syms(&self) -> Vec<SymId> {
        let sys = &self.robot.system;
        sys.independent.iter().map(|&i| sys.coords[i].qdot).collect()
    }

    /// `de/dv` through the intermediate symbols (dependent rates, group speeds).
    pub fn total_partial(&mut self, e: ExprId, v: SymId) -> ExprId {
        let mut parts = vec![self.ctx.diff(e, v)];
        let intermediates: Vec<(SymId, ExprId)> =
            self.dependent_rates.iter().chain(&self.group_speeds).copied().collect();
        for (s, def) in intermediates {
            if !self.ctx.depends_on(e, s) || !self.ctx.depends_on(def, v) {
                continue;
            }
            let de_ds = self.ctx.diff(e, s);
            let ddef = self.ctx.diff(def, v);
            parts.push(self.ctx.mul(de_ds, ddef));
        }
        self.ctx.sum(parts)
    }

    /// Which physical parameters (in the description's order) any of
    /// `exprs` depends on, with the intermediates expanded.
    pub fn parameter_dependencies(&mut self, exprs: &[ExprId]) -> Vec<bool> {
        let syms: Vec<SymId> = self.robot.params.iter().map(|&(_, s)| s).collect();
        let expanded: Vec<ExprId> = exprs.iter().map(|&e| self.expand_intermediates(e)).collect();
        syms.iter().map(|&s| expanded.iter().any(|&e| self.ctx.depends_on(e, s))).collect()
    }

    /// The partials of the projection groups, of `S` and of `g_cs`.
    pub fn partials(&mut self) -> Partials {
        let q = self.coordinate_syms();
        let u = self.speed_syms();
        let groups: Vec<(Vec<ExprId>, ExprId)> = self.proj.groups.iter().map(|g| (g.base.clone(), g.bias)).collect();
        let groups = groups
            .into_iter()
            .map(|(base, bias)| GroupPartials {
                d_base_dq: base.iter().map(|&b| q.iter().map(|&qk| self.total_partial(b, qk)).collect()).collect(),
                d_bias_dq: q.iter().map(|&qk| self.total_partial(bias, qk)).collect(),
                d_bias_dpdot: u.iter().map(|&uk| self.total_partial(bias, uk)).collect(),
            })
            .collect();
        let s = self.s.clone();
        let d_s_dq = s
            .iter()
            .map(|row| row.iter().map(|&e| q.iter().map(|&qm| self.ctx.diff(e, qm)).collect()).collect())
            .collect();
        let g_cs = self.g_cs_rows();
        let d_g_cs_dq = g_cs.iter().map(|&e| q.iter().map(|&qm| self.total_partial(e, qm)).collect()).collect();
        let d_g_cs_dpdot = g_cs.iter().map(|&e| u.iter().map(|&uk| self.total_partial(e, uk)).collect()).collect();
        let (d_force_dq, d_force_dpdot) = self.force_partials();
        Partials { groups, d_s_dq, g_cs, d_g_cs_dq, d_g_cs_dpdot, d_force_dq, d_force_dpdot }
    }

    /// The partials of `Σ_f Sᵀ Q_f` in `q` and `ṗ` (none without forces).
    fn force_partials(&mut self) -> (Vec<Vec<ExprId>>, Vec<Vec<ExprId>>) {
        if self.proj.forces.is_empty() {
            return (Vec::new(), Vec::new());
        }
        let (q, u) = (self.coordinate_syms(), self.speed_syms());
        let total: Vec<ExprId> = (0..u.len())
            .map(|i| {
                let parts: Vec<ExprId> = self.proj.forces.iter().map(|f| f.components[i]).collect();
                self.ctx.sum(parts)
            })
            .collect();
        let d_dq = total.iter().map(|&e| q.iter().map(|&qm| self.total_partial(e, qm)).collect()).collect();
        let d_du = total.iter().map(|&e| u.iter().map(|&uk| self.total_partial(e, uk)).collect()).collect();
        (d_dq, d_du)
    }
}

/// `e` with every `sin`/`cos` of an argument `a·s + rest` expanded by the angle-sum rules into
/// `sin(a·s)`, `cos(a·s)` times `sin`/`cos(rest)`, so that the `s² + c² = 1` rule can see
/// through rotations: an expression invariant in `s` then no longer contains `s`.
pub fn expand_angle(ctx: &mut Ctx, e: ExprId, s: SymId) -> ExprId {
    let terms = ctx.terms(e).clone();
    let mut parts = Vec::with_capacity(terms.len());
    for (m, c) in terms {
        let mut t = ctx.num(c);
        for (a, k) in m {
            if let Atom::Rsqrt(u) = ctx.atom(a) {
                let u2 = expand_angle(ctx, u, s);
                let f = ctx.rsqrt_pow(u2, k);
                t = ctx.mul(t, f);
                continue;
            }
            let base = match ctx.atom(a) {
                Atom::Sym(x) => ctx.sym(x),
                Atom::Sin(u) | Atom::Cos(u) if ctx.depends_on(u, s) => {
                    let coef = ctx.diff(u, s);
                    let se = ctx.sym(s);
                    let lin = ctx.mul(coef, se);
                    let rest = ctx.sub(u, lin);
                    let (sa, ca) = (ctx.sin(lin), ctx.cos(lin));
                    let (sr, cr) = (ctx.sin(rest), ctx.cos(rest));
                    if matches!(ctx.atom(a), Atom::Sin(_)) {
                        let x = ctx.mul(sa, cr);
                        let y = ctx.mul(ca, sr);
                        ctx.add(x, y)
                    } else {
                        let x = ctx.mul(ca, cr);
                        let y = ctx.mul(sa, sr);
                        ctx.sub(x, y)
                    }
                }
                Atom::Sin(u) => ctx.sin(u),
                Atom::Cos(u) => ctx.cos(u),
                Atom::Rsqrt(_) => unreachable!("handled above"),
            };
            let f = if k >= 0 {
                ctx.pow(base, k as u32)
            } else {
                let inv = ctx.recip(base).expect("monomial denominators only");
                ctx.pow(inv, (-k) as u32)
            };
            t = ctx.mul(t, f);
        }
        parts.push(t);
    }
    ctx.sum(parts)
}

impl Model {
    /// Which coordinates `det J_inx` really depends on: for three casters the determinant formed
    /// symbolically, each coordinate's rotations expanded (it does not depend on the yaw: a
    /// rotation has determinant 1); otherwise the coordinates of the entries of `J_inx`.
    pub fn det_j_inx_dependencies(&mut self) -> Vec<bool> {
        let tx = self.robot.theta_x.clone();
        let q = self.coordinate_syms();
        if tx.len() != 3 {
            return q
                .iter()
                .map(|&s| tx.iter().any(|&r| self.s[r].iter().any(|&e| self.ctx.depends_on(e, s))))
                .collect();
        }
        let j: Vec<Vec<ExprId>> = tx.iter().map(|&r| self.s[r].clone()).collect();
        let c = &mut self.ctx;
        let minor = |c: &mut Ctx, a: usize, b: usize, r1: usize, r2: usize| {
            let x = c.mul(j[r1][a], j[r2][b]);
            let y = c.mul(j[r1][b], j[r2][a]);
            c.sub(x, y)
        };
        let m0 = minor(c, 1, 2, 1, 2);
        let m1 = minor(c, 0, 2, 1, 2);
        let m2 = minor(c, 0, 1, 1, 2);
        let t0 = c.mul(j[0][0], m0);
        let t1 = c.mul(j[0][1], m1);
        let t2 = c.mul(j[0][2], m2);
        let d = c.sub(t0, t1);
        let det = c.add(d, t2);
        q.iter()
            .map(|&s| {
                let ex = expand_angle(&mut self.ctx, det, s);
                self.ctx.depends_on(ex, s)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn det_j_inx_is_invariant_to_translation_yaw_and_wheel_angles() {
        let (desc, _) = crate::description::Description::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../robots/c3p.toml"
        )))
        .unwrap();
        let mut m = crate::model::Model::derive(&desc).unwrap();
        let deps = m.det_j_inx_dependencies();
        println!("{deps:?}");
        assert_eq!(deps, vec![false, false, false, true, true, true, false, false, false]);
    }
}
