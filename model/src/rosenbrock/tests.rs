//! The tests of Rodas4: its tableau's order conditions, the observed order, stiff problems with
//! known solutions, L-stability, and the failure cases of the contract.

use super::*;
use crate::solver;
use std::array::from_fn;

fn settings(rel: f64, abs: f64) -> Settings {
    Settings { rel_tol: rel, abs_tol: abs, max_step: 1.0, max_steps: 1_000_000 }
}

/// Every step accepted, of size `h`: huge tolerances, `max_step` sets h.
fn fixed(h: f64) -> Settings {
    Settings { rel_tol: 1e6, abs_tol: 1e6, max_step: h, max_steps: 1 << 30 }
}

type Jac<const D: usize> = ([[f64; D]; D], [f64; D]);

/// Harmonic oscillator y'' = -y, exact solution (cos t, -sin t).
fn osc(_t: f64, y: &[f64; 2]) -> [f64; 2] {
    [y[1], -y[0]]
}
fn osc_jac(_t: f64, _y: &[f64; 2]) -> Jac<2> {
    ([[0.0, 1.0], [-1.0, 0.0]], [0.0; 2])
}

/// y' = -2 t y, y = exp(-t²): non-autonomous, so ∂f/∂t enters.
fn gauss(t: f64, y: &[f64; 1]) -> [f64; 1] {
    [-2.0 * t * y[0]]
}
fn gauss_jac(t: f64, y: &[f64; 1]) -> Jac<1> {
    ([[-2.0 * t]], [-2.0 * y[0]])
}

/// y' = y (1 - y), y = 1/(1 + e^-t) from y(0) = 1/2: nonlinear.
fn logistic(_t: f64, y: &[f64; 1]) -> [f64; 1] {
    [y[0] * (1.0 - y[0])]
}
fn logistic_jac(_t: f64, y: &[f64; 1]) -> Jac<1> {
    ([[1.0 - 2.0 * y[0]]], [0.0])
}

/// Prothero–Robinson y' = λ (y - sin t) + cos t, y = sin t from y(0) = 0.
const LAMBDA: f64 = -1e6;
fn prothero_robinson(t: f64, y: &[f64; 1]) -> [f64; 1] {
    [LAMBDA * (y[0] - t.sin()) + t.cos()]
}
fn prothero_robinson_jac(t: f64, _y: &[f64; 1]) -> Jac<1> {
    ([[LAMBDA]], [-LAMBDA * t.cos() - t.sin()])
}

/// y' = A y with the eigenvalues -1 (eigenvector (1, 1)) and -1e4 (eigenvector (1, 2)).
const STIFF: [[f64; 2]; 2] = [[1e4 - 2.0, 1.0 - 1e4], [2e4 - 2.0, 1.0 - 2e4]];
fn stiff_linear(_t: f64, y: &[f64; 2]) -> [f64; 2] {
    from_fn(|i| STIFF[i][0] * y[0] + STIFF[i][1] * y[1])
}
fn stiff_linear_jac(_t: f64, _y: &[f64; 2]) -> Jac<2> {
    (STIFF, [0.0; 2])
}
/// From y(0) = (1, 0) = 2 (1, 1) - (1, 2).
fn stiff_linear_exact(t: f64) -> [f64; 2] {
    from_fn(|i| 2.0 * (-t).exp() - (i + 1) as f64 * (-1e4 * t).exp())
}

fn max_abs_diff<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// Error at `t_end` after `n` fixed steps, one call per step.
fn fixed_step_error<const D: usize>(
    f: fn(f64, &[f64; D]) -> [f64; D],
    jac: fn(f64, &[f64; D]) -> Jac<D>,
    (y0, t_end, exact): ([f64; D], f64, [f64; D]),
    n: usize,
) -> f64 {
    let s = fixed(t_end / n as f64);
    let (mut t, mut y, mut h) = (0.0, y0, t_end / n as f64);
    let mut st = Stats::default();
    for k in 1..=n {
        integrate(f, jac, &s, &mut t, &mut y, k as f64 / n as f64 * t_end, &mut h, &mut st).unwrap();
    }
    assert_eq!((st.accepted, st.rejected), (n as u64, 0));
    max_abs_diff(&y, &exact)
}

type M6 = [[f64; 6]; 6];

