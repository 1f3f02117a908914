//! Directional and adjoint derivatives, exact, from the generated Jacobians (nSeed and
//! nSensitivity count array elements).
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use super::guard;
use crate::fmi::c_layer::{null_arg, slice, slice_mut};
use crate::fmi::func::{Func, Status};
use crate::fmi::instance::Instance;
use crate::fmi3::types::*;

// Directional and adjoint derivatives (exact, from the generated Jacobians)

/// `nSeed` and `nSensitivity` must be the numbers of elements of the knowns and unknowns (for
/// the adjoint, the other way round).
fn check_derivative_counts(
    inst: &mut Instance,
    func: Func,
    (seed_vrs, n_seed): (&[u32], usize),
    (sens_vrs, n_sens): (&[u32], usize),
) -> Result<(), Status> {
    let (a, b) = (inst.rows(seed_vrs).count(), inst.rows(sens_vrs).count());
    if a == n_seed && b == n_sens {
        return Ok(());
    }
    let f = inst.name(func);
    Err(inst.error(format!(
        "{f}: nSeed = {n_seed} and nSensitivity = {n_sens}, but the value references address {a} and {b} values \
(an array counts its elements)"
    )))
}

/// The checked arguments: unknowns, knowns, seed, sensitivity.
type DerivativeArgs<'a> = (&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]);

/// The argument checks of fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative.
unsafe fn derivative_args<'a>(
    inst: &mut Instance,
    name: &str,
    unknowns: (*const fmi3ValueReference, usize),
    knowns: (*const fmi3ValueReference, usize),
    seed: (*const fmi3Float64, usize),
    sensitivity: (*mut fmi3Float64, usize),
) -> Result<DerivativeArgs<'a>, Status> {
    let Some(u) = slice(unknowns.0, unknowns.1) else { return Err(null_arg(inst, name, "unknowns")) };
    let Some(k) = slice(knowns.0, knowns.1) else { return Err(null_arg(inst, name, "knowns")) };
    let Some(s) = slice(seed.0, seed.1) else { return Err(null_arg(inst, name, "seed")) };
    let Some(out) = slice_mut(sensitivity.0, sensitivity.1) else { return Err(null_arg(inst, name, "sensitivity")) };
    Ok((u, k, s, out))
}

/// The two derivative functions: the same arguments, the seed over the knowns (directional) or
/// over the unknowns (adjoint).
macro_rules! derivative_fn {
    ($name:ident, $func:expr, $method:ident, seed_over_knowns = $knowns_seeded:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            unknowns: *const fmi3ValueReference,
            nUnknowns: usize,
            knowns: *const fmi3ValueReference,
            nKnowns: usize,
            seed: *const fmi3Float64,
            nSeed: usize,
            sensitivity: *mut fmi3Float64,
            nSensitivity: usize,
        ) -> fmi3Status {
            guard(c, $func, |i| {
                let args = ((unknowns, nUnknowns), (knowns, nKnowns), (seed, nSeed), (sensitivity, nSensitivity));
                match derivative_args(i, stringify!($name), args.0, args.1, args.2, args.3) {
                    Ok((u, k, s, out)) => {
                        let (seeded, sensed) = if $knowns_seeded { (k, u) } else { (u, k) };
                        match check_derivative_counts(i, $func, (seeded, nSeed), (sensed, nSensitivity)) {
                            Ok(()) => i.$method(u, k, s, out),
                            Err(st) => st,
                        }
                    }
                    Err(st) => st,
                }
            })
        }
    };
}

derivative_fn!(
    fmi3GetDirectionalDerivative,
    Func::GetDirectionalDerivative,
    get_directional_derivative,
    seed_over_knowns = true
);
derivative_fn!(fmi3GetAdjointDerivative, Func::GetAdjointDerivative, get_adjoint_derivative, seed_over_knowns = false);
