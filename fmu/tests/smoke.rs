//! Loads the built cdylib (`libc3p_fmu.so` next to this test binary, with `c3p_loader`) and drives it
//! through its C symbols only, as an importer would: instantiate with a logger, set, step, get,
//! FMU state, and the error paths (messages passed as data, never as a format string).
// dlopen of libc3p_fmu.so: unix only (the Windows build is checked by the platform tests of
// `cargo xtask test`, which load C3P.dll with LoadLibrary under wine).
#![cfg(unix)]

use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::table;
use c3p_loader::fmi2::Api;
use std::ffi::{c_void, CStr, CString};
use std::os::raw::c_char;
use std::sync::Mutex;

fn open() -> Api {
    let p = c3p_loader::built_cdylib().expect("libc3p_fmu.so next to the test binary");
    Api::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// Collected log lines: (status, category, format, message).
type Log = Mutex<Vec<(i32, String, String, String)>>;

/// The logger callback. FMI declares it variadic; this one takes the fixed arguments plus the one
/// string argument that the FMU always passes with the format "%s" (same registers on the
/// platform ABI).
unsafe extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    fmt: fmi2String,
    arg: *const c_char,
) {
    let log = &*(env as *const Log);
    let s = |p: *const c_char| CStr::from_ptr(p).to_string_lossy().into_owned();
    log.lock().unwrap().push((status, s(category), s(fmt), s(arg)));
}

fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap().vr
}

#[test]
fn drive_the_cdylib_through_its_c_symbols() {
    let api = open();
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let cb = fmi2CallbackFunctions {
        // SAFETY: see `logger`; the FMU calls it with exactly (env, name, status, cat, "%s", msg).
        logger: unsafe { std::mem::transmute::<*const (), fmi2CallbackLogger>(logger as *const ()) },
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: &*log as *const Log as *mut c_void,
    };
    unsafe {
        assert_eq!(CStr::from_ptr((api.get_version)()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr((api.get_types_platform)()).to_str().unwrap(), "default");

        let instantiate = api.instantiate;
        // a wrong GUID full of printf directives: refused, logged verbatim as data
        let evil = c"{%s%n%x%s}";
        let c = instantiate(c"smoke".as_ptr(), FMI2_CO_SIMULATION, evil.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(c.is_null());
        {
            let l = log.lock().unwrap();
            let last = l.last().unwrap();
            assert_eq!(last.0, FMI2_ERROR);
            assert_eq!(last.1, "logStatusError");
            assert_eq!(last.2, "%s");
            assert!(last.3.contains("{%s%n%x%s}"), "{}", last.3);
        }
        // an fmuType that is neither Model Exchange nor Co-Simulation is refused
        let guid = CString::new(c3p_fmu::guid()).unwrap();
        assert!(instantiate(c"smoke".as_ptr(), 7, guid.as_ptr(), std::ptr::null(), &cb, 0, 0).is_null());
        let me = instantiate(c"smoke".as_ptr(), FMI2_MODEL_EXCHANGE, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!me.is_null());
        (api.free_instance)(me);

        let c = instantiate(c"smoke".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        let Api { setup_experiment: setup, enter_initialization_mode: enter, exit_initialization_mode: exit, .. } = api;
        let Api { get_real, set_real, set_integer: set_int, do_step, get_real_status: real_status, .. } = api;
        let Api { get_fmu_state: get_state, set_fmu_state: set_state, free_fmu_state: free_state, .. } = api;

        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set_int(c, [vr("mode")].as_ptr(), 1, [1].as_ptr()), FMI2_OK);
        assert_eq!(set_int(c, [vr("mode")].as_ptr(), 1, [7].as_ptr()), FMI2_ERROR);
        assert_eq!(enter(c), FMI2_OK);
        assert_eq!(exit(c), FMI2_OK);
        assert_eq!(set_real(c, [vr("v_ref[2]"), vr("a_ref[2]")].as_ptr(), 2, [0.0, 0.2].as_ptr()), FMI2_OK);
        assert_eq!(set_real(c, [vr("v_ref[1]")].as_ptr(), 1, [f64::NAN].as_ptr()), FMI2_ERROR);
        assert_eq!(get_real(c, [vr("X")].as_ptr(), 1, std::ptr::null_mut()), FMI2_ERROR);
        assert_eq!(do_step(c, 0.0, -1.0, 1), FMI2_ERROR);
        assert_eq!(do_step(c, 0.3, 0.1, 1), FMI2_ERROR);

        let mut t = 0.0;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let mut at_half = [0.0; 2];
        for k in 0..100 {
            if k == 50 {
                assert_eq!(get_state(c, &mut state), FMI2_OK);
            }
            assert_eq!(do_step(c, t, 0.02, 1), FMI2_OK);
            t += 0.02;
        }
        let mut out = [0.0; 2];
        assert_eq!(get_real(c, [vr("v[2]"), vr("Y")].as_ptr(), 2, out.as_mut_ptr()), FMI2_OK);
        assert!((out[0] - 0.4).abs() < 1e-3, "v[2](2 s) = {}", out[0]);
        assert!((out[1] - 0.4).abs() < 1e-2, "Y(2 s) = {}", out[1]);
        let mut ts = 0.0;
        assert_eq!(real_status(c, FMI2_LAST_SUCCESSFUL_TIME, &mut ts), FMI2_OK);
        assert!((ts - 2.0).abs() < 1e-12);

        // back to t = 1 s and again: bit-identical
        assert_eq!(set_state(c, state), FMI2_OK);
        let mut t2 = 1.0;
        assert_eq!(get_real(c, [vr("v[2]"), vr("Y")].as_ptr(), 2, at_half.as_mut_ptr()), FMI2_OK);
        for _ in 50..100 {
            assert_eq!(do_step(c, t2, 0.02, 1), FMI2_OK);
            t2 += 0.02;
        }
        let mut again = [0.0; 2];
        assert_eq!(get_real(c, [vr("v[2]"), vr("Y")].as_ptr(), 2, again.as_mut_ptr()), FMI2_OK);
        assert_eq!(out.map(f64::to_bits), again.map(f64::to_bits));
        assert!(at_half[1] < out[1]);

        assert_eq!(free_state(c, &mut state), FMI2_OK);
        (api.free_instance)(c);

        // every error above was logged through the callback with the "%s" format
        let l = log.lock().unwrap();
        assert!(l.iter().all(|m| m.2 == "%s"));
        assert!(l.iter().any(|m| m.3.contains("fmi2DoStep") && m.3.contains("communicationStepSize")));
        assert!(l.iter().any(|m| m.3.contains("fmi2SetInteger") && m.3.contains("mode = 7")));
        assert!(l.iter().any(|m| m.3.contains("fmi2GetReal") && m.3.contains("NULL")));
    }
}
