//! The slip model of c3p-model.md §11 on the runtime: every coordinate free, the wheels held by
//! regularised Coulomb friction (the generated `c3p_slip::unconstrained`), integrated by the
//! stiff [`crate::rosenbrock`] on its exact Jacobian. Feature `slip`.
//!
//! * [`state`]: `y = (q, q̇, e_int)`, the Model Exchange order of fmu-interface.md's slip model;
//! * [`params`]: the no-slip model's parameters (the robot, controller, solver, start) and `mu`,
//!   `v_c`; the initial state rolls without slip;
//! * [`dynamics`]: both modes; in mode 1 the loop senses what the robot senses (eq. (5): the
//!   platform velocity from the wheel and steering rates) and its inverse dynamics is the
//!   no-slip model's at the sensed velocity; the exact Jacobian of `ẏ`;
//! * [`outputs`](mod@outputs): true and sensed velocity, the eq. (5) residual, slips, friction forces, powers;
//! * [`linearize`](mod@linearize): `A`, `B`, `C`, `D` at a point, exact;
//! * [`simulate()`]: a run on a communication grid, as for the no-slip model.
//!
//! fig9p on the slippery floor of the slip example (μ = 0.2), mode 1, one second:
//!
//! ```
//! use c3p_model::slip::{simulate, SlipParams};
//! use c3p_model::{Grid, InputSet, ModelParams};
//! let deg = std::f64::consts::PI / 180.0;
//! let base = ModelParams { mode: 1, theta_s_0: [135.0 * deg, 135.5 * deg, 134.5 * deg], ..ModelParams::default() };
//! let sp = SlipParams { base, mu: 0.2, ..SlipParams::default() };
//! let step = |t: f64, _: &_| if t == 0.0 {
//!     InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..InputSet::default() }
//! } else {
//!     InputSet::default()
//! };
//! let run = simulate(&sp, &Grid::new(0.0, 1.0, 0.01).unwrap(), step).unwrap();
//! let o = run.outputs.last().unwrap();
//! assert!(o.slip_indicator >= 0.0 && o.power_slip >= 0.0);
//! assert!((o.v_sensed[0] - 0.5).abs() < 0.2); // the loop tracks what it senses
//! ```

pub mod dynamics;
pub mod linearize;
pub mod outputs;
pub mod params;
pub mod simulate;
pub mod state;
pub mod step;

pub use dynamics::{derivative, evaluate, jacobian, jacobian_with_inputs, SlipEval, SlipJacobian, N_INPUTS};
pub use linearize::{linearize, SlipLinearization};
pub use outputs::{outputs, SlipOutputs};
pub use params::SlipParams;
pub use simulate::{simulate, simulate_scheduled, SlipTrajectory};
pub use state::{I_EINT, I_QDOT, NS};
