//! Co-Simulation: stepping, the status functions, and the capabilities that are off.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::{guard, null_arg};
use crate::fmi::func::{Func, Status};
use crate::fmi::instance::StatusKind;
use crate::fmi2::types::*;

fn status_kind(k: fmi2StatusKind) -> StatusKind {
    match k {
        FMI2_DO_STEP_STATUS => StatusKind::DoStepStatus,
        FMI2_PENDING_STATUS => StatusKind::PendingStatus,
        FMI2_LAST_SUCCESSFUL_TIME => StatusKind::LastSuccessfulTime,
        FMI2_TERMINATED => StatusKind::Terminated,
        other => StatusKind::Unknown(other),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    guard(c, Func::SetRealInputDerivatives, |i| {
        i.unsupported(Func::SetRealInputDerivatives, "canInterpolateInputs=\"false\"; in mode 1 set a_ref instead")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    guard(c, Func::GetOutputDerivatives, |i| {
        i.unsupported(Func::GetOutputDerivatives, "maxOutputDerivativeOrder=\"0\"")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    guard(c, Func::CancelStep, |i| {
        i.unsupported(Func::CancelStep, "canRunAsynchronuously=\"false\": fmi2DoStep never returns fmi2Pending")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    guard(c, Func::DoStep, |i| i.do_step(currentCommunicationPoint, communicationStepSize))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    guard(c, Func::GetStatus, |i| {
        if value.is_null() {
            return null_arg(i, F, "value");
        }
        i.no_status(Func::GetStatus, status_kind(s))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    guard(c, Func::GetRealStatus, |i| {
        if value.is_null() {
            return null_arg(i, F, "value");
        }
        match i.get_real_status(status_kind(s)) {
            Ok(v) => {
                *value = v;
                Status::Ok
            }
            Err(st) => st,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    guard(c, Func::GetIntegerStatus, |i| {
        if value.is_null() {
            return null_arg(i, F, "value");
        }
        i.no_status(Func::GetIntegerStatus, status_kind(s))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    guard(c, Func::GetBooleanStatus, |i| {
        if value.is_null() {
            return null_arg(i, F, "value");
        }
        match i.get_boolean_status(status_kind(s)) {
            Ok(b) => {
                *value = if b { FMI2_TRUE } else { FMI2_FALSE };
                Status::Ok
            }
            Err(st) => st,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    guard(c, Func::GetStringStatus, |i| {
        if value.is_null() {
            return null_arg(i, F, "value");
        }
        i.no_status(Func::GetStringStatus, status_kind(s))
    })
}
