//! The one variable table of the FMU. `modelDescription.xml`, `documentation/index.html`, the
//! GUID and the value-reference dispatch of the binary are all derived from it; the FMI 3.0
//! view (`variables3.rs`) is made from it too.
//!
//! Value references are the positions in the table (0-based); the ModelVariables index used by
//! ModelStructure is `vr + 1`. The rows are declared in `rows.rs`, the units and log categories
//! in `units.rs`; the physical parameters come from the robot description through the generated
//! `PARAMS` table, so adding one to `robots/c3p.toml` adds its row here, and the controller and
//! solver settings take their unit, description, default and range from its `RUNTIME_PARAMS`.

use crate::model::{ModelParams, Outputs};
use c3p_generated::{Params, ALPHA, N_CASTERS as N, N_PARAMS, PARAMS};
use std::sync::OnceLock;

mod rows;
mod units;

pub use rows::build;
pub use units::{UnitDef, LOG_CATEGORIES, UNITS};

/// No limit: the default of `e_int_max` (the paper's PI law, unchanged).
pub const E_INT_NO_LIMIT: f64 = f64::MAX;

/// The accepted range `[min, max]` of every Real parameter: written into modelDescription.xml as
/// `min`/`max` and enforced by [`ModelParams::validate`] at fmi2ExitInitializationMode, so the
/// XML and the binary cannot disagree. Physically sensible for a mobile platform (SI units);
/// the positivity rules of the contract are the lower bounds.
pub const fn param_range(f: Field) -> Option<(f64, f64)> {
    Some(match f {
        Field::Phys(i) => (PARAMS[i].min, PARAMS[i].max),
        Field::Kp => runtime_range("K_p"),
        Field::Ki => runtime_range("K_i"),
        Field::Lambda2 => runtime_range("lambda2"),
        Field::X0 | Field::Y0 => (-1e9, 1e9),
        Field::Phi0 | Field::ThetaS0(_) | Field::ThetaX0(_) => (-1e6, 1e6),
        Field::V0(_) => (-1e3, 1e3),
        Field::RelTol => runtime_range("rel_tol"),
        Field::AbsTol => runtime_range("abs_tol"),
        Field::MaxStep => runtime_range("max_step"),
        Field::EIntMax(_) => (0.0, E_INT_NO_LIMIT),
        _ => return None,
    })
}

/// The range of a controller or solver setting, from the robot description.
const fn runtime_range(name: &str) -> (f64, f64) {
    let p = c3p_generated::runtime_param(name);
    (p.min, p.max)
}

/// Every Real parameter field, in table order.
pub fn real_param_fields() -> impl Iterator<Item = Field> {
    let runtime = [Field::Kp, Field::Ki, Field::Lambda2, Field::X0, Field::Y0, Field::Phi0];
    (0..N_PARAMS)
        .map(Field::Phys)
        .chain(runtime)
        .chain((0..N).map(Field::ThetaS0))
        .chain((0..N).map(Field::ThetaX0))
        .chain((0..3).map(Field::V0))
        .chain([Field::RelTol, Field::AbsTol, Field::MaxStep])
        .chain((0..3).map(Field::EIntMax))
}

/// The name of a Real parameter as in the table (for messages that have no table at hand; a
/// test checks that it agrees with the table).
pub fn param_name(f: Field) -> String {
    let s = match f {
        Field::Phys(i) => PARAMS[i].name,
        Field::Kp => "K_p",
        Field::Ki => "K_i",
        Field::Lambda2 => "lambda2",
        Field::X0 => "X_0",
        Field::Y0 => "Y_0",
        Field::Phi0 => "phi_0",
        Field::ThetaS0(i) => return format!("theta_s_0[{}]", i + 1),
        Field::ThetaX0(i) => return format!("theta_x_0[{}]", i + 1),
        Field::V0(k) => return format!("v_0[{}]", k + 1),
        Field::RelTol => "rel_tol",
        Field::AbsTol => "abs_tol",
        Field::MaxStep => "max_step",
        Field::EIntMax(k) => return format!("e_int_max[{}]", k + 1),
        other => return format!("{other:?}"),
    };
    s.to_string()
}

