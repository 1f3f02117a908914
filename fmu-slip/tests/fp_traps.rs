//! Issue 29 item 3 for C3Pslip.fmu: the calls of `fmu/tests/fp_traps/scenarios.rs` with the
//! invalid-operation and division-by-zero traps enabled, in a child process (see
//! `fmu/tests/fp_traps.rs`), plus the slip model's stiffest contact: `v_c` at its minimum while
//! rolling.
#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use c3p_fmu_slip as lib;

#[path = "../../fmu/tests/fp_traps/scenarios.rs"]
mod scenarios;
#[path = "../../fmu/tests/fp_traps/traps.rs"]
mod traps;

#[test]
fn co_simulation_under_fp_traps() {
    traps::in_trapping_child("co_simulation_under_fp_traps", scenarios::co_simulation);
}

#[test]
fn model_exchange_under_fp_traps() {
    traps::in_trapping_child("model_exchange_under_fp_traps", scenarios::model_exchange);
}

/// The stiffest contact the description accepts, `v_c` = 1e-9 m/s, rolling at 0.5 m/s under the
/// velocity loop: Co-Simulation steps (Discard allowed once `max_internal_steps` is spent), every
/// output, the FMU state, and in Model Exchange the derivatives and the directional derivatives.
#[test]
fn the_stiffest_contact_under_fp_traps() {
    traps::in_trapping_child("the_stiffest_contact_under_fp_traps", || {
        use lib::fmi::func::{Interface, Status};
        use lib::fmi::instance::Instance;
        use lib::fmi::logger::{Logger, Sink};
        use lib::variables::{states, table, Causality};
        let vr = |n: &str| table().iter().find(|v| v.name == n).unwrap_or_else(|| panic!("{n}")).vr;
        for interface in [Interface::CoSimulation, Interface::ModelExchange] {
            let mut i = Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "stiff", false), interface);
            assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
            assert_eq!(i.set_integer(&[vr("mode"), vr("max_internal_steps")], &[1, 2000]), Status::Ok);
            assert_eq!(i.set_real(&[vr("v_c"), vr("v_0[1]"), vr("mu")], &[1e-9, 0.5, 0.3]), Status::Ok);
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
            assert_eq!(i.set_real(&[vr("v_ref[1]"), vr("v_ref[2]")], &[0.5, 0.4]), Status::Ok);
            let outs: Vec<u32> = table().iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr).collect();
            let mut y = vec![0.0; outs.len()];
            if interface == Interface::CoSimulation {
                for _ in 0..20 {
                    let t = i.core.t;
                    let s = i.do_step(t, 1e-3);
                    assert!(s == Status::Ok || s == Status::Discard, "{s:?}");
                    assert_eq!(i.get_real(&outs, &mut y), Status::Ok);
                }
                let core = i.get_state();
                assert_eq!(i.set_state(&core), Status::Ok);
            } else {
                assert!(i.new_discrete_states().is_ok());
                assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
                let mut dx = vec![0.0; states().len()];
                assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
                assert_eq!(i.get_real(&outs, &mut y), Status::Ok);
                let mut col = vec![0.0; outs.len()];
                for k in [vr("theta_x_dot[1]"), vr("v[1]"), vr("v_ref[1]")] {
                    assert_eq!(i.get_directional_derivative(&outs, &[k], &[1.0], &mut col), Status::Ok);
                }
            }
        }
    });
}
