//! The three platforms of C3P.fmu: `linux64`, `win64` and `aarch64-linux` (spec "Platforms").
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
//!
//! The platform tests (`cargo xtask test`, [`test_stage`]) run the foreign binaries here: the DLL
//! under `wine64` (with a test-only `bcryptprimitives.dll` stub, which Wine 8 lacks), the aarch64
//! library under `qemu-aarch64 -L /usr/aarch64-linux-gnu`, through `tests/platforms/fmi_master.c`
//! compiled for each platform; outputs must be bit-identical to linux64. They also run the unit
//! tests of `fmu/` and `generated/` on both foreign targets, and check symbol versions, exports
//! and the DLL's imports.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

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
];

/// PyPI requirements of the glibc-2.17 linker (cargo-zigbuild + ziglang), relative to the root.
pub const ZIG_REQUIREMENTS: &str = "tests/platforms/requirements.txt";

/// Highest glibc symbol version a shipped linux binary may need (manylinux2014).
pub const MAX_GLIBC: (u32, u32) = (2, 17);

/// Windows DLLs the shipped C3P.dll may import: all part of every Windows 10.
pub const DLL_IMPORT_ALLOW: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
];

const DEB_CARGO: &str = "/usr/bin/cargo";
const DEB_RUSTC: &str = "/usr/bin/rustc";
const DEB_RUSTDOC: &str = "/usr/bin/rustdoc";
const DEB_STD_SRC: &str = "/usr/lib/rustlib/src/rust/library/std";
const AARCH64_SYSROOT: &str = "/usr/aarch64-linux-gnu";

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
    /// Path of the binary inside the FMU.
    pub fn zip_path(self) -> String {
        let ext = if self == Platform::Win64 { "dll" } else { "so" };
        format!("binaries/{}/C3P.{ext}", self.fmi_dir())
    }
    pub fn triple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Aarch64Linux => "aarch64-unknown-linux-gnu",
        }
    }
    fn artifact_suffix(self) -> &'static str {
        if self == Platform::Win64 {
            "/c3p_fmu.dll"
        } else {
            "/libc3p_fmu.so"
        }
    }
    fn env_triple(self) -> String {
        self.triple().to_uppercase().replace('-', "_")
    }
}

/// One built binary of the FMU.
pub struct Binary {
    pub platform: Platform,
    pub path: PathBuf,
    /// How it was linked, for the summary (e.g. "zig, glibc 2.17 stubs").
    pub route: String,
    pub seconds: f64,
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

fn venv_bin(root: &Path) -> PathBuf {
    root.join("target/platforms/venv/bin")
}

/// `cargo-zigbuild`, from PATH or from `target/platforms/venv` (with its python for ziglang).
fn zigbuild(root: &Path) -> Option<PathBuf> {
    let local = venv_bin(root).join("cargo-zigbuild");
    if local.is_file() {
        return Some(local);
    }
    which("cargo-zigbuild")
}

/// PATH with the venv's bin first, so that cargo-zigbuild finds `python3 -m ziglang`.
fn path_with_venv(root: &Path) -> std::ffi::OsString {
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
    ] {
        let found = if what.starts_with('/') { Path::new(what).exists() } else { which(what).is_some() };
        if !found {
            miss.push(format!("{what} ({pkg})"));
        }
    }
    miss
}

/// Tools the platform *tests* need beyond [`missing_tools`].
fn missing_runners() -> Vec<String> {
    let mut miss = Vec::new();
    if wine().is_none() {
        miss.push("wine64 (wine64)".into());
    }
    if qemu().is_none() {
        miss.push("qemu-aarch64 (qemu-user)".into());
    }
    miss
}

fn wine() -> Option<PathBuf> {
    which("wine64").or_else(|| which("/usr/lib/wine/wine64"))
}

fn qemu() -> Option<PathBuf> {
    which("qemu-aarch64").or_else(|| which("qemu-aarch64-static"))
}

/// Runs a cargo build whose JSON messages go to stdout, and returns the artifact ending in
/// `suffix`.
fn cargo_artifact(cmd: &mut Command, suffix: &str) -> Result<PathBuf, String> {
    let shown = format!("{cmd:?}");
    let out = cmd.stderr(Stdio::inherit()).output().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{shown} failed ({})", out.status));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines().filter(|l| l.contains("\"compiler-artifact\"")) {
        for piece in line.split('"') {
            if piece.ends_with(suffix) {
                return Ok(PathBuf::from(piece));
            }
        }
    }
    Err(format!("cargo did not report a {suffix} artifact"))
}

