//! C3Pslip.fmu through the safe Rust API (`cargo test -p c3p-fmu-slip`): the FMU is
//! the slip runtime (`c3p_model::slip::simulate` on the same grid gives every output bit for
//! bit, in both modes), Model Exchange derivatives are the runtime's, the exact directional and
//! adjoint derivatives agree with central differences of the FMU's own derivatives and outputs,
//! an FMU state carries the contact's parameters, and a bad `mu` is refused by name.

use c3p_fmu_slip::fmi::func::{Interface, Status};
use c3p_fmu_slip::fmi::instance::Instance;
use c3p_fmu_slip::fmi::logger::{Logger, Sink};
use c3p_fmu_slip::fmi::state_bytes;
use c3p_fmu_slip::model::{self, NS};
use c3p_fmu_slip::variables::{states, table};
use c3p_model::slip::linearize::N_OUT;
use c3p_model::slip::{simulate, SlipParams};
use c3p_model::{Grid, InputSet, Param};

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn instance(interface: Interface) -> Instance {
    Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "slip", false), interface)
}

fn last_msg(i: &Instance) -> String {
    i.logger.messages().last().map(|m| m.2.clone()).unwrap_or_default()
}

/// An initialized instance with the parameters of `sp`, set by name.
fn initialized(sp: &SlipParams, interface: Interface) -> Instance {
    let mut i = instance(interface);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_integer(&[vr("mode")], &[sp.base.mode]), Status::Ok);
    for p in Param::all() {
        assert_eq!(i.set_real(&[vr(&p.name())], &[p.get(&sp.base)]), Status::Ok, "{}", p.name());
    }
    assert_eq!(i.set_real(&[vr("mu"), vr("v_c")], &[sp.mu, sp.v_c]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok, "{}", last_msg(&i));
    i
}

fn set_inputs(i: &mut Instance, set: &InputSet) {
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
}

/// The FMU's Co-Simulation run against `simulate` on the same grid: every output, bit for bit.
fn same(sp: &SlipParams, grid: &Grid, drive: &dyn Fn(f64) -> InputSet) {
    let native = simulate(sp, grid, |t, _| drive(t)).expect("native run");
    let mut i = initialized(sp, Interface::CoSimulation);
    for k in 0..=grid.steps() {
        let t = i.core.t;
        set_inputs(&mut i, &drive(t));
        let flat: Vec<f64> = native.outputs[k].groups().iter().flat_map(|(_, g)| g.iter().copied()).collect();
        assert_eq!(&i.outputs().values[..N_OUT], &flat[..], "grid point {k} (t = {t})");
        if k < grid.steps() {
            assert_eq!(i.do_step(t, grid.at(k + 1) - t), Status::Ok, "step at t = {t}: {}", last_msg(&i));
        }
    }
    assert!(i.stats.jacobians > 0, "Rodas4 used the Jacobian");
}

fn fig9p(mu: f64) -> SlipParams {
    let mut sp = SlipParams { mu, ..SlipParams::default() };
    sp.base.mode = 1;
    sp.base.theta_s_0 = [135.0f64.to_radians(), 135.5f64.to_radians(), 134.5f64.to_radians()];
    sp
}

fn step_to(v: [f64; 3]) -> impl Fn(f64) -> InputSet {
    move |t: f64| if t == 0.0 { InputSet { v_ref: Some(v), ..Default::default() } } else { InputSet::default() }
}

#[test]
fn fig9p_on_a_slippery_floor_natively_is_the_fmu_bit_for_bit() {
    same(&fig9p(0.2), &Grid::new(0.0, 1.0, 0.01).unwrap(), &step_to([0.5, 0.5, 0.0]));
}

