//! How cost grows with the number of casters: regenerate the model for a 4- and a 6-caster
//! description into a temporary crate, build a runner crate against it that includes this
//! bench's harness and driver verbatim (`#[path]`), and run it against CasADi built for the same
//! hip angles.

use crate::sides::{casadi_build, generated_ops, robot_alpha_deg, run_modelgen};
use crate::util::{last_json, run, Ctx, Python};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// One row of the growth table.
#[derive(Debug, Clone, Default)]
pub struct Row {
    pub name: String,
    pub n_casters: usize,
    pub mr_hr_ops: Option<usize>,
    pub rhs_ops: Option<usize>,
    pub casadi_mr_hr_ops: Option<u64>,
    pub casadi_rhs_ops: Option<u64>,
    pub mr_hr_ns: Option<f64>,
    pub rhs_ns: Option<f64>,
    pub casadi_mr_hr_ns: Option<f64>,
    pub casadi_rhs_ns: Option<f64>,
    /// Median and IQR of the per-repetition ratios rhs / casadi_rhs.
    pub rhs_ratio: Option<f64>,
    pub rhs_ratio_iqr: Option<f64>,
    pub generator_s: Option<f64>,
    pub max_rel_err: Option<f64>,
}

impl Row {
    pub fn to_json(&self) -> Value {
        json!({
            "robot": self.name, "n_casters": self.n_casters,
            "mr_hr_ops": self.mr_hr_ops, "rhs_ops": self.rhs_ops,
            "casadi_mr_hr_ops": self.casadi_mr_hr_ops, "casadi_rhs_ops": self.casadi_rhs_ops,
            "mr_hr_ns": self.mr_hr_ns, "rhs_ns": self.rhs_ns,
            "casadi_mr_hr_ns": self.casadi_mr_hr_ns, "casadi_rhs_ns": self.casadi_rhs_ns,
            "rhs_ratio": self.rhs_ratio, "rhs_ratio_iqr": self.rhs_ratio_iqr,
            "generator_s": self.generator_s, "max_rel_err": self.max_rel_err,
        })
    }
}

fn copy_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()))?;
        } else {
            std::fs::copy(&p, to.join(e.file_name()))?;
        }
    }
    Ok(())
}

fn rs_files(dir: &Path, acc: &mut Vec<PathBuf>) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                rs_files(&p, acc);
            } else if p.extension().is_some_and(|x| x == "rs") {
                acc.push(p);
            }
        }
    }
}

/// Turns whatever `modelgen --out` wrote into a standalone crate `c3p-generated` at `gen`:
/// a source tree with a lib.rs is taken as it is; a lone emitted file becomes a module
/// re-exported by a lib.rs, as in the workspace's generated/ crate. Returns the src dir.
pub fn make_generated_crate(emitted: &Path, gen: &Path) -> Result<PathBuf, String> {
    let mut files = Vec::new();
    rs_files(emitted, &mut files);
    if files.is_empty() {
        return Err(format!("modelgen wrote no .rs file into {}", emitted.display()));
    }
    let _ = std::fs::remove_dir_all(gen);
    let src = gen.join("src");
    let e = |e: std::io::Error| e.to_string();
    if let Some(lib) = files.iter().find(|p| p.file_name().is_some_and(|n| n == "lib.rs")) {
        copy_dir(lib.parent().unwrap(), &src).map_err(e)?;
    } else {
        // The largest file is the model; there should be only one.
        let main = files.iter().max_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)).unwrap();
        std::fs::create_dir_all(&src).map_err(e)?;
        std::fs::copy(main, src.join("c3p.rs")).map_err(e)?;
        std::fs::write(src.join("lib.rs"), "mod c3p;\npub use c3p::*;\n").map_err(e)?;
    }
    std::fs::write(
        gen.join("Cargo.toml"),
        "[package]\nname = \"c3p-generated\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n[lib]\npath = \"src/lib.rs\"\n\n[workspace]\n",
    )
    .map_err(e)?;
    Ok(src)
}

