//! # c3p-fmu — the C3P as an FMI 2.0 Co-Simulation FMU
//!
//! The model runtime (state vector, adaptive Dormand–Prince solver, PI velocity loop with damped
//! inverse dynamics) on top of the generated equations of `c3p-generated`, the FMI 2.0 instance
//! state machine, the variable table from which `modelDescription.xml` and the documentation are
//! written, and a thin `extern "C"` layer exporting the 34 `fmi2*` functions.
//!
//! The model runs natively, without FMI: the velocity loop of mode 1 tracking the forward ramp
//! of the paper's Fig. 6a (`v_ref = 0.17 t` along Y), integrated for one second by the same
//! solver `fmi2DoStep` uses:
//!
//! ```
//! use c3p_fmu::model::{derivative, outputs, Inputs, ModelParams};
//! use c3p_fmu::solver::{integrate, Settings, Stats};
//!
//! let p = ModelParams { mode: 1, ..ModelParams::default() };
//! let mut inp = Inputs::new(0.0);
//! inp.a_ref = [0.0, 0.17, 0.0]; // v_ref(t) = v_ref + a_ref (t - t_set)
//! let s = Settings { rel_tol: p.rel_tol, abs_tol: p.abs_tol, max_step: p.max_step, max_steps: 100_000 };
//! let (mut t, mut h, mut y, mut stats) = (0.0, 0.0, p.initial_state(), Stats::default());
//! integrate(|t, y| derivative(&p, &inp, t, y), &s, &mut t, &mut y, 1.0, &mut h, &mut stats).unwrap();
//! let o = outputs(&p, &inp, t, &y);
//! assert!((o.v[1] - 0.17).abs() < 1e-3); // tracks the ramp
//! assert!((o.pose[1] - 0.085).abs() < 1e-3); // Y = 0.17 t²/2
//!
//! // At rest with ṗ = (0, 0.5, 0) the kinetic energy is spec §8's TS1 value.
//! let p = ModelParams { v_0: [0.0, 0.5, 0.0], ..ModelParams::default() };
//! let o = outputs(&p, &Inputs::new(0.0), 0.0, &p.initial_state());
//! assert!((o.kinetic_energy - 3.78125).abs() < 1e-12);
//! ```
//!
//! `cargo xtask fmu` builds the cdylib and packages `target/fmu/C3P.fmu`.

// Index loops read like the maths in the small dense linear algebra.
#![allow(clippy::needless_range_loop)]

#[macro_use]
mod c_macros;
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

pub use description::{documentation_html, documentation_html_for, guid, model_description_xml};
