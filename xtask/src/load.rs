//! Loads the built library (`c3p_loader`) and checks that it exports the functions of the FMI
//! function table and accepts the GUID of C3P.fmu's and the instantiationToken of C3P3.fmu's
//! modelDescription.xml (and refuses others).

use c3p_fmu::fmi2::types::{fmi2CallbackFunctions, FMI2_CO_SIMULATION};
use c3p_fmu::fmi3::types::{
    fmi3Instance, fmi3InstanceEnvironment, fmi3IntermediateUpdateCallback, fmi3LogMessageCallback, fmi3String,
};
use c3p_loader::fmi2::Api;
use libloading::{Library, Symbol};
use std::ffi::CString;
use std::path::Path;

/// The functions the library must export: the FMI function table of `c3p_fmu::fmi::func`.
pub fn exported_functions() -> Vec<&'static str> {
    use c3p_fmu::fmi::func::{Func, Version};
    Func::exported(Version::Fmi2).chain(Func::exported(Version::Fmi3)).collect()
}

pub fn check_binary(so: &Path, guid: &str, token: &str) -> Result<(), String> {
    // SAFETY: loading runs the library's initialisers; C3P.so has none beyond Rust's std.
    let lib = unsafe { c3p_loader::open(so)? };
    for f in exported_functions() {
        // SAFETY: only the presence of the symbol is checked; it is not called.
        if unsafe { lib.get::<*const ()>(f.as_bytes()) }.is_err() {
            return Err(format!("{} does not export {f}", so.display()));
        }
    }
    // SAFETY: `lib` stays loaded while `api` is used (to the end of this function).
    let api = unsafe { Api::from_library(&lib, "C3P.so") }.map_err(|e| format!("{}: {e}", so.display()))?;
    let cb = fmi2CallbackFunctions::NONE;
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
    check_token(&lib, token)
}

type Instantiate3 = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> fmi3Instance;
type Free3 = unsafe extern "C" fn(fmi3Instance);

/// fmi3InstantiateCoSimulation accepts the token of C3P3.fmu and refuses another.
fn check_token(lib: &Library, token: &str) -> Result<(), String> {
    // SAFETY: the function types are those of fmi3FunctionTypes.h.
    let (inst, free): (Symbol<Instantiate3>, Symbol<Free3>) = unsafe {
        (
            lib.get(b"fmi3InstantiateCoSimulation").map_err(|e| e.to_string())?,
            lib.get(b"fmi3FreeInstance").map_err(|e| e.to_string())?,
        )
    };
    let t = CString::new(token).unwrap();
    // SAFETY: valid C strings, no callbacks; each instance freed once.
    let instantiate = |token: &std::ffi::CStr| unsafe {
        inst(
            c"xtask".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    let c = instantiate(&t);
    if c.is_null() {
        return Err(format!("the built library refuses the instantiationToken {token} of C3P3.fmu"));
    }
    // SAFETY: c is a live instance, freed once.
    unsafe { free(c) };
    let c = instantiate(c"{not-the-token}");
    if !c.is_null() {
        // SAFETY: as above.
        unsafe { free(c) };
        return Err("the built library accepts a wrong instantiationToken".into());
    }
    Ok(())
}
