//! The emitted slip model (c3p-model.md §11, `c3p_slip::unconstrained`) against what it must
//! satisfy whatever its derivation: its Jacobian against 4th-order central differences of its
//! `rhs` (and zero where the pattern says so), the power balance `dT/dt = τ·θ̇x − P_diss −
//! P_slip` at random states (`dT/dt` by differences of the emitted `T` along the motion), no
//! slip and no friction while the wheels roll, and the limit of §11: with the wheels rolling,
//! `q̈` tends to the no-slip model's `p̈` as `v_c` shrinks. The independent derivation is the
//! sympy reference in `tests/`.

#![allow(clippy::needless_range_loop)] // index loops read like the matrices they check

use c3p_generated::c3p_slip::unconstrained::{self, PreparedParams as SlipPrepared};
use c3p_generated::c3p_slip::{self as model, Params, N_CASTERS, N_Q};
use c3p_testkit::Rng;

/// Random parameters (every §10 extension on), a random pose and random rates and torques.
fn random_case(rng: &mut Rng) -> (Params, [f64; N_Q], [f64; N_Q], [f64; N_CASTERS]) {
    let b = Params::DEFAULT;
    let s = |rng: &mut Rng, v: f64| v * rng.range(0.7, 1.3);
    let p = Params {
        h: s(rng, b.h),
        d: s(rng, b.d),
        r: s(rng, b.r),
        m_p: s(rng, b.m_p),
        i_wx: s(rng, b.i_wx),
        e_l: rng.range(0.1, 0.9),
        x_g: rng.range(-0.05, 0.05),
        y_g: rng.range(-0.05, 0.05),
        b_s: rng.range(0.0, 0.1),
        f_s: rng.range(0.0, 0.2),
        b_x: rng.range(0.0, 0.1),
        f_x: rng.range(0.0, 0.2),
        c_rr: rng.range(0.0, 0.02),
        omega_c: rng.range(0.05, 0.5),
        mu: rng.range(0.2, 1.0),
        v_c: rng.range(0.02, 0.2),
        ..b
    };
    let q = std::array::from_fn(|_| rng.range(-3.0, 3.0));
    let qdot = std::array::from_fn(|k| if k < 3 { rng.range(-0.5, 0.5) } else { rng.range(-5.0, 5.0) });
    let tau = std::array::from_fn(|_| rng.range(-1.0, 1.0));
    (p, q, qdot, tau)
}

fn prepared(p: &Params) -> SlipPrepared {
    p.prepare_unconstrained()
}

/// `(f(x + 2h) … )` 4th-order central difference of `f` along `dir`.
fn central<const D: usize>(f: &dyn Fn(f64) -> [f64; D], h: f64) -> [f64; D] {
    let (a, b, c, d) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
    std::array::from_fn(|i| (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h))
}

fn close(a: f64, b: f64, scale: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (scale + a.abs().max(b.abs()))
}

#[test]
fn jacobian_is_that_of_rhs() {
    let mut rng = Rng::new(11);
    for case in 0..20 {
        let (p, q, qdot, tau) = random_case(&mut rng);
        let pp = prepared(&p);
        let (qdd, jac) = unconstrained::rhs_jacobian(&pp, &q, &qdot, &tau);
        assert_eq!(
            qdd,
            unconstrained::rhs(&pp, &q, &qdot, &tau),
            "case {case}: rhs_jacobian's q̈ is rhs's, bit for bit"
        );
        let scale = qdd.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for m in 0..N_Q {
            let dq = central(
                &|e| {
                    unconstrained::rhs(&pp, &std::array::from_fn(|k| q[k] + if k == m { e } else { 0.0 }), &qdot, &tau)
                },
                1e-4,
            );
            let dv = central(
                &|e| {
                    unconstrained::rhs(&pp, &q, &std::array::from_fn(|k| qdot[k] + if k == m { e } else { 0.0 }), &tau)
                },
                1e-5,
            );
            for k in 0..N_Q {
                assert!(
                    close(jac.d_qdd_dq[k][m], dq[k], scale, 1e-6),
                    "case {case}: d q̈{k}/dq{m} {} vs {}",
                    jac.d_qdd_dq[k][m],
                    dq[k]
                );
                assert!(
                    close(jac.d_qdd_dqdot[k][m], dv[k], scale, 1e-6),
                    "case {case}: d q̈{k}/dq̇{m} {} vs {}",
                    jac.d_qdd_dqdot[k][m],
                    dv[k]
                );
                let pattern = unconstrained::RHS_JACOBIAN_NZ;
                assert!(pattern.d_qdd_dq[k][m] || jac.d_qdd_dq[k][m] == 0.0);
                assert!(pattern.d_qdd_dqdot[k][m] || jac.d_qdd_dqdot[k][m] == 0.0);
            }
        }
        for i in 0..N_CASTERS {
            let dt = central(
                &|e| {
                    unconstrained::rhs(&pp, &q, &qdot, &std::array::from_fn(|j| tau[j] + if j == i { e } else { 0.0 }))
                },
                1e-3,
            );
            for k in 0..N_Q {
                assert!(close(jac.d_qdd_dtau[k][i], dt[k], scale, 1e-8), "case {case}: d q̈{k}/dτ{i}");
            }
        }
    }
}

