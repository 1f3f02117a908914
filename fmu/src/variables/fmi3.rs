//! The FMI 3.0 view of the one variable table ([`crate::variables`]): the same rows, named and
//! grouped as the contract's "FMI 3.0" section says. Nothing is declared twice: every FMI 3.0
//! variable is made from FMI 2.0 rows by the two naming rules below.
//!
//! * A per-caster group `name[1]..name[N]` becomes one `Float64` array `name` of dimension N
//!   (an FMI 3.0 array has one unit, and a group's elements share theirs).
//! * A platform vector `(x, y, φ)` mixes m and rad, so its components become scalars named by
//!   [`AXES`] (`v[1..3]` → `X_dot`, `Y_dot`, `phi_dot`).
//!
//! Value reference 0 is the independent variable `time`; the others follow in table order. The
//! rows of the view are the instance's table in FMI 3.0 (one per scalar element, carrying the
//! value reference of its variable), and `ranges[vr]` are the rows of value reference `vr`.

use crate::variables::{self, Causality, Field, Type, Variability, Variable};
use std::ops::Range;

/// Platform vectors of the FMI 2.0 table and the FMI 3.0 scalars of their components (`""`:
/// the component has no FMI 3.0 variable of its own; `v_body[3]` is `phi_dot`).
pub const AXES: &[(&str, [&str; 3])] = &[
    ("v", ["X_dot", "Y_dot", "phi_dot"]),
    ("v_body", ["v_body_x", "v_body_y", ""]),
    ("v_sensed", ["X_dot_sensed", "Y_dot_sensed", "phi_dot_sensed"]),
    ("a", ["X_ddot", "Y_ddot", "phi_ddot"]),
    ("v_ref", ["X_dot_ref", "Y_dot_ref", "phi_dot_ref"]),
    ("a_ref", ["X_ddot_ref", "Y_ddot_ref", "phi_ddot_ref"]),
    ("v_0", ["X_dot_0", "Y_dot_0", "phi_dot_0"]),
    ("v_ref_eff", ["X_dot_ref_eff", "Y_dot_ref_eff", "phi_dot_ref_eff"]),
    ("e_int", ["e_int_X", "e_int_Y", "e_int_phi"]),
    ("der(e_int", ["der(e_int_X)", "der(e_int_Y)", "der(e_int_phi)"]),
    ("e_int_max", ["e_int_max_X", "e_int_max_Y", "e_int_max_phi"]),
];

/// One FMI 3.0 variable: a scalar, or an array of `rows.len()` elements.
#[derive(Clone, Debug, PartialEq)]
pub struct Var3 {
    pub name: String,
    pub vr: u32,
    /// Its rows in [`Table3::elements`].
    pub rows: Range<u32>,
    /// `Some(n)`: an array with `<Dimension start="n"/>`.
    pub dimension: Option<usize>,
    /// The FMI 2.0 names of its elements (for the documentation's name table).
    pub fmi2_names: Vec<String>,
}

impl Var3 {
    /// The first row: type, causality, variability, unit and range are the same for all
    /// elements.
    pub fn first<'t>(&self, t: &'t Table3) -> &'t Variable {
        &t.elements[self.rows.start as usize]
    }

    /// The elements' rows.
    pub fn elements<'t>(&self, t: &'t Table3) -> &'t [Variable] {
        &t.elements[self.rows.start as usize..self.rows.end as usize]
    }
}

pub struct Table3 {
    pub vars: Vec<Var3>,
    /// One row per scalar element, in value-reference order; `vr` is the variable's.
    pub elements: Vec<Variable>,
    /// `ranges[vr]`: the rows of value reference `vr`.
    pub ranges: Vec<Range<u32>>,
}

impl Table3 {
    /// The variable with this name.
    pub fn by_name(&self, name: &str) -> Option<&Var3> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The variable holding the row of field `f`.
    pub fn var_of(&self, f: Field) -> Option<&Var3> {
        let row = self.elements.iter().position(|e| e.field == f)? as u32;
        self.vars.iter().find(|v| v.rows.contains(&row))
    }
}

/// `"name[k]"` → `("name", k - 1, "")`, `"der(e_int[2])"` → `("der(e_int", 1, ")")`.
fn split_index(name: &str) -> Option<(&str, usize, &str)> {
    let open = name.find('[')?;
    let close = open + name[open..].find(']')?;
    let k: usize = name[open + 1..close].parse().ok()?;
    Some((&name[..open], k.checked_sub(1)?, &name[close + 1..]))
}

/// Where an FMI 2.0 row goes in FMI 3.0: `(variable name, is an array element)`, or `None`.
fn fmi3_name(fmi2: &str) -> Option<(String, bool)> {
    let Some((base, k, suffix)) = split_index(fmi2) else {
        return Some((fmi2.to_string(), false));
    };
    match AXES.iter().find(|(b, _)| *b == base) {
        Some((_, names)) => (!names[k].is_empty()).then(|| (names[k].to_string(), false)),
        None => Some((format!("{base}{suffix}"), true)),
    }
}

