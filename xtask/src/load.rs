//! Loads the built library (`c3p_loader`) and checks that it exports all 34 fmi2 functions and
//! accepts the GUID written into modelDescription.xml (and refuses another).

use c3p_fmu::fmi2_types::{fmi2CallbackFunctions, FMI2_CO_SIMULATION};
use c3p_loader::fmi2::Api;
use std::ffi::CString;
use std::path::Path;

pub fn check_binary(so: &Path, guid: &str) -> Result<(), String> {
    // SAFETY: loading runs the library's initialisers; C3P.so has none beyond Rust's std.
    let lib = unsafe { c3p_loader::open(so)? };
    // SAFETY: `lib` stays loaded while `api` is used (to the end of this function).
    let api = unsafe { Api::from_library(&lib, "C3P.so") }.map_err(|e| format!("{}: {e}", so.display()))?;
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let g = CString::new(guid).unwrap();
    // SAFETY: valid C strings and callbacks that outlive the instances, each freed once.
    unsafe {
        let c = (api.instantiate)(c"xtask".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
        if c.is_null() {
            return Err(format!("the built library refuses the GUID {guid} of modelDescription.xml"));
        }
        (api.free_instance)(c);
        let c = (api.instantiate)(
            c"xtask".as_ptr(),
            FMI2_CO_SIMULATION,
            c"{not-the-guid}".as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        if !c.is_null() {
            (api.free_instance)(c);
            return Err("the built library accepts a wrong GUID".into());
        }
    }
    Ok(())
}
