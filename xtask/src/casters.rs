//! The stage of `cargo xtask test` that regenerates, builds and runs a 4- and a 6-caster FMU,
//! so that a description with other casters is known to go all the way through: for each of
//! `bench/robots/c4p.toml` and `c6p.toml` (the C3P's parameters, other casters), modelgen in
//! process, a variant of the workspace with that model (`variant.rs`, in
//! `target/tmp/casters/<name>`; `generated/src/c3p.rs` is not touched), the release cdylib and
//! the `descriptions` example built there (a target dir per variant,
//! `target/tmp/casters/target-<name>`), `C3P.fmu` and `C3P3.fmu` packaged as `cargo xtask fmu` packages
//! them (host linker, linux64 only) into `target/tmp/casters/<name>/fmu/`, validated with fmpy,
//! and `tests/test_n_casters.py` run on them (structure, an energy balance in mode 0).

use crate::platforms::{cargo_artifact, Platform};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The descriptions and their numbers of casters.
const VARIANTS: [(&str, usize); 2] = [("bench/robots/c4p.toml", 4), ("bench/robots/c6p.toml", 6)];

/// The FMUs of one variant.
struct Built {
    n: usize,
    fmu: PathBuf,
    fmu3: PathBuf,
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Generates, builds and packages the variant of `robot` (`n` casters).
fn build(root: &Path, robot: &str, n: usize) -> Result<Built, String> {
    let base = root.join("target/tmp/casters");
    let name = Path::new(robot).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ws = base.join(&name);
    crate::stage(&format!("{n} casters: modelgen {robot}, variant workspace target/tmp/casters/{name}"));
    let report = modelgen::run(&root.join(robot))?;
    let want = format!("pub const N_CASTERS: usize = {n};");
    if !report.generated.source.contains(&want) {
        return Err(format!("{robot}: the generated model has not {n} casters (no `{want}`)"));
    }
    crate::variant::create(root, &ws, &report.generated.source)?;

    crate::stage(&format!("{n} casters: cargo build --release -p c3p-fmu --lib --example descriptions"));
    // A target dir per variant: the cdylib's file name has no hash, so the two variants in one
    // target dir would overwrite each other's (and cargo does not copy a fresh one back).
    let target = base.join(format!("target-{name}"));
    let mut cmd = Command::new(crate::cargo());
    cmd.current_dir(&ws)
        .args(["build", "--release", "-p", "c3p-fmu", "--lib", "--example", "descriptions"])
        .arg("--message-format=json-render-diagnostics")
        .env("CARGO_TARGET_DIR", &target);
    let so = cargo_artifact(&mut cmd, "/libc3p_fmu.so")?;
    let texts_dir = ws.join("descriptions");
    crate::run(Command::new(target.join("release/examples/descriptions")).arg(&texts_dir))?;
    let texts = crate::Texts {
        xml: read(&texts_dir.join("modelDescription.xml"))?,
        xml3: read(&texts_dir.join("modelDescription3.xml"))?,
        html: read(&texts_dir.join("index.html"))?,
        html3: read(&texts_dir.join("index3.html"))?,
    };
    let bytes = std::fs::read(&so).map_err(|e| format!("cannot read {}: {e}", so.display()))?;
    let (fmu, _, fmu3, _) =
        crate::package_both(&ws.join("fmu"), crate::Model::NoSlip, &texts, &[(Platform::Linux64, bytes)], None)?;
    for f in [&fmu, &fmu3] {
        println!("    {}", crate::validate(root, f)?);
    }
    Ok(Built { n, fmu, fmu3 })
}

/// The stage: both variants built, then `tests/test_n_casters.py` on them with `py`. Prints its
/// own time (the first run builds the two variants cold, later runs rebuild only what changed).
pub fn test_stage(root: &Path, py: &Path) -> Result<(), String> {
    let t0 = Instant::now();
    let mut built = Vec::new();
    for (robot, n) in VARIANTS {
        built.push(build(root, robot, n)?);
    }
    let t_build = t0.elapsed().as_secs_f64();
    println!("    for pytest tests/test_n_casters.py on its own:");
    for b in &built {
        println!("      C3P_FMU_N{n}={}  C3P3_FMU_N{n}={}", b.fmu.display(), b.fmu3.display(), n = b.n);
    }
    crate::stage("python -m pytest tests/test_n_casters.py (the 4- and 6-caster FMUs)");
    let mut cmd = Command::new(py);
    cmd.current_dir(root).args(["-m", "pytest", "tests/test_n_casters.py", "-q"]).env("C3P_REQUIRE_N_CASTERS", "1");
    for b in &built {
        cmd.env(format!("C3P_FMU_N{}", b.n), &b.fmu).env(format!("C3P3_FMU_N{}", b.n), &b.fmu3);
    }
    crate::run(&mut cmd)?;
    let total = t0.elapsed().as_secs_f64();
    println!(
        "    N-caster stage: {total:.1} s ({t_build:.1} s generating and building, {:.1} s pytest)",
        total - t_build
    );
    Ok(())
}
