//! The slip model (c3p-model.md §11): op counts and ns of the generated unconstrained `rhs` and
//! `rhs_jacobian`, and fig9p (8 s, 10 ms communication steps as a Co-Simulation master takes
//! them) with the stiff Rodas4 on the exact Jacobian against DOPRI5 on the same model at the same
//! tolerance, DOPRI5 stopped after a wall-time budget (how far it got is the figure).

use crate::harness::{self, Plan};
use crate::util::Ctx;
use c3p_generated::c3p_slip::unconstrained;
use c3p_generated::c3p_slip::N_Q;
use c3p_model::slip::{self, SlipParams, NS};
use c3p_model::solver::{self, Stats};
use c3p_model::{Grid, InputSet, Inputs, ModelParams};
use std::time::Instant;

pub struct SlipBench {
    pub rhs_ops: usize,
    pub rhs_jacobian_ops: usize,
    pub rhs_ns: f64,
    pub rhs_jacobian_ns: f64,
    /// fig9p, Rodas4: wall s, real-time factor, stats.
    pub rodas_wall_s: f64,
    pub rodas_rtf: f64,
    pub rodas: Stats,
    /// fig9p, DOPRI5 on the same model: how far it got (s of 8) in the budget, and its stats.
    pub dopri_reached_s: f64,
    pub dopri_wall_s: f64,
    pub dopri: Stats,
    /// Right-hand-side evaluations per simulated second, DOPRI5 over Rodas4.
    pub evaluations_ratio: f64,
    /// One communication step at the stiffest accepted settings (issue 29): wall time per
    /// attempted internal step (µs), the attempts it took, and the doStep at the default
    /// `max_internal_steps` (s; measured in full runs, estimated from the per-step time in smoke
    /// runs).
    pub stiffest_step_us: f64,
    pub stiffest_attempts: u64,
    pub stiffest_default_do_step_s: f64,
}

/// A doStep of 1 s from a rolling start in mode 1 at `v_c` = 1e-9, `max_step` = 1e-9 and the
/// tightest tolerances the FMU accepts, limited to `limit` attempts (as `max_internal_steps`):
/// (wall s, attempts). It must stop on the limit.
fn stiffest_do_step(limit: i32) -> Result<(f64, u64), String> {
    let mut sp = fig9p();
    sp.v_c = 1e-9;
    sp.base.v_0 = [0.5, 0.0, 0.0];
    (sp.base.max_step, sp.base.rel_tol, sp.base.abs_tol, sp.base.max_internal_steps) = (1e-9, 1e-15, 1e-20, limit);
    sp.base.refresh();
    let pp = sp.prepare();
    let mut inp = Inputs::new(0.0);
    step_input(0.0).apply(&mut inp, 0.0);
    let mut run = slip::step::Integration { t: 0.0, y: sp.initial_state(), h: 0.0 };
    let mut stats = Stats::default();
    let t0 = Instant::now();
    let r = slip::step::advance(&sp, &pp, &inp, &mut run, 1.0, &mut stats);
    let wall = t0.elapsed().as_secs_f64();
    match r {
        Err(solver::SolverError::TooManySteps { .. }) => Ok((wall, stats.accepted + stats.rejected)),
        other => Err(format!("the stiffest doStep did not stop on max_internal_steps = {limit}: {other:?}")),
    }
}

const FIG9P_S: f64 = 8.0;

fn fig9p() -> SlipParams {
    let deg = std::f64::consts::PI / 180.0;
    let base = ModelParams { mode: 1, theta_s_0: [135.0 * deg, 135.5 * deg, 134.5 * deg], ..ModelParams::default() };
    SlipParams { base, ..SlipParams::default() }
}

fn step_input(t: f64) -> InputSet {
    if t == 0.0 {
        InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..InputSet::default() }
    } else {
        InputSet::default()
    }
}

/// fig9p through `c3p_model::slip::simulate` (Rodas4).
fn rodas_run() -> Result<(f64, Stats), String> {
    let grid = Grid::new(0.0, FIG9P_S, 0.01).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let run = slip::simulate(&fig9p(), &grid, |t, _| step_input(t)).map_err(|e| format!("fig9p slip: {e}"))?;
    Ok((t0.elapsed().as_secs_f64(), run.stats))
}

/// fig9p on the same model with DOPRI5 and the same grid and settings, until `budget_s` of wall time.
fn dopri_run(budget_s: f64) -> (f64, f64, Stats) {
    let sp = fig9p();
    let pp = sp.prepare();
    let s = c3p_model::step::settings(&sp.base);
    let mut inp = Inputs::new(0.0);
    step_input(0.0).apply(&mut inp, 0.0);
    let (mut t, mut y, mut h) = (0.0, sp.initial_state(), 0.0);
    let mut stats = Stats::default();
    let t0 = Instant::now();
    let f = |tt: f64, yy: &[f64; NS]| slip::derivative(&sp, &pp, &inp, tt, yy);
    // communication points every 10 ms, the budget checked at each
    let s = solver::Settings { max_steps: 2_000_000, ..s };
    for k in 1..=800 {
        if solver::integrate(f, &s, &mut t, &mut y, k as f64 * 0.01, &mut h, &mut stats).is_err()
            || t0.elapsed().as_secs_f64() > budget_s
        {
            break;
        }
    }
    (t, t0.elapsed().as_secs_f64(), stats)
}

