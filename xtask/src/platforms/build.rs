//! The builds of the three binaries: linux64 with the workspace toolchain (zig-linked for glibc
//! 2.17 when the venv of `tests/platforms/requirements.txt` is there), win64 and aarch64-linux
//! with Debian's compiler and `-Zbuild-std`; each checked against the package contract
//! ([`super::inspect`]) as it is built.

use super::darwin::{build_darwin, DarwinBinaries};
use super::inspect::{check_binary_file, max_glibc};
use super::macho::check_darwin_files;
use super::{
    missing_tools, stage, which, Binary, Platform, DEB_CARGO, DEB_RUSTC, DEB_RUSTDOC, PLATFORM_PACKAGES,
    ZIG_REQUIREMENTS,
};
use crate::model::Model;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

fn venv_bin(root: &Path) -> PathBuf {
    root.join("target/platforms/venv/bin")
}

/// `cargo-zigbuild`, from PATH or from `target/platforms/venv` (with its python for ziglang).
pub(super) fn zigbuild(root: &Path) -> Option<PathBuf> {
    let local = venv_bin(root).join("cargo-zigbuild");
    if local.is_file() {
        return Some(local);
    }
    which("cargo-zigbuild")
}

/// PATH with the venv's bin first, so that cargo-zigbuild finds `python3 -m ziglang`.
pub(super) fn path_with_venv(root: &Path) -> std::ffi::OsString {
    let mut dirs = vec![venv_bin(root)];
    if let Some(p) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(dirs).expect("PATH entries without separators")
}

