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

/// No element is infinite or NaN. One pass without early exits on the bits, which the compiler
/// vectorises with plain SSE2 integer operations: a double is finite exactly when its exponent
/// field is not all ones, and adding one to that field carries into the sign bit exactly then.
#[inline]
pub fn all_finite<const K: usize>(x: &[f64; K]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    const EXP_ONE: u64 = 0x0010_0000_0000_0000;
    x.iter().fold(0u64, |bad, v| bad | ((v.to_bits() & EXP) + EXP_ONE)) >> 63 == 0
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_is_is_finite_for_every_class_of_double() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0, // subnormal
            -f64::MIN_POSITIVE / 4.0,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001), // signalling NaN
            f64::from_bits(0xfff8_0000_0000_0001),
        ];
        for &v in &values {
            assert_eq!(all_finite(&[v]), v.is_finite(), "{v:e} ({:#x})", v.to_bits());
            for &w in &values {
                let x = [1.0, v, 2.0, w];
                assert_eq!(all_finite(&x), x.iter().all(|a| a.is_finite()), "{v:e} {w:e}");
            }
        }
        assert!(all_finite::<0>(&[]));
    }
}
