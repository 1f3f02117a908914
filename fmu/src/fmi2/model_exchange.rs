//! The C layer of FMI 2.0 Model Exchange (the ten ME functions) and of
//! `fmi2GetDirectionalDerivative`: pointers checked and turned into slices, then the safe
//! [`Instance`](crate::fmi::instance::Instance) methods of `model_exchange.rs`, under the same
//! [`guard`] as the Co-Simulation layer.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi::func::{Func, Status};
use crate::fmi2::types::*;
use crate::fmi2::{guard, null_arg, slice, slice_mut};

/// fmi2EventInfo (FMI 2.0 §3.2.2).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

fn boolean(b: bool) -> fmi2Boolean {
    if b {
        FMI2_TRUE
    } else {
        FMI2_FALSE
    }
}

instance_fns! {
    guard, fmi2Component, fmi2Status;
    fmi2EnterEventMode => EnterEventMode, enter_event_mode;
    fmi2EnterContinuousTimeMode => EnterContinuousTimeMode, enter_continuous_time_mode;
}

completed_integrator_step_fn!(guard, fmi2Component, fmi2Status, fmi2Boolean, fmi2CompletedIntegratorStep, boolean);

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, eventInfo: *mut fmi2EventInfo) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    guard(c, Func::NewDiscreteStates, |i| {
        if eventInfo.is_null() {
            return null_arg(i, F, "fmi2EventInfo");
        }
        match i.new_discrete_states() {
            Ok(e) => {
                *eventInfo = fmi2EventInfo {
                    newDiscreteStatesNeeded: boolean(e.new_discrete_states_needed),
                    terminateSimulation: boolean(e.terminate_simulation),
                    nominalsOfContinuousStatesChanged: boolean(e.nominals_changed),
                    valuesOfContinuousStatesChanged: boolean(e.values_changed),
                    nextEventTimeDefined: boolean(e.next_event_time_defined),
                    nextEventTime: 0.0,
                };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    guard(c, Func::SetTime, |i| i.set_time(time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    guard(c, Func::SetContinuousStates, |i| match slice(x, nx) {
        Some(x) => i.set_continuous_states(x),
        None => null_arg(i, F, "x"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    const F: &str = "fmi2GetDerivatives";
    guard(c, Func::GetDerivatives, |i| match slice_mut(derivatives, nx) {
        Some(d) => i.get_derivatives(d),
        None => null_arg(i, F, "derivatives"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    _eventIndicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    guard(c, Func::GetEventIndicators, |i| i.get_event_indicators(ni))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    const F: &str = "fmi2GetContinuousStates";
    guard(c, Func::GetContinuousStates, |i| match slice_mut(x, nx) {
        Some(x) => i.get_continuous_states(x),
        None => null_arg(i, F, "x"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    const F: &str = "fmi2GetNominalsOfContinuousStates";
    guard(c, Func::GetNominalsOfContinuousStates, |i| match slice_mut(x_nominal, nx) {
        Some(x) => i.get_nominals_of_continuous_states(x),
        None => null_arg(i, F, "x_nominal"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    guard(c, Func::GetDirectionalDerivative, |i| {
        let Some(unknowns) = slice(vUnknown_ref, nUnknown) else { return null_arg(i, F, "vUnknown_ref") };
        let Some(knowns) = slice(vKnown_ref, nKnown) else { return null_arg(i, F, "vKnown_ref") };
        let Some(dv_known) = slice(dvKnown, nKnown) else { return null_arg(i, F, "dvKnown") };
        let Some(dv_unknown) = slice_mut(dvUnknown, nUnknown) else { return null_arg(i, F, "dvUnknown") };
        i.get_directional_derivative(unknowns, knowns, dv_known, dv_unknown)
    })
}
