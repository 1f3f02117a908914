//! # c3p-loader — the FMU's C functions as a table
//!
//! One definition of what every Rust importer in the workspace needs to call the FMU through
//! its C symbols (the stress drivers, the smoke test of `c3p-fmu`, `cargo xtask fmu`'s binary
//! check):
//!
//! * [`fmi2`]: the prototypes of `fmi2FunctionTypes.h` (`fmi2DoStepTYPE`, …) and [`fmi2::Api`],
//!   the table of the 34 Co-Simulation functions with their C names, taken from a loaded
//!   library or from the linked `c3p_fmu` rlib;
//! * [`open`]: `dlopen` through `libloading`, with the flags every caller wants
//!   (`RTLD_NOW | RTLD_LOCAL`: an unresolved symbol fails at load, not at the first call).
//!
//! ```
//! use c3p_loader::fmi2::{Api, FUNCTION_NAMES};
//! let api = Api::linked(); // or Api::load("target/release/libc3p_fmu.so")
//! let version = unsafe { std::ffi::CStr::from_ptr((api.get_version)()) };
//! assert_eq!(version.to_str(), Ok("2.0"));
//! assert_eq!(FUNCTION_NAMES.len(), 34);
//! ```

pub mod fmi2;

use std::path::Path;

/// Opens the shared library at `path` (`RTLD_NOW | RTLD_LOCAL` on unix).
///
/// # Safety
/// Loading runs the library's initialisers; the caller vouches for them (for the FMU: Rust's
/// std only).
pub unsafe fn open(path: impl AsRef<Path>) -> Result<libloading::Library, String> {
    let path = path.as_ref();
    #[cfg(unix)]
    let lib = {
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        Library::open(Some(path), RTLD_NOW | RTLD_LOCAL).map(libloading::Library::from)
    };
    #[cfg(not(unix))]
    let lib = libloading::Library::new(path);
    lib.map_err(|e| format!("dlopen {}: {e}", path.display()))
}

/// Whether the library at `path` is loaded in this process (`dlopen` with `RTLD_NOLOAD`, which
/// opens only what is already open).
#[cfg(unix)]
pub fn is_loaded(path: impl AsRef<Path>) -> bool {
    use libloading::os::unix::{Library, RTLD_NOW};
    /// glibc and musl
    const RTLD_NOLOAD: std::os::raw::c_int = 4;

    // SAFETY: with RTLD_NOLOAD nothing is loaded, so no initialiser runs; the handle is closed
    // again at once (one reference count up and down).
    unsafe { Library::open(Some(path.as_ref()), RTLD_NOW | RTLD_NOLOAD) }.is_ok()
}

/// The cdylib cargo built next to the running executable (`target/<profile>/deps/libc3p_fmu.so`
/// for test binaries, `target/<profile>/libc3p_fmu.so` or `deps/` for bins), if there is one.
pub fn built_cdylib() -> Option<String> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    [dir.join("libc3p_fmu.so"), dir.join("deps").join("libc3p_fmu.so"), dir.parent()?.join("libc3p_fmu.so")]
        .into_iter()
        .find(|p| p.exists())
        .map(|p| p.to_string_lossy().into_owned())
}
