//! Load / instantiate / step / free / unload cycles of the built shared library (issue 12
//! item 1): `valgrind --leak-check=full reload_cycles --cycles 500 [--lib path/to/C3P.so]`.
//! Each cycle `dlopen`s the library, runs one instance (initialize, 3 steps, an FMU state saved
//! and freed, a refused call that logs), frees it and `dlclose`s the library; it checks that
//! the library really was unloaded (`RTLD_NOLOAD`). Prints the resident set size after the
//! first tenth of the cycles and at the end (`rss_kb first=… last=…`), so growth per cycle shows
//! without valgrind too (`--guid G` for another build of the library). `--leak-probe` leaks 4096 bytes in this driver on purpose (to show that
//! the leak checker and the test that reads it can fail).

use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::{callbacks, guid, vr, LogSink};
use std::ffi::CString;
use std::ptr::null_mut;

fn rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()).unwrap_or(0) * 4
}

/// One cycle; Err on an unexpected status.
unsafe fn cycle(path: &str, g: &CString, k: u64) -> Result<(), String> {
    let lib = c3p_loader::open(path).map_err(|e| format!("cycle {k}: {e}"))?;
    let api = Api::from_library(&lib, "reload_cycles").map_err(|e| format!("cycle {k}: {e}"))?;
    let sink = LogSink::new();
    let cb = callbacks(&sink);
    let c = (api.instantiate)(c"reload".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
    if c.is_null() {
        return Err(format!("cycle {k}: fmi2Instantiate returned NULL"));
    }
    let ck = |s: fmi2Status, what: &str| if s == FMI2_OK { Ok(()) } else { Err(format!("cycle {k}: {what}: {s}")) };
    ck((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")?;
    ck((api.enter_initialization_mode)(c), "fmi2EnterInitializationMode")?;
    ck((api.exit_initialization_mode)(c), "fmi2ExitInitializationMode")?;
    let tau = [vr("tau[1]"), vr("tau[2]"), vr("tau[3]")];
    ck((api.set_real)(c, tau.as_ptr(), 3, [0.1, -0.05, 0.02].as_ptr()), "fmi2SetReal")?;
    for s in 0..3 {
        ck((api.do_step)(c, s as f64 * 1e-3, 1e-3, 1), "fmi2DoStep")?;
    }
    let mut x = [0.0; 2];
    ck((api.get_real)(c, [vr("X"), vr("kinetic_energy")].as_ptr(), 2, x.as_mut_ptr()), "fmi2GetReal")?;
    let mut st: fmi2FMUstate = null_mut();
    ck((api.get_fmu_state)(c, &mut st), "fmi2GetFMUstate")?;
    ck((api.free_fmu_state)(c, &mut st), "fmi2FreeFMUstate")?;
    if (api.get_real)(c, [u32::MAX].as_ptr(), 1, x.as_mut_ptr()) != FMI2_ERROR {
        return Err(format!("cycle {k}: unknown value reference accepted"));
    }
    (api.free_instance)(c);
    lib.close().map_err(|e| format!("cycle {k}: dlclose: {e}"))?;
    if c3p_loader::is_loaded(path) {
        return Err(format!("cycle {k}: the library is still loaded after dlclose (nothing would be unloaded)"));
    }
    Ok(())
}

fn main() {
    let mut cycles: u64 = 500;
    let mut lib = c3p_loader::built_cdylib();
    let mut leak_probe = false;
    let mut guid_arg: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--cycles" => cycles = val().parse().expect("--cycles N"),
            "--lib" => lib = Some(val()),
            "--leak-probe" => leak_probe = true,
            // the guid of another build of the library (default: this crate's c3p_fmu)
            "--guid" => guid_arg = Some(val()),
            other => panic!("unknown argument {other} (use --cycles N [--lib path] [--leak-probe])"),
        }
    }
    let Some(lib) = lib else {
        eprintln!("reload_cycles: no shared library (build the cdylib, or pass --lib)");
        std::process::exit(2);
    };
    let g = guid_arg.map(|s| CString::new(s).unwrap()).unwrap_or_else(guid);
    let mut first = 0;
    for k in 0..cycles {
        if let Err(e) = unsafe { cycle(&lib, &g, k) } {
            eprintln!("reload_cycles: {e}");
            std::process::exit(2);
        }
        if k + 1 == (cycles / 10).max(1) {
            first = rss_kb();
        }
    }
    if leak_probe {
        std::mem::forget(std::hint::black_box(vec![7u8; 4096])); // black_box: no elision in release builds
    }
    println!("reload_cycles: {cycles} cycles of {lib}; rss_kb first={first} last={}", rss_kb());
}
