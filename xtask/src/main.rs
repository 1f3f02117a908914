//! Project tasks.
//!
//! * `cargo xtask fmu [--all-platforms]` — build the cdylib in release (linux64; with
//!   `--all-platforms` also win64, aarch64-linux and macOS, see `platforms/`), write
//!   modelDescription.xml and the documentation from the variable table, package
//!   `<workspace>/target/fmu/C3P.fmu`, check that the binary accepts the XML's GUID, and validate
//!   with fmpy when a python with fmpy is found.
//! * `cargo xtask regen [--check]` — regenerate (or check) `generated/src/c3p.rs`.
//! * `cargo xtask platforms [--packages]` — the all-platform FMUs and only the platform tests
//!   (`--packages`: print the Debian packages they need).
//! * `cargo xtask casters` — only the N-caster stage of `cargo xtask test` (`casters.rs`): the
//!   4- and 6-caster FMUs from `bench/robots/`, built in a variant workspace and tested.
//! * `cargo xtask wheel` — the Python package `c3p` (crate `python/`) built by maturin (from
//!   PyPI, into `target/wheel-venv`) into `target/wheels/c3p-*.whl` (`wheel.rs`); `--test`: only
//!   the package stage of `cargo xtask test` (needs `tests/.venv` and the built FMU);
//!   `--all-platforms`: also the aarch64-linux wheel (`target/wheels/aarch64-linux/`).
//! * `cargo xtask lint` — `cargo fmt --check`, `cargo doc --workspace --no-deps` and `cargo
//!   clippy --workspace --all-targets`, warnings denied.
//! * `cargo xtask test`  — cargo test --workspace, regen --check, lint, set up `tests/.venv` from
//!   `tests/requirements.txt` (and `examples/requirements.txt`), build and validate the FMU, run
//!   the Python suite, build the `c3p` wheel, install it and run `python/tests` (`wheel.rs`),
//!   regenerate, build and test a 4- and a 6-caster FMU (`casters.rs`); with
//!   the cross tools installed (`platforms::PLATFORM_PACKAGES`) the FMUs have all platforms
//!   and the platform stage runs win64 under wine, aarch64 under qemu, and checks the macOS
//!   dylibs statically.

mod casters;
mod load;
mod model;
mod package;
mod platforms;
mod progress;
mod regen;
mod schema;
mod setup;
mod variant;
mod wheel;

use model::Model;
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

/// Writes one FMU archive (reproducibly) into `out_dir`; returns its path and size.
fn package_fmu(out_dir: &Path, name: &str, entries: &[(&str, &[u8])]) -> Result<(PathBuf, usize), String> {
    let fmu = out_dir.join(name);
    stage(&format!("packaging {}", fmu.display()));
    let bytes = package::write_zip(entries)?;
    // Reproducible: the same inputs give the same archive (the test of package.rs checks more).
    let again = package::write_zip(entries)?;
    if again != bytes {
        return Err(format!("packaging {name} is not reproducible: two archives of the same files differ"));
    }
    let tmp = out_dir.join(format!("{name}.tmp"));
    std::fs::write(&tmp, &bytes).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &fmu).map_err(|e| format!("cannot move {} into place: {e}", tmp.display()))?;
    Ok((fmu, bytes.len()))
}

/// fmpy's `validate_fmu` on `fmu` (both FMI versions).
fn validate(root: &Path, fmu: &Path) -> Result<String, String> {
    match find_python(root) {
        None => Ok("skipped (no python with fmpy found: tests/.venv/bin/python, python3)".to_string()),
        Some(py) => {
            stage(&format!("validating {} with fmpy ({})", fmu.display(), py.display()));
            let ok = Command::new(&py)
                .args(["-c", VALIDATE_PY])
                .arg(fmu)
                .status()
                .map_err(|e| format!("cannot run {}: {e}", py.display()))?
                .success();
            if !ok {
                return Err(format!("fmpy.validate_fmu reported problems in {}", fmu.display()));
            }
            Ok("fmpy validate_fmu: no problems".to_string())
        }
    }
}

/// The FMUs of one model as `cargo xtask fmu` built them.
pub struct Built {
    pub model: Model,
    /// FMI 2.0 and FMI 3.0.
    pub fmu: PathBuf,
    pub fmu3: PathBuf,
    pub binaries: Vec<platforms::Binary>,
    /// The macOS dylibs (with `--all-platforms`).
    pub darwin: Option<platforms::DarwinBinaries>,
    /// The identity the descriptions were written with (the binary accepts it).
    pub guid: String,
    pub token: String,
}

