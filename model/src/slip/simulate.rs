//! `simulate` for the slip model: the same grid, inputs and sampling as [`crate::simulate()`]
//! (what a Co-Simulation master does), each communication step [`super::step::advance`] (Rodas4
//! on the exact Jacobian, then the anti-windup's hold), the one C3Pslip.fmu takes.

use super::dynamics::{derivative, jacobian};
use super::outputs::{outputs, SlipOutputs};
use super::params::SlipParams;
use super::state::{I_EINT, NS};
use super::step::{advance, Integration};
use crate::dense::{intervals_within, stretch_settings, Sampling, Schedule};
use crate::inputs::Inputs;
use crate::rosenbrock::Dense;
use crate::simulate::{Grid, InputSet, SimError};
use crate::solver::Stats;
use crate::step::settings;

/// The sampled run of the slip model.
#[derive(Clone, Debug, PartialEq)]
pub struct SlipTrajectory {
    pub t: Vec<f64>,
    pub outputs: Vec<SlipOutputs>,
    pub stats: Stats,
}

/// Simulates `sp` on `grid`; `drive(t_k, outputs before the inputs of t_k)` says what the master
/// sets at each point. Errors as [`crate::simulate()`]'s, with the samples up to the failure.
pub fn simulate(
    sp: &SlipParams,
    grid: &Grid,
    mut drive: impl FnMut(f64, &SlipOutputs) -> InputSet,
) -> Result<SlipTrajectory, SimError<SlipTrajectory>> {
    let mut sp = *sp;
    sp.base.refresh();
    sp.validate().map_err(SimError::Params)?;
    let pp = sp.prepare();
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration { t: grid.t_start, y: sp.initial_state(), h: 0.0 };
    let n = grid.steps();
    let mut out =
        SlipTrajectory { t: Vec::with_capacity(n + 1), outputs: Vec::with_capacity(n + 1), stats: Stats::default() };
    let mut before = outputs(&sp, &pp, &inp, run.t, &run.y);
    for k in 0..=n {
        let t = run.t;
        drive(t, &before).apply(&mut inp, t);
        let o = outputs(&sp, &pp, &inp, t, &run.y);
        if let Some((name, _)) = o.groups().iter().find(|(_, v)| v.iter().any(|x| !x.is_finite())) {
            return Err(SimError::NonFinite { t, name, done: Box::new(out) });
        }
        out.t.push(t);
        out.outputs.push(o);
        if k == n {
            break;
        }
        let t_end = grid.at(k + 1);
        if let Err(error) = advance(&sp, &pp, &inp, &mut run, t_end, &mut out.stats) {
            return Err(SimError::Solver { t_end, error, done: Box::new(out) });
        }
        before = outputs(&sp, &pp, &inp, run.t, &run.y);
    }
    Ok(out)
}

/// Simulates `sp` on `grid` with the inputs of `schedule`, sampled as `sampling` says
/// ([`crate::dense`]: `Land` is [`simulate()`]; `Dense` stops at the breakpoints and the end
/// only, the samples from Rodas4's continuous extension, the anti-windup's hold after every
/// accepted internal step).
pub fn simulate_scheduled(
    sp: &SlipParams,
    grid: &Grid,
    schedule: &Schedule,
    sampling: Sampling,
) -> Result<SlipTrajectory, SimError<SlipTrajectory>> {
    if sampling == Sampling::Land {
        return simulate(sp, grid, schedule.drive());
    }
    let mut sp = *sp;
    sp.base.refresh();
    sp.validate().map_err(SimError::Params)?;
    let pp = sp.prepare();
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration { t: grid.t_start, y: sp.initial_state(), h: 0.0 };
    let n = grid.steps();
    let mut out =
        SlipTrajectory { t: Vec::with_capacity(n + 1), outputs: Vec::with_capacity(n + 1), stats: Stats::default() };
    let mut next = 0;
    schedule.apply_due(&mut next, &mut inp, run.t);
    let mut stops = schedule.breakpoints(grid.t_start, grid.t_end);
    stops.push(grid.t_end);
    let base = settings(&sp.base);
    let hold = |y: &mut [f64; NS]| {
        for k in 0..3 {
            let m = sp.base.e_int_max[k];
            y[I_EINT + k] = y[I_EINT + k].max(-m).min(m);
        }
    };
    let mut k = 0;
    for (i, &stop) in stops.iter().enumerate() {
        if i > 0 {
            schedule.apply_due(&mut next, &mut inp, run.t);
        }
        // The grid points at this stop, from the state (after the inputs set here).
        while k <= n && grid.at(k) <= run.t {
            let o = outputs(&sp, &pp, &inp, run.t, &run.y);
            if let Some(name) = first_non_finite(&o) {
                return Err(SimError::NonFinite { t: run.t, name, done: Box::new(out) });
            }
            out.t.push(grid.at(k));
            out.outputs.push(o);
            k += 1;
        }
        if k > n {
            break;
        }
        let s = stretch_settings(base, intervals_within(grid, run.t, stop));
        let mut bad = None;
        let mut observe = |d: &Dense<NS>, y: &mut [f64; NS]| {
            while bad.is_none() && k <= n && grid.at(k) < stop && grid.at(k) <= d.t1() {
                let t = grid.at(k);
                let mut yk = d.at(t);
                hold(&mut yk);
                let o = outputs(&sp, &pp, &inp, t, &yk);
                match first_non_finite(&o) {
                    Some(name) => bad = Some((t, name)),
                    None => {
                        out.t.push(t);
                        out.outputs.push(o);
                        k += 1;
                    }
                }
            }
            hold(y);
        };
        let f = |tt: f64, yy: &[f64; NS]| derivative(&sp, &pp, &inp, tt, yy);
        let jac = |tt: f64, yy: &[f64; NS]| jacobian(&sp, &pp, &inp, tt, yy);
        let result = crate::rosenbrock::integrate_observed(
            f,
            jac,
            &s,
            &mut run.t,
            &mut run.y,
            stop,
            &mut run.h,
            &mut out.stats,
            Some(&mut observe),
        );
        if let Some((t, name)) = bad {
            return Err(SimError::NonFinite { t, name, done: Box::new(out) });
        }
        if let Err(error) = result {
            return Err(SimError::Solver { t_end: stop, error, done: Box::new(out) });
        }
        if i + 1 == stops.len() {
            // t_end: its grid point from the state.
            schedule.apply_due(&mut next, &mut inp, run.t);
            while k <= n && grid.at(k) <= run.t {
                let o = outputs(&sp, &pp, &inp, run.t, &run.y);
                if let Some(name) = first_non_finite(&o) {
                    return Err(SimError::NonFinite { t: run.t, name, done: Box::new(out) });
                }
                out.t.push(grid.at(k));
                out.outputs.push(o);
                k += 1;
            }
        }
    }
    Ok(out)
}

/// The first non-finite output, by name.
fn first_non_finite(o: &SlipOutputs) -> Option<&'static str> {
    o.groups().iter().find(|(_, v)| v.iter().any(|x| !x.is_finite())).map(|(n, _)| *n)
}
