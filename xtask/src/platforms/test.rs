//! The platform stage of `cargo xtask test` (and `cargo xtask platforms`): the shipped binaries'
//! glibc baseline and DLL imports, the Rust tests of `fmu/` and `generated/` on both foreign
//! targets, C3P.fmu and C3P3.fmu as packaged, and the scenarios through the C master on every
//! platform: through the fmi2 functions bit-identical to linux64, and through the fmi3 functions
//! (C3P3.fmu's copy of the binary) bit-identical to the fmi2 run on the same platform; the
//! macOS dylibs as packaged checked statically (Mach-O contract, code signature, and broken
//! copies that must be refused), since nothing runs them here.

use super::build::cross_cargo;
use super::darwin::DarwinArch;
use super::faults::check_broken_copies;
use super::inspect::check_shipped;
use super::inspect::elf_exports;
use super::macho::{check_dylib, describe};
use super::master::{build_master, first_difference3, plans, run_master, scenarios, Plans, Scenario};
use super::packaged::{unpack, validate3, Packaged, PackagedDarwin};
use super::runners::{self, missing_runners, prepare_wine, wine_env};
use super::{missing_tools, stage, Platform, PLATFORM_PACKAGES};
use crate::model::Model;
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

/// The platform stage of `cargo xtask test`: `built` are the FMUs of both models as packaged
/// (their binaries, and the identity their descriptions carry). Returns Ok with a "skipped" note
/// when the tools are missing outside CI; in CI (CI set) a missing tool is an error, since
/// `cargo xtask test` installs them first (setup.rs).
pub fn test_stage(root: &Path, built: &[crate::Built]) -> Result<(), String> {
    let t0 = Instant::now();
    let mut miss = missing_tools();
    miss.extend(missing_runners());
    if !miss.is_empty() || built.iter().any(|b| b.binaries.len() < 3 || b.darwin.is_none()) {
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
    for b in built {
        check_shipped(&b.binaries)?;
    }
    let mut tally = Tally::default();

    // Both models' FMUs as packaged; their darwin dylibs checked statically first (fast, and
    // nothing here runs them).
    let mut packaged = Vec::new();
    for b in built {
        let [name2, name3] = b.model.fmu_names();
        stage(&format!("{name2} and {name3} as packaged: the binaries, the darwin dylibs' Mach-O checks"));
        let (runnable, darwin) = unpack(root, b.model, &b.binaries, b.darwin.as_ref())?;
        let darwin = darwin.ok_or_else(|| format!("{name2} was built without the darwin dylibs"))?;
        check_packaged_darwin(b, &darwin, &mut tally)?;
        packaged.push(runnable);
    }

    // The Rust tests of fmu/ and generated/ on both foreign targets: the FMI layer, which both
    // models share (the slip model's bits are compared by the master runs below).
    cross_unit_tests(root, Platform::Win64)?;
    cross_unit_tests(root, Platform::Aarch64Linux)?;

    // The same scenarios through the C master on each platform, FMI 2.0 and FMI 3.0.
    let work = root.join("target/platforms/runs");
    std::fs::create_dir_all(&work).map_err(|e| e.to_string())?;
    let mut masters = Vec::new();
    for b in &built[0].binaries {
        masters.push(build_master(root, b.platform)?);
    }
    // The win64 master loads C3P.dll, which imports bcryptprimitives.dll: the stub sits beside it.
    std::fs::copy(&stub, root.join("target/platforms/master/win64/bcryptprimitives.dll")).map_err(|e| e.to_string())?;
    for (b, packaged) in built.iter().zip(&packaged) {
        run_model(root, b, packaged, &masters, &work, &mut tally)?;
    }
    println!("platforms: {} passed, {} failed", tally.passed, tally.failed);
    println!("    (platform stage {:.0} s)", t0.elapsed().as_secs_f64());
    if tally.failed > 0 {
        return Err(format!(
            "{} runs differ (foreign FMI 2.0 from linux64, or FMI 3.0 from FMI 2.0; target/platforms/runs/)",
            tally.failed
        ));
    }
    Ok(())
}

/// The plans use the value references of C3P.fmu's table; the slip model's table starts with
/// the same rows (its own are appended), which its description must show for every variable a
/// plan names.
fn check_plan_rows(b: &crate::Built, plans: &Plans, s: &Scenario) -> Result<(), String> {
    let dir = b.fmu.with_file_name("descriptions").join(b.model.identifier());
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
    let table = c3p_fmu::variables::table();
    for name in plans.outputs.iter().map(String::as_str).chain(s.names()) {
        let vr = table.iter().find(|v| v.name == name).map(|v| v.vr).ok_or_else(|| format!("no variable {name}"))?;
        if !xml.contains(&format!("name=\"{name}\" valueReference=\"{vr}\"")) {
            return Err(format!("{}: {name} is not value reference {vr} as in C3P.fmu", b.model.identifier()));
        }
    }
    Ok(())
}

/// The scenarios through the master on every platform for one model's FMUs.
fn run_model(
    root: &Path,
    b: &crate::Built,
    packaged: &[Packaged],
    masters: &[Vec<String>],
    work: &Path,
    tally: &mut Tally,
) -> Result<(), String> {
    let id = b.model.identifier();
    let [name2, name3] = b.model.fmu_names();
    stage(&format!("{name2} and {name3}: the scenarios through tests/platforms/fmi_master.c, FMI 2.0 and 3.0"));
    validate3(root, b.model)?;
    let (guid, token) = (b.guid.as_str(), b.token.as_str());
    for s in scenarios() {
        let plans = plans(&s)?;
        check_plan_rows(b, &plans, &s)?;
        let (plan2, plan3) = (work.join(format!("{}.fmi2.plan", s.name)), work.join(format!("{}.fmi3.plan", s.name)));
        std::fs::write(&plan2, &plans.fmi2).map_err(|e| e.to_string())?;
        std::fs::write(&plan3, &plans.fmi3).map_err(|e| e.to_string())?;
        let shared = plans.columns.iter().flatten().count();
        let mut reference: Option<String> = None;
        for ((bin, m), lib) in b.binaries.iter().zip(masters).zip(packaged) {
            let p = bin.platform;
            let run = |version: u8, lib: &Path, id_: &str, plan: &Path| -> Result<(String, f64), String> {
                let t = Instant::now();
                let out = run_master(root, p, m, version, lib, id_, plan)?;
                let _ = std::fs::write(work.join(format!("{id}.{}.fmi{version}.{}.out", s.name, p.fmi_dir())), &out);
                let lines = out.lines().count();
                if lines != s.steps as usize + 1 {
                    return Err(format!(
                        "{id} {} FMI {version} on {}: {lines} lines of output, expected {}",
                        s.name,
                        p.fmi_dir(),
                        s.steps + 1
                    ));
                }
                Ok((out, t.elapsed().as_secs_f64()))
            };
            let label = |v: &str, dir: &str| format!("    {id:<7} {:<6} {v} {dir:<14}", s.name);
            let (out2, dt) = run(2, &lib.fmi2, guid, &plan2)?;
            match &reference {
                None => println!(
                    "{} {} communication points x {} outputs ({dt:.1} s)",
                    label("fmi2", p.fmi_dir()),
                    s.steps + 1,
                    plans.outputs.len()
                ),
                Some(r) => tally.report(
                    label("fmi2", p.fmi_dir()),
                    "linux64",
                    r.lines().zip(out2.lines()).position(|(a, c)| a != c),
                    dt,
                ),
            }
            let (out3, dt) = run(3, &lib.fmi3, token, &plan3)?;
            tally.report(
                label("fmi3", p.fmi3_dir()),
                &format!("fmi2 on {} in {shared} of {} outputs", p.fmi_dir(), plans.outputs.len()),
                first_difference3(&out2, &out3, &plans.columns),
                dt,
            );
            reference.get_or_insert(out2);
        }
        for (name, c) in plans.outputs.iter().zip(&plans.columns) {
            if c.is_none() {
                println!("    ({name} has no FMI 3.0 variable of its own, see variables3::AXES: not compared)");
            }
        }
    }
    Ok(())
}

/// The darwin dylibs as packaged, statically (they are not run here): the universal file of
/// FMI 2.0 and the slices of FMI 3.0 against the Mach-O contract ([`check_dylib`]), and for
/// C3P.fmu the broken copies that the checks must refuse ([`check_broken_copies`]).
fn check_packaged_darwin(b: &crate::Built, d: &PackagedDarwin, tally: &mut Tally) -> Result<(), String> {
    let exports = elf_exports(&b.binaries[0].path)?;
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let id = b.model.identifier();
    let universal = read(&d.universal)?;
    let zip_path = format!("binaries/darwin64/{id}.dylib");
    let reports = check_dylib(&universal, &DarwinArch::ALL, &exports).map_err(|e| format!("{zip_path}: {e}"))?;
    for line in describe(&zip_path, &reports) {
        println!("    {line}");
    }
    tally.passed += 1;
    for (arch, path) in &d.slices {
        let zip_path3 = format!("binaries/{}/{id}.dylib", arch.fmi3_dir());
        check_dylib(&read(path)?, &[*arch], &exports).map_err(|e| format!("{zip_path3}: {e}"))?;
        println!("    {zip_path3}: the {} slice passes the same checks", arch.name());
        tally.passed += 1;
    }
    if b.model == Model::NoSlip {
        for line in check_broken_copies(&universal, &exports)? {
            println!("    broken copy of {zip_path}: {line}");
            tally.passed += 1;
        }
    }
    Ok(())
}

/// The comparisons of the master runs.
#[derive(Default)]
struct Tally {
    passed: usize,
    failed: usize,
}

impl Tally {
    /// One line for a run compared with `against`: `first_diff` is the first communication
    /// point where they differ.
    fn report(&mut self, label: String, against: &str, first_diff: Option<usize>, seconds: f64) {
        match first_diff {
            None => {
                self.passed += 1;
                println!("{label} bit-identical to {against} ({seconds:.1} s)");
            }
            Some(k) => {
                self.failed += 1;
                println!("{label} DIFFERS from {against} from communication point {k} on (target/platforms/runs/)");
            }
        }
    }
}
