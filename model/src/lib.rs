//! # c3p-model — the C3P model runtime, without FMI
//!
//! Everything that decides what the C3P does, on top of the generated equations of
//! `c3p-generated`: the parameters with their names, units and ranges ([`Param`], from the
//! generated `PARAMS` / `RUNTIME_PARAMS`), the state layout, the dynamics of both modes (torque
//! input; the velocity loop of \[P\] Fig. 4 with PI, anti-windup and damped inverse dynamics),
//! the outputs, the exact tangent ([`tangent::Linearization`]), the adaptive Dormand–Prince
//! solver ([`solver`]) and the L-stable Rodas4 with the exact Jacobian for stiff models
//! ([`rosenbrock`], for the slip model of c3p-model.md §11), one communication step ([`step::advance`]) and [`simulate()`]. No FMI types, no
//! `extern "C"`: the FMU crate (`c3p-fmu`) is a C layer over this one, and the examples, the
//! bench and the Python package call [`simulate()`], so they all run exactly what the FMU runs.
//!
//! The velocity loop of mode 1 tracking the forward ramp of the paper's Fig. 6a
//! (`v_ref = 0.17 t` along Y) for one second, sampled every 10 ms:
//!
//! ```
//! use c3p_model::{simulate, Grid, InputSet, ModelParams};
//!
//! let p = ModelParams { mode: 1, ..ModelParams::default() };
//! let grid = Grid::new(0.0, 1.0, 0.01).unwrap();
//! // set once at t = 0: v_ref(t) = v_ref + a_ref (t - t_set)
//! let ramp = |t: f64, _: &_| if t == 0.0 {
//!     InputSet { v_ref: Some([0.0; 3]), a_ref: Some([0.0, 0.17, 0.0]), ..InputSet::default() }
//! } else {
//!     InputSet::default()
//! };
//! let run = simulate(&p, &grid, ramp).unwrap();
//! let o = run.outputs.last().unwrap();
//! assert!((o.v[1] - 0.17).abs() < 1e-3); // tracks the ramp
//! assert!((o.pose[1] - 0.085).abs() < 1e-3); // Y = 0.17 t²/2
//!
//! // At rest with ṗ = (0, 0.5, 0) the kinetic energy is spec §8's TS1 value.
//! let p = ModelParams { v_0: [0.0, 0.5, 0.0], ..ModelParams::default() };
//! let o = c3p_model::outputs(&p, &c3p_model::Inputs::new(0.0), 0.0, &p.initial_state());
//! assert!((o.kinetic_energy - 3.78125).abs() < 1e-12);
//! ```

// Index loops read like the maths in the small dense linear algebra.
#![allow(clippy::needless_range_loop)]

pub mod control;
pub mod dense;
pub mod dynamics;
pub mod inputs;
pub mod linalg;
pub mod outputs;
pub mod param;
pub mod params;
pub mod rosenbrock;
pub mod simulate;
#[cfg(feature = "slip")]
pub mod slip;
pub mod solver;
pub mod state;
pub mod step;
pub mod tangent;

pub use control::AntiWindup;
pub use dense::{simulate_dense_into, simulate_scheduled, Sampling, Schedule};
pub use dynamics::{conditioning, derivative, det_j_inx, evaluate, finite_derivative_into, Eval};
pub use inputs::Inputs;
pub use outputs::{outputs, Outputs};
pub use param::Param;
pub use params::*;
pub use simulate::{simulate, Grid, InputSet, SimError, Trajectory};
pub use state::{all_finite, I_EINT, I_PDOT, NS};
