//! Runtime tests through the safe Rust API: spec §8 reference values, mode-1 tracking, the §7
//! fig6a scenario, energy balance, FMU state round trips, many instances on several threads.
// The no-slip model (C3P.fmu); the slip model's FMU is checked in `slip_instance.rs`.
#![cfg(not(feature = "slip"))]

use c3p_fmu::fmi::func::Status;
use c3p_fmu::fmi::instance::{Instance, StatusKind};
use c3p_fmu::fmi::logger::{Logger, Sink};
use c3p_fmu::fmi::state_bytes;
use c3p_fmu::variables::table;
use c3p_generated::{self as gen, N_Q};
use c3p_model::control::dls_torque;
use c3p_model::linalg::Cholesky;
use c3p_model::{evaluate, outputs, Inputs, ModelParams, Param, NS};
use c3p_testkit::{section8, TestState};

fn deg(d: f64) -> f64 {
    d * std::f64::consts::PI / 180.0
}

fn close(a: &[f64], b: &[f64], rel: f64) {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= rel * scale, "{a:?} vs {b:?}");
    }
}

fn state_of(ts: &TestState) -> [f64; NS] {
    let mut y = [0.0; NS];
    y[..N_Q].copy_from_slice(&ts.q);
    y[N_Q..N_Q + 3].copy_from_slice(&ts.pdot);
    y
}

#[test]
fn spec_reference_values_forward_inverse_energy() {
    let p = ModelParams::default();
    let s8 = section8();
    for ts in &s8.states {
        let y = state_of(ts);
        let mut inp = Inputs::new(0.0);
        inp.tau = s8.tau;
        let ev = evaluate(&p, &inp, 0.0, &y);
        close(&ev.pdd, &ts.vector("pdd_fwd"), 1e-10);
        let o = outputs(&p, &inp, 0.0, &y);
        assert!((o.kinetic_energy - ts.scalar("T")).abs() < 1e-10 * ts.scalar("T"));

        let (m, h) = gen::mr_hr(&p.prepared(), &ts.q, &ts.pdot);
        let jx = gen::j_inx(&p.prepared(), &ts.q);
        let chol = Cholesky::new(&m).unwrap();
        let tau = dls_torque(&jx, &chol, &h, &s8.pdd_des, s8.lambda2);
        close(&tau, &ts.vector("tau_dls"), 1e-9);
        let achieved = gen::rhs(&p.prepared(), &ts.q, &ts.pdot, &tau).pdd;
        close(&achieved, &ts.vector("pdd_achieved"), 1e-9);
    }
}

#[test]
fn mode1_acceleration_equals_generated_rhs_with_controller_torque() {
    let p = ModelParams { mode: 1, ..ModelParams::default() };
    for ts in &section8().states {
        let mut y = state_of(ts);
        y[NS - 3..].copy_from_slice(&[0.01, -0.02, 0.03]);
        let mut inp = Inputs::new(0.0);
        inp.v_ref = [0.3, 0.1, -0.2];
        inp.a_ref = [0.05, 0.0, 0.1];
        let ev = evaluate(&p, &inp, 0.7, &y);
        let r = gen::rhs(&p.prepared(), &ts.q, &ts.pdot, &ev.tau);
        close(&ev.pdd, &r.pdd, 1e-12);
        // e uses the extrapolated reference and the sensed velocity (exact without slip)
        for k in 0..3 {
            let want = inp.v_ref[k] + inp.a_ref[k] * 0.7 - ts.pdot[k];
            assert!((ev.velocity_error[k] - want).abs() < 1e-12);
            assert_eq!(ev.windup.de_int[k], ev.velocity_error[k]); // no bound: integrates e
        }
    }
}

/// Eq. (7) outputs agree with finite differences of the simulated rates.
#[test]
fn eq7_accelerations_match_trajectory() {
    let mut i = new_instance();
    set(&mut i, &[("theta_s_0[1]", deg(45.0)), ("theta_s_0[2]", deg(-45.0)), ("theta_s_0[3]", deg(90.0))]);
    set(&mut i, &[("v_0[1]", 0.2), ("v_0[2]", -0.1), ("v_0[3]", 0.3)]);
    init(&mut i);
    set(&mut i, &[("tau[1]", 0.3), ("tau[2]", -0.2), ("tau[3]", 0.1)]);
    let dt = 1e-4;
    let names = ["theta_s_dot[1]", "theta_x_dot[2]", "v[3]"];
    let acc = ["theta_s_ddot[1]", "theta_x_ddot[2]", "a[3]"];
    let r0: Vec<f64> = names.iter().map(|n| get(&mut i, n)).collect();
    let a0: Vec<f64> = acc.iter().map(|n| get(&mut i, n)).collect();
    assert_eq!(i.do_step(0.0, dt), Status::Ok);
    let r1: Vec<f64> = names.iter().map(|n| get(&mut i, n)).collect();
    let a1: Vec<f64> = acc.iter().map(|n| get(&mut i, n)).collect();
    for k in 0..3 {
        let fd = (r1[k] - r0[k]) / dt;
        let mid = 0.5 * (a0[k] + a1[k]);
        assert!((fd - mid).abs() < 1e-6 * mid.abs().max(1.0), "{}: fd {fd} vs {mid}", acc[k]);
    }
}

