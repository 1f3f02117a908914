//! Issue 29 items 3 and 6: the fuzzer's calls with the invalid-operation and division-by-zero
//! traps enabled (as some Modelica tools and debuggers run an FMU), FMI 2.0 and FMI 3.0, in a
//! child process whose death by SIGFPE fails the test. The same budget as `fuzz.rs`.

use c3p_loader::fmi2::Api;
use c3p_loader::fmi3::Api3;
use c3p_stress::fuzz::{fmi3, fuzz};

#[path = "../../fmu/tests/fp_traps/traps.rs"]
mod traps;

#[test]
fn fuzz_fmi2_under_fp_traps() {
    traps::in_trapping_child("fuzz_fmi2_under_fp_traps", || {
        let r = fuzz(Api::linked(), 20_260_407, 20_000, |_| {});
        assert!(r.findings.is_empty(), "findings:\n{}", r.summary());
        println!("{}", r.summary());
    });
}

#[test]
fn fuzz_fmi3_under_fp_traps() {
    traps::in_trapping_child("fuzz_fmi3_under_fp_traps", || {
        let r = fmi3::differential(Api::linked(), Api3::linked(), 20_261_216, 10_000);
        assert!(r.findings.is_empty(), "{:#?}", r.findings);
    });
}
