//! Issue 7 part 2: instantiate / step / FMU-state / free cycles leak nothing. Under valgrind
//! when it is installed (500 cycles of the debug `leak_cycles` bin, 200 through the built
//! cdylib; the 10 000-cycle figure comes from the release bin, see stress/README.md), and
//! in-process (statuses only) always.

use c3p_loader::built_cdylib;
use c3p_loader::fmi2::Api;
use c3p_stress::scenarios::leak_cycles;
use std::process::Command;

fn valgrind_available() -> bool {
    Command::new("valgrind").arg("--version").output().map(|o| o.status.success()).unwrap_or(false)
}

/// Runs the leak_cycles bin under valgrind; (exit success, "definitely lost" bytes, stderr).
fn under_valgrind(args: &[&str]) -> (bool, u64, String) {
    let out = Command::new("valgrind")
        .args(["--leak-check=full", "--error-exitcode=1", env!("CARGO_BIN_EXE_leak_cycles")])
        .args(args)
        .output()
        .expect("run valgrind");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let lost = err
        .lines()
        .find_map(|l| l.split("definitely lost:").nth(1))
        .and_then(|r| r.split_whitespace().next())
        .map(|n| n.replace(',', "").parse().unwrap_or(u64::MAX))
        .unwrap_or(0);
    println!("{}", String::from_utf8_lossy(&out.stdout));
    (out.status.success(), lost, err)
}

#[test]
fn cycles_in_process() {
    let r = leak_cycles(Api::linked(), 200, false).unwrap();
    assert_eq!(r.cycles, 200);
    assert_eq!(r.states, 400);
}

#[test]
fn no_leaks_under_valgrind() {
    if !valgrind_available() {
        eprintln!("valgrind not installed: skipped");
        return;
    }
    let (ok, lost, err) = under_valgrind(&["--cycles", "500"]);
    assert!(ok && lost == 0, "valgrind reports errors or leaks:\n{err}");
    assert!(err.contains("ERROR SUMMARY: 0 errors"), "{err}");
    if let Some(lib) = built_cdylib() {
        let (ok, lost, err) = under_valgrind(&["--cycles", "200", "--lib", &lib]);
        assert!(ok && lost == 0, "valgrind reports errors or leaks through the cdylib:\n{err}");
    }
}

/// An FMU state the master never frees is released when the library goes (unload or exit):
/// nothing is lost (before issue 12 it was reported as definitely lost). That the valgrind
/// check itself can fail is shown by `tests/hardening/reload.rs` (a deliberate leak in the driver).
#[test]
fn an_unfreed_state_is_released_when_the_library_goes() {
    if !valgrind_available() {
        eprintln!("valgrind not installed: skipped");
        return;
    }
    let (ok, lost, err) = under_valgrind(&["--cycles", "3", "--keep-last-state"]);
    assert!(ok && lost == 0, "an FMU state left to the library was lost:\n{err}");
}
