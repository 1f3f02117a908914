//! The macOS binaries of the FMUs: one dylib per architecture (`x86_64-apple-darwin`,
//! `aarch64-apple-darwin`), each built once per model, shipped as they are under the FMI 3.0
//! tuples `x86_64-darwin` and `aarch64-darwin`, and merged into one universal (fat) file for
//! FMI 2.0's `darwin64`, as Reference-FMUs ship it.
//!
//! Route: Debian's `rustc-web` with `-Zbuild-std` (as for win64 and aarch64-linux; no rustup
//! target can be fetched here), linked by Debian's LLVM linker `ld64.lld` (package `lld-19`)
//! called directly (rustc's linker flavor `darwin-lld`), against the stub `libSystem.tbd` that
//! the `ziglang` wheel of `target/platforms/venv` carries (copied into a minimal SDK under
//! `target/platforms/darwin-sdk`, with `libc.tbd`/`libm.tbd` as the links to it that Apple's SDK
//! has). Not zig as the linker, although cargo-zigbuild can drive it: zig's Mach-O linker
//! refuses `-exported_symbols_list`, cargo-zigbuild drops it, and the dylib then exports every
//! Rust symbol of std beside the FMI functions. ld64.lld honours the list and `-dead_strip`,
//! and signs arm64 output ad hoc itself, as Apple's ld does ([`super::codesign`] checks the page
//! hashes): no signing code of our own. `CARGO_PROFILE_RELEASE_STRIP=false`, since rustc would
//! run the host's `strip`, which does not read Mach-O (and stripping after the linker signed
//! would break the signature). The install name is `@rpath/<id>.dylib`, not the build path.
//! The deployment target is the oldest the compiler supports for each architecture (`rustc
//! --print deployment-target`): macOS 10.12 on x86_64, 11.0 on arm64 (the first for Apple
//! silicon), as `MACOSX_DEPLOYMENT_TARGET`. The universal file is written by the `fat-macho`
//! crate (the writer cargo-zigbuild uses for its own `universal2` target).

use super::build::cargo_artifact;
use super::{stage, DEB_CARGO, DEB_RUSTC, DEB_RUSTDOC};
use crate::model::Model;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The FMI 2.0 platform directory of the universal dylib.
pub const FMI2_DIR: &str = "darwin64";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DarwinArch {
    X86_64,
    Arm64,
}

impl DarwinArch {
    /// In the order of the universal file's fat header (x86_64 first, as `lipo` and fat-macho
    /// write it: slices sorted by alignment).
    pub const ALL: [DarwinArch; 2] = [DarwinArch::X86_64, DarwinArch::Arm64];

    /// The architecture's name in Mach-O tools (`lipo -archs`).
    pub fn name(self) -> &'static str {
        match self {
            DarwinArch::X86_64 => "x86_64",
            DarwinArch::Arm64 => "arm64",
        }
    }
    pub fn triple(self) -> &'static str {
        match self {
            DarwinArch::X86_64 => "x86_64-apple-darwin",
            DarwinArch::Arm64 => "aarch64-apple-darwin",
        }
    }
    /// The FMI 3.0 platform tuple (FMI 3.0 §2.5.1.1).
    pub fn fmi3_dir(self) -> &'static str {
        match self {
            DarwinArch::X86_64 => "x86_64-darwin",
            DarwinArch::Arm64 => "aarch64-darwin",
        }
    }
    /// The oldest macOS the compiler supports for the architecture (rustc 1.96's minimum).
    pub fn deployment_target(self) -> (u32, u32) {
        match self {
            DarwinArch::X86_64 => (10, 12),
            DarwinArch::Arm64 => (11, 0),
        }
    }
}

/// A file to package: (its path in the FMU, the file).
pub type FmuEntry = (String, PathBuf);

/// One model's darwin dylibs: the two slices as built and the universal file merged from them.
pub struct DarwinBinaries {
    pub model: Model,
    /// In the order of [`DarwinArch::ALL`].
    pub slices: Vec<(DarwinArch, PathBuf)>,
    pub universal: PathBuf,
    /// Build seconds per slice, in the same order.
    pub seconds: Vec<f64>,
}

impl DarwinBinaries {
    /// `binaries/darwin64/C3P.dylib` in the FMI 2.0 FMU.
    pub fn zip_path(&self) -> String {
        format!("binaries/{FMI2_DIR}/{}.dylib", self.model.identifier())
    }
    /// `binaries/aarch64-darwin/C3P.dylib` in the FMI 3.0 FMU.
    pub fn zip_path3(&self, arch: DarwinArch) -> String {
        format!("binaries/{}/{}.dylib", arch.fmi3_dir(), self.model.identifier())
    }
    /// The FMI 2.0 entry and the FMI 3.0 entries.
    pub fn entries(&self) -> (Vec<FmuEntry>, Vec<FmuEntry>) {
        let fmi2 = vec![(self.zip_path(), self.universal.clone())];
        let fmi3 = self.slices.iter().map(|(a, p)| (self.zip_path3(*a), p.clone())).collect();
        (fmi2, fmi3)
    }
}