/// Builds and packages the FMUs of both models (`C3P.fmu`, `C3P3.fmu`, `C3Pslip.fmu`,
/// `C3Pslip3.fmu`; linux64, or all platforms) into `target/fmu`.
fn task_fmu(all_platforms: bool) -> Result<Vec<Built>, String> {
    let t0 = Instant::now();
    let root = workspace_root();
    let mut out = Vec::new();
    for model in Model::ALL {
        out.push(build_model(&root, model, all_platforms)?);
    }
    println!("time       {:.1} s (both models)", t0.elapsed().as_secs_f64());
    Ok(out)
}

/// The `key=value` lines of the descriptions example's `identity.txt`.
fn identity_value<'a>(text: &'a str, key: &str) -> Result<&'a str, String> {
    text.lines()
        .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        .ok_or_else(|| format!("identity.txt has no {key}"))
}

/// One model's binaries, its descriptions (written by the `descriptions` example of the same
/// build, from its variable table), the checks of both against each other, and its two FMUs.
fn build_model(root: &Path, model: Model, all_platforms: bool) -> Result<Built, String> {
    let t0 = Instant::now();
    let id = model.identifier();
    let platforms::ModelBuild { binaries: built, darwin, descriptions } =
        platforms::build_all(root, all_platforms, model)?;
    let so = built[0].path.clone();
    let mut binaries = Vec::new();
    for b in &built {
        let bytes = std::fs::read(&b.path).map_err(|e| format!("cannot read {}: {e}", b.path.display()))?;
        binaries.push((b.platform, bytes));
    }

    stage(&format!(
        "{id}: modelDescription.xml (FMI 2.0 and 3.0) and documentation/index.html from the variable table"
    ));
    let texts_dir = root.join("target/fmu/descriptions").join(id);
    run(Command::new(&descriptions).arg(&texts_dir))?;
    let read = |name: &str| {
        let p = texts_dir.join(name);
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    };
    let identity = read("identity.txt")?;
    let texts = Texts {
        xml: read("modelDescription.xml")?,
        xml3: read("modelDescription3.xml")?,
        html: read("index.html")?,
        html3: read("index3.html")?,
    };
    let guid = identity_value(&identity, "guid")?.to_string();
    let token = identity_value(&identity, "instantiationToken")?.to_string();
    let count = |key: &str| -> Result<usize, String> {
        identity_value(&identity, key)?.parse().map_err(|e| format!("identity.txt {key}: {e}"))
    };
    let (nvars, nvars3) = (count("variables")?, count("variables3")?);

    stage(&format!("{id}: reading modelDescription.xml back with fmi-schema (typed FMI 2.0 and 3.0 parses)"));
    let schema_summary = schema::read_back(&texts.xml, nvars, &guid)?;
    println!("    {schema_summary}");
    let schema3_summary = schema::read_back3(&texts.xml3, nvars3, &token)?;
    println!("    {schema3_summary}");

    stage(&format!("{id}: checking that the built binary accepts the description's GUID and instantiationToken"));
    load::check_binary(&so, &guid, &token)?;

    let (fmu, size, fmu3, size3) = package_both(&root.join("target/fmu"), model, &texts, &binaries, darwin.as_ref())?;

    let validation = validate(root, &fmu)?;
    let validation3 = validate(root, &fmu3)?;
    let [name2, name3] = model.fmu_names();
    println!();
    println!("{name2:<14} {} (FMI 2.0)", fmu.display());
    println!("size           {size} bytes ({} KiB)", size / 1024);
    println!("sha256         {}", sha256_file(&fmu).unwrap_or_default());
    println!("variables      {nvars}");
    println!("schema         {schema_summary}");
    println!("guid           {guid}");
    println!("validation     {validation}");
    println!("{name3:<14} {} (FMI 3.0)", fmu3.display());
    println!("size           {size3} bytes ({} KiB)", size3 / 1024);
    println!("sha256         {}", sha256_file(&fmu3).unwrap_or_default());
    println!("variables      {nvars3}");
    println!("schema         {schema3_summary}");
    println!("token          {token}");
    println!("validation     {validation3}");
    for b in &built {
        println!("binary         {}", platforms::describe(b));
    }
    if let Some(d) = &darwin {
        for line in platforms::describe_darwin(d, &built[0].path)? {
            println!("binary         {line}");
        }
    }
    println!("time           {:.1} s", t0.elapsed().as_secs_f64());
    Ok(Built { model, fmu, fmu3, binaries: built, darwin, guid, token })
}

/// What the FMUs hold beside the binaries: modelDescription.xml and documentation/index.html of
/// FMI 2.0 and 3.0, as written from a variable table.
struct Texts {
    xml: String,
    xml3: String,
    html: String,
    html3: String,
}

