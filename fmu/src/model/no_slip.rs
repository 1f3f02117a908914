//! `C3P.fmu`: the no-slip model of `c3p-model` as it is (the constrained 3-DOF dynamics, the
//! DOPRI5 communication step, the exact tangents of `c3p_model::tangent`).

use crate::variables::{not_unknowns, slip_outputs, Field};
use c3p_generated::N_CASTERS as N;
pub use c3p_model::dynamics::unactuated_direction;
pub use c3p_model::step::{advance, Integration};
pub use c3p_model::tangent::{tangent, Direction, Linearization, Tangent};

/// The tangents of `fmi2GetDirectionalDerivative`: the no-slip model's tangent along one
/// direction costs a few µs, so nothing is kept between calls.
#[derive(Default)]
pub struct TangentCache;

impl TangentCache {
    pub fn tangent(&mut self, p: &Params, inp: &c3p_model::Inputs, t: f64, y: &[f64; NS], dir: &Direction) -> Tangent {
        tangent(p, inp, t, y, dir)
    }
}
pub use c3p_model::{all_finite, conditioning, derivative, finite_derivative_into, outputs, Outputs, NS};
use c3p_model::{ModelParams, I_EINT, I_PDOT};

/// `modelIdentifier` (both FMI versions) and the name of the binary.
pub const MODEL_IDENTIFIER: &str = "C3P";
/// The name cargo gives the library (`lib<LIBRARY>.so`).
pub const LIBRARY: &str = "c3p_fmu";

/// The generated equations' hash (`generated/src/c3p.rs`).
pub use c3p_generated::MODEL_HASH;

/// What the model is, for the descriptions' `description` attribute.
pub const SUMMARY: &str =
    "constrained Lagrangian dynamics, mode 0 torque input, mode 1 PI velocity loop with damped inverse dynamics";
/// The parameters, their prepared values fresh by construction ([`c3p_model::FreshParams`]).
pub type Params = c3p_model::FreshParams;

/// The parameters of `mp` (prepared).
pub fn params_of(mp: ModelParams) -> Params {
    Params::new(mp)
}

/// The parameters beside those of [`c3p_model::Param`]: none.
pub const EXTRA_PARAMS: &[Field] = &[];

/// The value of an extra parameter (none here).
pub fn extra_param(_p: &Params, _f: Field) -> Option<f64> {
    None
}

/// Sets an extra parameter; false: `f` is not one.
pub fn set_extra_param(_p: &mut Params, _f: Field, _v: f64) -> bool {
    false
}

/// Value of an output or local continuous variable.
pub fn output_value(o: &Outputs, f: Field) -> Option<f64> {
    Some(match f {
        Field::X => o.pose[0],
        Field::Y => o.pose[1],
        Field::Phi => o.pose[2],
        Field::V(k) => o.v[k],
        Field::VBody(k) => o.v_body[k],
        Field::A(k) => o.a[k],
        Field::ThetaS(i) => o.theta_s[i],
        Field::ThetaSDot(i) => o.theta_s_dot[i],
        Field::ThetaSDdot(i) => o.theta_s_ddot[i],
        Field::ThetaX(i) => o.theta_x[i],
        Field::ThetaXDot(i) => o.theta_x_dot[i],
        Field::ThetaXDdot(i) => o.theta_x_ddot[i],
        Field::TauApplied(i) => o.tau_applied[i],
        Field::DetJInx => o.det_j_inx,
        Field::KineticEnergy => o.kinetic_energy,
        Field::Power => o.power,
        Field::PowerDrive => o.power_drive,
        Field::PowerDissipated => o.power_dissipated,
        Field::NormalLoad(i) => o.normal_load[i],
        Field::VRefEff(k) => o.v_ref_eff[k],
        Field::EInt(k) => o.e_int[k],
        Field::DerEInt(k) => o.der_e_int[k],
        slip_outputs!() | not_unknowns!() => return None,
    })
}

// The state vector and the Field order of `variables::states()` are the same thing.
const _: () = assert!(I_PDOT == 3 + 2 * N && I_EINT == I_PDOT + 3 && NS == I_EINT + 3);
