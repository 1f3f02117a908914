//! The continuous state vector `y` (length [`NS`]), the same in both modes and both FMI
//! interfaces (the Model Exchange state order of fmu-interface.md):
//! `q = (X, Y, φ, θs[1..N], θx[1..N])`, then `ṗ = (Ẋ, Ẏ, φ̇)`, then the PI integrator `∫e` (3).

use c3p_generated::N_Q;

/// Length of the continuous state vector.
pub const NS: usize = N_Q + 3 + 3;
/// Offset of ṗ in the state vector.
pub const I_PDOT: usize = N_Q;
/// Offset of the PI integrator in the state vector.
pub const I_EINT: usize = N_Q + 3;

/// `y` split into `(q, ṗ, ∫e)`.
pub fn split(y: &[f64; NS]) -> ([f64; N_Q], [f64; 3], [f64; 3]) {
    let mut q = [0.0; N_Q];
    q.copy_from_slice(&y[..N_Q]);
    let pdot = [y[I_PDOT], y[I_PDOT + 1], y[I_PDOT + 2]];
    let e_int = [y[I_EINT], y[I_EINT + 1], y[I_EINT + 2]];
    (q, pdot, e_int)
}
