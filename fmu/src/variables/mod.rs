//! The one variable table of the FMU. `modelDescription.xml`, `documentation/index.html`, the
//! GUID and the value-reference dispatch of the binary are all derived from it; the FMI 3.0
//! view (`fmi3.rs`) is made from it too.
//!
//! Value references are the positions in the table (0-based); the ModelVariables index used by
//! ModelStructure is `vr + 1`. The rows are declared in `rows.rs`, the units and log categories
//! in `units.rs`; the physical parameters come from the robot description through the generated
//! `PARAMS` table, so adding one to `robots/c3p.toml` adds its row here, and the controller and
//! solver settings take their unit, description, default and range from its `RUNTIME_PARAMS`.

use c3p_generated::{ALPHA, N_CASTERS as N};
use c3p_model::{ModelParams, Param};
use std::sync::OnceLock;

pub mod fmi3;
mod rows;
mod units;

pub use rows::build;
pub use units::{UnitDef, UNITS};

pub use c3p_model::E_INT_NO_LIMIT;

/// The accepted range `[min, max]` of every Real parameter ([`Param::range`], the one list):
/// written into modelDescription.xml as `min`/`max` and enforced by
/// [`ModelParams::validate`](c3p_model::ModelParams::validate) at fmi2ExitInitializationMode,
/// so the XML and the binary cannot disagree.
pub const fn param_range(f: Field) -> Option<(f64, f64)> {
    match f.param() {
        Some(p) => Some(p.range()),
        None => match contact_param(f) {
            Some(p) => Some((p.min, p.max)),
            None => None,
        },
    }
}

/// The slip description's entry of a contact parameter (`mu`, `v_c`; C3Pslip.fmu only).
#[cfg(feature = "slip")]
pub const fn contact_param(f: Field) -> Option<&'static c3p_generated::c3p_slip::ParamInfo> {
    match f {
        Field::Mu => Some(c3p_generated::c3p_slip::param("mu")),
        Field::VC => Some(c3p_generated::c3p_slip::param("v_c")),
        _ => None,
    }
}

/// No contact parameters in C3P.fmu.
#[cfg(not(feature = "slip"))]
pub const fn contact_param(_f: Field) -> Option<&'static c3p_generated::ParamInfo> {
    None
}

/// Every Real parameter field, in table order ([`Param::all`], then the contact's).
pub fn real_param_fields() -> impl Iterator<Item = Field> {
    Param::all().map(Field::from).chain([Field::Mu, Field::VC].into_iter().filter(|&f| contact_param(f).is_some()))
}

/// The name of a Real parameter ([`Param::name`]; a test checks that it agrees with the table).
pub fn param_name(f: Field) -> String {
    match (f.param(), contact_param(f)) {
        (Some(p), _) => p.name(),
        (None, Some(c)) => c.name.to_string(),
        (None, None) => format!("{f:?}"),
    }
}

impl From<Param> for Field {
    fn from(p: Param) -> Field {
        match p {
            Param::Phys(i) => Field::Phys(i),
            Param::Kp => Field::Kp,
            Param::Ki => Field::Ki,
            Param::Lambda2 => Field::Lambda2,
            Param::X0 => Field::X0,
            Param::Y0 => Field::Y0,
            Param::Phi0 => Field::Phi0,
            Param::ThetaS0(i) => Field::ThetaS0(i),
            Param::ThetaX0(i) => Field::ThetaX0(i),
            Param::V0(k) => Field::V0(k),
            Param::RelTol => Field::RelTol,
            Param::AbsTol => Field::AbsTol,
            Param::MaxStep => Field::MaxStep,
            Param::KAx => Field::KAx,
            Param::TauMax => Field::TauMax,
            Param::EIntMax(k) => Field::EIntMax(k),
        }
    }
}

