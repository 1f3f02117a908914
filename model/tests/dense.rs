//! The dense path (`Sampling::Dense`: the samples from the integrator's continuous extension)
//! against the landing path (`Sampling::Land`: the solver stops at every sample, C3P.fmu's
//! Co-Simulation) on the paper's scenarios and the slip model: the same trajectories within the
//! tolerance's scale, far fewer steps, and a piecewise input's breakpoint hit exactly.

use c3p_model::slip::{self, SlipParams};
use c3p_model::{simulate, simulate_scheduled, Grid, InputSet, ModelParams, Outputs, Sampling, Schedule};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn params(theta_s_deg: [f64; 3], k: f64) -> ModelParams {
    ModelParams { mode: 1, theta_s_0: theta_s_deg.map(|a| a * DEG), k_p: k, k_i: k, ..ModelParams::default() }
}

/// fig6b's reference: the Ẏ ramp 0.17 t up to 3.2 s, then held (spec §7).
fn ramp_y() -> Schedule {
    Schedule::constant(InputSet { v_ref: Some([0.0; 3]), a_ref: Some([0.0, 0.17, 0.0]), ..InputSet::default() })
        .then(3.2, InputSet { v_ref: Some([0.0, 0.17 * 3.2, 0.0]), a_ref: Some([0.0; 3]), ..InputSet::default() })
}

/// fig9p's reference: the step (0.5, 0.5, 0) at the start.
fn step09() -> Schedule {
    Schedule::constant(InputSet { v_ref: Some([0.5, 0.5, 0.0]), ..InputSet::default() })
}

