//! Getting and setting values: one macro for the eight getters and setters (after the
//! Reference-FMUs' `GET_VARIABLES`); Boolean and String have no variables.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::{guard, null_arg, slice, slice_mut};
use crate::fmi::func::{Func, Status};
use crate::fmi::instance::Instance;
use crate::fmi2::types::*;

/// A getter (`*mut`, [`slice_mut`]) or setter (`*const`, [`slice`]) of `nvr` values.
macro_rules! value_fn {
    (get $name:ident, $ty:ty, $func:expr, $method:ident) => {
        value_fn!(@fn $name, *mut $ty, slice_mut, $func, $method);
    };
    (set $name:ident, $ty:ty, $func:expr, $method:ident) => {
        value_fn!(@fn $name, *const $ty, slice, $func, $method);
    };
    (@fn $name:ident, $ptr:ty, $values:ident, $func:expr, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: $ptr,
        ) -> fmi2Status {
            let f = stringify!($name);
            guard(c, $func, |inst| match (slice(vr, nvr), $values(value, nvr)) {
                (Some(v), Some(x)) => $method(inst, $func, v, x),
                (None, _) => null_arg(inst, f, "vr"),
                (_, None) => null_arg(inst, f, "value"),
            })
        }
    };
}

fn get_real(i: &mut Instance, _: Func, v: &[u32], out: &mut [f64]) -> Status {
    i.get_real(v, out)
}
fn get_integer(i: &mut Instance, _: Func, v: &[u32], out: &mut [i32]) -> Status {
    i.get_integer(v, out)
}
fn set_real(i: &mut Instance, _: Func, v: &[u32], x: &[f64]) -> Status {
    i.set_real(v, x)
}
fn set_integer(i: &mut Instance, _: Func, v: &[u32], x: &[i32]) -> Status {
    i.set_integer(v, x)
}
/// Boolean and String: the FMU has no variables of these types.
fn none_of_type<T>(i: &mut Instance, func: Func, v: &[u32], _: T) -> Status {
    i.no_variables_of_type(func, v)
}

value_fn!(get fmi2GetReal, fmi2Real, Func::GetReal, get_real);
value_fn!(get fmi2GetInteger, fmi2Integer, Func::GetInteger, get_integer);
value_fn!(get fmi2GetBoolean, fmi2Boolean, Func::GetBoolean, none_of_type);
value_fn!(get fmi2GetString, fmi2String, Func::GetString, none_of_type);
value_fn!(set fmi2SetReal, fmi2Real, Func::SetReal, set_real);
value_fn!(set fmi2SetInteger, fmi2Integer, Func::SetInteger, set_integer);
value_fn!(set fmi2SetBoolean, fmi2Boolean, Func::SetBoolean, none_of_type);
value_fn!(set fmi2SetString, fmi2String, Func::SetString, none_of_type);
