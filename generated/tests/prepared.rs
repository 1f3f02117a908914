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
    assert_eq!((a.ideal.k0, a.ideal.k1), (1.0 / p.r, 1.0 / p.d));
    // the §10 parameters at their defaults: the ideal model
    assert!(p.extensions_off() && !a.extended);
    for (k, info) in PARAMS.iter().enumerate() {
        let mut v = Params::DEFAULT.to_array();
        v[k] = if info.default == 0.0 { 0.01 } else { info.default };
        let on = Params::from_array(v).prepare().extended;
        let extension = ["x_G", "y_G", "b_s", "f_s", "b_x", "f_x", "c_rr"].contains(&info.name);
        assert_eq!(on, extension, "{}", info.name);
    }
}

#[test]
fn prepared_parameters_know_which_parameters_they_are_of() {
    let p = Params::DEFAULT;
    let a = p.prepare();
    for k in 0..N_PARAMS {
        let mut v = p.to_array();
        v[k] = f64::from_bits(v[k].to_bits() + 1); // one ulp
        assert!(!a.is_of(&Params::from_array(v)), "a change of parameter {} ({}) went unnoticed", k, PARAMS[k].name);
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
    let real = Params { x_g: 0.03, y_g: -0.02, b_s: 0.1, f_s: 0.2, b_x: 0.05, f_x: 0.1, c_rr: 0.01, ..other_params() };
    let c = real.prepare();
    assert!(c.extended);
    let (ra, rb, rc) = (rhs(&a, &q, &pdot, &tau), rhs(&b, &q, &pdot, &tau), rhs(&c, &q, &pdot, &tau));
    assert_ne!(ra, rb);
    assert_ne!(rb, rc);
    // Each result satisfies M_r p̈ + h_r = J_inxᵀ τ with the terms of its own parameters.
    for (p, r) in [(&a, ra), (&b, rb), (&c, rc)] {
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
const _: () = assert!(MR_HR_PREPARE_OPS > 0 && RHS_PREPARE_OPS > 0 && ideal::N_PREPARED > 0 && real::N_PREPARED > 0);
const _: () = assert!(PREPARE_OPS >= RHS_PREPARE_OPS && PREPARE_OPS >= MR_HR_PREPARE_OPS);
