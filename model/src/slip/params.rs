//! The parameters of the slip model: those of the no-slip model (the same robot, controller,
//! solver settings and start; its physical parameters are also the controller's model) and the
//! contact's `mu` and `v_c` (robots/c3p-slip.toml).

use super::state::{I_QDOT, NS};
use crate::params::ModelParams;
use c3p_generated::c3p_slip::{self as slip_gen, unconstrained};
use c3p_generated::{self as gen, N_CASTERS as N};

/// The defaults of robots/c3p-slip.toml.
pub const DEFAULT_MU: f64 = info("mu").default;
pub const DEFAULT_V_C: f64 = info("v_c").default;

/// The entry of the slip description's `PARAMS` called `name`.
pub const fn info(name: &str) -> &'static slip_gen::ParamInfo {
    slip_gen::param(name)
}

// The two descriptions are one robot: the controller's no-slip model must have the same hips.
const _: () = {
    let mut i = 0;
    while i < N {
        assert!(gen::ALPHA[i] == slip_gen::ALPHA[i], "robots/c3p-slip.toml has other hips than robots/c3p.toml");
        i += 1;
    }
};

/// Every parameter of the slip model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipParams {
    /// The robot (its physical parameters), the controller, the solver settings and the start.
    pub base: ModelParams,
    /// Wheel–floor friction coefficient (1).
    pub mu: f64,
    /// Regularisation speed of the contact friction (m/s).
    pub v_c: f64,
}

impl Default for SlipParams {
    fn default() -> SlipParams {
        SlipParams { base: ModelParams::default(), mu: DEFAULT_MU, v_c: DEFAULT_V_C }
    }
}

impl SlipParams {
    /// The physical parameters of the slip description, by name: the robot's, then `mu`, `v_c`.
    pub fn physical(&self) -> slip_gen::Params {
        let base: [f64; gen::N_PARAMS] = self.base.phys.to_array();
        slip_gen::Params::from_array(std::array::from_fn(|k| {
            let name = slip_gen::PARAMS[k].name;
            match gen::PARAMS.iter().position(|p| p.name == name) {
                Some(j) => base[j],
                None if name == "mu" => self.mu,
                None if name == "v_c" => self.v_c,
                None => slip_gen::PARAMS[k].default,
            }
        }))
    }

    /// The prepared parameters of the unconstrained model.
    pub fn prepare(&self) -> unconstrained::PreparedParams {
        self.physical().prepare_unconstrained()
    }

    /// The no-slip model's rules, and `mu`, `v_c` in their ranges; the error names the value.
    pub fn validate(&self) -> Result<(), String> {
        self.base.validate()?;
        for (name, v) in [("mu", self.mu), ("v_c", self.v_c)] {
            let p = info(name);
            if !(v >= p.min && v <= p.max) {
                return Err(format!("parameter {name} = {v:e} is outside its range [{:e}, {:e}]", p.min, p.max));
            }
        }
        Ok(())
    }

    /// The start (c3p-model.md §11): the pose and angles of the parameters, `ṗ(0) = v_0`, the
    /// wheel and steering rates rolling without slip (`θ̇s = J_ins v_0`, `θ̇x = J_inx v_0`),
    /// the integrator zero.
    pub fn initial_state(&self) -> [f64; NS] {
        let b = &self.base;
        let y0 = b.initial_state();
        let mut y = [0.0; NS];
        y[..gen::N_Q].copy_from_slice(&y0[..gen::N_Q]);
        let q: [f64; gen::N_Q] = std::array::from_fn(|k| y0[k]);
        let p = b.prepared();
        let (jx, js) = (gen::j_inx(&p, &q), gen::j_ins(&p, &q));
        let rate = |row: &[f64; 3]| crate::linalg::dot(row, &b.v_0);
        y[I_QDOT..I_QDOT + 3].copy_from_slice(&b.v_0);
        for i in 0..N {
            y[I_QDOT + 3 + i] = rate(&js[i]);
            y[I_QDOT + 3 + N + i] = rate(&jx[i]);
        }
        y
    }
}
