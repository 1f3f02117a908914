//! Where the foreign binaries run on this machine: win64 programs under `wine64` (with the
//! test-only `bcryptprimitives.dll` stub, which Wine 8 lacks, in a prefix of our own), aarch64
//! ones under `qemu-aarch64 -L /usr/aarch64-linux-gnu`.

use super::{stage, which, Platform};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The aarch64 glibc and loader qemu runs the programs against (`libc6-arm64-cross`).
const AARCH64_SYSROOT: &str = "/usr/aarch64-linux-gnu";

/// Tools the platform *tests* need beyond [`super::missing_tools`].
pub(super) fn missing_runners() -> Vec<String> {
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

/// The command prefix that runs a program built for `p` here (empty for linux64).
pub(super) fn prefix(p: Platform) -> Vec<String> {
    match p {
        Platform::Linux64 => Vec::new(),
        Platform::Win64 => vec![wine().expect("checked by missing_runners").display().to_string()],
        Platform::Aarch64Linux => {
            vec![qemu().expect("checked by missing_runners").display().to_string(), "-L".into(), AARCH64_SYSROOT.into()]
        }
    }
}

/// A path as a Windows program under wine sees it (drive Z: is /).
pub(super) fn wine_path(p: &Path) -> String {
    format!("Z:{}", p.display()).replace('/', "\\")
}

pub(super) fn wine_env(cmd: &mut Command, root: &Path) {
    cmd.env("WINEPREFIX", root.join("target/platforms/wineprefix"))
        .env("WINEDEBUG", "-all")
        .env("WINEDLLOVERRIDES", "mscoree,mshtml=")
        .env("WINEPATH", wine_path(&root.join("target/platforms/wine")));
}

/// Builds the test-only bcryptprimitives.dll stub and initializes the wine prefix once; returns
/// the stub's path.
pub(super) fn prepare_wine(root: &Path) -> Result<PathBuf, String> {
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
        let mut cmd = Command::new(wine().expect("checked by missing_runners"));
        cmd.args(["wineboot", "-i"]).stdout(Stdio::null()).stderr(Stdio::null());
        wine_env(&mut cmd, root);
        crate::run(&mut cmd)?;
    }
    Ok(stub)
}
