//! The prepared parameters (`Params::prepare`): what the functions read instead of redoing the
//! parameter-only work at every state. That the hoisted code computes the same bits as the
//! unhoisted code is checked by modelgen at generation (`prepare.rs`); the functions against the
//! unsimplified derivation with random parameters in modelgen's `tests/derivation.rs`.

use c3p_generated::*;

fn other_params() -> Params {
    Params { h: 0.4, d: 0.05, r: 0.03, m_p: 30.0, e_l: 0.3, ..Params::DEFAULT }
}

#[test]
fn prepare_keeps_the_parameters_and_is_deterministic() {
    let p = other_params();
    let a = p.prepare();
    assert_eq!(a.params, p);
    assert_eq!(a, p.prepare());
    assert!(a.is_of(&p));
    assert_eq!(PreparedParams::default(), Params::DEFAULT.prepare());
    // The first values are 1/r and 1/d: the divisions leave the per-state functions.
    assert_eq!((a.k0, a.k1), (1.0 / p.r, 1.0 / p.d));
}

#[test]
fn prepared_parameters_know_which_parameters_they_are_of() {
    let p = Params::DEFAULT;
    let a = p.prepare();
    let fields: [fn(&mut Params) -> &mut f64; 11] = [
        |p| &mut p.h,
        |p| &mut p.d,
        |p| &mut p.r,
        |p| &mut p.m_p,
        |p| &mut p.i_p,
        |p| &mut p.m_w,
        |p| &mut p.i_wx,
        |p| &mut p.i_wz,
        |p| &mut p.m_l,
        |p| &mut p.i_l,
        |p| &mut p.e_l,
    ];
    for (k, f) in fields.iter().enumerate() {
        let mut q = p;
        let x = f(&mut q);
        *x = f64::from_bits(x.to_bits() + 1); // one ulp
        assert!(!a.is_of(&q), "a change of parameter {} ({}) went unnoticed", k, PARAM_NAMES[k]);
    }
    let mut z = Params { e_l: 0.0, ..p };
    let a = z.prepare();
    z.e_l = -0.0; // equal as numbers, other bits: prepared anew
    assert!(!a.is_of(&z));
}

#[test]
fn the_functions_follow_the_parameters_they_are_given_prepared() {
    let q = [0.1, -0.2, 0.3, 0.7, -0.4, 1.9, 0.0, 0.0, 0.0];
    let (pdot, tau) = ([0.2, -0.1, 0.3], [0.5, -0.3, 0.2]);
    let (a, b) = (Params::DEFAULT.prepare(), other_params().prepare());
    let (ra, rb) = (rhs(&a, &q, &pdot, &tau), rhs(&b, &q, &pdot, &tau));
    assert_ne!(ra, rb);
    // Each result satisfies M_r p̈ + h_r = J_inxᵀ τ with the terms of its own parameters.
    for (p, r) in [(&a, ra), (&b, rb)] {
        let (m, h) = mr_hr(p, &q, &pdot);
        let jx = j_inx(p, &q);
        for i in 0..3 {
            let res: f64 = (0..3).map(|j| m[i][j] * r.pdd[j]).sum::<f64>() + h[i]
                - (0..N_CASTERS).map(|c| jx[c][i] * tau[c]).sum::<f64>();
            assert!(res.abs() < 1e-12 * (1.0 + h[i].abs()), "residual {res:e}");
        }
    }
}

// The op counts are per state evaluation, the prepared work counted apart (checked at compile time).
const _: () = assert!(MR_HR_PREPARE_OPS > 0 && RHS_PREPARE_OPS > 0 && N_PREPARED > 0);
const _: () = assert!(PREPARE_OPS >= RHS_PREPARE_OPS && PREPARE_OPS >= MR_HR_PREPARE_OPS);
