//! The projection of the dynamics onto the independent speeds: grouped ([`Projection`], what
//! the generator emits) and plain (`SᵀMS`, the check).

use super::*;

/// The reduced dynamics, unexpanded: `M_r = Σ_g K_g b_g b_gᵀ`, `h_r = Σ_g b_g s_g − Σ_f Sᵀ Q_f`.
///
/// Rows of the partial velocities (each body's velocity components in its own
/// frame, and angular rates) that are parameter multiples of each other are
/// merged into one group with a composite inertia `K_g`, which is how the
/// projection stays small.
pub struct Projection {
    pub groups: Vec<Group>,
    /// `u_g = b_g · u`, one symbol per group (used by the bias terms).
    pub group_speed: Vec<SymId>,
    /// The generalized forces, `Sᵀ Q` each: `h_r` is the bias net of them.
    pub forces: Vec<ReducedForce>,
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

/// Projects the kinetic terms onto the independent speeds (Kane's method), and the
/// generalized forces (`Sᵀ Q`, [`project_force`]).
/// `s` is from [`solve_constraints`]; the dependent rate symbols stay symbols
/// in the bias terms (their definitions are `S u`).
pub fn project(ctx: &mut Ctx, sys: &System, s: &[Vec<ExprId>]) -> Projection {
    let speeds = Speeds::new(ctx, sys, s);
    let term_rows = partial_velocity_rows(ctx, sys, &speeds);
    let (groups, row_group) = group_rows(ctx, &term_rows, speeds.u_syms.len());
    let group_speed: Vec<SymId> =
        (0..groups.len()).map(|gi| ctx.symbol(&format!("u_g{gi}"), SymKind::Intermediate)).collect();
    let bias = GroupBias { term_rows: &term_rows, row_group: &row_group, group_speed: &group_speed };
    let groups = groups.iter().map(|g| bias.group(ctx, sys, g, &speeds.u_exprs)).collect();
    let forces = sys.forces.iter().map(|f| project_force(ctx, f, s)).collect();
    Projection { groups, group_speed, forces }
}

/// The independent speeds `u` and the substitution `q̇_dep → S u`.
struct Speeds {
    u_syms: Vec<SymId>,
    u_exprs: Vec<ExprId>,
    to_u: HashMap<SymId, ExprId>,
}

impl Speeds {
    fn new(ctx: &mut Ctx, sys: &System, s: &[Vec<ExprId>]) -> Speeds {
        let u_syms: Vec<SymId> = sys.independent.iter().map(|&i| sys.coords[i].qdot).collect();
        let u_exprs: Vec<ExprId> = u_syms.iter().map(|&x| ctx.sym(x)).collect();
        let qdot = rates_from_speeds(ctx, sys, s);
        let to_u = sys.dependent().into_iter().map(|j| (sys.coords[j].qdot, qdot[j])).collect();
        Speeds { u_syms, u_exprs, to_u }
    }
}

/// The rows (speed-space covectors, `∂v/∂u`) of one kinetic term, in its best frame.
struct TermRows {
    mass: ExprId,
    /// 2 for a translation, 1 for a rotation.
    rows: Vec<Vec<ExprId>>,
    /// The rate of the body frame the rows are in, if not the world frame.
    frame_rate: Option<ExprId>,
}

/// The partial velocities of every kinetic term: a translation's velocity in the world frame
/// or in its body frame F, whichever has fewer terms; a rotation's rate.
fn partial_velocity_rows(ctx: &mut Ctx, sys: &System, speeds: &Speeds) -> Vec<TermRows> {
    let coords = &sys.coords;
    ctx.scoped(|sc| {
        let rows_of = |v: Expr| speeds.u_syms.iter().map(|&u| v.diff(u).id()).collect::<Vec<ExprId>>();
        sys.terms
            .iter()
            .map(|t| match t {
                KineticTerm::Translation { mass, position, frame_angle, .. } => {
                    let v_N = rate_of(coords, position.map(|e| sc.of(e))).map(|e| e.subst(&speeds.to_u));
                    let mut best = (v_N, None);
                    if let Some(th) = frame_angle {
                        let a_F = V2::unit(sc.of(*th));
                        let v_F = V2::new(v_N.dot(a_F), v_N.dot(a_F.perp()));
                        let size = |v: V2<Expr>| sc.with(|c| c.n_terms(v.x.id()) + c.n_terms(v.y.id()));
                        if size(v_F) < size(v_N) {
                            best = (v_F, Some(rate(coords, sc.of(*th)).id()));
                        }
                    }
                    let rows = vec![rows_of(best.0.x), rows_of(best.0.y)];
                    TermRows { mass: *mass, rows, frame_rate: best.1 }
                }
                KineticTerm::Rotation { inertia, angle, .. } => {
                    let w = rate(coords, sc.of(*angle)).subst(&speeds.to_u);
                    TermRows { mass: *inertia, rows: vec![rows_of(w)], frame_rate: None }
                }
            })
            .collect()
    })
}

/// A group being built: its direction, the state monomial its lead coefficient sits on, and
/// its member rows `(term, row, λ)` with `row = λ b`.
struct Building {
    base: Vec<ExprId>,
    lead: (usize, Mono),
    members: Vec<(usize, usize, ExprId)>,
}

/// Which group each row `(term, row)` joined, with its multiple `λ`.
type RowGroups = HashMap<(usize, usize), (usize, ExprId)>;

/// Groups the rows that are parameter multiples of each other: monomial-led rows first, so
/// composite rows find a clean base.
fn group_rows(ctx: &mut Ctx, term_rows: &[TermRows], nu: usize) -> (Vec<Building>, RowGroups) {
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
    let mut groups: Vec<Building> = Vec::new();
    let mut row_group = RowGroups::new();
    for (ti, k) in order {
        let row = &term_rows[ti].rows[k];
        let (gi, lambda) = match find_group(ctx, &groups, row, nu) {
            Some(p) => p,
            None => {
                let (j, st, c) = leading(ctx, row).expect("non-zero row");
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
    (groups, row_group)
}

/// The first group whose direction `row` is a parameter multiple `λ` of: `(group, λ)`.
fn find_group(ctx: &mut Ctx, groups: &[Building], row: &[ExprId], nu: usize) -> Option<(usize, ExprId)> {
    for (gi, g) in groups.iter().enumerate() {
        let (j, ref st) = g.lead;
        let pb = coef_at(ctx, &g.base, j, st);
        let Some(rb) = ctx.as_const(pb) else { continue };
        if rb.is_zero() {
            continue;
        }
        let pc = coef_at(ctx, row, j, st);
        if pc.is_zero() {
            continue;
        }
        let lambda = ctx.scale(pc, rb.recip());
        if (0..nu).all(|e| ctx.mul(lambda, g.base[e]) == row[e]) {
            return Some((gi, lambda));
        }
    }
    None
}

/// What forms the inertia and bias of a group: the rows, their groups and the group speeds.
struct GroupBias<'a> {
    term_rows: &'a [TermRows],
    row_group: &'a RowGroups,
    group_speed: &'a [SymId],
}

impl GroupBias<'_> {
    /// `K_g = Σ m λ²` and `s_g = Σ m λ ã`, the bias `ã` of each member row: d/dt of its speed at
    /// `u̇ = 0`, plus the frame-rotation term.
    fn group(&self, ctx: &mut Ctx, sys: &System, g: &Building, u: &[ExprId]) -> Group {
        let coords = &sys.coords;
        let (inertia, bias) = ctx.scoped(|sc| {
            let mut inertia_parts = Vec::new();
            let mut bias_parts = Vec::new();
            for &(ti, k, lambda) in &g.members {
                let tr = &self.term_rows[ti];
                let speed = sc.sum(tr.rows[k].iter().zip(u).map(|(&r, &u)| sc.of(r) * sc.of(u)));
                let mut acc = rate(coords, speed);
                if let Some(w) = tr.frame_rate {
                    // a^F = v̇^F + ω × v^F: x-row gets −ω v_y, y-row gets +ω v_x.
                    let v_other = match self.row_group.get(&(ti, 1 - k)) {
                        Some(&(go, lo)) => sc.of(lo) * sc.sym(self.group_speed[go]),
                        None => sc.int(0),
                    };
                    let wv = sc.of(w) * v_other;
                    acc = if k == 0 { acc - wv } else { acc + wv };
                }
                let (lambda, ml) = (sc.of(lambda), sc.of(tr.mass) * sc.of(lambda));
                bias_parts.push(ml * acc);
                inertia_parts.push(ml * lambda);
            }
            (sc.sum(inertia_parts).id(), sc.sum(bias_parts).id())
        });
        Group { inertia, base: g.base.clone(), bias }
    }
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

/// `M_r = SᵀMS` and `h_r = Sᵀ(M Ṡu + G(q, Su) − Q(q, Su))`, fully expanded: the plain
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
        for force in &sys.forces {
            let q_i = ctx.subst(force.components[i], &sub);
            f[i] = ctx.sub(f[i], q_i);
        }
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
