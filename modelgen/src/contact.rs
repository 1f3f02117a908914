//! The friction contact of a wheel on the floor (c3p-model.md §11): what replaces the no-slip
//! constraints of §2.1 in the slip model.
//!
//! The slip velocity of wheel i at its contact point, in the rolling direction `w_i` and along
//! the axle `a_i`, is exactly what the no-slip constraints set to zero: `s_l = v_NC·w − r θ̇x`,
//! `s_t = v_NC·a` ([`crate::robot::Caster::no_slip`]). The regularised isotropic Coulomb law
//! `F = −μ N v_s / √(|v_s|² + v_c²)` gives the force on the wheel in the same basis, and its
//! generalized force is `Q_c = J_Kᵀ F` with `J_K q̇ = v_s` ([`GeneralizedForce::at_velocity`]).

use crate::expr::ExprId;
use crate::handle::Expr;
use crate::mech::{Coord, GeneralizedForce};

/// One wheel's contact: slip, friction force and its generalized force.
#[derive(Clone, Debug)]
pub struct WheelContact {
    /// Slip velocity `[s_l, s_t]` (m/s): along the rolling direction `w` and the axle `a`.
    pub slip: [ExprId; 2],
    /// Friction force on the wheel `[F_l, F_t]` (N), along `w` and `a`.
    pub force: [ExprId; 2],
    /// `Q_c,i = J_K,iᵀ F_i` over the coordinates.
    pub generalized: GeneralizedForce,
}

impl WheelContact {
    /// The contact `name` with slip `[s_l, s_t]` (linear in the rates), friction coefficient
    /// `mu`, regularisation speed `v_c` and normal load `n`.
    pub fn coulomb<'c>(
        name: impl Into<String>,
        coords: &[Coord],
        slip: [Expr<'c>; 2],
        mu: Expr<'c>,
        v_c: Expr<'c>,
        n: Expr<'c>,
    ) -> WheelContact {
        let [s_l, s_t] = slip;
        // −μN/√(|v_s|² + v_c²): one reciprocal square root shared by both components
        let gain = -(mu * n * (s_l * s_l + s_t * s_t + v_c * v_c).rsqrt());
        let force = [gain * s_l, gain * s_t];
        let generalized = GeneralizedForce::at_velocity(name, coords, &slip, &force);
        WheelContact { slip: slip.map(Expr::id), force: force.map(Expr::id), generalized }
    }
}
