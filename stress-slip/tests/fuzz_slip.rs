//! Issue 29 item 6: the fuzzer of c3p-stress against C3Pslip.fmu and C3Pslip3.fmu, with the
//! budget C3P.fmu gets (`stress/tests/fuzz.rs`: 20 000 FMI 2.0 calls linked and 5 000 through the
//! built library; the FMI 3.0 differential 10 000 and 3 000 operations), every run with the
//! invalid-operation and division-by-zero traps enabled (item 3) in a child process. The shadow
//! reads the slip model's own variable table (this crate compiles c3p-stress over
//! c3p-fmu-slip), and the outputs are checked by the slip model's identities (`check.rs`: the
//! friction law at the FMU's own slips, slip_indicator = ‖slip_residual‖, power, body-frame
//! velocity, det J_inx), not by the no-slip rolling constraints.

use c3p_loader::built_cdylib;
use c3p_loader::fmi2::{Api, FUNCTION_NAMES};
use c3p_loader::fmi3::Api3;
use c3p_stress_slip::fuzz::{fmi3, fuzz, Report};

#[path = "../../fmu/tests/fp_traps/traps.rs"]
mod traps;

fn assert_clean(r: &Report, min_calls: u64) {
    println!("{}", r.summary());
    assert!(c3p_stress_slip::check::slip_model(), "the linked model is C3Pslip");
    assert!(r.findings.is_empty(), "findings:\n{}", r.summary());
    assert_eq!(r.status_count("Fatal"), 0);
    assert!(r.calls >= min_calls);
    for f in FUNCTION_NAMES {
        assert!(r.per_function.get(f).copied().unwrap_or(0) > 0, "{f} never called");
    }
    assert!(r.steps_ok > 50 && r.status_count("Error") > 1000, "{}", r.summary());
    assert_eq!(r.states_created, r.states_freed);
}

fn library() -> Api {
    let lib = built_cdylib().expect("libc3p_fmu_slip.so is built beside the test binary");
    Api::load(&lib).expect("dlopen libc3p_fmu_slip.so")
}

#[test]
fn fuzz_slip_linked_20000_calls_under_fp_traps() {
    traps::in_trapping_child("fuzz_slip_linked_20000_calls_under_fp_traps", || {
        assert_clean(&fuzz(Api::linked(), 20_260_407, 20_000, |_| {}), 20_000)
    });
}

#[test]
fn fuzz_slip_cdylib_5000_calls_under_fp_traps() {
    traps::in_trapping_child("fuzz_slip_cdylib_5000_calls_under_fp_traps", || {
        assert_clean(&fuzz(library(), 77, 5_000, |_| {}), 5_000)
    });
}

#[test]
fn fmi3_slip_table_agrees_with_fmi2_10000_operations_under_fp_traps() {
    traps::in_trapping_child("fmi3_slip_table_agrees_with_fmi2_10000_operations_under_fp_traps", || {
        let r = fmi3::differential(Api::linked(), Api3::linked(), 20_261_216, 10_000);
        println!("{} calls, {} steps OK; statuses: {:?}", r.calls, r.steps_ok, r.statuses);
        assert!(r.findings.is_empty(), "{:#?}", r.findings);
        assert!(r.steps_ok > 100, "{} steps", r.steps_ok);
    });
}

#[test]
fn fmi3_slip_cdylib_agrees_with_fmi2_3000_operations_under_fp_traps() {
    traps::in_trapping_child("fmi3_slip_cdylib_agrees_with_fmi2_3000_operations_under_fp_traps", || {
        let lib = built_cdylib().expect("libc3p_fmu_slip.so");
        let (api2, api3) = (Api::load(&lib).expect("dlopen"), Api3::load(&lib).expect("dlopen"));
        let r = fmi3::differential(api2, api3, 99, 3_000);
        assert!(r.findings.is_empty(), "{:#?}", r.findings);
    });
}

/// The slip model's oracle is not vacuous: an FMU whose friction force is off the law is caught.
#[test]
fn the_slip_identities_catch_a_wrong_friction_force() {
    use c3p_stress_slip::check::{from_values, output_names, residuals};
    let mut f = c3p_stress_slip::scenarios::initialized(Api::linked(), "identities", 0, &[("v_0[1]", 0.3)]).unwrap();
    let mut sn = c3p_stress_slip::check::snapshot(&mut f).unwrap();
    let p = c3p_stress_slip::check::params_of(&mut f).unwrap();
    assert!(residuals(&p, &sn).max_rel() < 1e-12, "{:?}", residuals(&p, &sn));
    let k = output_names().iter().position(|n| n == "friction_force_long[2]").unwrap();
    sn.all[k] += 1e-3;
    let bad = from_values(sn.all.clone());
    assert!(residuals(&p, &bad).friction > 1e-6, "{:?}", residuals(&p, &bad));
}
