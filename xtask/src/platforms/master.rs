//! The C master of the platform tests (`tests/platforms/fmi_master.c`): the scenarios it runs
//! (named as in FMI 2.0), the plan files xtask writes for it from the FMI 2.0 and the FMI 3.0
//! variable tables with the map between their outputs, and building and running it on each
//! platform.

use super::inspect::capture;
use super::runners::{self, wine_env, wine_path};
use super::Platform;
use c3p_fmu::variables::fmi3::Table3;
use c3p_fmu::variables::{Causality, Type, Variable};
use std::collections::{BTreeMap, BTreeSet};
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

impl Scenario {
    /// The variables it sets, by name.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.integers.iter().map(|(n, _)| *n).chain(self.reals.iter().map(|(n, _)| *n))
    }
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

/// The plans of a scenario for both versions, and how their outputs line up.
pub(super) struct Plans {
    pub fmi2: String,
    pub fmi3: String,
    /// The FMI 2.0 Real outputs, in the order of the FMI 2.0 output columns.
    pub outputs: Vec<String>,
    /// Per FMI 2.0 output column, its column in the FMI 3.0 output (`None`: the row has no FMI
    /// 3.0 variable of its own, as `v_body[3]`, which is `phi_dot`).
    pub columns: Vec<Option<usize>>,
}

/// Where FMI 2.0 row `row` is in the FMI 3.0 view: (value reference, index among its values).
fn fmi3_element(t: &Table3, row: &Variable) -> Option<(u32, usize)> {
    let i = t.elements.iter().position(|e| e.field == row.field)?;
    let vr = t.elements[i].vr;
    Some((vr, i - t.ranges[vr as usize].start as usize))
}

/// The plans of `s`: FMI 2.0 by the value references of `c3p_fmu::variables`, FMI 3.0 by those
/// of `c3p_fmu::variables::fmi3` (arrays set and read whole, the settings grouped per variable).
pub(super) fn plans(s: &Scenario) -> Result<Plans, String> {
    let table = c3p_fmu::variables::table();
    let t3 = c3p_fmu::variables::fmi3::build();
    let row = |name: &str| table.iter().find(|v| v.name == name).ok_or_else(|| format!("no variable {name}"));
    let element = |name: &str| -> Result<(u32, usize), String> {
        fmi3_element(&t3, row(name)?).ok_or_else(|| format!("{name} has no FMI 3.0 variable"))
    };
    let len3 = |vr: u32| t3.ranges[vr as usize].len();
    let (mut p2, mut p3) = (String::new(), String::new());
    for (n, v) in &s.integers {
        p2.push_str(&format!("integer {} {v}\n", row(n)?.vr));
        let (vr, _) = element(n)?;
        if len3(vr) != 1 {
            return Err(format!("{n}: an Integer array"));
        }
        p3.push_str(&format!("integer {vr} {v}\n"));
    }
    let mut reals3: BTreeMap<u32, Vec<Option<f64>>> = BTreeMap::new();
    for (n, v) in &s.reals {
        p2.push_str(&format!("real {} {:016x}\n", row(n)?.vr, v.to_bits()));
        let (vr, k) = element(n)?;
        reals3.entry(vr).or_insert_with(|| vec![None; len3(vr)])[k] = Some(*v);
    }
    for (vr, values) in reals3 {
        let bits: Option<Vec<String>> = values.iter().map(|v| v.map(|x| format!("{:016x}", x.to_bits()))).collect();
        let bits =
            bits.ok_or_else(|| format!("{}: set only some elements of {}", s.name, t3.vars[vr as usize].name))?;
        p3.push_str(&format!("real {vr} {}\n", bits.join(" ")));
    }
    let outs: Vec<&Variable> =
        table.iter().filter(|v| v.causality == Causality::Output && v.ty == Type::Real).collect();
    for v in &outs {
        p2.push_str(&format!("output {} 1\n", v.vr));
    }
    // FMI 3.0: every variable holding an output, whole, in value-reference order.
    let elements: Vec<Option<(u32, usize)>> = outs.iter().map(|v| fmi3_element(&t3, v)).collect();
    let vrs3: BTreeSet<u32> = elements.iter().flatten().map(|(vr, _)| *vr).collect();
    let mut first_column = BTreeMap::new();
    let mut n3 = 0;
    for vr in vrs3 {
        p3.push_str(&format!("output {vr} {}\n", len3(vr)));
        first_column.insert(vr, n3);
        n3 += len3(vr);
    }
    let columns = elements.iter().map(|e| e.map(|(vr, k)| first_column[&vr] + k)).collect();
    let run = format!("run {:016x} {}\n", s.h.to_bits(), s.steps);
    p2.push_str(&run);
    p3.push_str(&run);
    Ok(Plans { fmi2: p2, fmi3: p3, outputs: outs.iter().map(|v| v.name.clone()).collect(), columns })
}

