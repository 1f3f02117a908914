//! FMU state: the functions of `c_layer`, shared with FMI 3.0, on FMI 2.0 pointer types.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::{guard, null_arg, slice};
use crate::c_layer;
use crate::fmi2_types::*;
use crate::func::Func;

/// The handle behind an `fmi2FMUstate*`, as a number (0: NULL).
unsafe fn state_slot<'a>(p: *mut fmi2FMUstate) -> &'a mut usize {
    // SAFETY: fmi2FMUstate is a pointer, which has the size and alignment of usize.
    &mut *(p as *mut usize)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guard(c, Func::GetFMUState, |inst| {
        if FMUstate.is_null() {
            return null_arg(inst, "fmi2GetFMUstate", "FMUstate");
        }
        c_layer::get_state(inst, state_slot(FMUstate))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guard(c, Func::SetFMUState, |inst| c_layer::set_state(inst, FMUstate as usize))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guard(c, Func::FreeFMUState, |inst| {
        if FMUstate.is_null() {
            return null_arg(inst, "fmi2FreeFMUstate", "FMUstate");
        }
        c_layer::free_state(inst, state_slot(FMUstate))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guard(c, Func::SerializedFMUStateSize, |inst| {
        if size.is_null() {
            return null_arg(inst, "fmi2SerializedFMUstateSize", "size");
        }
        c_layer::serialized_size(inst, FMUstate as usize, &mut *size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guard(c, Func::SerializeFMUState, |inst| {
        c_layer::serialize(inst, FMUstate as usize, serializedState as *mut u8, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    guard(c, Func::DeserializeFMUState, |inst| {
        if FMUstate.is_null() {
            return null_arg(inst, F, "FMUstate");
        }
        let Some(bytes) = slice(serializedState as *const u8, size) else {
            return null_arg(inst, F, "serializedState");
        };
        c_layer::deserialize(inst, bytes, state_slot(FMUstate))
    })
}
