//! One evaluation of the slip model and its exact Jacobian, both modes.
//!
//! Mode 0: the input torques (through the limit) drive `M q̈ = B τ + Q_c + Q_d − G`.
//! Mode 1 (c3p-model.md §11): the loop senses `q` and the wheel and steering rates, takes the
//! platform velocity of eq. (5), `ṗ_s = A⁺ [θ̇x; θ̇s]` (`A = [J_inx; J_ins]`), and runs the
//! no-slip loop on it: PI with anti-windup and the damped inverse dynamics of the no-slip model
//! at `(q, ṗ_s)` ([`crate::dynamics::evaluate`] on the state `(q, ṗ_s, ∫e)`), then the axes
//! loop with the measured wheel rates and the limit. The true velocity is not sensed.
//!
//! The Jacobian chains exact pieces: the generated `rhs_jacobian` of the unconstrained model,
//! the no-slip loop's tangent ([`crate::tangent::Linearization`]) for `τ_DLS` and `d(∫e)/dt`,
//! and `dṗ_s = (AᵀA)⁻¹ (dAᵀ r − Aᵀ dA ṗ_s) + A⁺ d[θ̇x; θ̇s]` (`r` the eq. (5) residual, `dA`
//! from the generated `terms_jacobian`); the limit and the anti-windup with the slopes of the
//! piece evaluated.

use super::params::SlipParams;
use super::state::{split, I_EINT, I_QDOT, NS};
use crate::control::{axes_loop, sensed_velocity, AntiWindup, TorqueLimit};
use crate::inputs::Inputs;
use crate::linalg::{dot, gram, Cholesky};
use crate::params::ModelParams;
use crate::tangent::{Direction, Linearization};
use c3p_generated::c3p_slip::unconstrained::{self, PreparedParams};
use c3p_generated::{self as gen, N_CASTERS as N, N_Q};

/// One evaluation of the slip model at `(t, y)` with the held inputs.
#[derive(Clone, Copy, Debug)]
pub struct SlipEval {
    pub qdd: [f64; N_Q],
    /// The torques on the wheels, after the limit.
    pub tau: [f64; N],
    /// Before the limit: the input (mode 0) or the loop's command (mode 1).
    pub tau_cmd: [f64; N],
    pub limit: TorqueLimit,
    /// The platform velocity of eq. (5) from the wheel and steering rates (what the loop sees).
    pub v_sensed: [f64; 3],
    /// The eq. (5) residual `[θ̇x; θ̇s] − A ṗ_s` (wheels first): zero while no wheel slips.
    pub residual: [f64; 2 * N],
    /// `e = v_ref − ṗ_s` (mode 1; zero in mode 0).
    pub velocity_error: [f64; 3],
    pub windup: AntiWindup,
}

/// The sensing of eq. (5) at `(q, q̇)`: `J_inx`, `J_ins`, `ṗ_s` and the residual.
struct Sensed {
    j_inx: [[f64; 3]; N],
    j_ins: [[f64; 3]; N],
    v: [f64; 3],
    residual: [f64; 2 * N],
}

fn rates(qdot: &[f64; N_Q]) -> ([f64; N], [f64; N]) {
    (std::array::from_fn(|i| qdot[3 + i]), std::array::from_fn(|i| qdot[3 + N + i]))
}

fn sense(mp: &ModelParams, q: &[f64; N_Q], qdot: &[f64; N_Q]) -> Sensed {
    let p = mp.prepared();
    let (j_inx, j_ins) = (gen::j_inx(&p, q), gen::j_ins(&p, q));
    let (tsd, txd) = rates(qdot);
    let v = sensed_velocity(&j_inx, &j_ins, &txd, &tsd).unwrap_or([f64::NAN; 3]);
    let residual =
        std::array::from_fn(|r| if r < N { txd[r] - dot(&j_inx[r], &v) } else { tsd[r - N] - dot(&j_ins[r - N], &v) });
    Sensed { j_inx, j_ins, v, residual }
}

/// The controller's model: the no-slip loop alone (its own axes loop and limit off: the slip
/// model closes those with the measured wheel rates).
fn controller_model(mp: &ModelParams) -> ModelParams {
    ModelParams { mode: 1, k_ax: 0.0, tau_max: f64::MAX, ..*mp }
}

/// The no-slip state the loop sees: `(q, ṗ_s, ∫e)`.
fn loop_state(q: &[f64; N_Q], v_s: &[f64; 3], e_int: &[f64; 3]) -> [f64; crate::NS] {
    let mut y = [0.0; crate::NS];
    y[..N_Q].copy_from_slice(q);
    y[crate::I_PDOT..crate::I_PDOT + 3].copy_from_slice(v_s);
    y[crate::I_EINT..crate::I_EINT + 3].copy_from_slice(e_int);
    y
}

