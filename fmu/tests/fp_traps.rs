//! Issue 29 item 3: with the invalid-operation and division-by-zero traps enabled, as some
//! Modelica tools and debuggers run an FMU, no call of C3P.fmu on inputs it accepts raises
//! SIGFPE (a 0/0 in the wind-up watch's conditioning killed the host in mode 1 at the default
//! start). The calls run in a child process, whose death by a signal fails the test.
#![cfg(all(target_os = "linux", target_arch = "x86_64", not(feature = "slip")))]

use c3p_fmu as lib;

#[path = "fp_traps/scenarios.rs"]
mod scenarios;
#[path = "fp_traps/traps.rs"]
mod traps;

#[test]
fn co_simulation_under_fp_traps() {
    traps::in_trapping_child("co_simulation_under_fp_traps", scenarios::co_simulation);
}

#[test]
fn model_exchange_under_fp_traps() {
    traps::in_trapping_child("model_exchange_under_fp_traps", scenarios::model_exchange);
}
