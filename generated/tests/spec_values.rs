//! The generated functions against the reference values of c3p-model.md §8
//! (TS1–TS3, default parameters), to relative 1e-12 (entries that are
//! round-off of exact zeros: absolute 1e-12·max|entry|).

use c3p_generated::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn flat<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

struct Case {
    q: [f64; 9],
    pdot: [f64; 3],
    j_inx: [f64; 9],
    j_ins: [f64; 9],
    det: f64,
    m_r: [f64; 9],
    h_r: [f64; 3],
    g_cs: [f64; 6],
    qsdot: [f64; 3],
    qxdot: [f64; 3],
    pdd: [f64; 3],
    t: f64,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            q: [0.0; 9],
            pdot: [0.0, 0.5, 0.0],
            j_inx: [0.0, 25.0, 7.426167837452e+00, 0.0, 25.0, -7.426167837452e+00, 0.0, 25.0, 0.0],
            j_ins: [-25.0, 0.0, 3.2875, -25.0, 0.0, 3.2875, -25.0, 0.0, -9.575],
            det: 0.0,
            m_r: [28.0, 0.0, -5.551115123126e-17, 0.0, 30.25, 0.0, -5.551115123126e-17, 0.0, 3.995302125],
            h_r: [0.0; 3],
            g_cs: [0.0; 6],
            qsdot: [0.0; 3],
            qxdot: [12.5, 12.5, 12.5],
            pdd: [2.947998946162e-18, 3.305785123967e-01, 1.486979979008e+00],
            t: 3.78125,
        },
        Case {
            q: [0.1, -0.2, 0.3, 45.0 * DEG, -45.0 * DEG, 90.0 * DEG, 0.0, 0.0, 0.0],
            pdot: [0.2, -0.1, 0.3],
            j_inx: [
                -2.211223129709e+01, 1.166401419169e+01, 8.282813960429e+00,
                1.166401419169e+01, 2.211223129709e+01, -8.282813960429e+00,
                -2.388341222814e+01, -7.388005166533e+00, -8.575000000000e+00,
            ],
            j_ins: [
                -1.166401419169e+01, -2.211223129709e+01, -3.219373311754e+00,
                -2.211223129709e+01, 1.166401419169e+01, -3.219373311754e+00,
                7.388005166533e+00, -2.388341222814e+01, -1.000000000000e+00,
            ],
            det: 1.268041739841e+04,
            m_r: [
                2.943450085559e+01, 2.117409275231e-01, -8.995451737087e-02,
                2.117409275231e-01, 2.881549914441e+01, -2.782619303895e-02,
                -8.995451737087e-02, -2.782619303895e-02, 4.115835767047e+00,
            ],
            h_r: [6.041165870610e-01, 9.488461168222e-01, -8.635212970075e-01],
            g_cs: [
                -8.197292906824e-01, -3.932051121202e+01, -1.494550952766e+01,
                1.698613335413e+00, 1.552686829090e+01, -2.478360482832e+01,
            ],
            qsdot: [-1.087391702156e+00, -6.554659672113e+00, 3.565942256121e+00],
            qxdot: [-3.104003490459e+00, -2.363264479499e+00, -6.610381928975e+00],
            pdd: [-6.723029704912e-01, -1.057466422454e-01, 1.387653340145e+00],
            t: 9.091828185495e-01,
        },
        Case {
            q: [1.0, 2.0, -0.7, 135.0 * DEG, 20.0 * DEG, -100.0 * DEG, 1.0, 2.0, 3.0],
            pdot: [-0.4, 0.3, -0.5],
            j_inx: [
                -2.490889480931e+01, -2.132360049008e+00, -2.219373311754e+00,
                8.594379309012e+00, 2.347629962947e+01, -5.511903753062e+00,
                1.603388221147e+01, -1.918110062610e+01, 8.444726482080e+00,
            ],
            j_ins: [
                2.132360049008e+00, -2.490889480931e+01, -9.282813960429e+00,
                -2.347629962947e+01, 8.594379309012e+00, 5.568831099745e+00,
                1.918110062610e+01, 1.603388221147e+01, 4.890331234939e-01,
            ],
            det: -7.602502964989e+02,
            m_r: [
                2.914168213012e+01, -6.320226261754e-02, 1.719749934219e-01,
                -6.320226261754e-02, 2.910831786988e+01, -3.439748993575e-01,
                1.719749934219e-01, -3.439748993575e-01, 3.990891127484e+00,
            ],
            h_r: [9.601967075976e-01, 9.163646493696e-01, -1.337827632116e+00],
            g_cs: [
                -1.957827900723e+01, -7.377690986723e+01, -1.263669132337e+01,
                -4.310121756547e+01, 5.662034139851e+01, 5.700503009886e+01,
            ],
            qsdot: [-3.684205482183e+00, 9.184418094620e+00, -3.106792148745e+00],
            qxdot: [1.043353656490e+01, 6.361090041769e+00, -1.639024631346e+01],
            pdd: [-4.448702360794e-01, -4.324620812120e-01, 8.765981686503e-01],
            t: 4.233645770592e+00,
        },
    ]
}

