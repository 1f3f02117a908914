//! One FMU instance: the FMI 2.0 co-simulation state machine, value access by value reference,
//! stepping, and FMU states, all in safe Rust. The C layer (`ffi.rs`) only converts pointers.
//!
//! Refusals (bad value reference, wrong type, wrong state, bad value, bad step) return
//! [`Status::Error`] with a log line naming the function and the value, and change nothing: the
//! instance stays usable.

use crate::fmi2_types::Status;
use crate::logger::{Category, Logger};
use crate::model::{derivative, outputs, Inputs, ModelParams, Outputs, NS};
use crate::solver::{integrate_fsal, Settings, Stats};
use crate::variables::{self, Causality, Field, Type, Variable};
use std::sync::Arc;

/// At most this many problems of one call are logged (and checked): a caller's count `nvr`
/// never makes the FMU allocate or log in proportion to it.
pub const MAX_PROBLEMS_LOGGED: usize = 8;

/// Where the instance is in the FMI 2.0 state machines (Co-Simulation: Instantiated →
/// InitializationMode → StepComplete → Terminated; Model Exchange: Instantiated →
/// InitializationMode → EventMode ⇄ ContinuousTimeMode → Terminated). A refused call leaves it
/// where it was; fmi2Discard leaves it in `StepComplete` at the last successful time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    EventMode = 4,
    ContinuousTimeMode = 5,
}

impl Phase {
    pub fn from_u8(v: u8) -> Option<Phase> {
        Some(match v {
            0 => Phase::Instantiated,
            1 => Phase::InitializationMode,
            2 => Phase::StepComplete,
            3 => Phase::Terminated,
            4 => Phase::EventMode,
            5 => Phase::ContinuousTimeMode,
            _ => return None,
        })
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::StepComplete => "StepComplete",
            Phase::Terminated => "Terminated",
            Phase::EventMode => "EventMode",
            Phase::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// Is the instance initialized (past fmi2ExitInitializationMode)?
    pub fn initialized(self) -> bool {
        matches!(self, Phase::StepComplete | Phase::Terminated | Phase::EventMode | Phase::ContinuousTimeMode)
    }

    /// Can an instance of `interface` be in this phase?
    pub fn belongs_to(self, interface: Interface) -> bool {
        match self {
            Phase::Instantiated | Phase::InitializationMode | Phase::Terminated => true,
            Phase::StepComplete => interface == Interface::CoSimulation,
            Phase::EventMode | Phase::ContinuousTimeMode => interface == Interface::ModelExchange,
        }
    }
}

/// Which FMI 2.0 interface an instance was created for (`fmuType` of fmi2Instantiate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// Everything that decides the future of an instance: the FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Core {
    pub phase: Phase,
    pub params: ModelParams,
    pub inputs: Inputs,
    pub t: f64,
    pub y: [f64; NS],
    /// Step-size proposal of the internal solver (≤ 0: choose anew).
    pub h: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
}

impl Core {
    pub fn new() -> Self {
        let params = ModelParams::default();
        Self {
            phase: Phase::Instantiated,
            params,
            inputs: Inputs::new(0.0),
            t: 0.0,
            y: params.initial_state(),
            h: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
        }
    }
}

impl Default for Core {
    fn default() -> Self {
        Self::new()
    }
}

/// Which of the kinds of fmi2Get*Status are asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
    Unknown(i32),
}

pub struct Instance {
    pub logger: Logger,
    pub interface: Interface,
    pub core: Core,
    /// The variable table, owned by the instance (a process-wide copy would outlive a dlclose
    /// of the library; issue 12 item 1).
    pub(crate) vars: Arc<[Variable]>,
    /// Mode 1: an episode of "cannot follow the reference at a singular configuration" is going
    /// on (its warning has been logged). Not part of the FMU state: it only decides logging.
    pub(crate) singular_episode: bool,
    pub(crate) cache: Option<Outputs>,
    /// f(t, y) at the current state with the current inputs, from the last step (cleared by
    /// anything that changes inputs, parameters or state). Recomputing it gives the same bits,
    /// so it is not part of the FMU state.
    pub(crate) fsal: Option<[f64; NS]>,
    pub stats: Stats,
}

/// Below this normalised |det J_inx| ([`crate::model::conditioning`]) a configuration counts as
/// singular for the mode-1 tracking warning.
pub const SINGULAR_CONDITIONING: f64 = 1e-6;
/// A velocity error above this (relative to 1 + |reference|) counts as not following.
pub const TRACKING_TOLERANCE: f64 = 1e-2;

