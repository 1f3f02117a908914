//! `cargo xtask wheel`: the Python package `c3p` (crate `python/`, PyO3 + numpy) built by
//! maturin into `target/wheels/c3p-<version>-cp39-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64.whl`,
//! one wheel for every CPython from 3.9 on every x86-64 Linux with glibc 2.17 or later, as the
//! FMU's linux64 binary (pip refuses a `manylinux_2_34` wheel on RHEL 8, Ubuntu 20.04 and most
//! clusters). maturin links through zig (`--zig`: the same `ziglang` wheel as the FMU's linker,
//! pinned in `tests/platforms/requirements.txt`) and its tag and symbol versions are checked as
//! the FMU's are. maturin and ziglang come from PyPI into its own build venv,
//! `target/wheel-venv`, made by this command on first use (a fresh machine needs only python3
//! with venv).
//!
//! [`test_stage`] (a stage of `cargo xtask test`): the wheel installed into `tests/.venv` and
//! its tests (`python/tests/`, against C3P.fmu through fmpy).

use crate::{progress::stage, run};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The maturin of the build venv (PyPI), pinned so that the wheel does not depend on the day.
const MATURIN: &str = "1.16.0";

/// The platform tag of the wheel: glibc 2.17, as the FMU's linux64 binary.
const MANYLINUX: &str = "manylinux2014";

/// The ziglang pin of `tests/platforms/requirements.txt` (one version of zig for FMU and wheel).
fn ziglang_requirement(root: &Path) -> Result<String, String> {
    let req = root.join(crate::platforms::ZIG_REQUIREMENTS);
    let text = std::fs::read_to_string(&req).map_err(|e| format!("cannot read {}: {e}", req.display()))?;
    text.lines()
        .map(str::trim)
        .find(|l| l.starts_with("ziglang=="))
        .map(str::to_string)
        .ok_or_else(|| format!("{} pins no ziglang==", req.display()))
}

/// `target/wheel-venv` with maturin [`MATURIN`] and the pinned ziglang in it; returns its python.
fn build_venv(root: &Path) -> Result<PathBuf, String> {
    let venv = root.join("target/wheel-venv");
    let py = venv.join("bin/python");
    if !py.exists() {
        stage(&format!("creating {} (python3 -m venv)", venv.display()));
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    let have = Command::new(&py).args(["-m", "maturin", "--version"]).output().ok();
    let have = have.filter(|o| o.status.success()).map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let zig = ziglang_requirement(root)?;
    let has_zig = Command::new(&py)
        .args([
            "-c",
            &format!("import importlib.metadata as m, sys; sys.exit(m.version('ziglang') != '{}')", &zig[9..]),
        ])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if have.as_deref() != Some(&format!("maturin {MATURIN}")) || !has_zig {
        stage(&format!("pip install maturin=={MATURIN} {zig} into {}", venv.display()));
        let pip = ["-m", "pip", "install", "--disable-pip-version-check", "-q"];
        run(Command::new(&py).args(pip).arg(format!("maturin=={MATURIN}")).arg(&zig))?;
    }
    Ok(py)
}

/// The platforms a wheel is built for: x86-64 Linux with the workspace's toolchain, and with
/// `--all-platforms` 64-bit ARM Linux with Debian's compiler and `-Zbuild-std` (the route of the
/// FMU's aarch64-linux binary; maturin's zig links it for glibc 2.17 too). The win64 and macOS
/// wheels are not built: see README.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum WheelPlatform {
    X86_64Linux,
    Aarch64Linux,
}

impl WheelPlatform {
    fn arch(self) -> &'static str {
        match self {
            WheelPlatform::X86_64Linux => "x86_64",
            WheelPlatform::Aarch64Linux => "aarch64",
        }
    }
    /// Where its wheel goes: the host's in `target/wheels` (the one `install` takes), the
    /// others in a folder each below it.
    fn out_dir(self, root: &Path) -> PathBuf {
        match self {
            WheelPlatform::X86_64Linux => root.join("target/wheels"),
            WheelPlatform::Aarch64Linux => root.join("target/wheels/aarch64-linux"),
        }
    }
}

/// Builds the x86-64 Linux wheel (release) and returns its path.
pub fn build(root: &Path) -> Result<PathBuf, String> {
    build_for(root, WheelPlatform::X86_64Linux)
}

/// `cargo xtask wheel --all-platforms`: the wheels of every [`WheelPlatform`].
pub fn build_all_platforms(root: &Path) -> Result<Vec<PathBuf>, String> {
    [WheelPlatform::X86_64Linux, WheelPlatform::Aarch64Linux].into_iter().map(|p| build_for(root, p)).collect()
}

