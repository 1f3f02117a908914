//! FMU state: the functions of `c_layer`, shared with FMI 3.0, on FMI 2.0 pointer types.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::guard;
use crate::fmi2::types::*;

fmu_state_fns! {
    guard, fmi2Component, fmi2Status, fmi2FMUstate, fmi2Byte;
    fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate, fmi2SerializedFMUstateSize, fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate
}