fn c_t_of(r: &Result<(), crate::solver::SolverError>, t_end: f64) -> f64 {
    match r {
        Ok(()) => t_end,
        Err(crate::solver::SolverError::StepSizeUnderflow { t, .. })
        | Err(crate::solver::SolverError::TooManySteps { t, .. }) => *t,
    }
}

/// Does a step ending at `t_end` go past `stop` (beyond the rounding tolerance
/// 1e-9·max(1, |stop|))?
pub fn past_stop_time(t_end: f64, stop: f64) -> bool {
    t_end > stop + 1e-9 * stop.abs().max(1.0)
}

fn fmt_vr(v: &Variable) -> String {
    format!("\"{}\" (vr {})", v.name, v.vr)
}

impl Instance {
    /// A Co-Simulation instance.
    pub fn new(logger: Logger) -> Self {
        Self::for_interface(logger, Interface::CoSimulation)
    }

    pub fn for_interface(logger: Logger, interface: Interface) -> Self {
        Self {
            logger,
            interface,
            core: Core::new(),
            vars: variables::build().into(),
            singular_episode: false,
            cache: None,
            fsal: None,
            stats: Stats::default(),
        }
    }

    pub(crate) fn error(&mut self, msg: String) -> Status {
        self.logger.status(Status::Error, &msg);
        Status::Error
    }

    /// Debug trace of a call (formatted only when someone listens).
    pub fn trace(&mut self, f: impl FnOnce() -> String) {
        if self.logger.wants(Status::Ok, Category::Calls) {
            let m = f();
            self.logger.log(Status::Ok, Category::Calls, &m);
        }
    }

    pub(crate) fn event(&mut self, msg: &str) {
        self.logger.log(Status::Ok, Category::Events, msg);
    }

    pub(crate) fn require(&mut self, func: &str, allowed: &[Phase]) -> Result<(), Status> {
        if allowed.contains(&self.core.phase) {
            Ok(())
        } else {
            let names: Vec<&str> = allowed.iter().map(|p| p.name()).collect();
            Err(self.error(format!(
                "{func}: not allowed in state {} (allowed in: {})",
                self.core.phase.name(),
                names.join(", ")
            )))
        }
    }

