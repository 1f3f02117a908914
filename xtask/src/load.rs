//! Loads the built library with dlopen and checks that it exports all 34 fmi2 functions and
//! accepts the GUID written into modelDescription.xml (and refuses another).

use c3p_fmu::fmi2_types::{fmi2CallbackFunctions, fmi2Component, fmi2String, FMI2_CO_SIMULATION};
use std::ffi::{c_void, CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::Path;

extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlclose(handle: *mut c_void) -> c_int;
    fn dlerror() -> *const c_char;
}

const RTLD_NOW: c_int = 2;
const RTLD_LOCAL: c_int = 0;

pub const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    c_int,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    c_int,
    c_int,
) -> fmi2Component;
type Free = unsafe extern "C" fn(fmi2Component);

fn last_dl_error() -> String {
    // SAFETY: dlerror returns NULL or a NUL-terminated string owned by libc.
    unsafe {
        let e = dlerror();
        if e.is_null() {
            "unknown dl error".into()
        } else {
            CStr::from_ptr(e).to_string_lossy().into_owned()
        }
    }
}

pub fn check_binary(so: &Path, guid: &str) -> Result<(), String> {
    let path = CString::new(so.to_string_lossy().as_bytes()).map_err(|e| e.to_string())?;
    // SAFETY: plain dlopen/dlsym use; the function types are those of fmi2FunctionTypes.h.
    unsafe {
        let h = dlopen(path.as_ptr(), RTLD_NOW | RTLD_LOCAL);
        if h.is_null() {
            return Err(format!("dlopen {}: {}", so.display(), last_dl_error()));
        }
        let result = (|| {
            for f in FMI2_FUNCTIONS {
                let name = CString::new(f).unwrap();
                if dlsym(h, name.as_ptr()).is_null() {
                    return Err(format!("{} does not export {f}", so.display()));
                }
            }
            let inst: Instantiate = std::mem::transmute(dlsym(h, c"fmi2Instantiate".as_ptr()));
            let free: Free = std::mem::transmute(dlsym(h, c"fmi2FreeInstance".as_ptr()));
            let cb = fmi2CallbackFunctions {
                logger: None,
                allocate_memory: None,
                free_memory: None,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            };
            let g = CString::new(guid).unwrap();
            let c = inst(c"xtask".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
            if c.is_null() {
                return Err(format!("the built library refuses the GUID {guid} of modelDescription.xml"));
            }
            free(c);
            let c =
                inst(c"xtask".as_ptr(), FMI2_CO_SIMULATION, c"{not-the-guid}".as_ptr(), std::ptr::null(), &cb, 0, 0);
            if !c.is_null() {
                free(c);
                return Err("the built library accepts a wrong GUID".into());
            }
            Ok(())
        })();
        dlclose(h);
        result
    }
}
