//! # c3p-fmu — the C3P as FMUs: FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange
//!
//! The FMI layer over the model runtime of `c3p-model`, one module per idea:
//!
//! * [`fmi`] — what both FMI versions share: the function table ([`fmi::func`]: every FMI
//!   operation with its C names, allowed phases and interface, and `Phase`, `Interface`,
//!   `Version`, `Status`), one instance and its state machine ([`fmi::instance`], exact
//!   directional and adjoint derivatives from `c3p_model::tangent`), the registries, the FMU-state
//!   bytes, the logger and its categories, and the helpers of the C layers;
//! * [`fmi2`] — the FMI 2.0 C layer (44 `fmi2*` functions, Co-Simulation and Model Exchange,
//!   and the FMI 2.0 C types), mirroring [`fmi3`], the FMI 3.0 one (75 `fmi3*` functions);
//! * [`description`] — both `modelDescription.xml` files, the ModelStructure and
//!   `documentation/index.html`, written from
//! * [`variables`] — the one variable table (and its FMI 3.0 view, [`variables::fmi3`]).
//!
//! Dependencies run one way (`tests/module_graph.rs` fails on a cycle among these modules). The
//! model itself (parameters, dynamics, PI loop, solver, `simulate`) is in `c3p-model`, which
//! knows nothing of FMI.
//!
//! `cargo xtask fmu` builds the cdylib and packages `target/fmu/C3P.fmu` and `C3P3.fmu`.

// Index loops read like the maths in the small dense linear algebra.
#![allow(clippy::needless_range_loop)]

#[macro_use]
pub mod fmi;
pub mod description;
pub mod fmi2;
pub mod fmi3;
pub mod model;
pub mod variables;

pub use description::documentation::{documentation_html, documentation_html_for};
pub use description::fmi2::{guid, model_description_xml};