impl Field {
    /// The Real parameter of the model this field is bound to, if any.
    pub const fn param(self) -> Option<Param> {
        Some(match self {
            Field::Phys(i) => Param::Phys(i),
            Field::Kp => Param::Kp,
            Field::Ki => Param::Ki,
            Field::Lambda2 => Param::Lambda2,
            Field::X0 => Param::X0,
            Field::Y0 => Param::Y0,
            Field::Phi0 => Param::Phi0,
            Field::ThetaS0(i) => Param::ThetaS0(i),
            Field::ThetaX0(i) => Param::ThetaX0(i),
            Field::V0(k) => Param::V0(k),
            Field::RelTol => Param::RelTol,
            Field::AbsTol => Param::AbsTol,
            Field::MaxStep => Param::MaxStep,
            Field::KAx => Param::KAx,
            Field::TauMax => Param::TauMax,
            Field::EIntMax(k) => Param::EIntMax(k),
            _ => return None,
        })
    }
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
    /// Axes-level wheel-velocity gain (mode 1, c3p-model.md §10.3).
    KAx,
    /// Wheel torque limit, both modes.
    TauMax,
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
    PowerDrive,
    PowerDissipated,
    NormalLoad(usize),
    // the slip model's (C3Pslip.fmu): parameters, then outputs
    /// Wheel–floor friction coefficient.
    Mu,
    /// Regularisation speed of the contact friction.
    VC,
    /// The platform velocity of eq. (5) from the wheel and steering rates.
    VSensed(usize),
    /// Element `j` of the eq. (5) residual (wheels first).
    SlipResidual(usize),
    SlipIndicator,
    SlipLong(usize),
    SlipLat(usize),
    FrictionLong(usize),
    FrictionLat(usize),
    PowerSlip,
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
    pub fn name(self, version: crate::fmi::func::Version) -> &'static str {
        use crate::fmi::func::Version::*;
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
/// `X, Y, phi, theta_s, theta_x, v, e_int`; the slip model (C3Pslip.fmu) has the steering and
/// wheel rates as states too, after `v`.
pub fn states() -> Vec<(Field, Field)> {
    let mut s = vec![(Field::X, Field::V(0)), (Field::Y, Field::V(1)), (Field::Phi, Field::V(2))];
    s.extend((0..N).map(|i| (Field::ThetaS(i), Field::ThetaSDot(i))));
    s.extend((0..N).map(|i| (Field::ThetaX(i), Field::ThetaXDot(i))));
    s.extend((0..3).map(|k| (Field::V(k), Field::A(k))));
    if cfg!(feature = "slip") {
        s.extend((0..N).map(|i| (Field::ThetaSDot(i), Field::ThetaSDdot(i))));
        s.extend((0..N).map(|i| (Field::ThetaXDot(i), Field::ThetaXDdot(i))));
    }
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
    match f {
        Field::Alpha(i) => Some(ALPHA[i]),
        f => Some(f.param()?.get(mp)),
    }
}

/// Sets a Real parameter; false if `f` is not one.
pub fn set_real_param(mp: &mut ModelParams, f: Field, v: f64) -> bool {
    match f.param() {
        Some(p) => {
            p.set(mp, v);
            true
        }
        None => false,
    }
}

/// The fields that are not computed (time, parameters, constants, inputs), the others being the
/// outputs, locals and states: a pattern, so that a match over the computed fields (the values
/// of the outputs here, the ModelStructure in `description/structure.rs`) names every field and
/// a new one fails to compile until it is placed.
macro_rules! not_unknowns {
    () => {
        Field::Time
            | Field::Mode
            | Field::MaxInternalSteps
            | Field::Phys(_)
            | Field::Kp
            | Field::Ki
            | Field::Lambda2
            | Field::X0
            | Field::Y0
            | Field::Phi0
            | Field::ThetaS0(_)
            | Field::ThetaX0(_)
            | Field::V0(_)
            | Field::RelTol
            | Field::AbsTol
            | Field::MaxStep
            | Field::KAx
            | Field::TauMax
            | Field::EIntMax(_)
            | Field::Mu
            | Field::VC
            | Field::Alpha(_)
            | Field::Tau(_)
            | Field::VRef(_)
            | Field::ARef(_)
    };
}
pub(crate) use not_unknowns;

/// The outputs only the slip model has (C3Pslip.fmu), a pattern as [`not_unknowns`]: the
/// no-slip model's matches over the computed fields name them here, once.
macro_rules! slip_outputs {
    () => {
        Field::VSensed(_)
            | Field::SlipResidual(_)
            | Field::SlipIndicator
            | Field::SlipLong(_)
            | Field::SlipLat(_)
            | Field::FrictionLong(_)
            | Field::FrictionLat(_)
            | Field::PowerSlip
    };
}
pub(crate) use slip_outputs;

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
