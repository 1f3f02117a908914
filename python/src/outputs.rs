//! The outputs by FMI 2.0 name: the order, names and units of C3P.fmu's variable table (its
//! outputs, then the locals `v_ref_eff`, `e_int`, `der(e_int[k])`), and one [`Outputs`] as the
//! flat vector in that order (also the rows of `C` and `D` in `linearize`).

use c3p_generated::N_CASTERS as N;
use c3p_model::Outputs;

/// Units of a platform velocity and acceleration per axis (x, y, φ).
const V: [&str; 3] = ["m/s", "m/s", "rad/s"];
const A: [&str; 3] = ["m/s2", "m/s2", "rad/s2"];
const POSE: [&str; 3] = ["m", "m", "rad"];

/// A group of outputs: its base name, whether it is one scalar, and the unit of element `i`.
struct Group {
    name: &'static str,
    len: usize,
    unit: fn(usize) -> &'static str,
}

const fn g(name: &'static str, len: usize, unit: fn(usize) -> &'static str) -> Group {
    Group { name, len, unit }
}

/// The groups in the order of the FMU's variable table; `len` 0 marks a scalar.
const GROUPS: [Group; 22] = [
    g("X", 0, |_| "m"),
    g("Y", 0, |_| "m"),
    g("phi", 0, |_| "rad"),
    g("v", 3, |k| V[k]),
    g("v_body", 3, |k| V[k]),
    g("a", 3, |k| A[k]),
    g("theta_s", N, |_| "rad"),
    g("theta_s_dot", N, |_| "rad/s"),
    g("theta_s_ddot", N, |_| "rad/s2"),
    g("theta_x", N, |_| "rad"),
    g("theta_x_dot", N, |_| "rad/s"),
    g("theta_x_ddot", N, |_| "rad/s2"),
    g("tau_applied", N, |_| "N.m"),
    g("det_J_inx", 0, |_| "1/m2"),
    g("kinetic_energy", 0, |_| "J"),
    g("power", 0, |_| "W"),
    g("power_drive", 0, |_| "W"),
    g("power_dissipated", 0, |_| "W"),
    g("normal_load", N, |_| "N"),
    g("v_ref_eff", 3, |k| V[k]),
    g("e_int", 3, |k| POSE[k]),
    g("der(e_int)", 3, |k| V[k]),
];

/// Number of outputs (scalars).
pub const N_OUT: usize = 8 + 3 * 3 + 8 * N + 3 * 3;

/// `(name, unit)` of every output, FMI 2.0 names (`theta_s[1]`, `der(e_int[2])`).
pub fn names_and_units() -> Vec<(String, &'static str)> {
    expand(&GROUPS)
}

/// The outputs as one vector in the order of [`names_and_units`].
pub fn flat(o: &Outputs) -> [f64; N_OUT] {
    let parts = o.groups().map(|(_, v)| v);
    let mut out = [0.0; N_OUT];
    let mut j = 0;
    for part in parts {
        out[j..j + part.len()].copy_from_slice(part);
        j += part.len();
    }
    debug_assert_eq!(j, N_OUT);
    out
}

/// The slip model's outputs (fmu-interface.md, "Slip model"): those of C3P.fmu that apply, in
/// the same order and with the same names, and those of the contact; the order of
/// `c3p_model::slip::SlipOutputs::groups`.
const SLIP_GROUPS: [Group; 25] = [
    g("X", 0, |_| "m"),
    g("Y", 0, |_| "m"),
    g("phi", 0, |_| "rad"),
    g("v", 3, |k| V[k]),
    g("v_sensed", 3, |k| V[k]),
    g("a", 3, |k| A[k]),
    g("theta_s", N, |_| "rad"),
    g("theta_s_dot", N, |_| "rad/s"),
    g("theta_x", N, |_| "rad"),
    g("theta_x_dot", N, |_| "rad/s"),
    g("tau_applied", N, |_| "N.m"),
    g("slip_residual", 2 * N, |_| "rad/s"),
    g("slip_indicator", 0, |_| "rad/s"),
    g("slip_long", N, |_| "m/s"),
    g("slip_lat", N, |_| "m/s"),
    g("friction_force_long", N, |_| "N"),
    g("friction_force_lat", N, |_| "N"),
    g("power_slip", 0, |_| "W"),
    g("power_drive", 0, |_| "W"),
    g("power_dissipated", 0, |_| "W"),
    g("kinetic_energy", 0, |_| "J"),
    g("normal_load", N, |_| "N"),
    g("v_ref_eff", 3, |k| V[k]),
    g("e_int", 3, |k| POSE[k]),
    g("der(e_int)", 3, |k| V[k]),
];

fn expand(groups: &[Group]) -> Vec<(String, &'static str)> {
    let mut out = Vec::new();
    for grp in groups {
        if grp.len == 0 {
            out.push((grp.name.to_string(), (grp.unit)(0)));
        }
        for i in 0..grp.len {
            let name = match grp.name {
                "der(e_int)" => format!("der(e_int[{}])", i + 1),
                base => format!("{base}[{}]", i + 1),
            };
            out.push((name, (grp.unit)(i)));
        }
    }
    out
}

/// `(name, unit)` of every output of the slip model.
pub fn slip_names_and_units() -> Vec<(String, &'static str)> {
    expand(&SLIP_GROUPS)
}

/// The slip model's outputs as one vector in the order of [`slip_names_and_units`].
pub fn slip_flat(o: &c3p_model::slip::SlipOutputs) -> Vec<f64> {
    o.groups().iter().flat_map(|(_, v)| v.iter().copied()).collect()
}
