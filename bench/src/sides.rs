//! The pieces measured outside the timing harness: the CasADi shared object, op counts of the
//! generated code, sympy's count, the generator's wall time, the fmpy run, the robot
//! descriptions.

use crate::util::{fnv64, last_json, read, run, run_timed, Ctx, Python};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// CasADi model built for some hip angles: the compiled .so and what the script reported.
pub struct CasadiBuild {
    pub so: PathBuf,
    pub info: Value,
}

/// Runs bench/casadi/casadi_model.py for `alpha_deg` and compiles its C with
/// `gcc -O3 -fPIC -shared`; cached under `<target>/bench/casadi/<hash>/` keyed by the script,
/// the requirements, the interpreter and the angles.
pub fn casadi_build(ctx: &Ctx, py: &Python, alpha_deg: &[f64]) -> Result<CasadiBuild, String> {
    build_casadi_script(ctx, py, alpha_deg, "casadi_model.py", "casadi", "casadi_info.json", "libc3p_casadi.so")
}

/// Runs bench/casadi/casadi_jacobian.py (CasADi's `jacobian` of the right-hand side in both
/// modes) and compiles it like [`casadi_build`]; cached the same way.
pub fn casadi_jacobian_build(ctx: &Ctx, py: &Python, alpha_deg: &[f64]) -> Result<CasadiBuild, String> {
    build_casadi_script(
        ctx,
        py,
        alpha_deg,
        "casadi_jacobian.py",
        "casadi-jacobian",
        "casadi_jac_info.json",
        "libc3p_casadi_jac.so",
    )
}

/// One CasADi script of bench/casadi/ run for `alpha_deg` (it writes `c3p_casadi.c` and an info
/// JSON into its folder), compiled; cached by the scripts, requirements, interpreter and angles.
fn build_casadi_script(
    ctx: &Ctx,
    py: &Python,
    alpha_deg: &[f64],
    script_name: &str,
    cache: &str,
    info_name: &str,
    so_name: &str,
) -> Result<CasadiBuild, String> {
    let dir_casadi = ctx.root.join("bench/casadi");
    let script = dir_casadi.join(script_name);
    let alpha = alpha_deg.iter().map(|a| format!("{a}")).collect::<Vec<_>>().join(",");
    let key = fnv64(&[
        &read(&script)?,
        &read(&dir_casadi.join("casadi_model.py"))?,
        &read(&dir_casadi.join("requirements.txt"))?,
        py.exe.to_string_lossy().as_bytes(),
        py.casadi_version.as_deref().unwrap_or("").as_bytes(),
        alpha.as_bytes(),
    ]);
    let dir = ctx.out.join(cache).join(&key);
    let so = dir.join(so_name);
    let info_path = dir.join(info_name);
    if so.exists() && info_path.exists() {
        let info = serde_json::from_slice(&read(&info_path)?).map_err(|e| e.to_string())?;
        return Ok(CasadiBuild { so, info });
    }
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    eprintln!("bench: {script_name} and gcc -O3 for hips {alpha} deg…");
    let out = run(Command::new(&py.exe).arg(&script).arg("--alpha-deg").arg(&alpha).arg("--out").arg(&dir))?;
    let info = last_json(&out)?;
    run(Command::new("gcc").args(["-O3", "-fPIC", "-shared", "-o"]).arg(&so).arg(dir.join("c3p_casadi.c")).arg("-lm"))?;
    Ok(CasadiBuild { so, info })
}

/// Hip angles (deg) of a robot description (the `alpha_deg = …` lines of its `[[casters]]`).
pub fn robot_alpha_deg(path: &Path) -> Result<Vec<f64>, String> {
    let text = String::from_utf8_lossy(&read(path)?).into_owned();
    let v: Vec<f64> = text
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter_map(|l| l.strip_prefix("alpha_deg"))
        .filter_map(|l| l.trim().strip_prefix('=').and_then(|x| x.trim().parse().ok()))
        .collect();
    if v.is_empty() {
        return Err(format!("no alpha_deg in {}", path.display()));
    }
    Ok(v)
}

