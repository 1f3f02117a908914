//! The thin C layer of FMI 3.0 (`C3P3.fmu`): the 75 `fmi3*` functions of Co-Simulation, Model
//! Exchange and Scheduled Execution, on the same [`Instance`] and runtime as FMI 2.0. Each
//! translates names, types and status codes and calls the safe method under
//! [`crate::c_layer::guard_in`]; arrays are flattened by the instance's FMI 3.0 table
//! ([`crate::variables3`]), so `nValues` must be the number of elements the value references
//! address. Types the FMU has no variables of, clocks, intervals, configuration mode and
//! Scheduled Execution answer `fmi3Error` with a log line naming the function.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref, clippy::too_many_arguments)]

use crate::c_layer::{self, c_str, catch_quietly, guard_in, null_arg, slice, slice_mut};
use crate::description3::instantiation_token;
use crate::fmi2_types::Status;
use crate::fmi3_types::*;
use crate::func::{Func, Version};
use crate::instance::{Instance, Interface};
use crate::logger::{Logger, Sink};
use crate::registry;
use std::os::raw::c_char;

fn guard(c: fmi3Instance, func: Func, f: impl FnOnce(&mut Instance) -> Status) -> fmi3Status {
    guard_in(Version::Fmi3, c as usize, func, f).to_c()
}

/// `nValues` must be the number of elements that the value references address (an array
/// counts its elements); counted without allocating.
fn check_n_values(inst: &mut Instance, func: Func, vrs: &[u32], n_values: usize) -> Result<(), Status> {
    let n = inst.rows(vrs).count();
    if n == n_values {
        Ok(())
    } else {
        let f = inst.name(func);
        Err(inst.error(format!(
            "{f}: nValues = {n_values}, but the {} value references address {n} values (an array counts its elements)",
            vrs.len()
        )))
    }
}

// ---------------------------------------------------------------------------------------------
// Inquire version, logging, creation and destruction

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
    guard(c, Func::SetDebugLogging, |inst| {
        let Some(cats) = slice(categories, nCategories) else {
            return null_arg(inst, F, "categories");
        };
        // At most one entry per known category is kept (never in proportion to nCategories).
        let mut names: Vec<String> = Vec::new();
        for &p in cats {
            match c_str(p) {
                Some(s) if !crate::variables::LOG_CATEGORIES.iter().any(|(n, _)| *n == s) => {
                    return inst.set_debug_logging(loggingOn, &[s]);
                }
                Some(s) if !names.contains(&s) => names.push(s),
                Some(_) => {}
                None => return null_arg(inst, F, "categories[i]"),
            }
        }
        inst.set_debug_logging(loggingOn, &names)
    })
}

/// Shared by the three fmi3Instantiate* functions: NULL (with a log line where there is a
/// logger) for a bad name or token.
unsafe fn instantiate(
    func: &str,
    interface: Interface,
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    refuse: Option<String>,
) -> fmi3Instance {
    let r = catch_quietly(|| {
        let name = c_str(instanceName).unwrap_or_default();
        let sink = Sink::Fmi3 { log_message: logMessage, env: instanceEnvironment };
        let mut logger = Logger::new(sink, &name, loggingOn);
        if name.is_empty() {
            logger.status(Status::Error, &format!("{func}: instanceName is NULL or empty"));
            return std::ptr::null_mut();
        }
        if let Some(why) = refuse {
            logger.status(Status::Error, &format!("{func}: {why}"));
            return std::ptr::null_mut();
        }
        match c_str(instantiationToken) {
            Some(t) if t == instantiation_token() => {}
            Some(t) => {
                logger.status(
                    Status::Error,
                    &format!(
                        "{func}: instantiationToken \"{t}\" does not match this binary's \"{}\" (C3P3.fmu's \
modelDescription.xml)",
                        instantiation_token()
                    ),
                );
                return std::ptr::null_mut();
            }
            None => {
                logger.status(Status::Error, &format!("{func}: instantiationToken is NULL"));
                return std::ptr::null_mut();
            }
        }
        let mut inst = Instance::create(logger, Version::Fmi3, interface);
        inst.trace(|| format!("{func}(\"{name}\")"));
        registry::add_instance(inst) as fmi3Instance
    });
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    let f = "fmi3InstantiateModelExchange";
    instantiate(f, Interface::ModelExchange, instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, None)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // Early return and intermediate updates are never used (canReturnEarlyAfterIntermediateUpdate
    // and providesIntermediateUpdate are "false"), so their arguments need nothing.
    let refuse = eventModeUsed.then(|| {
        "eventModeUsed = true refused: the FMU has no event mode in Co-Simulation (hasEventMode=\"false\"); \
instantiate with eventModeUsed = false"
            .to_string()
    });
    let f = "fmi3InstantiateCoSimulation";
    instantiate(f, Interface::CoSimulation, instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, refuse)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let why = "not supported: C3P3.fmu provides Co-Simulation and Model Exchange, not Scheduled Execution".to_string();
    let f = "fmi3InstantiateScheduledExecution";
    let i = Interface::CoSimulation;
    instantiate(f, i, instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, Some(why))
}