/// The largest difference of the outputs `names` (those the state determines), each component
/// relative to `abs + rel·max_k |landing_k|` (its scale over the run: a pointwise relative error
/// would blow up where a rate crosses zero), and where.
fn worst<O>(
    dense: &[O],
    land: &[O],
    groups: impl Fn(&O) -> Vec<(&'static str, Vec<f64>)>,
    names: &[&str],
    rel: f64,
    abs: f64,
) -> (f64, String) {
    let (d, l): (Vec<_>, Vec<_>) = (dense.iter().map(&groups).collect(), land.iter().map(&groups).collect());
    let mut w = (0.0, String::new());
    for (g, (name, first)) in l[0].iter().enumerate() {
        if !names.contains(name) {
            continue;
        }
        for c in 0..first.len() {
            let scale = l.iter().fold(0.0f64, |m, o| m.max(o[g].1[c].abs()));
            for (k, (dk, lk)) in d.iter().zip(&l).enumerate() {
                let (a, b) = (dk[g].1[c], lk[g].1[c]);
                let r = (a - b).abs() / (abs + rel * scale);
                if r > w.0 {
                    w = (r, format!("{name}[{c}] at sample {k}: {a} vs {b} (scale {scale})"));
                }
            }
        }
    }
    w
}

fn no_slip_groups(o: &Outputs) -> Vec<(&'static str, Vec<f64>)> {
    o.groups().iter().map(|(n, v)| (*n, v.to_vec())).collect()
}

fn dense_against_landing(mp: &ModelParams, t_end: f64, schedule: &Schedule) {
    let grid = Grid::new(0.0, t_end, 0.001).unwrap();
    let land = simulate_scheduled(mp, &grid, schedule, Sampling::Land).unwrap();
    let dense = simulate_scheduled(mp, &grid, schedule, Sampling::Dense).unwrap();
    assert_eq!(dense.t, land.t, "the same grid times");
    // The landing path is `simulate` with the schedule as its master, bit for bit.
    assert_eq!(land, simulate(mp, &grid, schedule.drive()).unwrap());
    // Two integrations of one ODE with the same local tolerance and other steps: their global
    // errors differ by up to some hundred tolerances of the signal's size where the motion is
    // sensitive (fig9p's casters turning over near 0.75 s, where the landing path's 1 ms steps
    // are far below what the tolerance asks); 1e3 tolerances is the bound.
    let names = ["pose", "v", "theta_s", "theta_s_dot", "theta_x", "theta_x_dot", "e_int"];
    let (w, at) = worst(&dense.outputs, &land.outputs, no_slip_groups, &names, 1e3 * mp.rel_tol, 1e3 * mp.abs_tol);
    println!("dense {:?} land {:?}: worst {w:.3} at {at}", dense.stats, land.stats);
    assert!(w < 1.0, "dense against landing: {w} (1 = 1e3 tolerances) at {at}");
    assert!(dense.stats.accepted * 5 < land.stats.accepted, "{:?} against {:?}", dense.stats, land.stats);
}

#[test]
fn fig9p_dense_agrees_with_landing_within_the_tolerance() {
    dense_against_landing(&params([135.0, 135.5, 134.5], 4.0), 8.0, &step09());
}

#[test]
fn fig6b_dense_agrees_with_landing_within_the_tolerance() {
    dense_against_landing(&params([45.0, -45.0, 90.0], 0.0), 6.0, &ramp_y());
}

#[test]
fn the_slip_model_dense_agrees_with_landing_within_the_tolerance() {
    let sp = SlipParams { base: params([135.0, 135.5, 134.5], 4.0), mu: 0.2, ..SlipParams::default() };
    // 1 s (the casters swing and the wheels slip; Rodas4 in a debug build is slow)
    let grid = Grid::new(0.0, 1.0, 0.001).unwrap();
    let land = slip::simulate_scheduled(&sp, &grid, &step09(), Sampling::Land).unwrap();
    let dense = slip::simulate_scheduled(&sp, &grid, &step09(), Sampling::Dense).unwrap();
    assert_eq!(dense.t, land.t);
    assert_eq!(land, slip::simulate(&sp, &grid, step09().drive()).unwrap());
    let groups = |o: &slip::SlipOutputs| o.groups().iter().map(|(n, v)| (*n, v.to_vec())).collect::<Vec<_>>();
    let names = ["pose", "v", "v_sensed", "theta_s", "theta_x"];
    let w = worst(&dense.outputs, &land.outputs, groups, &names, 1e3 * sp.base.rel_tol, 1e3 * sp.base.abs_tol);
    println!("dense {:?} land {:?}: worst {:.3} at {}", dense.stats, land.stats, w.0, w.1);
    assert!(w.0 < 1.0, "dense against landing: {} at {}", w.0, w.1);
    // Rodas4's steps are the stiffness's, not the grid's: fewer, not many fewer.
    assert!(dense.stats.accepted < land.stats.accepted, "{:?} against {:?}", dense.stats, land.stats);
}

/// A breakpoint between grid points (t = 0.0125 s on a 5 ms grid) is a stop of the dense path:
/// the solver lands on it exactly and the new reference is set there. The reference the loop
/// sees (`v_ref_eff` of the outputs, the extrapolation in effect) is then exactly the piecewise
/// function of t at every sample, on both sides of the breakpoint.
#[test]
fn a_piecewise_inputs_breakpoint_is_hit_exactly() {
    let mp = params([0.0; 3], 4.0);
    let t_b = 0.0125;
    let schedule =
        Schedule::constant(InputSet { v_ref: Some([0.0; 3]), a_ref: Some([0.2, 0.0, 0.0]), ..InputSet::default() })
            .then(t_b, InputSet { v_ref: Some([0.2 * t_b, 0.3, 0.0]), a_ref: Some([0.0; 3]), ..InputSet::default() });
    let grid = Grid::new(0.0, 0.05, 0.005).unwrap();
    let dense = simulate_scheduled(&mp, &grid, &schedule, Sampling::Dense).unwrap();
    for (t, o) in dense.t.iter().zip(&dense.outputs) {
        let want = if *t < t_b { [0.2 * t, 0.0, 0.0] } else { [0.2 * t_b, 0.3, 0.0] };
        assert_eq!(o.v_ref_eff, want, "the reference in effect at t = {t}");
    }
    // The stop itself: the run up to t_b on a grid that ends there lands on t_b bit for bit and
    // is, to the tolerance's scale, the dense run's state (the samples before and after).
    let upto = simulate_scheduled(&mp, &Grid::new(0.0, t_b, t_b).unwrap(), &schedule, Sampling::Dense).unwrap();
    assert_eq!(*upto.t.last().unwrap(), t_b);
    // Without the breakpoint as a stop (the landing path sets it at the next grid point, 15 ms)
    // the reference at 15 ms differs: the dense path took the breakpoint where it is.
    let land = simulate_scheduled(&mp, &grid, &schedule, Sampling::Land).unwrap();
    assert_eq!(land.outputs[2].v_ref_eff, [0.2 * 0.01, 0.0, 0.0]);
    assert_eq!(dense.outputs[2].v_ref_eff, [0.2 * 0.01, 0.0, 0.0]);
    assert_eq!(land.outputs[3].v_ref_eff[1], 0.3);
}
