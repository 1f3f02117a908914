//! The C master of the platform tests (`tests/platforms/fmi_master.c`): the scenarios it runs,
//! the plan files xtask writes for it from the variable table, and building and running it on
//! each platform.

use super::inspect::capture;
use super::runners::{self, wine_env, wine_path};
use super::Platform;
use std::path::Path;
use std::process::Command;

/// A scenario for the master: integer and real settings by name, step size and count.
pub(super) struct Scenario {
    pub name: &'static str,
    integers: Vec<(&'static str, i32)>,
    reals: Vec<(&'static str, f64)>,
    h: f64,
    pub steps: u32,
}

pub(super) fn scenarios() -> Vec<Scenario> {
    let deg = |d: f64| d.to_radians();
    vec![
        // Torque input (mode 0): constant wheel torques from a skewed start.
        Scenario {
            name: "torque",
            integers: vec![("mode", 0)],
            reals: vec![
                ("theta_s_0[1]", deg(30.0)),
                ("theta_s_0[2]", deg(-60.0)),
                ("theta_s_0[3]", deg(100.0)),
                ("tau[1]", 0.2),
                ("tau[2]", -0.1),
                ("tau[3]", 0.05),
            ],
            h: 0.01,
            steps: 300,
        },
        // fig9p (c3p-model.md §7): mode 1 from (135, 135.5, 134.5) deg to v_ref = (0.5, 0.5, 0), 8 s.
        Scenario {
            name: "fig9p",
            integers: vec![("mode", 1)],
            reals: vec![
                ("theta_s_0[1]", deg(135.0)),
                ("theta_s_0[2]", deg(135.5)),
                ("theta_s_0[3]", deg(134.5)),
                ("v_ref[1]", 0.5),
                ("v_ref[2]", 0.5),
                ("v_ref[3]", 0.0),
            ],
            h: 0.005,
            steps: 1600,
        },
    ]
}

pub(super) fn plan_text(s: &Scenario) -> Result<String, String> {
    use c3p_fmu::variables::{table, Causality, Type};
    let vr =
        |name: &str| table().iter().find(|v| v.name == name).map(|v| v.vr).ok_or_else(|| format!("no variable {name}"));
    let mut t = String::new();
    for (n, v) in &s.integers {
        t.push_str(&format!("integer {} {v}\n", vr(n)?));
    }
    for (n, v) in &s.reals {
        t.push_str(&format!("real {} {:016x}\n", vr(n)?, v.to_bits()));
    }
    for v in table().iter().filter(|v| v.causality == Causality::Output && v.ty == Type::Real) {
        t.push_str(&format!("output {}\n", v.vr));
    }
    t.push_str(&format!("run {:016x} {}\n", s.h.to_bits(), s.steps));
    Ok(t)
}

/// Compiles tests/platforms/fmi_master.c for `p`; returns the command prefix to run it.
pub(super) fn build_master(root: &Path, p: Platform) -> Result<Vec<String>, String> {
    let dir = root.join("target/platforms/master").join(p.fmi_dir());
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let src = root.join("tests/platforms/fmi_master.c");
    let (cc, exe) = match p {
        Platform::Linux64 => ("cc", dir.join("fmi_master")),
        Platform::Win64 => ("x86_64-w64-mingw32-gcc", dir.join("fmi_master.exe")),
        Platform::Aarch64Linux => ("aarch64-linux-gnu-gcc", dir.join("fmi_master")),
    };
    let mut cmd = Command::new(cc);
    cmd.args(["-O1", "-std=c99", "-Wall", "-o"]).arg(&exe).arg(&src);
    if p != Platform::Win64 {
        cmd.arg("-ldl");
    }
    crate::run(&mut cmd)?;
    let mut cmd = runners::prefix(p);
    cmd.push(exe.display().to_string());
    Ok(cmd)
}

pub(super) fn run_master(
    root: &Path,
    p: Platform,
    prefix: &[String],
    lib: &Path,
    guid: &str,
    plan: &Path,
) -> Result<String, String> {
    let mut cmd = Command::new(&prefix[0]);
    cmd.args(&prefix[1..]);
    if p == Platform::Win64 {
        wine_env(&mut cmd, root);
        cmd.arg(wine_path(lib)).arg(guid).arg(wine_path(plan));
    } else {
        cmd.arg(lib).arg(guid).arg(plan);
    }
    capture(&mut cmd)
}
