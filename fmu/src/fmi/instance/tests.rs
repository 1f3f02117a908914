//! The state machine and value access of one instance, through its safe methods.

use super::*;
use crate::fmi::logger::Sink;
use crate::variables::table;

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn inst() -> Instance {
    Instance::new(Logger::new(Sink::Memory(Vec::new()), "test", false))
}

fn last_msg(i: &Instance) -> String {
    i.logger.messages().last().map(|m| m.2.clone()).unwrap_or_default()
}

fn initialized(mode: i32) -> Instance {
    let mut i = inst();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_integer(&[vr("mode")], &[mode]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

fn get(i: &mut Instance, name: &str) -> f64 {
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr(name)], &mut v), Status::Ok, "{name}");
    v[0]
}

#[test]
fn wrong_state_unknown_vr_wrong_type() {
    let mut i = inst();
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("X")], &mut v), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(last_msg(&i).contains("fmi2ExitInitializationMode"));
    assert_eq!(i.do_step(0.0, 0.1), Status::Error);
    assert!(last_msg(&i).contains("fmi2DoStep"));
    let mut i = initialized(0);
    assert_eq!(i.get_real(&[99999], &mut v), Status::Error);
    assert!(last_msg(&i).contains("99999"));
    assert_eq!(i.get_real(&[vr("mode")], &mut v), Status::Error);
    assert!(last_msg(&i).contains("\"mode\""));
    let mut n = [0];
    assert_eq!(i.get_integer(&[vr("X")], &mut n), Status::Error);
    // still usable
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
}

#[test]
fn refusals_do_not_change_anything() {
    let mut i = initialized(0);
    // non-finite input: refused, and the whole call is not taken
    let tau1 = vr("tau[1]");
    assert_eq!(i.set_real(&[tau1, vr("tau[2]")], &[1.0, f64::NAN]), Status::Error);
    assert!(last_msg(&i).contains("not finite"));
    assert_eq!(get(&mut i, "tau[1]"), 0.0);
    // parameters are fixed after initialization
    assert_eq!(i.set_real(&[vr("r")], &[0.05]), Status::Error);
    assert!(last_msg(&i).contains("\"r\""));
    // outputs are never settable
    assert_eq!(i.set_real(&[vr("X")], &[1.0]), Status::Error);
    // bad steps
    for (tc, h) in [(0.0, -0.1), (0.0, 0.0), (0.0, f64::INFINITY), (0.0, f64::NAN), (0.5, 0.1), (f64::NAN, 0.1)] {
        assert_eq!(i.do_step(tc, h), Status::Error, "tc {tc}, h {h}");
    }
    assert!(last_msg(&i).contains("currentCommunicationPoint"));
    assert_eq!(i.core.t, 0.0);
    assert_eq!(i.do_step(0.0, 0.25), Status::Ok);
    assert_eq!(i.core.t, 0.25);
    // tolerance of the communication point check
    assert_eq!(i.do_step(0.25 + 1e-10, 0.25), Status::Ok);
    assert_eq!(i.core.t, 0.5);
}

