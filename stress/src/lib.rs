//! # c3p-stress — robustness of the C3P FMU (issue 7)
//!
//! Drivers that call the 34 exported `fmi2*` functions the way a hostile, careless or
//! long-running importer would, and check that the FMU never takes the process down:
//!
//! * [`fuzz`]: a seeded random driver with a shadow model of the FMI 2.0 state machine
//!   (bin `fuzz`, test `tests/fuzz.rs`);
//! * [`scenarios::leak_cycles`]: instantiate / step / FMU-state round trips / free, for
//!   valgrind (bin `leak_cycles`, test `tests/leaks.rs`);
//! * [`scenarios::run_recorded`]: deterministic runs for the thread test (`tests/threads.rs`);
//! * [`scenarios::long_run`]: 1000 s of fig9p-style motion with energy and constraint drift
//!   (bin `long_run`, test `tests/long_run.rs`);
//! * extreme but valid inputs (`tests/extreme.rs`).
//!
//! All drivers go through [`c3p_loader::fmi2::Api`], a table of the 34 C function pointers
//! taken from the linked `c3p_fmu` rlib or from a built shared library (`dlopen`).

// The harness hands opaque FMU pointers (components, states) on to the C functions, which
// check them; it never dereferences them itself.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod check;
pub mod fuzz;
pub mod harness;
pub mod scenarios;