/// The linux64 binary: zig-linked for glibc 2.17 when cargo-zigbuild is there, else the host
/// linker (with a note). Workspace toolchain, `<target>/x86_64-unknown-linux-gnu/release`.
pub fn build_linux64(root: &Path) -> Result<Binary, String> {
    let t0 = Instant::now();
    let args = ["--release", "-p", "c3p-fmu", "--lib", "--message-format=json-render-diagnostics"];
    let (path, route) = match zigbuild(root) {
        Some(zb) => {
            stage("building linux64 (cargo zigbuild --target x86_64-unknown-linux-gnu.2.17: glibc 2.17 baseline)");
            let mut cmd = Command::new(zb);
            cmd.current_dir(root)
                .arg("zigbuild")
                .args(args)
                .args(["--target", "x86_64-unknown-linux-gnu.2.17"])
                .env("PATH", path_with_venv(root));
            (cargo_artifact(&mut cmd, "/libc3p_fmu.so")?, "workspace rustc, zig linker (glibc 2.17 stubs)".to_string())
        }
        None => {
            stage("building linux64 (cargo build --release -p c3p-fmu)");
            println!(
                "    note: cargo-zigbuild not found (neither on PATH nor in target/platforms/venv), so the \
                 linux64 binary is linked against this machine's glibc and will not load on older ones; \
                 `cargo xtask fmu --all-platforms` or `cargo xtask test` sets up the glibc-2.17 linker"
            );
            let mut cmd = Command::new(crate::cargo());
            cmd.current_dir(root).arg("build").args(args);
            (cargo_artifact(&mut cmd, "/libc3p_fmu.so")?, "workspace rustc, host linker (host glibc)".to_string())
        }
    };
    Ok(Binary { platform: Platform::Linux64, path, route, seconds: t0.elapsed().as_secs_f64() })
}

/// Debian's compiler with -Zbuild-std for `p` (win64 or aarch64-linux), in `target/platforms`.
fn cross_cargo(root: &Path, p: Platform, subcommand: &str) -> (Command, String) {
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

pub fn build_cross(root: &Path, p: Platform) -> Result<Binary, String> {
    let t0 = Instant::now();
    stage(&format!("building {} ({}, Debian rustc-web with -Zbuild-std)", p.fmi_dir(), p.triple()));
    let (mut cmd, route) = cross_cargo(root, p, "build");
    cmd.args(["-p", "c3p-fmu", "--lib", "--message-format=json-render-diagnostics"]);
    let path = cargo_artifact(&mut cmd, p.artifact_suffix())?;
    Ok(Binary { platform: p, path, route, seconds: t0.elapsed().as_secs_f64() })
}

/// Builds the binaries of the FMU: linux64 always, win64 and aarch64-linux with `all`.
pub fn build_all(root: &Path, all: bool) -> Result<Vec<Binary>, String> {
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
    let mut out = vec![build_linux64(root)?];
    if all {
        out.push(build_cross(root, Platform::Win64)?);
        out.push(build_cross(root, Platform::Aarch64Linux)?);
    }
    for b in &out {
        check_binary_file(b)?;
    }
    Ok(out)
}

fn capture(cmd: &mut Command) -> Result<String, String> {
    let shown = format!("{cmd:?}");
    let out = cmd.stderr(Stdio::inherit()).output().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{shown} failed ({})", out.status));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Highest `GLIBC_x.y` among the symbol versions a linux binary needs (readelf works on any ELF).
pub fn max_glibc(so: &Path) -> Result<Option<(u32, u32)>, String> {
    let text = capture(Command::new("readelf").args(["-W", "--dyn-syms", "-V"]).arg(so))?;
    let mut best = None;
    for piece in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.')) {
        if let Some(v) = piece.strip_prefix("GLIBC_") {
            let mut it = v.split('.').map(|x| x.parse::<u32>());
            if let (Some(Ok(a)), Some(Ok(b))) = (it.next(), it.next()) {
                best = best.max(Some((a, b)));
            }
        }
    }
    Ok(best)
}

/// Defined dynamic symbols of an ELF library (`readelf --dyn-syms`, Ndx not UND).
pub fn elf_exports(so: &Path) -> Result<Vec<String>, String> {
    let text = capture(Command::new("readelf").args(["-W", "--dyn-syms"]).arg(so))?;
    let mut names = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        // Num: Value Size Type Bind Vis Ndx Name
        if f.len() >= 8 && f[0].ends_with(':') && f[6] != "UND" && f[6] != "Ndx" && f[4] != "LOCAL" {
            names.push(f[7].split('@').next().unwrap_or(f[7]).to_string());
        }
    }
    Ok(names)
}

