//! The emitted Jacobians against 4th-order central differences of the emitted model functions,
//! at random states and parameters (a consistency check inside the generated crate; the
//! independent reference is the sympy derivation in `tests/`). Also: every entry the pattern
//! calls zero is exactly zero.

#![allow(clippy::needless_range_loop)] // index loops read like the matrices they check

use c3p_generated::*;

use c3p_testkit::Rng;

fn random_case(rng: &mut Rng) -> (PreparedParams, [f64; N_Q], [f64; 3], [f64; N_CASTERS]) {
    let base = Params::DEFAULT;
    let s = |rng: &mut Rng, v: f64| v * rng.range(0.7, 1.3);
    let p = Params {
        h: s(rng, base.h),
        d: s(rng, base.d),
        r: s(rng, base.r),
        m_p: s(rng, base.m_p),
        i_p: s(rng, base.i_p),
        m_w: s(rng, base.m_w),
        i_wx: s(rng, base.i_wx),
        i_wz: s(rng, base.i_wz),
        m_l: s(rng, base.m_l),
        i_l: s(rng, base.i_l),
        e_l: rng.range(0.1, 0.9),
        ..base
    };
    let mut q = [0.0; N_Q];
    for v in q.iter_mut() {
        *v = rng.range(-4.0, 4.0);
    }
    let pdot = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-2.0, 2.0)];
    let mut tau = [0.0; N_CASTERS];
    for v in tau.iter_mut() {
        *v = rng.range(-1.0, 1.0);
    }
    (p.prepare(), q, pdot, tau)
}

/// 4th-order central difference of `f` (a flat vector function) along unit direction `dir` of `x`.
fn fd<const K: usize>(f: &dyn Fn(&[f64; K]) -> Vec<f64>, x: &[f64; K], dir: usize) -> Vec<f64> {
    let h = 1e-3 * x[dir].abs().max(1.0);
    let at = |s: f64| {
        let mut y = *x;
        y[dir] += s * h;
        f(&y)
    };
    let (a, b, c, d) = (at(-2.0), at(-1.0), at(1.0), at(2.0));
    (0..a.len()).map(|i| (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h)).collect()
}

fn close(what: &str, got: f64, want: f64, scale: f64) {
    let tol = 1e-7 * scale.max(1.0);
    assert!((got - want).abs() <= tol, "{what}: emitted {got:e}, differences {want:e} (tol {tol:e})");
}

fn rhs_flat(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3], tau: &[f64; N_CASTERS]) -> Vec<f64> {
    let r = rhs(p, q, pdot, tau);
    r.pdd.iter().chain(&r.theta_s_dot).chain(&r.theta_x_dot).copied().collect()
}

#[test]
fn rhs_jacobian_matches_differences_of_rhs() {
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    for _ in 0..40 {
        let (p, q, pdot, tau) = random_case(&mut rng);
        let (r, j) = rhs_jacobian(&p, &q, &pdot, &tau);
        assert_eq!(r, rhs(&p, &q, &pdot, &tau), "values of rhs_jacobian are those of rhs");
        for m in 0..N_Q {
            let d = fd(&|y: &[f64; N_Q]| rhs_flat(&p, y, &pdot, &tau), &q, m);
            let scale = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for k in 0..3 {
                close(&format!("dpdd[{k}]/dq[{m}]"), j.d_pdd_dq[k][m], d[k], scale);
            }
            for i in 0..N_CASTERS {
                close(&format!("dtsd[{i}]/dq[{m}]"), j.d_theta_s_dot_dq[i][m], d[3 + i], scale);
                close(&format!("dtxd[{i}]/dq[{m}]"), j.d_theta_x_dot_dq[i][m], d[3 + N_CASTERS + i], scale);
            }
        }
        for kk in 0..3 {
            let d = fd(&|y: &[f64; 3]| rhs_flat(&p, &q, y, &tau), &pdot, kk);
            let scale = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for k in 0..3 {
                close(&format!("dpdd[{k}]/dpdot[{kk}]"), j.d_pdd_dpdot[k][kk], d[k], scale);
            }
            for i in 0..N_CASTERS {
                close("dtsd/dpdot", j.d_theta_s_dot_dpdot[i][kk], d[3 + i], scale);
                close("dtxd/dpdot", j.d_theta_x_dot_dpdot[i][kk], d[3 + N_CASTERS + i], scale);
            }
        }
        for t in 0..N_CASTERS {
            let d = fd(&|y: &[f64; N_CASTERS]| rhs_flat(&p, &q, &pdot, y), &tau, t);
            for k in 0..3 {
                close(&format!("dpdd[{k}]/dtau[{t}]"), j.d_pdd_dtau[k][t], d[k], 1.0);
            }
        }
    }
}

