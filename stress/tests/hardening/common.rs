//! Helpers of the hardening tests: the child-process runner, the output value references and
//! the "OK means finite" check of the contract.

use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::Fmu;
use std::process::Command;

const CHILD: &str = "C3P_HARDENING_CHILD";

/// True in the child of test `name` of `module` (`module_path!()`); otherwise runs the child
/// and returns its output.
pub fn in_child(module: &str, name: &str) -> Result<(), std::process::Output> {
    // libtest names a test by its path below the crate root
    let path = match module.split_once("::") {
        Some((_, m)) => format!("{m}::{name}"),
        None => name.to_string(),
    };
    if std::env::var(CHILD).as_deref() == Ok(path.as_str()) {
        return Ok(());
    }
    let out = Command::new(std::env::current_exe().unwrap())
        .args([path.as_str(), "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, &path)
        .output()
        .expect("run the child test");
    Err(out)
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// All Real outputs and locals (the values an importer reads).
pub fn output_vrs() -> Vec<u32> {
    use c3p_fmu::variables::{table, Causality, Type};
    table()
        .iter()
        .filter(|v| v.ty == Type::Real && matches!(v.causality, Causality::Output | Causality::Local))
        .map(|v| v.vr)
        .collect()
}

pub fn initialized(mode: i32, params: &[(&str, f64)]) -> Fmu {
    c3p_stress::scenarios::initialized(Api::linked(), "hardening", mode, params).unwrap()
}

/// Under OK, every output is finite (the contract's "Robustness guarantees").
pub fn assert_ok_means_finite(f: &mut Fmu, what: &str) -> fmi2Status {
    let (s, v) = f.get_reals(&output_vrs());
    if s == FMI2_OK {
        assert!(v.iter().all(|x| x.is_finite()), "{what}: fmi2GetReal returned OK with non-finite outputs {v:?}");
    } else {
        assert_eq!(s, FMI2_ERROR, "{what}");
    }
    s
}
