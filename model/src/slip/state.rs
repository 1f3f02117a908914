//! The state of the slip model: `q = (X, Y, φ, θs[1..N], θx[1..N])`, then every rate `q̇` (the
//! true platform velocity `ṗ` in the world frame first), then the PI integrator `∫e` (3): the
//! Model Exchange order of fmu-interface.md, "Slip model".

use c3p_generated::c3p_slip::N_Q;

/// Length of the state vector (21 for three casters).
pub const NS: usize = 2 * N_Q + 3;
/// Offset of `q̇`.
pub const I_QDOT: usize = N_Q;
/// Offset of the PI integrator.
pub const I_EINT: usize = 2 * N_Q;

/// `y` split into `(q, q̇, ∫e)`.
pub fn split(y: &[f64; NS]) -> ([f64; N_Q], [f64; N_Q], [f64; 3]) {
    let q = std::array::from_fn(|k| y[k]);
    let qdot = std::array::from_fn(|k| y[I_QDOT + k]);
    (q, qdot, [y[I_EINT], y[I_EINT + 1], y[I_EINT + 2]])
}
