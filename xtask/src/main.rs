//! Project tasks.
//!
//! * `cargo xtask fmu [--all-platforms]` — build the cdylib in release (linux64; with
//!   `--all-platforms` also win64 and aarch64-linux, see `platforms.rs`), write
//!   modelDescription.xml and the documentation from the variable table, package
//!   `<workspace>/target/fmu/C3P.fmu`, check that the binary accepts the XML's GUID, and validate
//!   with fmpy when a python with fmpy is found.
//! * `cargo xtask regen [--check]` — regenerate (or check) `generated/src/c3p.rs`.
//! * `cargo xtask platforms [--packages]` — the three-platform FMU and only the platform tests
//!   (`--packages`: print the Debian packages they need).
//! * `cargo xtask lint` — `cargo doc --workspace --no-deps` and `cargo clippy --workspace
//!   --all-targets`, warnings denied.
//! * `cargo xtask test`  — cargo test --workspace, regen --check, lint, set up `tests/.venv` from
//!   `tests/requirements.txt` (and `examples/requirements.txt`), build and validate the FMU, run
//!   the Python suite; with the cross tools installed (`platforms::PLATFORM_PACKAGES`) the FMU
//!   has all three platforms and the platform stage runs win64 under wine, aarch64 under qemu.

mod load;
mod package;
mod platforms;
mod progress;
mod regen;
mod schema;
mod setup;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace").to_path_buf()
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn stage(msg: &str) {
    progress::stage(msg);
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let shown = format!("{cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed ({status})"))
    }
}

fn find_python(root: &Path) -> Option<PathBuf> {
    let venv = root.join("tests/.venv/bin/python");
    let candidates = [venv, PathBuf::from("python3")];
    candidates.into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import fmpy"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

const VALIDATE_PY: &str = "import sys\nfrom fmpy.validation import validate_fmu\nproblems = validate_fmu(sys.argv[1])\nfor p in problems:\n    print('   ', p)\nsys.exit(1 if problems else 0)\n";

/// Builds and packages the FMU (linux64, or all platforms); returns its path and binaries.
fn task_fmu(all_platforms: bool) -> Result<(PathBuf, Vec<platforms::Binary>), String> {
    let t0 = Instant::now();
    let root = workspace_root();
    let built = platforms::build_all(&root, all_platforms)?;
    let so = built[0].path.clone();
    let mut binaries = Vec::new();
    for b in &built {
        binaries.push((
            b.platform.zip_path(),
            std::fs::read(&b.path).map_err(|e| format!("cannot read {}: {e}", b.path.display()))?,
        ));
    }

    stage("writing modelDescription.xml and documentation/index.html from the variable table");
    let xml = c3p_fmu::model_description_xml();
    let html = c3p_fmu::documentation_html();
    let guid = c3p_fmu::guid();

    stage("reading modelDescription.xml back with fmi-schema (typed FMI 2.0 parse)");
    let nvars = c3p_fmu::variables::table().len();
    let schema_summary = schema::read_back(&xml, nvars, guid)?;
    println!("    {schema_summary}");

    stage("checking that the built binary accepts the description's GUID");
    load::check_binary(&so, guid)?;

    let out_dir = root.join("target/fmu");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let fmu = out_dir.join("C3P.fmu");
    stage(&format!("packaging {}", fmu.display()));
    let mut entries: Vec<(&str, &[u8])> = vec![("modelDescription.xml", xml.as_bytes())];
    entries.extend(binaries.iter().map(|(p, b)| (p.as_str(), b.as_slice())));
    entries.push(("documentation/index.html", html.as_bytes()));
    let bytes = package::write_zip(&entries)?;
    // Reproducible: the same inputs give the same archive (the test of package.rs checks more).
    let again = package::write_zip(&entries)?;
    if again != bytes {
        return Err("packaging is not reproducible: two archives of the same files differ".into());
    }
    let tmp = out_dir.join("C3P.fmu.tmp");
    std::fs::write(&tmp, &bytes).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &fmu).map_err(|e| format!("cannot move {} into place: {e}", tmp.display()))?;
    // Unpacked copies next to it, for reading.
    let _ = std::fs::write(out_dir.join("modelDescription.xml"), &xml);
    let _ = std::fs::write(out_dir.join("index.html"), &html);

    let validation = match find_python(&root) {
        None => "skipped (no python with fmpy found: tests/.venv/bin/python, python3)".to_string(),
        Some(py) => {
            stage(&format!("validating with fmpy ({})", py.display()));
            let ok = Command::new(&py)
                .args(["-c", VALIDATE_PY])
                .arg(&fmu)
                .status()
                .map_err(|e| format!("cannot run {}: {e}", py.display()))?
                .success();
            if !ok {
                return Err(format!("fmpy.validate_fmu reported problems in {}", fmu.display()));
            }
            "fmpy validate_fmu: no problems".to_string()
        }
    };
    println!();
    println!("C3P.fmu    {}", fmu.display());
    println!("size       {} bytes ({} KiB)", bytes.len(), bytes.len() / 1024);
    println!("sha256     {}", sha256_file(&fmu).unwrap_or_default());
    println!("variables  {nvars}");
    println!("schema     {schema_summary}");
    for b in &built {
        println!("binary     {}", platforms::describe(b));
    }
    println!("guid       {guid}");
    println!("validation {validation}");
    println!("time       {:.1} s", t0.elapsed().as_secs_f64());
    Ok((fmu, built))
}