/// Op counts from the header of a generated file: `//` lines mentioning "ops" in which a name
/// (`mr_hr`, `rhs`) is followed by a number, e.g. `// ops: mr_hr 380, rhs 512` or
/// `// mr_hr ops: 380`.
pub fn ops_from_header(src: &str) -> (Option<usize>, Option<usize>) {
    let (mut mr, mut rhs) = (None, None);
    for line in src.lines().take(80) {
        let l = line.trim();
        if !l.starts_with("//") || !l.to_ascii_lowercase().contains("ops") {
            continue;
        }
        let toks: Vec<&str> =
            l.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).filter(|t| !t.is_empty()).collect();
        for (k, t) in toks.iter().enumerate() {
            let t = t.to_ascii_lowercase();
            let slot = match t.as_str() {
                "mr_hr" | "mr_hr_ops" => &mut mr,
                "rhs" | "rhs_ops" => &mut rhs,
                _ => continue,
            };
            if slot.is_none() {
                *slot = toks[k + 1..].iter().find_map(|x| x.parse::<usize>().ok());
            }
        }
    }
    (mr, rhs)
}

/// Op counts of a generated crate directory: the `pub const MR_HR_OPS`/`RHS_OPS` in its
/// sources if present, otherwise the `// ops:` header lines.
pub fn generated_ops(src_dir: &Path) -> (Option<usize>, Option<usize>) {
    let mut text = String::new();
    if let Ok(rd) = std::fs::read_dir(src_dir) {
        let mut files: Vec<PathBuf> =
            rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "rs")).collect();
        files.sort();
        for f in files {
            text.push_str(&std::fs::read_to_string(&f).unwrap_or_default());
            text.push('\n');
        }
    }
    let konst = |name: &str| -> Option<usize> {
        let pat = format!("pub const {name}: usize =");
        let i = text.find(&pat)? + pat.len();
        text[i..].split(';').next()?.trim().trim_end_matches("usize").replace('_', "").parse().ok()
    };
    let (hm, hr) = ops_from_header(&text);
    (konst("MR_HR_OPS").or(hm), konst("RHS_OPS").or(hr))
}

/// sympy's cse(optimizations="basic") op count, cached under `<target>/bench/` keyed by the
/// script's hash (and the angles).
pub fn sympy_ops(ctx: &mut Ctx, py: &Python, alpha_deg: &[f64]) -> Option<u64> {
    if !py.has_sympy {
        ctx.fail(format!("sympy_cse_ops: sympy not importable by {} (--no-sympy skips it)", py.exe.display()));
        return None;
    }
    let script = ctx.root.join("bench/casadi/sympy_ops.py");
    let alpha = alpha_deg.iter().map(|a| format!("{a}")).collect::<Vec<_>>().join(",");
    let key = fnv64(&[&read(&script).ok()?, alpha.as_bytes()]);
    let cache = ctx.out.join(format!("sympy_ops_{key}.json"));
    let v = match std::fs::read(&cache).ok().and_then(|b| serde_json::from_slice::<Value>(&b).ok()) {
        Some(v) => v,
        None => {
            eprintln!("bench: sympy cse of M_r + h_r (hips {alpha} deg), may take minutes…");
            match run(Command::new(&py.exe).arg(&script).arg("--alpha-deg").arg(&alpha)).and_then(|o| last_json(&o)) {
                Ok(v) => {
                    let _ = std::fs::write(&cache, v.to_string());
                    v
                }
                Err(e) => {
                    ctx.fail(format!("sympy_cse_ops: sympy_ops.py: {e}"));
                    return None;
                }
            }
        }
    };
    v["sympy_cse_ops"].as_u64()
}

