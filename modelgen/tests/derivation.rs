//! The derivation checked against itself and against the emitted code.

#![allow(clippy::needless_range_loop)] // index loops read like the matrices they check

mod common;
use common::*;
use modelgen::model::Model;

#[test]
fn kane_projection_equals_plain_st_m_s_symbolically() {
    let mut m = Model::derive(&c3p()).unwrap();
    let (mr_k, hr_k) = m.reduced_from_projection();
    let (mr_p, hr_p) = m.reduced_plain();
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(mr_k[i][j], mr_p[i][j], "M_r[{i}][{j}]: grouped projection differs from SᵀMS");
        }
        assert_eq!(hr_k[i], hr_p[i], "h_r[{i}]: grouped projection differs from Sᵀ(MṠṗ + G)");
    }
}

#[test]
fn power_identity_holds_symbolically() {
    // ṗ·h_r = ½ ṗᵀ Ṁ_r ṗ, with Ṁ_r the time derivative along q̇ = S ṗ.
    let mut m = Model::derive(&c3p()).unwrap();
    let (mr, hr) = m.reduced_plain();
    let sys = &m.robot.system;
    let q = sys.q_syms();
    let u: Vec<_> = sys.independent.iter().map(|&i| sys.coords[i].qdot).collect();
    let mut lhs = Vec::new();
    let mut rhs = Vec::new();
    let qd = sys.qdot_exprs(&mut m.ctx);
    for a in 0..3 {
        let ua = m.ctx.sym(u[a]);
        lhs.push(m.ctx.mul(ua, hr[a]));
        for b in 0..3 {
            let ub = m.ctx.sym(u[b]);
            let d = m.ctx.time_derivative(mr[a][b], &q, &qd);
            let d = m.expand_intermediates(d);
            let t = m.ctx.mul(ua, ub);
            rhs.push(m.ctx.mul(t, d));
        }
    }
    let l = m.ctx.sum(lhs);
    let r = m.ctx.sum(rhs);
    let half = m.ctx.num(modelgen::rational::Rational::new(1, 2));
    let r = m.ctx.mul(half, r);
    let diff = m.ctx.sub(l, r);
    assert!(m.ctx.is_zero(diff), "ṗ·h_r − ½ṗᵀṀ_rṗ = {}", m.ctx.to_string(diff));
}

/// Both models of the description (c3p-model.md §10): the ideal one at states with the §10
/// parameters at zero, the real one at states with them on (and at the defaults, where the two
/// are one model).
#[test]
fn generated_code_matches_the_unsimplified_derivation_at_100_random_states() {
    check_against_the_derivation(modelgen::robot::Variant::Ideal, 100);
}

#[test]
fn generated_code_matches_the_unsimplified_real_derivation_at_40_random_states() {
    check_against_the_derivation(modelgen::robot::Variant::Real, 40);
}

