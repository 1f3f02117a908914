//! Co-Simulation stepping: one communication step with the internal Dormand–Prince solver,
//! all or nothing (a step that fails or would give a non-finite output is discarded back to
//! where it started).

use super::{c_t_of, past_stop_time, Instance};
use crate::fmi::func::{Func, Status};
use crate::fmi::logger::Category;
use c3p_model::step::{advance, Integration};

impl Instance {
    pub fn do_step(&mut self, current: f64, step: f64) -> Status {
        if let Err(s) = self.require(Func::DoStep) {
            return s;
        }
        let f = self.name(Func::DoStep);
        // Floats in messages: `{:?}`, the shortest round-trip form, in exponent notation when
        // large or small (never the 300 digits of `{}` for 1e300).
        self.trace(|| format!("{f}(currentCommunicationPoint = {current:?}, communicationStepSize = {step:?})"));
        if !(step > 0.0 && step.is_finite()) {
            return self.error(format!("{f}: communicationStepSize = {step:?} must be > 0 and finite"));
        }
        let t = self.core.t;
        if !current.is_finite() || (current - t).abs() > 1e-9 * t.abs().max(1.0) {
            return self.error(format!(
                "{f}: currentCommunicationPoint = {current:?} does not match the FMU time {t:?} (tolerance 1e-9*max(1,|t|))"
            ));
        }
        let t_end = t + step;
        if !t_end.is_finite() {
            return self.error(format!(
                "{f}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?} (overflow); \
the state stays at t = {t:?}"
            ));
        }
        if t_end <= t {
            return self
                .error(format!("{f}: communicationStepSize = {step:?} is too small to advance time from t = {t:?}"));
        }
        // FMI 2.0, fmi2SetupExperiment: with stopTimeDefined = fmi2True the FMU must return
        // fmi2Error if the environment tries to compute past stopTime. A rounding tolerance
        // lets masters that add up step sizes land "on" stopTime.
        if let Some(stop) = self.core.stop_time {
            if past_stop_time(t_end, stop) {
                // fmi2SetupExperiment or fmi3EnterInitializationMode, as this instance calls it
                let setup = self.name(Func::SetupExperiment);
                return self.error(format!(
                    "{f}: the step from t = {t:?} by communicationStepSize = {step:?} would end at {t_end:?}, past \
stopTime = {stop:?} set by {setup} (tolerance 1e-9*max(1,|stopTime|)); the state stays at t = {t:?}"
                ));
            }
        }
        let start = (self.core, self.fsal);
        let c = &mut self.core;
        let before = self.stats;
        // One communication step of the model (c3p_model::step: DOPRI5, then the anti-windup's
        // hold on the integrator state), the same function every native user calls.
        let mut run = Integration { t: c.t, y: c.y, h: c.h, fsal: self.fsal.take() };
        let result = advance(&c.params, &c.inputs, &mut run, t_end, &mut self.stats);
        let fsal = run.fsal;
        (c.t, c.y, c.h) = (run.t, run.y, run.h);
        c.last_successful_time = c.t;
        self.cache = None;
        self.fsal = fsal;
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
        // No output is ever non-finite under OK: such a step is discarded back to where it
        // started (a successful time), and the next step starts there.
        if let Some((name, x)) = self.non_finite_output() {
            (self.core, self.fsal) = start;
            self.cache = None;
            self.core.h = 0.0;
            self.core.last_successful_time = t;
            let msg = format!(
                "{f}: the output {name} would be {x:?} (not finite) at t = {:?}; the step from t = {t:?} to \
{t_end:?} is discarded, the state is that at t = {t:?}",
                c_t_of(&result, t_end)
            );
            self.logger.status(Status::Discard, &msg);
            return Status::Discard;
        }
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
