//! The generated functions against the reference values of c3p-model.md §8
//! (TS1–TS3, default parameters; read from tests/data/section8.toml), to relative 1e-12
//! (entries that are round-off of exact zeros: absolute 1e-12·max|entry|).

use c3p_generated::*;
use c3p_testkit::{det3, section8};

fn flat<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// The spec prints 13 significant digits, so agreement is to about 5e-13 relative.
fn check(name: &str, got: &[f64], want: &[f64]) {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let tol =
            1e-12 * w.abs().max(1e-3 * scale).max(1e-300) + 1e-12 * scale * f64::from(u8::from(w.abs() < 1e-9 * scale));
        assert!((g - w).abs() <= tol, "{name}[{i}]: got {g:.15e}, want {w:.15e} (tol {tol:.1e})");
    }
}

#[test]
fn ts1_to_ts3_match_the_spec() {
    let p = Params::DEFAULT.prepare();
    let s8 = section8();
    for c in &s8.states {
        let tag = |s: &str| format!("{} {s}", c.name);
        let want = |k: &str| c.vector(k);
        let jx = j_inx(&p, &c.q);
        check(&tag("J_inx"), &flat(&jx), &want("J_inx"));
        check(&tag("J_ins"), &flat(&j_ins(&p, &c.q)), &want("J_ins"));
        let (d, det) = (det3(&jx), c.scalar("det"));
        assert!((d - det).abs() <= 1e-12 * det.abs().max(1.0) * 1e3, "{}: det {d} vs {det}", tag("det"));
        let (mr, hr) = mr_hr(&p, &c.q, &c.pdot);
        check(&tag("M_r"), &flat(&mr), &want("M_r"));
        check(&tag("h_r"), &hr, &want("h_r"));
        check(&tag("g_cs"), &g_cs(&p, &c.q, &c.pdot), &want("g_cs"));
        let r = rhs(&p, &c.q, &c.pdot, &s8.tau);
        check(&tag("qsdot"), &r.theta_s_dot, &want("qsdot"));
        check(&tag("qxdot"), &r.theta_x_dot, &want("qxdot"));
        check(&tag("pdd"), &r.pdd, &want("pdd_fwd"));
        check(&tag("T"), &[kinetic_energy(&p, &c.q, &c.pdot)], &want("T"));
    }
}

#[test]
fn ts2_unconstrained_mass_matrix_and_coriolis_match_the_spec() {
    let p = Params::DEFAULT.prepare();
    let s8 = section8();
    let c = s8.state("TS2");
    let m = mass_matrix(&p, &c.q);
    check("TS2 M", &flat(&m), &c.vector("M9"));
    // G(q, q̇) at q̇ = S(q) ṗ.
    let r = rhs(&p, &c.q, &c.pdot, &[0.0; 3]);
    let mut qdot = [0.0; 9];
    qdot[..3].copy_from_slice(&c.pdot);
    qdot[3..6].copy_from_slice(&r.theta_s_dot);
    qdot[6..].copy_from_slice(&r.theta_x_dot);
    let g = coriolis(&p, &c.q, &qdot);
    check("TS2 G", &g, &c.vector("C9"));
}

#[test]
fn dynamics_terms_agree_with_the_separate_functions() {
    let p = Params::DEFAULT.prepare();
    for c in &section8().states {
        let t = dynamics_terms(&p, &c.q, &c.pdot);
        let (mr, hr) = mr_hr(&p, &c.q, &c.pdot);
        check("terms M_r", &flat(&t.m_r), &flat(&mr));
        check("terms h_r", &t.h_r, &hr);
        check("terms J_inx", &flat(&t.j_inx), &flat(&j_inx(&p, &c.q)));
        check("terms J_ins", &flat(&t.j_ins), &flat(&j_ins(&p, &c.q)));
        check("spec M_r", &flat(&t.m_r), &c.vector("M_r"));
    }
}