fn new_instance() -> Instance {
    let mut i = Instance::new(Logger::new(Sink::Memory(Vec::new()), "rt", false));
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    i
}

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn set(i: &mut Instance, vals: &[(&str, f64)]) {
    let vrs: Vec<u32> = vals.iter().map(|(n, _)| vr(n)).collect();
    let xs: Vec<f64> = vals.iter().map(|(_, x)| *x).collect();
    assert_eq!(i.set_real(&vrs, &xs), Status::Ok);
}

fn get(i: &mut Instance, name: &str) -> f64 {
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr(name)], &mut v), Status::Ok);
    v[0]
}

fn init(i: &mut Instance) {
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
}

#[test]
fn setting_a_physical_parameter_prepares_the_parameters_anew_and_the_state_byte_round_trip_too() {
    let mut i = new_instance();
    set(&mut i, &[("d", 0.05), ("e_l", 0.3)]);
    let mp = i.core.params;
    assert!(matches!(mp.prepared(), std::borrow::Cow::Borrowed(_)), "refreshed when set");
    assert_eq!(*mp.prepared(), mp.phys.prepare());
    init(&mut i);
    let back = state_bytes::deserialize(&state_bytes::serialize(&i.core)).unwrap();
    assert!(matches!(back.params.prepared(), std::borrow::Cow::Borrowed(_)), "derived when read");
    assert_eq!(*back.params.prepared(), mp.phys.prepare());
}

/// Spec §7 fig6a: θs0 = 0, Ẏ ramp 0.17 m/s² to 3.2 s, controller gains 0, DLS λ² = 1e-2.
#[test]
fn fig6a_open_loop_ramp() {
    let mut i = new_instance();
    assert_eq!(i.set_integer(&[vr("mode")], &[1]), Status::Ok);
    set(&mut i, &[("K_p", 0.0), ("K_i", 0.0)]);
    init(&mut i);
    set(&mut i, &[("v_ref[2]", 0.0), ("a_ref[2]", 0.17)]);
    let dt = 0.01;
    let mut max_tau: f64 = 0.0;
    for k in 0..600 {
        if k == 320 {
            set(&mut i, &[("v_ref[2]", 0.544), ("a_ref[2]", 0.0)]);
        }
        assert_eq!(i.do_step(k as f64 * dt, dt), Status::Ok);
        for n in ["tau_applied[1]", "tau_applied[2]", "tau_applied[3]"] {
            max_tau = max_tau.max(get(&mut i, n).abs());
        }
    }
    let ydot = get(&mut i, "v[2]");
    let y = get(&mut i, "Y");
    assert!((ydot - 0.543912).abs() < 2e-6, "Ydot(6) = {ydot}");
    assert!((y - 2.393214).abs() < 2e-6, "Y(6) = {y}");
    assert!((max_tau - 0.0686).abs() < 1e-4, "max tau {max_tau}");
    for n in ["theta_s[1]", "theta_s[2]", "theta_s[3]", "X", "phi"] {
        assert!(get(&mut i, n).abs() < 1e-12, "{n}");
    }
}

/// Closed loop: pure rotation reference (a regular configuration), the PI removes the DLS bias.
#[test]
fn mode1_pi_tracks_rotation() {
    let mut i = new_instance();
    assert_eq!(i.set_integer(&[vr("mode")], &[1]), Status::Ok);
    set(&mut i, &[("theta_s_0[1]", deg(10.0)), ("theta_s_0[2]", deg(-20.0)), ("theta_s_0[3]", deg(30.0))]);
    init(&mut i);
    set(&mut i, &[("v_ref[3]", 0.5)]);
    for k in 0..1000 {
        assert_eq!(i.do_step(k as f64 * 0.01, 0.01), Status::Ok);
    }
    assert!((get(&mut i, "v[3]") - 0.5).abs() < 1e-4, "{}", get(&mut i, "v[3]"));
    assert!(get(&mut i, "v[1]").abs() < 1e-4);
    assert!(get(&mut i, "v[2]").abs() < 1e-4);
    assert!(get(&mut i, "det_J_inx").abs() > 1.0);
    assert!((get(&mut i, "v_ref_eff[3]") - 0.5).abs() < 1e-15);
}

