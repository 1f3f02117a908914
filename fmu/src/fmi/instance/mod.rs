//! One FMU instance, for either FMI version: the state machines of Co-Simulation and Model
//! Exchange (phases read from the function table [`crate::fmi::func`]), value access by element of
//! the instance's variable table (`values.rs`), stepping (`step.rs`), and FMU states, all in safe
//! Rust. The C layers (`ffi*.rs` for FMI 2.0, `fmi3/` for FMI 3.0) only convert pointers and
//! value references.
//!
//! Refusals (bad value reference, wrong type, wrong state, bad value, bad step) return
//! [`Status::Error`] with a log line naming the function and the value, and change nothing: the
//! instance stays usable.

use crate::fmi::func::{Func, Interface, Phase, Status, Version};
use crate::fmi::logger::{Category, Logger};
use crate::fmi::shown::Shown;
use crate::model::{outputs, Outputs, Params, SolverError, Stats, NS};
use crate::variables::{self, Variable};
use c3p_model::{Inputs, ModelParams};
use std::sync::Arc;

pub mod model_exchange;
mod step;
#[cfg(test)]
mod tests;
mod values;
pub mod windup;

pub use values::{Row, Rows};

/// At most this many problems of one call are logged (and checked): a caller's count `nvr`
/// never makes the FMU allocate or log in proportion to it.
pub const MAX_PROBLEMS_LOGGED: usize = 8;

/// Everything that decides the future of an instance: the FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Core {
    pub phase: Phase,
    /// Read as a [`ModelParams`]; its prepared parameters are those of `phys` by construction
    /// (see [`crate::model::Params`]), which the Model Exchange right-hand side relies on.
    pub params: Params,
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
        let params = crate::model::params_of(ModelParams::default());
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
    pub version: Version,
    pub interface: Interface,
    pub core: Core,
    /// The variable table of the instance's FMI version, one row per scalar element, owned by
    /// the instance (a process-wide copy would outlive a dlclose of the library; issue 12 item
    /// 1). FMI 2.0: row = value reference. FMI 3.0: the rows of value reference `vr` are
    /// `ranges[vr]` (an array has several, see [`crate::variables::fmi3`]).
    pub(crate) vars: Arc<[Variable]>,
    pub(crate) ranges: Arc<[std::ops::Range<u32>]>,
    /// Mode 1: the episode of "cannot follow the reference at a singular configuration" going
    /// on, if any ([`windup`]). Not part of the FMU state: it only decides logging.
    pub(crate) windup: windup::WindupWatch,
    pub(crate) cache: Option<Outputs>,
    /// f(t, y) at the current state with the current inputs, from the last step (cleared by
    /// anything that changes inputs, parameters or state). Recomputing it gives the same bits,
    /// so it is not part of the FMU state.
    pub(crate) fsal: Option<[f64; NS]>,
    /// The directional derivatives' linearization, kept while its point stays (the model's own).
    pub(crate) tangents: crate::model::TangentCache,
    /// Why the parameters cannot be evaluated (one out of its range), while they cannot: set by
    /// [`Instance::restart_from_params`]; the model is then not evaluated at all before they are
    /// corrected (fmi2ExitInitializationMode refuses them).
    pub(crate) bad_params: Option<String>,
    pub stats: Stats,
}

pub use windup::{SINGULAR_CONDITIONING, TRACKING_TOLERANCE, WINDUP_PERSISTENCE};

pub(crate) fn c_t_of(r: &Result<(), SolverError>, t_end: f64) -> f64 {
    match r {
        Ok(()) => t_end,
        Err(SolverError::StepSizeUnderflow { t, .. }) | Err(SolverError::TooManySteps { t, .. }) => *t,
    }
}

/// Does a step ending at `t_end` go past `stop` (beyond the rounding tolerance
/// 1e-9·max(1, |stop|))?
pub fn past_stop_time(t_end: f64, stop: f64) -> bool {
    t_end > stop + 1e-9 * stop.abs().max(1.0)
}

