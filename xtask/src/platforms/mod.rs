//! The platforms of the FMUs: `linux64`, `win64` and `aarch64-linux`, run and compared here, and
//! macOS (`darwin64` universal; FMI 3.0 `x86_64-darwin`, `aarch64-darwin`), built and checked
//! statically, not run (spec "Platforms").
//!
//! Route (chosen on Debian 12, where no rustup target can be downloaded):
//!
//! * **linux64**: the workspace's own toolchain (rustup stable, its prebuilt std) linked by
//!   `cargo-zigbuild` + `ziglang` (both PyPI, in `target/platforms/venv`, pinned in
//!   `tests/platforms/requirements.txt`) for `x86_64-unknown-linux-gnu.2.17`: zig links against
//!   glibc 2.17 stubs, so the binary needs at most GLIBC_2.17 (manylinux2014). Without the venv
//!   the build falls back to the host linker and says that the binary then needs this machine's
//!   glibc (2.34 on Debian 12).
//! * **win64** (`x86_64-pc-windows-gnu`) and **aarch64-linux** (`aarch64-unknown-linux-gnu`):
//!   Debian's `rustc-web`/`cargo-web` 1.96 with `rust-web-src` (the std sources of that same
//!   compiler) and cargo's `-Zbuild-std` (`RUSTC_BOOTSTRAP=1`); std's own dependencies come from
//!   crates.io. win64 is linked by `gcc-mingw-w64-x86-64` (static libgcc/winpthread: the DLL
//!   imports only Windows system DLLs); aarch64 by zig for `.2.17` when the venv is there, else by
//!   `gcc-aarch64-linux-gnu` (then GLIBC_2.34). The rustup toolchain has no `rust-src` component
//!   here (and rustup cannot fetch one), and `rust-web-src` 1.96 only builds with the 1.96
//!   compiler it belongs to, hence Debian's compiler for the cross builds.
//! * **macOS** (`x86_64-apple-darwin`, `aarch64-apple-darwin`): the same compiler and
//!   `-Zbuild-std`, linked by Debian's `ld64.lld` against the ziglang wheel's libSystem stubs
//!   (it signs arm64 ad hoc), merged into one universal file: [`darwin`]; checked by [`macho`]
//!   and [`codesign`].
//!
//! The platform tests (`cargo xtask test`, [`test_stage`]) run the foreign binaries here: the DLL
//! under `wine64` (with a test-only `bcryptprimitives.dll` stub, which Wine 8 lacks), the aarch64
//! library under `qemu-aarch64 -L /usr/aarch64-linux-gnu`, through `tests/platforms/fmi_master.c`
//! compiled for each platform; outputs must be bit-identical to linux64, and the same scenarios
//! through the fmi3 functions of C3P3.fmu's copy of each binary bit-identical to the fmi2 ones.
//! They also run the unit tests of `fmu/` and `generated/` on both foreign targets, and check
//! symbol versions, exports, the DLL's imports and the binaries in both FMUs.
//!
//! Files: this one holds the platforms ([`Platform`], [`Binary`]) and the tools they need;
//! [`build`] the builds, [`inspect`] what a built binary exports, imports and needs of glibc,
//! [`packaged`] the binaries read back out of the FMUs, [`runners`] wine and qemu, [`master`]
//! the C master, its scenarios and plans, [`test`](mod@test) the platform stage; [`darwin`] the
//! macOS builds, [`macho`] what a Mach-O slice holds and must hold, [`codesign`] its signature,
//! [`faults`] the broken copies the Mach-O checks must refuse.

mod build;
mod codesign;
mod darwin;
mod faults;
mod inspect;
mod macho;
mod master;
mod packaged;
mod runners;
mod test;

pub use build::{build_all, cargo_artifact, debian_cross_env, describe, ensure_zig_venv, ModelBuild};
pub use darwin::DarwinBinaries;
pub use inspect::max_glibc;
pub use macho::describe_darwin;
pub use test::test_stage;

use crate::model::Model;
use std::path::{Path, PathBuf};

