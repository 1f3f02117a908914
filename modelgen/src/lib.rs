//! `modelgen`: a symbolic model generator for caster-wheeled holonomic platforms.
//!
//! The flow, one module per step:
//! [`description`] (robot TOML) → [`robot`] (bodies, hips, casters, no-slip
//! constraints) → [`mech`] (Lagrangian `T`, `M = ∂²T/∂q̇²`, `G`, constraint
//! solve `q̇ = S ṗ`, Kane projection) → [`lower`] (Horner factoring into the
//! emission graph [`ir`], which does the CSE) → [`prepare`] (the parameter-only
//! work of every function hoisted into `Params::prepare`) → [`emit`] / [`codegen`]
//! (quote + prettyplease). The symbolic engine is [`expr`] (canonical
//! hash-consed polynomials over symbols and sin/cos atoms), [`diff`] and
//! [`rational`].
//!
//! ```
//! use modelgen::expr::{Ctx, SymKind};
//! let mut c = Ctx::new();
//! let x = c.symbol("x", SymKind::Coordinate);
//! let xe = c.sym(x);
//! let s = c.sin(xe);
//! let co = c.cos(xe);
//! let s2 = c.mul(s, s);
//! let c2 = c.mul(co, co);
//! let one = c.add(s2, c2);
//! assert_eq!(c.to_string(one), "1"); // sin² + cos² = 1 at construction
//! ```

// Index loops read like the matrix algebra they implement; float guards read like the folding rules.
#![allow(clippy::needless_range_loop, clippy::redundant_guards, clippy::suspicious_arithmetic_impl)]

pub mod codegen;
pub mod codegen_jacobian;
pub mod codegen_loop_jacobian;
pub mod description;
pub mod diff;
pub mod emit;
pub mod expr;
pub mod ir;
pub mod lower;
pub mod mech;
pub mod model;
pub mod partials;
pub mod prepare;
pub mod rational;
pub mod robot;
pub mod sin_cos;

use std::path::Path;
use std::time::Instant;

/// What one run of the generator produced, with its timing.
pub struct Report {
    pub generated: codegen::Generated,
    pub seconds: f64,
}

/// Reads the description at `robot`, derives and emits the model.
pub fn run(robot: &Path) -> Result<Report, String> {
    let t0 = Instant::now();
    let (desc, bytes) = description::Description::from_file(robot)?;
    let name = robot.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let generated = codegen::generate(&desc, &bytes, &format!("robots/{name}"))?;
    Ok(Report { generated, seconds: t0.elapsed().as_secs_f64() })
}

/// The static `lib.rs` of a generated crate.
pub const GENERATED_LIB_RS: &str =
    "//! c3p-generated: the model emitted by modelgen (see `c3p.rs`).\n\nmod c3p;\npub use c3p::*;\n";

/// Writes a complete, buildable crate (`Cargo.toml`, `src/lib.rs`, `src/c3p.rs`) into `dir`.
pub fn write_crate(dir: &Path, source: &str, package: &str) -> Result<(), String> {
    let src = dir.join("src");
    std::fs::create_dir_all(&src).map_err(|e| format!("{}: {e}", src.display()))?;
    // No debug info for the generated code (see the workspace Cargo.toml: LLVM's DWARF writer
    // overflows on functions of thousands of `let`s).
    let toml = format!("[package]\nname = \"{package}\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[lib]\npath = \"src/lib.rs\"\n\n[workspace]\n\n[profile.dev]\ndebug = 0\n");
    for (p, text) in
        [(dir.join("Cargo.toml"), toml.as_str()), (src.join("lib.rs"), GENERATED_LIB_RS), (src.join("c3p.rs"), source)]
    {
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok(())
}