/// Frees the instance behind `c` if it is a live one; anything else is ignored.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
    let _ = catch_quietly(|| registry::remove_instance(c as usize));
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset, configuration

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    guard(c, Func::EnterInitializationMode, |i| {
        // fmi2SetupExperiment's checks and fmi2EnterInitializationMode in one call, all or nothing.
        let before = i.core;
        match i.setup_experiment(toleranceDefined.then_some(tolerance), startTime, stopTimeDefined.then_some(stopTime)) {
            Status::Ok => match i.enter_initialization_mode() {
                Status::Ok => Status::Ok,
                s => {
                    i.core = before;
                    s
                }
            },
            s => s,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::ExitInitializationMode, |i| i.exit_initialization_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::Terminate, |i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::Reset, |i| i.reset())
}

const NO_STRUCTURAL: &str = "the FMU has no structural parameters, so there is no Configuration Mode";

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::EnterConfigurationMode, |i| i.unsupported(Func::EnterConfigurationMode, NO_STRUCTURAL))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::ExitConfigurationMode, |i| i.unsupported(Func::ExitConfigurationMode, NO_STRUCTURAL))
}

// ---------------------------------------------------------------------------------------------
// Getting and setting values: Float64 and Int32 through the instance, every other type refused.

macro_rules! getter {
    ($name:ident, $ty:ty, $func:expr, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *mut $ty,
            nValues: usize,
        ) -> fmi3Status {
            let f = stringify!($name);
            guard(c, $func, |inst| match (slice(vr, nvr), slice_mut(values, nValues)) {
                (Some(v), Some(out)) => match check_n_values(inst, $func, v, nValues) {
                    Ok(()) => inst.$method(v, out),
                    Err(s) => s,
                },
                (None, _) => null_arg(inst, f, "valueReferences"),
                (_, None) => null_arg(inst, f, "values"),
            })
        }
    };
}

macro_rules! setter {
    ($name:ident, $ty:ty, $func:expr, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *const $ty,
            nValues: usize,
        ) -> fmi3Status {
            let f = stringify!($name);
            guard(c, $func, |inst| match (slice(vr, nvr), slice(values, nValues)) {
                (Some(v), Some(x)) => match check_n_values(inst, $func, v, nValues) {
                    Ok(()) => inst.$method(v, x),
                    Err(s) => s,
                },
                (None, _) => null_arg(inst, f, "valueReferences"),
                (_, None) => null_arg(inst, f, "values"),
            })
        }
    };
}

/// A getter or setter of a type the FMU has no variables of: every value reference is refused.
macro_rules! none_of_type {
    ($name:ident, $func:expr, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            $($arg: $ty),*
        ) -> fmi3Status {
            $(let _ = $arg;)*
            guard(c, $func, |inst| match slice(vr, nvr) {
                Some(v) => inst.no_variables_of_type($func, v),
                None => null_arg(inst, stringify!($name), "valueReferences"),
            })
        }
    };
}

getter!(fmi3GetFloat64, fmi3Float64, Func::GetReal, get_real);
getter!(fmi3GetInt32, fmi3Int32, Func::GetInteger, get_integer);
setter!(fmi3SetFloat64, fmi3Float64, Func::SetReal, set_real);
setter!(fmi3SetInt32, fmi3Int32, Func::SetInteger, set_integer);

