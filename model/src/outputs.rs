//! Everything the FMU reports at one instant, from the state, the inputs and one evaluation.

use crate::dynamics::{det_j_inx, evaluate};
use crate::inputs::Inputs;
use crate::linalg::dot;
use crate::params::ModelParams;
use crate::state::{split, NS};
use c3p_generated::{self as gen, N_CASTERS as N};

/// Everything the FMU reports at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub pose: [f64; 3],
    pub v: [f64; 3],
    pub v_body: [f64; 3],
    pub a: [f64; 3],
    pub theta_s: [f64; N],
    pub theta_s_dot: [f64; N],
    pub theta_s_ddot: [f64; N],
    pub theta_x: [f64; N],
    pub theta_x_dot: [f64; N],
    pub theta_x_ddot: [f64; N],
    pub tau_applied: [f64; N],
    pub det_j_inx: f64,
    pub kinetic_energy: f64,
    pub power: f64,
    /// `τ·θ̇x` (W), the power the drives put in (c3p-model.md §10.2; = `power`).
    pub power_drive: f64,
    /// `−Q·q̇` (W, ≥ 0), the power the friction and the rolling resistance take out.
    pub power_dissipated: f64,
    /// The static normal loads `N_i` (N).
    pub normal_load: [f64; N],
    pub v_ref_eff: [f64; 3],
    pub e_int: [f64; 3],
    /// `der(e_int)`: the velocity error in mode 1, zero in mode 0.
    pub der_e_int: [f64; 3],
}

/// Number of output groups ([`Outputs::groups`]).
pub const N_GROUPS: usize = 20;

impl Outputs {
    /// Every output, by name (FMI 2.0 base names; `pose` is X, Y, φ), in the order of the fields:
    /// the one list that the checks for non-finite values and the flat views iterate.
    pub fn groups(&self) -> [(&'static str, &[f64]); N_GROUPS] {
        // Destructured without `..`: a new output that is not listed here does not compile.
        let Outputs {
            pose,
            v,
            v_body,
            a,
            theta_s,
            theta_s_dot,
            theta_s_ddot,
            theta_x,
            theta_x_dot,
            theta_x_ddot,
            tau_applied,
            det_j_inx,
            kinetic_energy,
            power,
            power_drive,
            power_dissipated,
            normal_load,
            v_ref_eff,
            e_int,
            der_e_int,
        } = self;
        [
            ("pose", pose),
            ("v", v),
            ("v_body", v_body),
            ("a", a),
            ("theta_s", theta_s),
            ("theta_s_dot", theta_s_dot),
            ("theta_s_ddot", theta_s_ddot),
            ("theta_x", theta_x),
            ("theta_x_dot", theta_x_dot),
            ("theta_x_ddot", theta_x_ddot),
            ("tau_applied", tau_applied),
            ("det_J_inx", std::slice::from_ref(det_j_inx)),
            ("kinetic_energy", std::slice::from_ref(kinetic_energy)),
            ("power", std::slice::from_ref(power)),
            ("power_drive", std::slice::from_ref(power_drive)),
            ("power_dissipated", std::slice::from_ref(power_dissipated)),
            ("normal_load", normal_load),
            ("v_ref_eff", v_ref_eff),
            ("e_int", e_int),
            ("der(e_int)", der_e_int),
        ]
    }
}

pub fn outputs(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> Outputs {
    let (q, pdot, e_int) = split(y);
    let p = &*mp.prepared();
    let ev = evaluate(mp, inp, t, y);
    let jx = gen::j_inx(p, &q);
    let js = gen::j_ins(p, &q);
    let g = gen::g_cs(p, &q, &pdot);
    let mut theta_s_ddot = [0.0; N];
    let mut theta_x_ddot = [0.0; N];
    for i in 0..N {
        theta_x_ddot[i] = dot(&jx[i], &ev.pdd) - g[i];
        theta_s_ddot[i] = dot(&js[i], &ev.pdd) - g[N + i];
    }
    let [(s, c)] = gen::sin_cos_batch([q[2]]); // the same bits on every platform
    let mut theta_s = [0.0; N];
    let mut theta_x = [0.0; N];
    theta_s.copy_from_slice(&q[3..3 + N]);
    theta_x.copy_from_slice(&q[3 + N..3 + 2 * N]);
    Outputs {
        pose: [q[0], q[1], q[2]],
        v: pdot,
        v_body: [c * pdot[0] + s * pdot[1], -s * pdot[0] + c * pdot[1], pdot[2]],
        a: ev.pdd,
        theta_s,
        theta_s_dot: ev.theta_s_dot,
        theta_s_ddot,
        theta_x,
        theta_x_dot: ev.theta_x_dot,
        theta_x_ddot,
        tau_applied: ev.tau,
        det_j_inx: det_j_inx(&jx),
        kinetic_energy: gen::kinetic_energy(p, &q, &pdot),
        power: dot(&ev.tau, &ev.theta_x_dot),
        power_drive: dot(&ev.tau, &ev.theta_x_dot),
        power_dissipated: gen::dissipated_power(p, &q, &pdot).0,
        normal_load: gen::normal_loads(p),
        v_ref_eff: inp.v_ref_at(t),
        e_int,
        der_e_int: ev.windup.de_int,
    }
}
