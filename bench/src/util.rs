//! Small helpers of the bench binary: paths, hashing, processes, the Python environment.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// FNV-1a 64: a stable hash for cache keys (std's hasher is not stable across releases).
pub fn fnv64(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.iter().chain(&[0xffu8]) {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, no dependencies).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

pub fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("read {}: {e}", path.display()))
}

/// Runs a command, returns stdout; on failure the error carries the tail of stderr.
pub fn run(cmd: &mut Command) -> Result<String, String> {
    let out = cmd.output().map_err(|e| format!("cannot start {:?}: {e}", cmd.get_program()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(15).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        return Err(format!("{:?} failed ({}):\n{}", cmd.get_program(), out.status, tail.join("\n")));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Like [`run`] and also returns the wall time in seconds.
pub fn run_timed(cmd: &mut Command) -> Result<(String, f64), String> {
    let t0 = Instant::now();
    let out = run(cmd)?;
    Ok((out, t0.elapsed().as_secs_f64()))
}

/// The last line of a script's stdout that parses as a JSON object.
pub fn last_json(stdout: &str) -> Result<serde_json::Value, String> {
    stdout
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str::<serde_json::Value>(l.trim()).ok().filter(|v| v.is_object()))
        .ok_or_else(|| format!("no JSON line in output:\n{stdout}"))
}

/// Everything the bench needs to know about where it runs.
pub struct Ctx {
    /// Workspace root (the directory holding the top-level Cargo.toml).
    pub root: PathBuf,
    /// Workspace target directory (that of the running binary).
    pub target: PathBuf,
    /// `<target>/bench`: summary.json, caches, the venv, the N-caster crates.
    pub out: PathBuf,
    pub smoke: bool,
    /// Why a figure is null or what to know about it (`notes` in summary.json).
    pub notes: Vec<String>,
    /// The figures that could not be produced: the run exits non-zero naming them.
    pub failures: Vec<String>,
}

impl Ctx {
    pub fn new(smoke: bool) -> Ctx {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
        // <target>/<profile>/c3p-bench -> <target>
        let target = std::env::current_exe()
            .ok()
            .and_then(|p| p.parent().and_then(|p| p.parent()).map(Path::to_path_buf))
            .filter(|t| t.is_dir())
            .unwrap_or_else(|| root.join("target"));
        let out = target.join("bench");
        std::fs::create_dir_all(&out).expect("create <target>/bench");
        Ctx { root, target, out, smoke, notes: Vec::new(), failures: Vec::new() }
    }

    pub fn note(&mut self, s: impl Into<String>) {
        let s = s.into();
        eprintln!("note: {s}");
        self.notes.push(s);
    }

    /// A figure that cannot be produced: noted (summary.json says why it is null) and a
    /// failure of the run, which still writes the table and the summary, then exits 1.
    pub fn fail(&mut self, s: impl Into<String>) {
        let s = s.into();
        eprintln!("bench: FAILED: {s}");
        self.notes.push(format!("FAILED: {s}"));
        self.failures.push(s);
    }

    pub fn cargo(&self) -> Command {
        Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
    }
}

/// What a Python interpreter offers the bench.
pub struct Python {
    pub exe: PathBuf,
    pub casadi_version: Option<String>,
    pub has_sympy: bool,
    pub has_fmpy: bool,
}

fn probe(exe: &Path) -> Option<Python> {
    let script = "import importlib, json\n\
        def v(m):\n    try:\n        return importlib.import_module(m).__version__\n    except Exception:\n        return None\n\
        print(json.dumps({m: v(m) for m in ['casadi', 'sympy', 'numpy', 'fmpy']}))";
    let out = Command::new(exe).arg("-c").arg(script).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let v = last_json(&String::from_utf8_lossy(&out.stdout)).ok()?;
    Some(Python {
        exe: exe.to_path_buf(),
        casadi_version: v["casadi"].as_str().map(str::to_string),
        has_sympy: v["sympy"].is_string(),
        has_fmpy: v["fmpy"].is_string(),
    })
}

/// `C3P_BENCH_PYTHON` if it has casadi; otherwise `<target>/bench/.venv`, created with
/// `python3 -m venv` and `pip install -r bench/casadi/requirements.txt` when missing or stale.
pub fn python(ctx: &mut Ctx) -> Result<Python, String> {
    let req = ctx.root.join("bench/casadi/requirements.txt");
    let pinned = String::from_utf8_lossy(&read(&req)?).into_owned();
    let pinned_casadi = pinned.lines().find_map(|l| l.trim().strip_prefix("casadi==").map(|v| v.trim().to_string()));
    if let Some(p) = std::env::var_os("C3P_BENCH_PYTHON") {
        match probe(Path::new(&p)) {
            Some(py) if py.casadi_version.is_some() => {
                if py.casadi_version != pinned_casadi {
                    ctx.note(format!(
                        "C3P_BENCH_PYTHON has casadi {:?}, requirements.txt pins {:?}",
                        py.casadi_version, pinned_casadi
                    ));
                }
                return Ok(py);
            }
            _ => ctx.note(format!("C3P_BENCH_PYTHON={} has no casadi; using the bench venv", Path::new(&p).display())),
        }
    }
    let venv = ctx.out.join(".venv");
    let exe = venv.join("bin/python");
    let stamp = venv.join("requirements.stamp");
    let key = fnv64(&[pinned.as_bytes()]);
    let fresh = std::fs::read_to_string(&stamp).map(|s| s.trim() == key).unwrap_or(false);
    if !(fresh && exe.exists()) {
        eprintln!("bench: creating {} (pip install -r bench/casadi/requirements.txt)…", venv.display());
        if !exe.exists() {
            run(Command::new("python3").arg("-m").arg("venv").arg(&venv))?;
        }
        run(Command::new(&exe)
            .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
            .arg(&req))?;
        std::fs::write(&stamp, &key).map_err(|e| e.to_string())?;
    }
    probe(&exe).filter(|p| p.casadi_version.is_some()).ok_or_else(|| format!("{} cannot import casadi", exe.display()))
}
