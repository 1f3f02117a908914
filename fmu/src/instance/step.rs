//! Co-Simulation stepping: one communication step with the internal Dormand–Prince solver,
//! all or nothing (a step that fails or would give a non-finite output is discarded back to
//! where it started).

use super::{c_t_of, past_stop_time, Instance, SINGULAR_CONDITIONING, TRACKING_TOLERANCE};
use crate::fmi2_types::Status;
use crate::func::Func;
use crate::logger::Category;
use crate::model::derivative;
use crate::solver::{integrate_fsal, Settings};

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
                self.watch_singular_tracking();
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
                // the names of the integrator and its bound in the instance's FMI version
                let (e_int, e_int_max) = match self.version {
                    crate::func::Version::Fmi2 => ("e_int", "e_int_max"),
                    crate::func::Version::Fmi3 => {
                        ("(e_int_X, e_int_Y, e_int_phi)", "(e_int_max_X, e_int_max_Y, e_int_max_phi)")
                    }
                };
                let msg = format!(
                    "{}: mode 1 cannot follow the reference at t = {:?}: the configuration is singular \
(det J_inx = {:.3e}, normalised {:.3e}; steering angles theta_s = {:?} rad), so the wheels cannot drive the \
platform along {axis}: velocity error {:.3e} on {axis}, PI integrator {e_int} = {:?}. The integrator winds up \
unless {e_int_max} bounds it ({e_int_max} = {:?}). Logged once per episode.",
                    self.name(Func::DoStep),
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
}
