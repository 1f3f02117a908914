//! The caster platform of a robot description, written like the mechanics
//! (c3p-model.md §1; the same model as `tests/reference/dynamics_sympy.py`).
//!
//! Frames (Drake monograms: `p_NH` is the position of H in N): world N, platform P at
//! `p_NP = (X, Y)` with yaw φ, steering link L of caster i with yaw `β_i = φ + θs_i`, axle
//! `a_L = (cos β, sin β)`, rolling direction `w_L = a_L` turned by +90°. Hip H on the platform at
//! hip angle α_i, wheel centre C trailing the hip by d (above the contact point), link centre of
//! mass Lo at `e_l·d` behind the hip. The wheel spins by θx_i about its axle.
//!
//! Two models from one description ([`Variant`]): the ideal one of §1–§8 and the real one of
//! §10 (platform centre of mass at `p_PG = (x_G, y_G)`, the steering and axle friction and the
//! rolling resistance as generalized forces). The ideal one is the real one with the §10
//! parameters at their defaults; the FMU evaluates it then, bit for bit as before §10.

use crate::contact::WheelContact;
use crate::description::{Contact, Description, Param};
use crate::expr::{Ctx, ExprId, SymId, SymKind};
use crate::handle::{Expr, Scope};
use crate::mech::{rate_of, Constraint, Coord, GeneralizedForce, KineticTerm, System};
use crate::planar::V2;
use crate::rational::Rational;
use crate::scalar::Scalar;
use std::collections::BTreeMap;

/// The lengths the kinematics reads.
pub struct Geometry<S> {
    pub h: S,
    pub d: S,
    pub r: S,
    pub e_l: S,
}

/// The points and directions of one caster, for any [`Scalar`] (symbolic or `f64`).
pub struct Caster<S> {
    pub p_NH: V2<S>,
    /// `β = φ + θs`, the yaw of the steering link L.
    pub beta: S,
    pub a_L: V2<S>,
    pub w_L: V2<S>,
    pub p_NC: V2<S>,
    pub p_NLo: V2<S>,
}

impl<S: Scalar> Caster<S> {
    /// The caster at hip angle `alpha` of the platform at `p_NP` with yaw `phi`, steered to `theta_s`.
    pub fn new(g: &Geometry<S>, p_NP: V2<S>, phi: S, alpha: S, theta_s: S) -> Caster<S> {
        let p_NH = p_NP + V2::polar(g.h, phi + alpha);
        let beta = phi + theta_s;
        let a_L = V2::unit(beta);
        let w_L = a_L.perp();
        Caster { p_NH, beta, a_L, w_L, p_NC: p_NH - g.d * w_L, p_NLo: p_NH - g.e_l * g.d * w_L }
    }

    /// No slip at the contact point below C (§2.1), given C's velocity: `[rolling, lateral] = 0`.
    pub fn no_slip(&self, g: &Geometry<S>, v_NC: V2<S>, theta_x_dot: S) -> [S; 2] {
        [v_NC.dot(self.w_L) - g.r * theta_x_dot, v_NC.dot(self.a_L)]
    }
}

/// The physical parameters (fields) the caster model reads; the description may have more.
pub const USES: [&str; 19] = [
    "h", "d", "r", "m_p", "i_p", "m_w", "i_wx", "i_wz", "m_l", "i_l", "e_l", // §3
    "x_g", "y_g", "b_s", "f_s", "b_x", "f_x", "c_rr", "omega_c", // §10
];

/// The parameters of c3p-model.md §10 whose defaults (zero) make the real model the ideal one
/// (`omega_c` only scales the Coulomb terms, which vanish with `f_s = f_x = c_rr = 0`).
pub const EXTENSIONS: [&str; 7] = ["x_g", "y_g", "b_s", "f_s", "b_x", "f_x", "c_rr"];

/// Which of the two models of a description to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// §1–§8: no friction, the platform's centre of mass at its geometric centre.
    Ideal,
    /// §10: the centre-of-mass offset and the dissipative generalized forces.
    Real,
}

