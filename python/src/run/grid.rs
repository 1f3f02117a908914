//! The grid loops: [`grid_run`] (`c3p_model::simulate`'s loop, each grid point's outputs computed
//! once), `c3p_model::simulate` itself ([`Engine::Model`], for the test of the same bits), the slip
//! model's run, and the bench's floor (the integration alone).

use super::samples::{nothing, Samples, Stop};
use super::spec::{Drive, Spec};
use crate::outputs::{flat, N_OUT};
use c3p_model::simulate::non_finite;
use c3p_model::slip::{self, SlipOutputs, SlipParams};
use c3p_model::solver::Stats;
use c3p_model::step::{advance, Integration};
use c3p_model::{outputs, simulate, Grid, InputSet, Inputs, ModelParams, Outputs, SimError, Trajectory};
use std::time::Instant;

/// `c3p_model::simulate(mp, grid, drive)` as [`Samples`]: the same calls in the same order
/// (parameters refreshed and validated, the start, at each grid point `drive(t_k, outputs
/// before the inputs)`, the inputs it sets, the outputs after them, then `advance` to the next
/// point), so the same bits, with each point's outputs computed once: when `drive` sets
/// nothing the outputs after the inputs are those before (the same function of the same
/// values), so they are evaluated again only when it set something.
pub fn grid_run(
    mp: &ModelParams,
    grid: &Grid,
    mut drive: impl FnMut(f64, &Outputs) -> InputSet,
) -> Result<Samples, Stop> {
    let mut mp = *mp;
    mp.refresh();
    mp.validate().map_err(|m| Stop { reason: SimError::<Trajectory>::Params(m).to_string(), partial: None })?;
    let mut inp = Inputs::new(grid.t_start);
    let mut run = Integration::start(&mp, grid.t_start);
    let n = grid.steps();
    let mut out = Samples::new(n + 1, N_OUT);
    let mut o = outputs(&mp, &inp, run.t, &run.y);
    for k in 0..=n {
        let set = drive(run.t, &o);
        if set != InputSet::default() {
            set.apply(&mut inp, run.t);
            run.fsal = None;
            o = outputs(&mp, &inp, run.t, &run.y);
        }
        // One pass over the flat outputs; `non_finite` (the model's check, by group) names the
        // first bad one only when there is one.
        let f = flat(&o);
        if !f.iter().all(|v| v.is_finite()) {
            let name = non_finite(&o).expect("a non-finite output is in a group");
            return Err(Stop::at(SimError::NonFinite { t: run.t, name, done: nothing() }, out));
        }
        out.push_flat(run.t, &f);
        if k == n {
            break;
        }
        let t_end = grid.at(k + 1);
        if let Err(error) = advance(&mp, &inp, &mut run, t_end, &mut out.stats) {
            return Err(Stop::at(SimError::Solver { t_end, error, done: nothing() }, out));
        }
        o = outputs(&mp, &inp, run.t, &run.y);
    }
    Ok(out)
}

/// Which loop runs a [`Spec`]: [`grid_run`] (what `simulate` uses), or `c3p_model::simulate`
/// itself (`_model_simulate`, only to test that both give the same bits).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    Lean,
    Model,
}

pub(super) fn run_grid(
    engine: Engine,
    mp: &ModelParams,
    grid: &Grid,
    drive: impl FnMut(f64, &Outputs) -> InputSet,
) -> Result<Samples, Stop> {
    match engine {
        Engine::Lean => grid_run(mp, grid, drive),
        Engine::Model => simulate(mp, grid, drive).map(|tr| Samples::of_trajectory(&tr)).map_err(|e| {
            let partial = match &e {
                SimError::Solver { done, .. } | SimError::NonFinite { done, .. } => {
                    Some(Box::new(Samples::of_trajectory(done)))
                }
                _ => None,
            };
            Stop { reason: e.to_string(), partial }
        }),
    }
}

/// The slip model's run (`c3p_model::slip::simulate`, Rodas4) as [`Samples`].
pub(super) fn slip_run(
    sp: &SlipParams,
    grid: &Grid,
    drive: impl FnMut(f64, &SlipOutputs) -> InputSet,
) -> Result<Samples, Stop> {
    slip::simulate(sp, grid, drive).map(|tr| Samples::of_slip(&tr)).map_err(|e| {
        let partial = match &e {
            SimError::Solver { done, .. } | SimError::NonFinite { done, .. } => Some(Box::new(Samples::of_slip(done))),
            _ => None,
        };
        Stop { reason: e.to_string(), partial }
    })
}

/// The bench's floor of a run: seconds (best of `repeats`) and right-hand-side evaluations of
/// only the integration of `spec` over its grid, `advance` from point to point as C3P.fmu's
/// doStep runs it, with the inputs set once at the start and no outputs, no samples, no Python.
/// Any run on this grid costs at least this, whatever drives it (fmpy or `simulate`). Only for
/// constant inputs; the integration is checked to be the one `simulate` makes (its counts).
pub fn integration_seconds(spec: &Spec, repeats: usize) -> Result<(f64, u64), String> {
    let Spec { mp, grid, drive, contact, .. } = spec;
    if contact.is_some() {
        return Err("the integration floor is the no-slip model's".into());
    }
    let Drive::Constant(set) = drive else {
        return Err("the integration floor needs constant inputs (no callable)".into());
    };
    let mut mp = *mp;
    mp.refresh();
    mp.validate()?;
    let once = || -> Result<Stats, String> {
        let mut inp = Inputs::new(grid.t_start);
        let mut run = Integration::start(&mp, grid.t_start);
        let mut stats = Stats::default();
        if *set != InputSet::default() {
            set.apply(&mut inp, run.t);
        }
        for k in 0..grid.steps() {
            let t_end = grid.at(k + 1);
            advance(&mp, &inp, &mut run, t_end, &mut stats)
                .map_err(|e| format!("the step to t = {t_end:?} s failed: {e}"))?;
        }
        std::hint::black_box(&run);
        Ok(stats)
    };
    let mut best = f64::INFINITY;
    let mut evaluations = 0;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let stats = once()?;
        best = best.min(t0.elapsed().as_secs_f64());
        evaluations = stats.evaluations;
    }
    Ok((best, evaluations))
}