/// Packages `model`'s two FMUs (`C3P.fmu` and `C3P3.fmu`, or the slip model's) into `out_dir`
/// around `binaries` and the darwin dylibs, with unpacked copies of the descriptions beside them
/// (for reading); returns both paths and sizes.
fn package_both(
    out_dir: &Path,
    model: Model,
    t: &Texts,
    binaries: &[(platforms::Platform, Vec<u8>)],
    darwin: Option<&platforms::DarwinBinaries>,
) -> Result<(PathBuf, usize, PathBuf, usize), String> {
    std::fs::create_dir_all(out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let mut files2: Vec<(String, Vec<u8>)> = binaries.iter().map(|(p, b)| (p.zip_path(model), b.clone())).collect();
    let mut files3: Vec<(String, Vec<u8>)> = binaries.iter().map(|(p, b)| (p.zip_path3(model), b.clone())).collect();
    if let Some(d) = darwin {
        let read = |(entry, path): (String, PathBuf)| {
            std::fs::read(&path).map(|bytes| (entry, bytes)).map_err(|e| format!("cannot read {}: {e}", path.display()))
        };
        let (d2, d3) = d.entries();
        files2.extend(d2.into_iter().map(read).collect::<Result<Vec<_>, _>>()?);
        files3.extend(d3.into_iter().map(read).collect::<Result<Vec<_>, _>>()?);
    }
    let [name2, name3] = model.fmu_names();
    let (fmu, size) = package_fmu(out_dir, &name2, &fmu_entries(&t.xml, &t.html, &files2))?;
    let (fmu3, size3) = package_fmu(out_dir, &name3, &fmu_entries(&t.xml3, &t.html3, &files3))?;
    if model == Model::NoSlip {
        for (name, text) in [
            ("modelDescription.xml", &t.xml),
            ("modelDescription3.xml", &t.xml3),
            ("index.html", &t.html),
            ("index3.html", &t.html3),
        ] {
            let _ = std::fs::write(out_dir.join(name), text);
        }
    }
    Ok((fmu, size, fmu3, size3))
}

/// The entries of one FMU in archive order: the description, the binaries, the documentation.
fn fmu_entries<'a>(xml: &'a str, html: &'a str, binaries: &'a [(String, Vec<u8>)]) -> Vec<(&'a str, &'a [u8])> {
    let mut e: Vec<(&str, &[u8])> = vec![("modelDescription.xml", xml.as_bytes())];
    e.extend(binaries.iter().map(|(p, b)| (p.as_str(), b.as_slice())));
    e.push(("documentation/index.html", html.as_bytes()));
    e
}

fn sha256_file(p: &Path) -> Option<String> {
    use sha2::{Digest, Sha256};
    std::fs::read(p).ok().map(|b| format!("{:x}", Sha256::digest(&b)))
}

fn task_test() -> Result<(), String> {
    let root = workspace_root();
    stage("system packages (dpkg-query; apt-get install as root when missing)");
    println!("    {}", setup::ensure_system_packages()?);

    stage("cargo test --workspace --features c3p-generated/slip (but c3p-stress-slip)");
    // with the slip model (a feature of c3p-generated, off for the no-slip FMUs) and its tests
    let workspace = ["test", "--workspace", "--features", "c3p-generated/slip", "--exclude", "c3p-stress-slip"];
    run(Command::new(cargo()).current_dir(&root).args(workspace))?;

    // The slip FMUs' fuzzing (issue 29) runs Rodas4 on the generated Jacobian thousands of times:
    // 1 min optimised, a quarter of an hour in debug. The release dependencies are those the
    // bench builds too.
    stage("cargo test --release -p c3p-stress-slip (fuzzing of C3Pslip.fmu and C3Pslip3.fmu under FP traps)");
    run(Command::new(cargo()).current_dir(&root).args(["test", "--release", "-p", "c3p-stress-slip"]))?;

    stage("regen --check: generated/src/c3p.rs and c3p_slip.rs are what modelgen emits from robots/c3p.toml and c3p-slip.toml");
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
    let built = task_fmu(all_platforms)?;
    let fmu = built[0].fmu.clone();

    stage("python -m pytest tests -q");
    // test_n_casters.py runs in the next stage, on the FMUs it builds.
    let pytest = ["-m", "pytest", "tests", "-q", "--ignore=tests/test_n_casters.py"];
    let mut cmd = Command::new(&py);
    cmd.current_dir(&root).args(pytest).env("C3P_FMU", &fmu).env("C3P3_FMU", &built[0].fmu3);
    run(cmd.env("C3PSLIP_FMU", &built[1].fmu).env("C3PSLIP3_FMU", &built[1].fmu3))?;

    // The Python package: wheel built (maturin), installed into tests/.venv, tested (wheel.rs).
    wheel::test_stage(&root, &py, &fmu)?;

    // bench/robots/c4p.toml and c6p.toml regenerated, built and run as FMUs (casters.rs).
    casters::test_stage(&root, &py)?;

    // The benchmarks decide nothing here; the smoke run only keeps them from rotting.
    stage("benchmark smoke run (cargo xtask bench --smoke); figures are not pass/fail");
    task_bench(&["--smoke".to_string()])?;

    // win64 under wine, aarch64-linux under qemu: bit-identical to linux64 (platforms/).
    platforms::test_stage(&root, &built)?;
    progress::summary("cargo xtask test: all tests passed");
    Ok(())
}

