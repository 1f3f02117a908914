//! The FMI 2.0 Model Exchange side of an [`Instance`]: time and continuous states set by the
//! importer's solver, derivatives, the (empty) event interface, and directional derivatives
//! (also used by Co-Simulation). Same rules as everywhere: a refused call is `fmi2Error` with
//! a log line naming the function and the value, and changes nothing.
//!
//! Inputs in Model Exchange: the importer supplies `v_ref(t)` itself, so the reference is not
//! extrapolated; this is `t_set = t` kept at every `fmi2SetTime` (the contract's
//! `v_ref + a_ref·(t − t_set)` is then `v_ref`), and `a_ref` is the PI feed-forward.

use crate::fmi::func::{Func, Interface, Phase, Status};
use crate::fmi::instance::{Instance, Row};
use crate::fmi::shown::Shown;
use crate::model::{all_finite, derivative, finite_derivative_into, output_value, Direction, NS};
use crate::variables::{self, Causality, Field, Type};

/// What fmi2NewDiscreteStates reports (the FMU has no events).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time_defined: bool,
}

/// Where a known of a directional derivative goes in the [`Direction`].
fn seed_slot(dir: &mut Direction, f: Field) -> Option<&mut f64> {
    let state = variables::states().iter().position(|&(x, _)| x == f);
    if let Some(j) = state {
        return Some(&mut dir.y[j]);
    }
    Some(match f {
        Field::Tau(i) => &mut dir.tau[i],
        Field::VRef(k) => &mut dir.v_ref[k],
        Field::ARef(k) => &mut dir.a_ref[k],
        _ => return None,
    })
}

impl Instance {
    /// `nx` is not the number of states: refused with a log line.
    /// In Initialization Mode, before fmi2ExitInitializationMode refused them.
    #[cold]
    #[inline(never)]
    fn derivatives_of_bad_params(&mut self) -> Status {
        let f = self.name(Func::GetDerivatives);
        let why = self.bad_params.clone().unwrap_or_default();
        self.error(format!("{f}: no derivatives while {why}"))
    }

    #[cold]
    #[inline(never)]
    fn wrong_nx(&mut self, func: Func, nx: usize) -> Status {
        let f = self.name(func);
        self.error(format!("{f}: nx = {nx}, but the FMU has {NS} continuous states"))
    }

    fn check_nx(&mut self, func: Func, nx: usize) -> Result<(), Status> {
        if nx == NS {
            Ok(())
        } else {
            Err(self.wrong_nx(func, nx))
        }
    }

    fn state_changed(&mut self) {
        self.cache = None;
        self.fsal = None;
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        if let Err(s) = self.require(Func::SetTime) {
            return s;
        }
        let f = self.name(Func::SetTime);
        if !t.is_finite() {
            return self.error(format!("{f}: time = {:e} must be finite", Shown(t)));
        }
        self.core.t = t;
        self.core.last_successful_time = t;
        self.core.inputs.t_set = [t; 3];
        self.state_changed();
        Status::Ok
    }

