//! Item 1, no leak per dlopen/dlclose: the resident set over 500 reloads, and valgrind across
//! dlclose.

use super::common::text;
use c3p_loader::built_cdylib;
use std::process::Command;

fn valgrind_available() -> bool {
    Command::new("valgrind").arg("--version").output().map(|o| o.status.success()).unwrap_or(false)
}

fn reload(args: &[&str], valgrind: bool) -> (String, String) {
    let exe = env!("CARGO_BIN_EXE_reload_cycles");
    let out = if valgrind {
        Command::new("valgrind").args(["--leak-check=full", exe]).args(args).output()
    } else {
        Command::new(exe).args(args).output()
    }
    .expect("run reload_cycles");
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "reload_cycles failed:\n{o}\n{e}");
    (o, e)
}

/// 500 load / instantiate / step / free / unload cycles: the resident set stays flat (before:
/// +50 KB per cycle, 22 MB over these 450 cycles).
#[test]
fn reloading_the_library_500_times_keeps_memory_flat() {
    let Some(lib) = built_cdylib() else {
        panic!("the cdylib libc3p_fmu.so is not built next to the test binary");
    };
    let (o, _) = reload(&["--cycles", "500", "--lib", &lib], false);
    let field =
        |k: &str| -> i64 { o.split(k).nth(1).and_then(|r| r.split_whitespace().next()).unwrap().parse().unwrap() };
    let (first, last) = (field("first="), field("last="));
    println!("{o}");
    assert!(last - first < 2048, "RSS grew by {} KB over 450 reloads: {o}", last - first);
}

/// Under valgrind no block is lost across dlclose; the driver's deliberate 4096-byte leak is
/// the only one reported (so the check can fail). Before: about 47 KB lost per cycle.
#[test]
fn reloading_under_valgrind_loses_nothing_but_the_probe() {
    if !valgrind_available() {
        eprintln!("valgrind not installed: skipped");
        return;
    }
    let lib = built_cdylib().expect("cdylib");
    // Without debug info valgrind loads the library about twice as fast.
    let stripped = std::env::temp_dir().join(format!("c3p-reload-{}.so", std::process::id()));
    std::fs::copy(&lib, &stripped).unwrap();
    let _ = Command::new("strip").arg("--strip-debug").arg(&stripped).status();
    let (_, e) = reload(&["--cycles", "20", "--lib", stripped.to_str().unwrap(), "--leak-probe"], true);
    let _ = std::fs::remove_file(&stripped);
    let lost = e.lines().find_map(|l| l.split("definitely lost:").nth(1)).map(|r| r.trim().to_string());
    assert_eq!(lost.as_deref(), Some("4,096 bytes in 1 blocks"), "{e}");
    // the probe is the one error (a leak counts as one with --leak-check=full)
    assert!(e.contains("ERROR SUMMARY: 1 errors from 1 contexts"), "{e}");
}
