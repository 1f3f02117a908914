//! The thin C layer of FMI 3.0 (`C3P3.fmu`): the 75 `fmi3*` functions of Co-Simulation, Model
//! Exchange and Scheduled Execution, on the same [`Instance`] and runtime as FMI 2.0. Each
//! translates names, types and status codes and calls the safe method under
//! [`crate::fmi::c_layer::guard_in`]; arrays are flattened by the instance's FMI 3.0 table
//! ([`crate::variables::fmi3`]), so `nValues` must be the number of elements the value references
//! address. Types the FMU has no variables of, clocks, intervals, configuration mode and
//! Scheduled Execution answer `fmi3Error` with a log line naming the function.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref, clippy::too_many_arguments)]

use crate::description::fmi3::instantiation_token;
use crate::fmi::c_layer::{c_str, catch_quietly, guard_in, null_arg, slice};
use crate::fmi::func::{Func, Interface, Status, Version};
use crate::fmi::instance::Instance;
use crate::fmi::logger::{Logger, Sink};
use crate::fmi::registry;
use crate::fmi3::types::*;
use std::os::raw::c_char;

mod co_simulation;
mod derivatives;
mod model_exchange;
mod state;
pub mod types;
mod values;

pub use co_simulation::*;
pub use derivatives::*;
pub use model_exchange::*;
pub use state::*;
pub use values::*;

#[inline]
pub(crate) fn guard(c: fmi3Instance, func: Func, f: impl FnOnce(&mut Instance) -> Status) -> fmi3Status {
    guard_in(Version::Fmi3, c as usize, func, f).to_c()
}

/// `nValues` must be the number of elements that the value references address (an array
/// counts its elements); counted without allocating.
pub(crate) fn check_n_values(inst: &mut Instance, func: Func, vrs: &[u32], n_values: usize) -> Result<(), Status> {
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
                Some(s) if !crate::fmi::logger::LOG_CATEGORIES.iter().any(|(n, _)| *n == s) => {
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
    instantiate(
        f,
        Interface::ModelExchange,
        instanceName,
        instantiationToken,
        loggingOn,
        instanceEnvironment,
        logMessage,
        None,
    )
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
    instantiate(
        f,
        Interface::CoSimulation,
        instanceName,
        instantiationToken,
        loggingOn,
        instanceEnvironment,
        logMessage,
        refuse,
    )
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
        match i.setup_experiment(toleranceDefined.then_some(tolerance), startTime, stopTimeDefined.then_some(stopTime))
        {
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

instance_fns! {
    guard, fmi3Instance, fmi3Status;
    fmi3ExitInitializationMode => ExitInitializationMode, exit_initialization_mode;
    fmi3Terminate => Terminate, terminate;
    fmi3Reset => Reset, reset;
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
