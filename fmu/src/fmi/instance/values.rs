//! Values by row of the instance's variable table: the getters and setters of both FMI
//! versions. A call names value references; [`Rows`] turns them into table rows (FMI 3.0: an
//! array's value reference is several rows) without allocating, so a caller's count never makes
//! the FMU allocate in proportion to it.

use super::{fmt_vr, Instance, Phase, MAX_PROBLEMS_LOGGED};
use crate::fmi::func::{Func, Status, Version};
use crate::fmi::shown::Shown;
use crate::model;
use crate::variables::{self, Causality, Field, Type, Variable};
use std::ops::Range;
use std::sync::Arc;

/// A row of the table, or `Err(vr)`: a value reference the table does not have.
pub type Row = Result<u32, u32>;

/// The rows of a list of value references, in order (see [`Instance::rows`]).
#[derive(Clone)]
pub struct Rows<'a> {
    vrs: std::slice::Iter<'a, u32>,
    /// FMI 3.0: the rows of each value reference; `None` (FMI 2.0): the row is the value
    /// reference.
    ranges: Option<Arc<[Range<u32>]>>,
    current: Range<u32>,
}

impl Iterator for Rows<'_> {
    type Item = Row;

    fn next(&mut self) -> Option<Row> {
        loop {
            if let Some(r) = self.current.next() {
                return Some(Ok(r));
            }
            let &vr = self.vrs.next()?;
            match &self.ranges {
                None => return Some(Ok(vr)),
                Some(ranges) => match ranges.get(vr as usize) {
                    Some(r) => self.current = r.clone(),
                    None => return Some(Err(vr)),
                },
            }
        }
    }
}

