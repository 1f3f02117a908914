//! `cargo xtask regen [--check] [--robot FILE]`: regenerate `generated/src/c3p.rs` from
//! `robots/c3p.toml` and `generated/src/c3p_slip.rs` from `robots/c3p-slip.toml` (the slip
//! model, c3p-model.md §11) with modelgen, or only the model of `--robot FILE` (`--check`: fail
//! when a checked-in file differs from what modelgen writes).

use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace").to_path_buf()
}

pub fn run(args: &[String]) -> Result<(), String> {
    let root = workspace_root();
    let mut check = false;
    let mut robots = vec![root.join("robots/c3p.toml"), root.join("robots/c3p-slip.toml")];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--check" => check = true,
            "--robot" => robots = vec![PathBuf::from(it.next().ok_or("regen: --robot needs a file")?)],
            other => return Err(format!("regen: unknown argument `{other}` (use --check, --robot FILE)")),
        }
    }
    for robot in &robots {
        regen_one(&root, robot, check)?;
    }
    Ok(())
}

/// Derives and writes (or checks) the file of one description.
fn regen_one(root: &Path, robot: &Path, check: bool) -> Result<(), String> {
    let report = modelgen::run(robot)?;
    let g = &report.generated;
    println!("regen: {} derived and emitted in {:.3} s", robot.display(), report.seconds);
    println!(
        "regen: ops after CSE per state evaluation: mr_hr = {} (+{} in prepare), rhs = {} (+{}); prepare = {} (description sha256 {}…)",
        g.ops.get("mr_hr"),
        g.ops.prepare_of("mr_hr"),
        g.ops.get("rhs"),
        g.ops.prepare_of("rhs"),
        g.ops.prepare,
        &g.description_hash[..12]
    );
    let path = root.join("generated/src").join(g.file);
    // The wall time changes run to run, so it goes to a report beside the build, not into the file.
    let report_dir = root.join("target");
    let _ = std::fs::create_dir_all(&report_dir);
    let mut text = format!("generator_s = {:.6}\n", report.seconds);
    for (f, k) in &g.ops.rows {
        text.push_str(&format!("ops.{f} = {k}\n"));
    }
    for (f, k) in &g.ops.prepare_rows {
        text.push_str(&format!("prepare_ops.{f} = {k}\n"));
    }
    text.push_str(&format!("prepare_ops = {}\n", g.ops.prepare));
    let report_name = match g.file {
        "c3p.rs" => "modelgen-report.txt".to_string(),
        other => format!("modelgen-report-{}.txt", other.trim_end_matches(".rs")),
    };
    let _ = std::fs::write(report_dir.join(report_name), text);
    if check {
        let current = std::fs::read_to_string(&path).map_err(|e| format!("regen --check: {}: {e}", path.display()))?;
        if current != g.source {
            let line = current
                .lines()
                .zip(g.source.lines())
                .position(|(a, b)| a != b)
                .map(|i| i + 1)
                .unwrap_or_else(|| current.lines().count().min(g.source.lines().count()) + 1);
            return Err(format!(
                "regen --check: {} differs from what modelgen writes (first difference at line {line}); run `cargo xtask regen`",
                path.display()
            ));
        }
        println!("regen: {} is up to date", path.display());
    } else {
        std::fs::write(&path, &g.source).map_err(|e| format!("regen: {}: {e}", path.display()))?;
        println!("regen: wrote {}", path.display());
    }
    Ok(())
}
