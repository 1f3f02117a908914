//! # c3p-loader — the FMU's C functions as a table
//!
//! One definition of what every Rust importer in the workspace needs to call the FMU through
//! its C symbols (the stress drivers, the smoke test of `c3p-fmu`, `cargo xtask fmu`'s binary
//! check):
//!
//! * [`fmi2`]: the prototypes of `fmi2FunctionTypes.h` (`fmi2DoStepTYPE`, …) and [`fmi2::Api`],
//!   the table of the 34 Co-Simulation functions with their C names, taken from a loaded
//!   library or from the linked `c3p_fmu` rlib;
//! * [`fmi3`]: the same for the 75 functions of `fmi3FunctionTypes.h` ([`fmi3::Api3`]);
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

/// A table of C function pointers with their C names: `Api::linked()` (the functions of the
/// linked `c3p_fmu` rlib module given), `Api::load(path)` and `Api::from_library(lib)` (the
/// symbols a shared library exports). Used by [`fmi2`] and [`fmi3`].
#[macro_export]
macro_rules! api_table {
    ($(#[$doc:meta])* $api:ident from $krate:ident::$module:ident; $($field:ident : $ty:ty = $sym:ident),* $(,)?) => {
        $(#[$doc])*
        #[derive(Clone, Copy)]
        pub struct $api {
            $(pub $field: $ty,)*
            /// Where the functions come from (for reports).
            pub origin: &'static str,
        }

        /// The C names, in the order of the table.
        pub const FUNCTION_NAMES: &[&str] = &[$(stringify!($sym)),*];

        impl $api {
            /// The functions of the linked `c3p_fmu` rlib.
            pub fn linked() -> $api {
                $api { $($field: $krate::$module::$sym,)* origin: "linked rlib" }
            }

            /// The functions exported by a shared library (kept loaded for the life of the
            /// process).
            pub fn load(path: &str) -> Result<$api, String> {
                // SAFETY: loading runs the library's initialisers (Rust std only for the FMU);
                // the handle is never closed (forgotten below: it is a plain dlopen handle, no
                // heap), so the function pointers stay valid.
                unsafe {
                    let lib = $crate::open(path)?;
                    let api = $api::from_library(&lib, $crate::remember(path))?;
                    std::mem::forget(lib);
                    Ok(api)
                }
            }

            /// The functions exported by `lib`, each read as its prototype.
            ///
            /// # Safety
            /// The pointers are valid only while `lib` stays loaded.
            pub unsafe fn from_library(lib: &$crate::Library, origin: &'static str) -> Result<$api, String> {
                $(
                    let $field: $ty = *lib
                        .get::<$ty>(stringify!($sym).as_bytes())
                        .map_err(|_| format!("{origin}: symbol {} not exported", stringify!($sym)))?;
                )*
                Ok($api { $($field,)* origin })
            }
        }
    };
}

pub mod fmi2;
pub mod fmi3;

/// A `'static` copy of a library path, kept in a static list (so a leak checker sees it as
/// reachable, like the library itself).
#[doc(hidden)]
pub fn remember(path: &str) -> &'static str {
    static PATHS: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
    let mut g = PATHS.lock().unwrap();
    if let Some(p) = g.iter().find(|p| **p == path) {
        return p;
    }
    let p: &'static str = Box::leak(path.to_string().into_boxed_str());
    g.push(p);
    p
}

use std::path::Path;

pub use libloading::Library;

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

/// The cdylib of the linked FMI crate that cargo built next to the running executable
/// (`target/<profile>/deps/libc3p_fmu.so` for test binaries, `target/<profile>/libc3p_fmu.so` or
/// `deps/` for bins; `libc3p_fmu_slip.so` for the slip model's), if there is one.
pub fn built_cdylib() -> Option<String> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let name = format!("lib{}.so", c3p_fmu::model::LIBRARY);
    [dir.join(&name), dir.join("deps").join(&name), dir.parent()?.join(&name)]
        .into_iter()
        .find(|p| p.exists())
        .map(|p| p.to_string_lossy().into_owned())
}