/// The spec prints 13 significant digits, so agreement is to about 5e-13 relative.
fn check(name: &str, got: &[f64], want: &[f64]) {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let tol = 1e-12 * w.abs().max(1e-3 * scale).max(1e-300) + 1e-12 * scale * f64::from(u8::from(w.abs() < 1e-9 * scale));
        assert!((g - w).abs() <= tol, "{name}[{i}]: got {g:.15e}, want {w:.15e} (tol {tol:.1e})");
    }
}

fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

#[test]
fn ts1_to_ts3_match_the_spec() {
    let p = Params::DEFAULT.prepare();
    for (k, c) in cases().iter().enumerate() {
        let tag = |s: &str| format!("TS{} {s}", k + 1);
        let jx = j_inx(&p, &c.q);
        check(&tag("J_inx"), &flat(&jx), &c.j_inx);
        check(&tag("J_ins"), &flat(&j_ins(&p, &c.q)), &c.j_ins);
        let d = det3(&jx) * 1.0;
        assert!((d - c.det).abs() <= 1e-12 * c.det.abs().max(1.0) * 1e3, "{}: det {d} vs {}", tag("det"), c.det);
        let (mr, hr) = mr_hr(&p, &c.q, &c.pdot);
        check(&tag("M_r"), &flat(&mr), &c.m_r);
        check(&tag("h_r"), &hr, &c.h_r);
        check(&tag("g_cs"), &g_cs(&p, &c.q, &c.pdot), &c.g_cs);
        let r = rhs(&p, &c.q, &c.pdot, &[0.5, -0.3, 0.2]);
        check(&tag("qsdot"), &r.theta_s_dot, &c.qsdot);
        check(&tag("qxdot"), &r.theta_x_dot, &c.qxdot);
        check(&tag("pdd"), &r.pdd, &c.pdd);
        check(&tag("T"), &[kinetic_energy(&p, &c.q, &c.pdot)], &[c.t]);
    }
}

#[test]
fn ts2_unconstrained_mass_matrix_and_coriolis_match_the_spec() {
    let p = Params::DEFAULT.prepare();
    let c = &cases()[1];
    let m = mass_matrix(&p, &c.q);
    let want_top: [[f64; 6]; 6] = [
        [2.950000000000e+01, 0.0, 4.222118451560e-02, 1.866242270671e-02, 3.537957007534e-02, -1.182080826645e-02],
        [0.0, 2.950000000000e+01, 5.493060693365e-02, 3.537957007534e-02, -1.866242270671e-02, 3.821345956502e-02],
        [4.222118451560e-02, 5.493060693365e-02, 4.060824489195e+00, 5.950997298807e-03, 5.950997298807e-03, 2.4e-03],
        [1.866242270671e-02, 3.537957007534e-02, 5.950997298807e-03, 2.4e-03, 0.0, 0.0],
        [3.537957007534e-02, -1.866242270671e-02, 5.950997298807e-03, 0.0, 2.4e-03, 0.0],
        [-1.182080826645e-02, 3.821345956502e-02, 2.4e-03, 0.0, 0.0, 2.4e-03],
    ];
    let mut got = Vec::new();
    let mut want = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            got.push(m[i][j]);
            want.push(if i < 6 && j < 6 {
                want_top[i][j]
            } else if i == j {
                4.0e-4
            } else {
                0.0
            });
        }
    }
    check("TS2 M", &got, &want);
    // G(q, q̇) at q̇ = S(q) ṗ.
    let r = rhs(&p, &c.q, &c.pdot, &[0.0; 3]);
    let mut qdot = [0.0; 9];
    qdot[..3].copy_from_slice(&c.pdot);
    qdot[3..6].copy_from_slice(&r.theta_s_dot);
    qdot[6..].copy_from_slice(&r.theta_x_dot);
    let g = coriolis(&p, &c.q, &qdot);
    let want_g = [
        1.370338505510e-01, 1.218978371696e+00, -7.140492930963e-01, -1.192725210302e-03, 1.192725210302e-03,
        1.234800000000e-03, 0.0, 0.0, 0.0,
    ];
    check("TS2 G", &g, &want_g);
}

#[test]
fn dynamics_terms_agree_with_the_separate_functions() {
    let p = Params::DEFAULT.prepare();
    for c in cases() {
        let t = dynamics_terms(&p, &c.q, &c.pdot);
        let (mr, hr) = mr_hr(&p, &c.q, &c.pdot);
        check("terms M_r", &flat(&t.m_r), &flat(&mr));
        check("terms h_r", &t.h_r, &hr);
        check("terms J_inx", &flat(&t.j_inx), &flat(&j_inx(&p, &c.q)));
        check("terms J_ins", &flat(&t.j_ins), &flat(&j_ins(&p, &c.q)));
        check("spec M_r", &flat(&t.m_r), &c.m_r);
    }
}