/// The smooth sign `σ(z) = z / √(1 + z²)` of the Coulomb laws (c3p-model.md §10.2).
pub fn smooth_sign(z: Expr<'_>) -> Expr<'_> {
    let one = z.scope().int(1);
    z * (one + z * z).rsqrt()
}

/// A value baked in from the description: exact as a rational where it is one (0, ½, the
/// values at multiples of 30° that are), else a named constant.
fn baked<'c>(s: Scope<'c>, name: &str, x: f64) -> Expr<'c> {
    // zero below round-off of the solve (an exact zero of the maths: a hip on an axis)
    if x.abs() < 1e-12 || x == x.trunc() && x.abs() < 1e9 {
        return s.int(if x.abs() < 1e-12 { 0 } else { x as i128 });
    }
    s.constant(name, x)
}

/// The static normal loads `N_i` (c3p-model.md §10.2): the weight `m_tot g` carried at the hips,
/// `Σ N_i = m_tot g`, `Σ N_i p_PH_i = g (M_p p_PG + (m_l + m_w) Σ p_PH_i)`, in its least-norm
/// solution (the only one for three casters). With `p_PH_i = h ĉ_i`, `ĉ_i = (cos α_i, sin α_i)`,
/// the system is `C N = b̂` with the constant `C = [1 … 1; ĉ_x; ĉ_y]` and `b̂ = g (m_tot, M_p x_G/h
/// + (m_l + m_w) Σ ĉ_x, M_p y_G/h + (m_l + m_w) Σ ĉ_y)`: `N = Cᵀ(CCᵀ)⁻¹ b̂`, the constant
/// `Cᵀ(CCᵀ)⁻¹` baked in. Errors when the hips do not span the plane (`CCᵀ` singular).
pub fn normal_loads<'c>(
    alpha: &[f64],
    h: Expr<'c>,
    [m_p, m_l, m_w]: [Expr<'c>; 3],
    p_PG: V2<Expr<'c>>,
) -> Result<Vec<Expr<'c>>, String> {
    let s = h.scope();
    let n = alpha.len();
    let c_hat: Vec<(f64, f64)> = alpha.iter().map(|&a| crate::lower::exact_sin_cos(a)).map(|(s, c)| (c, s)).collect();
    let rows: [Vec<f64>; 3] = [vec![1.0; n], c_hat.iter().map(|c| c.0).collect(), c_hat.iter().map(|c| c.1).collect()];
    let cct: [[f64; 3]; 3] =
        std::array::from_fn(|a| std::array::from_fn(|b| (0..n).map(|i| rows[a][i] * rows[b][i]).sum::<f64>()));
    let inv = inverse3(&cct).ok_or("the hips of the casters do not span the plane: no static normal loads")?;
    let g = s.num(Rational::new(981, 100));
    let legs = m_l + m_w;
    let inv_h = s.of(s.with(|c| c.recip(h.id()).expect("h is a parameter symbol")));
    let sum = |k: usize| rows[k].iter().sum::<f64>();
    let b_hat = [
        g * (m_p + s.int(n as i128) * legs),
        g * (m_p * p_PG.x * inv_h + legs * baked(s, "hip_cos_sum", sum(1))),
        g * (m_p * p_PG.y * inv_h + legs * baked(s, "hip_sin_sum", sum(2))),
    ];
    Ok((0..n)
        .map(|i| {
            let w = |k: usize| (0..3).map(|j| rows[j][i] * inv[j][k]).sum::<f64>();
            s.sum((0..3).map(|k| baked(s, &format!("normal_load_w{}_{k}", i + 1), w(k)) * b_hat[k]))
        })
        .collect())
}

/// `a⁻¹` by the adjugate, None when singular (relative to the entries' size).
fn inverse3(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det: f64 = (0..3).map(|j| a[0][j] * c(0, j)).sum();
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    // (a NaN determinant is singular too)
    if det.abs().partial_cmp(&(1e-9 * scale.powi(3))) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    Some(std::array::from_fn(|i| std::array::from_fn(|j| c(j, i) / det)))
}

