//! What the slip model reports at one instant (fmu-interface.md, "Slip model": the outputs of
//! C3P.fmu that apply, with the same names and meanings, and those of the contact).

use super::dynamics::evaluate;
use super::params::SlipParams;
use super::state::{split, NS};
use crate::inputs::Inputs;
use crate::linalg::dot;
use c3p_generated::c3p_slip::unconstrained::{self, PreparedParams};
use c3p_generated::{self as gen, N_CASTERS as N};

/// Everything the slip model reports at one instant (SI units; velocities in the world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipOutputs {
    pub pose: [f64; 3],
    /// The true platform velocity `ṗ`.
    pub v: [f64; 3],
    /// The velocity of eq. (5) from the wheel and steering rates: what the mode-1 loop sees.
    pub v_sensed: [f64; 3],
    pub a: [f64; 3],
    pub theta_s: [f64; N],
    pub theta_s_dot: [f64; N],
    pub theta_x: [f64; N],
    pub theta_x_dot: [f64; N],
    pub tau_applied: [f64; N],
    /// The eq. (5) residual `(I − A A⁺)[θ̇x; θ̇s]` (rad/s, wheels first).
    pub slip_residual: [f64; 2 * N],
    /// Its norm (rad/s): zero while no wheel slips.
    pub slip_indicator: f64,
    /// Slip velocity along the rolling direction and along the axle (m/s).
    pub slip_long: [f64; N],
    pub slip_lat: [f64; N],
    /// Friction force on each wheel along its rolling direction and its axle (N).
    pub friction_force_long: [f64; N],
    pub friction_force_lat: [f64; N],
    /// `−Σ F·v_s` (W, ≥ 0): what the sliding contacts take out.
    pub power_slip: f64,
    pub power_drive: f64,
    pub power_dissipated: f64,
    pub kinetic_energy: f64,
    pub normal_load: [f64; N],
    pub v_ref_eff: [f64; 3],
    pub e_int: [f64; 3],
    pub der_e_int: [f64; 3],
}

impl SlipOutputs {
    /// Every output by name (the names of fmu-interface.md), one list.
    pub fn groups(&self) -> [(&'static str, &[f64]); 23] {
        [
            ("pose", &self.pose),
            ("v", &self.v),
            ("v_sensed", &self.v_sensed),
            ("a", &self.a),
            ("theta_s", &self.theta_s),
            ("theta_s_dot", &self.theta_s_dot),
            ("theta_x", &self.theta_x),
            ("theta_x_dot", &self.theta_x_dot),
            ("tau_applied", &self.tau_applied),
            ("slip_residual", &self.slip_residual),
            ("slip_indicator", std::slice::from_ref(&self.slip_indicator)),
            ("slip_long", &self.slip_long),
            ("slip_lat", &self.slip_lat),
            ("friction_force_long", &self.friction_force_long),
            ("friction_force_lat", &self.friction_force_lat),
            ("power_slip", std::slice::from_ref(&self.power_slip)),
            ("power_drive", std::slice::from_ref(&self.power_drive)),
            ("power_dissipated", std::slice::from_ref(&self.power_dissipated)),
            ("kinetic_energy", std::slice::from_ref(&self.kinetic_energy)),
            ("normal_load", &self.normal_load),
            ("v_ref_eff", &self.v_ref_eff),
            ("e_int", &self.e_int),
            ("der_e_int", &self.der_e_int),
        ]
    }
}

pub fn outputs(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> SlipOutputs {
    let (q, qdot, e_int) = split(y);
    let ev = evaluate(sp, pp, inp, t, y);
    let c = unconstrained::contact(pp, &q, &qdot);
    let power_slip = -(0..N).map(|i| c.force_long[i] * c.slip_long[i] + c.force_lat[i] * c.slip_lat[i]).sum::<f64>();
    let theta_x_dot: [f64; N] = std::array::from_fn(|i| qdot[3 + N + i]);
    SlipOutputs {
        pose: [q[0], q[1], q[2]],
        v: [qdot[0], qdot[1], qdot[2]],
        v_sensed: ev.v_sensed,
        a: [ev.qdd[0], ev.qdd[1], ev.qdd[2]],
        theta_s: std::array::from_fn(|i| q[3 + i]),
        theta_s_dot: std::array::from_fn(|i| qdot[3 + i]),
        theta_x: std::array::from_fn(|i| q[3 + N + i]),
        theta_x_dot,
        tau_applied: ev.tau,
        slip_residual: ev.residual,
        slip_indicator: dot(&ev.residual, &ev.residual).sqrt(),
        slip_long: c.slip_long,
        slip_lat: c.slip_lat,
        friction_force_long: c.force_long,
        friction_force_lat: c.force_lat,
        power_slip,
        power_drive: dot(&ev.tau, &theta_x_dot),
        power_dissipated: unconstrained::dissipated_power(pp, &q, &qdot),
        kinetic_energy: unconstrained::kinetic_energy(pp, &q, &qdot),
        normal_load: gen::normal_loads(&sp.base.prepared()),
        v_ref_eff: inp.v_ref_at(t),
        e_int,
        der_e_int: ev.windup.de_int,
    }
}
