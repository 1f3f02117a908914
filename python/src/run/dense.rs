//! The dense path of a run (`grid="dense"`): the inputs as a [`Schedule`] of known times, the
//! grid sampled from the integrator's continuous extension (`c3p_model::simulate_scheduled`).
//! Constant inputs are one entry at the start; a `reference(t)` callable (a function of t, not
//! of the outputs) is asked at every grid point before the run, and what it returns is an entry
//! there unless it only continues the reference in effect (the same `a_ref`, and a `v_ref`
//! equal to `v_ref + a_ref (t − t_set)` within 1e-14 relative: the same function of t). A
//! `tau(t, outputs)` callable reads the outputs, so it needs the samples as stops: it lands.

use super::samples::{Samples, Stop};
use super::spec::{reference, Drive, Spec};
use crate::outputs::{flat, N_OUT};
use c3p_model::slip;
use c3p_model::{simulate_dense_into, InputSet, Inputs, Sampling, Schedule, SimError};
use pyo3::prelude::*;

/// Whether `set` at `t` leaves the reference function of `cur` as it is.
fn continues(cur: &Inputs, set: &InputSet, t: f64) -> bool {
    let same_a = set.a_ref.is_none_or(|a| a == cur.a_ref);
    let same_v = set.v_ref.is_none_or(|v| {
        let now = cur.v_ref_at(t);
        v.iter().zip(now).all(|(v, w)| (v - w).abs() <= 1e-14 * v.abs().max(w.abs()).max(1.0))
    });
    let same_tau = set.tau.is_none_or(|tau| tau == cur.tau);
    same_a && same_v && same_tau
}

/// The schedule of `spec`'s inputs, or `None` if they read the outputs (a `tau` callable).
/// Asks a `reference` callable at every grid point (with the GIL).
pub(super) fn schedule(spec: &Spec) -> Option<PyResult<Schedule>> {
    match &spec.drive {
        Drive::Constant(set) => Some(Ok(Schedule::constant(*set))),
        Drive::Torque(_) => None,
        Drive::Reference(f) => Some(Python::attach(|py| {
            let f = f.bind(py);
            let mut cur = Inputs::new(spec.grid.t_start);
            let mut s = Schedule::new();
            for k in 0..=spec.grid.steps() {
                let t = spec.grid.at(k);
                let r = f.call1((t,))?;
                if r.is_none() {
                    continue;
                }
                let set = reference(&r)?;
                if k == 0 || !continues(&cur, &set, t) {
                    set.apply(&mut cur, t);
                    s = s.then(t, set);
                }
            }
            Ok(s)
        })),
    }
}

/// The dense run of `spec` with `schedule` as [`Samples`].
pub(super) fn run(spec: &Spec, schedule: &Schedule) -> Result<Samples, Stop> {
    fn stop<T>(e: SimError<T>, partial: impl FnOnce(&T) -> Samples) -> Stop {
        let p = match &e {
            SimError::Solver { done, .. } | SimError::NonFinite { done, .. } => Some(Box::new(partial(done))),
            _ => None,
        };
        Stop { reason: e.to_string(), partial: p }
    }
    match spec.slip() {
        None => {
            // Straight into the rows of the result (no Vec of outputs to transpose).
            let mut samples = Samples::new(spec.grid.steps() + 1, N_OUT);
            let r = simulate_dense_into(&spec.mp, &spec.grid, schedule, |t, o| samples.push_flat(t, &flat(o)));
            match r {
                Ok(stats) => {
                    samples.stats = stats;
                    Ok(samples)
                }
                Err(e) => {
                    if let SimError::Solver { done, .. } | SimError::NonFinite { done, .. } = &e {
                        samples.stats = **done;
                    }
                    Err(stop(e, |_| samples))
                }
            }
        }
        Some(sp) => slip::simulate_scheduled(&sp, &spec.grid, schedule, Sampling::Dense)
            .map(|tr| Samples::of_slip(&tr))
            .map_err(|e| stop(e, Samples::of_slip)),
    }
}