/// The classical form (Hairer–Wanner II, Sect. IV.7): Γ = (I/γ − C)⁻¹, α = A Γ, b = m Γ with the
/// weights m of the new and m̂ of the embedded solution.
fn classical() -> (M6, M6, [f64; 6], [f64; 6]) {
    let inv_g: M6 = from_fn(|i| from_fn(|j| if j < i { -C[i][j] } else { f64::from(i == j) / GAMMA }));
    let lu = Lu::new(inv_g).unwrap();
    let columns: M6 = from_fn(|j| lu.solve(&from_fn(|i| f64::from(i == j))));
    let g: M6 = from_fn(|i| from_fn(|j| columns[j][i]));
    let a: M6 = from_fn(|i| from_fn(|j| if j < 5 { A[i][j] } else { 0.0 }));
    let alpha: M6 = from_fn(|i| from_fn(|j| (0..6).map(|k| a[i][k] * g[k][j]).sum()));
    let weights = |m: [f64; 6]| from_fn(|j| (0..6).map(|i| m[i] * g[i][j]).sum());
    let m = [A[4][0], A[4][1], A[4][2], A[4][3], 1.0, 1.0];
    let m_hat = [A[4][0], A[4][1], A[4][2], A[4][3], 1.0, 0.0];
    (g, alpha, weights(m), weights(m_hat))
}

/// Residuals of the order conditions up to `order` (Hairer–Wanner II, Table 7.1), with
/// β_ij = α_ij + γ_ij for j < i.
fn order_residuals(g: &M6, alpha: &M6, b: &[f64; 6], order: usize) -> Vec<f64> {
    let beta: M6 = from_fn(|i| from_fn(|j| if j < i { alpha[i][j] + g[i][j] } else { 0.0 }));
    let al: [f64; 6] = from_fn(|i| alpha[i].iter().sum());
    let bp: [f64; 6] = from_fn(|i| beta[i].iter().sum());
    let with = |m: &M6, v: &[f64; 6]| -> [f64; 6] { from_fn(|i| add_scaled(0.0, &m[i], v)) };
    let dot = |u: &[f64; 6], v: &[f64; 6]| add_scaled(0.0, u, v);
    let sq: [f64; 6] = from_fn(|i| al[i] * al[i]);
    let cube: [f64; 6] = from_fn(|i| sq[i] * al[i]);
    let gm = GAMMA;
    let mut r = vec![b.iter().sum::<f64>() - 1.0, dot(b, &bp) - (0.5 - gm)];
    if order >= 3 {
        r.push(dot(b, &sq) - 1.0 / 3.0);
        r.push(dot(b, &with(&beta, &bp)) - (1.0 / 6.0 - gm + gm * gm));
    }
    if order >= 4 {
        let alpha_bp = with(alpha, &bp);
        let ab: [f64; 6] = from_fn(|i| al[i] * alpha_bp[i]);
        r.push(dot(b, &cube) - 0.25);
        r.push(dot(b, &ab) - (1.0 / 8.0 - gm / 3.0));
        r.push(dot(b, &with(&beta, &sq)) - (1.0 / 12.0 - gm / 3.0));
        r.push(dot(b, &with(&beta, &with(&beta, &bp))) - (1.0 / 24.0 - gm / 2.0 + 1.5 * gm * gm - gm * gm * gm));
    }
    r
}

#[test]
fn tableau_is_stiffly_accurate_with_its_stage_times_and_orders_four_and_three() {
    let (g, alpha, b, b_hat) = classical();
    let times = [ALPHA[0], ALPHA[1], ALPHA[2], ALPHA[3], 1.0, 1.0];
    for i in 0..6 {
        let (t, gi) = (alpha[i].iter().sum::<f64>(), g[i].iter().sum::<f64>());
        assert!((t - times[i]).abs() < 1e-14, "stage {i}: α_i {t} vs {}", times[i]);
        assert!((gi - GAMMA_I[i]).abs() < 1e-14, "stage {i}: γ_i {gi} vs {}", GAMMA_I[i]);
    }
    // Stiffly accurate: b_j = α_6j + γ_6j (y_new is the last stage's implicit solution), and
    // the embedded solution is the argument of stage 6.
    for j in 0..6 {
        assert!((alpha[5][j] + g[5][j] - b[j]).abs() < 1e-14, "b_{j}");
        assert!((alpha[5][j] - b_hat[j]).abs() < 1e-14, "b̂_{j}");
    }
    let r4 = order_residuals(&g, &alpha, &b, 4);
    let r3 = order_residuals(&g, &alpha, &b_hat, 3);
    eprintln!("order residuals: new {r4:?}, embedded {r3:?}");
    assert!(r4.iter().chain(&r3).all(|r| r.abs() < 1e-13), "{r4:?} {r3:?}");
    // The embedded solution is not of order 4: the estimate is a real error estimate.
    assert!(order_residuals(&g, &alpha, &b_hat, 4).iter().any(|r| r.abs() > 1e-3));
}

