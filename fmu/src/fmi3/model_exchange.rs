//! Event mode (Model Exchange only: in Co-Simulation hasEventMode="false") and the Model
//! Exchange functions.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use super::guard;
use crate::fmi::c_layer::{null_arg, slice, slice_mut};
use crate::fmi::func::{Func, Interface, Status};
use crate::fmi::instance::Instance;
use crate::fmi3::types::*;

// Event mode: Model Exchange only (in Co-Simulation hasEventMode="false")

const CS_NO_EVENTS: &str = "hasEventMode=\"false\": in Co-Simulation the FMU has no Event Mode and is in Step Mode \
from fmi3ExitInitializationMode on";

/// `f` for a Model Exchange instance; a Co-Simulation one is told why there is no event mode.
fn event_mode_call(c: fmi3Instance, func: Func, f: impl FnOnce(&mut Instance) -> Status) -> fmi3Status {
    guard(c, func, |i| match i.interface {
        Interface::CoSimulation => i.unsupported(func, CS_NO_EVENTS),
        Interface::ModelExchange => f(i),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
    event_mode_call(c, Func::EnterEventMode, |i| i.enter_event_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::EnterStepMode, |i| i.unsupported(Func::EnterStepMode, CS_NO_EVENTS))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
    // no discrete states: nothing to evaluate
    event_mode_call(c, Func::EvaluateDiscreteStates, |i| match i.require(Func::EvaluateDiscreteStates) {
        Ok(()) => Status::Ok,
        Err(s) => s,
    })
}

/// Writes `v` through `p` unless it is NULL (the importer may not want that flag).
unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() {
        *p = v;
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    event_mode_call(c, Func::NewDiscreteStates, |i| match i.new_discrete_states() {
        Ok(e) => {
            put(discreteStatesNeedUpdate, e.new_discrete_states_needed);
            put(terminateSimulation, e.terminate_simulation);
            put(nominalsOfContinuousStatesChanged, e.nominals_changed);
            put(valuesOfContinuousStatesChanged, e.values_changed);
            put(nextEventTimeDefined, e.next_event_time_defined);
            put(nextEventTime, 0.0);
            Status::Ok
        }
        Err(s) => s,
    })
}

// Model Exchange

instance_fns! {
    guard, fmi3Instance, fmi3Status;
    fmi3EnterContinuousTimeMode => EnterContinuousTimeMode, enter_continuous_time_mode;
}

completed_integrator_step_fn!(guard, fmi3Instance, fmi3Status, fmi3Boolean, fmi3CompletedIntegratorStep, |b: bool| b);

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    guard(c, Func::SetTime, |i| i.set_time(time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(c: fmi3Instance, x: *const fmi3Float64, nx: usize) -> fmi3Status {
    guard(c, Func::SetContinuousStates, |i| match slice(x, nx) {
        Some(x) => i.set_continuous_states(x),
        None => null_arg(i, "fmi3SetContinuousStates", "continuousStates"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    guard(c, Func::GetDerivatives, |i| match slice_mut(derivatives, nx) {
        Some(d) => i.get_derivatives(d),
        None => null_arg(i, "fmi3GetContinuousStateDerivatives", "derivatives"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    c: fmi3Instance,
    _eventIndicators: *mut fmi3Float64,
    ni: usize,
) -> fmi3Status {
    guard(c, Func::GetEventIndicators, |i| i.get_event_indicators(ni))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(c: fmi3Instance, x: *mut fmi3Float64, nx: usize) -> fmi3Status {
    guard(c, Func::GetContinuousStates, |i| match slice_mut(x, nx) {
        Some(x) => i.get_continuous_states(x),
        None => null_arg(i, "fmi3GetContinuousStates", "continuousStates"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    guard(c, Func::GetNominalsOfContinuousStates, |i| match slice_mut(nominals, nx) {
        Some(x) => i.get_nominals_of_continuous_states(x),
        None => null_arg(i, "fmi3GetNominalsOfContinuousStates", "nominals"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    guard(c, Func::GetNumberOfEventIndicators, |i| match i.require(Func::GetNumberOfEventIndicators) {
        Ok(()) if n.is_null() => null_arg(i, "fmi3GetNumberOfEventIndicators", "nEventIndicators"),
        Ok(()) => {
            *n = 0;
            Status::Ok
        }
        Err(s) => s,
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    guard(c, Func::GetNumberOfContinuousStates, |i| match i.require(Func::GetNumberOfContinuousStates) {
        Ok(()) if n.is_null() => null_arg(i, "fmi3GetNumberOfContinuousStates", "nContinuousStates"),
        Ok(()) => {
            *n = crate::model::NS;
            Status::Ok
        }
        Err(s) => s,
    })
}
