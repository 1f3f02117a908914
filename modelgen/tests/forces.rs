//! Generalized forces enter the reduced dynamics as `Sᵀ Q`: checked against the spec's closed
//! forms (J_ins of eq. 3, the moment of a force about the platform centre), not against the
//! projection that forms them.

#![allow(non_snake_case)] // Drake monograms: p_NH

mod common;
use common::*;
use modelgen::expr::{Ctx, SymKind};
use modelgen::mech::{self, GeneralizedForce};
use modelgen::model::Model;
use modelgen::planar::V2;
use modelgen::robot::Robot;

/// The C3P with viscous friction `Q_θs1 = −b_s θ̇s1` on the first steering joint and a constant
/// force `F = (F_x, F_y)` (world frame) at the first hip.
fn c3p_with_friction_and_a_push() -> Model {
    let desc = c3p();
    let mut ctx = Ctx::new();
    let mut robot = Robot::build(&mut ctx, &desc, modelgen::robot::Variant::Ideal).unwrap();
    let (ts1, h) = (robot.theta_s[0], robot.param("h"));
    let alpha1 = robot.alpha[0];
    let sys = &mut robot.system;
    ctx.scoped(|s| {
        let b_s = s.var("b_s", SymKind::Param);
        let f_N = V2::new(s.var("F_x", SymKind::Param), s.var("F_y", SymKind::Param));
        let q = |k: usize| s.sym(sys.coords[k].q);
        let theta_s1_dot = sys.coords[ts1].rate(s);
        let friction = GeneralizedForce::on_coordinate("steering friction 1", &sys.coords, ts1, -(b_s * theta_s1_dot));
        let p_NH = V2::new(q(0), q(1)) + V2::polar(s.sym(h), q(2) + s.constant("alpha1", alpha1));
        let push = GeneralizedForce::at_point("push at hip 1", &sys.coords, p_NH, f_N);
        sys.forces.extend([friction, push]);
    });
    Model::from_robot(ctx, robot).unwrap()
}

/// `(Sᵀ Q)` by hand: `(F_x, F_y, r_PH × F) + J_ins1ᵀ (−b_s J_ins1 ṗ)`, and `∂/∂ṗ` of it.
fn st_q_closed_form(p: &Sample, alpha1: f64, b_s: f64, f: [f64; 2]) -> ([f64; 3], [[f64; 3]; 3]) {
    let get = |k: &str| p.params.iter().find(|x| x.0 == k).unwrap().1;
    let (h, d) = (get("h"), get("d"));
    let (phi, ts) = (p.q[2], p.q[3]);
    let (sb, cb) = (phi + ts).sin_cos();
    let j_ins = [-cb / d, -sb / d, (h * (alpha1 - ts).sin() - d) / d];
    let ts_dot: f64 = (0..3).map(|k| j_ins[k] * p.pdot[k]).sum();
    let r = [h * (phi + alpha1).cos(), h * (phi + alpha1).sin()];
    let push = [f[0], f[1], r[0] * f[1] - r[1] * f[0]];
    let q_r = [0, 1, 2].map(|a| push[a] - b_s * ts_dot * j_ins[a]);
    let d_q_r = [0, 1, 2].map(|a| [0, 1, 2].map(|k| -b_s * j_ins[a] * j_ins[k]));
    (q_r, d_q_r)
}

#[test]
fn friction_on_a_joint_and_a_force_at_a_point_enter_h_r_as_minus_st_q() {
    let desc = c3p();
    let mut with = c3p_with_friction_and_a_push();
    let mut without = Model::derive(&desc).unwrap();
    let (_, hr_with) = with.reduced_from_projection();
    let (_, hr_without) = without.reduced_from_projection();
    let parts = with.partials();
    let alpha1 = with.robot.alpha[0];
    let sym = |m: &Model, name: &str| m.ctx.symbol_named(name).unwrap().index();
    let (i_b, i_fx, i_fy) = (sym(&with, "b_s"), sym(&with, "F_x"), sym(&with, "F_y"));
    let mut rng = Rng::new(0xf0_2ce);
    for k in 0..50 {
        let s = sample(&mut rng, 3, k % 2 == 1, &desc);
        let (b_s, f) = (rng.range(0.0, 2.0), [rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)]);
        let mut e = env(&with, &s, None);
        (e[i_b], e[i_fx], e[i_fy]) = (b_s, f[0], f[1]);
        let e0 = env(&without, &s, None);
        let h0: Vec<f64> = hr_without.iter().map(|&x| eval(&without, x, &e0)).collect();
        let h: Vec<f64> = hr_with.iter().map(|&x| eval(&with, x, &e)).collect();
        let got: Vec<f64> = h0.iter().zip(&h).map(|(a, b)| a - b).collect();
        let (want, d_want) = st_q_closed_form(&s, alpha1, b_s, f);
        // the difference of two h_r: rounding relative to the larger of the two
        let scale = h0.iter().chain(&want).fold(0.0f64, |m, x| m.max(x.abs()));
        let dev = got.iter().zip(&want).fold(0.0f64, |m, (g, w)| m.max((g - w).abs())) / scale;
        assert!(dev < 1e-12, "sample {k}: h_r(no forces) − h_r = {got:?}, Sᵀ Q = {want:?}");
        // What the Jacobians read: ∂(Sᵀ Q)/∂ṗ.
        let d_got: Vec<f64> = parts.d_force_dpdot.iter().flatten().map(|&x| eval(&with, x, &e)).collect();
        let d_want: Vec<f64> = d_want.iter().flatten().copied().collect();
        assert!(rel_dev(&d_got, &d_want) < 1e-12, "sample {k}: ∂(SᵀQ)/∂ṗ = {d_got:?}, want {d_want:?}");
    }
}

#[test]
fn the_grouped_projection_with_forces_equals_the_plain_one_symbolically() {
    let mut m = c3p_with_friction_and_a_push();
    let (_, hr_k) = m.reduced_from_projection();
    let (_, hr_p) = m.reduced_plain();
    assert_eq!(hr_k, hr_p, "h_r: Σ b_g s_g − Sᵀ Q differs from Sᵀ(MṠṗ + G − Q)");
}

#[test]
fn drive_torques_as_generalized_forces_project_to_j_inx_transposed_tau() {
    let mut m = Model::derive(&c3p()).unwrap();
    let tx = m.robot.theta_x.clone();
    let sys = &m.robot.system;
    let drives: Vec<GeneralizedForce> = m.ctx.scoped(|s| {
        let drive = |(i, &k): (usize, &usize)| {
            let tau = s.var(&format!("tau{i}"), SymKind::Param);
            GeneralizedForce::on_coordinate(format!("drive {i}"), &sys.coords, k, tau)
        };
        tx.iter().enumerate().map(drive).collect()
    });
    for (i, f) in drives.iter().enumerate() {
        let q_r = mech::project_force(&mut m.ctx, f, &m.s);
        let tau = m.ctx.symbol_named(&format!("tau{i}")).unwrap();
        let tau = m.ctx.sym(tau);
        for a in 0..3 {
            let want = m.ctx.mul(m.s[tx[i]][a], tau);
            assert_eq!(q_r.components[a], want, "drive {i}, speed {a}: Sᵀ B τ ≠ J_inxᵀ τ");
        }
    }
}