/// Fixed-step errors at h and h/2 on problems with a known solution: their ratio is 2^p for a
/// method of order p. y' = -2ty (∂f/∂t enters) and the logistic equation (nonlinear) at
/// h = 0.05, past the cancellations of coarser steps; the oscillator at h = 0.2 (a linear
/// problem: the error is that of the stability function R(hJ)).
#[test]
fn observed_order_is_four() {
    let order = |f, jac, problem, n| fixed_step_error(f, jac, problem, n) / fixed_step_error(f, jac, problem, 2 * n);
    let gauss_order = order(gauss, gauss_jac, ([1.0], 2.0, [(-4.0f64).exp()]), 40).log2();
    let logistic_order = order(logistic, logistic_jac, ([0.5], 2.0, [1.0 / (1.0 + (-2.0f64).exp())]), 40).log2();
    let osc_order = {
        let problem = ([1.0, 0.0], 2.0, [2f64.cos(), -2f64.sin()]);
        (fixed_step_error(osc, osc_jac, problem, 10) / fixed_step_error(osc, osc_jac, problem, 20)).log2()
    };
    eprintln!("observed order: y' = -2ty {gauss_order}, logistic {logistic_order}, oscillator {osc_order}");
    for order in [gauss_order, logistic_order, osc_order] {
        assert!((3.6..4.6).contains(&order), "observed order {order}");
    }
}

/// λ = -1e6: the contact-like time constant of 1 µs; DOPRI5 is held to |λ h| ≲ 3.3.
#[test]
fn prothero_robinson_takes_few_steps_where_dopri5_takes_millions() {
    let s = settings(1e-6, 1e-8);
    let (mut t, mut y, mut h) = (0.0, [0.0], 0.0);
    let mut st = Stats::default();
    integrate(prothero_robinson, prothero_robinson_jac, &s, &mut t, &mut y, 10.0, &mut h, &mut st).unwrap();
    let err = (y[0] - 10f64.sin()).abs();
    eprintln!("Prothero–Robinson, Rodas4: {st:?}, error {err:e}");
    assert!(err < 1e-5, "error {err}");
    assert!(st.accepted < 50, "{st:?}");
    // One Jacobian per accepted step (none after the landing), one LU per attempt.
    assert_eq!(st.jacobians, st.accepted);
    assert_eq!(st.decompositions, st.accepted + st.rejected);
    assert_eq!(st.evaluations, st.jacobians + 5 * st.decompositions);

    let s = Settings { max_steps: 100_000, ..s };
    let (mut t, mut y, mut h) = (0.0, [0.0], 0.0);
    let mut explicit = Stats::default();
    let r = solver::integrate(prothero_robinson, &s, &mut t, &mut y, 10.0, &mut h, &mut explicit);
    eprintln!("Prothero–Robinson, DOPRI5: {r:?}, {explicit:?}");
    assert!(matches!(r, Err(SolverError::TooManySteps { t, .. }) if t < 1.0), "{r:?}");
    assert!(explicit.evaluations > 100 * st.evaluations);
}

/// y' = A y with eigenvalues -1 and -1e4, the fast mode excited: the transient resolved, then
/// steps of the slow mode's scale (an explicit method would be held to h ≲ 3e-4).
#[test]
fn stiff_linear_system_follows_its_exponential_solution() {
    let s = settings(1e-8, 1e-10);
    let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
    let mut st = Stats::default();
    let mut worst: f64 = 0.0;
    for t_end in [1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0] {
        integrate(stiff_linear, stiff_linear_jac, &s, &mut t, &mut y, t_end, &mut h, &mut st).unwrap();
        worst = worst.max(max_abs_diff(&y, &stiff_linear_exact(t)));
    }
    eprintln!("stiff linear: {st:?}, largest error {worst:e}");
    assert!(worst < 1e-7, "error {worst}");
    assert!(st.accepted < 500, "{st:?}");
}

/// L-stability: one step of h λ = -1e8 leaves |R(hλ)| ~ 1/|hλ| (an A-stable but not L-stable
/// method, the trapezoidal rule, would leave -1).
#[test]
fn one_huge_step_damps_a_stiff_mode() {
    let f = |_t: f64, y: &[f64; 1]| [-1e8 * y[0]];
    let jac = |_t: f64, _y: &[f64; 1]| ([[-1e8]], [0.0]);
    let (mut t, mut y, mut h) = (0.0, [1.0], 1.0);
    let mut st = Stats::default();
    integrate(f, jac, &fixed(1.0), &mut t, &mut y, 1.0, &mut h, &mut st).unwrap();
    eprintln!("R(-1e8) = {}", y[0]);
    assert_eq!(st.accepted, 1);
    assert!(y[0].abs() < 1e-6, "R(-1e8) = {}", y[0]);
}

