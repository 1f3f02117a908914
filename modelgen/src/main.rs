//! `modelgen [--robot robots/c3p.toml] [--out generated/src] [--check] [--crate DIR]`
//!
//! Derives the model of the robot description and writes `<out>/c3p.rs` (`c3p_slip.rs` for a
//! description with `[contact] model = "friction"`)
//! (`--check`: compare instead of writing, exit 1 when they differ;
//! `--crate DIR`: write a complete crate into DIR instead).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Prints a line to stdout; a closed pipe (`modelgen | head`) is not an error worth a panic.
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match real_main(&args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("modelgen: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn real_main(args: &[String]) -> Result<ExitCode, String> {
    let mut robot = PathBuf::from("robots/c3p.toml");
    let mut out = PathBuf::from("generated/src");
    let mut krate: Option<PathBuf> = None;
    let mut check = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().cloned().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--robot" => robot = PathBuf::from(value("--robot")?),
            "--out" => out = PathBuf::from(value("--out")?),
            "--crate" => krate = Some(PathBuf::from(value("--crate")?)),
            "--check" => check = true,
            "-h" | "--help" => {
                say!("usage: modelgen [--robot FILE] [--out DIR] [--check] [--crate DIR]");
                return Ok(ExitCode::SUCCESS);
            }
            other => return Err(format!("unknown argument `{other}` (see --help)")),
        }
    }
    let report = modelgen::run(&robot)?;
    let g = &report.generated;
    say!("modelgen: {} -> derived and emitted in {:.3} s", robot.display(), report.seconds);
    say!("  ops per state evaluation (+ in prepare):");
    for (f, k) in &g.ops.rows {
        match g.ops.prepare_rows.iter().find(|r| &r.0 == f) {
            Some((_, p)) => say!("  ops {f:<16} {k:>6} (+{p})"),
            None => say!("  ops {f:<16} {k:>6}"),
        }
    }
    say!("  ops prepare          {:>6}", g.ops.prepare);
    if let Some(dir) = krate {
        modelgen::write_crate(&dir, &g.source, "c3p-generated")?;
        say!("  wrote crate {}", dir.display());
        return Ok(ExitCode::SUCCESS);
    }
    let path = out.join(g.file);
    if check {
        let current = std::fs::read_to_string(&path).unwrap_or_default();
        if current == g.source {
            say!("  {} is up to date", path.display());
            Ok(ExitCode::SUCCESS)
        } else {
            eprintln!("  {} differs from what modelgen writes: run `cargo xtask regen`", path.display());
            Ok(ExitCode::from(1))
        }
    } else {
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        std::fs::write(&path, &g.source).map_err(|e| format!("{}: {e}", path.display()))?;
        say!("  wrote {}", path.display());
        Ok(ExitCode::SUCCESS)
    }
}
