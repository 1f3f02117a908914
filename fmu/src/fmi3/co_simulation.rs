//! Co-Simulation: fmi3DoStep (never an event, never an early return) and the output
//! derivatives it does not provide.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use super::guard;
use crate::fmi::c_layer::null_arg;
use crate::fmi::func::Func;
use crate::fmi3::types::*;

// Co-Simulation

#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _nValues: usize,
) -> fmi3Status {
    let f = Func::GetOutputDerivatives;
    guard(c, f, |i| i.unsupported(f, "maxOutputDerivativeOrder=\"0\""))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    guard(c, Func::DoStep, |i| {
        let outs = [eventHandlingNeeded.is_null(), terminateSimulation.is_null(), earlyReturn.is_null()];
        let names = ["eventHandlingNeeded", "terminateSimulation", "earlyReturn"];
        if let Some(k) = outs.iter().position(|&null| null) {
            return null_arg(i, F, names[k]);
        }
        if lastSuccessfulTime.is_null() {
            return null_arg(i, F, "lastSuccessfulTime");
        }
        let s = i.do_step(currentCommunicationPoint, communicationStepSize);
        // never an event, never a request to stop, never an early return; after a refused
        // call, or a discarded step, the time is the last successful one
        *eventHandlingNeeded = false;
        *terminateSimulation = false;
        *earlyReturn = false;
        *lastSuccessfulTime = i.core.last_successful_time;
        s
    })
}