#[test]
fn lands_exactly_across_many_calls_and_is_accurate() {
    let s = settings(1e-10, 1e-12);
    let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
    let mut st = Stats::default();
    for k in 1..=100 {
        let t_end = k as f64 * 0.1; // not exactly representable sums
        integrate(osc, osc_jac, &s, &mut t, &mut y, t_end, &mut h, &mut st).unwrap();
        assert_eq!(t, t_end);
    }
    let err = max_abs_diff(&y, &[10f64.cos(), -10f64.sin()]);
    eprintln!("oscillator to t = 10 in 100 calls: {st:?}, error {err:e}");
    assert!(err < 1e-8, "error {err}");
}

#[test]
fn tolerance_is_respected_and_the_error_follows_it() {
    let errors = [1e-4, 1e-7, 1e-10].map(|tol| {
        let s = settings(tol, tol * 1e-2);
        let (mut t, mut y, mut h) = (0.0, [1.0], 0.0);
        let mut st = Stats::default();
        integrate(gauss, gauss_jac, &s, &mut t, &mut y, 3.0, &mut h, &mut st).unwrap();
        let err = (y[0] - (-9.0f64).exp()).abs();
        eprintln!("tol {tol:e}: error {err:e}, {st:?}");
        assert!(err < 50.0 * tol, "tol {tol}: err {err}");
        err
    });
    assert!(errors[0] > 100.0 * errors[1] && errors[1] > 100.0 * errors[2], "{errors:?}");
}

#[test]
fn too_many_steps_keeps_last_good_state() {
    let s = Settings { rel_tol: 1e-8, abs_tol: 1e-10, max_step: 0.01, max_steps: 5 };
    let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
    let mut st = Stats::default();
    let r = integrate(osc, osc_jac, &s, &mut t, &mut y, 1.0, &mut h, &mut st);
    assert!(matches!(r, Err(SolverError::TooManySteps { steps: 5, .. })), "{r:?}");
    assert!(t > 0.0 && t <= 0.05 + 1e-12);
    // the state is the accurate solution at the reported time
    assert!((y[0] - t.cos()).abs() < 1e-9);
}

#[test]
fn underflow_on_impossible_tolerance() {
    let s = Settings { rel_tol: 1e-300, abs_tol: 1e-300, max_step: 0.1, max_steps: 1_000_000 };
    let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
    let mut st = Stats::default();
    let r = integrate(osc, osc_jac, &s, &mut t, &mut y, 1.0, &mut h, &mut st);
    assert!(matches!(r, Err(SolverError::StepSizeUnderflow { .. })), "{r:?}");
    assert_eq!((t, y), (0.0, [1.0, 0.0]));
}

#[test]
fn non_finite_rhs_is_rejected_not_accepted() {
    // blows up after t = 0.5: the solver must stop before, with a finite state
    let f = |t: f64, _y: &[f64; 1]| [if t > 0.5 { f64::NAN } else { 1.0 }];
    let jac = |_t: f64, _y: &[f64; 1]| ([[0.0]], [0.0]);
    let (mut t, mut y, mut h) = (0.0, [0.0], 0.0);
    let mut st = Stats::default();
    let r = integrate(f, jac, &settings(1e-8, 1e-10), &mut t, &mut y, 1.0, &mut h, &mut st);
    assert!(matches!(r, Err(SolverError::StepSizeUnderflow { .. })), "{r:?}");
    assert!(t <= 0.5 && y[0].is_finite() && (y[0] - t).abs() < 1e-12, "t {t}, y {y:?}");
}

#[test]
fn non_finite_jacobian_is_rejected_not_accepted() {
    // J at an accepted point t > 0.5 is NaN: no step from there is taken
    let jac = |t: f64, _y: &[f64; 1]| ([[if t > 0.5 { f64::NAN } else { -1.0 }]], [0.0]);
    let f = |_t: f64, y: &[f64; 1]| [-y[0]];
    let (mut t, mut y, mut h) = (0.0, [1.0], 0.0);
    let mut st = Stats::default();
    let r = integrate(f, jac, &settings(1e-8, 1e-10), &mut t, &mut y, 2.0, &mut h, &mut st);
    assert!(matches!(r, Err(SolverError::StepSizeUnderflow { t: at, .. }) if at == t), "{r:?}");
    assert!(t > 0.5 && t < 2.0 && (y[0] - (-t).exp()).abs() < 1e-8, "t {t}, y {y:?}");
}