/// What a variable is bound to in the runtime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// The independent variable (FMI 3.0 declares it; FMI 2.0 leaves it implicit).
    Time,
    // parameters
    Mode,
    MaxInternalSteps,
    /// Physical parameter `i` of the robot description (`c3p_generated::PARAMS[i]`).
    Phys(usize),
    Kp,
    Ki,
    Lambda2,
    X0,
    Y0,
    Phi0,
    ThetaS0(usize),
    ThetaX0(usize),
    V0(usize),
    RelTol,
    AbsTol,
    MaxStep,
    /// Anti-windup bound of the PI integrator, per platform axis (mode 1).
    EIntMax(usize),
    // constants
    Alpha(usize),
    // inputs
    Tau(usize),
    VRef(usize),
    ARef(usize),
    // outputs
    X,
    Y,
    Phi,
    V(usize),
    VBody(usize),
    A(usize),
    ThetaS(usize),
    ThetaSDot(usize),
    ThetaSDdot(usize),
    ThetaX(usize),
    ThetaXDot(usize),
    ThetaXDdot(usize),
    TauApplied(usize),
    DetJInx,
    KineticEnergy,
    Power,
    // locals
    VRefEff(usize),
    EInt(usize),
    /// `der(e_int[k])`, the derivative of the PI integrator state (Model Exchange).
    DerEInt(usize),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
}

impl Type {
    /// The type's name in the standard of `version` (the element name of the XML).
    pub fn name(self, version: crate::func::Version) -> &'static str {
        use crate::func::Version::*;
        match (self, version) {
            (Type::Real, Fmi2) => "Real",
            (Type::Integer, Fmi2) => "Integer",
            (Type::Real, Fmi3) => "Float64",
            (Type::Integer, Fmi3) => "Int32",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Independent,
    Parameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Continuous,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Independent => "independent",
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value (integers exactly representable); `None` for calculated variables.
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub description: String,
    pub field: Field,
    /// For a state derivative: the continuous state it is the derivative of (Model Exchange).
    pub derivative_of: Option<Field>,
}

/// The continuous states (Model Exchange, in state-vector order) and their derivatives:
/// `X, Y, phi, theta_s, theta_x, v, e_int`.
pub fn states() -> Vec<(Field, Field)> {
    let mut s = vec![(Field::X, Field::V(0)), (Field::Y, Field::V(1)), (Field::Phi, Field::V(2))];
    s.extend((0..N).map(|i| (Field::ThetaS(i), Field::ThetaSDot(i))));
    s.extend((0..N).map(|i| (Field::ThetaX(i), Field::ThetaXDot(i))));
    s.extend((0..3).map(|k| (Field::V(k), Field::A(k))));
    s.extend((0..3).map(|k| (Field::EInt(k), Field::DerEInt(k))));
    s
}

pub(crate) fn derivative_of(f: Field) -> Option<Field> {
    states().into_iter().find(|&(_, d)| d == f).map(|(x, _)| x)
}

/// The shared, immutable table.
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

/// Variable of a value reference.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    table().get(vr as usize)
}

/// 1-based ModelVariables index of a field.
pub fn index_of(f: Field) -> usize {
    index_in(table(), f)
}

/// 1-based ModelVariables index of a field in a given table.
pub fn index_in(vars: &[Variable], f: Field) -> usize {
    vars.iter().position(|v| v.field == f).map(|i| i + 1).expect("field in table")
}

/// Value of a Real parameter or constant.
pub fn real_param(mp: &ModelParams, f: Field) -> Option<f64> {
    Some(match f {
        Field::Phys(i) => mp.phys.to_array()[i],
        Field::Alpha(i) => ALPHA[i],
        f => *runtime_param(&mut mp.clone(), f)?,
    })
}

/// Sets a Real parameter; false if `f` is not one.
pub fn set_real_param(mp: &mut ModelParams, f: Field, v: f64) -> bool {
    match f {
        Field::Phys(i) => {
            let mut a = mp.phys.to_array();
            a[i] = v;
            mp.phys = Params::from_array(a);
            true
        }
        f => match runtime_param(mp, f) {
            Some(p) => {
                *p = v;
                true
            }
            None => false,
        },
    }
}

/// The Real parameters of the FMU that are not in the equations of motion.
fn runtime_param(mp: &mut ModelParams, f: Field) -> Option<&mut f64> {
    Some(match f {
        Field::Kp => &mut mp.k_p,
        Field::Ki => &mut mp.k_i,
        Field::Lambda2 => &mut mp.lambda2,
        Field::X0 => &mut mp.x_0,
        Field::Y0 => &mut mp.y_0,
        Field::Phi0 => &mut mp.phi_0,
        Field::ThetaS0(i) => &mut mp.theta_s_0[i],
        Field::ThetaX0(i) => &mut mp.theta_x_0[i],
        Field::V0(k) => &mut mp.v_0[k],
        Field::RelTol => &mut mp.rel_tol,
        Field::AbsTol => &mut mp.abs_tol,
        Field::MaxStep => &mut mp.max_step,
        Field::EIntMax(k) => &mut mp.e_int_max[k],
        _ => return None,
    })
}

