//! Adaptive Dormand–Prince 5(4) (Hairer's DOPRI5 tableau, FSAL, local extrapolation) with a
//! mixed error norm, step-size limits, and an exact landing on the end of the interval.
//!
//! The integrator advances `(t, y)` in place. On failure (step size underflow, too many internal
//! steps, non-finite right-hand side that step rejection cannot cure) `(t, y)` are those of the
//! last accepted step, so the caller can report the last successful time.

/// Tolerances and limits of one integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub rel_tol: f64,
    pub abs_tol: f64,
    /// Largest internal step (s).
    pub max_step: f64,
    /// Largest number of attempted steps (accepted + rejected) per call of [`integrate`].
    pub max_steps: u64,
}

/// Why an integration stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolverError {
    /// The step size needed for the tolerance fell below what the time resolution allows.
    StepSizeUnderflow { t: f64, h: f64 },
    /// `max_steps` attempts did not reach the end.
    TooManySteps { t: f64, steps: u64 },
}

impl std::fmt::Display for SolverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverError::StepSizeUnderflow { t, h } => {
                write!(f, "step size underflow at t = {t:e} s (h = {h:e} s)")
            }
            SolverError::TooManySteps { t, steps } => {
                write!(f, "{steps} internal steps did not reach the end (stopped at t = {t:e} s)")
            }
        }
    }
}

/// Counters, accumulated over calls.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
    /// Jacobian evaluations (the Rosenbrock solver; 0 for DOPRI5).
    pub jacobians: u64,
    /// LU factorisations of the iteration matrix (the Rosenbrock solver; 0 for DOPRI5).
    pub decompositions: u64,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

mod dense;
pub use dense::Dense;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

fn lin<const D: usize>(y: &[f64; D], h: f64, terms: &[(f64, &[f64; D])]) -> [f64; D] {
    let mut out = *y;
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (c, k) in terms {
            s += c * k[i];
        }
        *o += h * s;
    }
    out
}