/// y' = 4 y: I/(γh) − J = 4/h − 4 is singular at h = 1, the first proposal (and no later
/// step: 0.2, 0.2, 1.2, 0.4).
#[test]
fn singular_iteration_matrix_rejects_the_step_and_the_integration_goes_on() {
    let f = |_t: f64, y: &[f64; 1]| [4.0 * y[0]];
    let jac = |_t: f64, _y: &[f64; 1]| ([[4.0]], [0.0]);
    let (mut t, mut y, mut h) = (0.0, [1.0], 1.0);
    let mut st = Stats::default();
    integrate(f, jac, &fixed(10.0), &mut t, &mut y, 2.0, &mut h, &mut st).unwrap();
    // huge tolerances: the one rejection is the singular matrix's
    assert_eq!((t, st.accepted, st.rejected), (2.0, 4, 1));
    assert!(y[0].is_finite());
}

#[test]
fn lu_solves_a_system_that_needs_pivoting_and_refuses_a_singular_one() {
    let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 1.0], [2.0, 1.0, 3.0]];
    let x = [1.0, -2.0, 0.5];
    let b: [f64; 3] = from_fn(|i| add_scaled(0.0, &a[i], &x));
    let lu = Lu::new(a).unwrap();
    assert!(max_abs_diff(&lu.solve(&b), &x) < 1e-15);
    assert!(Lu::new([[1.0, 2.0], [2.0, 4.0]]).is_none());
    assert!(Lu::new([[f64::NAN, 1.0], [1.0, 1.0]]).is_none());
    assert!(Lu::new([[1.0, f64::INFINITY], [1.0, 1.0]]).is_none());
}

/// One step of size h from the exact start, rodas.f's interpolant against the exact solution at
/// θ = 0.3, 0.5, 0.8: an extension of order 3 has a local error ~ h⁴ (halving h divides it by
/// about 16).
#[test]
fn dense_output_has_order_three() {
    let local = |h: f64| {
        let (mut t, mut y, mut hh) = (0.0, [1.0, 0.0], h);
        let mut st = Stats::default();
        let mut worst = 0.0f64;
        let mut obs = |d: &Dense<2>, _: &mut [f64; 2]| {
            for th in [0.3, 0.5, 0.8] {
                let tt = d.t0 + th * d.h;
                let v = d.at(tt);
                worst = worst.max((v[0] - tt.cos()).abs() + (v[1] + tt.sin()).abs());
            }
        };
        integrate_observed(osc, osc_jac, &fixed(h), &mut t, &mut y, h, &mut hh, &mut st, Some(&mut obs)).unwrap();
        worst
    };
    let (e1, e2) = (local(0.1), local(0.05));
    let order = (e1 / e2).log2();
    assert!((3.6..4.6).contains(&order), "local exponent {order} (expected 4: order 3)");
}

/// On the stiff Prothero–Robinson problem (y = sin t, λ = -1e6) the interpolant at every point of
/// a fine grid stays within the tolerance's scale, and it is exact at the end of a step. The
/// step-size control bounds the error at the steps' ends only: here the steps grow to 0.6 s and
/// the order-3 interpolant is off by 2e-3 in their middle (h⁴ sin⁗ / 50), so the largest step is
/// bounded as the models bound it (their `max_step`, 0.05 s by default).
#[test]
fn dense_output_is_within_the_tolerance_on_a_stiff_problem() {
    let s = Settings { max_step: 0.05, ..settings(1e-6, 1e-8) };
    let (mut t, mut y, mut h) = (0.0, [0.0], 0.0);
    let mut st = Stats::default();
    let (mut worst, mut ends) = (0.0f64, 0.0f64);
    let mut obs = |d: &Dense<1>, y1: &mut [f64; 1]| {
        ends = ends.max((d.at(d.t1())[0] - y1[0]).abs());
        for j in 1..10 {
            let tt = d.t0 + j as f64 / 10.0 * d.h;
            worst = worst.max((d.at(tt)[0] - tt.sin()).abs());
        }
    };
    integrate_observed(
        prothero_robinson,
        prothero_robinson_jac,
        &s,
        &mut t,
        &mut y,
        2.0,
        &mut h,
        &mut st,
        Some(&mut obs),
    )
    .unwrap();
    assert!(worst < 50.0 * 1e-6, "largest interpolation error {worst:e}");
    assert!(ends < 1e-15, "the end of a step: {ends:e}");
}
