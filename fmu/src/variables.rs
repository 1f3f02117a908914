//! The one variable table of the FMU. `modelDescription.xml`, `documentation/index.html`, the
//! GUID and the value-reference dispatch of the binary are all derived from it.
//!
//! Value references are the positions in the table (0-based); the ModelVariables index used by
//! ModelStructure is `vr + 1`.

use crate::model::{ModelParams, Outputs};
use c3p_generated::{ALPHA, N_CASTERS as N};
use std::sync::OnceLock;

/// No limit: the default of `e_int_max` (the paper's PI law, unchanged).
pub const E_INT_NO_LIMIT: f64 = f64::MAX;

/// The accepted range `[min, max]` of every Real parameter: written into modelDescription.xml as
/// `min`/`max` and enforced by [`ModelParams::validate`] at fmi2ExitInitializationMode, so the
/// XML and the binary cannot disagree. Physically sensible for a mobile platform (SI units);
/// the positivity rules of the contract are the lower bounds.
pub const fn param_range(f: Field) -> Option<(f64, f64)> {
    Some(match f {
        Field::H => (1e-3, 1e2),
        Field::D | Field::R => (1e-4, 1e1),
        Field::MP => (1e-3, 1e5),
        Field::MW | Field::ML => (1e-6, 1e4),
        Field::IP => (1e-6, 1e5),
        Field::IWx | Field::IWz | Field::IL => (1e-10, 1e3),
        Field::EL => (0.0, 1.0),
        Field::Kp | Field::Ki | Field::Lambda2 => (0.0, 1e8),
        Field::X0 | Field::Y0 => (-1e9, 1e9),
        Field::Phi0 | Field::ThetaS0(_) | Field::ThetaX0(_) => (-1e6, 1e6),
        Field::V0(_) => (-1e3, 1e3),
        Field::RelTol => (1e-15, 1e-1),
        Field::AbsTol => (1e-20, 1.0),
        Field::MaxStep => (1e-9, 1e3),
        Field::EIntMax(_) => (0.0, E_INT_NO_LIMIT),
        _ => return None,
    })
}

/// Every Real parameter field, in table order.
pub fn real_param_fields() -> impl Iterator<Item = Field> {
    let scalars = [
        Field::H,
        Field::D,
        Field::R,
        Field::MP,
        Field::IP,
        Field::MW,
        Field::IWx,
        Field::IWz,
        Field::ML,
        Field::IL,
        Field::EL,
        Field::Kp,
        Field::Ki,
        Field::Lambda2,
        Field::X0,
        Field::Y0,
        Field::Phi0,
    ];
    scalars
        .into_iter()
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
        Field::H => "h",
        Field::D => "d",
        Field::R => "r",
        Field::MP => "M_p",
        Field::IP => "I_p",
        Field::MW => "m_w",
        Field::IWx => "I_wx",
        Field::IWz => "I_wz",
        Field::ML => "m_l",
        Field::IL => "I_l",
        Field::EL => "e_l",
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
    H,
    D,
    R,
    MP,
    IP,
    MW,
    IWx,
    IWz,
    ML,
    IL,
    EL,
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

/// Units of the contract with their SI base-unit exponents (kg, m, s, rad) and display units
/// (name, factor).
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub display: &'static [(&'static str, f64)],
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

pub const UNITS: &[UnitDef] = &[
    UnitDef { name: "1", kg: 0, m: 0, s: 0, rad: 0, display: &[] },
    UnitDef { name: "m", kg: 0, m: 1, s: 0, rad: 0, display: &[] },
    UnitDef { name: "rad", kg: 0, m: 0, s: 0, rad: 1, display: &[("deg", DEG)] },
    UnitDef { name: "s", kg: 0, m: 0, s: 1, rad: 0, display: &[] },
    UnitDef { name: "kg", kg: 1, m: 0, s: 0, rad: 0, display: &[] },
    UnitDef { name: "kg.m2", kg: 1, m: 2, s: 0, rad: 0, display: &[] },
    UnitDef { name: "m/s", kg: 0, m: 1, s: -1, rad: 0, display: &[] },
    UnitDef { name: "rad/s", kg: 0, m: 0, s: -1, rad: 1, display: &[("deg/s", DEG)] },
    UnitDef { name: "m/s2", kg: 0, m: 1, s: -2, rad: 0, display: &[] },
    UnitDef { name: "rad/s2", kg: 0, m: 0, s: -2, rad: 1, display: &[("deg/s2", DEG)] },
    UnitDef { name: "N.m", kg: 1, m: 2, s: -2, rad: 0, display: &[] },
    UnitDef { name: "J", kg: 1, m: 2, s: -2, rad: 0, display: &[] },
    UnitDef { name: "W", kg: 1, m: 2, s: -3, rad: 0, display: &[] },
    UnitDef { name: "1/m2", kg: 0, m: -2, s: 0, rad: 0, display: &[] },
    UnitDef { name: "1/s", kg: 0, m: 0, s: -1, rad: 0, display: &[] },
    UnitDef { name: "1/s2", kg: 0, m: 0, s: -2, rad: 0, display: &[] },
    UnitDef { name: "1/(kg.m2)", kg: -1, m: -2, s: 0, rad: 0, display: &[] },
];

