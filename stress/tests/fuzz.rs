//! The CI budget of the fuzzer: 20 000 random calls through the linked functions and 5 000
//! through the built cdylib (dlopen), each with a fixed seed; `STRESS_SEED` adds a run with
//! another seed. Long runs: `cargo run --release -p c3p-stress --bin fuzz -- --calls 1000000`.

use c3p_fmu::fmi2::types::*;
use c3p_loader::built_cdylib;
use c3p_loader::fmi2::{Api, FUNCTION_NAMES};
use c3p_stress::fuzz::{fuzz, Report};

fn assert_clean(r: &Report, min_calls: u64) {
    println!("{}", r.summary());
    assert!(r.findings.is_empty(), "findings:\n{}", r.summary());
    assert_eq!(r.status_count("Fatal"), 0);
    assert!(r.calls >= min_calls);
    // the run reached everything it is meant to exercise
    for f in FUNCTION_NAMES {
        assert!(r.per_function.get(f).copied().unwrap_or(0) > 0, "{f} never called");
    }
    assert!(r.steps_ok > 50 && r.status_count("Error") > 1000, "{}", r.summary());
    assert_eq!(r.states_created, r.states_freed);
}

#[test]
fn fuzz_linked_20000_calls() {
    let r = fuzz(Api::linked(), 20_260_407, 20_000, |_| {});
    assert_clean(&r, 20_000);
}

#[test]
fn fuzz_cdylib_5000_calls() {
    let Some(lib) = built_cdylib() else {
        eprintln!("no libc3p_fmu.so next to the test binary: skipped");
        return;
    };
    let api = Api::load(&lib).expect("dlopen the built cdylib");
    let r = fuzz(api, 77, 5_000, |_| {});
    assert_clean(&r, 5_000);
}

#[test]
fn fuzz_extra_seed_from_env() {
    if let Some(seed) = std::env::var("STRESS_SEED").ok().and_then(|s| s.parse().ok()) {
        let r = fuzz(Api::linked(), seed, 20_000, |_| {});
        assert_clean(&r, 20_000);
    }
}

#[test]
fn fuzz_runs_are_reproducible() {
    let a = fuzz(Api::linked(), 5, 3_000, |_| {});
    let b = fuzz(Api::linked(), 5, 3_000, |_| {});
    assert_eq!(a.calls, b.calls);
    assert_eq!(a.statuses, b.statuses);
    assert_eq!(a.simulated_time.to_bits(), b.simulated_time.to_bits());
}

// The oracle is not vacuous: an FMU that accepts bad steps, or reports non-finite outputs, or
// forgets to log its refusals, is caught.

unsafe extern "C" fn lenient_do_step(c: fmi2Component, t: f64, h: f64, b: fmi2Boolean) -> fmi2Status {
    match c3p_fmu::fmi2::fmi2DoStep(c, t, h, b) {
        FMI2_ERROR => FMI2_OK,
        s => s,
    }
}

unsafe extern "C" fn nan_get_real(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> fmi2Status {
    let s = c3p_fmu::fmi2::fmi2GetReal(c, vr, n, v);
    if s == FMI2_OK && n > 20 {
        *v.add(n - 1) = f64::NAN;
    }
    s
}

unsafe extern "C" fn silent_terminate(_c: fmi2Component) -> fmi2Status {
    FMI2_ERROR
}

#[test]
fn fuzz_catches_faulty_fmus() {
    let mut api = Api::linked();
    api.do_step = lenient_do_step;
    let r = fuzz(api, 3, 3_000, |_| {});
    assert!(r.findings.keys().any(|k| k.contains("fmi2DoStep: status OK where")), "{}", r.summary());

    let mut api = Api::linked();
    api.get_real = nan_get_real;
    let r = fuzz(api, 3, 3_000, |_| {});
    assert!(r.findings.keys().any(|k| k.contains("non-finite output")), "{}", r.summary());

    let mut api = Api::linked();
    api.terminate = silent_terminate;
    let r = fuzz(api, 3, 3_000, |_| {});
    assert!(
        r.findings.keys().any(|k| k.contains("fmi2Terminate: fmi2Error without an Error log line")),
        "{}",
        r.summary()
    );
}

/// The FMI 3.0 functions, driven against the FMI 2.0 ones on the same library: the same status
/// and the same values bit for bit for every translated call, fmi3Error with an fmi3 log line
/// for every FMI 3.0-only call, and nothing changed by a refusal.
///
/// 10 000 operations: valid but large §10 friction (with the small default `omega_c`) makes the
/// model stiff enough that DOPRI5 runs out of internal steps (fmi2Discard, as the contract says),
/// so fewer steps succeed per operation than before §10.
#[test]
fn fmi3_table_agrees_with_fmi2_10000_operations() {
    use c3p_loader::fmi3::Api3;
    let r = c3p_stress::fuzz::fmi3::differential(Api::linked(), Api3::linked(), 20_261_216, 10_000);
    println!("{} calls, {} steps OK, {} instances; statuses: {:?}", r.calls, r.steps_ok, r.instances, r.statuses);
    assert!(r.findings.is_empty(), "{:#?}", r.findings);
    assert!(r.steps_ok > 100, "the run must get past initialization and step: {} steps", r.steps_ok);
    assert!(r.status_count("Error") > 100 && r.status_count("OK") > 1000);
}

/// The same through the symbols the built cdylib exports.
#[test]
fn fmi3_table_of_the_cdylib_agrees_with_fmi2_3000_operations() {
    use c3p_loader::fmi3::Api3;
    let Some(lib) = built_cdylib() else {
        eprintln!("no libc3p_fmu.so next to the test binary: skipped");
        return;
    };
    let (api2, api3) = (Api::load(&lib).expect("dlopen"), Api3::load(&lib).expect("dlopen"));
    let r = c3p_stress::fuzz::fmi3::differential(api2, api3, 99, 3_000);
    assert!(r.findings.is_empty(), "{:#?}", r.findings);
}

/// The differential driver finds an FMI 3.0 layer that answers other values than FMI 2.0, and
/// one that accepts an FMI 3.0-only call it must refuse.
#[test]
fn fmi3_differential_catches_faulty_layers() {
    use c3p_fmu::fmi3::types::*;
    use c3p_loader::fmi3::Api3;
    unsafe extern "C" fn off_by_one_ulp(
        c: fmi3Instance,
        vr: *const u32,
        n: usize,
        v: *mut f64,
        nv: usize,
    ) -> fmi3Status {
        let s = c3p_fmu::fmi3::fmi3GetFloat64(c, vr, n, v, nv);
        if nv > 0 {
            *v = f64::from_bits((*v).to_bits() ^ 1);
        }
        s
    }
    unsafe extern "C" fn accepts(_: fmi3Instance) -> fmi3Status {
        0
    }
    let mut api3 = Api3::linked();
    api3.get_float64 = off_by_one_ulp;
    let r = c3p_stress::fuzz::fmi3::differential(Api::linked(), api3, 1, 2_000);
    assert!(r.findings.contains_key("values differ"), "{:#?}", r.findings);
    let mut api3 = Api3::linked();
    api3.enter_configuration_mode = accepts;
    let r = c3p_stress::fuzz::fmi3::differential(Api::linked(), api3, 1, 2_000);
    assert!(r.findings.contains_key("an FMI 3.0-only call not refused"), "{:#?}", r.findings);
}
