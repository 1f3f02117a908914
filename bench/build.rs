//! Detects whether the generated crate exports its op counts (`pub const MR_HR_OPS`, `RHS_OPS`),
//! so that the bench uses the constants when they exist and the `// ops:` header otherwise,
//! without failing to build against a generated crate that has neither yet.

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(c3p_ops_consts)");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/src");
    println!("cargo::rerun-if-changed={}", src.display());
    let mut text = String::new();
    if let Ok(rd) = std::fs::read_dir(&src) {
        for e in rd.flatten() {
            let p = e.path();
            println!("cargo::rerun-if-changed={}", p.display());
            text.push_str(&std::fs::read_to_string(&p).unwrap_or_default());
        }
    }
    if text.contains("pub const MR_HR_OPS") && text.contains("pub const RHS_OPS") {
        println!("cargo::rustc-cfg=c3p_ops_consts");
    }
}
