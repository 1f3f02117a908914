//! One evaluation of the model at `(t, y)` with the held inputs, in both modes: torque mode
//! through the generated `rhs`; the velocity loop of \[P\] Fig. 4 (sensed velocity, PI with
//! anti-windup, damped inverse dynamics) on the generated terms. The state derivative `ẏ`.

use crate::control::{axes_loop, desired_acceleration, dls_torque, sensed_velocity, AntiWindup, TorqueLimit};
use crate::inputs::Inputs;
use crate::linalg::{det, gram, mat_t_vec, mat_vec, Cholesky};
use crate::params::{FreshParams, ModelParams};
use crate::state::{all_finite, split, I_EINT, I_PDOT, NS};
use c3p_generated::{self as gen, N_CASTERS as N, N_Q};

/// One evaluation of the model at (t, y) with the held inputs.
#[derive(Clone, Copy, Debug)]
pub struct Eval {
    pub pdd: [f64; 3],
    pub theta_s_dot: [f64; N],
    pub theta_x_dot: [f64; N],
    /// Torques acting on the wheels after the limit (from the input in mode 0, the controller's
    /// in mode 1).
    pub tau: [f64; N],
    /// Before the axes loop and the limit: the input in mode 0, the DLS torque in mode 1.
    pub tau_dls: [f64; N],
    /// The torque limit's view of the command.
    pub limit: TorqueLimit,
    /// The velocity error `e = v_ref_eff − ṗ_meas` the PI law sees (zero in mode 0).
    pub velocity_error: [f64; 3],
    /// The anti-windup's view of the integrator: what the law uses and `d(e_int)/dt`.
    pub windup: AntiWindup,
}

