//! Issue 29 item 4: one doStep's work is bounded. `max_internal_steps` is an Integer in
//! [1, 1e7] (the XML's `min`/`max`, refused by name outside it, in fmi2SetInteger and in a
//! crafted FMU state alike), and at the slip model's stiffest accepted settings (`v_c` = 1e-9,
//! `max_step` = 1e-9, the tightest tolerances) a doStep that would need more internal steps
//! stops after exactly `max_internal_steps` attempts with fmi2Discard, the state at its last
//! good time. The time one attempt takes is measured by `cargo xtask bench`, not here.

use c3p_fmu_slip::fmi::func::{Interface, Status};
use c3p_fmu_slip::fmi::instance::{Instance, StatusKind};
use c3p_fmu_slip::fmi::logger::{Logger, Sink};
use c3p_fmu_slip::fmi::state_bytes;
use c3p_fmu_slip::variables::table;

fn var(name: &str) -> &'static c3p_fmu_slip::variables::Variable {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}"))
}

fn stiffest(max_internal_steps: i32) -> Instance {
    let mut i =
        Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "bounded", false), Interface::CoSimulation);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.set_integer(&[var("mode").vr], &[1]), Status::Ok);
    assert_eq!(i.set_integer(&[var("max_internal_steps").vr], &[max_internal_steps]), Status::Ok);
    for (n, v) in [("v_c", 1e-9), ("max_step", 1e-9), ("rel_tol", 1e-15), ("abs_tol", 1e-20), ("v_0[1]", 0.5)] {
        assert_eq!(i.set_real(&[var(n).vr], &[v]), Status::Ok, "{n}");
    }
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&[var("v_ref[2]").vr], &[0.3]), Status::Ok);
    i
}

#[test]
fn max_internal_steps_has_a_range_in_the_xml_and_in_the_binary() {
    let v = var("max_internal_steps");
    assert_eq!((v.min, v.max), (Some(1.0), Some(1e7)));
    let mut i = Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "range", false), Interface::CoSimulation);
    for bad in [0, -1, 10_000_001, i32::MAX] {
        assert_eq!(i.set_integer(&[v.vr], &[bad]), Status::Error, "{bad}");
        let msg = i.logger.messages().last().map(|m| m.2.clone()).unwrap_or_default();
        assert!(msg.contains("max_internal_steps") && msg.contains(&bad.to_string()), "{msg}");
    }
    let mut i = stiffest(10);
    // a valid FMU state edited to a larger limit (and given a valid checksum) is refused too
    let mut core = i.get_state();
    core.params.max_internal_steps = i32::MAX;
    let err = state_bytes::deserialize(&state_bytes::serialize(&core)).unwrap_err();
    assert!(err.contains("max_internal_steps = 2147483647"), "{err}");
}

#[test]
fn a_do_step_at_the_stiffest_settings_stops_after_max_internal_steps_attempts() {
    for limit in [1, 50, 400] {
        let mut i = stiffest(limit);
        let before = i.stats;
        // 1 ms would take a million internal steps of at most 1e-9 s
        assert_eq!(i.do_step(0.0, 1e-3), Status::Discard, "limit {limit}");
        let attempts = (i.stats.accepted - before.accepted) + (i.stats.rejected - before.rejected);
        assert_eq!(attempts, limit as u64, "attempts of one doStep with max_internal_steps = {limit}");
        let t = i.get_real_status(StatusKind::LastSuccessfulTime).unwrap();
        assert!((0.0..1e-3).contains(&t) && t <= limit as f64 * 1e-9 * (1.0 + 1e-9), "last successful time {t:e}");
        let msg = i.logger.messages().iter().map(|m| m.2.clone()).collect::<Vec<_>>().join("\n");
        assert!(msg.contains(&format!("{limit} internal steps")), "{msg}");
    }
}