#[test]
fn torque_mode_with_friction_and_the_anti_windup_natively_is_the_fmu_bit_for_bit() {
    let mut sp = SlipParams { v_c: 2e-3, ..SlipParams::default() };
    sp.base.theta_s_0 = [45f64.to_radians(), -45f64.to_radians(), 90f64.to_radians()];
    for (name, v) in [("b_s", 0.01), ("f_x", 0.02), ("c_rr", 0.01), ("x_G", 0.02)] {
        Param::by_name(name).unwrap().set(&mut sp.base, v);
    }
    sp.base.refresh();
    let tau = |t: f64| InputSet { tau: Some([0.8 * (t + 0.1).sin(), -0.6, 0.4]), ..Default::default() };
    same(&sp, &Grid::new(0.0, 0.5, 0.02).unwrap(), &tau);
    let mut windup = fig9p(0.8);
    windup.base.e_int_max = [0.02, 0.05, 0.1];
    same(&windup, &Grid::new(0.0, 0.5, 0.01).unwrap(), &step_to([0.5, 0.5, 0.2]));
}

/// A Model Exchange instance at a sliding state (the wheels' rates off rolling) with inputs set.
fn sliding(mode: i32) -> Instance {
    let mut sp = fig9p(0.3);
    sp.base.mode = mode;
    let mut i = initialized(&sp, Interface::ModelExchange);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    let mut x = [0.0; NS];
    assert_eq!(i.get_continuous_states(&mut x), Status::Ok);
    for (k, v) in x.iter_mut().enumerate() {
        *v += 0.05 * ((k as f64) * 1.7).sin();
    }
    assert_eq!(i.set_time(0.4), Status::Ok);
    assert_eq!(i.set_continuous_states(&x), Status::Ok);
    set_inputs(
        &mut i,
        &InputSet { tau: Some([0.3, -0.2, 0.1]), v_ref: Some([0.4, 0.3, 0.1]), a_ref: Some([0.1, 0.0, -0.1]) },
    );
    i
}

#[test]
fn model_exchange_derivatives_are_the_runtime_s() {
    for mode in [0, 1] {
        let mut i = sliding(mode);
        let mut dx = [0.0; NS];
        assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
        let c = &i.core;
        assert_eq!(dx, model::derivative(&c.params, &c.inputs, c.t, &c.y));
        assert!(dx.iter().all(|v| v.is_finite()));
        let slip = i.get_real(&[vr("slip_indicator")], &mut [0.0]);
        assert_eq!(slip, Status::Ok);
        assert_eq!(i.get_derivatives(&mut dx[..NS - 1]), Status::Error);
        assert!(last_msg(&i).contains("21 continuous states"), "{}", last_msg(&i));
    }
}

#[test]
fn directional_and_adjoint_derivatives_are_the_differences_of_the_fmu() {
    for mode in [0, 1] {
        let mut i = sliding(mode);
        let unknowns: Vec<u32> = states()
            .iter()
            .map(|&(_, d)| d)
            .map(|d| table().iter().find(|v| v.field == d).unwrap().vr)
            .chain(
                ["slip_indicator", "friction_force_lat[2]", "v_sensed[1]", "power_slip", "det_J_inx", "v_body[2]"]
                    .map(vr),
            )
            .collect();
        let knowns: Vec<u32> = states()
            .iter()
            .map(|&(x, _)| table().iter().find(|v| v.field == x).unwrap().vr)
            .chain(["tau[1]", "v_ref[2]", "a_ref[3]"].map(vr))
            .collect();
        let value = |i: &mut Instance| {
            let mut v = vec![0.0; unknowns.len()];
            assert_eq!(i.get_real(&unknowns, &mut v), Status::Ok);
            v
        };
        let mut columns = Vec::new();
        for (k, &known) in knowns.iter().enumerate() {
            let mut exact = vec![0.0; unknowns.len()];
            assert_eq!(i.get_directional_derivative(&unknowns, &[known], &[1.0], &mut exact), Status::Ok);
            // central difference of the FMU's own values (a known state or input moved by ±h)
            let mut x0 = [0.0; 1];
            assert_eq!(i.get_real(&[known], &mut x0), Status::Ok);
            let h = 1e-6 * (1.0 + x0[0].abs());
            let at = |i: &mut Instance, x: f64| {
                let mut y = [0.0; NS];
                i.get_continuous_states(&mut y);
                match states().iter().position(|&(s, _)| table()[known as usize].field == s) {
                    Some(j) => {
                        y[j] = x;
                        assert_eq!(i.set_continuous_states(&y), Status::Ok);
                    }
                    None => assert_eq!(i.set_real(&[known], &[x]), Status::Ok),
                }
                value(i)
            };
            let (up, down) = (at(&mut i, x0[0] + h), at(&mut i, x0[0] - h));
            at(&mut i, x0[0]);
            for (r, (&e, (u, d))) in exact.iter().zip(up.iter().zip(&down)).enumerate() {
                let fd = (u - d) / (2.0 * h);
                let name = &table()[unknowns[r] as usize].name;
                let tol = 1e-5 * (1.0 + fd.abs().max(e.abs()));
                assert!(
                    (e - fd).abs() <= tol,
                    "mode {mode}: d {name} / d {}: exact {e}, difference {fd}",
                    table()[known as usize].name
                );
            }
            columns.push((k, exact));
        }
        // the adjoint is the transpose
        let seed: Vec<f64> = (0..unknowns.len()).map(|r| 1.0 + 0.1 * r as f64).collect();
        let mut sens = vec![0.0; knowns.len()];
        assert_eq!(i.get_adjoint_derivative(&unknowns, &knowns, &seed, &mut sens), Status::Ok);
        for (k, col) in &columns {
            let want: f64 = col.iter().zip(&seed).map(|(a, w)| a * w).sum();
            assert!((sens[*k] - want).abs() <= 1e-12 * (1.0 + want.abs()), "adjoint {k}: {} vs {want}", sens[*k]);
        }
    }
}