/// Log categories (name, description). The first four carry messages of that status.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusDiscard", "Messages with status fmi2Discard (solver could not complete a step)"),
    ("logStatusError", "Messages with status fmi2Error (refused calls, bad input)"),
    ("logStatusFatal", "Messages with status fmi2Fatal (broken instance, caught panic)"),
    ("logEvents", "Mode changes of the instance (initialization, termination, reset, FMU state)"),
    ("logCalls", "Every call of an fmi2 function with its arguments"),
    ("logSolver", "Internal solver statistics per communication step"),
    ("logAll", "All debug messages"),
];

const PLATFORM_V_UNITS: [&str; 3] = ["m/s", "m/s", "rad/s"];
const PLATFORM_A_UNITS: [&str; 3] = ["m/s2", "m/s2", "rad/s2"];
const AXIS: [&str; 3] = ["X", "Y", "phi"];

fn display_of(unit: &str) -> Option<&'static str> {
    match unit {
        "rad" => Some("deg"),
        "rad/s" => Some("deg/s"),
        "rad/s2" => Some("deg/s2"),
        _ => None,
    }
}

struct Builder {
    vars: Vec<Variable>,
}

impl Builder {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: String,
        ty: Type,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: Option<&'static str>,
        display: bool,
        description: String,
        field: Field,
    ) {
        let vr = self.vars.len() as u32;
        let range = if ty == Type::Real && causality == Causality::Parameter { param_range(field) } else { None };
        debug_assert!(
            !(ty == Type::Real && causality == Causality::Parameter) || range.is_some(),
            "Real parameter {name} has no range in param_range"
        );
        self.vars.push(Variable {
            name,
            vr,
            ty,
            causality,
            variability,
            start,
            min: range.map(|r| r.0),
            max: range.map(|r| r.1),
            unit,
            display_unit: if display { unit.and_then(display_of) } else { None },
            description,
            field,
            derivative_of: derivative_of(field),
        });
    }

    fn param(&mut self, name: &str, unit: &'static str, field: Field, desc: &str, start: f64) {
        self.push(
            name.into(),
            Type::Real,
            Causality::Parameter,
            Variability::Fixed,
            Some(start),
            Some(unit),
            true,
            desc.into(),
            field,
        );
    }

    fn output(&mut self, name: String, unit: &'static str, field: Field, desc: String) {
        self.push(name, Type::Real, Causality::Output, Variability::Continuous, None, Some(unit), true, desc, field);
    }
}

