//! The projection of the dynamics onto the independent speeds: grouped ([`Projection`], what
//! the generator emits) and plain (`SᵀMS`, the check).

use super::*;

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
