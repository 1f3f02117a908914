//! `simulate` for the slip model: the same grid, inputs and sampling as [`crate::simulate()`]
//! (what a Co-Simulation master does), each communication step integrated by Rodas4 on the exact
//! Jacobian ([`crate::rosenbrock`]) with the tolerances and step limits of the parameters, then
//! the anti-windup's hold on the integrator state, as [`crate::step::advance`] does.

use super::dynamics::{derivative, jacobian};
use super::outputs::{outputs, SlipOutputs};
use super::params::SlipParams;
use super::state::{I_EINT, NS};
use crate::inputs::Inputs;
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
    let s = settings(&sp.base);
    let mut inp = Inputs::new(grid.t_start);
    let (mut t, mut y, mut h) = (grid.t_start, sp.initial_state(), 0.0);
    let n = grid.steps();
    let mut out =
        SlipTrajectory { t: Vec::with_capacity(n + 1), outputs: Vec::with_capacity(n + 1), stats: Stats::default() };
    let mut before = outputs(&sp, &pp, &inp, t, &y);
    for k in 0..=n {
        drive(t, &before).apply(&mut inp, t);
        let o = outputs(&sp, &pp, &inp, t, &y);
        if let Some((name, _)) = o.groups().iter().find(|(_, v)| v.iter().any(|x| !x.is_finite())) {
            return Err(SimError::NonFinite { t, name, done: Box::new(out) });
        }
        out.t.push(t);
        out.outputs.push(o);
        if k == n {
            break;
        }
        let t_end = grid.at(k + 1);
        let f = |tt: f64, yy: &[f64; NS]| derivative(&sp, &pp, &inp, tt, yy);
        let jac = |tt: f64, yy: &[f64; NS]| jacobian(&sp, &pp, &inp, tt, yy);
        let result = crate::rosenbrock::integrate(f, jac, &s, &mut t, &mut y, t_end, &mut h, &mut out.stats);
        for k in 0..3 {
            let m = sp.base.e_int_max[k];
            y[I_EINT + k] = y[I_EINT + k].max(-m).min(m);
        }
        if let Err(error) = result {
            return Err(SimError::Solver { t_end, error, done: Box::new(out) });
        }
        before = outputs(&sp, &pp, &inp, t, &y);
    }
    Ok(out)
}
