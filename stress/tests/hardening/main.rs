//! Issue 12, "Hardening": one regression test (or two) per item, each of which fails against
//! the FMU of the commit before the fix. Expected values come from the contract
//! (`spec/fmu-interface.md`, "Behaviour on bad input" and "Robustness guarantees") and from the
//! declared `min`/`max` of modelDescription.xml, not from the code under test.
//!
//! One module per theme: [`reload`] (1. no leak per dlopen/dlclose), [`ranges`] (2. min/max on
//! every Real parameter, no non-finite output under OK; 3. a step whose end overflows, compact
//! floats in the log), [`handles`] (4. counts near 2^32; 5. stale and foreign handles),
//! [`threads`] (6. two threads on one instance, freeing during a call), [`windup`] (7. wind-up
//! in mode 1), [`panics`] (8. a caught panic stays in the FMU's log); shared helpers in
//! [`common`].
//!
//! Cases that crashed the host before (abort, segfault) run in a child process: the test runs
//! itself again with `C3P_HARDENING_CHILD=<test path>` and checks the child's exit and output.

mod common;
mod handles;
mod panics;
mod ranges;
mod reload;
mod threads;
mod windup;