none_of_type!(fmi3GetFloat32, Func::GetFloat32, values: *mut fmi3Float32, nValues: usize);
none_of_type!(fmi3GetInt8, Func::GetInt8, values: *mut fmi3Int8, nValues: usize);
none_of_type!(fmi3GetUInt8, Func::GetUInt8, values: *mut fmi3UInt8, nValues: usize);
none_of_type!(fmi3GetInt16, Func::GetInt16, values: *mut fmi3Int16, nValues: usize);
none_of_type!(fmi3GetUInt16, Func::GetUInt16, values: *mut fmi3UInt16, nValues: usize);
none_of_type!(fmi3GetUInt32, Func::GetUInt32, values: *mut fmi3UInt32, nValues: usize);
none_of_type!(fmi3GetInt64, Func::GetInt64, values: *mut fmi3Int64, nValues: usize);
none_of_type!(fmi3GetUInt64, Func::GetUInt64, values: *mut fmi3UInt64, nValues: usize);
none_of_type!(fmi3GetBoolean, Func::GetBoolean, values: *mut fmi3Boolean, nValues: usize);
none_of_type!(fmi3GetString, Func::GetString, values: *mut fmi3String, nValues: usize);
none_of_type!(fmi3GetBinary, Func::GetBinary, sizes: *mut usize, values: *mut fmi3Binary, nValues: usize);
none_of_type!(fmi3GetClock, Func::GetClock, values: *mut fmi3Clock);
none_of_type!(fmi3SetFloat32, Func::SetFloat32, values: *const fmi3Float32, nValues: usize);
none_of_type!(fmi3SetInt8, Func::SetInt8, values: *const fmi3Int8, nValues: usize);
none_of_type!(fmi3SetUInt8, Func::SetUInt8, values: *const fmi3UInt8, nValues: usize);
none_of_type!(fmi3SetInt16, Func::SetInt16, values: *const fmi3Int16, nValues: usize);
none_of_type!(fmi3SetUInt16, Func::SetUInt16, values: *const fmi3UInt16, nValues: usize);
none_of_type!(fmi3SetUInt32, Func::SetUInt32, values: *const fmi3UInt32, nValues: usize);
none_of_type!(fmi3SetInt64, Func::SetInt64, values: *const fmi3Int64, nValues: usize);
none_of_type!(fmi3SetUInt64, Func::SetUInt64, values: *const fmi3UInt64, nValues: usize);
none_of_type!(fmi3SetBoolean, Func::SetBoolean, values: *const fmi3Boolean, nValues: usize);
none_of_type!(fmi3SetString, Func::SetString, values: *const fmi3String, nValues: usize);
none_of_type!(fmi3SetBinary, Func::SetBinary, sizes: *const usize, values: *const fmi3Binary, nValues: usize);
none_of_type!(fmi3SetClock, Func::SetClock, values: *const fmi3Clock);

/// Clocks: the FMU has none.
macro_rules! no_clocks {
    ($name:ident, $func:expr, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            $(let _ = $arg;)*
            guard(c, $func, |i| i.unsupported($func, "the FMU has no clocks"))
        }
    };
}

type Vrs = *const fmi3ValueReference;
no_clocks!(fmi3GetIntervalDecimal, Func::GetIntervalDecimal, vr: Vrs, n: usize, i: *mut f64, q: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetIntervalFraction, Func::GetIntervalFraction, vr: Vrs, n: usize, c: *mut u64, r: *mut u64, q: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetShiftDecimal, Func::GetShiftDecimal, vr: Vrs, n: usize, s: *mut f64);
no_clocks!(fmi3GetShiftFraction, Func::GetShiftFraction, vr: Vrs, n: usize, c: *mut u64, r: *mut u64);
no_clocks!(fmi3SetIntervalDecimal, Func::SetIntervalDecimal, vr: Vrs, n: usize, i: *const f64);
no_clocks!(fmi3SetIntervalFraction, Func::SetIntervalFraction, vr: Vrs, n: usize, c: *const u64, r: *const u64);
no_clocks!(fmi3SetShiftDecimal, Func::SetShiftDecimal, vr: Vrs, n: usize, s: *const f64);
no_clocks!(fmi3SetShiftFraction, Func::SetShiftFraction, vr: Vrs, n: usize, c: *const u64, r: *const u64);
no_clocks!(fmi3ActivateModelPartition, Func::ActivateModelPartition, clock: fmi3ValueReference, t: f64);

const NO_PER_ELEMENT: &str = "providesPerElementDependencies=\"false\"; the dependencies of whole variables are in \
modelDescription.xml";

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut usize,
) -> fmi3Status {
    let f = Func::GetNumberOfVariableDependencies;
    guard(c, f, |i| i.unsupported(f, NO_PER_ELEMENT))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut usize,
    _dependencyKinds: *mut fmi3DependencyKind,
    _nDependencies: usize,
) -> fmi3Status {
    let f = Func::GetVariableDependencies;
    guard(c, f, |i| i.unsupported(f, NO_PER_ELEMENT))
}

