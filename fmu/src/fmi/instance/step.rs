//! Co-Simulation stepping: one communication step with the internal Dormand–Prince solver,
//! all or nothing (a step that fails or would give a non-finite output is discarded back to
//! where it started).
//!
//! [`Instance::do_step`] reads as its steps: check the arguments ([`Instance::step_end`]), save
//! the start, integrate ([`Instance::integrate`]), log the solver's work, then discard a step
//! with a non-finite output ([`Instance::discard_non_finite`]) or report how the solver ended
//! ([`Instance::finish_step`]).

use super::{c_t_of, past_stop_time, Core, Instance};
use crate::fmi::func::{Func, Status};
use crate::fmi::logger::Category;
use crate::fmi::shown::Shown;
use crate::model::{advance, Integration, SolverError, Stats, NS};

/// The result of the solver over one communication step.
type StepResult = Result<(), SolverError>;

impl Instance {
    pub fn do_step(&mut self, current: f64, step: f64) -> Status {
        if let Err(s) = self.require(Func::DoStep) {
            return s;
        }
        let f = self.name(Func::DoStep);
        // Floats in messages: `{:?}`, the shortest round-trip form, in exponent notation when
        // large or small (never the 300 digits of `{}` for 1e300).
        self.trace(|| {
            let (current, step) = (Shown(current), Shown(step));
            format!("{f}(currentCommunicationPoint = {current:?}, communicationStepSize = {step:?})")
        });
        let t = self.core.t;
        let t_end = match self.step_end(f, current, step) {
            Ok(t_end) => t_end,
            Err(s) => return s,
        };
        let start = (self.core, self.fsal);
        let before = self.stats;
        let result = self.integrate(t_end);
        self.log_solver_work(f, &before);
        if let Some(s) = self.discard_non_finite(f, start, &result, t, t_end) {
            return s;
        }
        self.finish_step(f, result, t, t_end)
    }

    /// The end of the communication step `step` from `current`, or the refusal (fmi2Error,
    /// nothing changed) of a step that is not positive and finite, does not start at the FMU's
    /// time, overflows, cannot advance time, or would end past stopTime.
    fn step_end(&mut self, f: &str, current: f64, step: f64) -> Result<f64, Status> {
        // the refused values may be NaN or infinite (shown.rs)
        let (current_shown, step_shown) = (Shown(current), Shown(step));
        if !(step > 0.0 && step.is_finite()) {
            let step = step_shown;
            return Err(self.error(format!("{f}: communicationStepSize = {step:?} must be > 0 and finite")));
        }
        let t = self.core.t;
        if !current.is_finite() || (current - t).abs() > 1e-9 * t.abs().max(1.0) {
            let current = current_shown;
            return Err(self.error(format!(
                "{f}: currentCommunicationPoint = {current:?} does not match the FMU time {t:?} (tolerance 1e-9*max(1,|t|))"
            )));
        }
        let t_end = t + step;
        if !t_end.is_finite() {
            let t_end = Shown(t_end);
            return Err(self.error(format!(
                "{f}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?} (overflow); \
the state stays at t = {t:?}"
            )));
        }
        if t_end <= t {
            return Err(self
                .error(format!("{f}: communicationStepSize = {step:?} is too small to advance time from t = {t:?}")));
        }
        // FMI 2.0, fmi2SetupExperiment: with stopTimeDefined = fmi2True the FMU must return
        // fmi2Error if the environment tries to compute past stopTime. A rounding tolerance
        // lets masters that add up step sizes land "on" stopTime.
        if let Some(stop) = self.core.stop_time {
            if past_stop_time(t_end, stop) {
                // fmi2SetupExperiment or fmi3EnterInitializationMode, as this instance calls it
                let setup = self.name(Func::SetupExperiment);
                return Err(self.error(format!(
                    "{f}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?}, past \
stopTime = {stop:?} set by {setup} (tolerance 1e-9*max(1,|stopTime|)); the state stays at t = {t:?}"
                )));
            }
        }
        Ok(t_end)
    }

    /// One communication step of the model to `t_end` (c3p_model::step: DOPRI5, then the
    /// anti-windup's hold on the integrator state), the same function every native user calls.
    /// The instance is left where the solver got to.
    fn integrate(&mut self, t_end: f64) -> StepResult {
        let c = &mut self.core;
        let mut run = Integration { t: c.t, y: c.y, h: c.h, fsal: self.fsal.take() };
        let result = advance(&c.params, &c.inputs, &mut run, t_end, &mut self.stats);
        let fsal = run.fsal;
        (c.t, c.y, c.h) = (run.t, run.y, run.h);
        c.last_successful_time = c.t;
        self.cache = None;
        self.fsal = fsal;
        result
    }

    /// The solver's work in this step, to the `logSolver` category.
    fn log_solver_work(&mut self, f: &str, before: &Stats) {
        if self.logger.wants(Status::Ok, Category::Solver) {
            let s = self.stats;
            let msg = format!(
                "{f}: t = {:?} s, {} accepted / {} rejected steps, {} evaluations, next h = {:e} s",
                self.core.t,
                s.accepted - before.accepted,
                s.rejected - before.rejected,
                s.evaluations - before.evaluations,
                self.core.h
            );
            self.logger.log(Status::Ok, Category::Solver, &msg);
        }
    }

    /// No output is ever non-finite under OK: such a step is discarded back to where it started
    /// (`start`, a successful time `t`), and the next step starts there (fmi2Discard).
    fn discard_non_finite(
        &mut self,
        f: &str,
        start: (Core, Option<[f64; NS]>),
        result: &StepResult,
        t: f64,
        t_end: f64,
    ) -> Option<Status> {
        let (name, x) = self.non_finite_output()?;
        let x = Shown(x);
        (self.core, self.fsal) = start;
        self.cache = None;
        self.core.h = 0.0;
        self.core.last_successful_time = t;
        let msg = format!(
            "{f}: the output {name} would be {x:?} (not finite) at t = {:?}; the step from t = {t:?} to \
{t_end:?} is discarded, the state is that at t = {t:?}",
            c_t_of(result, t_end)
        );
        self.logger.status(Status::Discard, &msg);
        Some(Status::Discard)
    }

    /// OK (and the wind-up watch) when the solver reached `t_end`; fmi2Discard at the last
    /// successful time when it did not.
    fn finish_step(&mut self, f: &str, result: StepResult, t: f64, t_end: f64) -> Status {
        match result {
            Ok(()) => {
                self.watch_windup(Func::DoStep);
                Status::Ok
            }
            Err(e) => {
                // The step-size proposal of a failed step is useless for the next one (other
                // inputs, or a shorter step): let the solver choose anew.
                self.core.h = 0.0;
                let msg = format!(
                    "{f}: {e}; the step from t = {t:?} to {t_end:?} is discarded, the state is that at the last \
successful time {:?}",
                    self.core.t
                );
                self.logger.status(Status::Discard, &msg);
                Status::Discard
            }
        }
    }
}