    /// On the path of every Model Exchange right-hand side (with [`Self::get_derivatives`]):
    /// the checks are a few compares and one pass over `x`, their messages out of line.
    /// Inlined into the C functions (no call, no second prologue on the path).
    #[inline(always)]
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        if let Err(s) = self.require(Func::SetContinuousStates) {
            return s;
        }
        let Ok(x) = <&[f64; NS]>::try_from(x) else {
            return self.wrong_nx(Func::SetContinuousStates, x.len());
        };
        if !all_finite(x) {
            return self.non_finite_state(x);
        }
        self.core.y = *x;
        self.state_changed();
        Status::Ok
    }

    #[cold]
    #[inline(never)]
    fn non_finite_state(&mut self, x: &[f64; NS]) -> Status {
        let f = self.name(Func::SetContinuousStates);
        let j = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        let name = self.vars[variables::index_in(&self.vars, variables::states()[j].0) - 1].name.clone();
        self.error(format!("{f}: x[{j}] ({name}) = {:e} is not finite; no state taken", Shown(x[j])))
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        if let Err(s) =
            self.require(Func::GetContinuousStates).and_then(|_| self.check_nx(Func::GetContinuousStates, x.len()))
        {
            return s;
        }
        x.copy_from_slice(&self.core.y);
        Status::Ok
    }

    /// The other half of a Model Exchange right-hand side (see [`Self::set_continuous_states`]):
    /// [`finite_derivative_into`] writes straight into the caller's `dx`, with the instance's
    /// prepared parameters unchecked (fresh by construction, see [`c3p_model::FreshParams`]).
    #[inline(always)]
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        if let Err(s) = self.require(Func::GetDerivatives) {
            return s;
        }
        let nx = dx.len();
        let Ok(dx) = <&mut [f64; NS]>::try_from(dx) else {
            return self.wrong_nx(Func::GetDerivatives, nx);
        };
        if self.bad_params.is_some() {
            return self.derivatives_of_bad_params();
        }
        let c = &self.core;
        // dx is written only when finite (else left as it was, and the call refused)
        if !finite_derivative_into(&c.params, &c.inputs, c.t, &c.y, dx) {
            return self.non_finite_derivative();
        }
        Status::Ok
    }

    #[cold]
    #[inline(never)]
    fn non_finite_derivative(&mut self) -> Status {
        let f = self.name(Func::GetDerivatives);
        let c = &self.core;
        let d = derivative(&c.params, &c.inputs, c.t, &c.y); // the same bits again
        let j = d.iter().position(|v| !v.is_finite()).unwrap_or(0);
        let t = self.core.t;
        self.error(format!(
            "{f}: the derivative of state {j} is not finite at t = {t:e} (no finite dynamics at this state)"
        ))
    }

    pub fn get_nominals_of_continuous_states(&mut self, x: &mut [f64]) -> Status {
        let func = Func::GetNominalsOfContinuousStates;
        if let Err(s) = self.require(func).and_then(|_| self.check_nx(func, x.len())) {
            return s;
        }
        x.fill(1.0); // m, rad, m/s: order one for this robot
        Status::Ok
    }

    pub fn get_event_indicators(&mut self, ni: usize) -> Status {
        if let Err(s) = self.require(Func::GetEventIndicators) {
            return s;
        }
        let f = self.name(Func::GetEventIndicators);
        if ni != 0 {
            return self.error(format!("{f}: ni = {ni}, but the FMU has no event indicators"));
        }
        Status::Ok
    }

    pub fn enter_event_mode(&mut self) -> Status {
        if let Err(s) = self.require(Func::EnterEventMode) {
            return s;
        }
        self.core.phase = Phase::EventMode;
        Status::Ok
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, Status> {
        self.require(Func::NewDiscreteStates)?;
        self.watch_windup(Func::NewDiscreteStates);
        Ok(EventInfo::default())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        if let Err(s) = self.require(Func::EnterContinuousTimeMode) {
            return s;
        }
        self.core.phase = Phase::ContinuousTimeMode;
        Status::Ok
    }

    /// Returns `(enterEventMode, terminateSimulation)`: never.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Status> {
        self.require(Func::CompletedIntegratorStep)?;
        self.core.last_successful_time = self.core.t;
        self.watch_windup(Func::CompletedIntegratorStep);
        Ok((false, false))
    }

    /// `dv_unknown = J[unknowns, knowns] · dv_known`, exact (see [`c3p_model::tangent`]). ME:
    /// unknowns are the derivatives and outputs, knowns the states and inputs; CS: unknowns
    /// are the outputs, knowns the inputs. FMI 3.0 arrays are flattened (`seed` has one entry
    /// per element of the knowns, `dv_unknown` one per element of the unknowns).
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        let func = Func::GetDirectionalDerivative;
        let (krows, urows) = (self.rows(knowns), self.rows(unknowns));
        let mut dir = Direction::default();
        if let Err(s) = self.check_derivative_call(func, krows.clone(), urows.clone(), dv_known) {
            return s;
        }
        let vars = std::sync::Arc::clone(&self.vars);
        for (row, &dv) in krows.zip(dv_known) {
            if let Some(slot) = row.ok().and_then(|r| seed_slot(&mut dir, vars[r as usize].field)) {
                *slot += dv;
            }
        }
        let c = &self.core;
        let tg = self.tangents.tangent(&c.params, &c.inputs, c.t, &c.y, &dir);
        for (out, row) in dv_unknown.iter_mut().zip(urows) {
            let f = row.ok().map(|r| vars[r as usize].field);
            *out = f.and_then(|f| output_value(&tg.outputs, f)).unwrap_or(f64::NAN);
        }
        self.finite_sensitivity(func, dv_unknown)
    }

    /// FMI 3.0 `fmi3GetAdjointDerivative`: `sensitivity = seedᵀ · J[unknowns, knowns]`, the
    /// transpose of [`Self::get_directional_derivative`]: one exact tangent per known element
    /// from one linearization (`seed` per element of the unknowns, `sensitivity` per element of
    /// the knowns).
    pub fn get_adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Status {
        let func = Func::GetAdjointDerivative;
        let (krows, urows) = (self.rows(knowns), self.rows(unknowns));
        if let Err(s) = self.check_derivative_call(func, krows.clone(), urows.clone(), seed) {
            return s;
        }
        let vars = std::sync::Arc::clone(&self.vars);
        let c = &self.core;
        let lin = crate::model::Linearization::at(&c.params, &c.inputs, c.t, &c.y);
        for (out, row) in sensitivity.iter_mut().zip(krows) {
            let mut dir = Direction::default();
            if let Some(slot) = row.ok().and_then(|r| seed_slot(&mut dir, vars[r as usize].field)) {
                *slot = 1.0;
            }
            let tg = lin.along(&dir);
            *out = urows
                .clone()
                .zip(seed)
                .map(|(u, &w)| {
                    let f = u.ok().map(|r| vars[r as usize].field);
                    w * f.and_then(|f| output_value(&tg.outputs, f)).unwrap_or(f64::NAN)
                })
                .sum();
        }
        self.finite_sensitivity(func, sensitivity)
    }

    /// The knowns must be states (ME) or inputs, the unknowns derivatives (ME) or outputs, the
    /// seeds finite; problems are logged one by one (at most MAX_PROBLEMS_LOGGED), nothing is
    /// allocated in proportion to the counts. The instance's own table (never the process-wide
    /// one, see `Instance::vars`).
    fn check_derivative_call(
        &mut self,
        func: Func,
        knowns: crate::fmi::instance::Rows<'_>,
        unknowns: crate::fmi::instance::Rows<'_>,
        seed: &[f64],
    ) -> Result<(), Status> {
        self.require(func)?;
        let f = self.name(func);
        if let Some(why) = self.bad_params.clone() {
            return Err(self.error(format!("{f}: no derivatives while {why}")));
        }
        let me = self.interface == Interface::ModelExchange;
        let vars = std::sync::Arc::clone(&self.vars);
        let what = |row: Row| row.ok().and_then(|r| vars.get(r as usize));
        let mut problems = 0;
        let seeds_of_knowns = func == Func::GetDirectionalDerivative;
        for (k, row) in knowns.enumerate() {
            let problem = match what(row) {
                None => format!("{f}: unknown value reference {} among the knowns", row.unwrap_or_else(|vr| vr)),
                Some(v)
                    if (v.causality == Causality::Input || me)
                        && seed_slot(&mut Direction::default(), v.field).is_some() =>
                {
                    match seed.get(k) {
                        Some(dv) if seeds_of_knowns && !dv.is_finite() => {
                            format!("{f}: seed {:e} for \"{}\" (vr {}) is not finite", Shown(*dv), v.name, v.vr)
                        }
                        _ => continue,
                    }
                }
                Some(v) => format!(
                    "{f}: \"{}\" (vr {}) is not a known here (knowns: {})",
                    v.name,
                    v.vr,
                    if me { "continuous states and inputs" } else { "inputs" }
                ),
            };
            if self.problem(f, &mut problems, problem) {
                return Err(Status::Error);
            }
        }
        for (k, row) in unknowns.enumerate() {
            let problem = match what(row) {
                None => format!("{f}: unknown value reference {} among the unknowns", row.unwrap_or_else(|vr| vr)),
                Some(v) if Self::is_unknown(v, me) => match seed.get(k) {
                    Some(w) if !seeds_of_knowns && !w.is_finite() => {
                        format!("{f}: seed {:e} for \"{}\" (vr {}) is not finite", Shown(*w), v.name, v.vr)
                    }
                    _ => continue,
                },
                Some(v) => format!(
                    "{f}: \"{}\" (vr {}) is not an unknown here (unknowns: {})",
                    v.name,
                    v.vr,
                    if me { "state derivatives and outputs" } else { "outputs" }
                ),
            };
            if self.problem(f, &mut problems, problem) {
                return Err(Status::Error);
            }
        }
        if problems > 0 {
            Err(Status::Error)
        } else {
            Ok(())
        }
    }

    fn finite_sensitivity(&mut self, func: Func, out: &[f64]) -> Status {
        match out.iter().position(|v| !v.is_finite()) {
            Some(j) => {
                let f = self.name(func);
                self.error(format!(
                    "{f}: element {j} of the result is not finite at this state (no finite dynamics here)"
                ))
            }
            None => Status::Ok,
        }
    }

    fn is_unknown(v: &variables::Variable, me: bool) -> bool {
        v.ty == Type::Real && (v.causality == Causality::Output || (me && v.derivative_of.is_some()))
    }
}