pub fn run(ctx: &mut Ctx, plan: Plan, dopri_budget_s: f64, smoke: bool) -> Option<SlipBench> {
    // the generated functions at spread states of the default robot
    let pp = SlipParams::default().prepare();
    let mut rng = harness::Rng::new(7);
    let states: Vec<([f64; N_Q], [f64; N_Q])> = (0..16)
        .map(|_| (std::array::from_fn(|_| rng.uniform(-3.0, 3.0)), std::array::from_fn(|_| rng.uniform(-2.0, 2.0))))
        .collect();
    let tau = [0.3, -0.2, 0.1];
    let mut t_rhs = harness::timer(states.len(), |i| unconstrained::rhs(&pp, &states[i].0, &states[i].1, &tau)[3]);
    let mut t_jac = harness::timer(states.len(), |i| {
        unconstrained::rhs_jacobian(&pp, &states[i].0, &states[i].1, &tau).1.d_qdd_dq[3][4]
    });
    let reps = harness::time_interleaved(Plan { reps: plan.reps / 4 + 1, ..plan }, &mut [&mut t_rhs, &mut t_jac]);
    let median = |v: &[f64]| harness::quantile(v, 0.5);
    let (rhs_ns, rhs_jacobian_ns) = (median(&reps[0]), median(&reps[1]));
    let (rodas_wall_s, rodas) = match rodas_run() {
        Ok(r) => r,
        Err(e) => {
            ctx.fail(format!("slip_fig9p: {e}"));
            return None;
        }
    };
    let (dopri_reached_s, dopri_wall_s, dopri) = dopri_run(dopri_budget_s);
    if dopri_reached_s <= 0.0 {
        ctx.fail("slip_fig9p: DOPRI5 made no progress on the slip model");
        return None;
    }
    let per_s = |evals: u64, secs: f64| evals as f64 / secs;
    let default_limit = c3p_model::DEFAULT_MAX_INTERNAL_STEPS;
    let stiffest = stiffest_do_step(if smoke { 2_000 } else { default_limit }).map(|(wall, attempts)| {
        let per = wall / attempts as f64;
        (per * 1e6, attempts, if smoke { per * default_limit as f64 } else { wall })
    });
    let (stiffest_step_us, stiffest_attempts, stiffest_default_do_step_s) = match stiffest {
        Ok(r) => r,
        Err(e) => {
            ctx.fail(format!("slip_stiffest_do_step: {e}"));
            return None;
        }
    };
    Some(SlipBench {
        stiffest_step_us,
        stiffest_attempts,
        stiffest_default_do_step_s,
        rhs_ops: unconstrained::RHS_OPS,
        rhs_jacobian_ops: unconstrained::RHS_JACOBIAN_OPS,
        rhs_ns,
        rhs_jacobian_ns,
        rodas_wall_s,
        rodas_rtf: FIG9P_S / rodas_wall_s,
        rodas,
        dopri_reached_s,
        dopri_wall_s,
        dopri,
        evaluations_ratio: per_s(dopri.evaluations, dopri_reached_s) / per_s(rodas.evaluations, FIG9P_S),
    })
}

impl SlipBench {
    pub fn to_json(&self) -> serde_json::Value {
        let st = |s: &Stats| serde_json::json!({ "accepted": s.accepted, "rejected": s.rejected, "evaluations": s.evaluations, "jacobians": s.jacobians });
        serde_json::json!({
            "rhs_ops": self.rhs_ops,
            "rhs_jacobian_ops": self.rhs_jacobian_ops,
            "rhs_ns": self.rhs_ns,
            "rhs_jacobian_ns": self.rhs_jacobian_ns,
            "fig9p_s": FIG9P_S,
            "rodas_wall_s": self.rodas_wall_s,
            "rodas_rtf": self.rodas_rtf,
            "rodas": st(&self.rodas),
            "dopri_reached_s": self.dopri_reached_s,
            "dopri_wall_s": self.dopri_wall_s,
            "dopri": st(&self.dopri),
            "evaluations_per_s_ratio_dopri_over_rodas": self.evaluations_ratio,
            "stiffest_step_us": self.stiffest_step_us,
            "stiffest_attempts": self.stiffest_attempts,
            "stiffest_default_do_step_s": self.stiffest_default_do_step_s,
            "stiffest_max_do_step_s": self.stiffest_step_us * 1e-6 * c3p_model::MAX_INTERNAL_STEPS_RANGE.1 as f64,
        })
    }
}