/// Creates (or updates) `target/platforms/venv` with cargo-zigbuild and ziglang from PyPI.
pub fn ensure_zig_venv(root: &Path) -> Result<(), String> {
    let venv = root.join("target/platforms/venv");
    let req = root.join(ZIG_REQUIREMENTS);
    let want = std::fs::read(&req).map_err(|e| format!("cannot read {}: {e}", req.display()))?;
    let stamp = venv.join(".requirements");
    if venv_bin(root).join("cargo-zigbuild").is_file() && std::fs::read(&stamp).ok().as_deref() == Some(&want[..]) {
        return Ok(());
    }
    if !venv_bin(root).join("python").exists() {
        stage("creating target/platforms/venv for the glibc-2.17 linker (python3 -m venv)");
        crate::run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    stage(&format!("pip install -r {ZIG_REQUIREMENTS} (cargo-zigbuild, ziglang)"));
    crate::run(
        Command::new(venv_bin(root).join("python"))
            .args(["-m", "pip", "install", "--disable-pip-version-check", "-q", "-r"])
            .arg(&req),
    )?;
    let _ = std::fs::write(&stamp, &want);
    Ok(())
}

/// Runs a cargo build whose JSON messages go to stdout, and returns the artifact ending in
/// `suffix`.
pub fn cargo_artifact(cmd: &mut Command, suffix: &str) -> Result<PathBuf, String> {
    Ok(cargo_artifacts(cmd, &[suffix])?.remove(0))
}

/// [`cargo_artifact`] for several artifacts of one build, in the order of `suffixes`.
pub fn cargo_artifacts(cmd: &mut Command, suffixes: &[&str]) -> Result<Vec<PathBuf>, String> {
    let shown = format!("{cmd:?}");
    let out = cmd.stderr(Stdio::inherit()).output().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{shown} failed ({})", out.status));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let pieces: Vec<&str> =
        text.lines().filter(|l| l.contains("\"compiler-artifact\"")).flat_map(|l| l.split('"')).collect();
    suffixes
        .iter()
        .map(|s| {
            let found = pieces.iter().find(|p| p.ends_with(s));
            found.map(PathBuf::from).ok_or_else(|| format!("cargo did not report a {s} artifact"))
        })
        .collect()
}

/// The linux64 binary of `model`: zig-linked for glibc 2.17 when cargo-zigbuild is there, else
/// the host linker (with a note). Workspace toolchain, `<target>/x86_64-unknown-linux-gnu/release`
/// (the slip model's library: package c3p-fmu-slip). With it the example of the same build that
/// writes what is packaged beside the binary, from its variable table.
pub fn build_linux64(root: &Path, model: Model) -> Result<(Binary, PathBuf), String> {
    let t0 = Instant::now();
    let (package, example) = (model.package(), model.descriptions_example());
    let args = ["--release", "-p", package, "--lib", "--example", example, "--message-format=json-render-diagnostics"];
    let (lib, exe) = (format!("/lib{}.so", model.lib_name()), format!("/examples/{example}"));
    let suffixes = [lib.as_str(), exe.as_str()];
    let id = model.identifier();
    let (paths, route) = match zigbuild(root) {
        Some(zb) => {
            stage(&format!(
                "building linux64 {id} (cargo zigbuild --target x86_64-unknown-linux-gnu.2.17: glibc 2.17 baseline)"
            ));
            let mut cmd = Command::new(zb);
            cmd.current_dir(root)
                .arg("zigbuild")
                .args(args)
                .args(["--target", "x86_64-unknown-linux-gnu.2.17"])
                .env("PATH", path_with_venv(root));
            (cargo_artifacts(&mut cmd, &suffixes)?, "workspace rustc, zig linker (glibc 2.17 stubs)".to_string())
        }
        None => {
            stage(&format!("building linux64 {id} (cargo build --release -p {package})"));
            println!(
                "    note: cargo-zigbuild not found (neither on PATH nor in target/platforms/venv), so the \
                 linux64 binary is linked against this machine's glibc and will not load on older ones; \
                 `cargo xtask fmu --all-platforms` or `cargo xtask test` sets up the glibc-2.17 linker"
            );
            let mut cmd = Command::new(crate::cargo());
            cmd.current_dir(root).arg("build").args(args);
            (cargo_artifacts(&mut cmd, &suffixes)?, "workspace rustc, host linker (host glibc)".to_string())
        }
    };
    let binary = Binary {
        platform: Platform::Linux64,
        model,
        path: paths[0].clone(),
        route,
        seconds: t0.elapsed().as_secs_f64(),
    };
    Ok((binary, paths[1].clone()))
}

/// The environment of Debian's compiler for a `-Zbuild-std` build run by another tool (maturin).
pub fn debian_cross_env(cmd: &mut Command) {
    cmd.env("CARGO", DEB_CARGO)
        .env("RUSTC", DEB_RUSTC)
        .env("RUSTDOC", DEB_RUSTDOC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env_remove("RUSTUP_TOOLCHAIN");
}

/// Debian's compiler with -Zbuild-std for `p` (win64 or aarch64-linux), in `target/platforms`.
pub(super) fn cross_cargo(root: &Path, p: Platform, subcommand: &str) -> (Command, String) {
    let zb = if p == Platform::Aarch64Linux { zigbuild(root) } else { None };
    let mut cmd;
    let route;
    let target;
    if let Some(zb) = zb {
        cmd = Command::new(zb);
        cmd.arg(if subcommand == "build" { "zigbuild" } else { subcommand });
        cmd.env("PATH", path_with_venv(root)).env("CARGO", DEB_CARGO);
        target = format!("{}.2.17", p.triple());
        route = "Debian rustc-web + -Zbuild-std, zig linker (glibc 2.17 stubs)".to_string();
    } else {
        cmd = Command::new(DEB_CARGO);
        cmd.arg(subcommand);
        let linker = if p == Platform::Win64 { "x86_64-w64-mingw32-gcc" } else { "aarch64-linux-gnu-gcc" };
        cmd.env(format!("CARGO_TARGET_{}_LINKER", p.env_triple()), linker);
        target = p.triple().to_string();
        route = format!("Debian rustc-web + -Zbuild-std, {linker}");
    }
    cmd.current_dir(root)
        .env("RUSTC", DEB_RUSTC)
        .env("RUSTDOC", DEB_RUSTDOC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env_remove("RUSTUP_TOOLCHAIN")
        .args(["--release", "--target", &target, "-Zbuild-std=std,panic_unwind"])
        .arg("--target-dir")
        .arg(root.join("target/platforms/cargo"));
    (cmd, route)
}

pub fn build_cross(root: &Path, p: Platform, model: Model) -> Result<Binary, String> {
    let t0 = Instant::now();
    let id = model.identifier();
    stage(&format!("building {} {id} ({}, Debian rustc-web with -Zbuild-std)", p.fmi_dir(), p.triple()));
    let (mut cmd, route) = cross_cargo(root, p, "build");
    cmd.args(["-p", model.package(), "--lib", "--message-format=json-render-diagnostics"]);
    let path = cargo_artifact(&mut cmd, &p.artifact_suffix(model))?;
    Ok(Binary { platform: p, model, path, route, seconds: t0.elapsed().as_secs_f64() })
}

/// What `cargo xtask fmu` builds of one model: the ELF/PE binaries (linux64 first), the darwin
/// dylibs (with `--all-platforms`), and the `descriptions` example of the linux64 build.
pub struct ModelBuild {
    pub binaries: Vec<Binary>,
    pub darwin: Option<DarwinBinaries>,
    pub descriptions: PathBuf,
}

/// Builds the binaries of `model`'s FMUs: linux64 always; win64, aarch64-linux and the two
/// darwin slices (merged into the universal darwin64 file) with `all`; each checked as built.
pub fn build_all(root: &Path, all: bool, model: Model) -> Result<ModelBuild, String> {
    if all {
        let miss = missing_tools();
        if !miss.is_empty() {
            return Err(format!(
                "--all-platforms needs: {} (apt-get install {})",
                miss.join(", "),
                PLATFORM_PACKAGES.join(" ")
            ));
        }
        ensure_zig_venv(root)?;
    }
    let (linux64, descriptions) = build_linux64(root, model)?;
    let mut binaries = vec![linux64];
    let mut darwin = None;
    if all {
        binaries.push(build_cross(root, Platform::Win64, model)?);
        binaries.push(build_cross(root, Platform::Aarch64Linux, model)?);
        darwin = Some(build_darwin(root, model)?);
    }
    for b in &binaries {
        check_binary_file(b)?;
    }
    if let Some(d) = &darwin {
        check_darwin_files(d, &binaries[0].path)?;
    }
    Ok(ModelBuild { binaries, darwin, descriptions })
}

/// One summary line per binary for `cargo xtask fmu`.
pub fn describe(b: &Binary) -> String {
    let size = std::fs::metadata(&b.path).map(|m| m.len()).unwrap_or(0);
    let glibc = match b.platform {
        Platform::Win64 => String::new(),
        _ => match max_glibc(&b.path) {
            Ok(Some((a, c))) => format!(", needs GLIBC_{a}.{c}"),
            _ => String::new(),
        },
    };
    format!("{:<32} {} bytes ({} KiB){glibc}, {:.1} s, {}", b.zip_path(), size, size / 1024, b.seconds, b.route)
}