fn terms_flat(p: &PreparedParams, q: &[f64; N_Q], pdot: &[f64; 3]) -> Vec<f64> {
    let t = dynamics_terms(p, q, pdot);
    let g = g_cs(p, q, pdot);
    let mut v: Vec<f64> = t.j_inx.iter().flatten().copied().collect();
    v.extend(t.j_ins.iter().flatten());
    v.extend(t.m_r.iter().flatten());
    v.extend(t.h_r);
    v.extend(g);
    v
}

#[test]
fn terms_jacobian_matches_differences_of_the_terms() {
    let mut rng = Rng::new(0x1234_5678_9abc_def1);
    let n = N_CASTERS;
    for _ in 0..40 {
        let (p, q, pdot, _) = random_case(&mut rng);
        let (terms, g, j) = terms_jacobian(&p, &q, &pdot);
        assert_eq!(terms, dynamics_terms(&p, &q, &pdot));
        assert_eq!(g, g_cs(&p, &q, &pdot));
        let o_js = 3 * n;
        let o_m = 6 * n;
        let o_h = o_m + 9;
        let o_g = o_h + 3;
        for m in 0..N_Q {
            let d = fd(&|y: &[f64; N_Q]| terms_flat(&p, y, &pdot), &q, m);
            let scale = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for i in 0..n {
                for k in 0..3 {
                    close("dJx/dq", j.d_j_inx_dq[i][k][m], d[3 * i + k], scale);
                    close("dJs/dq", j.d_j_ins_dq[i][k][m], d[o_js + 3 * i + k], scale);
                }
            }
            for a in 0..3 {
                for b in 0..3 {
                    close("dM/dq", j.d_m_r_dq[a][b][m], d[o_m + 3 * a + b], scale);
                }
                close("dh/dq", j.d_h_r_dq[a][m], d[o_h + a], scale);
            }
            for r in 0..2 * n {
                close("dg/dq", j.d_g_cs_dq[r][m], d[o_g + r], scale);
            }
        }
        for kk in 0..3 {
            let d = fd(&|y: &[f64; 3]| terms_flat(&p, &q, y), &pdot, kk);
            let scale = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for a in 0..3 {
                close("dh/dpdot", j.d_h_r_dpdot[a][kk], d[o_h + a], scale);
            }
            for r in 0..2 * n {
                close("dg/dpdot", j.d_g_cs_dpdot[r][kk], d[o_g + r], scale);
            }
        }
    }
}

#[test]
fn entries_the_patterns_call_zero_are_zero() {
    let mut rng = Rng::new(42);
    for _ in 0..20 {
        let (p, q, pdot, tau) = random_case(&mut rng);
        let (_, j) = rhs_jacobian(&p, &q, &pdot, &tau);
        let nz = RHS_JACOBIAN_NZ;
        for k in 0..3 {
            for m in 0..N_Q {
                assert!(nz.d_pdd_dq[k][m] || j.d_pdd_dq[k][m] == 0.0);
            }
        }
        for i in 0..N_CASTERS {
            for m in 0..N_Q {
                assert!(nz.d_theta_s_dot_dq[i][m] || j.d_theta_s_dot_dq[i][m] == 0.0);
                assert!(nz.d_theta_x_dot_dq[i][m] || j.d_theta_x_dot_dq[i][m] == 0.0);
            }
        }
        let (_, _, t) = terms_jacobian(&p, &q, &pdot);
        let tz = TERMS_JACOBIAN_NZ;
        for m in 0..N_Q {
            for a in 0..3 {
                for b in 0..3 {
                    assert!(tz.d_m_r_dq[a][b][m] || t.d_m_r_dq[a][b][m] == 0.0);
                }
            }
        }
    }
    // The model is invariant to translation and to the wheel angles: those columns are zero,
    // and the patterns say so (this is what ModelStructure is built from).
    let nz = RHS_JACOBIAN_NZ;
    for m in [0, 1].into_iter().chain(3 + N_CASTERS..N_Q) {
        assert!((0..3).all(|k| !nz.d_pdd_dq[k][m]), "p̈ must not depend on coordinate {m}");
    }
    assert!((0..3).all(|k| nz.d_pdd_dq[k][2]), "p̈ depends on φ (world-frame velocities)");
}
