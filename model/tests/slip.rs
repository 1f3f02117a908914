//! The slip model on the runtime (c3p-model.md §11) against what does not come from it: the
//! sympy reference's mode-1 derivatives and Jacobian (`tests/data/slip_reference.json`, the loop
//! on the eq. (5) velocity, with the axes loop, the limit and the anti-windup acting), the
//! limit `v_c → 0` towards the no-slip model (fig6b: the difference halves with `v_c`), the
//! energy balance `T(t) − T(0) = ∫ (P_drive − P_diss − P_slip)` along a sliding run, and the
//! start of §11 (rolling: no slip, no residual).

use c3p_generated::{N_CASTERS as N, N_Q};
use c3p_model::slip::{self, SlipParams, NS};
use c3p_model::{simulate, Grid, InputSet, Inputs, ModelParams};

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(xs) => xs.iter().flat_map(numbers).collect(),
        x => vec![x.as_f64().expect("a number")],
    }
}

fn loop_case(case: &serde_json::Value) -> (SlipParams, Inputs, [f64; NS]) {
    let names = c3p_generated::PARAMS.map(|p| case["params"][p.name].as_f64().expect(p.name));
    let x = |key: &str| case[key].as_f64().expect(key);
    let three = |key: &str| -> [f64; 3] { numbers(&case[key]).try_into().expect("3") };
    let base = ModelParams {
        phys: c3p_generated::Params::from_array(names),
        mode: 1,
        k_p: x("K_p"),
        k_i: x("K_i"),
        lambda2: x("lambda2"),
        k_ax: x("k_ax"),
        tau_max: x("tau_max"),
        e_int_max: three("e_int_max"),
        ..ModelParams::default()
    };
    let sp =
        SlipParams { base, mu: case["params"]["mu"].as_f64().unwrap(), v_c: case["params"]["v_c"].as_f64().unwrap() };
    let inp = Inputs { v_ref: three("v_ref"), a_ref: three("a_ref"), ..Inputs::new(0.0) };
    (sp, inp, numbers(&case["y"]).try_into().expect("NS values"))
}

#[test]
fn the_loop_on_the_sensed_velocity_is_the_sympy_references() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/slip_reference.json");
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).expect("the file")).unwrap();
    let cases = data["loop_cases"].as_array().expect("loop_cases");
    assert!(cases.len() >= 4);
    for (k, case) in cases.iter().enumerate() {
        let (sp, inp, y) = loop_case(case);
        let pp = sp.prepare();
        let ev = slip::evaluate(&sp, &pp, &inp, 0.0, &y);
        if k == 3 {
            assert!(ev.limit.any() && ev.windup.clamped[0], "case 3 has the limit and the anti-windup acting");
        }
        let dy = slip::derivative(&sp, &pp, &inp, 0.0, &y);
        let j = slip::jacobian_with_inputs(&sp, &pp, &inp, 0.0, &y);
        assert_eq!((j.d_dy, j.d_dt), slip::jacobian(&sp, &pp, &inp, 0.0, &y));
        let jac = j.d_dy;
        // the reference's columns (v_ref, a_ref: the inputs after τ)
        let d_dref: Vec<f64> = j.d_du.iter().flat_map(|row| row[N..].to_vec()).collect();
        let agree = |name: &str, ours: &[f64], theirs: &[f64], tol: f64| {
            let scale = theirs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = ours.iter().zip(theirs).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
            assert!(err <= tol, "case {k}: {name} differs from the sympy reference by {err:e} of its size");
        };
        agree("dy/dt", &dy, &numbers(&case["dy"]), 1e-11);
        agree("∂ẏ/∂y", jac.as_flattened(), &numbers(&case["d_dy_dy"]), 1e-9);
        agree("∂ẏ/∂(v_ref, a_ref)", &d_dref, &numbers(&case["d_dy_dref"]), 1e-9);
    }
}

