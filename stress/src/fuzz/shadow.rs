//! The shadow of an instance: what FMI 2.0 and spec/fmu-interface.md say its state is after
//! the calls so far (phase, time, the values set), written out independently of the FMU, and
//! what a call may return.

use c3p_fmu::fmi::func::{Func, Interface};
use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::{table, Causality, Type};
use c3p_generated::{Params, PARAMS};

use crate::harness::LogSink;

pub const MAX_INSTANCES: usize = 3;
pub(super) const MAX_STATES: usize = 6;
pub(super) const MAX_BYTES: usize = 3;

/// The phases of the instance are the FMU's own (`c3p_fmu::fmi::func::Phase`), and where each
/// function may be called is read from the FMU's function table ([`allowed`]); the effects of
/// the calls are written out here.
pub(super) use c3p_fmu::fmi::func::Phase as Ph;

/// Whether the function table (`fmu/src/fmi/func.rs`) allows `f` on a Co-Simulation instance in
/// phase `ph`: a call anywhere else must be fmi2Error.
pub(super) fn allowed(f: Func, ph: Ph) -> bool {
    f.allowed_in(Interface::CoSimulation).contains(&ph)
}

/// The part of the shadow that is FMU state (saved and restored with it).
#[derive(Clone, Debug)]
pub(super) struct Core {
    pub(super) phase: Ph,
    pub(super) t: f64,
    pub(super) start: f64,
    pub(super) stop: Option<f64>,
    /// Real parameters and inputs, by value reference (NaN elsewhere).
    pub(super) reals: Vec<f64>,
    /// Integer parameters, by value reference.
    pub(super) ints: Vec<i32>,
    /// Restored from a crafted (re-checksummed) serialized state: only "no crash" is checked.
    pub(super) tainted: bool,
}

pub(super) fn default_core() -> Core {
    let n = table().len();
    let mut reals = vec![f64::NAN; n];
    let mut ints = vec![0; n];
    for v in table() {
        match (v.ty, v.causality) {
            (Type::Real, Causality::Parameter | Causality::Input) => reals[v.vr as usize] = v.start.unwrap_or(0.0),
            (Type::Integer, _) => ints[v.vr as usize] = v.start.unwrap_or(0.0) as i32,
            _ => {}
        }
    }
    Core { phase: Ph::Instantiated, t: 0.0, start: 0.0, stop: None, reals, ints, tainted: false }
}

pub(super) fn name_of(vr: u32) -> &'static str {
    &table()[vr as usize].name
}

/// The contract's validity rules (checked at fmi2ExitInitializationMode), written out here
/// independently of the FMU's own `validate`, plus the `min`/`max` the XML declares (the
/// contract: they match what the binary accepts).
pub(super) fn params_valid(c: &Core) -> bool {
    table().iter().filter(|v| v.ty == Type::Real && v.causality == Causality::Parameter).all(|v| {
        let x = c.reals[v.vr as usize];
        let in_xml_range = v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
        in_xml_range
            && match v.name.as_str() {
                // fmu-interface.md, Behaviour on bad input: a physical parameter of the
                // description is valid in its range (min/max; without a range in the
                // description, the positive doubles: lengths, masses, inertias); tolerances and
                // step are positive; gains and damping are >= 0
                n if PARAMS.iter().any(|p| p.name == n) => true,
                "rel_tol" | "abs_tol" | "max_step" => x > 0.0,
                "K_p" | "K_i" | "lambda2" => x >= 0.0,
                _ => x.is_finite(),
            }
    })
}

pub(super) fn phys(c: &Core) -> Params {
    // every physical parameter of the robot description, by its name (the generated list)
    Params::from_array(PARAMS.map(|p| c.reals[crate::harness::vr(p.name) as usize]))
}

pub(super) fn mode_of(c: &Core) -> i32 {
    c.ints[crate::harness::vr("mode") as usize]
}

pub(super) struct Slot {
    pub(super) c: fmi2Component,
    pub(super) log: Box<LogSink>,
    pub(super) _cb: Box<fmi2CallbackFunctions>,
    pub(super) core: Core,
    /// Status categories (warning, discard, error, fatal) passed to the logger.
    pub(super) status_log_on: [bool; 4],
}

pub(super) struct SavedState {
    pub(super) ptr: fmi2FMUstate,
    pub(super) core: Core,
}

/// What a call may return.
#[derive(Clone, Copy, Debug)]
pub(super) enum Expect {
    Is(fmi2Status),
    /// OK or Discard (a step the solver may or may not complete).
    Step,
    /// Either (the FMU may be lenient here, e.g. a getter in the Instantiated state).
    Either(fmi2Status, fmi2Status),
    /// Anything but Fatal (tainted instance).
    NotFatal,
}

impl Expect {
    pub(super) fn admits(self, s: fmi2Status) -> bool {
        match self {
            Expect::Is(x) => s == x,
            Expect::Step => s == FMI2_OK || s == FMI2_DISCARD,
            Expect::Either(a, b) => s == a || s == b,
            Expect::NotFatal => (FMI2_OK..=FMI2_ERROR).contains(&s),
        }
    }
}

pub(super) fn err_if(bad: bool) -> Expect {
    Expect::Is(if bad { FMI2_ERROR } else { FMI2_OK })
}

pub(super) const CATEGORIES: &[&str] = &[
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
    "logEvents",
    "logCalls",
    "logSolver",
    "logAll",
];