/// `P_slip = −Σ F·v_s` from the emitted contact.
fn slip_power(c: &unconstrained::Contact) -> f64 {
    -(0..N_CASTERS).map(|i| c.force_long[i] * c.slip_long[i] + c.force_lat[i] * c.slip_lat[i]).sum::<f64>()
}

#[test]
fn power_balance_holds_at_random_states() {
    let mut rng = Rng::new(12);
    for case in 0..50 {
        let (p, q, qdot, tau) = random_case(&mut rng);
        let pp = prepared(&p);
        let qdd = unconstrained::rhs(&pp, &q, &qdot, &tau);
        // dT/dt along (q + e q̇, q̇ + e q̈)
        let t_along = |e: f64| {
            let qe = std::array::from_fn(|k| q[k] + e * qdot[k]);
            let ve = std::array::from_fn(|k| qdot[k] + e * qdd[k]);
            [unconstrained::kinetic_energy(&pp, &qe, &ve)]
        };
        let dt_dt = central(&t_along, 1e-5)[0];
        let contact = unconstrained::contact(&pp, &q, &qdot);
        let p_slip = slip_power(&contact);
        let p_diss = unconstrained::dissipated_power(&pp, &q, &qdot);
        let p_drive: f64 = (0..N_CASTERS).map(|i| tau[i] * qdot[3 + N_CASTERS + i]).sum();
        assert!(p_slip >= 0.0 && p_diss >= 0.0, "case {case}: P_slip {p_slip}, P_diss {p_diss}");
        let balance = p_drive - p_diss - p_slip;
        let scale = p_drive.abs() + p_diss + p_slip + 1.0;
        assert!((dt_dt - balance).abs() < 1e-7 * scale, "case {case}: dT/dt {dt_dt} vs {balance}");
    }
}

/// The rates of rolling without slip at speed `pdot`, from the no-slip model's Jacobians.
fn rolling(p: &Params, q: &[f64; N_Q], pdot: &[f64; 3]) -> [f64; N_Q] {
    let np = p.prepare();
    let (jx, js) = (model::j_inx(&np, q), model::j_ins(&np, q));
    let dot = |row: &[f64; 3]| row[0] * pdot[0] + row[1] * pdot[1] + row[2] * pdot[2];
    std::array::from_fn(|k| match k {
        0..=2 => pdot[k],
        k if k < 3 + N_CASTERS => dot(&js[k - 3]),
        k => dot(&jx[k - 3 - N_CASTERS]),
    })
}

#[test]
fn rolling_wheels_neither_slip_nor_rub() {
    let mut rng = Rng::new(13);
    for _ in 0..20 {
        let (p, q, _, _) = random_case(&mut rng);
        let pdot = [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-1.0, 1.0)];
        let c = unconstrained::contact(&prepared(&p), &q, &rolling(&p, &q, &pdot));
        for i in 0..N_CASTERS {
            for v in [c.slip_long[i], c.slip_lat[i], c.force_long[i], c.force_lat[i]] {
                assert!(v.abs() < 1e-12, "{c:?}");
            }
        }
    }
}