/// `∂ẏ/∂t` (the reference's ramp) against a central difference in time.
#[test]
fn the_time_column_is_that_of_the_ramp() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/slip_reference.json");
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for case in data["loop_cases"].as_array().unwrap().iter().take(3) {
        let (sp, inp, y) = loop_case(case);
        let pp = sp.prepare();
        let (_, dt) = slip::jacobian(&sp, &pp, &inp, 0.3, &y);
        let h = 1e-5;
        let (a, b) = (slip::derivative(&sp, &pp, &inp, 0.3 + h, &y), slip::derivative(&sp, &pp, &inp, 0.3 - h, &y));
        for k in 0..NS {
            let fd = (a[k] - b[k]) / (2.0 * h);
            assert!((dt[k] - fd).abs() <= 1e-6 * (1.0 + fd.abs()), "∂ẏ{k}/∂t {} vs {fd}", dt[k]);
        }
    }
}

fn fig6b() -> ModelParams {
    let deg = std::f64::consts::PI / 180.0;
    ModelParams {
        mode: 1,
        k_p: 0.0,
        k_i: 0.0,
        theta_s_0: [45.0 * deg, -45.0 * deg, 90.0 * deg],
        rel_tol: 1e-10,
        abs_tol: 1e-12,
        ..ModelParams::default()
    }
}

fn ramp(t: f64) -> InputSet {
    if t == 0.0 {
        InputSet { v_ref: Some([0.0; 3]), a_ref: Some([0.0, 0.17, 0.0]), ..InputSet::default() }
    } else {
        InputSet::default()
    }
}

/// §11, Limit: with μ large enough for the forces the rolling needs, fig6b tends to the no-slip
/// model as `v_c` shrinks, the difference about in proportion to `v_c`.
#[test]
fn fig6b_tends_to_the_no_slip_model_as_v_c_shrinks() {
    let grid = Grid::new(0.0, 0.5, 0.01).unwrap();
    let no_slip = simulate(&fig6b(), &grid, |t, _| ramp(t)).unwrap();
    let mut diffs = Vec::new();
    for v_c in [1e-3, 5e-4, 2.5e-4] {
        let sp = SlipParams { base: fig6b(), v_c, ..SlipParams::default() };
        let run = slip::simulate(&sp, &grid, |t, _| ramp(t)).unwrap();
        let (mut d_theta, mut d_v) = (0.0f64, 0.0f64);
        for (a, b) in run.outputs.iter().zip(&no_slip.outputs) {
            for i in 0..N {
                d_theta = d_theta.max((a.theta_s[i] - b.theta_s[i]).abs());
            }
            for k in 0..3 {
                d_v = d_v.max((a.v[k] - b.v[k]).abs());
            }
        }
        diffs.push((v_c, d_theta, d_v));
    }
    eprintln!("v_c, max |Δθs| (rad), max |Δṗ|: {diffs:?}");
    for w in diffs.windows(2) {
        let (r_theta, r_v) = (w[0].1 / w[1].1, w[0].2 / w[1].2);
        assert!(
            (1.8..2.2).contains(&r_theta) && (1.8..2.2).contains(&r_v),
            "halving v_c: ratios {r_theta}, {r_v} ({diffs:?})"
        );
    }
    assert!(diffs[2].1 < 1e-4, "{diffs:?}");
}

/// `T(t) − T(0) = ∫ (P_drive − P_diss − P_slip) dt` while the wheels slide the whole run: torque
/// mode on a slippery floor (μ = 0.1) with torques beyond what it holds, the §10 friction and a
/// payload offset on (Simpson's rule on a 1 ms grid; the powers are smooth while nothing sticks).
#[test]
fn the_energy_balance_holds_while_the_wheels_slide() {
    let mut base = ModelParams { v_0: [0.1, -0.2, 0.3], ..ModelParams::default() };
    let phys = &mut base.phys;
    (phys.b_s, phys.f_s, phys.b_x, phys.f_x, phys.c_rr, phys.x_g) = (0.01, 0.02, 0.005, 0.01, 0.01, 0.05);
    let sp = SlipParams { base, mu: 0.1, ..SlipParams::default() };
    let grid = Grid::new(0.0, 1.0, 0.001).unwrap();
    let torques = |t: f64, _: &_| {
        if t == 0.0 {
            InputSet { tau: Some([0.8, -0.5, 0.6]), ..InputSet::default() }
        } else {
            InputSet::default()
        }
    };
    let run = slip::simulate(&sp, &grid, torques).unwrap();
    let o = &run.outputs;
    let net: Vec<f64> = o.iter().map(|o| o.power_drive - o.power_dissipated - o.power_slip).collect();
    let n = net.len() - 1;
    assert_eq!(n % 2, 0);
    let simpson = |f: &dyn Fn(usize) -> f64| {
        (0..n / 2).map(|j| (f(2 * j) + 4.0 * f(2 * j + 1) + f(2 * j + 2)) * grid.dt / 3.0).sum::<f64>()
    };
    let work = simpson(&|i| net[i]);
    let slip_work = simpson(&|i| o[i].power_slip);
    let d_t = o[n].kinetic_energy - o[0].kinetic_energy;
    let min_indicator = o[1..].iter().map(|o| o.slip_indicator).fold(f64::INFINITY, f64::min);
    eprintln!("ΔT = {d_t} J, ∫net = {work} J, slip work {slip_work} J, smallest slip indicator after t = 0: {min_indicator} rad/s, {:?}", run.stats);
    assert!(min_indicator > 0.1 && slip_work > 0.1, "the wheels slide throughout");
    assert!((d_t - work).abs() < 1e-6 * (d_t.abs() + slip_work), "ΔT {d_t} vs {work}");
}

