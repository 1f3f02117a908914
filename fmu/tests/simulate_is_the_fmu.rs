//! `c3p_model::simulate` (what the examples, the bench and the Python package run) is the FMU:
//! on the same communication grid with the same inputs, every output at every grid point equals
//! what the FMU's Co-Simulation instance reports, bit for bit, with and without the anti-windup
//! acting, in both modes.
// The no-slip model (C3P.fmu); the slip model's FMU is checked in `slip_instance.rs`.
#![cfg(not(feature = "slip"))]

use c3p_fmu::fmi::func::Status;
use c3p_fmu::fmi::instance::Instance;
use c3p_fmu::fmi::logger::{Logger, Sink};
use c3p_fmu::variables::table;
use c3p_model::{simulate, Grid, InputSet, ModelParams, Outputs, Param};

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

/// The FMU run: parameters set by name, the inputs of `drive` set at each communication point.
fn fmu_run(mp: &ModelParams, grid: &Grid, drive: &dyn Fn(f64) -> InputSet) -> Vec<Outputs> {
    let mut i = Instance::new(Logger::new(Sink::Memory(Vec::new()), "sim", false));
    assert_eq!(i.setup_experiment(None, grid.t_start, None), Status::Ok);
    let mode = [vr("mode")];
    assert_eq!(i.set_integer(&mode, &[mp.mode]), Status::Ok);
    for p in Param::all() {
        assert_eq!(i.set_real(&[vr(&p.name())], &[p.get(mp)]), Status::Ok, "{}", p.name());
    }
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let mut out = Vec::new();
    for k in 0..=grid.steps() {
        let t = i.core.t;
        let set = drive(t);
        let names = |b: &str, n: usize| (1..=n).map(|j| vr(&format!("{b}[{j}]"))).collect::<Vec<_>>();
        if let Some(tau) = set.tau {
            assert_eq!(i.set_real(&names("tau", tau.len()), &tau), Status::Ok);
        }
        if let Some(v) = set.v_ref {
            assert_eq!(i.set_real(&names("v_ref", 3), &v), Status::Ok);
        }
        if let Some(a) = set.a_ref {
            assert_eq!(i.set_real(&names("a_ref", 3), &a), Status::Ok);
        }
        out.push(i.outputs());
        if k < grid.steps() {
            let t_next = grid.at(k + 1);
            assert_eq!(i.do_step(t, t_next - t), Status::Ok, "step at t = {t}");
        }
    }
    out
}

fn same(mp: &ModelParams, grid: &Grid, drive: &dyn Fn(f64) -> InputSet) {
    let native = simulate(mp, grid, |t, _| drive(t)).expect("native run");
    let fmu = fmu_run(mp, grid, drive);
    assert_eq!(native.outputs.len(), fmu.len());
    for (k, (a, b)) in native.outputs.iter().zip(&fmu).enumerate() {
        assert_eq!(a, b, "grid point {k} (t = {})", native.t[k]);
    }
}

fn fig9p() -> ModelParams {
    let mut mp = ModelParams { mode: 1, ..ModelParams::default() };
    mp.theta_s_0 = [135.0f64.to_radians(), 135.5f64.to_radians(), 134.5f64.to_radians()];
    mp
}

#[test]
fn fig9p_natively_is_the_fmu_bit_for_bit() {
    let step = |t: f64| {
        if t == 0.0 {
            InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..Default::default() }
        } else {
            InputSet::default()
        }
    };
    same(&fig9p(), &Grid::new(0.0, 2.0, 0.005).unwrap(), &step);
}

#[test]
fn a_ramp_with_the_anti_windup_acting_natively_is_the_fmu_bit_for_bit() {
    // the default start cannot move along X: the integrator runs into e_int_max[1]
    let mp = ModelParams { mode: 1, e_int_max: [0.05, 0.1, 0.2], ..ModelParams::default() };
    let ramp = |t: f64| {
        if t == 0.0 {
            InputSet { v_ref: Some([0.3, 0.0, 0.0]), a_ref: Some([0.0, 0.1, 0.0]), ..Default::default() }
        } else if (t - 1.0).abs() < 1e-9 {
            InputSet { v_ref: Some([0.3, 0.1, 0.05]), a_ref: Some([0.0; 3]), ..Default::default() }
        } else {
            InputSet::default()
        }
    };
    same(&mp, &Grid::new(0.0, 2.0, 0.01).unwrap(), &ramp);
}

#[test]
fn torque_mode_natively_is_the_fmu_bit_for_bit() {
    let theta_s_0 = [45f64.to_radians(), -45f64.to_radians(), 90f64.to_radians()];
    let mp = ModelParams { theta_s_0, ..ModelParams::default() };
    let tau = |t: f64| InputSet { tau: Some([0.5 * (t + 0.1).sin(), -0.3, 0.2]), ..Default::default() };
    same(&mp, &Grid::new(0.0, 1.0, 0.02).unwrap(), &tau);
}