impl Instance {
    /// The rows a call on the value references `vrs` addresses, in order.
    pub fn rows<'a>(&self, vrs: &'a [u32]) -> Rows<'a> {
        let ranges = (self.version == Version::Fmi3).then(|| Arc::clone(&self.ranges));
        Rows { vrs: vrs.iter(), ranges, current: 0..0 }
    }

    pub(crate) fn lookup(&self, vars: &'_ [Variable], func: &str, row: Row, ty: Type) -> Result<usize, String> {
        match row.ok().filter(|&r| (r as usize) < vars.len()) {
            None => Err(format!("{func}: unknown value reference {}", row.unwrap_or_else(|vr| vr))),
            Some(r) if vars[r as usize].ty != ty => {
                let (v, version) = (&vars[r as usize], self.version);
                Err(format!(
                    "{func}: variable {} is of type {}, not {}",
                    fmt_vr(v),
                    v.ty.name(version),
                    ty.name(version)
                ))
            }
            Some(r) => Ok(r as usize),
        }
    }

    /// Values can be read in every state (in `Instantiated` they follow the parameters set so
    /// far; FMI 2.0 does not require this, it is harmless and convenient): the phases of
    /// [`Func::GetReal`].
    /// `values[k]` for the k-th row of `vrs` (FMI 3.0: arrays flattened; the C layer checks
    /// that the counts agree).
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.get_values(Func::GetReal, Type::Real, vrs, values, |inst, f, v| {
            let x = match v.causality {
                Causality::Independent => inst.core.t,
                Causality::Parameter => model::extra_param(&inst.core.params, v.field)
                    .or_else(|| variables::real_param(&inst.core.params, v.field))
                    .unwrap_or(f64::NAN),
                Causality::Input => match v.field {
                    Field::Tau(i) => inst.core.inputs.tau[i],
                    Field::VRef(k) => inst.core.inputs.v_ref[k],
                    Field::ARef(k) => inst.core.inputs.a_ref[k],
                    _ => f64::NAN,
                },
                Causality::Output | Causality::Local => match v.field {
                    Field::Alpha(_) => variables::real_param(&inst.core.params, v.field).unwrap_or(f64::NAN),
                    // not evaluated while a parameter is out of its range (a zero mass divides by
                    // zero, which traps in an importer that enables floating-point exceptions)
                    _ if inst.bad_params.is_some() => {
                        let why = inst.bad_params.clone().unwrap_or_default();
                        return (f64::NAN, Some(format!("{f}: {} cannot be computed while {why}", fmt_vr(v))));
                    }
                    field => model::output_value(&inst.outputs(), field).unwrap_or(f64::NAN),
                },
            };
            let problem = (!x.is_finite()).then(|| {
                let x = Shown(x);
                format!(
                    "{f}: {} = {x:?} is not finite at t = {:?} (parameters or inputs out of the model's range; check them)",
                    fmt_vr(v),
                    inst.core.t
                )
            });
            (x, problem)
        })
    }

    /// The read pass of a getter: the phase, then per row its value by `read(instance, func,
    /// variable)` (with a problem to log, if any), at most [`MAX_PROBLEMS_LOGGED`] logged.
    fn get_values<T>(
        &mut self,
        func: Func,
        ty: Type,
        vrs: &[u32],
        values: &mut [T],
        mut read: impl FnMut(&mut Self, &str, &Variable) -> (T, Option<String>),
    ) -> Status {
        if let Err(s) = self.require(func) {
            return s;
        }
        let f = self.name(func);
        let rows = self.rows(vrs);
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (row, out) in rows.zip(values.iter_mut()) {
            let problem = match self.lookup(&vars, f, row, ty) {
                Ok(r) => {
                    let (x, p) = read(self, f, &vars[r]);
                    *out = x;
                    p
                }
                Err(e) => Some(e),
            };
            if let Some(p) = problem {
                if self.problem(f, &mut problems, p) {
                    break;
                }
            }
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

    /// `values[k]` for the k-th row of `vrs` (FMI 3.0: arrays flattened; the C layer checks
    /// that the counts agree).
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get_values(Func::GetInteger, Type::Integer, vrs, values, |inst, _, v| {
            let x = match v.field {
                Field::Mode => inst.core.params.mode,
                Field::MaxInternalSteps => inst.core.params.max_internal_steps,
                _ => 0,
            };
            (x, None)
        })
    }

    /// Types the FMU has no variables of (Boolean, String; in FMI 3.0 also the integer types but
    /// Int32, Float32, Binary, Clock): any value reference is refused, naming its type.
    pub fn no_variables_of_type(&mut self, func: Func, vrs: &[u32]) -> Status {
        if let Err(s) = self.require(func) {
            return s;
        }
        let f = self.name(func);
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for row in self.rows(vrs) {
            let msg = match row.ok().and_then(|r| vars.get(r as usize)) {
                None => format!("{f}: unknown value reference {}", row.unwrap_or_else(|vr| vr)),
                Some(v) => format!("{f}: variable {} is of type {}", fmt_vr(v), v.ty.name(self.version)),
            };
            if self.problem(f, &mut problems, msg) {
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
            Causality::Output | Causality::Local | Causality::Independent => {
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
                phase.name(self.version)
            ))
        }
    }

    /// The check pass of a setter: the phase, then every value (a known row of type `ty`,
    /// settable now, and `bad(func, variable, value)` = `None`), the problems logged one by one;
    /// nothing is set. Ok: the table, for the pass that takes the values. Two passes over the
    /// caller's arrays, nothing allocated per value: check all, then take all (or nothing).
    fn check_settable<T>(
        &mut self,
        func: Func,
        ty: Type,
        rows: Rows<'_>,
        values: &[T],
        bad: impl Fn(&str, &Variable, &T) -> Option<String>,
    ) -> Result<Arc<[Variable]>, Status> {
        self.require(func)?;
        let f = self.name(func);
        let vars = Arc::clone(&self.vars);
        let mut problems = 0;
        for (row, val) in rows.zip(values) {
            let checked = self.lookup(&vars, f, row, ty).and_then(|r| self.settable(f, &vars[r]).map(|_| &vars[r]));
            let p = match checked {
                Ok(v) => match bad(f, v, val) {
                    Some(p) => p,
                    None => continue,
                },
                Err(e) => e,
            };
            if self.problem(f, &mut problems, p) {
                break;
            }
        }
        if problems > 0 {
            Err(Status::Error)
        } else {
            Ok(vars)
        }
    }

    /// All values are checked first; if any is refused none is taken.
    /// `values[k]` for the k-th row of `vrs` (FMI 3.0: arrays flattened; the C layer checks
    /// that the counts agree).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let rows = self.rows(vrs);
        self.set_real_rows(rows, values)
    }

    fn set_real_rows(&mut self, rows: Rows<'_>, values: &[f64]) -> Status {
        let finite = |f: &str, v: &Variable, val: &f64| {
            (!val.is_finite()).then(|| format!("{f}: value {:?} for {} is not finite", Shown(*val), fmt_vr(v)))
        };
        let vars = match self.check_settable(Func::SetReal, Type::Real, rows.clone(), values, finite) {
            Ok(vars) => vars,
            Err(s) => return s,
        };
        let mut params_changed = false;
        for (row, val) in rows.zip(values) {
            let (Ok(row), val) = (row, *val) else { continue };
            let v = &vars[row as usize];
            match v.field {
                Field::Tau(i) => self.core.inputs.tau[i] = val,
                Field::VRef(k) => {
                    self.core.inputs.v_ref[k] = val;
                    self.core.inputs.t_set[k] = self.core.t;
                }
                Field::ARef(k) => self.core.inputs.a_ref[k] = val,
                f => {
                    if model::set_extra_param(&mut self.core.params, f, val)
                        || variables::set_real_param(&mut self.core.params, f, val)
                    {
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
    pub(crate) fn non_finite_output(&mut self) -> Option<(String, f64)> {
        let o = self.outputs();
        let vars = Arc::clone(&self.vars);
        vars.iter()
            .filter(|v| matches!(v.causality, Causality::Output | Causality::Local))
            .filter_map(|v| model::output_value(&o, v.field).map(|x| (v, x)))
            .find(|(_, x)| !x.is_finite())
            .map(|(v, x)| (v.name.clone(), x))
    }

    /// `values[k]` for the k-th row of `vrs` (FMI 3.0: arrays flattened; the C layer checks
    /// that the counts agree).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let rows = self.rows(vrs);
        self.set_integer_rows(rows, values)
    }

    fn set_integer_rows(&mut self, rows: Rows<'_>, values: &[i32]) -> Status {
        let admissible = |f: &str, v: &Variable, val: &i32| match v.field {
            Field::Mode if *val != 0 && *val != 1 => {
                Some(format!("{f}: mode = {val} refused (0 = torque input, 1 = velocity control)"))
            }
            Field::MaxInternalSteps => {
                c3p_model::max_internal_steps_refusal(*val).map(|why| format!("{f}: {why}, refused"))
            }
            _ => None,
        };
        let vars = match self.check_settable(Func::SetInteger, Type::Integer, rows.clone(), values, admissible) {
            Ok(vars) => vars,
            Err(s) => return s,
        };
        // Nothing set (nvr = 0, e.g. in StepComplete): the state must stay as it is.
        let mut changed = false;
        for (row, val) in rows.zip(values) {
            let (Ok(row), val) = (row, *val) else { continue };
            let v = &vars[row as usize];
            changed = true;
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
}