/// Builds the table. The writers of the XML and the docs use the shared [`table`]; the FMU
/// binary never touches that process-wide copy (it would outlive a dlclose): each instance
/// owns the table it builds, see `Instance::new`.
pub fn build() -> Vec<Variable> {
    let d = ModelParams::default();
    let p = d.phys;
    let mut b = Builder { vars: Vec::new() };

    b.push(
        "mode".into(),
        Type::Integer,
        Causality::Parameter,
        Variability::Fixed,
        Some(d.mode as f64),
        None,
        false,
        "0 = torque input (plant only); 1 = velocity control loop of [P] Fig. 4 inside the FMU".into(),
        Field::Mode,
    );
    b.vars.last_mut().unwrap().min = Some(0.0);
    b.vars.last_mut().unwrap().max = Some(1.0);
    b.param("h", "m", Field::H, "hip radius (platform centre to steering axis)", p.h);
    b.param("d", "m", Field::D, "caster offset (steering axis to wheel centre)", p.d);
    b.param("r", "m", Field::R, "wheel radius", p.r);
    b.param("M_p", "kg", Field::MP, "platform mass (without links and wheels)", p.m_p);
    b.param("I_p", "kg.m2", Field::IP, "platform yaw inertia about its centre", p.i_p);
    b.param("m_w", "kg", Field::MW, "wheel mass", p.m_w);
    b.param("I_wx", "kg.m2", Field::IWx, "wheel spin inertia", p.i_wx);
    b.param("I_wz", "kg.m2", Field::IWz, "wheel yaw inertia", p.i_wz);
    b.param("m_l", "kg", Field::ML, "steering link mass", p.m_l);
    b.param("I_l", "kg.m2", Field::IL, "steering link yaw inertia about its CoM", p.i_l);
    b.param("e_l", "1", Field::EL, "link CoM position H - e_l d w (fraction of d, in [0, 1])", p.e_l);
    b.param("K_p", "1/s", Field::Kp, "PI velocity controller, proportional gain (all three axes)", d.k_p);
    b.param("K_i", "1/s2", Field::Ki, "PI velocity controller, integral gain (all three axes)", d.k_i);
    b.param("lambda2", "1/(kg.m2)", Field::Lambda2, "damping of the inverse dynamics (spec section 6)", d.lambda2);
    b.param("X_0", "m", Field::X0, "initial X position", d.x_0);
    b.param("Y_0", "m", Field::Y0, "initial Y position", d.y_0);
    b.param("phi_0", "rad", Field::Phi0, "initial yaw angle", d.phi_0);
    for i in 0..N {
        b.param(
            &format!("theta_s_0[{}]", i + 1),
            "rad",
            Field::ThetaS0(i),
            &format!("initial steering angle of caster {}", i + 1),
            d.theta_s_0[i],
        );
    }
    for i in 0..N {
        b.param(
            &format!("theta_x_0[{}]", i + 1),
            "rad",
            Field::ThetaX0(i),
            &format!("initial wheel angle of caster {}", i + 1),
            d.theta_x_0[i],
        );
    }
    for k in 0..3 {
        b.param(
            &format!("v_0[{}]", k + 1),
            PLATFORM_V_UNITS[k],
            Field::V0(k),
            &format!("initial platform velocity d{}/dt (world frame)", AXIS[k]),
            d.v_0[k],
        );
    }
    b.param("rel_tol", "1", Field::RelTol, "internal solver relative tolerance", d.rel_tol);
    b.param("abs_tol", "1", Field::AbsTol, "internal solver absolute tolerance", d.abs_tol);
    b.param(
        "max_step",
        "s",
        Field::MaxStep,
        "largest internal step (the communication step bounds it too)",
        d.max_step,
    );
    b.push(
        "max_internal_steps".into(),
        Type::Integer,
        Causality::Parameter,
        Variability::Fixed,
        Some(d.max_internal_steps as f64),
        None,
        false,
        "largest number of internal solver steps per communication step (then fmi2Discard)".into(),
        Field::MaxInternalSteps,
    );
    b.vars.last_mut().unwrap().min = Some(1.0);

    for i in 0..N {
        b.push(
            format!("alpha[{}]", i + 1),
            Type::Real,
            Causality::Local,
            Variability::Constant,
            Some(ALPHA[i]),
            Some("rad"),
            true,
            format!("hip angle of caster {} (structural, from robots/c3p.toml)", i + 1),
            Field::Alpha(i),
        );
    }

    for i in 0..N {
        b.push(
            format!("tau[{}]", i + 1),
            Type::Real,
            Causality::Input,
            Variability::Continuous,
            Some(0.0),
            Some("N.m"),
            false,
            format!("wheel torque of caster {} (mode 0)", i + 1),
            Field::Tau(i),
        );
    }
    for k in 0..3 {
        b.push(
            format!("v_ref[{}]", k + 1),
            Type::Real,
            Causality::Input,
            Variability::Continuous,
            Some(0.0),
            Some(PLATFORM_V_UNITS[k]),
            false,
            format!("reference platform velocity d{}/dt (mode 1, world frame)", AXIS[k]),
            Field::VRef(k),
        );
    }
    for k in 0..3 {
        b.push(
            format!("a_ref[{}]", k + 1),
            Type::Real,
            Causality::Input,
            Variability::Continuous,
            Some(0.0),
            Some(PLATFORM_A_UNITS[k]),
            false,
            format!("reference platform acceleration d2{}/dt2 (mode 1, world frame)", AXIS[k]),
            Field::ARef(k),
        );
    }

    b.output("X".into(), "m", Field::X, "platform position X (world frame)".into());
    b.output("Y".into(), "m", Field::Y, "platform position Y (world frame)".into());
    b.output("phi".into(), "rad", Field::Phi, "platform yaw angle".into());
    for k in 0..3 {
        b.output(
            format!("v[{}]", k + 1),
            PLATFORM_V_UNITS[k],
            Field::V(k),
            format!("platform velocity d{}/dt, world frame", AXIS[k]),
        );
    }
    let body = ["x", "y", "phi"];
    for k in 0..3 {
        b.output(
            format!("v_body[{}]", k + 1),
            PLATFORM_V_UNITS[k],
            Field::VBody(k),
            format!("platform velocity, platform frame ({} component)", body[k]),
        );
    }
    for k in 0..3 {
        b.output(
            format!("a[{}]", k + 1),
            PLATFORM_A_UNITS[k],
            Field::A(k),
            format!("platform acceleration d2{}/dt2, world frame", AXIS[k]),
        );
    }
    type PerCaster = (&'static str, &'static str, fn(usize) -> Field, &'static str);
    let per_caster: [PerCaster; 7] = [
        ("theta_s", "rad", Field::ThetaS, "steering angle (continuous, not wrapped) of caster"),
        ("theta_s_dot", "rad/s", Field::ThetaSDot, "steering rate of caster"),
        ("theta_s_ddot", "rad/s2", Field::ThetaSDdot, "steering acceleration (eq. 7) of caster"),
        ("theta_x", "rad", Field::ThetaX, "wheel angle of caster"),
        ("theta_x_dot", "rad/s", Field::ThetaXDot, "wheel rate of caster"),
        ("theta_x_ddot", "rad/s2", Field::ThetaXDdot, "wheel acceleration (eq. 7) of caster"),
        (
            "tau_applied",
            "N.m",
            Field::TauApplied,
            "torque acting on the wheel (mode 0: input, mode 1: controller) of caster",
        ),
    ];
    for (name, unit, f, desc) in per_caster {
        for i in 0..N {
            b.output(format!("{name}[{}]", i + 1), unit, f(i), format!("{desc} {}", i + 1));
        }
    }
    b.output(
        "det_J_inx".into(),
        "1/m2",
        Field::DetJInx,
        if N == 3 {
            "det J_inx of eq. (2); zero at singular configurations".into()
        } else {
            "sqrt(det(J_inxᵀ J_inx)), J_inx of eq. (2) being non-square here; zero at singular configurations".into()
        },
    );
    b.output("kinetic_energy".into(), "J", Field::KineticEnergy, "kinetic energy T".into());
    b.output("power".into(), "W", Field::Power, "tau . theta_x_dot, the power the wheels put in".into());

    for k in 0..3 {
        b.push(
            format!("v_ref_eff[{}]", k + 1),
            Type::Real,
            Causality::Local,
            Variability::Continuous,
            None,
            Some(PLATFORM_V_UNITS[k]),
            false,
            format!("reference velocity in effect, v_ref + a_ref (t - t_set), d{}/dt", AXIS[k]),
            Field::VRefEff(k),
        );
    }
    for k in 0..3 {
        b.push(
            format!("e_int[{}]", k + 1),
            Type::Real,
            Causality::Local,
            Variability::Continuous,
            None,
            Some(["m", "m", "rad"][k]),
            false,
            format!("PI integrator state, integral of the {} velocity error (mode 1)", AXIS[k]),
            Field::EInt(k),
        );
    }
    for k in 0..3 {
        b.push(
            format!("der(e_int[{}])", k + 1),
            Type::Real,
            Causality::Local,
            Variability::Continuous,
            None,
            Some(PLATFORM_V_UNITS[k]),
            false,
            format!("derivative of e_int[{}]: the {} velocity error v_ref - v in mode 1, 0 in mode 0", k + 1, AXIS[k]),
            Field::DerEInt(k),
        );
    }
    // Appended after the locals so that the value references above stay as they were.
    for k in 0..3 {
        b.param(
            &format!("e_int_max[{}]", k + 1),
            ["m", "m", "rad"][k],
            Field::EIntMax(k),
            &format!(
                "anti-windup bound of the PI integrator e_int[{}] (mode 1): |e_int| <= e_int_max; the default \
(the largest double) means no limit, as in [P]",
                k + 1
            ),
            d.e_int_max[k],
        );
    }
    b.vars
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

fn derivative_of(f: Field) -> Option<Field> {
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
    let mut copy = *mp;
    real_param_mut(&mut copy, f).map(|r| *r).or(match f {
        Field::Alpha(i) => Some(ALPHA[i]),
        _ => None,
    })
}

/// Mutable access to a Real parameter.
pub fn real_param_mut(mp: &mut ModelParams, f: Field) -> Option<&mut f64> {
    let p = &mut mp.phys;
    Some(match f {
        Field::H => &mut p.h,
        Field::D => &mut p.d,
        Field::R => &mut p.r,
        Field::MP => &mut p.m_p,
        Field::IP => &mut p.i_p,
        Field::MW => &mut p.m_w,
        Field::IWx => &mut p.i_wx,
        Field::IWz => &mut p.i_wz,
        Field::ML => &mut p.m_l,
        Field::IL => &mut p.i_l,
        Field::EL => &mut p.e_l,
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
