//! FMI 2.0: the function prototypes of `fmi2FunctionTypes.h` and [`Api`], the 34 Co-Simulation
//! functions as a table of C function pointers, taken either from the linked `c3p_fmu` rlib
//! ([`Api::linked`]) or from a built shared library ([`Api::load`], e.g.
//! `target/release/libc3p_fmu.so` or the `binaries/linux64/C3P.so` of an unpacked `C3P.fmu`).
//! Callers go through this table, so the same code exercises the Rust functions and the real
//! exported symbols.
#![allow(non_camel_case_types)]

use c3p_fmu::fmi2::types::*;
use std::os::raw::c_char;

pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(fmi2Component);
pub type fmi2SetupExperimentTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
pub type fmi2ComponentFnTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type fmi2GetRealTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
pub type fmi2GetIntegerTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
pub type fmi2GetBooleanTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
pub type fmi2GetStringTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
pub type fmi2SetRealTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
pub type fmi2SetIntegerTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
pub type fmi2SetBooleanTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
pub type fmi2SetStringTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
pub type fmi2GetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
pub type fmi2FreeFMUstateTYPE = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SerializedFMUstateSizeTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;
pub type fmi2SetRealInputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
pub type fmi2GetRealOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
pub type fmi2DoStepTYPE = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
pub type fmi2GetStatusTYPE = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
pub type fmi2GetRealStatusTYPE = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
pub type fmi2GetIntegerStatusTYPE = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
pub type fmi2GetBooleanStatusTYPE = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
pub type fmi2GetStringStatusTYPE = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;

crate::api_table! {
    /// The 34 functions. `Copy`: a table of plain function pointers.
    Api from c3p_fmu::fmi2;
    get_types_platform: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform,
    get_version: fmi2GetVersionTYPE = fmi2GetVersion,
    set_debug_logging: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging,
    instantiate: fmi2InstantiateTYPE = fmi2Instantiate,
    free_instance: fmi2FreeInstanceTYPE = fmi2FreeInstance,
    setup_experiment: fmi2SetupExperimentTYPE = fmi2SetupExperiment,
    enter_initialization_mode: fmi2ComponentFnTYPE = fmi2EnterInitializationMode,
    exit_initialization_mode: fmi2ComponentFnTYPE = fmi2ExitInitializationMode,
    terminate: fmi2ComponentFnTYPE = fmi2Terminate,
    reset: fmi2ComponentFnTYPE = fmi2Reset,
    get_real: fmi2GetRealTYPE = fmi2GetReal,
    get_integer: fmi2GetIntegerTYPE = fmi2GetInteger,
    get_boolean: fmi2GetBooleanTYPE = fmi2GetBoolean,
    get_string: fmi2GetStringTYPE = fmi2GetString,
    set_real: fmi2SetRealTYPE = fmi2SetReal,
    set_integer: fmi2SetIntegerTYPE = fmi2SetInteger,
    set_boolean: fmi2SetBooleanTYPE = fmi2SetBoolean,
    set_string: fmi2SetStringTYPE = fmi2SetString,
    get_fmu_state: fmi2GetFMUstateTYPE = fmi2GetFMUstate,
    set_fmu_state: fmi2SetFMUstateTYPE = fmi2SetFMUstate,
    free_fmu_state: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate,
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize,
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate,
    de_serialize_fmu_state: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate,
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative,
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives,
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives,
    do_step: fmi2DoStepTYPE = fmi2DoStep,
    cancel_step: fmi2ComponentFnTYPE = fmi2CancelStep,
    get_status: fmi2GetStatusTYPE = fmi2GetStatus,
    get_real_status: fmi2GetRealStatusTYPE = fmi2GetRealStatus,
    get_integer_status: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus,
    get_boolean_status: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus,
    get_string_status: fmi2GetStringStatusTYPE = fmi2GetStringStatus,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_co_simulation_part_of_the_fmus_function_table() {
        use c3p_fmu::fmi::func::{Func, Version};
        let fmu: Vec<&str> = Func::exported(Version::Fmi2).collect();
        assert!(FUNCTION_NAMES.iter().all(|n| fmu.contains(n)), "a name the FMU's table does not have");
        let model_exchange: Vec<&str> = Func::ALL
            .iter()
            .filter(|f| f.interface() == Some(c3p_fmu::fmi::func::Interface::ModelExchange))
            .map(|f| f.c_names().0)
            .filter(|n| !n.is_empty())
            .collect();
        assert_eq!(FUNCTION_NAMES.len() + model_exchange.len(), fmu.len(), "the rest are Model Exchange's");
    }

    #[test]
    fn all_34_functions() {
        assert_eq!(FUNCTION_NAMES.len(), 34);
        let mut n = FUNCTION_NAMES.to_vec();
        n.sort();
        n.dedup();
        assert_eq!(n.len(), 34);
    }
}