fn all_finite<const D: usize>(v: &[f64; D]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// RMS of `e` scaled by `abs_tol + rel_tol·max(|y0|, |y1|)` (Hairer's mixed norm).
pub(crate) fn err_norm<const D: usize>(s: &Settings, y0: &[f64; D], y1: &[f64; D], e: &[f64; D]) -> f64 {
    let mut acc = 0.0;
    for i in 0..D {
        let sc = s.abs_tol + s.rel_tol * y0[i].abs().max(y1[i].abs());
        let r = e[i] / sc;
        acc += r * r;
    }
    (acc / D as f64).sqrt()
}

/// Hairer's starting step heuristic.
fn initial_step<const D: usize, F>(
    f: &mut F,
    s: &Settings,
    t: f64,
    y: &[f64; D],
    f0: &[f64; D],
    span: f64,
    stats: &mut Stats,
) -> f64
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
{
    let scaled = |v: &[f64; D]| {
        let mut acc = 0.0;
        for i in 0..D {
            let sc = s.abs_tol + s.rel_tol * y[i].abs();
            acc += (v[i] / sc).powi(2);
        }
        (acc / D as f64).sqrt()
    };
    let d0 = scaled(y);
    let d1 = scaled(f0);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h0 = h0.min(span).min(s.max_step);
    let y1 = lin(y, h0, &[(1.0, f0)]);
    let f1 = f(t + h0, &y1);
    stats.evaluations += 1;
    let mut diff = [0.0; D];
    for i in 0..D {
        diff[i] = f1[i] - f0[i];
    }
    let d2 = scaled(&diff) / h0;
    let dm = d1.max(d2);
    let h1 = if !dm.is_finite() {
        h0
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        libm::pow(0.01 / dm, 0.2)
    };
    // Not below what the time resolution at t allows (the underflow limit in `integrate` is
    // 16·eps·|t|; at t = 1e9 s the heuristic's 1e-6 s would fail before the first attempt).
    let floor = 64.0 * f64::EPSILON * t.abs();
    (100.0 * h0).min(h1).max(floor).min(span).min(s.max_step)
}

/// Integrates `y' = f(t, y)` from `*t` to `t_end` (> `*t`). `h` carries the step-size proposal
/// between calls (≤ 0 or non-finite: choose one). The last accepted step lands exactly on
/// `t_end`, which is then stored in `*t` bit for bit.
pub fn integrate<const D: usize, F>(
    f: F,
    s: &Settings,
    t: &mut f64,
    y: &mut [f64; D],
    t_end: f64,
    h: &mut f64,
    stats: &mut Stats,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
{
    integrate_fsal(f, s, t, y, t_end, h, &mut None, stats)
}

/// As [`integrate`], with the first-same-as-last derivative carried between calls: `fsal` holds
/// f(*t, *y) if known (it must be exactly that value, e.g. the last stage of the previous call
/// with the same right-hand side) and receives the derivative at the end on success.
#[allow(clippy::too_many_arguments)]
pub fn integrate_fsal<const D: usize, F>(
    f: F,
    s: &Settings,
    t: &mut f64,
    y: &mut [f64; D],
    t_end: f64,
    h: &mut f64,
    fsal: &mut Option<[f64; D]>,
    stats: &mut Stats,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
{
    integrate_observed(f, s, t, y, t_end, h, fsal, stats, None::<&mut fn(&Dense<D>, &mut [f64; D]) -> bool>)
}

/// As [`integrate_fsal`], with `observe(step, y)` called after every accepted step with the
/// step's continuous extension ([`Dense`], Hairer's `CONTD5`) and the new state, which it may
/// change (a projection such as the anti-windup's hold); it returns whether it did, and then the
/// first-same-as-last derivative is evaluated again at the changed state. With `None` this is
/// exactly [`integrate_fsal`] (the same operations in the same order: the landing path's bits).
#[allow(clippy::too_many_arguments)]
pub fn integrate_observed<const D: usize, F, O>(
    mut f: F,
    s: &Settings,
    t: &mut f64,
    y: &mut [f64; D],
    t_end: f64,
    h: &mut f64,
    fsal: &mut Option<[f64; D]>,
    stats: &mut Stats,
    mut observe: Option<&mut O>,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
    O: FnMut(&Dense<D>, &mut [f64; D]) -> bool,
{
    if *t >= t_end {
        return Ok(());
    }
    let mut k1 = match fsal.take() {
        Some(k) => k,
        None => {
            stats.evaluations += 1;
            f(*t, y)
        }
    };
    if !(*h > 0.0 && h.is_finite()) {
        *h = initial_step(&mut f, s, *t, y, &k1, t_end - *t, stats);
    }
    let mut attempts: u64 = 0;
    let mut last_rejected = false;
    loop {
        let span = t_end - *t;
        let mut hs = h.min(s.max_step);
        let lands = *t + 1.01 * hs >= t_end;
        if lands {
            hs = span;
        }
        if hs <= 16.0 * f64::EPSILON * t.abs().max(1.0) && !lands {
            return Err(SolverError::StepSizeUnderflow { t: *t, h: hs });
        }
        if attempts >= s.max_steps {
            return Err(SolverError::TooManySteps { t: *t, steps: attempts });
        }
        attempts += 1;

        let t0 = *t;
        let mut ys = [0.0; D];
        for i in 0..D {
            ys[i] = y[i] + hs * (A21 * k1[i]);
        }
        let k2 = f(t0 + C2 * hs, &ys);
        for i in 0..D {
            ys[i] = y[i] + hs * (A31 * k1[i] + A32 * k2[i]);
        }
        let k3 = f(t0 + C3 * hs, &ys);
        for i in 0..D {
            ys[i] = y[i] + hs * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        let k4 = f(t0 + C4 * hs, &ys);
        for i in 0..D {
            ys[i] = y[i] + hs * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        let k5 = f(t0 + C5 * hs, &ys);
        for i in 0..D {
            ys[i] = y[i] + hs * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        let t_new = if lands { t_end } else { t0 + hs };
        let k6 = f(t_new, &ys);
        let mut y_new = [0.0; D];
        for i in 0..D {
            y_new[i] = y[i] + hs * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        let k7 = f(t_new, &y_new);
        stats.evaluations += 6;

        let mut e = [0.0; D];
        for i in 0..D {
            e[i] = hs * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        let err = if all_finite(&y_new) && all_finite(&k7) { err_norm(s, y, &y_new, &e) } else { f64::INFINITY };

        if err <= 1.0 {
            stats.accepted += 1;
            if let Some(obs) = observe.as_deref_mut() {
                let step = Dense::new(t0, hs, y, &y_new, [&k1, &k3, &k4, &k5, &k6, &k7]);
                *t = t_new;
                *y = y_new;
                k1 = k7;
                if obs(&step, y) {
                    stats.evaluations += 1;
                    k1 = f(*t, y);
                }
            } else {
                *t = t_new;
                *y = y_new;
                k1 = k7;
            }
            let mut fac = if err == 0.0 { FAC_MAX } else { SAFETY * libm::pow(err, -0.2) };
            fac = fac.clamp(FAC_MIN, FAC_MAX);
            if last_rejected {
                fac = fac.min(1.0);
            }
            last_rejected = false;
            // Keep the proposal of the unclipped step: landing on t_end must not shrink the next
            // communication step's first internal step.
            let proposal = (hs * fac).min(s.max_step);
            if !(lands && hs < *h) {
                *h = proposal;
            } else {
                *h = h.min(proposal.max(*h * fac.min(1.0)));
            }
            if lands {
                *fsal = Some(k1);
                return Ok(());
            }
        } else {
            stats.rejected += 1;
            last_rejected = true;
            let fac = if err.is_finite() { (SAFETY * libm::pow(err, -0.2)).clamp(FAC_MIN, 1.0) } else { FAC_MIN };
            *h = hs * fac;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(rel: f64, abs: f64) -> Settings {
        Settings { rel_tol: rel, abs_tol: abs, max_step: 1.0, max_steps: 1_000_000 }
    }

    /// Harmonic oscillator y'' = -y, exact solution (cos t, -sin t).
    fn osc(_t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }

    #[test]
    fn lands_exactly_and_is_accurate() {
        let s = settings(1e-10, 1e-12);
        let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
        let mut st = Stats::default();
        let t_end = 10.0 * 0.1; // not exactly representable sums
        integrate(osc, &s, &mut t, &mut y, t_end, &mut h, &mut st).unwrap();
        assert_eq!(t, t_end);
        assert!((y[0] - t_end.cos()).abs() < 1e-9, "{}", y[0] - t_end.cos());
        assert!((y[1] + t_end.sin()).abs() < 1e-9);
        // continue across many communication points
        for k in 11..=100 {
            let te = k as f64 * 0.1;
            integrate(osc, &s, &mut t, &mut y, te, &mut h, &mut st).unwrap();
            assert_eq!(t, te);
        }
        assert!((y[0] - 10f64.cos()).abs() < 1e-8);
    }

    /// Fixed-step error of one step on y' = λ y scales like h^5 (local error of the 4th/5th order
    /// pair with local extrapolation: global order 5).
    #[test]
    fn convergence_order_is_five() {
        // Force fixed steps: huge tolerance so every step is accepted, max_step sets h.
        let run = |n: usize| {
            let s = Settings { rel_tol: 1e6, abs_tol: 1e6, max_step: 1.0 / n as f64, max_steps: 1 << 30 };
            let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 1.0 / n as f64);
            let mut st = Stats::default();
            for k in 1..=n {
                integrate(osc, &s, &mut t, &mut y, k as f64 / n as f64 * 2.0, &mut h, &mut st).unwrap();
            }
            (y[0] - 2f64.cos()).abs() + (y[1] + 2f64.sin()).abs()
        };
        let e1 = run(10);
        let e2 = run(20);
        let order = (e1 / e2).log2();
        assert!((4.7..5.5).contains(&order), "observed order {order}");
    }

    #[test]
    fn tolerance_is_respected() {
        // y' = -2 t y, y = exp(-t^2)
        let f = |t: f64, y: &[f64; 1]| [-2.0 * t * y[0]];
        for &tol in &[1e-4, 1e-7, 1e-10] {
            let s = settings(tol, tol * 1e-2);
            let (mut t, mut y, mut h) = (0.0, [1.0], 0.0);
            let mut st = Stats::default();
            integrate(f, &s, &mut t, &mut y, 3.0, &mut h, &mut st).unwrap();
            let err = (y[0] - (-9.0f64).exp()).abs();
            assert!(err < 50.0 * tol, "tol {tol}: err {err}");
        }
    }

    #[test]
    fn too_many_steps_keeps_last_good_state() {
        let s = Settings { rel_tol: 1e-8, abs_tol: 1e-10, max_step: 0.01, max_steps: 5 };
        let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
        let mut st = Stats::default();
        let r = integrate(osc, &s, &mut t, &mut y, 1.0, &mut h, &mut st);
        assert!(matches!(r, Err(SolverError::TooManySteps { .. })));
        assert!(t > 0.0 && t <= 0.05 + 1e-12);
        // the state is the accurate solution at the reported time
        assert!((y[0] - t.cos()).abs() < 1e-9);
    }

    #[test]
    fn underflow_on_impossible_tolerance() {
        let s = Settings { rel_tol: 1e-300, abs_tol: 1e-300, max_step: 0.1, max_steps: 1_000_000 };
        let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
        let mut st = Stats::default();
        let r = integrate(osc, &s, &mut t, &mut y, 1.0, &mut h, &mut st);
        assert!(matches!(r, Err(SolverError::StepSizeUnderflow { .. })), "{r:?}");
        assert!(y.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn non_finite_rhs_is_rejected_not_accepted() {
        // blows up at t = 0.5: the solver must stop before, with finite state
        let f = |t: f64, _y: &[f64; 1]| [if t > 0.5 { f64::NAN } else { 1.0 }];
        let s = settings(1e-8, 1e-10);
        let (mut t, mut y, mut h) = (0.0, [0.0], 0.0);
        let mut st = Stats::default();
        let r = integrate(f, &s, &mut t, &mut y, 1.0, &mut h, &mut st);
        assert!(r.is_err());
        assert!(t <= 0.5 && y[0].is_finite());
    }

    /// Without an observer the observed integration is the plain one, bit for bit.
    #[test]
    fn an_observer_that_changes_nothing_changes_no_bit() {
        let s = settings(1e-7, 1e-9);
        let run = |observed: bool| {
            let (mut t, mut y, mut h) = (0.0, [1.0, 0.0], 0.0);
            let mut st = Stats::default();
            let mut obs = |_: &Dense<2>, _: &mut [f64; 2]| false;
            for k in 1..=20 {
                let te = k as f64 * 0.37;
                if observed {
                    integrate_observed(osc, &s, &mut t, &mut y, te, &mut h, &mut None, &mut st, Some(&mut obs))
                        .unwrap();
                } else {
                    integrate_fsal(osc, &s, &mut t, &mut y, te, &mut h, &mut None, &mut st).unwrap();
                }
            }
            (t, y, h, st)
        };
        assert_eq!(run(true), run(false));
    }
}