/// DLL names imported by a PE file and its exported names (`x86_64-w64-mingw32-objdump -p`).
pub fn pe_imports_exports(dll: &Path) -> Result<(Vec<String>, Vec<String>), String> {
    let text = capture(Command::new("x86_64-w64-mingw32-objdump").arg("-p").arg(dll))?;
    let imports =
        text.lines().filter_map(|l| l.trim().strip_prefix("DLL Name: ")).map(|s| s.trim().to_string()).collect();
    let mut exports = Vec::new();
    let mut in_names = false;
    for l in text.lines() {
        if l.contains("[Ordinal/Name Pointer] Table") {
            in_names = true;
            continue;
        }
        if in_names {
            match l.trim().split_once(']') {
                Some((_, name)) if l.trim().starts_with('[') => exports.push(name.trim().to_string()),
                _ => in_names = false,
            }
        }
    }
    Ok((imports, exports))
}

/// The package contract of each binary: exports only `fmi2*` symbols, among them the 34 of the
/// CS interface (and whatever other fmi2 functions the FMU implements, e.g. Model Exchange's);
/// linux binaries within the glibc baseline when zig-linked (reported either way).
fn check_binary_file(b: &Binary) -> Result<(), String> {
    let exports = if b.platform == Platform::Win64 { pe_imports_exports(&b.path)?.1 } else { elf_exports(&b.path)? };
    let extra: Vec<_> = exports.iter().filter(|e| !e.starts_with("fmi2")).collect();
    let missing: Vec<_> =
        c3p_loader::fmi2::FUNCTION_NAMES.iter().filter(|w| !exports.iter().any(|e| e == *w)).collect();
    if !extra.is_empty() || !missing.is_empty() {
        return Err(format!(
            "{}: must export only fmi2* symbols, all 34 CS functions among them; extra {extra:?}, missing {missing:?}",
            b.path.display()
        ));
    }
    if b.platform != Platform::Win64 && b.route.contains("zig") {
        let v = max_glibc(&b.path)?;
        if v > Some(MAX_GLIBC) {
            return Err(format!("{} needs glibc {v:?}, more than {MAX_GLIBC:?}", b.path.display()));
        }
    }
    Ok(())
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
    format!(
        "{:<32} {} bytes ({} KiB){glibc}, {:.1} s, {}",
        b.platform.zip_path(),
        size,
        size / 1024,
        b.seconds,
        b.route
    )
}

// ---------------------------------------------------------------------------------------------
// Tests of the foreign binaries (part of `cargo xtask test`)

