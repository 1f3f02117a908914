//! The rows of the variable table, declared once, in value-reference order. A row is one
//! variable, or one per caster (`name[i]`), or one per platform axis X, Y, φ (`name[k]`); in a
//! description `{i}` is the caster, `{axis}` the world axis (X, Y, phi) and `{body}` the
//! platform-frame axis (x, y, phi). Start values of parameters are those of
//! [`ModelParams::default`]; the physical parameters are the rows of the generated `PARAMS`
//! (the robot description), placed where [`Row::physical`] stands.

use super::units::display_of;
use super::{derivative_of, param_range, real_param, Causality, Field, Type, Variability, Variable};
use c3p_generated::{N_CASTERS as N, PARAMS};
use c3p_model::ModelParams;

/// How many variables a row declares, and the fields they are bound to.
#[derive(Clone, Copy)]
enum Shape {
    One(Field),
    PerCaster(fn(usize) -> Field),
    PerAxis(fn(usize) -> Field),
    /// One per joint of the casters: the wheels, then the steering (2N).
    #[cfg_attr(not(feature = "slip"), allow(dead_code))]
    PerJoint(fn(usize) -> Field),
    /// The physical parameters of the robot description.
    Physical,
}

/// The unit of a row: one for all its variables, or one per platform axis.
#[derive(Clone, Copy)]
enum Unit {
    None,
    All(&'static str),
    Axes([&'static str; 3]),
}

#[derive(Clone, Copy)]
enum Start {
    /// Calculated (outputs, locals).
    None,
    /// The parameter's default ([`ModelParams::default`]) or constant.
    Default,
    /// Inputs start at zero.
    Zero,
}

#[derive(Clone, Copy)]
pub struct Row {
    name: &'static str,
    ty: Type,
    causality: Causality,
    variability: Variability,
    unit: Unit,
    /// Write the unit's display unit (degrees for angles)?
    display: bool,
    start: Start,
    shape: Shape,
    description: &'static str,
}

const V: Unit = Unit::Axes(["m/s", "m/s", "rad/s"]);
const A: Unit = Unit::Axes(["m/s2", "m/s2", "rad/s2"]);
const POSE: Unit = Unit::Axes(["m", "m", "rad"]);

impl Row {
    const fn new(name: &'static str, causality: Causality, unit: Unit, shape: Shape, description: &'static str) -> Row {
        let (variability, start, display) = match causality {
            Causality::Parameter => (Variability::Fixed, Start::Default, true),
            Causality::Input => (Variability::Continuous, Start::Zero, false),
            Causality::Output => (Variability::Continuous, Start::None, true),
            Causality::Local | Causality::Independent => (Variability::Continuous, Start::None, false),
        };
        Row { name, ty: Type::Real, causality, variability, unit, display, start, shape, description }
    }
    const fn param(name: &'static str, unit: Unit, shape: Shape, description: &'static str) -> Row {
        Row::new(name, Causality::Parameter, unit, shape, description)
    }
    /// A controller or solver setting: name, unit and description from the robot description.
    const fn runtime(name: &'static str, shape: Shape) -> Row {
        let p = c3p_generated::runtime_param(name);
        Row::param(p.name, Unit::All(p.unit), shape, p.description)
    }
    /// A contact parameter of the slip description.
    #[cfg(feature = "slip")]
    const fn contact(name: &'static str, field: Field) -> Row {
        let p = c3p_generated::c3p_slip::param(name);
        Row::param(p.name, Unit::All(p.unit), One(field), p.description)
    }
    const fn int_param(name: &'static str, field: Field, description: &'static str) -> Row {
        let r = Row::new(name, Causality::Parameter, Unit::None, Shape::One(field), description);
        Row { ty: Type::Integer, display: false, ..r }
    }
    const fn physical() -> Row {
        Row::param("", Unit::None, Shape::Physical, "")
    }
    const fn constant(name: &'static str, unit: Unit, shape: Shape, description: &'static str) -> Row {
        let r = Row::new(name, Causality::Local, unit, shape, description);
        Row { variability: Variability::Constant, start: Start::Default, display: true, ..r }
    }
    const fn input(name: &'static str, unit: Unit, shape: Shape, description: &'static str) -> Row {
        Row::new(name, Causality::Input, unit, shape, description)
    }
    const fn output(name: &'static str, unit: Unit, shape: Shape, description: &'static str) -> Row {
        Row::new(name, Causality::Output, unit, shape, description)
    }
    const fn local(name: &'static str, unit: Unit, shape: Shape, description: &'static str) -> Row {
        Row::new(name, Causality::Local, unit, shape, description)
    }
}

use Shape::{One, PerAxis, PerCaster};
const fn u(s: &'static str) -> Unit {
    Unit::All(s)
}

/// The table, in value-reference order (appended rows keep earlier value references).
#[rustfmt::skip]
const ROWS: &[Row] = &[
    Row::int_param("mode", Field::Mode, "0 = torque input (plant only); 1 = velocity control loop of [P] Fig. 4 inside the FMU"),
    Row::physical(),
    Row::runtime("K_p", One(Field::Kp)),
    Row::runtime("K_i", One(Field::Ki)),
    Row::runtime("lambda2", One(Field::Lambda2)),
    Row::param("X_0", u("m"), One(Field::X0), "initial X position"),
    Row::param("Y_0", u("m"), One(Field::Y0), "initial Y position"),
    Row::param("phi_0", u("rad"), One(Field::Phi0), "initial yaw angle"),
    Row::param("theta_s_0", u("rad"), PerCaster(Field::ThetaS0), "initial steering angle of caster {i}"),
    Row::param("theta_x_0", u("rad"), PerCaster(Field::ThetaX0), "initial wheel angle of caster {i}"),
    Row::param("v_0", V, PerAxis(Field::V0), "initial platform velocity d{axis}/dt (world frame)"),
    Row::runtime("rel_tol", One(Field::RelTol)),
    Row::runtime("abs_tol", One(Field::AbsTol)),
    Row::runtime("max_step", One(Field::MaxStep)),
    Row::int_param("max_internal_steps", Field::MaxInternalSteps, "largest number of internal solver steps per communication step (then fmi2Discard)"),
    Row::constant("alpha", u("rad"), PerCaster(Field::Alpha), "hip angle of caster {i} (structural, from robots/c3p.toml)"),
    Row::input("tau", u("N.m"), PerCaster(Field::Tau), "wheel torque of caster {i} (mode 0)"),
    Row::input("v_ref", V, PerAxis(Field::VRef), "reference platform velocity d{axis}/dt (mode 1, world frame)"),
    Row::input("a_ref", A, PerAxis(Field::ARef), "reference platform acceleration d2{axis}/dt2 (mode 1, world frame)"),
    Row::output("X", u("m"), One(Field::X), "platform position X (world frame)"),
    Row::output("Y", u("m"), One(Field::Y), "platform position Y (world frame)"),
    Row::output("phi", u("rad"), One(Field::Phi), "platform yaw angle"),
    Row::output("v", V, PerAxis(Field::V), "platform velocity d{axis}/dt, world frame"),
    Row::output("v_body", V, PerAxis(Field::VBody), "platform velocity, platform frame ({body} component)"),
    Row::output("a", A, PerAxis(Field::A), "platform acceleration d2{axis}/dt2, world frame"),
    Row::output("theta_s", u("rad"), PerCaster(Field::ThetaS), "steering angle (continuous, not wrapped) of caster {i}"),
    Row::output("theta_s_dot", u("rad/s"), PerCaster(Field::ThetaSDot), "steering rate of caster {i}"),
    Row::output("theta_s_ddot", u("rad/s2"), PerCaster(Field::ThetaSDdot), "steering acceleration (eq. 7) of caster {i}"),
    Row::output("theta_x", u("rad"), PerCaster(Field::ThetaX), "wheel angle of caster {i}"),
    Row::output("theta_x_dot", u("rad/s"), PerCaster(Field::ThetaXDot), "wheel rate of caster {i}"),
    Row::output("theta_x_ddot", u("rad/s2"), PerCaster(Field::ThetaXDdot), "wheel acceleration (eq. 7) of caster {i}"),
    Row::output("tau_applied", u("N.m"), PerCaster(Field::TauApplied), "torque acting on the wheel (mode 0: input, mode 1: controller) of caster {i}"),
    Row::output("det_J_inx", u("1/m2"), One(Field::DetJInx), "det J_inx of eq. (2) (with other than 3 casters: sqrt(det(J_inxᵀ J_inx))); zero at singular configurations"),
    Row::output("kinetic_energy", u("J"), One(Field::KineticEnergy), "kinetic energy T"),
    Row::output("power", u("W"), One(Field::Power), "tau . theta_x_dot, the power the wheels put in"),
    Row::local("v_ref_eff", V, PerAxis(Field::VRefEff), "reference velocity in effect, v_ref + a_ref (t - t_set), d{axis}/dt"),
    Row::local("e_int", POSE, PerAxis(Field::EInt), "PI integrator state, integral of the {axis} velocity error (mode 1)"),
    Row::local("der(e_int[{k}])", V, PerAxis(Field::DerEInt), "derivative of e_int[{k}]: the {axis} velocity error v_ref - v in mode 1, 0 in mode 0"),
    Row::runtime("k_ax", One(Field::KAx)),
    Row::runtime("tau_max", One(Field::TauMax)),
    Row::output("power_drive", u("W"), One(Field::PowerDrive), "tau . theta_x_dot, the power the drives put in (c3p-model.md section 10.2)"),
    Row::output("power_dissipated", u("W"), One(Field::PowerDissipated), "-Q . qdot >= 0, the power friction and rolling resistance take out (c3p-model.md section 10.2)"),
    Row::output("normal_load", u("N"), PerCaster(Field::NormalLoad), "static normal load on caster {i} (c3p-model.md section 10.2)"),
    Row::param("e_int_max", POSE, PerAxis(Field::EIntMax), "anti-windup bound of the PI integrator e_int[{k}] (mode 1): |e_int| <= e_int_max; the default (the largest double) means no limit, as in [P]"),
];

/// The slip model's rows (C3Pslip.fmu, fmu-interface.md "Slip model"), after those of C3P.fmu:
/// the contact's parameters (name, unit, description and range from robots/c3p-slip.toml), then
/// what the contact adds to the outputs.
#[cfg(feature = "slip")]
#[rustfmt::skip]
const SLIP_ROWS: &[Row] = &[
    Row::contact("mu", Field::Mu),
    Row::contact("v_c", Field::VC),
    Row::output("v_sensed", V, PerAxis(Field::VSensed), "platform velocity d{axis}/dt of eq. (5) from the wheel and steering rates, world frame: what the mode-1 loop sees"),
    Row::output("slip_residual", u("rad/s"), Shape::PerJoint(Field::SlipResidual), "element {i} of the eq. (5) residual (I - A A+)[theta_x_dot; theta_s_dot] (wheels 1..N, then steering 1..N); zero while no wheel slips"),
    Row::output("slip_indicator", u("rad/s"), One(Field::SlipIndicator), "norm of slip_residual: the paper's eq. (5) slip detection"),
    Row::output("slip_long", u("m/s"), PerCaster(Field::SlipLong), "slip velocity of wheel {i} along its rolling direction"),
    Row::output("slip_lat", u("m/s"), PerCaster(Field::SlipLat), "slip velocity of wheel {i} along its axle"),
    Row::output("friction_force_long", u("N"), PerCaster(Field::FrictionLong), "friction force of the floor on wheel {i} along its rolling direction"),
    Row::output("friction_force_lat", u("N"), PerCaster(Field::FrictionLat), "friction force of the floor on wheel {i} along its axle"),
    Row::output("power_slip", u("W"), One(Field::PowerSlip), "-sum F . v_slip >= 0, the power the sliding contacts take out (c3p-model.md section 11)"),
];
#[cfg(not(feature = "slip"))]
const SLIP_ROWS: &[Row] = &[];

const AXIS: [&str; 3] = ["X", "Y", "phi"];
const BODY: [&str; 3] = ["x", "y", "phi"];

/// Fills the placeholders of a name or description for element `k` (0-based).
fn fill(text: &str, k: usize) -> String {
    text.replace("{i}", &(k + 1).to_string())
        .replace("{k}", &(k + 1).to_string())
        .replace("{axis}", AXIS[k.min(2)])
        .replace("{body}", BODY[k.min(2)])
}

/// Builds the table. The writers of the XML and the docs use the shared [`super::table`]; the
/// FMU binary never touches that process-wide copy (it would outlive a dlclose): each instance
/// owns the table it builds, see `Instance::create`.
pub fn build() -> Vec<Variable> {
    let defaults = ModelParams::default();
    let mut vars: Vec<Variable> = Vec::new();
    let mut push = |name: String, row: &Row, unit: Option<&'static str>, field: Field, description: String| {
        let start = match row.start {
            Start::None => None,
            Start::Zero => Some(0.0),
            Start::Default => match field {
                Field::Mode => Some(defaults.mode as f64),
                Field::MaxInternalSteps => Some(defaults.max_internal_steps as f64),
                f => real_param(&defaults, f).or(super::contact_param(f).map(|p| p.default)),
            },
        };
        let (min, max) = match field {
            Field::Mode => (Some(0.0), Some(1.0)),
            Field::MaxInternalSteps => {
                let (lo, hi) = c3p_model::MAX_INTERNAL_STEPS_RANGE;
                (Some(lo as f64), Some(hi as f64))
            }
            f if row.causality == Causality::Parameter => {
                let r = param_range(f);
                debug_assert!(r.is_some(), "Real parameter {name} has no range in param_range");
                (r.map(|r| r.0), r.map(|r| r.1))
            }
            _ => (None, None),
        };
        vars.push(Variable {
            name,
            vr: vars.len() as u32,
            ty: row.ty,
            causality: row.causality,
            variability: row.variability,
            start,
            min,
            max,
            unit,
            display_unit: if row.display { unit.and_then(display_of) } else { None },
            description,
            field,
            derivative_of: derivative_of(field),
        });
    };
    for row in ROWS.iter().chain(SLIP_ROWS) {
        let unit = |k: usize| match row.unit {
            Unit::None => None,
            Unit::All(u) => Some(u),
            Unit::Axes(us) => Some(us[k]),
        };
        let indexed = |k: usize| {
            if row.name.contains("{k}") {
                fill(row.name, k)
            } else {
                format!("{}[{}]", row.name, k + 1)
            }
        };
        match row.shape {
            Shape::One(f) => push(row.name.into(), row, unit(0), f, row.description.into()),
            Shape::PerCaster(f) => (0..N).for_each(|i| push(indexed(i), row, unit(0), f(i), fill(row.description, i))),
            Shape::PerAxis(f) => (0..3).for_each(|k| push(indexed(k), row, unit(k), f(k), fill(row.description, k))),
            Shape::PerJoint(f) => {
                (0..2 * N).for_each(|j| push(indexed(j), row, unit(0), f(j), fill(row.description, j)))
            }
            Shape::Physical => {
                for (i, p) in PARAMS.iter().enumerate() {
                    push(p.name.into(), row, Some(p.unit), Field::Phys(i), p.description.into());
                }
            }
        }
    }
    vars
}
