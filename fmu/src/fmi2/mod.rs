//! The thin C layer of FMI 2.0: the `fmi2*` functions common to both interfaces and those of
//! Co-Simulation (Model Exchange: `model_exchange.rs`). Each converts its pointers to slices and
//! calls the safe [`Instance`] under [`guard`] (the handle looked up in the registry, never
//! dereferenced; a panic becomes fmi2Fatal plus a line in the FMU's log only, see
//! [`crate::fmi::c_layer`], which the FMI 3.0 layer shares).
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use crate::description::fmi2::guid;
pub use crate::fmi::c_layer::catch_quietly;
use crate::fmi::c_layer::guard_in;
pub(crate) use crate::fmi::c_layer::{c_str, null_arg, slice, slice_mut};
use crate::fmi::func::{Func, Interface, Status, Version};
use crate::fmi::instance::Instance;
use crate::fmi::logger::{Logger, Sink};
use crate::fmi::registry;
use crate::fmi2::types::*;
use std::os::raw::c_char;

mod co_simulation;
mod model_exchange;
mod state;
pub mod types;
mod values;

// The Model Exchange functions and fmi2GetDirectionalDerivative live in `model_exchange.rs`; one path
// for every importer of the C layer.
pub use co_simulation::*;
pub use model_exchange::*;
pub use state::*;
pub use values::*;

/// [`guard_in`] for FMI 2.0 handles and status codes.
#[inline]
pub fn guard(c: fmi2Component, func: Func, f: impl FnOnce(&mut Instance) -> Status) -> fmi2Status {
    guard_in(Version::Fmi2, c as usize, func, f).to_c()
}

