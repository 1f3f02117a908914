//! The platform stage of `cargo xtask test` (and `cargo xtask platforms`): the shipped binaries'
//! glibc baseline and DLL imports, the Rust tests of `fmu/` and `generated/` on both foreign
//! targets, and the scenarios through the C master on every platform, bit-identical to linux64.

use super::build::cross_cargo;
use super::inspect::check_shipped;
use super::master::{build_master, plan_text, run_master, scenarios};
use super::runners::{self, missing_runners, prepare_wine, wine_env};
use super::{missing_tools, stage, Binary, Platform, PLATFORM_PACKAGES};
use std::path::Path;
use std::time::Instant;

/// Runs the unit and integration tests of fmu/ and generated/ on a foreign target.
fn cross_unit_tests(root: &Path, p: Platform) -> Result<(), String> {
    let runner = runners::prefix(p).join(" ");
    stage(&format!("cargo test -p c3p-fmu -p c3p-generated --target {} (runner: {runner})", p.triple()));
    let (mut cmd, _) = cross_cargo(root, p, "test");
    cmd.args(["-p", "c3p-fmu", "-p", "c3p-generated", "--lib", "--tests"])
        .env(format!("CARGO_TARGET_{}_RUNNER", p.env_triple()), &runner);
    if p == Platform::Win64 {
        wine_env(&mut cmd, root);
        // generated/tests/sin_cos.rs measures the generated kernel against `f64::sin_cos`, which
        // on windows-gnu is mingw-w64's x87 sincos/msvcrt's sin: off by up to ~1e15 ulp near
        // multiples of pi/2 (and LLVM folds constant calls with the host's libm instead). The
        // reference, not the kernel, fails there; the kernel's bits are checked on win64 by the
        // master runs below (bit-identical to linux64).
        cmd.args(["--", "--skip", "within_one_ulp_of_libm", "--skip", "exact_points_lanes_and_fallback"]);
    }
    crate::run(&mut cmd)
}

/// The platform stage of `cargo xtask test`. `binaries` are the ones packaged into C3P.fmu.
/// Returns Ok with a "skipped" note when the tools are missing outside CI; in CI (CI set) a
/// missing tool is an error, since `cargo xtask test` installs them first (setup.rs).
pub fn test_stage(root: &Path, binaries: &[Binary], guid: &str) -> Result<(), String> {
    let t0 = Instant::now();
    let mut miss = missing_tools();
    miss.extend(missing_runners());
    if !miss.is_empty() || binaries.len() < 3 {
        let msg = format!(
            "platform tests (win64 under wine, aarch64-linux under qemu) SKIPPED: missing {}; \
             install with: apt-get install {}",
            miss.join(", "),
            PLATFORM_PACKAGES.join(" ")
        );
        if std::env::var_os("CI").is_some() {
            return Err(msg);
        }
        stage(&msg);
        return Ok(());
    }
    stage("platform tests: win64 under wine64, aarch64-linux under qemu-aarch64, against linux64");
    let stub = prepare_wine(root)?;

    // Binaries as shipped: linux glibc baseline, DLL imports within Windows 10.
    check_shipped(binaries)?;

    // The Rust tests of fmu/ and generated/ on both foreign targets.
    cross_unit_tests(root, Platform::Win64)?;
    cross_unit_tests(root, Platform::Aarch64Linux)?;

    // The same scenarios through a C master on each platform: bit-identical outputs.
    let work = root.join("target/platforms/runs");
    std::fs::create_dir_all(&work).map_err(|e| e.to_string())?;
    let mut masters = Vec::new();
    for b in binaries {
        masters.push(build_master(root, b.platform)?);
    }
    // The win64 master loads C3P.dll, which imports bcryptprimitives.dll: the stub sits beside it.
    std::fs::copy(&stub, root.join("target/platforms/master/win64/bcryptprimitives.dll")).map_err(|e| e.to_string())?;
    let mut passed = 0;
    let mut failed = 0;
    for s in scenarios() {
        let plan = work.join(format!("{}.plan", s.name));
        std::fs::write(&plan, plan_text(&s)?).map_err(|e| e.to_string())?;
        let mut reference: Option<String> = None;
        for (b, m) in binaries.iter().zip(&masters) {
            let t = Instant::now();
            let out = run_master(root, b.platform, m, &b.path, guid, &plan)?;
            let _ = std::fs::write(work.join(format!("{}.{}.out", s.name, b.platform.fmi_dir())), &out);
            let lines = out.lines().count();
            let vals = out.lines().next().map(|l| l.split_whitespace().count() - 1).unwrap_or(0);
            if lines != s.steps as usize + 1 {
                return Err(format!(
                    "{} on {}: {lines} lines of output, expected {}",
                    s.name,
                    b.platform.fmi_dir(),
                    s.steps + 1
                ));
            }
            match &reference {
                None => {
                    println!(
                        "    {:<6} {:<14} {lines} communication points x {vals} outputs ({:.1} s)",
                        s.name,
                        b.platform.fmi_dir(),
                        t.elapsed().as_secs_f64()
                    );
                    reference = Some(out);
                }
                Some(r) => {
                    let first_diff = r.lines().zip(out.lines()).position(|(a, c)| a != c);
                    match first_diff {
                        None => {
                            passed += 1;
                            println!(
                                "    {:<6} {:<14} bit-identical to linux64 ({:.1} s)",
                                s.name,
                                b.platform.fmi_dir(),
                                t.elapsed().as_secs_f64()
                            );
                        }
                        Some(k) => {
                            failed += 1;
                            println!(
                                "    {:<6} {:<14} DIFFERS from linux64 from communication point {k} on \
                                 (target/platforms/runs/{}.*.out)",
                                s.name,
                                b.platform.fmi_dir(),
                                s.name
                            );
                        }
                    }
                }
            }
        }
    }
    println!("platforms: {passed} passed, {failed} failed");
    println!("    (platform stage {:.0} s)", t0.elapsed().as_secs_f64());
    if failed > 0 {
        return Err(format!("{failed} foreign-platform runs differ from linux64"));
    }
    Ok(())
}