fn sha256_file(p: &Path) -> Option<String> {
    use sha2::{Digest, Sha256};
    std::fs::read(p).ok().map(|b| format!("{:x}", Sha256::digest(&b)))
}

fn task_test() -> Result<(), String> {
    let root = workspace_root();
    stage("system packages (dpkg-query; apt-get install as root when missing)");
    println!("    {}", setup::ensure_system_packages()?);

    stage("cargo test --workspace");
    run(Command::new(cargo()).current_dir(&root).args(["test", "--workspace"]))?;

    stage("regen --check: generated/src/c3p.rs is what modelgen emits from robots/c3p.toml");
    regen::run(&["--check".to_string()])?;

    task_lint()?;

    let venv = root.join("tests/.venv");
    let py = venv.join("bin/python");
    if !py.exists() {
        stage("creating tests/.venv (python3 -m venv)");
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    // tests/requirements.txt, and examples/requirements.txt (the suite smoke-tests the examples).
    let reqs: Vec<PathBuf> = ["tests/requirements.txt", "examples/requirements.txt"]
        .iter()
        .map(|r| root.join(r))
        .filter(|p| p.exists() || p.ends_with("tests/requirements.txt"))
        .collect();
    let stamp = venv.join(".requirements.sha256");
    let mut want = String::new();
    for r in &reqs {
        want.push_str(&sha256_file(r).ok_or_else(|| format!("cannot read {}", r.display()))?);
        want.push('\n');
    }
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(want.as_str()) {
        let names: Vec<String> =
            reqs.iter().map(|r| r.strip_prefix(&root).unwrap_or(r).display().to_string()).collect();
        stage(&format!("pip install -r {}", names.join(" -r ")));
        let mut cmd = Command::new(&py);
        cmd.args(["-m", "pip", "install", "--disable-pip-version-check", "-q"]);
        for r in &reqs {
            cmd.arg("-r").arg(r);
        }
        run(&mut cmd)?;
        let _ = std::fs::write(&stamp, &want);
    } else {
        stage("tests/.venv is up to date with the requirements");
    }

    // After the venv, so that the FMU is validated with its fmpy.
    // The glibc-2.17 linker (PyPI) for linux64; all platforms when the cross tools are installed.
    platforms::ensure_zig_venv(&root)?;
    let all_platforms = platforms::missing_tools().is_empty();
    let (fmu, binaries) = task_fmu(all_platforms)?;

    stage("python -m pytest tests -q");
    run(Command::new(&py).current_dir(&root).args(["-m", "pytest", "tests", "-q"]).env("C3P_FMU", &fmu))?;

    // The benchmarks decide nothing here; the smoke run only keeps them from rotting.
    stage("benchmark smoke run (cargo xtask bench --smoke); figures are not pass/fail");
    task_bench(&["--smoke".to_string()])?;

    // win64 under wine, aarch64-linux under qemu: bit-identical to linux64 (platforms.rs).
    platforms::test_stage(&root, &binaries, c3p_fmu::guid())?;
    progress::summary("cargo xtask test: all tests passed");
    Ok(())
}

/// `cargo xtask lint`: rustdoc and clippy over the whole workspace, warnings denied (so they stay
/// at zero). Rustdoc's usual one: a unit in brackets such as `[kg]` is read as a link; write
/// `(kg)`, or `\[P\]` for a citation.
fn task_lint() -> Result<(), String> {
    let root = workspace_root();
    stage("cargo doc --workspace --no-deps, warnings denied (RUSTDOCFLAGS=-D warnings)");
    run(Command::new(cargo())
        .current_dir(&root)
        .args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings"))?;
    stage("cargo clippy --workspace --all-targets -- -D warnings");
    let clippy = ["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"];
    run(Command::new(cargo()).current_dir(&root).args(clippy))
}

/// `cargo xtask bench [--smoke]`: the c3p-bench binary (table + target/bench/summary.json).
fn task_bench(args: &[String]) -> Result<(), String> {
    let root = workspace_root();
    stage(&format!("cargo run --release -p c3p-bench -- {}", args.join(" ")));
    run(Command::new(cargo()).current_dir(&root).args(["run", "--release", "-p", "c3p-bench", "--"]).args(args))
}

fn usage() -> String {
    "usage: cargo xtask <fmu [--all-platforms] | regen [--check] [--robot FILE] | test | lint | platforms [--packages] | bench [--smoke]>".into()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => task_fmu(args[1..].iter().any(|a| a == "--all-platforms")).map(|_| ()),
        Some("regen") => regen::run(&args[1..]),
        Some("test") => task_test(),
        Some("lint") => task_lint(),
        Some("platforms") if args.get(1).map(String::as_str) == Some("--packages") => {
            println!("{}", platforms::PLATFORM_PACKAGES.join(" "));
            Ok(())
        }
        Some("platforms") => {
            task_fmu(true).and_then(|(_, b)| platforms::test_stage(&workspace_root(), &b, c3p_fmu::guid()))
        }
        Some("bench") => task_bench(&args[1..]),
        _ => Err(usage()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}
