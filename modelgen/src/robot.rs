//! The caster platform of a robot description, written like the mechanics
//! (c3p-model.md §1; the same model as `tests/reference/dynamics_sympy.py`).
//!
//! Frames (Drake monograms: `p_NH` is the position of H in N): world N, platform P at
//! `p_NP = (X, Y)` with yaw φ, steering link L of caster i with yaw `β_i = φ + θs_i`, axle
//! `a_L = (cos β, sin β)`, rolling direction `w_L = a_L` turned by +90°. Hip H on the platform at
//! hip angle α_i, wheel centre C trailing the hip by d (above the contact point), link centre of
//! mass Lo at `e_l·d` behind the hip. The wheel spins by θx_i about its axle.

use crate::description::{Description, Param};
use crate::expr::{Ctx, SymId, SymKind};
use crate::mech::{rate_of, Constraint, Coord, KineticTerm, System};
use crate::planar::V2;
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
pub const USES: [&str; 11] = ["h", "d", "r", "m_p", "i_p", "m_w", "i_wx", "i_wz", "m_l", "i_l", "e_l"];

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
}

impl Robot {
    /// The symbol of the physical parameter with Rust field `field`.
    pub fn param(&self, field: &str) -> SymId {
        self.params.iter().find(|(p, _)| p.field() == field).unwrap_or_else(|| panic!("no parameter {field}")).1
    }

    pub fn build(ctx: &mut Ctx, desc: &Description) -> Result<Robot, String> {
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
        Ok(ctx.scoped(|s| {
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
            let [h, d, r, m_p, i_p, m_w, i_wx, i_wz, m_l, i_l, e_l] = USES.map(|k| s.sym(by_field[k]));
            let g = Geometry { h, d, r, e_l };
            let (p_NP, phi) = (V2::new(q(0), q(1)), q(2));
            let mut terms =
                vec![KineticTerm::point_mass("platform", m_p, p_NP, phi), KineticTerm::rotor("platform yaw", i_p, phi)];
            let mut constraints = Vec::new();
            let alpha: Vec<f64> = desc.casters.iter().map(|c| c.alpha_deg.to_radians()).collect();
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
            }
            let system = System { coords, terms, constraints, forces: Vec::new(), independent: vec![0, 1, 2] };
            Robot { n_casters: n, system, params, alpha, theta_s, theta_x }
        }))
    }
}
