//! The exact linearization of the slip model at a point: `A = ∂ẏ/∂y`, `B = ∂ẏ/∂u` and the
//! outputs' `C = ∂o/∂y`, `D = ∂o/∂u` (`o`: [`SlipOutputs::groups`] flattened, `u = (τ, v_ref,
//! a_ref)` with the reference as set at the point, as in Model Exchange). The outputs' tangents
//! chain the state derivative's partials ([`jacobian_with_inputs`]: q̈, `d(∫e)/dt`, the applied
//! torques, the sensed velocity) with the generated partials of the contact quantities, of `T`
//! and of `P_diss` (`output_partials`), by the product rule: exact, no differences.

use super::dynamics::{evaluate, jacobian_with_inputs, N_INPUTS};
use super::outputs::SlipOutputs;
use super::params::SlipParams;
use super::state::{split, I_EINT, I_QDOT, NS};
use crate::inputs::Inputs;
use crate::linalg::dot;
use c3p_generated::c3p_slip::unconstrained::{self, PreparedParams};
use c3p_generated::{self as gen, N_CASTERS as N, N_Q};

/// Number of outputs (scalars) of [`SlipOutputs::groups`].
pub const N_OUT: usize = 3 + 3 + 3 + 3 + 5 * N + 2 * N + 1 + 4 * N + 4 + N + 9;

/// `(A, B, C, D)` at `(t, y)` with the held inputs, row-major: `A` NS × NS, `B` NS × N_INPUTS,
/// `C` N_OUT × NS, `D` N_OUT × N_INPUTS.
pub struct SlipLinearization {
    pub a: Vec<[f64; NS]>,
    pub b: Vec<[f64; N_INPUTS]>,
    pub c: Vec<[f64; NS]>,
    pub d: Vec<[f64; N_INPUTS]>,
}

