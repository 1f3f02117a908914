//! `simulate` for the slip model: the same grid, inputs and sampling as [`crate::simulate()`]
//! (what a Co-Simulation master does), each communication step [`super::step::advance`] (Rodas4
//! on the exact Jacobian, then the anti-windup's hold), the one C3Pslip.fmu takes.

use super::outputs::{outputs, SlipOutputs};
use super::params::SlipParams;
use super::step::{advance, Integration};
use crate::inputs::Inputs;
use crate::simulate::{Grid, InputSet, SimError};
use crate::solver::Stats;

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
