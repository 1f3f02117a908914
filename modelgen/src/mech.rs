//! Generic planar multibody mechanics on the expression store.
//!
//! A [`System`] is a list of generalized coordinates, kinetic-energy terms
//! (translating masses and rotating inertias, positions and angles as
//! expressions of the coordinates) and velocity constraints linear in the
//! rates. From it this module forms the kinetic energy, the Lagrangian mass
//! matrix and bias `M(q)`, `G(q, q̇)`, solves the constraints for the dependent
//! rates (`q̇ = S(q) u`) and projects the dynamics onto the independent speeds
//! `u` (Kane / Lagrange–d'Alembert). Nothing here knows about casters.

use crate::expr::{Ctx, ExprId, Mono, SymId, SymKind};
use crate::handle::{Expr, Scope};
use crate::planar::V2;
use crate::rational::Rational;
use std::collections::{BTreeMap, HashMap};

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
}

/// `v = Σ_k ∂p/∂q_k q̇_k`: the velocity of a point along the coordinates, in the same frame.
pub fn rate_of<'c>(coords: &[Coord], p: V2<Expr<'c>>) -> V2<Expr<'c>> {
    let q: Vec<SymId> = coords.iter().map(|c| c.q).collect();
    p.map(|e| {
        let s = e.scope();
        let v = s.with(|ctx| {
            let qd: Vec<ExprId> = coords.iter().map(|c| ctx.sym(c.qdot)).collect();
            ctx.time_derivative(e.id(), &q, &qd)
        });
        s.of(v)
    })
}

/// One contribution `½ m |v|²` or `½ I ω²` to the kinetic energy.
#[derive(Clone, Debug)]
pub enum KineticTerm {
    /// A point mass at `position` (world frame). `frame_angle` is the yaw of a
    /// frame attached to the body, in which its velocity may be expressed.
    Translation { name: String, mass: ExprId, position: [ExprId; 2], frame_angle: Option<ExprId> },
    /// A rotating inertia about a vertical (or spin) axis with angle `angle`.
    Rotation { name: String, inertia: ExprId, angle: ExprId },
}