pub fn evaluate(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> Eval {
    let (q, pdot, e_int) = split(y);
    let p = &*mp.prepared();
    if mp.mode != 1 {
        let limit = TorqueLimit::of(&inp.tau, mp.tau_max);
        let r = gen::rhs(p, &q, &pdot, &limit.tau);
        let windup = AntiWindup::inactive(&e_int);
        let (tsd, txd, tau, tau_dls) = (r.theta_s_dot, r.theta_x_dot, limit.tau, inp.tau);
        return Eval {
            pdd: r.pdd,
            theta_s_dot: tsd,
            theta_x_dot: txd,
            tau,
            tau_dls,
            limit,
            velocity_error: [0.0; 3],
            windup,
        };
    }
    let gen::Terms { j_inx: jx, j_ins: js, m_r: m, h_r: h } = gen::dynamics_terms(p, &q, &pdot);
    let tsd = mat_vec(&js, &pdot);
    let txd = mat_vec(&jx, &pdot);
    let nan3 = [f64::NAN; 3];
    let v_meas = sensed_velocity(&jx, &js, &txd, &tsd).unwrap_or(nan3);
    let v_ref = inp.v_ref_at(t);
    let e = [v_ref[0] - v_meas[0], v_ref[1] - v_meas[1], v_ref[2] - v_meas[2]];
    let windup = AntiWindup::of(&e_int, &e, &mp.e_int_max);
    let pdd_d = desired_acceleration(&inp.a_ref, &e, &windup.e_int, mp.k_p, mp.k_i);
    let Some(chol) = Cholesky::new(&m) else {
        let (tau, limit) = ([f64::NAN; N], TorqueLimit::of(&[f64::NAN; N], f64::MAX));
        return Eval {
            pdd: nan3,
            theta_s_dot: tsd,
            theta_x_dot: txd,
            tau,
            tau_dls: tau,
            limit,
            velocity_error: e,
            windup,
        };
    };
    // h_r is net of the modelled dissipation (the real model's), so the inverse dynamics
    // compensates it (c3p-model.md §10.3)
    let tau_dls = dls_torque(&jx, &chol, &h, &pdd_d, mp.lambda2);
    let limit = TorqueLimit::of(&axes_loop(&tau_dls, mp.k_ax, &jx, &v_ref, &txd), mp.tau_max);
    let tau = limit.tau;
    let f = mat_t_vec(&jx, &tau);
    let pdd = chol.solve(&[f[0] - h[0], f[1] - h[1], f[2] - h[2]]);
    Eval { pdd, theta_s_dot: tsd, theta_x_dot: txd, tau, tau_dls, limit, velocity_error: e, windup }
}

/// dy/dt.
pub fn derivative(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> [f64; NS] {
    derivative_of_eval(&evaluate(mp, inp, t, y), y)
}

/// [`derivative`] written into `dy` if every element is finite (true); otherwise `dy` is left as
/// it was (false). The same bits as [`derivative`]. The path of a Model Exchange right-hand
/// side: the prepared parameters are used without a check ([`FreshParams`]), and in mode 0 the
/// generated `rhs` reads `q` in place and its results are checked in place and written straight
/// into `dy` (no intermediate [`Eval`] or state-sized copies); mode 1 and parameters marked
/// stale take the general path out of line.
#[inline(always)]
pub fn finite_derivative_into(fp: &FreshParams, inp: &Inputs, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) -> bool {
    // the fast path is torque mode without a torque limit
    let Some(p) = fp.fresh_prepared().filter(|_| fp.mode != 1 && !fp.torque_limited()) else {
        return finite_derivative_general(fp, inp, t, y, dy);
    };
    // q and ṗ read in place
    let q: &[f64; N_Q] = y[..N_Q].try_into().expect("N_Q < NS");
    let pdot: &[f64; 3] = y[I_PDOT..I_PDOT + 3].try_into().expect("I_PDOT + 3 <= NS");
    let r = gen::rhs(p, q, pdot, &inp.tau);
    // `&`, not `&&`: one pass without early exits
    if !(all_finite(pdot) & all_finite(&r.pdd) & all_finite(&r.theta_s_dot) & all_finite(&r.theta_x_dot)) {
        return false;
    }
    // as derivative_of_eval with evaluate's mode 0 (AntiWindup::inactive: d(e_int)/dt = +0)
    dy[..3].copy_from_slice(pdot);
    dy[3..3 + N].copy_from_slice(&r.theta_s_dot);
    dy[3 + N..3 + 2 * N].copy_from_slice(&r.theta_x_dot);
    dy[I_PDOT..I_PDOT + 3].copy_from_slice(&r.pdd);
    dy[I_EINT..I_EINT + 3].copy_from_slice(&[0.0; 3]);
    true
}

/// [`finite_derivative_into`] through [`derivative`] (mode 1, or parameters marked stale).
#[inline(never)]
fn finite_derivative_general(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) -> bool {
    let d = derivative(mp, inp, t, y);
    if !all_finite(&d) {
        return false;
    }
    *dy = d;
    true
}

fn derivative_of_eval(ev: &Eval, y: &[f64; NS]) -> [f64; NS] {
    let mut dy = [0.0; NS];
    dy[0] = y[I_PDOT];
    dy[1] = y[I_PDOT + 1];
    dy[2] = y[I_PDOT + 2];
    dy[3..3 + N].copy_from_slice(&ev.theta_s_dot);
    dy[3 + N..3 + 2 * N].copy_from_slice(&ev.theta_x_dot);
    dy[I_PDOT..I_PDOT + 3].copy_from_slice(&ev.pdd);
    dy[I_EINT..I_EINT + 3].copy_from_slice(&ev.windup.de_int);
    dy
}

/// det J_inx for the square (3-caster) case; for N ≠ 3 the Gram determinant sqrt(det JᵀJ),
/// which is likewise zero exactly at the singular configurations.
pub fn det_j_inx(j: &[[f64; 3]; N]) -> f64 {
    if N == 3 {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            *row = j[i];
        }
        det(&m)
    } else {
        det(&gram(j)).max(0.0).sqrt()
    }
}

/// How far from singular the configuration is: |det J_inx| / ∏ ‖column j of J_inx‖ ∈ [0, 1]
/// (Hadamard's bound on the Gram determinant, square-rooted): 0 at a singular configuration,
/// 1 when the columns are orthogonal. Dimensionless, so one threshold fits every geometry.
pub fn conditioning(mp: &ModelParams, y: &[f64; NS]) -> f64 {
    let (q, _, _) = split(y);
    let jx = gen::j_inx(&mp.prepared(), &q);
    let g = gram(&jx);
    let norms: f64 = (0..3).map(|j| g[j][j]).product();
    let d = det(&g);
    // a zero column (θs = 0 leaves X undriven) makes both zero: no 0/0, which would raise the
    // invalid-operation trap of an importer that enables floating-point exceptions
    if !(norms > 0.0 && d > 0.0) {
        return 0.0;
    }
    let c = (d / norms).sqrt();
    if c.is_finite() {
        c.min(1.0)
    } else {
        0.0
    }
}

/// The platform velocity direction the wheels drive least at this configuration: the unit
/// eigenvector of `J_inxᵀ J_inx` of its smallest eigenvalue, which is the null space of J_inx
/// where the configuration is singular (at the default start θs = 0, the X axis: all wheels roll
/// along Y). A velocity error along it cannot be driven away while the configuration stays.
pub fn unactuated_direction(mp: &ModelParams, y: &[f64; NS]) -> [f64; 3] {
    let (q, _, _) = split(y);
    let jx = gen::j_inx(&mp.prepared(), &q);
    let g = crate::linalg::to_na(&gram(&jx));
    let eig = nalgebra::SymmetricEigen::new(g);
    let k = eig.eigenvalues.imin();
    let n = eig.eigenvectors.column(k);
    [n[0], n[1], n[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// States like the bench's: angles anywhere, speeds and integrator of order one.
    fn states() -> Vec<[f64; NS]> {
        let mut s = 0x5EED_u64;
        let mut u = |lo: f64, hi: f64| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        };
        (0..32)
            .map(|_| {
                let mut y = [0.0; NS];
                y[..N_Q].iter_mut().for_each(|v| *v = u(-4.0, 4.0));
                y[I_PDOT..].iter_mut().for_each(|v| *v = u(-1.0, 1.0));
                y
            })
            .collect()
    }

    fn bits(d: &[f64; NS]) -> Vec<u64> {
        d.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn finite_derivative_into_is_derivative_bit_for_bit() {
        let inp = Inputs {
            tau: std::array::from_fn(|i| 0.3 - 0.2 * i as f64),
            v_ref: [0.1, 0.2, -0.3],
            a_ref: [0.0, 0.17, 0.0],
            t_set: [0.0; 3],
        };
        for mode in [0, 1] {
            let mut fp = FreshParams::new(ModelParams { mode, k_p: 4.0, k_i: 2.0, ..ModelParams::default() });
            for stale in [false, true] {
                if stale {
                    fp.phys.d = 0.05; // marked stale, not refreshed: the checked path
                    assert!(fp.fresh_prepared().is_none());
                }
                for y in states() {
                    let mut dy = [f64::NAN; NS];
                    assert!(finite_derivative_into(&fp, &inp, 0.25, &y, &mut dy), "mode {mode}");
                    assert_eq!(bits(&dy), bits(&derivative(&fp, &inp, 0.25, &y)), "mode {mode}, stale {stale}");
                }
            }
        }
    }

    #[test]
    fn a_non_finite_derivative_is_not_written() {
        let fp = FreshParams::default();
        let inp = Inputs { tau: [f64::MAX; N], ..Inputs::new(0.0) };
        let y = states()[3];
        assert!(derivative(&fp, &inp, 0.0, &y).iter().any(|v| !v.is_finite()));
        let mut dy = [7.0; NS];
        assert!(!finite_derivative_into(&fp, &inp, 0.0, &y, &mut dy));
        assert_eq!(dy, [7.0; NS], "left as it was");
    }
}