pub fn linearize(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> SlipLinearization {
    let j = jacobian_with_inputs(sp, pp, inp, t, y);
    let (q, qdot, _) = split(y);
    let ev = evaluate(sp, pp, inp, t, y);
    let op = unconstrained::output_partials(pp, &q, &qdot);
    let c = unconstrained::contact(pp, &q, &qdot);
    let p = sp.base.prepared();
    let (_, _, tj) = gen::terms_jacobian(&p, &q, &ev.v_sensed);
    let (jx, js) = (gen::j_inx(&p, &q), gen::j_ins(&p, &q));
    let txd: [f64; N] = std::array::from_fn(|i| qdot[3 + N + i]);
    let mut cm = vec![[0.0; NS]; N_OUT];
    let mut dm = vec![[0.0; N_INPUTS]; N_OUT];
    // one column of the knowns: a state (col < NS) or an input
    for col in 0..NS + N_INPUTS {
        let unit = |k: usize| if col == k { 1.0 } else { 0.0 };
        let dq: [f64; N_Q] = std::array::from_fn(unit);
        let dv: [f64; N_Q] = std::array::from_fn(|k| unit(I_QDOT + k));
        let de: [f64; 3] = std::array::from_fn(|k| unit(I_EINT + k));
        let du: [f64; N_INPUTS] = std::array::from_fn(|k| unit(NS + k));
        let of = |row: &[f64; NS], urow: &[f64; N_INPUTS]| if col < NS { row[col] } else { urow[col - NS] };
        let dy: [f64; NS] = std::array::from_fn(|r| of(&j.d_dy[r], &j.d_du[r]));
        let dtau: [f64; N] = std::array::from_fn(|i| of(&j.d_tau_dy[i], &j.d_tau_du[i]));
        let dv_s: [f64; 3] = std::array::from_fn(|k| if col < NS { j.d_v_sensed_dy[k][col] } else { 0.0 });
        // the eq. (5) residual r = [θ̇x; θ̇s] − A ṗ_s and its norm
        let djx: [[f64; 3]; N] = std::array::from_fn(|i| std::array::from_fn(|k| dot(&tj.d_j_inx_dq[i][k], &dq)));
        let djs: [[f64; 3]; N] = std::array::from_fn(|i| std::array::from_fn(|k| dot(&tj.d_j_ins_dq[i][k], &dq)));
        let dres: [f64; 2 * N] = std::array::from_fn(|r| {
            let (a, da, drate) =
                if r < N { (jx[r], djx[r], dv[3 + N + r]) } else { (js[r - N], djs[r - N], dv[3 + r - N]) };
            drate - dot(&da, &ev.v_sensed) - dot(&a, &dv_s)
        });
        let norm = dot(&ev.residual, &ev.residual).sqrt();
        let dnorm = if norm > 0.0 { dot(&ev.residual, &dres) / norm } else { 0.0 };
        let along = |dq_row: &[f64; N_Q], dv_row: &[f64; N_Q]| dot(dq_row, &dq) + dot(dv_row, &dv);
        let contact: [[f64; N]; 4] = [
            std::array::from_fn(|i| along(&op.d_slip_long_dq[i], &op.d_slip_long_dqdot[i])),
            std::array::from_fn(|i| along(&op.d_slip_lat_dq[i], &op.d_slip_lat_dqdot[i])),
            std::array::from_fn(|i| along(&op.d_force_long_dq[i], &op.d_force_long_dqdot[i])),
            std::array::from_fn(|i| along(&op.d_force_lat_dq[i], &op.d_force_lat_dqdot[i])),
        ];
        let d_power_slip = -(0..N)
            .map(|i| {
                contact[2][i] * c.slip_long[i]
                    + c.force_long[i] * contact[0][i]
                    + contact[3][i] * c.slip_lat[i]
                    + c.force_lat[i] * contact[1][i]
            })
            .sum::<f64>();
        let dtxd: [f64; N] = std::array::from_fn(|i| dv[3 + N + i]);
        let d_v_ref_eff: [f64; 3] = std::array::from_fn(|k| du[N + k] + du[N + 3 + k] * (t - inp.t_set[k]));
        let tangent = SlipOutputs {
            pose: [dq[0], dq[1], dq[2]],
            v: [dv[0], dv[1], dv[2]],
            v_sensed: dv_s,
            a: [dy[I_QDOT], dy[I_QDOT + 1], dy[I_QDOT + 2]],
            theta_s: std::array::from_fn(|i| dq[3 + i]),
            theta_s_dot: std::array::from_fn(|i| dv[3 + i]),
            theta_x: std::array::from_fn(|i| dq[3 + N + i]),
            theta_x_dot: dtxd,
            tau_applied: dtau,
            slip_residual: dres,
            slip_indicator: dnorm,
            slip_long: contact[0],
            slip_lat: contact[1],
            friction_force_long: contact[2],
            friction_force_lat: contact[3],
            power_slip: d_power_slip,
            power_drive: dot(&dtau, &txd) + dot(&ev.tau, &dtxd),
            power_dissipated: along(&op.d_power_dissipated_dq, &op.d_power_dissipated_dqdot),
            kinetic_energy: along(&op.d_kinetic_energy_dq, &op.d_kinetic_energy_dqdot),
            normal_load: [0.0; N],
            v_ref_eff: d_v_ref_eff,
            e_int: de,
            der_e_int: [dy[I_EINT], dy[I_EINT + 1], dy[I_EINT + 2]],
        };
        let flat: Vec<f64> = tangent.groups().iter().flat_map(|(_, v)| v.iter().copied()).collect();
        debug_assert_eq!(flat.len(), N_OUT);
        for (r, v) in flat.into_iter().enumerate() {
            if col < NS {
                cm[r][col] = v;
            } else {
                dm[r][col - NS] = v;
            }
        }
    }
    SlipLinearization { a: j.d_dy.to_vec(), b: j.d_du.to_vec(), c: cm, d: dm }
}