fn check_against_the_derivation(variant: modelgen::robot::Variant, samples: usize) {
    use c3p_generated as g;
    let desc = c3p();
    let mut m = Model::derive_variant(&desc, variant).unwrap();
    let (mr, hr) = m.reduced_plain();
    let tx = m.robot.theta_x.clone();
    let ts = m.robot.theta_s.clone();
    let gcs = m.g_cs_expanded();
    let t_red = m.expand_intermediates(m.t);
    let mut rng = Rng::new(0x5eed_c3b0);
    let mut worst = 0.0f64;
    for k in 0..samples {
        let s = sample(&mut rng, 3, k % 2 == 1, &desc);
        let s = if variant == modelgen::robot::Variant::Ideal { s.ideal() } else { s };
        let e = env(&m, &s, None);
        let p = g::Params::from_array(s.params.iter().map(|x| x.1).collect::<Vec<_>>().try_into().unwrap()).prepare();
        let q: [f64; 9] = s.q.clone().try_into().unwrap();
        let (gmr, ghr) = g::mr_hr(&p, &q, &s.pdot);
        let want_mr: Vec<f64> = mr.iter().flatten().map(|&x| eval(&m, x, &e)).collect();
        let want_hr: Vec<f64> = hr.iter().map(|&x| eval(&m, x, &e)).collect();
        let d1 = rel_dev(&gmr.iter().flatten().copied().collect::<Vec<_>>(), &want_mr);
        let d2 = rel_dev(&ghr, &want_hr);
        let jx = g::j_inx(&p, &q);
        let js = g::j_ins(&p, &q);
        let want_jx: Vec<f64> =
            tx.iter().flat_map(|&j| (0..3).map(move |c| (j, c))).map(|(j, c)| eval(&m, m.s[j][c], &e)).collect();
        let want_js: Vec<f64> =
            ts.iter().flat_map(|&j| (0..3).map(move |c| (j, c))).map(|(j, c)| eval(&m, m.s[j][c], &e)).collect();
        let d3 = rel_dev(&jx.iter().flatten().copied().collect::<Vec<_>>(), &want_jx);
        let d4 = rel_dev(&js.iter().flatten().copied().collect::<Vec<_>>(), &want_js);
        let want_g: Vec<f64> = gcs.iter().map(|&x| eval(&m, x, &e)).collect();
        let d5 = rel_dev(&g::g_cs(&p, &q, &s.pdot), &want_g);
        let d6 = rel_dev(&[g::kinetic_energy(&p, &q, &s.pdot)], &[eval(&m, t_red, &e)]);
        // Full 9×9 M and G at an arbitrary (unconstrained) q̇.
        let qdot: Vec<f64> = (0..9).map(|_| rng.range(-2.0, 2.0)).collect();
        let e_full = env(&m, &s, Some(&qdot));
        let gm = g::mass_matrix(&p, &q);
        let want_m: Vec<f64> = m.m.iter().flatten().map(|&x| eval(&m, x, &e_full)).collect();
        let d7 = rel_dev(&gm.iter().flatten().copied().collect::<Vec<_>>(), &want_m);
        let qd: [f64; 9] = qdot.try_into().unwrap();
        let want_gg: Vec<f64> = m.g.iter().map(|&x| eval(&m, x, &e_full)).collect();
        let d8 = rel_dev(&g::coriolis(&p, &q, &qd), &want_gg);
        // The right-hand side: M_r p̈ = J_inxᵀτ − h_r.
        let tau = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        let r = g::rhs(&p, &q, &s.pdot, &tau);
        let mut res = [0.0; 3];
        for a in 0..3 {
            res[a] = (0..3).map(|b| want_mr[3 * a + b] * r.pdd[b]).sum::<f64>() + want_hr[a]
                - (0..3).map(|i| want_jx[3 * i + a] * tau[i]).sum::<f64>();
        }
        let force_scale = want_hr.iter().chain(&tau).fold(1e-3f64, |m, x| m.max(x.abs()));
        let d9 = res.iter().fold(0.0f64, |m, x| m.max(x.abs())) / (force_scale * 100.0);
        let worst_k = [d1, d2, d3, d4, d5, d6, d7, d8, d9].into_iter().fold(0.0, f64::max);
        assert!(worst_k < 1e-12, "sample {k}: deviations {:?}", [d1, d2, d3, d4, d5, d6, d7, d8, d9]);
        worst = worst.max(worst_k);
    }
    eprintln!("{variant:?}: worst relative deviation over {samples} samples: {worst:.2e}");
}

#[test]
fn reduced_mass_matrix_is_symmetric_positive_definite() {
    use c3p_generated as g;
    let desc = c3p();
    let mut rng = Rng::new(42);
    for _ in 0..200 {
        let s = sample(&mut rng, 3, false, &desc);
        let q: [f64; 9] = s.q.clone().try_into().unwrap();
        let (mr, _) = g::mr_hr(&g::Params::DEFAULT.prepare(), &q, &s.pdot);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(mr[i][j], mr[j][i]);
            }
        }
        // M_r ⪰ diag(M_p, M_p, I_p) in the sense of its smallest eigenvalue.
        assert!(min_eig3(mr) > 3.0, "min eigenvalue {}", min_eig3(mr));
    }
}

#[test]
fn generation_is_deterministic_and_the_checked_in_code_is_current() {
    let text = include_str!("../../robots/c3p.toml");
    let d = c3p();
    let a = modelgen::codegen::generate(&d, text.as_bytes(), "robots/c3p.toml").unwrap();
    let b = modelgen::codegen::generate(&d, text.as_bytes(), "robots/c3p.toml").unwrap();
    assert_eq!(a.source, b.source, "two runs differ");
    let checked_in = include_str!("../../generated/src/c3p.rs");
    assert!(a.source == checked_in, "generated/src/c3p.rs is stale: run `cargo xtask regen`");
    assert!(a.ops.get("mr_hr") <= 400, "M_r + h_r takes {} operations", a.ops.get("mr_hr"));
}
