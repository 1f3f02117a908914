//! FMU state: the functions of `c_layer`, shared with FMI 2.0, on FMI 3.0 pointer types.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use super::guard;
use crate::c_layer::{self, null_arg, slice};
use crate::fmi3_types::*;
use crate::func::Func;

// FMU state (the functions of `c_layer`, shared with FMI 2.0)

/// The handle behind an `fmi3FMUState*`, as a number (0: NULL).
unsafe fn state_slot<'a>(p: *mut fmi3FMUState) -> &'a mut usize {
    // SAFETY: fmi3FMUState is a pointer, which has the size and alignment of usize.
    &mut *(p as *mut usize)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    guard(c, Func::GetFMUState, |inst| {
        if FMUState.is_null() {
            return null_arg(inst, "fmi3GetFMUState", "FMUState");
        }
        c_layer::get_state(inst, state_slot(FMUState))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    guard(c, Func::SetFMUState, |inst| c_layer::set_state(inst, FMUState as usize))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    guard(c, Func::FreeFMUState, |inst| {
        if FMUState.is_null() {
            return null_arg(inst, "fmi3FreeFMUState", "FMUState");
        }
        c_layer::free_state(inst, state_slot(FMUState))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    guard(c, Func::SerializedFMUStateSize, |inst| {
        if size.is_null() {
            return null_arg(inst, "fmi3SerializedFMUStateSize", "size");
        }
        c_layer::serialized_size(inst, FMUState as usize, &mut *size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    guard(c, Func::SerializeFMUState, |inst| c_layer::serialize(inst, FMUState as usize, serializedState, size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3DeserializeFMUState";
    guard(c, Func::DeserializeFMUState, |inst| {
        if FMUState.is_null() {
            return null_arg(inst, F, "FMUState");
        }
        let Some(bytes) = slice(serializedState, size) else {
            return null_arg(inst, F, "serializedState");
        };
        c_layer::deserialize(inst, bytes, state_slot(FMUState))
    })
}