// ---------------------------------------------------------------------------------------------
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
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize) -> fmi3Status {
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

// ---------------------------------------------------------------------------------------------
// Directional and adjoint derivatives (exact, from the generated Jacobians)

/// `nSeed` and `nSensitivity` must be the numbers of elements of the knowns and unknowns (for
/// the adjoint, the other way round).
fn check_derivative_counts(
    inst: &mut Instance,
    func: Func,
    (seed_vrs, n_seed): (&[u32], usize),
    (sens_vrs, n_sens): (&[u32], usize),
) -> Result<(), Status> {
    let (a, b) = (inst.rows(seed_vrs).count(), inst.rows(sens_vrs).count());
    if a == n_seed && b == n_sens {
        return Ok(());
    }
    let f = inst.name(func);
    Err(inst.error(format!(
        "{f}: nSeed = {n_seed} and nSensitivity = {n_sens}, but the value references address {a} and {b} values \
(an array counts its elements)"
    )))
}

/// The argument checks of fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative.
unsafe fn derivative_args<'a>(
    inst: &mut Instance,
    name: &str,
    unknowns: (*const fmi3ValueReference, usize),
    knowns: (*const fmi3ValueReference, usize),
    seed: (*const fmi3Float64, usize),
    sensitivity: (*mut fmi3Float64, usize),
) -> Result<(&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]), Status> {
    let Some(u) = slice(unknowns.0, unknowns.1) else { return Err(null_arg(inst, name, "unknowns")) };
    let Some(k) = slice(knowns.0, knowns.1) else { return Err(null_arg(inst, name, "knowns")) };
    let Some(s) = slice(seed.0, seed.1) else { return Err(null_arg(inst, name, "seed")) };
    let Some(out) = slice_mut(sensitivity.0, sensitivity.1) else { return Err(null_arg(inst, name, "sensitivity")) };
    Ok((u, k, s, out))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    let f = Func::GetDirectionalDerivative;
    guard(c, f, |i| {
        let args = ((unknowns, nUnknowns), (knowns, nKnowns), (seed, nSeed), (sensitivity, nSensitivity));
        match derivative_args(i, "fmi3GetDirectionalDerivative", args.0, args.1, args.2, args.3) {
            Ok((u, k, s, out)) => match check_derivative_counts(i, f, (k, nSeed), (u, nSensitivity)) {
                Ok(()) => i.get_directional_derivative(u, k, s, out),
                Err(st) => st,
            },
            Err(st) => st,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    let f = Func::GetAdjointDerivative;
    guard(c, f, |i| {
        let args = ((unknowns, nUnknowns), (knowns, nKnowns), (seed, nSeed), (sensitivity, nSensitivity));
        match derivative_args(i, "fmi3GetAdjointDerivative", args.0, args.1, args.2, args.3) {
            Ok((u, k, s, out)) => match check_derivative_counts(i, f, (u, nSeed), (k, nSensitivity)) {
                Ok(()) => i.get_adjoint_derivative(u, k, s, out),
                Err(st) => st,
            },
            Err(st) => st,
        }
    })
}

// ---------------------------------------------------------------------------------------------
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

// ---------------------------------------------------------------------------------------------
// Model Exchange

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
    guard(c, Func::EnterContinuousTimeMode, |i| i.enter_continuous_time_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    const F: &str = "fmi3CompletedIntegratorStep";
    guard(c, Func::CompletedIntegratorStep, |i| {
        if enterEventMode.is_null() {
            return null_arg(i, F, "enterEventMode");
        }
        if terminateSimulation.is_null() {
            return null_arg(i, F, "terminateSimulation");
        }
        match i.completed_integrator_step() {
            Ok((event, terminate)) => {
                *enterEventMode = event;
                *terminateSimulation = terminate;
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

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
pub unsafe extern "C" fn fmi3GetEventIndicators(c: fmi3Instance, _eventIndicators: *mut fmi3Float64, ni: usize) -> fmi3Status {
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
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: fmi3Instance, nominals: *mut fmi3Float64, nx: usize) -> fmi3Status {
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

// ---------------------------------------------------------------------------------------------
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