/// `cargo xtask lint`: formatting, rustdoc and clippy over the whole workspace, warnings denied
/// (so they stay at zero; the generated module is `#[rustfmt::skip]`, prettyplease formats it).
/// Rustdoc's usual one: a unit in brackets such as `[kg]` is read as a link; write `(kg)`, or
/// `\[P\]` for a citation.
fn task_lint() -> Result<(), String> {
    let root = workspace_root();
    stage("cargo fmt --all --check");
    run(Command::new(cargo()).current_dir(&root).args(["fmt", "--all", "--check"]))?;
    stage("cargo doc --workspace --no-deps, warnings denied (RUSTDOCFLAGS=-D warnings)");
    run(Command::new(cargo())
        .current_dir(&root)
        .args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings"))?;
    stage("cargo clippy --workspace --all-targets --features c3p-generated/slip -- -D warnings");
    let clippy = ["clippy", "--workspace", "--all-targets", "--features", "c3p-generated/slip", "--", "-D", "warnings"];
    run(Command::new(cargo()).current_dir(&root).args(clippy))
}

/// `cargo xtask bench [--smoke]`: the c3p-bench binary (table + target/bench/summary.json), then
/// the Python package's figures (`bench/c3p_package.py` -> target/bench/c3p_package.json) with
/// the wheel of this tree (built and installed into tests/.venv first, so the figures are of
/// this code) against `target/fmu/C3P.fmu` through fmpy. A figure that cannot be produced is an
/// error: no tests/.venv with fmpy, no FMU, fewer than 2 cpus, or any figure the script cannot
/// measure.
fn task_bench(args: &[String]) -> Result<(), String> {
    let root = workspace_root();
    stage(&format!("cargo run --release -p c3p-bench -- {}", args.join(" ")));
    run(Command::new(cargo()).current_dir(&root).args(["run", "--release", "-p", "c3p-bench", "--"]).args(args))?;
    let py = root.join("tests/.venv/bin/python");
    let fmu = root.join("target/fmu/C3P.fmu");
    let has_fmpy = Command::new(&py)
        .args(["-c", "import fmpy"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !has_fmpy {
        return Err(format!(
            "the c3p package's figures need {} with fmpy (`cargo xtask test` makes it: python3 -m venv tests/.venv, pip install -r tests/requirements.txt)",
            py.display()
        ));
    }
    if !fmu.is_file() {
        return Err(format!("the c3p package's figures need {} (`cargo xtask fmu`)", fmu.display()));
    }
    wheel::install(&root, &py)?;
    stage("python bench/c3p_package.py: the c3p package against fmpy and the bare runtime");
    let mut cmd = Command::new(&py);
    cmd.current_dir(&root).arg("bench/c3p_package.py").arg("--fmu").arg(&fmu);
    cmd.arg("--json").arg(root.join("target/bench/c3p_package.json"));
    if args.iter().any(|a| a == "--smoke") {
        cmd.arg("--smoke");
    }
    run(&mut cmd)
}

/// `cargo xtask casters`: only the N-caster stage of `cargo xtask test` (needs `tests/.venv`).
fn task_casters() -> Result<(), String> {
    let root = workspace_root();
    let py = root.join("tests/.venv/bin/python");
    if !py.exists() {
        return Err(format!(
            "{} missing: `cargo xtask test` makes it (or python3 -m venv, pip install -r tests/requirements.txt)",
            py.display()
        ));
    }
    casters::test_stage(&root, &py)?;
    progress::summary("cargo xtask casters: the 4- and 6-caster FMUs pass");
    Ok(())
}

fn usage() -> String {
    "usage: cargo xtask <fmu [--all-platforms] | regen [--check] [--robot FILE] | test | lint | platforms [--packages] | bench [--smoke] | casters | wheel [--test | --all-platforms]>".into()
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
        Some("platforms") => task_fmu(true).and_then(|b| platforms::test_stage(&workspace_root(), &b)),
        Some("bench") => task_bench(&args[1..]),
        Some("casters") => task_casters(),
        Some("wheel") if args.get(1).map(String::as_str) == Some("--test") => wheel::task_test(&workspace_root()),
        Some("wheel") if args.get(1).map(String::as_str) == Some("--all-platforms") => {
            wheel::build_all_platforms(&workspace_root()).map(|_| ())
        }
        Some("wheel") => wheel::build(&workspace_root()).map(|_| ()),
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
