//! # c3p-fmu — the C3P as FMUs: FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange
//!
//! The FMI layer over the model runtime of `c3p-model`: one instance and state machine for both
//! FMI versions (`instance/`, phases from the function table `func.rs`), the FMI 2.0 C layer
//! (`ffi/`, `ffi_me.rs`: 44 `fmi2*` functions) and the FMI 3.0 one (`fmi3/`: 75 `fmi3*`
//! functions), exact directional and adjoint derivatives (from `c3p_model::tangent`), FMU-state
//! bytes, and the variable table (`variables/`) from which both `modelDescription.xml` files and
//! `documentation/index.html` are written. The model itself (parameters, dynamics, PI loop,
//! solver, `simulate`) is in `c3p-model`, which knows nothing of FMI.
//!
//! `cargo xtask fmu` builds the cdylib and packages `target/fmu/C3P.fmu` and `C3P3.fmu`.

// Index loops read like the maths in the small dense linear algebra.
#![allow(clippy::needless_range_loop)]

#[macro_use]
pub mod fmi;
pub mod description;
pub mod fmi2;
pub mod fmi3;
pub mod variables;

pub use description::documentation::{documentation_html, documentation_html_for};
pub use description::fmi2::{guid, model_description_xml};