fn time_row() -> Variable {
    Variable {
        name: "time".into(),
        vr: 0,
        ty: Type::Real,
        causality: Causality::Independent,
        variability: Variability::Continuous,
        start: None,
        min: None,
        max: None,
        unit: Some("s"),
        display_unit: None,
        description: "simulation time".into(),
        field: Field::Time,
        derivative_of: None,
    }
}

/// The FMI 3.0 view of `table` (the FMI 2.0 rows).
pub fn build_from(table: &[Variable]) -> Table3 {
    let mut t = Table3 { vars: Vec::new(), elements: Vec::new(), ranges: Vec::new() };
    let push = |t: &mut Table3, name: String, fmi2: &str, mut row: Variable, array: bool| {
        let r = t.elements.len() as u32;
        let same = t.vars.last().is_some_and(|v| array && v.name == name);
        if !same {
            let vr = t.vars.len() as u32;
            t.vars.push(Var3 { name: name.clone(), vr, rows: r..r, dimension: None, fmi2_names: Vec::new() });
            t.ranges.push(r..r);
        }
        let v = t.vars.last_mut().expect("pushed above");
        v.rows.end = r + 1;
        v.fmi2_names.push(fmi2.to_string());
        if array {
            v.dimension = Some(v.rows.len());
            row.name = format!("{name}[{}]", v.rows.len());
        } else {
            row.name = name;
        }
        row.vr = v.vr;
        t.ranges[v.vr as usize] = v.rows.clone();
        t.elements.push(row);
    };
    push(&mut t, "time".into(), "", time_row(), false);
    for row in table {
        if let Some((name, array)) = fmi3_name(&row.name) {
            let mut row = row.clone();
            if array {
                row.description = row.description.replacen("caster 1", "caster i", 1);
            }
            let fmi2 = row.name.clone();
            // an array's description is that of its first element, said for element i
            let array_desc = t.vars.last().filter(|v| array && v.name == name).map(|v| v.first(&t).description.clone());
            if let Some(d) = array_desc {
                row.description = d;
            }
            push(&mut t, name, &fmi2, row, array);
        }
    }
    t
}

/// The FMI 3.0 view of the table (built anew: the binary's instances own theirs, see
/// `Instance::vars`).
pub fn build() -> Table3 {
    build_from(&variables::build())
}

#[cfg(test)]
mod tests {
    use super::*;
    use c3p_generated::N_CASTERS as N;

    #[test]
    fn the_contract_names_arrays_and_scalars() {
        let t = build();
        let var = |n: &str| t.by_name(n).unwrap_or_else(|| panic!("{n} missing"));
        assert_eq!(var("time").vr, 0);
        assert_eq!(var("time").first(&t).causality, Causality::Independent);
        for a in [
            "tau",
            "theta_s",
            "theta_s_dot",
            "theta_s_ddot",
            "theta_x",
            "theta_x_dot",
            "theta_x_ddot",
            "tau_applied",
            "theta_s_0",
            "theta_x_0",
            "alpha",
        ] {
            assert_eq!(var(a).dimension, Some(N), "{a}");
            assert_eq!(var(a).elements(&t).len(), N);
        }
        for s in [
            "X",
            "Y",
            "phi",
            "X_dot",
            "Y_dot",
            "phi_dot",
            "v_body_x",
            "v_body_y",
            "X_ddot",
            "Y_ddot",
            "phi_ddot",
            "X_dot_ref",
            "Y_dot_ref",
            "phi_dot_ref",
            "X_ddot_ref",
            "Y_ddot_ref",
            "phi_ddot_ref",
            "X_0",
            "Y_0",
            "phi_0",
            "X_dot_0",
            "Y_dot_0",
            "phi_dot_0",
            "e_int_X",
            "e_int_Y",
            "e_int_phi",
            "der(e_int_X)",
            "der(e_int_Y)",
            "der(e_int_phi)",
            "X_dot_ref_eff",
            "mode",
            "det_J_inx",
            "kinetic_energy",
            "power",
            "h",
            "lambda2",
            "e_int_max_phi",
        ] {
            assert_eq!(var(s).dimension, None, "{s}");
        }
        assert_eq!(var("mode").first(&t).ty, Type::Integer);
        assert_eq!(var("phi_dot").first(&t).unit, Some("rad/s"));
        assert_eq!(var("X_dot").first(&t).unit, Some("m/s"));
        assert!(t.by_name("v_body_phi").is_none() && t.by_name("v").is_none());
        // every row of the FMI 2.0 table but v_body[3] is somewhere, once
        let fmi2 = variables::build();
        assert_eq!(t.elements.len(), fmi2.len() + 1 - 1);
        for (vr, r) in t.ranges.iter().enumerate() {
            assert!(t.elements[r.start as usize..r.end as usize].iter().all(|e| e.vr == vr as u32));
        }
    }
}
