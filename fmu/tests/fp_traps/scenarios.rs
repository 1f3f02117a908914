//! The calls of the floating-point-trap test (issue 29 item 3), shared by C3P.fmu
//! (`fmu/tests/fp_traps.rs`) and C3Pslip.fmu (`fmu-slip/tests/fp_traps.rs`): the crate under test
//! is `super::lib`. Every call an importer makes on inputs the FMU accepts, in both modes and
//! both interfaces: the singular default start under the velocity loop (the wind-up watch), the
//! paper's fig9p start, torques, every §10 extension on, Model Exchange derivatives, directional
//! derivatives of every known, FMU state, and a bad value refused.

use super::lib::fmi::func::{Interface, Status};
use super::lib::fmi::instance::Instance;
use super::lib::fmi::logger::{Logger, Sink};
use super::lib::fmi::state_bytes;
use super::lib::variables::{states, table, Causality, Type};

fn vr(name: &str) -> Option<u32> {
    table().iter().find(|v| v.name == name).map(|v| v.vr)
}

fn set(i: &mut Instance, name: &str, value: f64) {
    let vr = vr(name).unwrap_or_else(|| panic!("no variable {name}"));
    assert_eq!(i.set_real(&[vr], &[value]), Status::Ok, "{name} = {value}");
}

/// An initialized instance in `mode` with `params` set by name.
fn initialized(interface: Interface, mode: i32, params: &[(&str, f64)]) -> Instance {
    let mut i = Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "fp_traps", false), interface);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_integer(&[vr("mode").unwrap()], &[mode]), Status::Ok);
    for &(n, v) in params {
        set(&mut i, n, v);
    }
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let s = i.exit_initialization_mode();
    let msgs: Vec<String> = i.logger.messages().iter().map(|m| m.2.clone()).collect();
    assert_eq!(s, Status::Ok, "{msgs:?}");
    i
}

/// Every Real output and local, read as an importer reads them.
fn read_all(i: &mut Instance) {
    let vrs: Vec<u32> = table()
        .iter()
        .filter(|v| v.ty == Type::Real && matches!(v.causality, Causality::Output | Causality::Local))
        .map(|v| v.vr)
        .collect();
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(&vrs, &mut out), Status::Ok);
}

fn deg(d: f64) -> f64 {
    d.to_radians()
}

/// The parameter sets: the defaults, fig9p's start, and every §10 extension on.
fn starts() -> Vec<Vec<(&'static str, f64)>> {
    let fig9p = vec![("theta_s_0[1]", deg(135.0)), ("theta_s_0[2]", deg(135.5)), ("theta_s_0[3]", deg(134.5))];
    let mut extended = fig9p.clone();
    extended.extend([
        ("x_G", 0.02),
        ("y_G", -0.01),
        ("b_s", 0.01),
        ("f_s", 0.02),
        ("b_x", 0.01),
        ("f_x", 0.02),
        ("c_rr", 0.01),
        ("k_ax", 0.5),
        ("tau_max", 0.4),
        ("e_int_max[1]", 0.05),
    ]);
    vec![vec![], fig9p, extended]
}

/// Co-Simulation: 0.5 s in 10 ms steps with the velocity reference (0.5, 0, 0) (mode 1), or
/// torques (mode 0); then an FMU state round trip and a refused NaN.
pub fn co_simulation() {
    for mode in [0, 1] {
        for params in starts() {
            let mut i = initialized(Interface::CoSimulation, mode, &params);
            if mode == 1 {
                set(&mut i, "v_ref[1]", 0.5);
            } else {
                for k in 1..=3 {
                    set(&mut i, &format!("tau[{k}]"), 0.1 * k as f64);
                }
            }
            read_all(&mut i);
            for k in 0..50 {
                let t = i.core.t;
                assert_eq!(i.do_step(t, 0.01), Status::Ok, "mode {mode}, step {k}");
                read_all(&mut i);
            }
            let core = i.get_state();
            let bytes = state_bytes::serialize(&core);
            let back = state_bytes::deserialize(&bytes).expect("own bytes");
            assert_eq!(i.set_state(&back), Status::Ok);
            assert_eq!(i.set_real(&[vr("v_ref[2]").unwrap()], &[f64::NAN]), Status::Error);
        }
    }
}

/// Model Exchange: derivatives, outputs and the directional derivative of every known (the
/// states and the inputs) at the start and at a moved state.
pub fn model_exchange() {
    let nx = states().len();
    let knowns: Vec<u32> = states()
        .iter()
        .map(|&(x, _)| table().iter().find(|v| v.field == x).expect("state row").vr)
        .chain(table().iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr))
        .collect();
    let unknowns: Vec<u32> = table()
        .iter()
        .filter(|v| v.causality == Causality::Output || v.derivative_of.is_some())
        .map(|v| v.vr)
        .collect();
    for mode in [0, 1] {
        for params in starts() {
            let mut i = initialized(Interface::ModelExchange, mode, &params);
            assert!(i.new_discrete_states().is_ok());
            assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
            set(&mut i, "v_ref[1]", 0.5);
            set(&mut i, "tau[2]", 0.2);
            let mut x = vec![0.0; nx];
            let mut dx = vec![0.0; nx];
            for moved in [false, true] {
                assert_eq!(i.get_continuous_states(&mut x), Status::Ok);
                if moved {
                    x.iter_mut().enumerate().for_each(|(k, v)| *v += 0.01 * (k as f64 + 1.0));
                    assert_eq!(i.set_continuous_states(&x), Status::Ok);
                }
                assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
                read_all(&mut i);
                let mut col = vec![0.0; unknowns.len()];
                for &k in &knowns {
                    let s = i.get_directional_derivative(&unknowns, &[k], &[1.0], &mut col);
                    assert_eq!(s, Status::Ok, "known vr {k}: {:?}", i.logger.messages().last());
                }
            }
        }
    }
}
