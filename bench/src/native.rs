//! Real-time factor of the fig9p scenario (c3p-model.md §7) run natively through
//! `c3p_model::simulate` (generated dynamics, sensed forward kinematics, PI loop with
//! anti-windup, DLS inverse, Dormand–Prince with the FMU's default tolerances): exactly what
//! `fmi2DoStep` runs, without the FMI layer.

use crate::util::Ctx;
use c3p_model::solver::Stats;
use c3p_model::{Grid, InputSet, ModelParams, Outputs};
use std::time::Instant;

pub struct NativeRun {
    /// Scenario time / wall time, integrating the whole scenario in one go.
    pub rtf: f64,
    /// The same with a communication point every 1 ms (as the fmpy run), for comparison.
    pub rtf_1ms: f64,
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

/// Best of `runs` for each of the two ways of running the scenario.
pub fn fig9p_rtf(ctx: &mut Ctx, stop_time: f64, runs: usize) -> Option<NativeRun> {
    let mut best = f64::INFINITY;
    let mut best_1ms = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs.max(1) {
        match simulate(stop_time, stop_time).and_then(|a| simulate(stop_time, 1e-3).map(|b| (a, b))) {
            Ok(((w, stats, ts), (w1, _, _))) => {
                best = best.min(w);
                best_1ms = best_1ms.min(w1);
                out = Some((stats, ts));
            }
            Err(e) => {
                ctx.fail(format!("native_rtf: the native fig9p run: {e}"));
                return None;
            }
        }
    }
    let (stats, ts) = out?;
    Some(NativeRun {
        rtf: stop_time / best,
        rtf_1ms: stop_time / best_1ms,
        steps: stats.accepted,
        evaluations: stats.evaluations,
        final_theta_s_deg: ts,
    })
}