impl KineticTerm {
    /// A body of mass `m` at `p_N` (world frame), whose own frame has yaw `frame_angle`.
    pub fn point_mass(name: impl Into<String>, m: Expr, p_N: V2<Expr>, frame_angle: Expr) -> KineticTerm {
        KineticTerm::Translation {
            name: name.into(),
            mass: m.id(),
            position: [p_N.x.id(), p_N.y.id()],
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
    let half = ctx.num(Rational::new(1, 2));
    let mut parts = Vec::new();
    for t in &sys.terms {
        let e = match t {
            KineticTerm::Translation { mass, position, .. } => {
                let vx = sys.rate_of(ctx, position[0]);
                let vy = sys.rate_of(ctx, position[1]);
                let vx2 = ctx.mul(vx, vx);
                let vy2 = ctx.mul(vy, vy);
                let v2 = ctx.add(vx2, vy2);
                ctx.mul(*mass, v2)
            }
            KineticTerm::Rotation { inertia, angle, .. } => {
                let w = sys.rate_of(ctx, *angle);
                let w2 = ctx.mul(w, w);
                ctx.mul(*inertia, w2)
            }
        };
        parts.push(ctx.mul(half, e));
    }
    ctx.sum(parts)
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

/// The reduced dynamics, unexpanded: `M_r = Σ_g K_g b_g b_gᵀ`, `h_r = Σ_g b_g s_g`.
///
/// Rows of the partial velocities (each body's velocity components in its own
/// frame, and angular rates) that are parameter multiples of each other are
/// merged into one group with a composite inertia `K_g`, which is how the
/// projection stays small.
pub struct Projection {
    pub groups: Vec<Group>,
    /// `u_g = b_g · u`, one symbol per group (used by the bias terms).
    pub group_speed: Vec<SymId>,
}

pub struct Group {
    /// Composite inertia `Σ m λ²` (parameters only).
    pub inertia: ExprId,
    /// The direction `b_g` (a row over the independent speeds).
    pub base: Vec<ExprId>,
    /// Generalized bias contribution `s_g = Σ m λ ã`, in rates, group speeds and `q`.
    pub bias: ExprId,
}

/// The parameter-only coefficient of the first state monomial of the first non-zero entry.
fn leading(ctx: &mut Ctx, row: &[ExprId]) -> Option<(usize, Mono, ExprId)> {
    let j = row.iter().position(|&e| !e.is_zero())?;
    let (state, coef) = split_state(ctx, row[j]).into_iter().next()?;
    Some((j, state, coef))
}

/// Splits a polynomial into `state monomial -> parameter-only polynomial`.
pub fn split_state(ctx: &mut Ctx, e: ExprId) -> BTreeMap<Mono, ExprId> {
    let mut parts: BTreeMap<Mono, Vec<(Mono, Rational)>> = BTreeMap::new();
    for (m, c) in ctx.terms(e).clone() {
        let (pm, sm): (Mono, Mono) = m.iter().partition(|&&(a, _)| ctx.atom_is_parametric(a));
        parts.entry(sm).or_default().push((pm, c));
    }
    parts.into_iter().map(|(k, v)| (k, ctx.from_terms(v))).collect()
}

/// Coefficient of state monomial `state` in entry `j` of `row` (parameter polynomial).
fn coef_at(ctx: &mut Ctx, row: &[ExprId], j: usize, state: &Mono) -> ExprId {
    split_state(ctx, row[j]).get(state).copied().unwrap_or(ExprId::ZERO)
}

/// Projects the kinetic terms onto the independent speeds (Kane's method).
/// `s` is from [`solve_constraints`]; the dependent rate symbols stay symbols
/// in the bias terms (their definitions are `S u`).
pub fn project(ctx: &mut Ctx, sys: &System, s: &[Vec<ExprId>]) -> Projection {
    let ind = sys.independent.clone();
    let nu = ind.len();
    let u_syms: Vec<SymId> = ind.iter().map(|&i| sys.coords[i].qdot).collect();
    let u_exprs: Vec<ExprId> = u_syms.iter().map(|&x| ctx.sym(x)).collect();
    // q̇ → S u for the dependent rates.
    let qdot = rates_from_speeds(ctx, sys, s);
    let to_u: HashMap<SymId, ExprId> = sys.dependent().into_iter().map(|j| (sys.coords[j].qdot, qdot[j])).collect();

    // Rows (speed-space covectors) of each term, in its best frame.
    struct TermRows {
        mass: ExprId,
        rows: Vec<Vec<ExprId>>, // 2 for a translation, 1 for a rotation
        frame_rate: Option<ExprId>,
    }
    let mut term_rows = Vec::new();
    for t in &sys.terms {
        match t {
            KineticTerm::Translation { mass, position, frame_angle, .. } => {
                let vx = sys.rate_of(ctx, position[0]);
                let vy = sys.rate_of(ctx, position[1]);
                let vx = ctx.subst(vx, &to_u);
                let vy = ctx.subst(vy, &to_u);
                let world = [vx, vy];
                let mut best = (world, None);
                if let Some(th) = frame_angle {
                    let (c, sn) = (ctx.cos(*th), ctx.sin(*th));
                    let a = ctx.mul(c, vx);
                    let b = ctx.mul(sn, vy);
                    let bx = ctx.add(a, b);
                    let a = ctx.mul(sn, vx);
                    let b = ctx.mul(c, vy);
                    let by = ctx.sub(b, a);
                    let size = |ctx: &Ctx, v: [ExprId; 2]| ctx.n_terms(v[0]) + ctx.n_terms(v[1]);
                    if size(ctx, [bx, by]) < size(ctx, world) {
                        let w = sys.rate_of(ctx, *th);
                        best = ([bx, by], Some(w));
                    }
                }
                let rows = best.0.iter().map(|&v| u_syms.iter().map(|&us| ctx.diff(v, us)).collect()).collect();
                term_rows.push(TermRows { mass: *mass, rows, frame_rate: best.1 });
            }
            KineticTerm::Rotation { inertia, angle, .. } => {
                let w = sys.rate_of(ctx, *angle);
                let w = ctx.subst(w, &to_u);
                let row = u_syms.iter().map(|&us| ctx.diff(w, us)).collect();
                term_rows.push(TermRows { mass: *inertia, rows: vec![row], frame_rate: None });
            }
        }
    }

    // Group the rows: monomial-led rows first, so composite rows find a clean base.
    let mut order: Vec<(usize, usize)> = Vec::new();
    let mut later = Vec::new();
    for (ti, tr) in term_rows.iter().enumerate() {
        for (k, row) in tr.rows.iter().enumerate() {
            match leading(ctx, row) {
                None => {}
                Some((_, _, c)) if is_monomial(ctx, c) => order.push((ti, k)),
                Some(_) => later.push((ti, k)),
            }
        }
    }
    order.extend(later);
    struct Building {
        base: Vec<ExprId>,
        lead: (usize, Mono),
        members: Vec<(usize, usize, ExprId)>, // (term, row, λ)
    }
    let mut groups: Vec<Building> = Vec::new();
    let mut row_group: HashMap<(usize, usize), (usize, ExprId)> = HashMap::new();
    for (ti, k) in order {
        let row = term_rows[ti].rows[k].clone();
        let mut placed = None;
        for (gi, g) in groups.iter().enumerate() {
            let (j, ref st) = g.lead;
            let pb = coef_at(ctx, &g.base, j, st);
            let Some(rb) = ctx.as_const(pb) else { continue };
            if rb.is_zero() {
                continue;
            }
            let pc = coef_at(ctx, &row, j, st);
            if pc.is_zero() {
                continue;
            }
            let lambda = ctx.scale(pc, rb.recip());
            let same = (0..nu).all(|e| {
                let x = ctx.mul(lambda, g.base[e]);
                x == row[e]
            });
            if same {
                placed = Some((gi, lambda));
                break;
            }
        }
        let (gi, lambda) = match placed {
            Some(p) => p,
            None => {
                let (j, st, c) = leading(ctx, &row).expect("non-zero row");
                let (base, lambda) = match ctx.recip(c) {
                    Some(inv) => (row.iter().map(|&x| ctx.mul(x, inv)).collect(), c),
                    None => (row.clone(), ctx.int(1)),
                };
                groups.push(Building { base, lead: (j, st), members: Vec::new() });
                (groups.len() - 1, lambda)
            }
        };
        groups[gi].members.push((ti, k, lambda));
        row_group.insert((ti, k), (gi, lambda));
    }

    // Group speeds u_g = b_g · u.
    let group_speed: Vec<SymId> =
        (0..groups.len()).map(|gi| ctx.symbol(&format!("u_g{gi}"), SymKind::Intermediate)).collect();
    let q = sys.q_syms();
    let qd = sys.qdot_exprs(ctx);

    // Bias of each row: d/dt of its speed at u̇ = 0, plus the frame-rotation term.
    let mut out = Vec::new();
    for g in &groups {
        let mut inertia_parts = Vec::new();
        let mut bias_parts = Vec::new();
        for &(ti, k, lambda) in &g.members {
            let tr = &term_rows[ti];
            let mut nu_k = Vec::new();
            for e in 0..nu {
                nu_k.push(ctx.mul(tr.rows[k][e], u_exprs[e]));
            }
            let speed = ctx.sum(nu_k);
            let mut acc = ctx.time_derivative(speed, &q, &qd);
            if let Some(w) = tr.frame_rate {
                // a^F = v̇^F + ω × v^F: x-row gets −ω v_y, y-row gets +ω v_x.
                let other = 1 - k;
                let v_other = match row_group.get(&(ti, other)) {
                    Some(&(go, lo)) => {
                        let ug = ctx.sym(group_speed[go]);
                        ctx.mul(lo, ug)
                    }
                    None => ExprId::ZERO,
                };
                let wv = ctx.mul(w, v_other);
                acc = if k == 0 { ctx.sub(acc, wv) } else { ctx.add(acc, wv) };
            }
            let ml = ctx.mul(tr.mass, lambda);
            bias_parts.push(ctx.mul(ml, acc));
            inertia_parts.push(ctx.mul(ml, lambda));
        }
        let inertia = ctx.sum(inertia_parts);
        let bias = ctx.sum(bias_parts);
        out.push(Group { inertia, base: g.base.clone(), bias });
    }
    Projection { groups: out, group_speed }
}

/// Definitions `u_g = b_g·u` of the group speeds.
pub fn group_speed_defs(ctx: &mut Ctx, sys: &System, p: &Projection) -> Vec<(SymId, ExprId)> {
    let u: Vec<ExprId> = sys.independent.iter().map(|&i| ctx.sym(sys.coords[i].qdot)).collect();
    p.groups
        .iter()
        .zip(&p.group_speed)
        .map(|(g, &sym)| {
            let parts: Vec<ExprId> = g.base.iter().zip(&u).map(|(&b, &x)| ctx.mul(b, x)).collect();
            (sym, ctx.sum(parts))
        })
        .collect()
}

/// `M_r = SᵀMS` and `h_r = Sᵀ(M Ṡu + G(q, Su))`, fully expanded: the plain
/// projection, used to check [`project`] symbolically and numerically.
pub fn project_plain(
    ctx: &mut Ctx,
    sys: &System,
    m: &[Vec<ExprId>],
    g: &[ExprId],
    s: &[Vec<ExprId>],
) -> (Vec<Vec<ExprId>>, Vec<ExprId>) {
    let n = sys.coords.len();
    let nu = sys.independent.len();
    let qdot = rates_from_speeds(ctx, sys, s);
    let q = sys.q_syms();
    let sdot_u: Vec<ExprId> = qdot.iter().map(|&e| ctx.time_derivative(e, &q, &qdot)).collect();
    let mut sub = HashMap::new();
    for (i, c) in sys.coords.iter().enumerate() {
        sub.insert(c.qdot, qdot[i]);
    }
    let g_sub: Vec<ExprId> = g.iter().map(|&x| ctx.subst(x, &sub)).collect();
    // MS and M Ṡu + G.
    let mut ms = vec![vec![ExprId::ZERO; nu]; n];
    let mut f = vec![ExprId::ZERO; n];
    for i in 0..n {
        for k in 0..nu {
            let parts: Vec<ExprId> = (0..n).map(|j| ctx.mul(m[i][j], s[j][k])).collect();
            ms[i][k] = ctx.sum(parts);
        }
        let parts: Vec<ExprId> = (0..n).map(|j| ctx.mul(m[i][j], sdot_u[j])).collect();
        let mu = ctx.sum(parts);
        f[i] = ctx.add(mu, g_sub[i]);
    }
    let mut mr = vec![vec![ExprId::ZERO; nu]; nu];
    let mut hr = vec![ExprId::ZERO; nu];
    for a in 0..nu {
        for b in 0..nu {
            let parts: Vec<ExprId> = (0..n).map(|i| ctx.mul(s[i][a], ms[i][b])).collect();
            mr[a][b] = ctx.sum(parts);
        }
        let parts: Vec<ExprId> = (0..n).map(|i| ctx.mul(s[i][a], f[i])).collect();
        hr[a] = ctx.sum(parts);
    }
    (mr, hr)
}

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

/// `M_r = Σ_g K_g b_g b_gᵀ` and `h_r = Σ_g b_g s_g` from the grouped projection: the upper
/// triangle formed group by group, then mirrored. Size: the number of independent speeds.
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
    (mr, hr)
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