/// Whether `name` is one of the symbols the model makes besides the parameters: the
/// coordinates `phi`, `theta_s<k>`, `theta_x<k>` (`X`, `Y` are upper case, fields are not),
/// their rates `<q>_dot`, the hip constants `alpha<k>` and the group speeds `u_g<k>`
/// ([`crate::mech::project`]). A parameter of that name would be the same symbol.
fn is_model_symbol(name: &str) -> bool {
    let q = name.strip_suffix("_dot").unwrap_or(name);
    let numbered = |s: &str, prefix: &str| {
        s.strip_prefix(prefix).is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
    };
    q == "phi" || numbered(q, "theta_s") || numbered(q, "theta_x") || numbered(name, "alpha") || numbered(name, "u_g")
}

pub struct Robot {
    pub n_casters: usize,
    pub system: System,
    /// The physical parameters of the description, in its order, with their symbols.
    pub params: Vec<(Param, SymId)>,
    /// Hip angles (rad).
    pub alpha: Vec<f64>,
    /// Coordinate indices: X, Y, φ, then θs_1..N, then θx_1..N.
    pub theta_s: Vec<usize>,
    pub theta_x: Vec<usize>,
    pub variant: Variant,
    /// The static normal loads `N_i` (parameters only; [`normal_loads`]).
    pub normal_loads: Vec<ExprId>,
    /// `P_diss = −Q·q̇ ≥ 0` of the generalized forces (0 for the ideal model).
    pub dissipated_power: ExprId,
    /// The friction contacts of the wheels (c3p-model.md §11), one per caster: for a description
    /// with `[contact] model = "friction"` and the real variant, else empty. They are not in
    /// `system` (whose constraints keep the no-slip model): the slip model replaces those.
    pub contacts: Vec<WheelContact>,
}

impl Robot {
    /// The symbol of the physical parameter with Rust field `field`.
    pub fn param(&self, field: &str) -> SymId {
        self.params.iter().find(|(p, _)| p.field() == field).unwrap_or_else(|| panic!("no parameter {field}")).1
    }

