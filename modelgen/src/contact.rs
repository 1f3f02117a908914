//! The friction contact of a wheel on the floor (c3p-model.md §11): what replaces the no-slip
//! constraints of §2.1 in the slip model.
//!
//! The slip velocity of wheel i at its contact point, in the rolling direction `w_i` and along
//! the axle `a_i`, is exactly what the no-slip constraints set to zero: `s_l = v_NC·w − r θ̇x`,
//! `s_t = v_NC·a` ([`crate::robot::Caster::no_slip`]). The regularised isotropic Coulomb law
//! `F = −μ N v_s / √(|v_s|² + v_c²)` gives the force on the wheel in the same basis, and its
//! generalized force is `Q_c = J_Kᵀ F` with `J_K q̇ = v_s` ([`GeneralizedForce::at_velocity`]).
//!
//! The law reads the slips as two intermediate symbols `σ_l`, `σ_t`, bound to their values
//! before the law is evaluated, not as the polynomials they stand for: expanded, `|v_s|²` is a
//! sum of O(speed²) terms that cancel to the round-off of the speed (about 1e-16 m²/s² at 1 m/s)
//! while `v_c²` may be 1e-18, so `|v_s|² + v_c²` could come out wrong or negative. As squares
//! of computed slips it is exact to a few ulps at every speed, and so are the force and, through
//! `dF/dx = ∂F/∂σ · ∂σ/∂x` ([`WheelContact::total_partial`]), its Jacobian.

use crate::expr::{Ctx, ExprId, SymId, SymKind};
use crate::handle::Expr;
use crate::mech::{Coord, GeneralizedForce};

/// One wheel's contact: slip, friction force and its generalized force.
#[derive(Clone, Debug)]
pub struct WheelContact {
    /// Slip velocity `[s_l, s_t]` (m/s): along the rolling direction `w` and the axle `a`,
    /// as polynomials in `q`, `q̇`.
    pub slip: [ExprId; 2],
    /// The symbols `[σ_l, σ_t]` that stand for [`WheelContact::slip`] in the force law.
    pub slip_symbols: [SymId; 2],
    /// Friction force on the wheel `[F_l, F_t]` (N), along `w` and `a`, in the slip symbols.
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
        let name = name.into();
        let sc = mu.scope();
        let slip_symbols =
            ["l", "t"].map(|d| sc.symbol(&format!("sigma_{d}_{}", name.replace(' ', "_")), SymKind::Intermediate));
        let [s_l, s_t] = slip_symbols.map(|s| sc.sym(s));
        // −μN/√(σ_l² + σ_t² + v_c²): one reciprocal square root shared by both components
        let gain = -(mu * n * (s_l * s_l + s_t * s_t + v_c * v_c).rsqrt());
        let force = [gain * s_l, gain * s_t];
        let generalized = GeneralizedForce::at_velocity(name, coords, &slip, &force);
        WheelContact { slip: slip.map(Expr::id), slip_symbols, force: force.map(Expr::id), generalized }
    }

    /// The slip symbols with their definitions, `σ ↦ s(q, q̇)`.
    pub fn slip_definitions(&self) -> [(SymId, ExprId); 2] {
        [(self.slip_symbols[0], self.slip[0]), (self.slip_symbols[1], self.slip[1])]
    }

    /// `de/dv` of an expression `e` in the slip symbols of `contacts`, through their
    /// definitions: `∂e/∂v + Σ ∂e/∂σ · ∂s/∂v` (the definitions hold no slip symbols).
    pub fn total_partial(ctx: &mut Ctx, contacts: &[WheelContact], e: ExprId, v: SymId) -> ExprId {
        let mut parts = vec![ctx.diff(e, v)];
        for (sigma, def) in contacts.iter().flat_map(WheelContact::slip_definitions) {
            if ctx.depends_on(e, sigma) && ctx.depends_on(def, v) {
                let de = ctx.diff(e, sigma);
                let ds = ctx.diff(def, v);
                parts.push(ctx.mul(de, ds));
            }
        }
        ctx.sum(parts)
    }

    /// `e` with the slip symbols of `contacts` replaced by their definitions (for checks that
    /// evaluate the expanded law).
    pub fn expand(ctx: &mut Ctx, contacts: &[WheelContact], e: ExprId) -> ExprId {
        let map = contacts.iter().flat_map(WheelContact::slip_definitions).collect();
        ctx.subst(e, &map)
    }
}
