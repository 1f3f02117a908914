//! Real-time factor of the fig9p scenario (c3p-model.md §7) run natively through
//! `c3p_model::simulate` (generated dynamics, sensed forward kinematics, PI loop with
//! anti-windup, DLS inverse, Dormand–Prince with the FMU's default tolerances): exactly what
//! `fmi2DoStep` runs, without the FMI layer.

use crate::util::Ctx;
use c3p_model::solver::Stats;
use c3p_model::{Grid, InputSet, ModelParams, Outputs, Sampling, Schedule};
use std::time::Instant;

pub struct NativeRun {
    /// Scenario time / wall time, integrating the whole scenario in one go.
    pub rtf: f64,
    /// The same with a communication point every 1 ms (as the fmpy run), for comparison.
    pub rtf_1ms: f64,
    /// The same 1 ms output grid sampled from DOPRI5's continuous extension
    /// (`simulate_scheduled`, `Sampling::Dense`: the solver stops at the end only).
    pub rtf_dense_1ms: f64,
    /// Wall milliseconds of the 1 ms grid, landing and dense (all outputs at every sample).
    pub ms_1ms: f64,
    pub ms_dense_1ms: f64,
    /// Accepted steps of the landing and the dense 1 ms runs.
    pub steps_1ms: u64,
    pub steps_dense_1ms: u64,
    /// Accepted solver steps of the one-go run.
    pub steps: u64,
    /// Right-hand-side evaluations of the one-go run.
    pub evaluations: u64,
    /// Final steering angles (deg), a sanity check that the run is fig9p (flips to ≈ -45°).
    pub final_theta_s_deg: Vec<f64>,
}

fn fig9p() -> ModelParams {
    let mut mp = ModelParams { mode: 1, ..ModelParams::default() };
    let deg = std::f64::consts::PI / 180.0;
    let ts0 = [135.0, 135.5, 134.5];
    for (i, t) in mp.theta_s_0.iter_mut().enumerate() {
        *t = ts0[i % 3] * deg;
    }
    mp
}

/// Simulates `stop_time` seconds with communication points every `comm` seconds through
/// `c3p_model::simulate` (the FMU's communication step); returns (wall s, stats, final state's
/// steering angles in deg).
fn simulate(stop_time: f64, comm: f64) -> Result<(f64, Stats, Vec<f64>), String> {
    let mp = fig9p();
    let grid = Grid::new(0.0, stop_time, comm).map_err(|e| e.to_string())?;
    let step = |t: f64, _: &Outputs| {
        if t == 0.0 {
            InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..InputSet::default() }
        } else {
            InputSet::default()
        }
    };
    let t0 = Instant::now();
    let run = c3p_model::simulate(&mp, &grid, step).map_err(|e| format!("fig9p: {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    let last = run.outputs.last().ok_or("no samples")?;
    Ok((wall, run.stats, last.theta_s.iter().map(|a| a.to_degrees()).collect()))
}

/// As [`simulate`], the grid sampled from the continuous extension.
fn simulate_dense(stop_time: f64, comm: f64) -> Result<(f64, Stats), String> {
    let mp = fig9p();
    let grid = Grid::new(0.0, stop_time, comm).map_err(|e| e.to_string())?;
    let step = Schedule::constant(InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..InputSet::default() });
    let t0 = Instant::now();
    let run = c3p_model::simulate_scheduled(&mp, &grid, &step, Sampling::Dense).map_err(|e| format!("fig9p: {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(&run);
    Ok((wall, run.stats))
}

/// Best of `runs` for each of the ways of running the scenario.
pub fn fig9p_rtf(ctx: &mut Ctx, stop_time: f64, runs: usize) -> Option<NativeRun> {
    let mut best = f64::INFINITY;
    let mut best_1ms = f64::INFINITY;
    let mut best_dense = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs.max(1) {
        let all = simulate(stop_time, stop_time)
            .and_then(|a| simulate(stop_time, 1e-3).map(|b| (a, b)))
            .and_then(|ab| simulate_dense(stop_time, 1e-3).map(|c| (ab, c)));
        match all {
            Ok((((w, stats, ts), (w1, stats1, _)), (wd, statsd))) => {
                best = best.min(w);
                best_1ms = best_1ms.min(w1);
                best_dense = best_dense.min(wd);
                out = Some((stats, ts, stats1.accepted, statsd.accepted));
            }
            Err(e) => {
                ctx.fail(format!("native_rtf: the native fig9p run: {e}"));
                return None;
            }
        }
    }
    let (stats, ts, steps_1ms, steps_dense_1ms) = out?;
    Some(NativeRun {
        rtf: stop_time / best,
        rtf_1ms: stop_time / best_1ms,
        rtf_dense_1ms: stop_time / best_dense,
        ms_1ms: best_1ms * 1e3,
        ms_dense_1ms: best_dense * 1e3,
        steps_1ms,
        steps_dense_1ms,
        steps: stats.accepted,
        evaluations: stats.evaluations,
        final_theta_s_deg: ts,
    })
}