    /// The `variant` model of `desc`.
    pub fn build(ctx: &mut Ctx, desc: &Description, variant: Variant) -> Result<Robot, String> {
        let physical = &desc.parameters.physical;
        if let Some(f) = USES.iter().find(|&&f| !physical.iter().any(|p| p.field() == f)) {
            return Err(format!("key `parameters.physical`: the caster model needs `{f}`"));
        }
        if let Some(p) = physical.iter().find(|p| is_model_symbol(&p.field())) {
            return Err(format!(
                "key `parameters.physical.{}`: `{}` is the name of a coordinate, rate or constant of the model",
                p.name,
                p.field()
            ));
        }
        ctx.scoped(|s| {
            let n = desc.casters.len();
            let params: Vec<(Param, SymId)> =
                physical.iter().map(|p| (p.clone(), s.symbol(&p.field(), SymKind::Param))).collect();
            let by_field: BTreeMap<String, SymId> = params.iter().map(|(p, s)| (p.field(), *s)).collect();
            let names = ["X", "Y", "phi"].map(String::from).into_iter();
            let names =
                names.chain((1..=n).map(|i| format!("theta_s{i}"))).chain((1..=n).map(|i| format!("theta_x{i}")));
            let coords: Vec<Coord> = names.map(|q| Coord::new(s, &q)).collect();
            let (theta_s, theta_x): (Vec<usize>, Vec<usize>) = ((3..3 + n).collect(), (3 + n..3 + 2 * n).collect());
            let q = |k: usize| s.sym(coords[k].q);
            // the ideal model is the real one with the §10 parameters at their defaults (zero)
            let param = |k: &str| match variant {
                Variant::Ideal if EXTENSIONS.contains(&k) => s.int(0),
                _ => s.sym(by_field[k]),
            };
            let [h, d, r, m_p, i_p, m_w, i_wx, i_wz, m_l, i_l, e_l] =
                USES[..11].try_into().map(|u: [&str; 11]| u.map(param)).expect("11");
            let [x_g, y_g, b_s, f_s, b_x, f_x, c_rr, omega_c] =
                USES[11..].try_into().map(|u: [&str; 8]| u.map(param)).expect("8");
            let g = Geometry { h, d, r, e_l };
            let (p_NP, phi) = (V2::new(q(0), q(1)), q(2));
            // §10.1: the platform's centre of mass G at p_PG in P
            let p_PG = V2::new(x_g, y_g);
            let p_NG = p_NP + V2::new(p_PG.x * phi.cos() - p_PG.y * phi.sin(), p_PG.x * phi.sin() + p_PG.y * phi.cos());
            let mut terms =
                vec![KineticTerm::point_mass("platform", m_p, p_NG, phi), KineticTerm::rotor("platform yaw", i_p, phi)];
            let alpha: Vec<f64> = desc.casters.iter().map(|c| c.alpha_deg.to_radians()).collect();
            let loads = normal_loads(&alpha, h, [m_p, m_l, m_w], p_PG)?;
            let inv_omega_c = s.of(s.with(|c| c.recip(omega_c.id()).expect("omega_c is a parameter symbol")));
            let friction = match (desc.contact, variant) {
                (Contact::Friction, Variant::Real) => Some((s.sym(by_field["mu"]), s.sym(by_field["v_c"]))),
                _ => None,
            };
            let mut contacts = Vec::new();
            let mut forces = Vec::new();
            let mut constraints = Vec::new();
            for i in 0..n {
                let k = i + 1;
                let alpha_i = s.constant(&format!("alpha{k}"), alpha[i]);
                let (theta_s_i, theta_x_i) = (q(theta_s[i]), q(theta_x[i]));
                let c = Caster::new(&g, p_NP, phi, alpha_i, theta_s_i);
                terms.extend([
                    KineticTerm::point_mass(format!("link {k}"), m_l, c.p_NLo, c.beta),
                    KineticTerm::rotor(format!("link {k} yaw"), i_l, c.beta),
                    KineticTerm::point_mass(format!("wheel {k}"), m_w, c.p_NC, c.beta),
                    KineticTerm::rotor(format!("wheel {k} yaw"), i_wz, c.beta),
                    KineticTerm::rotor(format!("wheel {k} spin"), i_wx, theta_x_i),
                ]);
                let v_NC = rate_of(&coords, c.p_NC);
                let [rolling, lateral] = c.no_slip(&g, v_NC, s.sym(coords[theta_x[i]].qdot));
                constraints.push(Constraint::new(format!("rolling {k}"), rolling));
                constraints.push(Constraint::new(format!("lateral {k}"), lateral));
                // §11: the same two velocities are the slip of the friction contact
                if let Some((mu, v_c)) = friction {
                    let name = format!("contact {k}");
                    contacts.push(WheelContact::coulomb(name, &coords, [rolling, lateral], mu, v_c, loads[i]));
                }
                // §10.2: steering joint (viscous, Coulomb), axle (viscous, Coulomb, rolling resistance)
                let (w_s, w_x) = (coords[theta_s[i]].rate(s), coords[theta_x[i]].rate(s));
                let steering = -(b_s * w_s) - f_s * smooth_sign(w_s * inv_omega_c);
                let axle = -(b_x * w_x) - (f_x + c_rr * r * loads[i]) * smooth_sign(w_x * inv_omega_c);
                for (name, j, tau) in [("steering friction", theta_s[i], steering), ("axle friction", theta_x[i], axle)]
                {
                    if !tau.is_zero() {
                        forces.push(GeneralizedForce::on_coordinate(format!("{name} {k}"), &coords, j, tau));
                    }
                }
            }
            let dissipated_power = -s.sum(forces.iter().flat_map(|f: &GeneralizedForce| {
                f.components.iter().zip(&coords).map(|(&q_k, c)| s.of(q_k) * c.rate(s)).collect::<Vec<_>>()
            }));
            let normal_loads = loads.iter().map(|e| e.id()).collect();
            let system = System { coords, terms, constraints, forces, independent: vec![0, 1, 2] };
            Ok(Robot {
                n_casters: n,
                system,
                params,
                alpha,
                theta_s,
                theta_x,
                variant,
                normal_loads,
                dissipated_power: dissipated_power.id(),
                contacts,
            })
        })
    }
}