/// Writes the runner crate (depends on `../gen`, includes bench/src/{harness,casadi_so,driver}.rs).
fn make_runner(ctx: &Ctx, runner: &Path) -> Result<(), String> {
    let bench_src = ctx.root.join("bench/src");
    let src = runner.join("src");
    std::fs::create_dir_all(&src).map_err(|e| e.to_string())?;
    let cargo = "[package]\nname = \"c3p-bench-runner\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
        [dependencies]\nc3p-generated = { path = \"../gen\" }\nlibloading = \"0.8\"\n\n[workspace]\n\n\
        [profile.release]\nopt-level = 3\ncodegen-units = 1\npanic = \"unwind\"\n\n\
        [profile.release.package.c3p-generated]\nopt-level = 2\n"; // as in the workspace Cargo.toml
    let p = |f: &str| format!("{:?}", bench_src.join(f).to_string_lossy());
    let main = format!(
        "// Written by c3p-bench (bench/src/growth.rs); runs the bench's driver against ../gen.\n\
         #![allow(dead_code)]\n\
         #[path = {}] mod harness;\n#[path = {}] mod casadi_so;\n#[path = {}] mod driver;\n\n\
         fn main() {{\n    let a: Vec<String> = std::env::args().collect();\n    \
         let plan = if a.get(2).is_some_and(|s| s == \"smoke\") {{ harness::Plan::SMOKE }} else {{ harness::Plan::FULL }};\n    \
         match driver::run(std::path::Path::new(&a[1]), plan) {{\n        \
         Ok(m) => println!(\"{{}}\", m.to_json()),\n        \
         Err(e) => {{ eprintln!(\"{{e}}\"); std::process::exit(1) }}\n    }}\n}}\n",
        p("harness.rs"),
        p("casadi_so.rs"),
        p("driver.rs")
    );
    std::fs::write(runner.join("Cargo.toml"), cargo).map_err(|e| e.to_string())?;
    std::fs::write(src.join("main.rs"), main).map_err(|e| e.to_string())?;
    Ok(())
}

/// Measures one N-caster description end to end. `modelgen` is the generator binary.
pub fn measure(ctx: &mut Ctx, py: &Python, modelgen: &Path, robot: &Path) -> Result<Row, String> {
    let name = robot.file_stem().unwrap().to_string_lossy().into_owned();
    let alpha = robot_alpha_deg(robot)?;
    let mut row = Row { name: name.clone(), n_casters: alpha.len(), ..Row::default() };

    let cas = casadi_build(ctx, py, &alpha)?;
    row.casadi_mr_hr_ops = cas.info["mr_hr_ops"].as_u64();
    row.casadi_rhs_ops = cas.info["rhs_ops"].as_u64();

    let dir = ctx.out.join("grow").join(&name);
    let emitted = dir.join("emitted");
    eprintln!("bench: modelgen for {name} ({} casters)…", alpha.len());
    row.generator_s = Some(run_modelgen(modelgen, &ctx.root, robot, &emitted, if ctx.smoke { 1 } else { 3 })?);
    let src = make_generated_crate(&emitted, &dir.join("gen"))?;
    let (m, r) = generated_ops(&src);
    row.mr_hr_ops = m;
    row.rhs_ops = r;

    let runner = dir.join("runner");
    make_runner(ctx, &runner)?;
    let tdir = ctx.out.join("grow").join("target");
    eprintln!("bench: building the {name} runner…");
    run(ctx
        .cargo()
        .args(["build", "--quiet", "--release", "--manifest-path"])
        .arg(runner.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &tdir))?;
    let exe = tdir.join("release/c3p-bench-runner");
    let mut cmd = std::process::Command::new(&exe);
    cmd.arg(&cas.so);
    if ctx.smoke {
        cmd.arg("smoke");
    }
    let v = last_json(&run(&mut cmd)?)?;
    row.mr_hr_ns = v["mr_hr_ns"].as_f64();
    row.rhs_ns = v["rhs_ns"].as_f64();
    row.casadi_mr_hr_ns = v["casadi_mr_hr_ns"].as_f64();
    row.casadi_rhs_ns = v["casadi_rhs_ns"].as_f64();
    row.rhs_ratio = v["rhs_ratio"].as_f64();
    row.rhs_ratio_iqr = v["rhs_ratio_iqr"].as_f64();
    row.max_rel_err = v["max_rel_err"].as_f64();
    if v["agree"] != Value::Bool(true) {
        ctx.note(format!("{name}: generated and CasADi disagree (max rel err {:?})", row.max_rel_err));
    }
    Ok(row)
}
