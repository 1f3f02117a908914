//! FMU state: the functions of `c_layer`, shared with FMI 2.0, on FMI 3.0 pointer types.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::guard;
use crate::fmi3::types::*;

fmu_state_fns! {
    guard, fmi3Instance, fmi3Status, fmi3FMUState, fmi3Byte;
    fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState, fmi3SerializedFMUStateSize, fmi3SerializeFMUState,
    fmi3DeserializeFMUState
}