#[test]
fn mode_refused_when_set_and_params_checked_at_exit() {
    let mut i = inst();
    assert_eq!(i.set_integer(&[vr("mode")], &[2]), Status::Error);
    assert!(last_msg(&i).contains("mode = 2"));
    assert_eq!(i.core.params.mode, 0);
    assert_eq!(i.set_real(&[vr("e_l")], &[1.5]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(last_msg(&i).contains("e_l"), "{}", last_msg(&i));
    assert_eq!(i.core.phase, Phase::InitializationMode);
    for (name, bad) in [
        ("d", 0.0),
        ("r", -1.0),
        ("M_p", 0.0),
        ("I_wz", -1e-3),
        ("rel_tol", 0.0),
        ("max_step", -1.0),
        ("K_p", -1.0),
        ("lambda2", -1e-3),
    ] {
        assert_eq!(i.set_real(&[vr("e_l"), vr(name)], &[0.5, bad]), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Error);
        assert!(last_msg(&i).contains(&format!("parameter {name} ")), "{}", last_msg(&i));
        let good = variables::real_param(&ModelParams::default(), table()[vr(name) as usize].field).unwrap();
        assert_eq!(i.set_real(&[vr(name)], &[good]), Status::Ok);
    }
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
}

// The no-slip model's feedthrough (the slip model's platform does not feel the torque at once).
#[cfg(not(feature = "slip"))]
#[test]
fn outputs_consistent_at_start_and_feedthrough() {
    let mut i = inst();
    i.set_real(
        &[vr("theta_s_0[1]"), vr("theta_s_0[2]"), vr("theta_s_0[3]"), vr("v_0[1]"), vr("v_0[2]"), vr("v_0[3]")],
        &[0.7, -0.7, 1.5, 0.2, -0.1, 0.3],
    );
    i.enter_initialization_mode();
    assert_eq!(get(&mut i, "theta_s[2]"), -0.7);
    assert_eq!(get(&mut i, "v[2]"), -0.1);
    i.exit_initialization_mode();
    let a0 = get(&mut i, "a[1]");
    assert_eq!(i.set_real(&[vr("tau[1]")], &[0.5]), Status::Ok);
    let a1 = get(&mut i, "a[1]");
    assert_ne!(a0, a1);
    assert_eq!(get(&mut i, "tau_applied[1]"), 0.5);
    let p = get(&mut i, "power");
    assert!((p - 0.5 * get(&mut i, "theta_x_dot[1]")).abs() < 1e-15);
}

#[test]
fn discard_keeps_last_good_state() {
    let mut i = inst();
    i.set_integer(&[vr("max_internal_steps")], &[3]);
    i.set_real(&[vr("v_0[2]")], &[0.5]);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    assert_eq!(i.do_step(0.0, 1.0), Status::Discard);
    let t_last = i.get_real_status(StatusKind::LastSuccessfulTime).unwrap();
    assert!(t_last > 0.0 && t_last <= 3.0 * 0.05 + 1e-12, "{t_last}");
    assert_eq!(i.core.t, t_last);
    assert!((get(&mut i, "Y") - 0.5 * t_last).abs() < 1e-9);
    assert_eq!(i.logger.messages().last().unwrap().0, Status::Discard);
    // the next step starts there
    assert_eq!(i.do_step(t_last, 0.01), Status::Ok);
    assert_eq!(i.core.t, t_last + 0.01);
}

#[test]
fn steps_past_stop_time_are_refused() {
    let mut i = inst();
    assert_eq!(i.setup_experiment(None, 0.0, Some(0.3)), Status::Ok);
    i.set_real(&[vr("v_0[2]")], &[0.5]);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    // ten steps of 0.03 add up to 0.30000000000000004: accepted within the tolerance
    for _ in 0..10 {
        let t = i.core.t;
        assert_eq!(i.do_step(t, 0.03), Status::Ok, "t = {t}");
    }
    assert!((i.core.t - 0.3).abs() < 1e-15 && i.core.t != 0.3, "{}", i.core.t);
    // past stopTime: refused, named in the log, the state kept and the instance usable
    let before = i.core;
    assert_eq!(i.do_step(i.core.t, 0.01), Status::Error);
    let m = last_msg(&i);
    assert!(m.contains("fmi2DoStep") && m.contains("stopTime = 0.3") && m.contains("0.01"), "{m}");
    assert_eq!(i.core, before);
    assert_eq!(i.get_real_status(StatusKind::LastSuccessfulTime), Ok(before.t));
    assert!((get(&mut i, "Y") - 0.5 * before.t).abs() < 1e-9);
    // a step that ends just past stopTime by more than the tolerance
    let mut j = inst();
    assert_eq!(j.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
    j.enter_initialization_mode();
    j.exit_initialization_mode();
    assert_eq!(j.do_step(0.0, 1.0 + 2e-9), Status::Error);
    assert_eq!(j.core.t, 0.0);
    assert_eq!(j.do_step(0.0, 1.0 + 5e-10), Status::Ok);
    // the tolerance is relative for large stop times
    assert!(!past_stop_time(1e6 + 1e-4, 1e6));
    assert!(past_stop_time(1e6 + 1e-2, 1e6));
    assert!(!past_stop_time(-5.0, -5.0));
    // without a stop time, and after fmi2Reset, there is no limit
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    assert_eq!(i.do_step(0.0, 1.0), Status::Ok);
}

#[test]
fn reference_extrapolation_and_t_set() {
    let mut i = initialized(1);
    i.set_real(&[vr("v_ref[2]"), vr("a_ref[2]")], &[0.0, 0.17]);
    for k in 0..10 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    // not re-set: the ramp goes on
    assert!((get(&mut i, "v_ref_eff[2]") - 0.17).abs() < 1e-12);
    i.set_real(&[vr("v_ref[2]")], &[0.3]);
    assert!((get(&mut i, "v_ref_eff[2]") - 0.3).abs() < 1e-15);
    assert!((i.core.inputs.t_set[1] - 1.0).abs() < 1e-12);
}

#[test]
fn out_of_range_parameters_are_not_evaluated_until_valid_again_or_reset() {
    let mut i = inst();
    assert_eq!(i.set_real(&[vr("m_w")], &[0.0]), Status::Ok);
    let mut v = [0.0];
    assert_eq!(i.get_real(&[vr("kinetic_energy")], &mut v), Status::Error);
    assert!(last_msg(&i).contains("m_w"), "{}", last_msg(&i));
    assert_eq!(i.set_real(&[vr("m_w")], &[0.5]), Status::Ok);
    assert_eq!(i.get_real(&[vr("kinetic_energy")], &mut v), Status::Ok);
    // fmi2Reset restores the defaults, which are evaluated again
    assert_eq!(i.set_real(&[vr("m_w")], &[0.0]), Status::Ok);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.get_real(&[vr("kinetic_energy")], &mut v), Status::Ok, "{}", last_msg(&i));
}