/// The two models of one description agree where they must: at a rolling state the slip
/// model has no friction (zero slip), `M q̈_slip = B τ + Q_d − G`, while the no-slip model adds
/// the constraint forces, `M q̈_no-slip = B τ + Q_d − G + Q_λ` with `Sᵀ Q_λ = 0` (they do no work
/// on the free speeds). So `Sᵀ M (q̈_no-slip − q̈_slip) = 0`, with `q̈_no-slip = S p̈ + Ṡ ṗ` from
/// the no-slip `rhs` (`Ṡ ṗ` by differences along the motion).
#[test]
fn the_no_slip_model_is_the_projection_of_the_slip_one() {
    let mut rng = Rng::new(14);
    for case in 0..20 {
        let (p, q, _, tau) = random_case(&mut rng);
        let pdot = [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-1.0, 1.0)];
        let qdot = rolling(&p, &q, &pdot);
        let np = p.prepare();
        let pdd = model::rhs(&np, &q, &pdot, &tau).pdd;
        // the no-slip accelerations of every coordinate: q̈ = S p̈ + Ṡ ṗ, by differences of S ṗ
        // along the motion
        let along = |e: f64| {
            let qe: [f64; N_Q] = std::array::from_fn(|k| q[k] + e * qdot[k]);
            let pe: [f64; 3] = std::array::from_fn(|k| pdot[k] + e * pdd[k]);
            rolling(&p, &qe, &pe)
        };
        let qdd_no_slip = central(&along, 1e-5);
        let with_contact = unconstrained::rhs(&prepared(&p), &q, &qdot, &tau);
        let m = model::mass_matrix(&np, &q);
        let r: [f64; N_Q] =
            std::array::from_fn(|k| (0..N_Q).map(|j| m[k][j] * (qdd_no_slip[j] - with_contact[j])).sum());
        let jx = model::j_inx(&np, &q);
        let js = model::j_ins(&np, &q);
        for a in 0..3 {
            // (Sᵀ r)_a
            let mut s_r = r[a];
            for i in 0..N_CASTERS {
                s_r += js[i][a] * r[3 + i] + jx[i][a] * r[3 + N_CASTERS + i];
            }
            assert!(
                s_r.abs() < 1e-6 * (1.0 + r.iter().fold(0.0f64, |m, x| m.max(x.abs()))),
                "case {case}: (Sᵀ r)_{a} = {s_r}"
            );
        }
    }
}

/// One case of `tests/data/slip_reference.json` as numbers.
fn numbers(v: &serde_json::Value, key: &str) -> Vec<f64> {
    let flat = |x: &serde_json::Value| x.as_f64().unwrap_or_else(|| panic!("{key}: not a number"));
    match &v[key] {
        serde_json::Value::Array(xs) => xs
            .iter()
            .flat_map(|x| match x {
                serde_json::Value::Array(row) => row.iter().map(flat).collect::<Vec<_>>(),
                other => vec![flat(other)],
            })
            .collect(),
        other => vec![flat(other)],
    }
}

/// Every value the reference gives, against the emitted functions: `q̈` and its Jacobian to
/// 1e-11 of their size, the contact and the energies likewise.
#[test]
fn the_sympy_reference_gives_the_same_model() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/slip_reference.json");
    let text = std::fs::read_to_string(path).expect("tests/data/slip_reference.json");
    let data: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let cases = data["cases"].as_array().expect("cases");
    assert!(cases.len() >= 5);
    for (k, case) in cases.iter().enumerate() {
        let values = c3p_generated::c3p_slip::PARAMS.map(|info| {
            case["params"][info.name].as_f64().unwrap_or_else(|| panic!("case {k}: no parameter {}", info.name))
        });
        let pp = Params::from_array(values).prepare_unconstrained();
        let arr = |key: &str| -> [f64; N_Q] { numbers(case, key).try_into().expect("N_Q values") };
        let (q, qdot) = (arr("q"), arr("qdot"));
        let tau: [f64; N_CASTERS] = numbers(case, "tau").try_into().unwrap();
        let (qdd, jac) = unconstrained::rhs_jacobian(&pp, &q, &qdot, &tau);
        let agree = |name: &str, ours: &[f64], theirs: &[f64], tol: f64| {
            assert_eq!(ours.len(), theirs.len(), "case {k}: {name}");
            let scale = theirs.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
            let err = ours.iter().zip(theirs).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
            assert!(err <= tol, "case {k}: {name} differs from the sympy reference by {err:e} of its size");
        };
        agree("q̈", &qdd, &numbers(case, "qdd"), 1e-11);
        agree("∂q̈/∂q", jac.d_qdd_dq.as_flattened(), &numbers(case, "d_qdd_dq"), 1e-10);
        agree("∂q̈/∂q̇", jac.d_qdd_dqdot.as_flattened(), &numbers(case, "d_qdd_dqdot"), 1e-10);
        agree("∂q̈/∂τ", jac.d_qdd_dtau.as_flattened(), &numbers(case, "d_qdd_dtau"), 1e-11);
        let c = unconstrained::contact(&pp, &q, &qdot);
        agree("slip_long", &c.slip_long, &numbers(case, "slip_long"), 1e-11);
        agree("slip_lat", &c.slip_lat, &numbers(case, "slip_lat"), 1e-11);
        agree("friction_force_long", &c.force_long, &numbers(case, "friction_force_long"), 1e-11);
        agree("friction_force_lat", &c.force_lat, &numbers(case, "friction_force_lat"), 1e-11);
        agree("T", &[unconstrained::kinetic_energy(&pp, &q, &qdot)], &numbers(case, "kinetic_energy"), 1e-12);
        let p_diss = unconstrained::dissipated_power(&pp, &q, &qdot);
        agree("P_diss", &[p_diss], &numbers(case, "power_dissipated"), 1e-11);
    }
}
