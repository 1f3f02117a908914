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
