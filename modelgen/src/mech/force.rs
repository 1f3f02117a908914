//! Non-conservative generalized forces: one [`GeneralizedForce`] per force law, each a vector
//! `Q` over the generalized coordinates (its virtual power is `Q·q̇`), and their projection
//! onto the independent speeds, `Q_r = Sᵀ Q`, which enters the reduced dynamics
//! `M_r u̇ + h_r = J_inxᵀ τ` through `h_r` (the bias net of the forces, `h_r = Sᵀ(MṠu + G − Q)`).
//!
//! A force law is written once, where the system is described (`robot.rs`), with the
//! expression handles; everything downstream (the emitted `h_r`, its Jacobians and parameter
//! dependencies, the inverse dynamics that compensates it) follows. A cart with viscous drag:
//!
//! ```
//! use modelgen::expr::{Ctx, SymKind};
//! use modelgen::handle::Expr;
//! use modelgen::mech::{self, Coord, GeneralizedForce, KineticTerm, System};
//! use modelgen::planar::V2;
//! let mut ctx = Ctx::new();
//! let sys = ctx.scoped(|s| {
//!     let coords = vec![Coord::new(s, "x")];
//!     let (m, b) = (s.var("m", SymKind::Param), s.var("b", SymKind::Param));
//!     let p_NC = V2::new(s.sym(coords[0].q), s.int(0));
//!     let cart = KineticTerm::Translation { name: "cart".into(), mass: m.id(), position: p_NC.map(Expr::id), frame_angle: None };
//!     let drag = GeneralizedForce::on_coordinate("drag", &coords, 0, -(b * coords[0].rate(s)));
//!     System { coords, terms: vec![cart], constraints: vec![], forces: vec![drag], independent: vec![0] }
//! });
//! let s = mech::solve_constraints(&mut ctx, &sys).unwrap();
//! let proj = mech::project(&mut ctx, &sys, &s);
//! let (m_r, h_r) = mech::reduced_dynamics(&mut ctx, &proj);
//! assert_eq!(ctx.to_string(m_r[0][0]), "1*m");
//! assert_eq!(ctx.to_string(h_r[0]), "1*b*x_dot"); // m ẍ + b ẋ = 0
//! ```
//!
//! The dissipation of c3p-model.md §10.2 is one term per law (σ the smooth sign, which needs
//! a square root the engine does not have yet):
//!
//! ```text
//! let w = coords[theta_s[i]].rate(s);   // steering joint i: viscous and Coulomb friction
//! forces.push(GeneralizedForce::on_coordinate(format!("steering friction {k}"), &coords, theta_s[i], -(b_s * w) - f_s * σ(w / ω_c)));
//! // axle i: the same on theta_x[i], with the rolling resistance c_rr r N_i of the normal load
//! // friction at a contact point (§11): GeneralizedForce::at_point(format!("contact {k}"), &coords, p_NC, F_N)
//! ```
//!
//! The drive torque is the generalized force `B τ` on the wheel coordinates, `Sᵀ B τ = J_inxᵀ τ`;
//! it stays the input of the emitted functions (`torque_balance`), whose Jacobian column
//! `∂p̈/∂τ = M_r⁻¹ J_inxᵀ` reads that structure.

use super::*;

/// A generalized force `Q` (components over the coordinates of the [`System`], in their
/// order): forces at points and torques on joints, as functions of `q` and the rates `q̇`
/// (dependent rates as their symbols, like the bias terms).
#[derive(Clone, Debug)]
pub struct GeneralizedForce {
    pub name: String,
    /// `Q_k`, one per generalized coordinate.
    pub components: Vec<ExprId>,
}

impl GeneralizedForce {
    /// `Q` given whole, one component per coordinate.
    pub fn new(name: impl Into<String>, components: Vec<Expr>) -> GeneralizedForce {
        GeneralizedForce { name: name.into(), components: components.into_iter().map(Expr::id).collect() }
    }

    /// A torque (or force) `tau` acting on coordinate `k` alone, as a joint's friction or drive:
    /// `Q = τ e_k`.
    pub fn on_coordinate<'c>(name: impl Into<String>, coords: &[Coord], k: usize, tau: Expr<'c>) -> GeneralizedForce {
        let zero = tau.scope().int(0);
        let q = (0..coords.len()).map(|j| if j == k { tau } else { zero }).collect();
        GeneralizedForce::new(name, q)
    }

    /// A force `f_N` (world frame) acting at the point `p_N`: `Q_k = f_N · ∂p_N/∂q_k`, the
    /// point's velocity Jacobian transposed (`v_N = Σ_k ∂p_N/∂q_k q̇_k`).
    pub fn at_point<'c>(
        name: impl Into<String>,
        coords: &[Coord],
        p_N: V2<Expr<'c>>,
        f_N: V2<Expr<'c>>,
    ) -> GeneralizedForce {
        let q = coords.iter().map(|c| f_N.dot(p_N.map(|e| e.diff(c.q)))).collect();
        GeneralizedForce::new(name, q)
    }

    /// A force acting at a material point whose velocity `v_N` (linear in the rates, as
    /// `J(q) q̇`) is given instead of its position, as the contact point of a spinning wheel:
    /// `Q_k = f · ∂v/∂q̇_k`, i.e. `Q = Jᵀ f`. `v` and `f` are in the same (any orthonormal) basis.
    pub fn at_velocity<'c>(
        name: impl Into<String>,
        coords: &[Coord],
        v: &[Expr<'c>],
        f: &[Expr<'c>],
    ) -> GeneralizedForce {
        let s = f.first().map(|e| e.scope()).expect("a force has components");
        let q = coords.iter().map(|c| s.sum(v.iter().zip(f).map(|(&v_j, &f_j)| f_j * v_j.diff(c.qdot)))).collect();
        GeneralizedForce::new(name, q)
    }
}

/// A generalized force projected onto the independent speeds.
#[derive(Clone, Debug)]
pub struct ReducedForce {
    pub name: String,
    /// `(Sᵀ Q)_a = Σ_k S_ka Q_k`, one per independent speed.
    pub components: Vec<ExprId>,
}

/// `Sᵀ Q` of `force`; `s` is from [`solve_constraints`].
pub fn project_force(ctx: &mut Ctx, force: &GeneralizedForce, s: &[Vec<ExprId>]) -> ReducedForce {
    let nu = s.first().map_or(0, Vec::len);
    let components = ctx.scoped(|sc| {
        (0..nu)
            .map(|a| {
                let parts = s.iter().zip(&force.components).map(|(row, &q_k)| sc.of(row[a]) * sc.of(q_k));
                sc.sum(parts).id()
            })
            .collect()
    });
    ReducedForce { name: force.name.clone(), components }
}