/// dT/dt = τ·θ̇x (spec §5): kinetic energy change equals the integrated wheel power.
#[test]
fn energy_balance_mode0() {
    let mut i = new_instance();
    set(&mut i, &[("theta_s_0[1]", 0.3), ("theta_s_0[2]", -1.0), ("theta_s_0[3]", 2.0), ("v_0[1]", 0.1)]);
    init(&mut i);
    set(&mut i, &[("tau[1]", 0.2), ("tau[2]", -0.1), ("tau[3]", 0.15)]);
    let t0 = get(&mut i, "kinetic_energy");
    let dt = 1e-3;
    let mut work = 0.0;
    let mut p_prev = get(&mut i, "power");
    for k in 0..2000 {
        assert_eq!(i.do_step(k as f64 * dt, dt), Status::Ok);
        let p = get(&mut i, "power");
        work += 0.5 * (p + p_prev) * dt;
        p_prev = p;
    }
    let t1 = get(&mut i, "kinetic_energy");
    assert!(((t1 - t0) - work).abs() < 1e-5 * work.abs().max(1e-3), "dT {} vs W {work}", t1 - t0);
}

fn run_steps(i: &mut Instance, t0: f64, n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 0..n {
        let t = t0 + k as f64 * 0.05;
        // input changes on the way, including a new reference mid-run
        if k == 3 {
            set(i, &[("v_ref[1]", 0.2), ("a_ref[1]", 0.1), ("a_ref[3]", -0.05)]);
        }
        assert_eq!(i.do_step(t, 0.05), Status::Ok);
        for n in ["X", "Y", "phi", "theta_s[3]", "tau_applied[2]", "e_int[1]"] {
            out.push(get(i, n));
        }
    }
    out
}

#[test]
fn fmu_state_round_trip_is_bit_exact_also_in_another_instance() {
    let mut a = new_instance();
    assert_eq!(a.set_integer(&[vr("mode")], &[1]), Status::Ok);
    set(&mut a, &[("theta_s_0[1]", 0.7), ("theta_s_0[2]", -0.7), ("theta_s_0[3]", 1.5)]);
    init(&mut a);
    set(&mut a, &[("v_ref[2]", 0.1), ("a_ref[2]", 0.17)]);
    for k in 0..7 {
        assert_eq!(a.do_step(k as f64 * 0.05, 0.05), Status::Ok);
    }
    let t = a.core.t;
    let saved = a.get_state();
    let bytes = state_bytes::serialize(&saved);
    let first = run_steps(&mut a, t, 20);
    // restore into the same instance
    assert_eq!(a.set_state(&saved), Status::Ok);
    let again = run_steps(&mut a, t, 20);
    assert_eq!(
        first.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        again.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    // restore the serialized bytes into a fresh instance that was never initialized
    let mut b = Instance::new(Logger::new(Sink::Memory(Vec::new()), "other", false));
    assert_eq!(b.set_state(&state_bytes::deserialize(&bytes).unwrap()), Status::Ok);
    let third = run_steps(&mut b, t, 20);
    assert_eq!(
        first.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        third.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(b.get_real_status(StatusKind::LastSuccessfulTime).unwrap(), a.core.t);
}

#[test]
fn many_instances_on_several_threads_agree() {
    let run = |mode: i32| {
        let mut i = new_instance();
        assert_eq!(i.set_integer(&[vr("mode")], &[mode]), Status::Ok);
        set(&mut i, &[("theta_s_0[1]", 0.2), ("v_0[2]", 0.1)]);
        init(&mut i);
        set(&mut i, &[("tau[1]", 0.1), ("v_ref[1]", 0.3)]);
        for k in 0..100 {
            assert_eq!(i.do_step(k as f64 * 0.02, 0.02), Status::Ok);
        }
        (get(&mut i, "X").to_bits(), get(&mut i, "theta_s[1]").to_bits())
    };
    let expect = [run(0), run(1)];
    let handles: Vec<_> = (0..8).map(|k| std::thread::spawn(move || (k % 2, run((k % 2) as i32)))).collect();
    for h in handles {
        let (m, r) = h.join().unwrap();
        assert_eq!(r, expect[m]);
    }
}

#[test]
fn non_physics_defaults_equal_robot_description() {
    let toml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/c3p.toml")).unwrap();
    let mut in_params = false;
    let mut found = 0;
    let d = ModelParams::default();
    for line in toml.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.starts_with('[') {
            in_params = line.starts_with("[parameters.");
            continue;
        }
        let Some((k, v)) = line.split_once('=') else { continue };
        if !in_params {
            continue;
        }
        // `name = { value = 0.343, unit = "m", ... }`
        let v = v.split_once("value =").expect("`value =` in a parameter").1;
        let v: f64 = v.split(',').next().unwrap().trim().parse().unwrap();
        // every parameter of the description is a parameter of the model, by its name (the one list)
        let p = Param::by_name(k.trim())
            .unwrap_or_else(|| panic!("parameter {} of robots/c3p.toml is not in the model", k.trim()));
        let ours = p.get(&d);
        assert_eq!(ours, v, "{k}");
        found += 1;
    }
    assert_eq!(found, c3p_generated::N_PARAMS + c3p_generated::N_RUNTIME_PARAMS);
}
