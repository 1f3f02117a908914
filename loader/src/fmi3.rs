//! FMI 3.0: the function prototypes of `fmi3FunctionTypes.h` and [`Api3`], the 75 functions
//! as a table of C function pointers (linked rlib or shared library, as [`crate::fmi2::Api`]).
//! The names are checked against the FMU's function table (`c3p_fmu::fmi::func`) in a test.
#![allow(non_camel_case_types)]

use c3p_fmu::fmi3::types::*;
use std::os::raw::c_char;

type Inst = fmi3Instance;
type Vr = *const fmi3ValueReference;
type St = fmi3Status;

pub type fmi3GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi3SetDebugLoggingTYPE = unsafe extern "C" fn(Inst, fmi3Boolean, usize, *const fmi3String) -> St;
pub type fmi3InstantiateModelExchangeTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> Inst;
pub type fmi3InstantiateCoSimulationTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    Vr,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> Inst;
pub type fmi3InstantiateScheduledExecutionTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3ClockUpdateCallback,
    fmi3LockPreemptionCallback,
    fmi3UnlockPreemptionCallback,
) -> Inst;
pub type fmi3FreeInstanceTYPE = unsafe extern "C" fn(Inst);
pub type fmi3EnterInitializationModeTYPE =
    unsafe extern "C" fn(Inst, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> St;
/// The functions that take the instance only (fmi3ExitInitializationMode, fmi3Terminate, …).
pub type fmi3InstanceFnTYPE = unsafe extern "C" fn(Inst) -> St;
pub type fmi3GetTYPE<T> = unsafe extern "C" fn(Inst, Vr, usize, *mut T, usize) -> St;
pub type fmi3SetTYPE<T> = unsafe extern "C" fn(Inst, Vr, usize, *const T, usize) -> St;
pub type fmi3GetBinaryTYPE = unsafe extern "C" fn(Inst, Vr, usize, *mut usize, *mut fmi3Binary, usize) -> St;
pub type fmi3SetBinaryTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const usize, *const fmi3Binary, usize) -> St;
pub type fmi3GetClockTYPE = unsafe extern "C" fn(Inst, Vr, usize, *mut fmi3Clock) -> St;
pub type fmi3SetClockTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const fmi3Clock) -> St;
pub type fmi3GetNumberOfVariableDependenciesTYPE = unsafe extern "C" fn(Inst, fmi3ValueReference, *mut usize) -> St;
pub type fmi3GetVariableDependenciesTYPE = unsafe extern "C" fn(
    Inst,
    fmi3ValueReference,
    *mut usize,
    *mut fmi3ValueReference,
    *mut usize,
    *mut fmi3DependencyKind,
    usize,
) -> St;
pub type fmi3GetFMUStateTYPE = unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> St;
pub type fmi3SetFMUStateTYPE = unsafe extern "C" fn(Inst, fmi3FMUState) -> St;
pub type fmi3FreeFMUStateTYPE = unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> St;
pub type fmi3SerializedFMUStateSizeTYPE = unsafe extern "C" fn(Inst, fmi3FMUState, *mut usize) -> St;
pub type fmi3SerializeFMUStateTYPE = unsafe extern "C" fn(Inst, fmi3FMUState, *mut fmi3Byte, usize) -> St;
pub type fmi3DeserializeFMUStateTYPE = unsafe extern "C" fn(Inst, *const fmi3Byte, usize, *mut fmi3FMUState) -> St;
/// fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative.
pub type fmi3GetDerivativeTYPE =
    unsafe extern "C" fn(Inst, Vr, usize, Vr, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize) -> St;
pub type fmi3GetIntervalDecimalTYPE = unsafe extern "C" fn(Inst, Vr, usize, *mut f64, *mut fmi3IntervalQualifier) -> St;
pub type fmi3GetIntervalFractionTYPE =
    unsafe extern "C" fn(Inst, Vr, usize, *mut u64, *mut u64, *mut fmi3IntervalQualifier) -> St;