pub(crate) fn fmt_vr(v: &Variable) -> String {
    format!("\"{}\" (vr {})", v.name, v.vr)
}

impl Instance {
    /// A Co-Simulation instance.
    pub fn new(logger: Logger) -> Self {
        Self::for_interface(logger, Interface::CoSimulation)
    }

    /// An FMI 2.0 instance.
    pub fn for_interface(logger: Logger, interface: Interface) -> Self {
        Self::create(logger, Version::Fmi2, interface)
    }

    pub fn create(logger: Logger, version: Version, interface: Interface) -> Self {
        let (vars, ranges): (Arc<[Variable]>, Arc<[std::ops::Range<u32>]>) = match version {
            Version::Fmi2 => (variables::build().into(), Arc::new([])),
            Version::Fmi3 => {
                let t = crate::variables::fmi3::build();
                (t.elements.into(), t.ranges.into())
            }
        };
        Self {
            logger,
            version,
            interface,
            core: Core::new(),
            vars,
            ranges,
            windup: windup::WindupWatch::default(),
            cache: None,
            fsal: None,
            tangents: Default::default(),
            bad_params: None,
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

    /// The C name of `func` in this instance's FMI version.
    pub(crate) fn name(&self, func: Func) -> &'static str {
        func.name(self.version)
    }

    /// Refuses a call of the other interface or outside the phases of the function table.
    /// Inlined: with `func` a constant the check folds to a few compares (the refusal, with its
    /// message, is out of line).
    #[inline]
    pub(crate) fn require(&mut self, func: Func) -> Result<(), Status> {
        if func.interface().is_none_or(|i| i == self.interface)
            && func.allowed_in(self.interface).contains(&self.core.phase)
        {
            return Ok(());
        }
        self.refuse(func)
    }

    #[cold]
    #[inline(never)]
    fn refuse(&mut self, func: Func) -> Result<(), Status> {
        if let Some(interface) = func.interface() {
            self.require_interface(func, interface)?;
        }
        let allowed = func.allowed_in(self.interface);
        if allowed.contains(&self.core.phase) {
            Ok(())
        } else {
            let v = self.version;
            let names: Vec<&str> = allowed.iter().map(|p| p.name(v)).collect();
            Err(self.error(format!(
                "{}: not allowed in state {} (allowed in: {})",
                self.name(func),
                self.core.phase.name(v),
                names.join(", ")
            )))
        }
    }

    /// Parameters changed before initialization: the state follows them.
    pub(crate) fn restart_from_params(&mut self) {
        let c = &mut self.core;
        self.bad_params = c.params.validate().err();
        // else the start state is not known (nor read: outputs are refused) until they are valid
        if self.bad_params.is_none() {
            c.params.refresh();
            c.y = c.params.initial_state();
        }
        c.t = c.start_time;
        c.h = 0.0;
        c.last_successful_time = c.start_time;
        self.cache = None;
        self.fsal = None;
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => self.error(format!("{}: {e}", self.name(Func::SetDebugLogging))),
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Status {
        let f = self.name(Func::SetupExperiment);
        if let Err(s) = self.require(Func::SetupExperiment) {
            return s;
        }
        if !start.is_finite() {
            return self.error(format!("{f}: startTime = {:?} must be finite", Shown(start)));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                let s = Shown(s);
                return self.error(format!("{f}: stopTime = {s:?} must be finite and >= startTime = {start:?}"));
            }
        }
        if let Some(tol) = tolerance {
            self.logger.log(
                Status::Ok,
                Category::Events,
                &format!("{f}: tolerance {tol:e} ignored; the internal solver uses the parameters rel_tol and abs_tol"),
            );
        }
        self.core.start_time = start;
        self.core.stop_time = stop;
        self.core.inputs.t_set = [start; 3];
        self.restart_from_params();
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.require(Func::EnterInitializationMode) {
            return s;
        }
        self.core.phase = Phase::InitializationMode;
        self.restart_from_params();
        self.event("entered initialization mode");
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        let f = self.name(Func::ExitInitializationMode);
        if let Err(s) = self.require(Func::ExitInitializationMode) {
            return s;
        }
        if let Err(e) = self.core.params.validate() {
            return self.error(format!("{f}: {e}"));
        }
        let before = (self.core, self.cache, self.fsal);
        self.restart_from_params();
        if let Some((name, x)) = self.non_finite_output() {
            (self.core, self.cache, self.fsal) = before;
            let x = Shown(x);
            return self.error(format!(
                "{f}: the output {name} is {x:?} (not finite) with these parameters and inputs; set other values"
            ));
        }
        self.windup = windup::WindupWatch::default();
        self.core.phase = match self.interface {
            Interface::CoSimulation => Phase::StepComplete,
            Interface::ModelExchange => Phase::EventMode,
        };
        self.event("initialized");
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.require(Func::Terminate) {
            return s;
        }
        self.core.phase = Phase::Terminated;
        self.event("terminated");
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.core = Core::new();
        self.bad_params = self.core.params.validate().err();
        self.cache = None;
        self.fsal = None;
        self.windup = windup::WindupWatch::default();
        self.stats = Stats::default();
        self.event("reset to the instantiated state");
        Status::Ok
    }

    /// Every output at the current time, state and inputs (cached until one of them changes).
    pub fn outputs(&mut self) -> Outputs {
        if let Some(o) = self.cache {
            return o;
        }
        let c = &self.core;
        let o = outputs(&c.params, &c.inputs, c.t, &c.y);
        self.cache = Some(o);
        o
    }

    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, Status> {
        const F: &str = "fmi2GetRealStatus";
        self.require(Func::GetRealStatus)?;
        match kind {
            StatusKind::LastSuccessfulTime => Ok(self.core.last_successful_time),
            k => Err(self.error(format!("{F}: status kind {k:?} has no Real value (only fmi2LastSuccessfulTime)"))),
        }
    }

    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, Status> {
        const F: &str = "fmi2GetBooleanStatus";
        self.require(Func::GetBooleanStatus)?;
        match kind {
            // The FMU never asks the master to stop the simulation.
            StatusKind::Terminated => Ok(false),
            k => Err(self.error(format!("{F}: status kind {k:?} has no Boolean value (only fmi2Terminated)"))),
        }
    }

    /// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: there are no asynchronous steps,
    /// so there is never a pending status to report.
    pub fn no_status(&mut self, func: Func, kind: StatusKind) -> Status {
        let f = self.name(func);
        self.error(format!("{f}: status kind {kind:?} not available (the FMU never returns fmi2Pending)"))
    }

    /// Refuses a function of the other interface.
    pub(crate) fn require_interface(&mut self, func: Func, interface: Interface) -> Result<(), Status> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(self.error(format!(
                "{}: a {interface:?} function, but this instance was instantiated for {:?}",
                self.name(func),
                self.interface
            )))
        }
    }

    /// A function whose capability is off.
    pub fn unsupported(&mut self, func: Func, why: &str) -> Status {
        let f = self.name(func);
        self.error(format!("{f}: not supported ({why})"))
    }

    pub fn get_state(&mut self) -> Core {
        self.event("FMU state saved");
        self.core
    }

    pub fn set_state(&mut self, core: &Core) -> Status {
        if !core.phase.belongs_to(self.interface) {
            return self.error(format!(
                "{}: the state was saved in {} and cannot be restored into a {:?} instance",
                self.name(Func::SetFMUState),
                core.phase.name(self.version),
                self.interface
            ));
        }
        self.core = *core;
        self.bad_params = self.core.params.validate().err();
        self.cache = None;
        self.fsal = None;
        self.windup = windup::WindupWatch::default();
        self.event("FMU state restored");
        Status::Ok
    }
}