/// The modelgen binary: `C3P_MODELGEN`, else `<target>/release/modelgen`, (re)built with
/// `cargo build --release -p modelgen` first so that it is never stale (a no-op when fresh).
pub fn modelgen_binary(ctx: &mut Ctx) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("C3P_MODELGEN") {
        return Some(PathBuf::from(p));
    }
    let bin = ctx.target.join("release/modelgen");
    eprintln!("bench: cargo build --release -p modelgen…");
    let r = run(ctx
        .cargo()
        .args(["build", "--quiet", "--release", "-p", "modelgen", "--bin", "modelgen"])
        .env("CARGO_TARGET_DIR", &ctx.target)
        .current_dir(&ctx.root));
    match r {
        Ok(_) if bin.exists() => Some(bin),
        Ok(_) => {
            ctx.fail(format!(
                "{} missing after building modelgen: generator_s and the N-caster growth are null",
                bin.display()
            ));
            None
        }
        Err(e) if bin.exists() => {
            ctx.note(format!(
                "building modelgen failed, using the existing (maybe stale) binary: {}",
                e.lines().last().unwrap_or("")
            ));
            Some(bin)
        }
        Err(e) => {
            ctx.fail(format!(
                "modelgen binary not available ({}): generator_s and the N-caster growth are null",
                e.lines().last().unwrap_or("")
            ));
            None
        }
    }
}

/// Runs `modelgen --robot <robot> --out <out>` `runs` times; returns the minimum wall time.
pub fn run_modelgen(bin: &Path, root: &Path, robot: &Path, out: &Path, runs: usize) -> Result<f64, String> {
    let mut best = f64::INFINITY;
    for _ in 0..runs.max(1) {
        let _ = std::fs::remove_dir_all(out);
        std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
        let (_, dt) = run_timed(Command::new(bin).arg("--robot").arg(robot).arg("--out").arg(out).current_dir(root))?;
        best = best.min(dt);
    }
    Ok(best)
}

/// Real-time factor of the fig9p scenario through fmpy, 1 ms communication steps, of the FMU
/// `name` in `target/fmu` (`C3P.fmu`, or the slip model's `C3Pslip.fmu`).
/// `fmi2GetDirectionalDerivative` through fmpy in ME (`bench/casadi/fmpy_dd.py`): the JSON
/// line (`first_column_us`, `per_column_us` of a whole Jacobian one known per call).
pub fn fmpy_dd(ctx: &mut Ctx, py: &Python, name: &str) -> Option<serde_json::Value> {
    let fmu = ctx.target.join("fmu").join(name);
    if !fmu.exists() || !py.has_fmpy {
        ctx.fail(format!("fmpy_dd: {} not built or fmpy not importable", fmu.display()));
        return None;
    }
    let script = ctx.root.join("bench/casadi/fmpy_dd.py");
    match run(Command::new(&py.exe).arg(&script).arg("--fmu").arg(&fmu)).and_then(|o| last_json(&o)) {
        Ok(v) => Some(v),
        Err(e) => {
            ctx.fail(format!("fmpy_dd: {name}: {e}"));
            None
        }
    }
}

pub fn fmpy_rtf(ctx: &mut Ctx, py: &Python, name: &str, stop_time: f64) -> Option<f64> {
    let fmu = ctx.target.join("fmu").join(name);
    if !fmu.exists() {
        ctx.fail(format!("fmpy_rtf: {} not built (run `cargo xtask fmu` first)", fmu.display()));
        return None;
    }
    if !py.has_fmpy {
        ctx.fail(format!("fmpy_rtf: fmpy not importable by {}", py.exe.display()));
        return None;
    }
    let script = ctx.root.join("bench/casadi/fmpy_rtf.py");
    let r =
        run(Command::new(&py.exe).arg(&script).arg("--fmu").arg(&fmu).arg("--stop-time").arg(format!("{stop_time}")))
            .and_then(|o| last_json(&o));
    match r {
        Ok(v) => v["rtf"].as_f64(),
        Err(e) => {
            ctx.fail(format!("fmpy_rtf: the fmpy run: {e}"));
            None
        }
    }
}