// ---------------------------------------------------------------------------------------------
// Inquire platform and version, logging

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guard(c, Func::SetDebugLogging, |inst| {
        let Some(cats) = slice(categories, nCategories) else {
            return null_arg(inst, "fmi2SetDebugLogging", "categories");
        };
        // At most one entry per known category is kept (never in proportion to nCategories);
        // the first unknown name is refused with the logger's message.
        let mut names: Vec<String> = Vec::new();
        for &p in cats {
            match c_str(p) {
                Some(s) if !crate::fmi::logger::LOG_CATEGORIES.iter().any(|(n, _)| *n == s) => {
                    return inst.set_debug_logging(loggingOn != FMI2_FALSE, &[s]);
                }
                Some(s) => {
                    if !names.contains(&s) {
                        names.push(s);
                    }
                }
                None => return null_arg(inst, "fmi2SetDebugLogging", "categories[i]"),
            }
        }
        inst.set_debug_logging(loggingOn != FMI2_FALSE, &names)
    })
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let r = catch_quietly(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let cb = *functions;
        let name = c_str(instanceName).unwrap_or_default();
        let mut logger = Logger::new(
            Sink::Callback { logger: cb.logger, env: cb.component_environment },
            &name,
            loggingOn != FMI2_FALSE,
        );
        if name.is_empty() {
            logger.status(Status::Error, "fmi2Instantiate: instanceName is NULL or empty");
            return std::ptr::null_mut();
        }
        let interface = match fmuType {
            FMI2_CO_SIMULATION => Interface::CoSimulation,
            FMI2_MODEL_EXCHANGE => Interface::ModelExchange,
            other => {
                logger.status(
                    Status::Error,
                    &format!(
                        "fmi2Instantiate: fmuType = {other} refused (fmi2ModelExchange = 0, fmi2CoSimulation = 1)"
                    ),
                );
                return std::ptr::null_mut();
            }
        };
        match c_str(fmuGUID) {
            Some(g) if g == guid() => {}
            Some(g) => {
                logger.status(
                    Status::Error,
                    &format!("fmi2Instantiate: fmuGUID \"{g}\" does not match this binary's guid \"{}\"", guid()),
                );
                return std::ptr::null_mut();
            }
            None => {
                logger.status(Status::Error, "fmi2Instantiate: fmuGUID is NULL");
                return std::ptr::null_mut();
            }
        }
        let mut inst = Instance::for_interface(logger, interface);
        inst.trace(|| format!("fmi2Instantiate(\"{name}\")"));
        registry::add_instance(inst) as fmi2Component
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// Frees the instance behind `c` if it is a live one; anything else (NULL, freed, foreign) is
/// ignored (the function has no status to return).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_quietly(|| registry::remove_instance(c as usize));
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset

instance_fns! {
    guard, fmi2Component, fmi2Status;
    fmi2EnterInitializationMode => EnterInitializationMode, enter_initialization_mode;
    fmi2ExitInitializationMode => ExitInitializationMode, exit_initialization_mode;
    fmi2Terminate => Terminate, terminate;
    fmi2Reset => Reset, reset;
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    guard(c, Func::SetupExperiment, |inst| {
        inst.setup_experiment(
            (toleranceDefined != FMI2_FALSE).then_some(tolerance),
            startTime,
            (stopTimeDefined != FMI2_FALSE).then_some(stopTime),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::state_bytes;

    fn saved(s: fmi2FMUstate) -> Option<crate::fmi::instance::Core> {
        crate::fmi::c_layer::saved(s as usize)
    }

    fn component_with_memory_logger() -> fmi2Component {
        let inst = Instance::new(Logger::new(Sink::Memory(Vec::new()), "t", false));
        registry::add_instance(inst) as fmi2Component
    }

    /// The messages of a memory-logger instance.
    fn messages(c: fmi2Component) -> Vec<(Status, &'static str, String)> {
        let Ok(mut e) = registry::enter(c as usize) else { panic!("not a live instance") };
        e.inner().inst.logger.messages().to_vec()
    }

    #[test]
    fn panic_becomes_fatal_and_instance_refuses_further_calls() {
        let c = component_with_memory_logger();
        let st = guard(c, Func::GetVersion, |_| panic!("boom"));
        assert_eq!(st, FMI2_FATAL);
        unsafe {
            let msgs = messages(c);
            assert_eq!(msgs.last().unwrap().0, Status::Fatal);
            assert!(msgs.last().unwrap().2.contains("boom"));
            assert_eq!(fmi2DoStep(c as fmi2Component, 0.0, 0.1, 0), FMI2_FATAL);
            fmi2FreeInstance(c as fmi2Component);
        }
    }

    #[test]
    fn null_and_foreign_pointers_are_refused() {
        unsafe {
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 0.1, 0), FMI2_ERROR);
            let mut junk = [0u64; 8];
            assert_eq!(fmi2Terminate(junk.as_mut_ptr() as fmi2Component), FMI2_ERROR);
            let c = component_with_memory_logger();
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2GetReal(c, std::ptr::null(), 2, std::ptr::null_mut()), FMI2_ERROR);
            assert_eq!(fmi2GetReal(c, std::ptr::null(), 0, std::ptr::null_mut()), FMI2_OK);
            assert_eq!(fmi2SetFMUstate(c, junk.as_mut_ptr() as fmi2FMUstate), FMI2_ERROR);
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut st), FMI2_OK);
            let mut n = 0usize;
            assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut n), FMI2_OK);
            let mut buf = vec![0 as c_char; n];
            assert_eq!(fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), n - 1), FMI2_ERROR);
            assert_eq!(fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), n), FMI2_OK);
            let mut st2: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), n - 1, &mut st2), FMI2_ERROR);
            assert!(st2.is_null());
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), n, &mut st2), FMI2_OK);
            assert_eq!(fmi2SetFMUstate(c, st2), FMI2_OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut st), FMI2_OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut st2), FMI2_OK);
            assert!(st.is_null() && st2.is_null());
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn crafted_state_with_valid_checksum_is_refused_and_changes_nothing() {
        unsafe {
            let c = component_with_memory_logger();
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2DoStep(c, 0.0, 0.125, 1), FMI2_OK);
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut st), FMI2_OK);
            let good = saved(st).unwrap();
            // the time field is the only f64 equal to 0.125 (t = last successful time: take the first)
            let mut bytes = state_bytes::serialize(&good);
            let pat = 0.125f64.to_bits().to_le_bytes();
            let at = (0..bytes.len() - 8).find(|&k| bytes[k..k + 8] == pat).unwrap();
            bytes[at..at + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
            let n = bytes.len();
            let crc = crc32fast::hash(&bytes[..n - 4]);
            bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
            // into an existing state: refused, with a log line, and the state is untouched
            let buf: Vec<c_char> = bytes.iter().map(|&x| x as c_char).collect();
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), n, &mut st), FMI2_ERROR);
            let msg = messages(c).last().unwrap().2.clone();
            assert!(msg.starts_with("fmi2DeSerializeFMUstate: invalid contents: time = NaN"), "{msg}");
            assert_eq!(saved(st).unwrap(), good);
            let mut fresh: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), n, &mut fresh), FMI2_ERROR);
            assert!(fresh.is_null());
            // the instance goes on
            assert_eq!(fmi2SetFMUstate(c, st), FMI2_OK);
            assert_eq!(fmi2DoStep(c, 0.125, 0.125, 1), FMI2_OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut st), FMI2_OK);
            fmi2FreeInstance(c);
        }
    }
}