#[test]
fn the_start_rolls_without_slip() {
    let sp = SlipParams { base: ModelParams { v_0: [0.2, -0.3, 0.4], ..fig6b() }, ..SlipParams::default() };
    let y = sp.initial_state();
    let o = slip::outputs(&sp, &sp.prepare(), &Inputs::new(0.0), 0.0, &y);
    assert!(o.slip_indicator < 1e-12 && o.power_slip < 1e-12, "{o:?}");
    for i in 0..N {
        assert!(o.slip_long[i].abs() < 1e-12 && o.slip_lat[i].abs() < 1e-12);
    }
    assert_eq!(o.v, [0.2, -0.3, 0.4]);
    assert!(o.v_sensed.iter().zip(&o.v).all(|(a, b)| (a - b).abs() < 1e-12));
    let _ = N_Q;
}

/// `linearize` against central differences of `derivative` and of `outputs` (the knowns one by
/// one: every state, the torques, the reference), both modes, §10 friction and the axes loop on.
#[test]
fn the_linearization_is_that_of_the_derivative_and_the_outputs() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/slip_reference.json");
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for (k, case) in data["loop_cases"].as_array().unwrap().iter().take(3).enumerate() {
        for mode in [0, 1] {
            let (mut sp, mut inp, y) = loop_case(case);
            sp.base.mode = mode;
            inp.tau = [0.3, -0.2, 0.25];
            let t = 0.4;
            inp.t_set = [t; 3];
            let pp = sp.prepare();
            let lin = slip::linearize(&sp, &pp, &inp, t, &y);
            let flat = |inp: &Inputs, y: &[f64; NS]| -> Vec<f64> {
                let o = slip::outputs(&sp, &pp, inp, t, y);
                let mut v: Vec<f64> = o.groups().iter().flat_map(|(_, v)| v.iter().copied()).collect();
                v.extend(slip::derivative(&sp, &pp, inp, t, y));
                v
            };
            let n_out = lin.c.len();
            for col in 0..NS + slip::N_INPUTS {
                let h = 1e-6 * if col < NS { 1.0 + y[col].abs() } else { 1.0 };
                let at = |e: f64| {
                    let (mut yy, mut ii) = (y, inp);
                    match col {
                        c if c < NS => yy[c] += e,
                        c if c < NS + N => ii.tau[c - NS] += e,
                        c if c < NS + N + 3 => ii.v_ref[c - NS - N] += e,
                        c => ii.a_ref[c - NS - N - 3] += e,
                    }
                    flat(&ii, &yy)
                };
                let (plus, minus) = (at(h), at(-h));
                for r in 0..plus.len() {
                    let fd = (plus[r] - minus[r]) / (2.0 * h);
                    let exact = match (r < n_out, col < NS) {
                        (true, true) => lin.c[r][col],
                        (true, false) => lin.d[r][col - NS],
                        (false, true) => lin.a[r - n_out][col],
                        (false, false) => lin.b[r - n_out][col - NS],
                    };
                    let scale = 1.0 + fd.abs().max(exact.abs());
                    assert!(
                        (exact - fd).abs() <= 2e-5 * scale,
                        "case {k}, mode {mode}: row {r} col {col}: {exact} vs {fd}"
                    );
                }
            }
        }
    }
}
