//! # c3p-generated — the C3P's equations, emitted by modelgen
//!
//! Straight-line `f64` code over fixed-size arrays, no dependencies: `src/c3p.rs` is written by
//! `cargo xtask regen` from `robots/c3p.toml` (never edited by hand). The reduced dynamics
//! `M_r p̈ + h_r = J_inxᵀ τ` solved for `p̈`, the constraint Jacobians, the energy:
//!
//! ```
//! use c3p_generated::{j_inx, kinetic_energy, rhs, Params, N_Q};
//! let p = Params::DEFAULT.prepare(); // the parameter-only work, once per parameter set
//! let q = [0.0; N_Q]; // pose 0, every caster steered to 0 (spec §8, TS1)
//! let pdot = [0.0, 0.5, 0.0]; // 0.5 m/s along Y
//! assert!((kinetic_energy(&p, &q, &pdot) - 3.78125).abs() < 1e-12);
//! let r = rhs(&p, &q, &pdot, &[0.5, -0.3, 0.2]); // wheel torques (N·m)
//! assert!((r.pdd[1] - 0.3305785123967).abs() < 1e-12);
//! assert!(r.theta_x_dot.iter().all(|w| (w - 12.5).abs() < 1e-12)); // rolling, no slip
//! assert!(j_inx(&p, &q).iter().all(|row| row[0] == 0.0)); // no wheel pushes along X: singular
//! ```

// Written by modelgen, formatted by prettyplease: `cargo fmt` must leave it as emitted.
#[rustfmt::skip]
mod c3p;
pub use c3p::*;

/// The slip model's description (`robots/c3p-slip.toml`, c3p-model.md §11): its no-slip terms
/// (what its mode-1 controller uses) and, in [`c3p_slip::unconstrained`], the model with
/// friction at the contacts. Feature `slip`.
#[cfg(feature = "slip")]
#[rustfmt::skip]
pub mod c3p_slip;