pub type fmi3GetShiftDecimalTYPE = unsafe extern "C" fn(Inst, Vr, usize, *mut f64) -> St;
pub type fmi3GetShiftFractionTYPE = unsafe extern "C" fn(Inst, Vr, usize, *mut u64, *mut u64) -> St;
pub type fmi3SetIntervalDecimalTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const f64) -> St;
pub type fmi3SetIntervalFractionTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const u64, *const u64) -> St;
pub type fmi3SetShiftDecimalTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const f64) -> St;
pub type fmi3SetShiftFractionTYPE = unsafe extern "C" fn(Inst, Vr, usize, *const u64, *const u64) -> St;
pub type fmi3UpdateDiscreteStatesTYPE = unsafe extern "C" fn(
    Inst,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> St;
pub type fmi3CompletedIntegratorStepTYPE =
    unsafe extern "C" fn(Inst, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> St;
pub type fmi3SetTimeTYPE = unsafe extern "C" fn(Inst, fmi3Float64) -> St;
/// fmi3SetContinuousStates.
pub type fmi3SetStatesTYPE = unsafe extern "C" fn(Inst, *const fmi3Float64, usize) -> St;
/// fmi3GetContinuousStates, …Derivatives, …Nominals, fmi3GetEventIndicators.
pub type fmi3GetStatesTYPE = unsafe extern "C" fn(Inst, *mut fmi3Float64, usize) -> St;
pub type fmi3GetNumberTYPE = unsafe extern "C" fn(Inst, *mut usize) -> St;
pub type fmi3GetOutputDerivativesTYPE =
    unsafe extern "C" fn(Inst, Vr, usize, *const fmi3Int32, *mut fmi3Float64, usize) -> St;
pub type fmi3DoStepTYPE = unsafe extern "C" fn(
    Inst,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> St;
pub type fmi3ActivateModelPartitionTYPE = unsafe extern "C" fn(Inst, fmi3ValueReference, fmi3Float64) -> St;

crate::api_table! {
    /// The 75 functions of FMI 3.0. `Copy`: a table of plain function pointers.
    Api3 from c3p_fmu::fmi3;
    get_version: fmi3GetVersionTYPE = fmi3GetVersion,
    set_debug_logging: fmi3SetDebugLoggingTYPE = fmi3SetDebugLogging,
    instantiate_model_exchange: fmi3InstantiateModelExchangeTYPE = fmi3InstantiateModelExchange,
    instantiate_co_simulation: fmi3InstantiateCoSimulationTYPE = fmi3InstantiateCoSimulation,
    instantiate_scheduled_execution: fmi3InstantiateScheduledExecutionTYPE = fmi3InstantiateScheduledExecution,
    free_instance: fmi3FreeInstanceTYPE = fmi3FreeInstance,
    enter_initialization_mode: fmi3EnterInitializationModeTYPE = fmi3EnterInitializationMode,
    exit_initialization_mode: fmi3InstanceFnTYPE = fmi3ExitInitializationMode,
    enter_event_mode: fmi3InstanceFnTYPE = fmi3EnterEventMode,
    terminate: fmi3InstanceFnTYPE = fmi3Terminate,
    reset: fmi3InstanceFnTYPE = fmi3Reset,
    get_float32: fmi3GetTYPE<fmi3Float32> = fmi3GetFloat32,
    get_float64: fmi3GetTYPE<fmi3Float64> = fmi3GetFloat64,
    get_int8: fmi3GetTYPE<fmi3Int8> = fmi3GetInt8,
    get_uint8: fmi3GetTYPE<fmi3UInt8> = fmi3GetUInt8,
    get_int16: fmi3GetTYPE<fmi3Int16> = fmi3GetInt16,
    get_uint16: fmi3GetTYPE<fmi3UInt16> = fmi3GetUInt16,
    get_int32: fmi3GetTYPE<fmi3Int32> = fmi3GetInt32,
    get_uint32: fmi3GetTYPE<fmi3UInt32> = fmi3GetUInt32,
    get_int64: fmi3GetTYPE<fmi3Int64> = fmi3GetInt64,
    get_uint64: fmi3GetTYPE<fmi3UInt64> = fmi3GetUInt64,
    get_boolean: fmi3GetTYPE<fmi3Boolean> = fmi3GetBoolean,
    get_string: fmi3GetTYPE<fmi3String> = fmi3GetString,
    get_binary: fmi3GetBinaryTYPE = fmi3GetBinary,
    get_clock: fmi3GetClockTYPE = fmi3GetClock,
    set_float32: fmi3SetTYPE<fmi3Float32> = fmi3SetFloat32,
    set_float64: fmi3SetTYPE<fmi3Float64> = fmi3SetFloat64,
    set_int8: fmi3SetTYPE<fmi3Int8> = fmi3SetInt8,
    set_uint8: fmi3SetTYPE<fmi3UInt8> = fmi3SetUInt8,
    set_int16: fmi3SetTYPE<fmi3Int16> = fmi3SetInt16,
    set_uint16: fmi3SetTYPE<fmi3UInt16> = fmi3SetUInt16,
    set_int32: fmi3SetTYPE<fmi3Int32> = fmi3SetInt32,
    set_uint32: fmi3SetTYPE<fmi3UInt32> = fmi3SetUInt32,
    set_int64: fmi3SetTYPE<fmi3Int64> = fmi3SetInt64,
    set_uint64: fmi3SetTYPE<fmi3UInt64> = fmi3SetUInt64,
    set_boolean: fmi3SetTYPE<fmi3Boolean> = fmi3SetBoolean,
    set_string: fmi3SetTYPE<fmi3String> = fmi3SetString,
    set_binary: fmi3SetBinaryTYPE = fmi3SetBinary,
    set_clock: fmi3SetClockTYPE = fmi3SetClock,
    get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependenciesTYPE = fmi3GetNumberOfVariableDependencies,
    get_variable_dependencies: fmi3GetVariableDependenciesTYPE = fmi3GetVariableDependencies,
    get_fmu_state: fmi3GetFMUStateTYPE = fmi3GetFMUState,
    set_fmu_state: fmi3SetFMUStateTYPE = fmi3SetFMUState,
    free_fmu_state: fmi3FreeFMUStateTYPE = fmi3FreeFMUState,
    serialized_fmu_state_size: fmi3SerializedFMUStateSizeTYPE = fmi3SerializedFMUStateSize,
    serialize_fmu_state: fmi3SerializeFMUStateTYPE = fmi3SerializeFMUState,
    deserialize_fmu_state: fmi3DeserializeFMUStateTYPE = fmi3DeserializeFMUState,
    get_directional_derivative: fmi3GetDerivativeTYPE = fmi3GetDirectionalDerivative,
    get_adjoint_derivative: fmi3GetDerivativeTYPE = fmi3GetAdjointDerivative,
    enter_configuration_mode: fmi3InstanceFnTYPE = fmi3EnterConfigurationMode,
    exit_configuration_mode: fmi3InstanceFnTYPE = fmi3ExitConfigurationMode,
    get_interval_decimal: fmi3GetIntervalDecimalTYPE = fmi3GetIntervalDecimal,
    get_interval_fraction: fmi3GetIntervalFractionTYPE = fmi3GetIntervalFraction,
    get_shift_decimal: fmi3GetShiftDecimalTYPE = fmi3GetShiftDecimal,
    get_shift_fraction: fmi3GetShiftFractionTYPE = fmi3GetShiftFraction,
    set_interval_decimal: fmi3SetIntervalDecimalTYPE = fmi3SetIntervalDecimal,
    set_interval_fraction: fmi3SetIntervalFractionTYPE = fmi3SetIntervalFraction,
    set_shift_decimal: fmi3SetShiftDecimalTYPE = fmi3SetShiftDecimal,
    set_shift_fraction: fmi3SetShiftFractionTYPE = fmi3SetShiftFraction,
    evaluate_discrete_states: fmi3InstanceFnTYPE = fmi3EvaluateDiscreteStates,
    update_discrete_states: fmi3UpdateDiscreteStatesTYPE = fmi3UpdateDiscreteStates,
    enter_continuous_time_mode: fmi3InstanceFnTYPE = fmi3EnterContinuousTimeMode,
    completed_integrator_step: fmi3CompletedIntegratorStepTYPE = fmi3CompletedIntegratorStep,
    set_time: fmi3SetTimeTYPE = fmi3SetTime,
    set_continuous_states: fmi3SetStatesTYPE = fmi3SetContinuousStates,
    get_continuous_state_derivatives: fmi3GetStatesTYPE = fmi3GetContinuousStateDerivatives,
    get_event_indicators: fmi3GetStatesTYPE = fmi3GetEventIndicators,
    get_continuous_states: fmi3GetStatesTYPE = fmi3GetContinuousStates,
    get_nominals_of_continuous_states: fmi3GetStatesTYPE = fmi3GetNominalsOfContinuousStates,
    get_number_of_event_indicators: fmi3GetNumberTYPE = fmi3GetNumberOfEventIndicators,
    get_number_of_continuous_states: fmi3GetNumberTYPE = fmi3GetNumberOfContinuousStates,
    enter_step_mode: fmi3InstanceFnTYPE = fmi3EnterStepMode,
    get_output_derivatives: fmi3GetOutputDerivativesTYPE = fmi3GetOutputDerivatives,
    do_step: fmi3DoStepTYPE = fmi3DoStep,
    activate_model_partition: fmi3ActivateModelPartitionTYPE = fmi3ActivateModelPartition,
}

#[cfg(test)]
mod tests {
    use super::*;
    use c3p_fmu::fmi::func::{Func, Version};

    #[test]
    fn the_table_is_the_fmus_function_table() {
        let mut mine = FUNCTION_NAMES.to_vec();
        let mut fmu: Vec<&str> = Func::exported(Version::Fmi3).collect();
        mine.sort();
        fmu.sort();
        fmu.dedup();
        assert_eq!(mine, fmu);
    }
}