/// A scenario for the master: integer and real settings by name, step size and count.
struct Scenario {
    name: &'static str,
    integers: Vec<(&'static str, i32)>,
    reals: Vec<(&'static str, f64)>,
    h: f64,
    steps: u32,
}

fn scenarios() -> Vec<Scenario> {
    let deg = |d: f64| d.to_radians();
    vec![
        // Torque input (mode 0): constant wheel torques from a skewed start.
        Scenario {
            name: "torque",
            integers: vec![("mode", 0)],
            reals: vec![
                ("theta_s_0[1]", deg(30.0)),
                ("theta_s_0[2]", deg(-60.0)),
                ("theta_s_0[3]", deg(100.0)),
                ("tau[1]", 0.2),
                ("tau[2]", -0.1),
                ("tau[3]", 0.05),
            ],
            h: 0.01,
            steps: 300,
        },
        // fig9p (c3p-model.md §7): mode 1 from (135, 135.5, 134.5) deg to v_ref = (0.5, 0.5, 0), 8 s.
        Scenario {
            name: "fig9p",
            integers: vec![("mode", 1)],
            reals: vec![
                ("theta_s_0[1]", deg(135.0)),
                ("theta_s_0[2]", deg(135.5)),
                ("theta_s_0[3]", deg(134.5)),
                ("v_ref[1]", 0.5),
                ("v_ref[2]", 0.5),
                ("v_ref[3]", 0.0),
            ],
            h: 0.005,
            steps: 1600,
        },
    ]
}

fn plan_text(s: &Scenario) -> Result<String, String> {
    use c3p_fmu::variables::{table, Causality, Type};
    let vr =
        |name: &str| table().iter().find(|v| v.name == name).map(|v| v.vr).ok_or_else(|| format!("no variable {name}"));
    let mut t = String::new();
    for (n, v) in &s.integers {
        t.push_str(&format!("integer {} {v}\n", vr(n)?));
    }
    for (n, v) in &s.reals {
        t.push_str(&format!("real {} {:016x}\n", vr(n)?, v.to_bits()));
    }
    for v in table().iter().filter(|v| v.causality == Causality::Output && v.ty == Type::Real) {
        t.push_str(&format!("output {}\n", v.vr));
    }
    t.push_str(&format!("run {:016x} {}\n", s.h.to_bits(), s.steps));
    Ok(t)
}

/// A path as a Windows program under wine sees it (drive Z: is /).
fn wine_path(p: &Path) -> String {
    format!("Z:{}", p.display()).replace('/', "\\")
}

fn wine_env(cmd: &mut Command, root: &Path) {
    cmd.env("WINEPREFIX", root.join("target/platforms/wineprefix"))
        .env("WINEDEBUG", "-all")
        .env("WINEDLLOVERRIDES", "mscoree,mshtml=")
        .env("WINEPATH", wine_path(&root.join("target/platforms/wine")));
}

/// Builds the test-only bcryptprimitives.dll stub and initializes the wine prefix once.
fn prepare_wine(root: &Path) -> Result<(), String> {
    let dir = root.join("target/platforms/wine");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let stub = dir.join("bcryptprimitives.dll");
    crate::run(
        Command::new("x86_64-w64-mingw32-gcc")
            .args(["-shared", "-O2", "-o"])
            .arg(&stub)
            .arg(root.join("tests/platforms/bcryptprimitives_stub.c"))
            .arg("-ladvapi32"),
    )?;
    if !root.join("target/platforms/wineprefix/system.reg").exists() {
        stage("initializing the wine prefix target/platforms/wineprefix (once)");
        let mut cmd = Command::new(wine().unwrap());
        cmd.args(["wineboot", "-i"]).stdout(Stdio::null()).stderr(Stdio::null());
        wine_env(&mut cmd, root);
        crate::run(&mut cmd)?;
    }
    Ok(())
}

/// Runs the unit and integration tests of fmu/ and generated/ on a foreign target.
fn cross_unit_tests(root: &Path, p: Platform) -> Result<(), String> {
    let runner = match p {
        Platform::Win64 => wine().unwrap().display().to_string(),
        _ => format!("{} -L {AARCH64_SYSROOT}", qemu().unwrap().display()),
    };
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

/// Compiles tests/platforms/fmi_master.c for `p`; returns the command prefix to run it.
fn build_master(root: &Path, p: Platform) -> Result<Vec<String>, String> {
    let dir = root.join("target/platforms/master").join(p.fmi_dir());
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let src = root.join("tests/platforms/fmi_master.c");
    let (cc, exe) = match p {
        Platform::Linux64 => ("cc", dir.join("fmi_master")),
        Platform::Win64 => ("x86_64-w64-mingw32-gcc", dir.join("fmi_master.exe")),
        Platform::Aarch64Linux => ("aarch64-linux-gnu-gcc", dir.join("fmi_master")),
    };
    let mut cmd = Command::new(cc);
    cmd.args(["-O1", "-std=c99", "-Wall", "-o"]).arg(&exe).arg(&src);
    if p != Platform::Win64 {
        cmd.arg("-ldl");
    }
    crate::run(&mut cmd)?;
    Ok(match p {
        Platform::Linux64 => vec![exe.display().to_string()],
        Platform::Win64 => vec![wine().unwrap().display().to_string(), exe.display().to_string()],
        Platform::Aarch64Linux => {
            vec![qemu().unwrap().display().to_string(), "-L".into(), AARCH64_SYSROOT.into(), exe.display().to_string()]
        }
    })
}

fn run_master(
    root: &Path,
    p: Platform,
    prefix: &[String],
    lib: &Path,
    guid: &str,
    plan: &Path,
) -> Result<String, String> {
    let mut cmd = Command::new(&prefix[0]);
    cmd.args(&prefix[1..]);
    if p == Platform::Win64 {
        wine_env(&mut cmd, root);
        cmd.arg(wine_path(lib)).arg(guid).arg(wine_path(plan));
    } else {
        cmd.arg(lib).arg(guid).arg(plan);
    }
    capture(&mut cmd)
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
    prepare_wine(root)?;

    // Binaries as shipped: linux glibc baseline, DLL imports within Windows 10.
    for b in binaries {
        match b.platform {
            Platform::Win64 => {
                let (imports, _) = pe_imports_exports(&b.path)?;
                println!("    {} imports: {}", b.platform.zip_path(), imports.join(", "));
                for i in &imports {
                    if !DLL_IMPORT_ALLOW.contains(&i.to_ascii_lowercase().as_str()) {
                        return Err(format!("C3P.dll imports {i}, which is not on the Windows 10 allow-list"));
                    }
                }
            }
            _ => {
                let v = max_glibc(&b.path)?.unwrap_or((0, 0));
                println!("    {} needs at most GLIBC_{}.{}", b.platform.zip_path(), v.0, v.1);
                if v > MAX_GLIBC {
                    return Err(format!(
                        "{} needs GLIBC_{}.{} > 2.17 (is cargo-zigbuild set up? {ZIG_REQUIREMENTS})",
                        b.platform.zip_path(),
                        v.0,
                        v.1
                    ));
                }
            }
        }
    }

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
    std::fs::copy(
        root.join("target/platforms/wine/bcryptprimitives.dll"),
        root.join("target/platforms/master/win64/bcryptprimitives.dll"),
    )
    .map_err(|e| e.to_string())?;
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