/// Value of an output or local continuous variable.
pub fn output_value(o: &Outputs, f: Field) -> Option<f64> {
    Some(match f {
        Field::X => o.pose[0],
        Field::Y => o.pose[1],
        Field::Phi => o.pose[2],
        Field::V(k) => o.v[k],
        Field::VBody(k) => o.v_body[k],
        Field::A(k) => o.a[k],
        Field::ThetaS(i) => o.theta_s[i],
        Field::ThetaSDot(i) => o.theta_s_dot[i],
        Field::ThetaSDdot(i) => o.theta_s_ddot[i],
        Field::ThetaX(i) => o.theta_x[i],
        Field::ThetaXDot(i) => o.theta_x_dot[i],
        Field::ThetaXDdot(i) => o.theta_x_ddot[i],
        Field::TauApplied(i) => o.tau_applied[i],
        Field::DetJInx => o.det_j_inx,
        Field::KineticEnergy => o.kinetic_energy,
        Field::Power => o.power,
        Field::VRefEff(k) => o.v_ref_eff[k],
        Field::EInt(k) => o.e_int[k],
        Field::DerEInt(k) => o.der_e_int[k],
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn names_unique_and_vrs_are_positions() {
        let t = table();
        let mut names = HashSet::new();
        for (i, v) in t.iter().enumerate() {
            assert_eq!(v.vr as usize, i);
            assert!(names.insert(v.name.clone()), "duplicate {}", v.name);
            assert_eq!(index_of(v.field), i + 1);
        }
    }

    #[test]
    fn contract_names_and_units() {
        let unit = |n: &str| table().iter().find(|v| v.name == n).unwrap_or_else(|| panic!("{n}")).unit;
        let expect = [
            ("h", "m"),
            ("I_p", "kg.m2"),
            ("e_l", "1"),
            ("K_p", "1/s"),
            ("K_i", "1/s2"),
            ("lambda2", "1/(kg.m2)"),
            ("phi_0", "rad"),
            ("v_0[3]", "rad/s"),
            ("max_step", "s"),
            ("alpha[1]", "rad"),
            ("tau[3]", "N.m"),
            ("v_ref[2]", "m/s"),
            ("a_ref[3]", "rad/s2"),
            ("v[3]", "rad/s"),
            ("v_body[1]", "m/s"),
            ("a[1]", "m/s2"),
            ("theta_s_ddot[2]", "rad/s2"),
            ("theta_x_dot[1]", "rad/s"),
            ("tau_applied[1]", "N.m"),
            ("det_J_inx", "1/m2"),
            ("kinetic_energy", "J"),
            ("power", "W"),
        ];
        for (n, u) in expect {
            assert_eq!(unit(n), Some(u), "{n}");
        }
        for v in table() {
            if let Some(u) = v.unit {
                assert!(UNITS.iter().any(|d| d.name == u), "unit {u} undefined");
            }
        }
    }

    #[test]
    fn states_and_derivatives() {
        let st = states();
        assert_eq!(st.len(), crate::model::NS);
        for (x, d) in st {
            let dv = &table()[index_of(d) - 1];
            assert_eq!(dv.derivative_of, Some(x), "{}", dv.name);
        }
    }

    #[test]
    fn every_real_parameter_has_a_range_and_the_names_agree() {
        let params: Vec<&Variable> =
            table().iter().filter(|v| v.ty == Type::Real && v.causality == Causality::Parameter).collect();
        let fields: Vec<Field> = real_param_fields().collect();
        assert_eq!(params.len(), fields.len());
        for v in params {
            let (min, max) = (v.min.unwrap(), v.max.unwrap());
            assert!(min < max && min.is_finite() && max.is_finite(), "{}", v.name);
            assert!((min..=max).contains(&v.start.unwrap()), "{}: default outside its range", v.name);
            assert_eq!(param_name(v.field), v.name);
            assert!(fields.contains(&v.field), "{}", v.name);
        }
    }
}