#[cfg(all(test, not(feature = "slip")))]
mod tests {
    use super::*;
    use crate::fmi::logger::{Logger, Sink};
    use crate::variables::table;
    use c3p_generated::N_CASTERS as N;
    use c3p_model::I_PDOT;

    fn vr(name: &str) -> u32 {
        table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
    }

    fn me() -> Instance {
        Instance::for_interface(Logger::new(Sink::Memory(Vec::new()), "me", false), Interface::ModelExchange)
    }

    fn last_msg(i: &Instance) -> String {
        i.logger.messages().last().map(|m| m.2.clone()).unwrap_or_default()
    }

    #[test]
    fn the_model_exchange_state_machine() {
        let mut i = me();
        let mut x = [0.0; NS];
        // before initialization: no states to set, no derivatives
        assert_eq!(i.set_continuous_states(&x), Status::Error);
        assert!(last_msg(&i).contains("fmi2SetContinuousStates") && last_msg(&i).contains("Instantiated"));
        assert_eq!(i.do_step(0.0, 0.1), Status::Error);
        assert!(last_msg(&i).contains("Model Exchange") || last_msg(&i).contains("ModelExchange"));
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.set_real(&[vr("v_0[2]")], &[0.5]), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.core.phase, Phase::EventMode);
        assert_eq!(i.new_discrete_states(), Ok(EventInfo::default()));
        assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
        assert_eq!(i.get_continuous_states(&mut x), Status::Ok);
        assert_eq!(x[I_PDOT + 1], 0.5);
        // wrong nx, non-finite states: refused, nothing taken
        assert_eq!(i.set_continuous_states(&x[..NS - 1]), Status::Error);
        assert!(last_msg(&i).contains("nx = 14"));
        let mut bad = x;
        bad[4] = f64::NAN;
        assert_eq!(i.set_continuous_states(&bad), Status::Error);
        assert!(last_msg(&i).contains("theta_s[2]"), "{}", last_msg(&i));
        let mut y = [0.0; NS];
        i.get_continuous_states(&mut y);
        assert_eq!(y, x);
        assert_eq!(i.set_time(f64::INFINITY), Status::Error);
        assert_eq!(i.set_time(0.25), Status::Ok);
        x[0] = 1.0;
        assert_eq!(i.set_continuous_states(&x), Status::Ok);
        let mut dx = [0.0; NS];
        assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
        assert_eq!(dx[1], 0.5, "dY/dt = v[2]");
        assert_eq!(i.get_event_indicators(0), Status::Ok);
        assert_eq!(i.get_event_indicators(1), Status::Error);
        assert_eq!(i.completed_integrator_step(), Ok((false, false)));
        // directional derivatives: states are knowns in ME, parameters are not
        let mut out = [0.0];
        assert_eq!(i.get_directional_derivative(&[vr("v[2]")], &[vr("Y")], &[1.0], &mut out), Status::Ok);
        assert_eq!(out[0], 0.0);
        assert_eq!(i.get_directional_derivative(&[vr("Y")], &[vr("Y")], &[1.0], &mut out), Status::Ok);
        assert_eq!(out[0], 1.0);
        assert_eq!(i.get_directional_derivative(&[vr("a[1]")], &[vr("r")], &[1.0], &mut out), Status::Error);
        assert!(last_msg(&i).contains("\"r\""));
        assert_eq!(i.get_directional_derivative(&[vr("a[1]")], &[9999], &[1.0], &mut out), Status::Error);
        // the state is restored only into an instance of the same interface
        let saved = i.get_state();
        let mut cs = Instance::new(Logger::new(Sink::Memory(Vec::new()), "cs", false));
        assert_eq!(cs.set_state(&saved), Status::Error);
        assert_eq!(i.enter_event_mode(), Status::Ok);
        assert_eq!(i.set_state(&saved), Status::Ok);
        assert_eq!(i.core.phase, Phase::ContinuousTimeMode);
        assert_eq!(i.terminate(), Status::Ok);
    }

    #[test]
    fn a_non_finite_derivative_is_refused_and_not_written() {
        let mut i = me();
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        i.enter_continuous_time_mode();
        let mut x = [0.0; NS];
        i.get_continuous_states(&mut x);
        x[3] = 0.7; // a steering angle where the torques reach the platform
        assert_eq!(i.set_continuous_states(&x), Status::Ok);
        let taus: Vec<u32> = (1..=N).map(|k| vr(&format!("tau[{k}]"))).collect();
        assert_eq!(i.set_real(&taus, &[f64::MAX; N]), Status::Ok);
        let mut dx = [7.0; NS];
        assert_eq!(i.get_derivatives(&mut dx), Status::Error);
        assert!(last_msg(&i).contains("fmi2GetDerivatives: the derivative of state"), "{}", last_msg(&i));
        assert_eq!(dx, [7.0; NS], "nothing written under Error");
        assert_eq!(i.set_real(&taus, &[0.5; N]), Status::Ok);
        assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
        assert!(dx.iter().all(|v| v.is_finite()));
        // parameters changed behind the instance's back (DerefMut) are still seen
        let before = dx;
        i.core.params.phys.d *= 2.0;
        assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
        assert_eq!(dx, derivative(&i.core.params, &i.core.inputs, i.core.t, &i.core.y));
        assert_ne!(dx, before);
    }

    #[test]
    fn co_simulation_refuses_model_exchange_calls_and_state_knowns() {
        let mut i = Instance::new(Logger::new(Sink::Memory(Vec::new()), "cs", false));
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        assert_eq!(i.set_time(1.0), Status::Error);
        assert!(last_msg(&i).contains("fmi2SetTime"));
        let mut out = [0.0];
        assert_eq!(i.get_directional_derivative(&[vr("a[1]")], &[vr("X")], &[1.0], &mut out), Status::Error);
        assert_eq!(i.get_directional_derivative(&[vr("a[2]")], &[vr("tau[1]")], &[1.0], &mut out), Status::Ok);
        assert!(out[0] > 0.0, "forward torque accelerates along +Y at theta_s = 0");
    }
}