fn build_for(root: &Path, platform: WheelPlatform) -> Result<PathBuf, String> {
    let py = build_venv(root)?;
    let out = platform.out_dir(root);
    // Only this build's wheel is left, so there is no doubt which one to install.
    if let Ok(dir) = std::fs::read_dir(&out) {
        for e in dir.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("c3p-") && name.ends_with(".whl") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let arch = platform.arch();
    stage(&format!(
        "maturin build --release --zig --compatibility {MANYLINUX} ({arch} Linux, python/Cargo.toml) -> {}",
        out.display()
    ));
    let mut cmd = Command::new(&py);
    cmd.current_dir(root).args(["-m", "maturin", "build", "--release", "--manifest-path", "python/Cargo.toml"]);
    cmd.args(["--zig", "--compatibility", MANYLINUX]).arg("--out").arg(&out);
    // maturin finds zig as `python3 -m ziglang`: the venv's python first on PATH.
    let mut path = vec![py.parent().expect("venv/bin").to_path_buf()];
    path.extend(std::env::var_os("PATH").map(|p| std::env::split_paths(&p).collect::<Vec<_>>()).unwrap_or_default());
    cmd.env("PATH", std::env::join_paths(path).map_err(|e| e.to_string())?);
    // maturin runs cargo itself; cargo's variables for xtask's own run must not leak into it.
    for (k, _) in std::env::vars() {
        if k.starts_with("CARGO_") && k != "CARGO_HOME" && k != "CARGO_TARGET_DIR" {
            cmd.env_remove(k);
        }
    }
    if platform == WheelPlatform::Aarch64Linux {
        crate::platforms::debian_cross_env(&mut cmd);
        cmd.args(["--target", "aarch64-unknown-linux-gnu", "-Z", "build-std=std,panic_unwind", "--target-dir"]);
        cmd.arg(root.join("target/platforms/wheel-cargo"));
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
    check_manylinux(root, &wheel, arch)?;
    Ok(wheel)
}

/// The wheel is what its name says: tagged manylinux2014 (file name and `WHEEL`), and its
/// extension module needs at most GLIBC_2.17, as the FMU's linux64 binary.
fn check_manylinux(root: &Path, wheel: &Path, arch: &str) -> Result<(), String> {
    use std::io::Read;
    // maturin writes both names of the glibc-2.17 platform (PEP 600 and PEP 599), in its order.
    let tags = [format!("manylinux2014_{arch}"), format!("manylinux_2_17_{arch}")];
    let name = wheel.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let platform = name.strip_suffix(".whl").and_then(|n| n.rsplit('-').next()).unwrap_or_default();
    let mut found: Vec<String> = platform.split('.').map(str::to_string).collect();
    found.sort();
    if found != tags {
        return Err(format!("{name} is tagged {platform}, expected {}", tags.join(".")));
    }
    let tag = platform;
    let file = std::fs::File::open(wheel).map_err(|e| format!("cannot open {}: {e}", wheel.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{name}: {e}"))?;
    let mut read = |pick: &dyn Fn(&str) -> bool| -> Result<(String, Vec<u8>), String> {
        let entry = zip
            .file_names()
            .filter_map(Result::ok)
            .find(|n| pick(n))
            .map(|n| n.into_owned())
            .ok_or_else(|| format!("{name} has no such entry"))?;
        let mut bytes = Vec::new();
        zip.by_name(&entry).and_then(|mut f| Ok(f.read_to_end(&mut bytes)?)).map_err(|e| format!("{entry}: {e}"))?;
        Ok((entry, bytes))
    };
    let (_, wheel_meta) = read(&|n| n.ends_with(".dist-info/WHEEL"))?;
    let wheel_meta = String::from_utf8_lossy(&wheel_meta);
    for t in tags {
        if !wheel_meta.lines().any(|l| l.trim() == format!("Tag: cp39-abi3-{t}")) {
            return Err(format!("{name}: WHEEL has no `Tag: cp39-abi3-{t}`:\n{wheel_meta}"));
        }
    }
    let (entry, so) = read(&|n| n.starts_with("c3p/_native") && n.ends_with(".so"))?;
    let unpacked = root.join("target/wheels/unpacked").join(arch).join("_native.so");
    std::fs::create_dir_all(unpacked.parent().expect("target/wheels/unpacked")).map_err(|e| e.to_string())?;
    std::fs::write(&unpacked, so).map_err(|e| format!("cannot write {}: {e}", unpacked.display()))?;
    let glibc = crate::platforms::max_glibc(&unpacked)?.unwrap_or((0, 0));
    if glibc > (2, 17) {
        return Err(format!("{name}: {entry} needs GLIBC_{}.{}, more than the 2.17 of {MANYLINUX}", glibc.0, glibc.1));
    }
    println!("    {name}: tagged {tag}, {entry} needs at most GLIBC_{}.{}", glibc.0, glibc.1);
    Ok(())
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