pub fn evaluate(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> SlipEval {
    let mp = &sp.base;
    let (q, qdot, e_int) = split(y);
    let s = sense(mp, &q, &qdot);
    let (tau_cmd, velocity_error, windup) = if mp.mode != 1 {
        (inp.tau, [0.0; 3], AntiWindup::inactive(&e_int))
    } else {
        let ev = crate::dynamics::evaluate(&controller_model(mp), inp, t, &loop_state(&q, &s.v, &e_int));
        let txd = rates(&qdot).1;
        (axes_loop(&ev.tau_dls, mp.k_ax, &s.j_inx, &inp.v_ref_at(t), &txd), ev.velocity_error, ev.windup)
    };
    let limit = TorqueLimit::of(&tau_cmd, mp.tau_max);
    let qdd = unconstrained::rhs(pp, &q, &qdot, &limit.tau);
    SlipEval { qdd, tau: limit.tau, tau_cmd, limit, v_sensed: s.v, residual: s.residual, velocity_error, windup }
}

/// `dy/dt = (q̇, q̈, d(∫e)/dt)`.
pub fn derivative(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> [f64; NS] {
    let ev = evaluate(sp, pp, inp, t, y);
    let mut dy = [0.0; NS];
    dy[..N_Q].copy_from_slice(&y[I_QDOT..I_QDOT + N_Q]);
    dy[I_QDOT..I_QDOT + N_Q].copy_from_slice(&ev.qdd);
    dy[I_EINT..I_EINT + 3].copy_from_slice(&ev.windup.de_int);
    dy
}

/// `Σ_m T[i][k][m] dq_m`.
fn along(t: &[[[f64; N_Q]; 3]; N], dq: &[f64; N_Q]) -> [[f64; 3]; N] {
    std::array::from_fn(|i| std::array::from_fn(|k| dot(&t[i][k], dq)))
}

/// Number of inputs `(τ, v_ref, a_ref)`, the knowns beside the states.
pub const N_INPUTS: usize = N + 6;

/// The exact Jacobian of [`derivative`]: `∂ẏ/∂y` and `∂ẏ/∂t` (the reference's ramp).
pub fn jacobian(
    sp: &SlipParams,
    pp: &PreparedParams,
    inp: &Inputs,
    t: f64,
    y: &[f64; NS],
) -> ([[f64; NS]; NS], [f64; NS]) {
    let j = partials(sp, pp, inp, t, y, false);
    (j.d_dy, j.d_dt)
}

/// The partials of `ẏ` at one point.
#[derive(Clone, Copy, Debug)]
pub struct SlipJacobian {
    /// `∂ẏ/∂y`.
    pub d_dy: [[f64; NS]; NS],
    /// `∂ẏ/∂u`, `u = (τ, v_ref, a_ref)` ([`N_INPUTS`] columns; `v_ref` as set at `t_set`).
    pub d_du: [[f64; N_INPUTS]; NS],
    /// `∂ẏ/∂t` (the reference in effect moves at `a_ref`).
    pub d_dt: [f64; NS],
    /// With the inputs' columns only: `∂τ/∂y`, `∂τ/∂u` of the applied torques and `∂ṗ_s/∂y` of
    /// the sensed velocity (what the outputs' tangents chain; zero otherwise).
    pub d_tau_dy: [[f64; NS]; N],
    pub d_tau_du: [[f64; N_INPUTS]; N],
    pub d_v_sensed_dy: [[f64; NS]; 3],
}

impl SlipJacobian {
    const fn filled(x: f64) -> SlipJacobian {
        SlipJacobian {
            d_dy: [[x; NS]; NS],
            d_du: [[x; N_INPUTS]; NS],
            d_dt: [x; NS],
            d_tau_dy: [[x; NS]; N],
            d_tau_du: [[x; N_INPUTS]; N],
            d_v_sensed_dy: [[x; NS]; 3],
        }
    }
}

/// The sensed velocity's slopes `∂ṗ_s/∂y` (rows: its three components): `(AᵀA)⁻¹ (dAᵀ r − Aᵀ dA
/// ṗ_s)` along `q`, `A⁺` along the wheel and steering rates; `None` where `AᵀA` is singular.
fn sensed_partials(s: &Sensed, tj: &gen::TermsJacobian) -> Option<[[f64; NS]; 3]> {
    let mut ata = gram(&s.j_inx);
    for (r, br) in ata.iter_mut().zip(gram(&s.j_ins)) {
        for (x, y) in r.iter_mut().zip(br) {
            *x += y;
        }
    }
    let ata = Cholesky::new(&ata)?;
    let a_row = |r: usize| if r < N { s.j_inx[r] } else { s.j_ins[r - N] };
    let mut d = [[0.0; NS]; 3];
    let mut put = |col: usize, v: [f64; 3]| (0..3).for_each(|k| d[k][col] = v[k]);
    for m in 0..N_Q {
        let dq: [f64; N_Q] = std::array::from_fn(|k| if k == m { 1.0 } else { 0.0 });
        let (djx, djs) = (along(&tj.d_j_inx_dq, &dq), along(&tj.d_j_ins_dq, &dq));
        let mut b = [0.0; 3];
        for r in 0..2 * N {
            let (a, da) = (a_row(r), if r < N { djx[r] } else { djs[r - N] });
            let da_v = dot(&da, &s.v);
            for k in 0..3 {
                b[k] += da[k] * s.residual[r] - a[k] * da_v;
            }
        }
        put(m, ata.solve(&b));
    }
    for r in 0..2 * N {
        // the rate of row r of A: θ̇x_r (wheels) or θ̇s_(r−N) (steering)
        put(if r < N { I_QDOT + 3 + N + r } else { I_QDOT + 3 + (r - N) }, ata.solve(&a_row(r)));
    }
    Some(d)
}

/// [`jacobian`] with the inputs' columns: in mode 0 the torques' (slope 0 on a limited wheel),
/// in mode 1 the reference's.
pub fn jacobian_with_inputs(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> SlipJacobian {
    partials(sp, pp, inp, t, y, true)
}

/// The partials, with the inputs' columns or without (left zero: what the integrator needs).
fn partials(sp: &SlipParams, pp: &PreparedParams, inp: &Inputs, t: f64, y: &[f64; NS], inputs: bool) -> SlipJacobian {
    let mp = &sp.base;
    let (q, qdot, e_int) = split(y);
    let ev = evaluate(sp, pp, inp, t, y);
    let (_, jac) = unconstrained::rhs_jacobian(pp, &q, &qdot, &ev.tau);
    let mut out = SlipJacobian::filled(0.0);
    for k in 0..N_Q {
        out.d_dy[k][I_QDOT + k] = 1.0;
        for m in 0..N_Q {
            out.d_dy[I_QDOT + k][m] = jac.d_qdd_dq[k][m];
            out.d_dy[I_QDOT + k][I_QDOT + m] = jac.d_qdd_dqdot[k][m];
        }
    }
    if mp.mode != 1 {
        if inputs {
            for i in (0..N).filter(|&i| !ev.limit.limited[i]) {
                out.d_tau_du[i][i] = 1.0;
                for k in 0..N_Q {
                    out.d_du[I_QDOT + k][i] = jac.d_qdd_dtau[k][i];
                }
            }
            let s = sense(mp, &q, &qdot);
            let (_, _, tj) = gen::terms_jacobian(&mp.prepared(), &q, &s.v);
            match sensed_partials(&s, &tj) {
                Some(d) => out.d_v_sensed_dy = d,
                None => out.d_v_sensed_dy = [[f64::NAN; NS]; 3],
            }
        }
        return out;
    }
    // The loop's columns: how each known moves τ and d(∫e)/dt, then q̈ through ∂q̈/∂τ.
    let s = sense(mp, &q, &qdot);
    let lin = Linearization::at(&controller_model(mp), inp, t, &loop_state(&q, &s.v, &e_int));
    let tj = lin.terms_jacobian();
    let Some(dvs) = sensed_partials(&s, tj) else {
        return SlipJacobian::filled(f64::NAN);
    };
    if inputs {
        out.d_v_sensed_dy = dvs;
    }
    let v_ref = inp.v_ref_at(t);
    // One column from a direction of the knowns: the no-slip loop state (dq, dṗ_s, d∫e), the
    // measured wheel rates and the reference; its entries of the q̈ and d(∫e)/dt rows.
    let column = |dir: &LoopDirection| -> ([(usize, f64); N_Q + 3], [f64; N]) {
        let mut y = [0.0; crate::NS];
        y[..N_Q].copy_from_slice(&dir.dq);
        y[crate::I_PDOT..crate::I_PDOT + 3].copy_from_slice(&dir.dv_s);
        y[crate::I_EINT..crate::I_EINT + 3].copy_from_slice(&dir.de_int);
        let (dy, dtau_dls) =
            lin.along_dy_tau(&Direction { y, v_ref: dir.dv_ref, a_ref: dir.da_ref, ..Direction::default() });
        let djx = along(&tj.d_j_inx_dq, &dir.dq);
        // the reference in effect moves with v_ref and, over t − t_set, with a_ref
        let dv_eff: [f64; 3] = std::array::from_fn(|k| dir.dv_ref[k] + dir.da_ref[k] * (t - inp.t_set[k]));
        let dtau_cmd: [f64; N] = std::array::from_fn(|i| {
            dtau_dls[i] + mp.k_ax * (dot(&djx[i], &v_ref) + dot(&s.j_inx[i], &dv_eff) - dir.dtxd[i])
        });
        let dtau = ev.limit.d_tau(&dtau_cmd);
        let entries = std::array::from_fn(|r| match r {
            r if r < N_Q => (I_QDOT + r, (0..N).map(|i| jac.d_qdd_dtau[r][i] * dtau[i]).sum()),
            r => (I_EINT + r - N_Q, dy[crate::I_EINT + r - N_Q]),
        });
        (entries, dtau)
    };
    let unit = |k: usize| -> [f64; 3] { std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 }) };
    // the loop's model reads q only where its terms' partials are not zero (φ and the steering
    // angles: the pose and the wheel angles do not enter J_inx, J_ins, M_r, h_r)
    let reads = |m: usize| {
        let nz = |x: &f64| *x != 0.0;
        tj.d_j_inx_dq.iter().chain(&tj.d_j_ins_dq).chain(&tj.d_m_r_dq).flatten().any(|c| nz(&c[m]))
            || tj.d_h_r_dq.iter().any(|r| nz(&r[m]))
    };
    let dv_s_of = |col: usize| -> [f64; 3] { std::array::from_fn(|k| dvs[k][col]) };
    // the q columns, then the wheel and steering rates' (what eq. (5) reads)
    let rate_cols = (0..2 * N).map(|r| if r < N { I_QDOT + 3 + N + r } else { I_QDOT + 3 + (r - N) });
    for col in (0..N_Q).filter(|&m| reads(m)).chain(rate_cols) {
        let mut dir = LoopDirection { dv_s: dv_s_of(col), ..LoopDirection::ZERO };
        if col < N_Q {
            dir.dq[col] = 1.0;
        } else if col >= I_QDOT + 3 + N {
            dir.dtxd[col - I_QDOT - 3 - N] = 1.0;
        }
        let (entries, dtau) = column(&dir);
        for (row, v) in entries {
            out.d_dy[row][col] += v;
        }
        (0..N).filter(|_| inputs).for_each(|i| out.d_tau_dy[i][col] = dtau[i]);
    }
    for k in 0..3 {
        let (entries, dtau) = column(&LoopDirection { de_int: unit(k), ..LoopDirection::ZERO });
        for (row, v) in entries {
            out.d_dy[row][I_EINT + k] += v;
        }
        if !inputs {
            continue;
        }
        (0..N).for_each(|i| out.d_tau_dy[i][I_EINT + k] = dtau[i]);
        for (col, dir) in [
            (N + k, LoopDirection { dv_ref: unit(k), ..LoopDirection::ZERO }),
            (N + 3 + k, LoopDirection { da_ref: unit(k), ..LoopDirection::ZERO }),
        ] {
            let (entries, dtau) = column(&dir);
            for (row, v) in entries {
                out.d_du[row][col] += v;
            }
            (0..N).for_each(|i| out.d_tau_du[i][col] = dtau[i]);
        }
    }
    // d/dt: the reference in effect moves at a_ref
    for (row, v) in column(&LoopDirection { dv_ref: inp.a_ref, ..LoopDirection::ZERO }).0 {
        out.d_dt[row] += v;
    }
    out
}

/// A direction of what the mode-1 loop reads.
struct LoopDirection {
    dq: [f64; N_Q],
    dv_s: [f64; 3],
    de_int: [f64; 3],
    /// The measured wheel rates (the axes loop reads them directly).
    dtxd: [f64; N],
    dv_ref: [f64; 3],
    da_ref: [f64; 3],
}

impl LoopDirection {
    const ZERO: LoopDirection = LoopDirection {
        dq: [0.0; N_Q],
        dv_s: [0.0; 3],
        de_int: [0.0; 3],
        dtxd: [0.0; N],
        dv_ref: [0.0; 3],
        da_ref: [0.0; 3],
    };
}
