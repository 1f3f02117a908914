//! `cargo xtask wheel`: the Python package `c3p` (crate `python/`, PyO3 + numpy) built by
//! maturin into `target/wheels/c3p-<version>-cp39-abi3-<platform>.whl`, one wheel for every
//! CPython from 3.9. maturin comes from PyPI into its own build venv, `target/wheel-venv`,
//! made by this command on first use (a fresh machine needs only python3 with venv).
//!
//! [`test_stage`] (a stage of `cargo xtask test`): the wheel installed into `tests/.venv` and
//! its tests (`python/tests/`, against C3P.fmu through fmpy).

use crate::{progress::stage, run};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The maturin of the build venv (PyPI), pinned so that the wheel does not depend on the day.
const MATURIN: &str = "1.16.0";

/// `target/wheel-venv` with maturin [`MATURIN`] in it; returns its python.
fn build_venv(root: &Path) -> Result<PathBuf, String> {
    let venv = root.join("target/wheel-venv");
    let py = venv.join("bin/python");
    if !py.exists() {
        stage(&format!("creating {} (python3 -m venv)", venv.display()));
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    let have = Command::new(&py).args(["-m", "maturin", "--version"]).output().ok();
    let have = have.filter(|o| o.status.success()).map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    if have.as_deref() != Some(&format!("maturin {MATURIN}")) {
        stage(&format!("pip install maturin=={MATURIN} into {}", venv.display()));
        let pip = ["-m", "pip", "install", "--disable-pip-version-check", "-q"];
        run(Command::new(&py).args(pip).arg(format!("maturin=={MATURIN}")))?;
    }
    Ok(py)
}

/// Builds the wheel (release) and returns its path.
pub fn build(root: &Path) -> Result<PathBuf, String> {
    let py = build_venv(root)?;
    let out = root.join("target/wheels");
    // Only this build's wheel is left, so there is no doubt which one to install.
    if let Ok(dir) = std::fs::read_dir(&out) {
        for e in dir.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("c3p-") && name.ends_with(".whl") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    stage("maturin build --release (python/Cargo.toml) -> target/wheels");
    let mut cmd = Command::new(&py);
    cmd.current_dir(root).args(["-m", "maturin", "build", "--release", "--manifest-path", "python/Cargo.toml"]);
    cmd.arg("--out").arg(&out);
    // maturin runs cargo itself; cargo's variables for xtask's own run must not leak into it.
    for (k, _) in std::env::vars() {
        if k.starts_with("CARGO_") && k != "CARGO_HOME" && k != "CARGO_TARGET_DIR" {
            cmd.env_remove(k);
        }
    }
    run(&mut cmd)?;
    let wheel = std::fs::read_dir(&out)
        .map_err(|e| format!("cannot read {}: {e}", out.display()))?
        .flatten()
        .map(|e| e.path())
        .find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("c3p-")))
        .ok_or_else(|| format!("maturin wrote no c3p-*.whl into {}", out.display()))?;
    let size = std::fs::metadata(&wheel).map(|m| m.len()).unwrap_or(0);
    println!("    {} ({} KiB)", wheel.display(), size / 1024);
    Ok(wheel)
}

/// Builds the wheel and installs it into the venv of `py` (tests/.venv).
pub fn install(root: &Path, py: &Path) -> Result<(), String> {
    let wheel = build(root)?;
    stage("pip install the c3p wheel into tests/.venv");
    let pip = ["-m", "pip", "install", "--disable-pip-version-check", "-q", "--force-reinstall", "--no-deps"];
    run(Command::new(py).args(pip).arg(&wheel))
}

/// Builds the wheel, installs it into the suite's venv (`py`) and runs `python/tests` on `fmu`.
pub fn test_stage(root: &Path, py: &Path, fmu: &Path) -> Result<(), String> {
    install(root, py)?;
    stage("python -m pytest python/tests -q (the c3p package against C3P.fmu)");
    run(Command::new(py).current_dir(root).args(["-m", "pytest", "python/tests", "-q"]).env("C3P_FMU", fmu))
}

/// `cargo xtask wheel --test`: only [`test_stage`], on `tests/.venv` and the FMU of `cargo xtask
/// fmu` (or `$C3P_FMU`).
pub fn task_test(root: &Path) -> Result<(), String> {
    let py = root.join("tests/.venv/bin/python");
    if !py.exists() {
        return Err(format!("{} missing: `cargo xtask test` makes it", py.display()));
    }
    let fmu = std::env::var_os("C3P_FMU").map(PathBuf::from).unwrap_or_else(|| root.join("target/fmu/C3P.fmu"));
    if !fmu.is_file() {
        return Err(format!("{} missing: build it with `cargo xtask fmu` (or set $C3P_FMU)", fmu.display()));
    }
    test_stage(root, &py, &fmu)?;
    crate::progress::summary("cargo xtask wheel --test: the c3p package passes");
    Ok(())
}
