//! The derivation, start to finish: robot description → Lagrangian → M, G →
//! constraint Jacobians → reduced dynamics. All symbolic; the closed forms of
//! the spec appear nowhere on this path.

use crate::description::Description;
use crate::expr::{Ctx, ExprId, SymId};
use crate::mech::{self, Projection};
use crate::robot::{Robot, Variant};

pub struct Model {
    pub ctx: Ctx,
    pub robot: Robot,
    /// Kinetic energy `T(q, q̇)`.
    pub t: ExprId,
    /// `M(q) = ∂²T/∂q̇²`.
    pub m: Vec<Vec<ExprId>>,
    /// `G(q, q̇)` of eq. (12).
    pub g: Vec<ExprId>,
    /// `q̇ = S(q) ṗ`: rows X, Y, φ (identity), θs (J_ins), θx (J_inx).
    pub s: Vec<Vec<ExprId>>,
    /// Kane projection: `M_r = Σ K_g b_g b_gᵀ`, `h_r = Σ b_g s_g`.
    pub proj: Projection,
    /// Definitions of the dependent rates, `q̇_dep = S ṗ`, in `ṗ` and `q`.
    pub dependent_rates: Vec<(SymId, ExprId)>,
    /// Definitions of the group speeds `u_g = b_g·ṗ`.
    pub group_speeds: Vec<(SymId, ExprId)>,
}

impl Model {
    /// The ideal model of `desc` (c3p-model.md §1–§8).
    pub fn derive(desc: &Description) -> Result<Model, String> {
        Model::derive_variant(desc, Variant::Ideal)
    }

    /// The `variant` model of `desc`.
    pub fn derive_variant(desc: &Description, variant: Variant) -> Result<Model, String> {
        let mut ctx = Ctx::new();
        let robot = Robot::build(&mut ctx, desc, variant)?;
        Model::from_robot(ctx, robot)
    }

    /// The derivation of `robot`, built in `ctx` (with force terms added to its system, say).
    pub fn from_robot(mut ctx: Ctx, robot: Robot) -> Result<Model, String> {
        let sys = &robot.system;
        let t = mech::kinetic_energy(&mut ctx, sys);
        let m = mech::mass_matrix(&mut ctx, sys, t);
        let g = mech::bias_forces(&mut ctx, sys, t);
        let s = mech::solve_constraints(&mut ctx, sys)?;
        let proj = mech::project(&mut ctx, sys, &s);
        let group_speeds = mech::group_speed_defs(&mut ctx, sys, &proj);
        let qdot = mech::rates_from_speeds(&mut ctx, sys, &s);
        let dependent_rates = sys.dependent().into_iter().map(|j| (sys.coords[j].qdot, qdot[j])).collect();
        Ok(Model { ctx, robot, t, m, g, s, proj, dependent_rates, group_speeds })
    }

    pub fn n_casters(&self) -> usize {
        self.robot.n_casters
    }

    /// `(S ṗ)_j` in `ṗ` and `q`.
    pub fn rate(&mut self, j: usize) -> ExprId {
        let sys = &self.robot.system;
        if let Some(&(_, def)) = self.dependent_rates.iter().find(|d| d.0 == sys.coords[j].qdot) {
            return def;
        }
        mech::rates_from_speeds(&mut self.ctx, sys, &self.s)[j]
    }

    /// `(Ṡ ṗ)_j = Σ_k ∂(Sṗ)_j/∂q_k q̇_k`, with the dependent rates left as symbols.
    pub fn sdot_pdot(&mut self, j: usize) -> ExprId {
        let e = self.rate(j);
        let sys = &self.robot.system;
        let q = sys.q_syms();
        let qd = sys.qdot_exprs(&mut self.ctx);
        self.ctx.time_derivative(e, &q, &qd)
    }

    /// `g_cs = −Ṡṗ` of eq. (7), rows `[wheel; steer]`, with the dependent rates left as symbols.
    pub fn g_cs_rows(&mut self) -> Vec<ExprId> {
        let rows: Vec<usize> = self.robot.theta_x.iter().chain(&self.robot.theta_s).copied().collect();
        rows.into_iter()
            .map(|j| {
                let e = self.sdot_pdot(j);
                self.ctx.neg(e)
            })
            .collect()
    }

    /// [`Model::g_cs_rows`] fully expanded in `q` and `ṗ` (for checks).
    pub fn g_cs_expanded(&mut self) -> Vec<ExprId> {
        let rows = self.g_cs_rows();
        rows.into_iter().map(|e| self.expand_intermediates(e)).collect()
    }

    /// Replaces the dependent rates and group speeds by their definitions.
    pub fn expand_intermediates(&mut self, e: ExprId) -> ExprId {
        let mut map = std::collections::HashMap::new();
        for &(s, d) in self.dependent_rates.iter().chain(&self.group_speeds) {
            map.insert(s, d);
        }
        self.ctx.subst(e, &map)
    }

    /// `M_r`, `h_r` from the grouped projection, fully expanded (for checks).
    pub fn reduced_from_projection(&mut self) -> (Vec<Vec<ExprId>>, Vec<ExprId>) {
        let (mr, hr) = mech::reduced_dynamics(&mut self.ctx, &self.proj);
        let hr = hr.into_iter().map(|e| self.expand_intermediates(e)).collect();
        (mr, hr)
    }

    /// `M_r = SᵀMS`, `h_r = Sᵀ(MṠṗ + G(q, Sṗ))`, the plain projection.
    pub fn reduced_plain(&mut self) -> (Vec<Vec<ExprId>>, Vec<ExprId>) {
        mech::project_plain(&mut self.ctx, &self.robot.system, &self.m, &self.g, &self.s)
    }
}