/// Debian's LLVM Mach-O linker (`lld-19`).
pub const LD64_LLD: &str = "/usr/lib/llvm-19/bin/ld64.lld";

/// `target/platforms/darwin-sdk`: `usr/lib/libSystem.tbd` from the ziglang wheel of
/// `target/platforms/venv`, with `libc.tbd` and `libm.tbd` linking to it (rustc asks for
/// `-lSystem -lc -lm`); used as `SDKROOT`, so rustc passes it as `-syslibroot`.
fn minimal_sdk(root: &Path) -> Result<PathBuf, String> {
    let py = root.join("target/platforms/venv/bin/python");
    let out = std::process::Command::new(&py)
        .args(["-c", "import ziglang, os; print(os.path.dirname(ziglang.__file__))"])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", py.display()))?;
    let zig = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let tbd = zig.join("lib/libc/darwin/libSystem.tbd");
    let sdk = root.join("target/platforms/darwin-sdk");
    let lib = sdk.join("usr/lib");
    std::fs::create_dir_all(&lib).map_err(|e| format!("cannot create {}: {e}", lib.display()))?;
    std::fs::copy(&tbd, lib.join("libSystem.tbd"))
        .map_err(|e| format!("cannot copy {} (ziglang in target/platforms/venv): {e}", tbd.display()))?;
    for alias in ["libc.tbd", "libm.tbd"] {
        let link = lib.join(alias);
        if std::fs::symlink_metadata(&link).is_err() {
            std::os::unix::fs::symlink("libSystem.tbd", &link).map_err(|e| format!("{}: {e}", link.display()))?;
        }
    }
    Ok(sdk)
}

/// Builds `model`'s library for `arch` (Debian rustc-web, -Zbuild-std, ld64.lld), in the target
/// directory of the other cross builds.
fn build_slice(root: &Path, sdk: &Path, arch: DarwinArch, model: Model) -> Result<PathBuf, String> {
    let (major, minor) = arch.deployment_target();
    let id = model.identifier();
    stage(&format!(
        "building {} {id} ({}, Debian rustc-web with -Zbuild-std, ld64.lld, macOS {major}.{minor})",
        arch.fmi3_dir(),
        arch.triple()
    ));
    let env_triple = arch.triple().to_uppercase().replace('-', "_");
    let mut cmd = Command::new(DEB_CARGO);
    cmd.current_dir(root)
        .arg("rustc")
        .env("RUSTC", DEB_RUSTC)
        .env("RUSTDOC", DEB_RUSTDOC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env("SDKROOT", sdk)
        .env(format!("CARGO_TARGET_{env_triple}_LINKER"), LD64_LLD)
        .env(format!("CARGO_TARGET_{env_triple}_RUSTFLAGS"), "-Zunstable-options -Clinker-flavor=darwin-lld")
        .env("CARGO_PROFILE_RELEASE_STRIP", "false")
        .env("MACOSX_DEPLOYMENT_TARGET", format!("{major}.{minor}"))
        .env_remove("RUSTUP_TOOLCHAIN")
        .args(["--release", "--target", arch.triple(), "-Zbuild-std=std,panic_unwind"])
        .arg("--target-dir")
        .arg(root.join("target/platforms/cargo"))
        .args(["-p", model.package(), "--lib", "--message-format=json-render-diagnostics", "--"])
        .args(["-Clink-arg=-install_name".to_string(), format!("-Clink-arg=@rpath/{id}.dylib")]);
    cargo_artifact(&mut cmd, &format!("/lib{}.dylib", model.lib_name()))
}

/// Both slices of `model` and the universal file `target/platforms/darwin64/<id>.dylib`.
pub fn build_darwin(root: &Path, model: Model) -> Result<DarwinBinaries, String> {
    let mut slices = Vec::new();
    let mut seconds = Vec::new();
    let sdk = minimal_sdk(root)?;
    for arch in DarwinArch::ALL {
        let t0 = Instant::now();
        slices.push((arch, build_slice(root, &sdk, arch, model)?));
        seconds.push(t0.elapsed().as_secs_f64());
    }
    let universal = root.join("target/platforms").join(FMI2_DIR).join(format!("{}.dylib", model.identifier()));
    std::fs::create_dir_all(universal.parent().expect("target/platforms/darwin64")).map_err(|e| e.to_string())?;
    merge_universal(&slices, &universal)?;
    Ok(DarwinBinaries { model, slices, universal, seconds })
}

/// Writes the fat file of `slices` to `out` (each slice copied unchanged, so its signature
/// still holds).
pub fn merge_universal(slices: &[(DarwinArch, PathBuf)], out: &Path) -> Result<(), String> {
    let mut fat = fat_macho::FatWriter::new();
    for (arch, path) in slices {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        fat.add(bytes).map_err(|e| format!("fat-macho: {} slice {}: {e}", arch.name(), path.display()))?;
    }
    fat.write_to_file(out).map_err(|e| format!("fat-macho: cannot write {}: {e}", out.display()))
}
