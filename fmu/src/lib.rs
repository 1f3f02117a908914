//! # c3p-fmu — the C3P as an FMI 2.0 Co-Simulation FMU
//!
//! The model runtime (state vector, adaptive Dormand–Prince solver, PI velocity loop with damped
//! inverse dynamics) on top of the generated equations of `c3p-generated`, the FMI 2.0 instance
//! state machine, the variable table from which `modelDescription.xml` and the documentation are
//! written, and a thin `extern "C"` layer exporting the 34 `fmi2*` functions.
//!
//! ```
//! use c3p_fmu::model::{ModelParams, Inputs, outputs};
//! let p = ModelParams { v_0: [0.0, 0.5, 0.0], ..ModelParams::default() };
//! let o = outputs(&p, &Inputs::new(0.0), 0.0, &p.initial_state());
//! assert!((o.kinetic_energy - 3.78125).abs() < 1e-12); // spec §8, TS1
//! ```
//!
//! `cargo xtask fmu` builds the cdylib and packages `target/fmu/C3P.fmu`.

// Index loops read like the maths in the small dense linear algebra.
#![allow(clippy::needless_range_loop)]

pub mod c_layer;
pub mod control;
pub mod description;
pub mod description3;
pub mod ffi;
pub mod ffi_me;
pub mod fmi2_types;
pub mod fmi3;
pub mod fmi3_types;
pub mod func;
pub mod instance;
pub mod jacobian;
pub mod linalg;
pub mod logger;
pub mod model;
pub mod model_exchange;
pub mod registry;
pub mod solver;
pub mod state_bytes;
pub mod structure;
pub mod variables;
pub mod variables3;

pub use description::{documentation_html, guid, model_description_xml};