/// The first communication point where the FMI 3.0 output `out3` differs from the FMI 2.0
/// output `out2` in a column they share (bits compared as the master printed them).
pub(super) fn first_difference3(out2: &str, out3: &str, columns: &[Option<usize>]) -> Option<usize> {
    out2.lines().zip(out3.lines()).position(|(a, b)| {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split_whitespace().collect(), b.split_whitespace().collect());
        a.len() != columns.len() + 1
            || a.first() != b.first()
            || columns.iter().enumerate().any(|(i, c)| c.is_some_and(|j| b.get(1 + j) != Some(&a[1 + i])))
    })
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

/// Runs the master (`prefix`, from [`build_master`]) for FMI `version` (2 or 3) on library
/// `lib`, which must accept `id` (the GUID or the instantiationToken); returns its stdout.
pub(super) fn run_master(
    root: &Path,
    p: Platform,
    prefix: &[String],
    version: u8,
    lib: &Path,
    id: &str,
    plan: &Path,
) -> Result<String, String> {
    let mut cmd = Command::new(&prefix[0]);
    cmd.args(&prefix[1..]).arg(version.to_string());
    if p == Platform::Win64 {
        wine_env(&mut cmd, root);
        cmd.arg(wine_path(lib)).arg(id).arg(wine_path(plan));
    } else {
        cmd.arg(lib).arg(id).arg(plan);
    }
    capture(&mut cmd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fmi3_plan_sets_arrays_whole_and_maps_every_output_but_v_body_3() {
        let s = scenarios().into_iter().find(|s| s.name == "torque").unwrap();
        let p = plans(&s).unwrap();
        let t3 = c3p_fmu::variables::fmi3::build();
        let vr = |n: &str| t3.by_name(n).unwrap().vr;
        let bits = |d: f64| format!("{:016x}", d.to_radians().to_bits());
        let want = format!("real {} {} {} {}\n", vr("theta_s_0"), bits(30.0), bits(-60.0), bits(100.0));
        assert!(p.fmi3.contains(&want), "{}", p.fmi3);
        assert!(p.fmi3.contains(&format!("integer {} 0\n", vr("mode"))));
        assert!(p.fmi3.contains(&format!("output {} 3\n", vr("tau_applied"))));
        let missing: Vec<_> = p.outputs.iter().zip(&p.columns).filter(|(_, c)| c.is_none()).map(|(n, _)| n).collect();
        assert_eq!(missing, ["v_body[3]"]);
        // the FMI 3.0 columns are a permutation of the printed values
        let mut cols: Vec<usize> = p.columns.iter().flatten().copied().collect();
        cols.sort();
        assert_eq!(cols, (0..p.outputs.len() - 1).collect::<Vec<_>>());
    }

    #[test]
    fn a_flipped_bit_in_a_shared_column_is_found() {
        let columns = [Some(1), None, Some(0)];
        let out2 = "0 a b c\n1 d e f\n";
        assert_eq!(first_difference3(out2, "0 c a\n1 f d\n", &columns), None);
        assert_eq!(first_difference3(out2, "0 c a\n1 f x\n", &columns), Some(1));
        assert_eq!(first_difference3(out2, "0 c a\n2 f d\n", &columns), Some(1));
    }
}