#[test]
fn an_fmu_state_carries_the_contact_and_continues_bit_for_bit() {
    let mut i = initialized(&fig9p(0.35), Interface::CoSimulation);
    set_inputs(&mut i, &step_to([0.5, 0.5, 0.0])(0.0));
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    let bytes = state_bytes::serialize(&i.get_state());
    let back = state_bytes::deserialize(&bytes).expect("round trip");
    assert_eq!(model::extra_param(&back.params, c3p_fmu_slip::variables::Field::Mu), Some(0.35));
    let mut j = instance(Interface::CoSimulation);
    assert_eq!(j.set_state(&back), Status::Ok);
    for k in 0..5 {
        let t = 0.1 + 0.05 * k as f64;
        assert_eq!(i.do_step(t, 0.05), Status::Ok);
        assert_eq!(j.do_step(t, 0.05), Status::Ok);
        assert_eq!(i.outputs(), j.outputs(), "after step {k}");
    }
}

#[test]
fn a_bad_contact_parameter_is_refused_by_name_and_the_instance_stays_usable() {
    let mut i = instance(Interface::CoSimulation);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_real(&[vr("mu")], &[f64::NAN]), Status::Error);
    assert_eq!(i.set_real(&[vr("mu")], &[-0.5]), Status::Ok, "taken; refused at initialization");
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(last_msg(&i).contains("mu"), "{}", last_msg(&i));
    assert_eq!(i.set_real(&[vr("mu")], &[0.6]), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok, "{}", last_msg(&i));
    let mut mu = [0.0];
    assert_eq!(i.get_real(&[vr("mu")], &mut mu), Status::Ok);
    assert_eq!(mu, [0.6]);
}

#[test]
fn mode_1_at_a_singular_configuration_warns_on_the_sensed_velocity() {
    // the default start: every wheel along Y, so the wheels cannot drive the platform along X
    let mut sp = SlipParams::default();
    sp.base.mode = 1;
    let mut i = initialized(&sp, Interface::CoSimulation);
    set_inputs(&mut i, &step_to([0.3, 0.0, 0.0])(0.0));
    for k in 0..150 {
        assert_eq!(i.do_step(0.01 * k as f64, 0.01), Status::Ok, "{}", last_msg(&i));
    }
    let warned: Vec<String> =
        i.logger.messages().iter().map(|m| m.2.clone()).filter(|m| m.contains("cannot follow")).collect();
    assert_eq!(warned.len(), 1, "one warning per episode: {warned:?}");
    assert!(warned[0].contains("along X"), "{}", warned[0]);
}
