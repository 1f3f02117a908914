//! Getting and setting values: Float64 and Int32 through the instance (arrays flattened by the
//! instance's FMI 3.0 table), every other type refused; clocks, intervals and per-element
//! dependencies refused too.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use super::{check_n_values, guard};
use crate::fmi::c_layer::{null_arg, slice, slice_mut};
use crate::fmi::func::Func;
use crate::fmi3::types::*;

// Getting and setting values: Float64 and Int32 through the instance, every other type refused.

/// A getter (`*mut`, [`slice_mut`]) or setter (`*const`, [`slice`]) of values through the
/// instance; `nValues` must count the elements the value references address.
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
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: $ptr,
            nValues: usize,
        ) -> fmi3Status {
            let f = stringify!($name);
            guard(c, $func, |inst| match (slice(vr, nvr), $values(values, nValues)) {
                (Some(v), Some(x)) => match check_n_values(inst, $func, v, nValues) {
                    Ok(()) => inst.$method(v, x),
                    Err(s) => s,
                },
                (None, _) => null_arg(inst, f, "valueReferences"),
                (_, None) => null_arg(inst, f, "values"),
            })
        }
    };
}

/// A getter or setter of a type the FMU has no variables of: every value reference is refused.
macro_rules! none_of_type {
    ($name:ident, $func:expr, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            $($arg: $ty),*
        ) -> fmi3Status {
            $(let _ = $arg;)*
            guard(c, $func, |inst| match slice(vr, nvr) {
                Some(v) => inst.no_variables_of_type($func, v),
                None => null_arg(inst, stringify!($name), "valueReferences"),
            })
        }
    };
}

value_fn!(get fmi3GetFloat64, fmi3Float64, Func::GetReal, get_real);
value_fn!(get fmi3GetInt32, fmi3Int32, Func::GetInteger, get_integer);
value_fn!(set fmi3SetFloat64, fmi3Float64, Func::SetReal, set_real);
value_fn!(set fmi3SetInt32, fmi3Int32, Func::SetInteger, set_integer);

none_of_type!(fmi3GetFloat32, Func::GetFloat32, values: *mut fmi3Float32, nValues: usize);
none_of_type!(fmi3GetInt8, Func::GetInt8, values: *mut fmi3Int8, nValues: usize);
none_of_type!(fmi3GetUInt8, Func::GetUInt8, values: *mut fmi3UInt8, nValues: usize);
none_of_type!(fmi3GetInt16, Func::GetInt16, values: *mut fmi3Int16, nValues: usize);
none_of_type!(fmi3GetUInt16, Func::GetUInt16, values: *mut fmi3UInt16, nValues: usize);
none_of_type!(fmi3GetUInt32, Func::GetUInt32, values: *mut fmi3UInt32, nValues: usize);
none_of_type!(fmi3GetInt64, Func::GetInt64, values: *mut fmi3Int64, nValues: usize);
none_of_type!(fmi3GetUInt64, Func::GetUInt64, values: *mut fmi3UInt64, nValues: usize);
none_of_type!(fmi3GetBoolean, Func::GetBoolean, values: *mut fmi3Boolean, nValues: usize);
none_of_type!(fmi3GetString, Func::GetString, values: *mut fmi3String, nValues: usize);
none_of_type!(fmi3GetBinary, Func::GetBinary, sizes: *mut usize, values: *mut fmi3Binary, nValues: usize);
none_of_type!(fmi3GetClock, Func::GetClock, values: *mut fmi3Clock);
none_of_type!(fmi3SetFloat32, Func::SetFloat32, values: *const fmi3Float32, nValues: usize);
none_of_type!(fmi3SetInt8, Func::SetInt8, values: *const fmi3Int8, nValues: usize);
none_of_type!(fmi3SetUInt8, Func::SetUInt8, values: *const fmi3UInt8, nValues: usize);
none_of_type!(fmi3SetInt16, Func::SetInt16, values: *const fmi3Int16, nValues: usize);
none_of_type!(fmi3SetUInt16, Func::SetUInt16, values: *const fmi3UInt16, nValues: usize);
none_of_type!(fmi3SetUInt32, Func::SetUInt32, values: *const fmi3UInt32, nValues: usize);
none_of_type!(fmi3SetInt64, Func::SetInt64, values: *const fmi3Int64, nValues: usize);
none_of_type!(fmi3SetUInt64, Func::SetUInt64, values: *const fmi3UInt64, nValues: usize);
none_of_type!(fmi3SetBoolean, Func::SetBoolean, values: *const fmi3Boolean, nValues: usize);
none_of_type!(fmi3SetString, Func::SetString, values: *const fmi3String, nValues: usize);
none_of_type!(fmi3SetBinary, Func::SetBinary, sizes: *const usize, values: *const fmi3Binary, nValues: usize);
none_of_type!(fmi3SetClock, Func::SetClock, values: *const fmi3Clock);

/// Clocks: the FMU has none.
macro_rules! no_clocks {
    ($name:ident, $func:expr, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            $(let _ = $arg;)*
            guard(c, $func, |i| i.unsupported($func, "the FMU has no clocks"))
        }
    };
}

type Vrs = *const fmi3ValueReference;
no_clocks!(fmi3GetIntervalDecimal, Func::GetIntervalDecimal, vr: Vrs, n: usize, i: *mut f64, q: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetIntervalFraction, Func::GetIntervalFraction, vr: Vrs, n: usize, c: *mut u64, r: *mut u64, q: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetShiftDecimal, Func::GetShiftDecimal, vr: Vrs, n: usize, s: *mut f64);
no_clocks!(fmi3GetShiftFraction, Func::GetShiftFraction, vr: Vrs, n: usize, c: *mut u64, r: *mut u64);
no_clocks!(fmi3SetIntervalDecimal, Func::SetIntervalDecimal, vr: Vrs, n: usize, i: *const f64);
no_clocks!(fmi3SetIntervalFraction, Func::SetIntervalFraction, vr: Vrs, n: usize, c: *const u64, r: *const u64);
no_clocks!(fmi3SetShiftDecimal, Func::SetShiftDecimal, vr: Vrs, n: usize, s: *const f64);
no_clocks!(fmi3SetShiftFraction, Func::SetShiftFraction, vr: Vrs, n: usize, c: *const u64, r: *const u64);
no_clocks!(fmi3ActivateModelPartition, Func::ActivateModelPartition, clock: fmi3ValueReference, t: f64);

const NO_PER_ELEMENT: &str = "providesPerElementDependencies=\"false\"; the dependencies of whole variables are in \
modelDescription.xml";

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut usize,
) -> fmi3Status {
    let f = Func::GetNumberOfVariableDependencies;
    guard(c, f, |i| i.unsupported(f, NO_PER_ELEMENT))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut usize,
    _dependencyKinds: *mut fmi3DependencyKind,
    _nDependencies: usize,
) -> fmi3Status {
    let f = Func::GetVariableDependencies;
    guard(c, f, |i| i.unsupported(f, NO_PER_ELEMENT))
}