/// Debian packages the cross builds and platform tests need (one list; `setup.rs` checks and
/// installs them): compiler + std sources, the two cross linkers with the aarch64 sysroot, and
/// the two emulators. `python3-venv` (for the zig venv) is needed by the Python tests anyway.
pub const PLATFORM_PACKAGES: &[&str] = &[
    "rustc-web",
    "cargo-web",
    "rust-web-src",
    "gcc-mingw-w64-x86-64",
    "gcc-aarch64-linux-gnu",
    "libc6-dev-arm64-cross",
    "wine64",
    "qemu-user",
    "lld-19",
];

/// PyPI requirements of the glibc-2.17 linker (cargo-zigbuild + ziglang), relative to the root.
pub const ZIG_REQUIREMENTS: &str = "tests/platforms/requirements.txt";

const DEB_CARGO: &str = "/usr/bin/cargo";
const DEB_RUSTC: &str = "/usr/bin/rustc";
const DEB_RUSTDOC: &str = "/usr/bin/rustdoc";
const DEB_STD_SRC: &str = "/usr/lib/rustlib/src/rust/library/std";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    Linux64,
    Win64,
    Aarch64Linux,
}

impl Platform {
    /// The FMI platform directory under `binaries/`.
    pub fn fmi_dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Aarch64Linux => "aarch64-linux",
        }
    }
    /// The FMI 3.0 platform tuple under `binaries/` (FMI 3.0 §2.5.1.1).
    pub fn fmi3_dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-linux",
            Platform::Win64 => "x86_64-windows",
            Platform::Aarch64Linux => "aarch64-linux",
        }
    }
    /// Path of the binary of `model` inside its FMI 2.0 FMU (`C3P.fmu`: `binaries/linux64/C3P.so`).
    pub fn zip_path(self, model: Model) -> String {
        format!("binaries/{}/{}.{}", self.fmi_dir(), model.identifier(), self.ext())
    }
    /// Path of the same binary inside the FMI 3.0 FMU (`C3P3.fmu`).
    pub fn zip_path3(self, model: Model) -> String {
        format!("binaries/{}/{}.{}", self.fmi3_dir(), model.identifier(), self.ext())
    }
    fn ext(self) -> &'static str {
        if self == Platform::Win64 {
            "dll"
        } else {
            "so"
        }
    }
    pub fn triple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Aarch64Linux => "aarch64-unknown-linux-gnu",
        }
    }
    /// How the artifact of `model`'s library ends (`/c3p_fmu.dll`, `/libc3p_fmu_slip.so`).
    fn artifact_suffix(self, model: Model) -> String {
        if self == Platform::Win64 {
            format!("/{}.dll", model.lib_name())
        } else {
            format!("/lib{}.so", model.lib_name())
        }
    }
    fn env_triple(self) -> String {
        self.triple().to_uppercase().replace('-', "_")
    }
}

/// One built binary of an FMU.
pub struct Binary {
    pub platform: Platform,
    pub model: Model,
    pub path: PathBuf,
    /// How it was linked, for the summary (e.g. "zig, glibc 2.17 stubs").
    pub route: String,
    pub seconds: f64,
}

impl Binary {
    /// Its path in the FMI 2.0 FMU.
    pub fn zip_path(&self) -> String {
        self.platform.zip_path(self.model)
    }
}

fn stage(msg: &str) {
    crate::progress::stage(msg);
}

fn which(name: &str) -> Option<PathBuf> {
    if name.contains('/') {
        let p = PathBuf::from(name);
        return p.is_file().then_some(p);
    }
    std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// What the cross builds and tests lack on this machine (empty: all there).
pub fn missing_tools() -> Vec<String> {
    let mut miss = Vec::new();
    for (what, pkg) in [
        (DEB_CARGO, "cargo-web"),
        (DEB_RUSTC, "rustc-web"),
        (DEB_STD_SRC, "rust-web-src"),
        ("x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64"),
        ("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64"),
        ("aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu"),
        ("/usr/aarch64-linux-gnu/lib/libc.so.6", "libc6-arm64-cross"),
        (darwin::LD64_LLD, "lld-19"),
    ] {
        let found = if what.starts_with('/') { Path::new(what).exists() } else { which(what).is_some() };
        if !found {
            miss.push(format!("{what} ({pkg})"));
        }
    }
    miss
}