    /// Parameters changed before initialization: the state follows them.
    fn restart_from_params(&mut self) {
        let c = &mut self.core;
        c.params.refresh();
        c.t = c.start_time;
        c.y = c.params.initial_state();
        c.h = 0.0;
        c.last_successful_time = c.start_time;
        self.cache = None;
        self.fsal = None;
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => self.error(format!("fmi2SetDebugLogging: {e}")),
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Status {
        if let Err(s) = self.require("fmi2SetupExperiment", &[Phase::Instantiated]) {
            return s;
        }
        if !start.is_finite() {
            return self.error(format!("fmi2SetupExperiment: startTime = {start:?} must be finite"));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return self
                    .error(format!("fmi2SetupExperiment: stopTime = {s:?} must be finite and >= startTime = {start:?}"));
            }
        }
        if let Some(tol) = tolerance {
            self.logger.log(
                Status::Ok,
                Category::Events,
                &format!("fmi2SetupExperiment: tolerance {tol:e} ignored; the internal solver uses the parameters rel_tol and abs_tol"),
            );
        }
        self.core.start_time = start;
        self.core.stop_time = stop;
        self.core.inputs.t_set = [start; 3];
        self.restart_from_params();
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.require("fmi2EnterInitializationMode", &[Phase::Instantiated]) {
            return s;
        }
        self.core.phase = Phase::InitializationMode;
        self.restart_from_params();
        self.event("entered initialization mode");
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.require("fmi2ExitInitializationMode", &[Phase::InitializationMode]) {
            return s;
        }
        if let Err(e) = self.core.params.validate() {
            return self.error(format!("fmi2ExitInitializationMode: {e}"));
        }
        let before = (self.core, self.cache, self.fsal);
        self.restart_from_params();
        if let Some((name, x)) = self.non_finite_output() {
            (self.core, self.cache, self.fsal) = before;
            return self.error(format!(
                "fmi2ExitInitializationMode: the output {name} is {x:?} (not finite) with these parameters and \
inputs; set other values"
            ));
        }
        self.singular_episode = false;
        self.core.phase = match self.interface {
            Interface::CoSimulation => Phase::StepComplete,
            Interface::ModelExchange => Phase::EventMode,
        };
        self.event("initialized");
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) =
            self.require("fmi2Terminate", &[Phase::StepComplete, Phase::EventMode, Phase::ContinuousTimeMode])
        {
            return s;
        }
        self.core.phase = Phase::Terminated;
        self.event("terminated");
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.core = Core::new();
        self.cache = None;
        self.fsal = None;
        self.singular_episode = false;
        self.stats = Stats::default();
        self.event("reset to the instantiated state");
        Status::Ok
    }

    pub(crate) fn outputs(&mut self) -> Outputs {
        if let Some(o) = self.cache {
            return o;
        }
        let c = &self.core;
        let o = outputs(&c.params, &c.inputs, c.t, &c.y);
        self.cache = Some(o);
        o
    }

    pub(crate) fn lookup<'v>(vars: &'v [Variable], func: &str, vr: u32, ty: Type) -> Result<&'v Variable, String> {
        match vars.get(vr as usize) {
            None => Err(format!("{func}: unknown value reference {vr}")),
            Some(v) if v.ty != ty => Err(format!("{func}: variable {} is of type {:?}, not {:?}", fmt_vr(v), v.ty, ty)),
            Some(v) => Ok(v),
        }
    }

    /// Values can be read in every state (in `Instantiated` they follow the parameters set so
    /// far; FMI 2.0 does not require this, it is harmless and convenient).
    const GET_PHASES: [Phase; 6] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::Terminated,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    /// Where fmi2Set* may be called (which variables, [`Self::settable`] says).
    const SET_PHASES: [Phase; 5] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        if let Err(s) = self.require("fmi2GetReal", &Self::GET_PHASES) {
            return s;
        }
        const F: &str = "fmi2GetReal";
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match Self::lookup(&vars, F, *vr, Type::Real) {
                Ok(v) => v,
                Err(e) => {
                    if self.problem(F, &mut problems, e) {
                        break;
                    }
                    continue;
                }
            };
            *out = match v.causality {
                Causality::Parameter => variables::real_param(&self.core.params, v.field).unwrap_or(f64::NAN),
                Causality::Input => match v.field {
                    Field::Tau(i) => self.core.inputs.tau[i],
                    Field::VRef(k) => self.core.inputs.v_ref[k],
                    Field::ARef(k) => self.core.inputs.a_ref[k],
                    _ => f64::NAN,
                },
                Causality::Output | Causality::Local => match v.field {
                    Field::Alpha(_) => variables::real_param(&self.core.params, v.field).unwrap_or(f64::NAN),
                    f => {
                        let o = self.outputs();
                        let x = variables::output_value(&o, f).unwrap_or(f64::NAN);
                        if !x.is_finite() {
                            let e = format!(
                                "{F}: {} = {x:?} is not finite at t = {:?} (parameters or inputs out of the model's \
range; check them)",
                                fmt_vr(v),
                                self.core.t
                            );
                            if self.problem(F, &mut problems, e) {
                                break;
                            }
                        }
                        x
                    }
                },
            };
        }
        if problems > 0 {
            Status::Error
        } else {
            Status::Ok
        }
    }

    /// Logs one problem of a call (the first [`MAX_PROBLEMS_LOGGED`]); true: stop the call here.
    pub(crate) fn problem(&mut self, func: &str, count: &mut usize, msg: String) -> bool {
        *count += 1;
        self.error(msg);
        if *count >= MAX_PROBLEMS_LOGGED {
            self.error(format!("{func}: {MAX_PROBLEMS_LOGGED} problems, the remaining values were not processed"));
            true
        } else {
            false
        }
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.require("fmi2GetInteger", &Self::GET_PHASES) {
            return s;
        }
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            match Self::lookup(&vars, "fmi2GetInteger", *vr, Type::Integer) {
                Ok(v) => {
                    *out = match v.field {
                        Field::Mode => self.core.params.mode,
                        Field::MaxInternalSteps => self.core.params.max_internal_steps,
                        _ => 0,
                    }
                }
                Err(e) => {
                    if self.problem("fmi2GetInteger", &mut problems, e) {
                        break;
                    }
                }
            }
        }
        if problems > 0 {
            Status::Error
        } else {
            Status::Ok
        }
    }

    /// Boolean and String variables: the FMU has none, so any value reference is refused.
    pub fn no_variables_of_type(&mut self, func: &str, vrs: &[u32], setter: bool) -> Status {
        let phases: &[Phase] = if setter {
            &Self::SET_PHASES
        } else {
            &Self::GET_PHASES
        };
        if let Err(s) = self.require(func, phases) {
            return s;
        }
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for vr in vrs {
            let msg = match vars.get(*vr as usize) {
                None => format!("{func}: unknown value reference {vr}"),
                Some(v) => format!("{func}: variable {} is of type {:?}", fmt_vr(v), v.ty),
            };
            if self.problem(func, &mut problems, msg) {
                break;
            }
        }
        if problems > 0 {
            Status::Error
        } else {
            Status::Ok
        }
    }

    /// Can this variable be set now? Err: the reason.
    fn settable(&self, func: &str, v: &Variable) -> Result<(), String> {
        let phase = self.core.phase;
        let ok = match v.causality {
            Causality::Parameter => matches!(phase, Phase::Instantiated | Phase::InitializationMode),
            Causality::Input => phase != Phase::Terminated,
            Causality::Output | Causality::Local => {
                return Err(format!("{func}: variable {} ({}) cannot be set", fmt_vr(v), v.causality.as_str()))
            }
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{func}: variable {} ({}) cannot be set in state {}",
                fmt_vr(v),
                v.causality.as_str(),
                phase.name()
            ))
        }
    }

    /// All values are checked first; if any is refused none is taken.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        const F: &str = "fmi2SetReal";
        if let Err(s) = self.require(F, &Self::SET_PHASES) {
            return s;
        }
        // Two passes over the caller's arrays, nothing allocated per value: check all, then take
        // all (or nothing).
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (vr, val) in vrs.iter().zip(values) {
            let p = match Self::lookup(&vars, F, *vr, Type::Real).and_then(|v| self.settable(F, v).map(|_| v)) {
                Ok(v) if !val.is_finite() => format!("{F}: value {val:?} for {} is not finite", fmt_vr(v)),
                Ok(_) => continue,
                Err(e) => e,
            };
            if self.problem(F, &mut problems, p) {
                break;
            }
        }
        if problems > 0 {
            return Status::Error;
        }
        let mut params_changed = false;
        for (vr, val) in vrs.iter().zip(values) {
            let (v, val) = (&vars[*vr as usize], *val);
            match v.field {
                Field::Tau(i) => self.core.inputs.tau[i] = val,
                Field::VRef(k) => {
                    self.core.inputs.v_ref[k] = val;
                    self.core.inputs.t_set[k] = self.core.t;
                }
                Field::ARef(k) => self.core.inputs.a_ref[k] = val,
                f => {
                    if let Some(p) = variables::real_param_mut(&mut self.core.params, f) {
                        *p = val;
                        params_changed = true;
                    }
                }
            }
        }
        if params_changed {
            self.restart_from_params();
        }
        self.cache = None;
        self.fsal = None;
        // Inputs that make an output non-finite are taken (a master may step with them and get
        // fmi2Discard), but such an output is never returned under OK: fmi2GetReal refuses it,
        // and a step that ends with it is discarded.
        Status::Ok
    }

    /// The first output (or local) that is not finite at the current state and inputs.
    fn non_finite_output(&mut self) -> Option<(String, f64)> {
        let o = self.outputs();
        let vars = Arc::clone(&self.vars);
        vars.iter()
            .filter(|v| matches!(v.causality, Causality::Output | Causality::Local))
            .filter_map(|v| variables::output_value(&o, v.field).map(|x| (v, x)))
            .find(|(_, x)| !x.is_finite())
            .map(|(v, x)| (v.name.clone(), x))
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        const F: &str = "fmi2SetInteger";
        if let Err(s) = self.require(F, &Self::SET_PHASES) {
            return s;
        }
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (vr, val) in vrs.iter().zip(values) {
            let p = match Self::lookup(&vars, F, *vr, Type::Integer).and_then(|v| self.settable(F, v).map(|_| v)) {
                Ok(v) if v.field == Field::Mode && *val != 0 && *val != 1 => {
                    format!("{F}: mode = {val} refused (0 = torque input, 1 = velocity control)")
                }
                Ok(v) if v.field == Field::MaxInternalSteps && *val < 1 => {
                    format!("{F}: max_internal_steps = {val} refused (must be >= 1)")
                }
                Ok(_) => continue,
                Err(e) => e,
            };
            if self.problem(F, &mut problems, p) {
                break;
            }
        }
        if problems > 0 {
            return Status::Error;
        }
        // Nothing set (nvr = 0, e.g. in StepComplete): the state must stay as it is.
        let changed = !vrs.is_empty() && !values.is_empty();
        for (vr, val) in vrs.iter().zip(values) {
            let (v, val) = (&vars[*vr as usize], *val);
            match v.field {
                Field::Mode => self.core.params.mode = val,
                Field::MaxInternalSteps => self.core.params.max_internal_steps = val,
                _ => {}
            }
        }
        if changed {
            self.restart_from_params();
        }
        Status::Ok
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.require_interface(F, Interface::CoSimulation) {
            return s;
        }
        if let Err(s) = self.require(F, &[Phase::StepComplete]) {
            return s;
        }
        // Floats in messages: `{:?}`, the shortest round-trip form, in exponent notation when
        // large or small (never the 300 digits of `{}` for 1e300).
        self.trace(|| format!("{F}(currentCommunicationPoint = {current:?}, communicationStepSize = {step:?})"));
        if !(step > 0.0 && step.is_finite()) {
            return self.error(format!("{F}: communicationStepSize = {step:?} must be > 0 and finite"));
        }
        let t = self.core.t;
        if !current.is_finite() || (current - t).abs() > 1e-9 * t.abs().max(1.0) {
            return self.error(format!(
                "{F}: currentCommunicationPoint = {current:?} does not match the FMU time {t:?} (tolerance 1e-9*max(1,|t|))"
            ));
        }
        let t_end = t + step;
        if !t_end.is_finite() {
            return self.error(format!(
                "{F}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?} (overflow); \
the state stays at t = {t:?}"
            ));
        }
        if t_end <= t {
            return self
                .error(format!("{F}: communicationStepSize = {step:?} is too small to advance time from t = {t:?}"));
        }
        // FMI 2.0, fmi2SetupExperiment: with stopTimeDefined = fmi2True the FMU must return
        // fmi2Error if the environment tries to compute past stopTime. A rounding tolerance
        // lets masters that add up step sizes land "on" stopTime.
        if let Some(stop) = self.core.stop_time {
            if past_stop_time(t_end, stop) {
                return self.error(format!(
                    "{F}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?}, past \
stopTime = {stop:?} set by fmi2SetupExperiment (tolerance 1e-9*max(1,|stopTime|)); the state stays at t = {t:?}"
                ));
            }
        }
        let start = (self.core, self.fsal);
        let c = &mut self.core;
        let settings = Settings {
            rel_tol: c.params.rel_tol,
            abs_tol: c.params.abs_tol,
            max_step: c.params.max_step,
            max_steps: c.params.max_internal_steps.max(1) as u64,
        };
        let (params, inputs) = (c.params, c.inputs);
        let before = self.stats;
        let mut fsal = self.fsal.take();
        let result = integrate_fsal(
            |tt, yy| derivative(&params, &inputs, tt, yy),
            &settings,
            &mut c.t,
            &mut c.y,
            t_end,
            &mut c.h,
            &mut fsal,
            &mut self.stats,
        );
        // Anti-windup: the integrator state itself stays within ±e_int_max (the solver may step
        // a little past the bound within one internal step). Identity without a limit.
        for k in 0..3 {
            let m = c.params.e_int_max[k];
            let e = &mut c.y[crate::model::I_EINT + k];
            if e.abs() > m {
                *e = e.max(-m).min(m);
                fsal = None;
            }
        }
        c.last_successful_time = c.t;
        self.cache = None;
        self.fsal = fsal;
        if self.logger.wants(Status::Ok, Category::Solver) {
            let s = self.stats;
            let msg = format!(
                "{F}: t = {:?} s, {} accepted / {} rejected steps, {} evaluations, next h = {:e} s",
                self.core.t,
                s.accepted - before.accepted,
                s.rejected - before.rejected,
                s.evaluations - before.evaluations,
                self.core.h
            );
            self.logger.log(Status::Ok, Category::Solver, &msg);
        }
        // No output is ever non-finite under OK: such a step is discarded back to where it
        // started (a successful time), and the next step starts there.
        if let Some((name, x)) = self.non_finite_output() {
            (self.core, self.fsal) = start;
            self.cache = None;
            self.core.h = 0.0;
            self.core.last_successful_time = t;
            let msg = format!(
                "{F}: the output {name} would be {x:?} (not finite) at t = {:?}; the step from t = {t:?} to \
{t_end:?} is discarded, the state is that at t = {t:?}",
                c_t_of(&result, t_end)
            );
            self.logger.status(Status::Discard, &msg);
            return Status::Discard;
        }
        match result {
            Ok(()) => {
                self.watch_singular_tracking();
                Status::Ok
            }
            Err(e) => {
                // The step-size proposal of a failed step is useless for the next one (other
                // inputs, or a shorter step): let the solver choose anew.
                self.core.h = 0.0;
                let msg = format!(
                    "{F}: {e}; the step from t = {t:?} to {t_end:?} is discarded, the state is that at the last \
successful time {:?}",
                    self.core.t
                );
                self.logger.status(Status::Discard, &msg);
                Status::Discard
            }
        }
    }

    /// Mode 1 (issue 12 item 7): when the platform cannot follow the reference because the
    /// configuration is singular (e.g. the default start θs = 0 cannot move along X), a warning
    /// naming the cause is logged once per episode. An episode is a run of steps that end with
    /// a singular configuration ([`crate::model::conditioning`] below [`SINGULAR_CONDITIONING`])
    /// and a velocity error above [`TRACKING_TOLERANCE`] on some axis; it ends when either goes.
    fn watch_singular_tracking(&mut self) {
        if self.core.params.mode != 1 {
            self.singular_episode = false;
            return;
        }
        let o = self.outputs();
        let cond = crate::model::conditioning(&self.core.params, &self.core.y);
        let err: Vec<f64> = (0..3).map(|k| o.v_ref_eff[k] - o.v[k]).collect();
        let worst = (0..3).max_by(|&a, &b| err[a].abs().total_cmp(&err[b].abs())).unwrap_or(0);
        let lagging = err[worst].abs() > TRACKING_TOLERANCE * (1.0 + o.v_ref_eff[worst].abs());
        let singular = cond < SINGULAR_CONDITIONING;
        if singular && lagging {
            if !self.singular_episode {
                self.singular_episode = true;
                let axis = ["X", "Y", "phi"][worst];
                let msg = format!(
                    "fmi2DoStep: mode 1 cannot follow the reference at t = {:?}: the configuration is singular \
(det J_inx = {:.3e}, normalised {:.3e}; steering angles theta_s = {:?} rad), so the wheels cannot drive the \
platform along {axis}: velocity error {:.3e} on {axis}, PI integrator e_int = {:?}. The integrator winds up \
unless e_int_max bounds it (e_int_max = {:?}). Logged once per episode.",
                    self.core.t,
                    o.det_j_inx,
                    cond,
                    o.theta_s,
                    err[worst],
                    o.e_int,
                    self.core.params.e_int_max
                );
                self.logger.status(Status::Warning, &msg);
            }
        } else {
            self.singular_episode = false;
        }
    }

    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, Status> {
        const F: &str = "fmi2GetRealStatus";
        self.require_interface(F, Interface::CoSimulation)?;
        self.require(F, &[Phase::StepComplete, Phase::Terminated])?;
        match kind {
            StatusKind::LastSuccessfulTime => Ok(self.core.last_successful_time),
            k => Err(self.error(format!("{F}: status kind {k:?} has no Real value (only fmi2LastSuccessfulTime)"))),
        }
    }

    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, Status> {
        const F: &str = "fmi2GetBooleanStatus";
        self.require_interface(F, Interface::CoSimulation)?;
        self.require(F, &[Phase::StepComplete, Phase::Terminated])?;
        match kind {
            // The FMU never asks the master to stop the simulation.
            StatusKind::Terminated => Ok(false),
            k => Err(self.error(format!("{F}: status kind {k:?} has no Boolean value (only fmi2Terminated)"))),
        }
    }

    /// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: there are no asynchronous steps,
    /// so there is never a pending status to report.
    pub fn no_status(&mut self, func: &str, kind: StatusKind) -> Status {
        self.error(format!("{func}: status kind {kind:?} not available (the FMU never returns fmi2Pending)"))
    }

    /// Refuses a function of the other interface.
    pub(crate) fn require_interface(&mut self, func: &str, interface: Interface) -> Result<(), Status> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(self.error(format!(
                "{func}: a {interface:?} function, but this instance was instantiated for {:?}",
                self.interface
            )))
        }
    }

    /// A function whose capability is off.
    pub fn unsupported(&mut self, func: &str, why: &str) -> Status {
        self.error(format!("{func}: not supported ({why})"))
    }

    pub fn get_state(&mut self) -> Core {
        self.event("FMU state saved");
        self.core
    }

    pub fn set_state(&mut self, core: &Core) -> Status {
        if !core.phase.belongs_to(self.interface) {
            return self.error(format!(
                "fmi2SetFMUstate: the state was saved in {} and cannot be restored into a {:?} instance",
                core.phase.name(),
                self.interface
            ));
        }
        self.core = *core;
        self.cache = None;
        self.fsal = None;
        self.singular_episode = false;
        self.event("FMU state restored");
        Status::Ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logger::Sink;
    use crate::variables::table;

    fn vr(name: &str) -> u32 {
        table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
    }

    fn inst() -> Instance {
        Instance::new(Logger::new(Sink::Memory(Vec::new()), "test", false))
    }

    fn last_msg(i: &Instance) -> String {
        i.logger.messages().last().map(|m| m.2.clone()).unwrap_or_default()
    }

    fn initialized(mode: i32) -> Instance {
        let mut i = inst();
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.set_integer(&[vr("mode")], &[mode]), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        i
    }

    fn get(i: &mut Instance, name: &str) -> f64 {
        let mut v = [0.0];
        assert_eq!(i.get_real(&[vr(name)], &mut v), Status::Ok, "{name}");
        v[0]
    }

    #[test]
    fn wrong_state_unknown_vr_wrong_type() {
        let mut i = inst();
        let mut v = [0.0];
        assert_eq!(i.get_real(&[vr("X")], &mut v), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Error);
        assert!(last_msg(&i).contains("fmi2ExitInitializationMode"));
        assert_eq!(i.do_step(0.0, 0.1), Status::Error);
        assert!(last_msg(&i).contains("fmi2DoStep"));
        let mut i = initialized(0);
        assert_eq!(i.get_real(&[99999], &mut v), Status::Error);
        assert!(last_msg(&i).contains("99999"));
        assert_eq!(i.get_real(&[vr("mode")], &mut v), Status::Error);
        assert!(last_msg(&i).contains("\"mode\""));
        let mut n = [0];
        assert_eq!(i.get_integer(&[vr("X")], &mut n), Status::Error);
        // still usable
        assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    }

    #[test]
    fn refusals_do_not_change_anything() {
        let mut i = initialized(0);
        // non-finite input: refused, and the whole call is not taken
        let tau1 = vr("tau[1]");
        assert_eq!(i.set_real(&[tau1, vr("tau[2]")], &[1.0, f64::NAN]), Status::Error);
        assert!(last_msg(&i).contains("not finite"));
        assert_eq!(get(&mut i, "tau[1]"), 0.0);
        // parameters are fixed after initialization
        assert_eq!(i.set_real(&[vr("r")], &[0.05]), Status::Error);
        assert!(last_msg(&i).contains("\"r\""));
        // outputs are never settable
        assert_eq!(i.set_real(&[vr("X")], &[1.0]), Status::Error);
        // bad steps
        for (tc, h) in [(0.0, -0.1), (0.0, 0.0), (0.0, f64::INFINITY), (0.0, f64::NAN), (0.5, 0.1), (f64::NAN, 0.1)] {
            assert_eq!(i.do_step(tc, h), Status::Error, "tc {tc}, h {h}");
        }
        assert!(last_msg(&i).contains("currentCommunicationPoint"));
        assert_eq!(i.core.t, 0.0);
        assert_eq!(i.do_step(0.0, 0.25), Status::Ok);
        assert_eq!(i.core.t, 0.25);
        // tolerance of the communication point check
        assert_eq!(i.do_step(0.25 + 1e-10, 0.25), Status::Ok);
        assert_eq!(i.core.t, 0.5);
    }

    #[test]
    fn mode_refused_when_set_and_params_checked_at_exit() {
        let mut i = inst();
        assert_eq!(i.set_integer(&[vr("mode")], &[2]), Status::Error);
        assert!(last_msg(&i).contains("mode = 2"));
        assert_eq!(i.core.params.mode, 0);
        assert_eq!(i.set_real(&[vr("e_l")], &[1.5]), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Error);
        assert!(last_msg(&i).contains("e_l"), "{}", last_msg(&i));
        assert_eq!(i.core.phase, Phase::InitializationMode);
        for (name, bad) in [
            ("d", 0.0),
            ("r", -1.0),
            ("M_p", 0.0),
            ("I_wz", -1e-3),
            ("rel_tol", 0.0),
            ("max_step", -1.0),
            ("K_p", -1.0),
            ("lambda2", -1e-3),
        ] {
            assert_eq!(i.set_real(&[vr("e_l"), vr(name)], &[0.5, bad]), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Error);
            assert!(last_msg(&i).contains(&format!("parameter {name} ")), "{}", last_msg(&i));
            let good = variables::real_param(&ModelParams::default(), table()[vr(name) as usize].field).unwrap();
            assert_eq!(i.set_real(&[vr(name)], &[good]), Status::Ok);
        }
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
    }

    #[test]
    fn outputs_consistent_at_start_and_feedthrough() {
        let mut i = inst();
        i.set_real(
            &[vr("theta_s_0[1]"), vr("theta_s_0[2]"), vr("theta_s_0[3]"), vr("v_0[1]"), vr("v_0[2]"), vr("v_0[3]")],
            &[0.7, -0.7, 1.5, 0.2, -0.1, 0.3],
        );
        i.enter_initialization_mode();
        assert_eq!(get(&mut i, "theta_s[2]"), -0.7);
        assert_eq!(get(&mut i, "v[2]"), -0.1);
        i.exit_initialization_mode();
        let a0 = get(&mut i, "a[1]");
        assert_eq!(i.set_real(&[vr("tau[1]")], &[0.5]), Status::Ok);
        let a1 = get(&mut i, "a[1]");
        assert_ne!(a0, a1);
        assert_eq!(get(&mut i, "tau_applied[1]"), 0.5);
        let p = get(&mut i, "power");
        assert!((p - 0.5 * get(&mut i, "theta_x_dot[1]")).abs() < 1e-15);
    }

    #[test]
    fn discard_keeps_last_good_state() {
        let mut i = inst();
        i.set_integer(&[vr("max_internal_steps")], &[3]);
        i.set_real(&[vr("v_0[2]")], &[0.5]);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        assert_eq!(i.do_step(0.0, 1.0), Status::Discard);
        let t_last = i.get_real_status(StatusKind::LastSuccessfulTime).unwrap();
        assert!(t_last > 0.0 && t_last <= 3.0 * 0.05 + 1e-12, "{t_last}");
        assert_eq!(i.core.t, t_last);
        assert!((get(&mut i, "Y") - 0.5 * t_last).abs() < 1e-9);
        assert_eq!(i.logger.messages().last().unwrap().0, Status::Discard);
        // the next step starts there
        assert_eq!(i.do_step(t_last, 0.01), Status::Ok);
        assert_eq!(i.core.t, t_last + 0.01);
    }

    #[test]
    fn steps_past_stop_time_are_refused() {
        let mut i = inst();
        assert_eq!(i.setup_experiment(None, 0.0, Some(0.3)), Status::Ok);
        i.set_real(&[vr("v_0[2]")], &[0.5]);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        // ten steps of 0.03 add up to 0.30000000000000004: accepted within the tolerance
        for _ in 0..10 {
            let t = i.core.t;
            assert_eq!(i.do_step(t, 0.03), Status::Ok, "t = {t}");
        }
        assert!((i.core.t - 0.3).abs() < 1e-15 && i.core.t != 0.3, "{}", i.core.t);
        // past stopTime: refused, named in the log, the state kept and the instance usable
        let before = i.core;
        assert_eq!(i.do_step(i.core.t, 0.01), Status::Error);
        let m = last_msg(&i);
        assert!(m.contains("fmi2DoStep") && m.contains("stopTime = 0.3") && m.contains("0.01"), "{m}");
        assert_eq!(i.core, before);
        assert_eq!(i.get_real_status(StatusKind::LastSuccessfulTime), Ok(before.t));
        assert!((get(&mut i, "Y") - 0.5 * before.t).abs() < 1e-9);
        // a step that ends just past stopTime by more than the tolerance
        let mut j = inst();
        assert_eq!(j.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
        j.enter_initialization_mode();
        j.exit_initialization_mode();
        assert_eq!(j.do_step(0.0, 1.0 + 2e-9), Status::Error);
        assert_eq!(j.core.t, 0.0);
        assert_eq!(j.do_step(0.0, 1.0 + 5e-10), Status::Ok);
        // the tolerance is relative for large stop times
        assert!(!past_stop_time(1e6 + 1e-4, 1e6));
        assert!(past_stop_time(1e6 + 1e-2, 1e6));
        assert!(!past_stop_time(-5.0, -5.0));
        // without a stop time, and after fmi2Reset, there is no limit
        assert_eq!(i.reset(), Status::Ok);
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        assert_eq!(i.do_step(0.0, 1.0), Status::Ok);
    }

    #[test]
    fn reference_extrapolation_and_t_set() {
        let mut i = initialized(1);
        i.set_real(&[vr("v_ref[2]"), vr("a_ref[2]")], &[0.0, 0.17]);
        for k in 0..10 {
            assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
        }
        // not re-set: the ramp goes on
        assert!((get(&mut i, "v_ref_eff[2]") - 0.17).abs() < 1e-12);
        i.set_real(&[vr("v_ref[2]")], &[0.3]);
        assert!((get(&mut i, "v_ref_eff[2]") - 0.3).abs() < 1e-15);
        assert!((i.core.inputs.t_set[1] - 1.0).abs() < 1e-12);
    }
}
