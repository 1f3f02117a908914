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

pub fn run(ctx: &mut Ctx, plan: Plan, dopri_budget_s: f64) -> Option<SlipBench> {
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
    Some(SlipBench {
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
        })
    }
}
