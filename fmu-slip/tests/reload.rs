//! Issue 29 item 2: loading and unloading C3Pslip's library any number of times leaks nothing
//! (fmu-interface.md, "Robustness guarantees"). The sampled ModelStructure behind the GUID was
//! cached in a heap map that outlived every dlclose: about 25 KB definitely lost per cycle
//! under valgrind. The test runs its own cycles, each dlopen / instantiate / initialize / three
//! steps / free / dlclose of the built `libc3p_fmu_slip.so`, in a child process under valgrind,
//! with a deliberate 4096-byte leak in the driver that must be the only one reported (so the
//! check can fail).

use c3p_fmu_slip::description::fmi2::guid;
use c3p_fmu_slip::fmi2::types::*;
use c3p_loader::fmi2::Api;
use std::ffi::CString;
use std::process::Command;

const CHILD: &str = "C3PSLIP_RELOAD_CHILD";
const CYCLES: usize = 3;

fn vr(name: &str) -> u32 {
    c3p_fmu_slip::variables::table().iter().find(|v| v.name == name).expect("variable").vr
}

/// One cycle through the C symbols of the library at `path`; it must be unloaded after.
unsafe fn cycle(path: &str, g: &CString, k: usize) {
    let lib = c3p_loader::open(path).expect("dlopen");
    let api = Api::from_library(&lib, "reload").expect("the fmi2 symbols");
    let cb = fmi2CallbackFunctions::NONE;
    let c = (api.instantiate)(c"reload".as_ptr(), FMI2_CO_SIMULATION, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
    assert!(!c.is_null(), "cycle {k}: fmi2Instantiate returned NULL");
    assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!((api.enter_initialization_mode)(c), FMI2_OK);
    assert_eq!((api.exit_initialization_mode)(c), FMI2_OK);
    let tau = [vr("tau[1]"), vr("tau[2]"), vr("tau[3]")];
    assert_eq!((api.set_real)(c, tau.as_ptr(), 3, [0.1, -0.05, 0.02].as_ptr()), FMI2_OK);
    for s in 0..3 {
        assert_eq!((api.do_step)(c, s as f64 * 1e-3, 1e-3, 1), FMI2_OK, "cycle {k}, step {s}");
    }
    (api.free_instance)(c);
    lib.close().expect("dlclose");
    assert!(!c3p_loader::is_loaded(path), "cycle {k}: still loaded after dlclose (nothing would be unloaded)");
}

#[test]
fn reloading_the_slip_library_under_valgrind_loses_nothing_but_the_probe() {
    let lib = c3p_loader::built_cdylib().expect("libc3p_fmu_slip.so is built beside the test binary");
    if let Ok(path) = std::env::var(CHILD) {
        let g = CString::new(guid()).unwrap();
        for k in 0..CYCLES {
            unsafe { cycle(&path, &g, k) };
        }
        std::mem::forget(vec![0u8; 4096]); // the probe: the one leak valgrind must report
        return;
    }
    let valgrind = Command::new("valgrind").arg("--version").output().map(|o| o.status.success()).unwrap_or(false);
    if !valgrind {
        eprintln!("valgrind not installed: skipped (cargo xtask test installs it)");
        return;
    }
    // without debug info valgrind loads the library about twice as fast
    let stripped = std::env::temp_dir().join(format!("c3pslip-reload-{}.so", std::process::id()));
    std::fs::copy(&lib, &stripped).unwrap();
    let _ = Command::new("strip").arg("--strip-debug").arg(&stripped).status();
    let name = "reloading_the_slip_library_under_valgrind_loses_nothing_but_the_probe";
    let out = Command::new("valgrind")
        .args(["--leak-check=full", "--errors-for-leak-kinds=definite"])
        .arg(std::env::current_exe().unwrap())
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, &stripped)
        .output()
        .expect("run valgrind");
    let _ = std::fs::remove_file(&stripped);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{e}");
    let lost = e.lines().find_map(|l| l.split("definitely lost:").nth(1)).map(|r| r.trim().to_string());
    assert_eq!(lost.as_deref(), Some("4,096 bytes in 1 blocks"), "{CYCLES} reload cycles:\n{e}");
}
