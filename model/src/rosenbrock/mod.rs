//! Rodas4: the L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded solution
//! of order 3, for stiff problems such as the compliant-contact model of spec §11.
//!
//! Tableau: E. Hairer's `rodas.f`, subroutine `ROCOE`, `METH = 1` (Hairer and Wanner, *Solving
//! Ordinary Differential Equations II*, Sects. IV.7 and VI.3, as the code cites), in the
//! transformed form of that code, without its dense output. With u_i = Σ_j γ_ij k_j, one step of
//! size h from (t, y) is
//!
//! ```text
//! (I/(γh) − J) u_i = f(t + α_i h, y + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij/h) u_j + γ_i h ∂f/∂t
//! y_new = y + Σ_{j<6} a_6j u_j + u_6        (stiffly accurate: the last stage's argument + u_6)
//! ```
//!
//! with J = ∂f/∂y and ∂f/∂t at (t, y), one LU factorisation per attempt shared by the six stages,
//! and the error estimate u_6 (the embedded solution is the argument of stage 6).
//!
//! Hand-written because the exact Jacobian is the point: a Rosenbrock method has its order only
//! with the exact J, and the generated code provides it.
//!
//! The contract is [`crate::solver::integrate`]'s: `(t, y)` advance in place, the last accepted
//! step lands on `t_end` bit for bit, `h` carries the proposal between calls, and on failure
//! `(t, y)` are those of the last accepted step. A singular iteration matrix, or a non-finite
//! f, Jacobian or factor, rejects the step; a non-finite state is never accepted.

use crate::solver::{err_norm, Settings, SolverError, Stats};
use crate::state::all_finite;

/// γ, the diagonal of the method: the iteration matrix is I/(γh) − J.
const GAMMA: f64 = 0.25;
/// α_i: stage i is evaluated at t + α_i h (rodas.f C2, C3, C4; stages 5 and 6 at t + h).
const ALPHA: [f64; 4] = [0.0, 0.386, 0.21, 0.63];
/// γ_i = Σ_j γ_ij, the weights of h ∂f/∂t (rodas.f D1 … D4).
const GAMMA_I: [f64; 6] = [0.25, -0.1043, 0.1035, -0.03620000000000023, 0.0, 0.0];
/// a_ij, the stage arguments y + Σ_j a_ij u_j (rodas.f A21 … A54; row 6 is row 5 plus u_5).
const A: [[f64; 5]; 6] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.544, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 1.0],
];
/// c_ij, the coupling Σ_j (c_ij/h) u_j of the stages (rodas.f C21 … C65).
const C: [[f64; 5]; 6] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [-5.6688, 0.0, 0.0, 0.0, 0.0],
    [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0],
    [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.7089089320616, 0.0],
    [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054],
];

// Step-size control as in rodas.f: h_new = h · 0.9 err^(−1/4), 0.2 ≤ h_new/h ≤ 6.
const SAFETY: f64 = 0.9;
/// Below this a landing step is taken explicitly (see [`integrate`]): `1/(γh)` stays below
/// about 4e199, far from overflow whatever the Jacobian's entries.
const TINY_STEP: f64 = 1e-200;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 6.0;
/// 1/4: the error estimate is of order 3 (local error ~ h⁴).
const ERR_EXPONENT: f64 = 0.25;

/// P A = L U with partial pivoting (the largest |pivot| of the column, the first on ties), unit
/// lower L and U in one array. A fixed order of operations and no allocation, so that the result
/// is the same on every platform.
struct Lu<const D: usize> {
    lu: [[f64; D]; D],
    perm: [usize; D],
}

impl<const D: usize> Lu<D> {
    /// `None` if a pivot is zero or a factor is not finite.
    fn new(mut a: [[f64; D]; D]) -> Option<Self> {
        let mut perm: [usize; D] = std::array::from_fn(|i| i);
        for k in 0..D {
            let p = (k..D).fold(k, |p, i| if a[i][k].abs() > a[p][k].abs() { i } else { p });
            if a[p][k] == 0.0 {
                return None;
            }
            a.swap(k, p);
            perm.swap(k, p);
            for i in k + 1..D {
                let m = a[i][k] / a[k][k];
                a[i][k] = m;
                for j in k + 1..D {
                    a[i][j] -= m * a[k][j];
                }
            }
        }
        a.iter().all(all_finite).then_some(Lu { lu: a, perm })
    }

    /// x with A x = b.
    fn solve(&self, b: &[f64; D]) -> [f64; D] {
        let mut x: [f64; D] = std::array::from_fn(|i| b[self.perm[i]]);
        for i in 0..D {
            for j in 0..i {
                x[i] -= self.lu[i][j] * x[j];
            }
        }
        for i in (0..D).rev() {
            for j in i + 1..D {
                x[i] -= self.lu[i][j] * x[j];
            }
            x[i] /= self.lu[i][i];
        }
        x
    }
}

/// f, ∂f/∂y and ∂f/∂t at the start of a step: evaluated once per accepted point and reused by
/// the attempts after a rejection (as rodas.f does).
struct Derivatives<const D: usize> {
    f: [f64; D],
    dfdy: [[f64; D]; D],
    dfdt: [f64; D],
    finite: bool,
}

impl<const D: usize> Derivatives<D> {
    fn at<F, J>(f: &mut F, jac: &mut J, t: f64, y: &[f64; D], stats: &mut Stats) -> Self
    where
        F: FnMut(f64, &[f64; D]) -> [f64; D],
        J: FnMut(f64, &[f64; D]) -> ([[f64; D]; D], [f64; D]),
    {
        stats.evaluations += 1;
        stats.jacobians += 1;
        let fy = f(t, y);
        let (dfdy, dfdt) = jac(t, y);
        let finite = all_finite(&fy) && all_finite(&dfdt) && dfdy.iter().all(all_finite);
        Derivatives { f: fy, dfdy, dfdt, finite }
    }

    /// y'' = J f + ∂f/∂t.
    fn second_derivative(&self) -> [f64; D] {
        std::array::from_fn(|i| add_scaled(self.dfdt[i], &self.dfdy[i], &self.f))
    }
}

/// `base + Σ_j w_j v_j`, summed left to right.
fn add_scaled(base: f64, w: &[f64], v: &[f64]) -> f64 {
    w.iter().zip(v).fold(base, |s, (w, v)| s + w * v)
}

/// `base + Σ_j w_j v_j` for vectors v_j (as many terms as the shorter of `w` and `v`).
fn add_scaled_vectors<const D: usize>(base: &[f64; D], w: &[f64], v: &[[f64; D]]) -> [f64; D] {
    std::array::from_fn(|k| w.iter().zip(v).fold(base[k], |s, (w, v)| s + w * v[k]))
}

/// The iteration matrix I/(γh) − J.
fn iteration_matrix<const D: usize>(dfdy: &[[f64; D]; D], h: f64) -> [[f64; D]; D] {
    let diag = 1.0 / (GAMMA * h);
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { diag - dfdy[i][j] } else { -dfdy[i][j] }))
}

/// One attempted step of size `h` from `(t0, y)` to `t1` (t0 + h, or t_end bit for bit when the
/// step lands): the new state and the stages u_1 … u_6 (u_6 is the error estimate). `None` if
/// the iteration matrix is singular or a value is not finite.
fn attempt<const D: usize, F>(
    f: &mut F,
    lin: &Derivatives<D>,
    t0: f64,
    y: &[f64; D],
    h: f64,
    t1: f64,
    stats: &mut Stats,
) -> Option<([f64; D], [[f64; D]; 6])>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
{
    if !lin.finite {
        return None;
    }
    stats.decompositions += 1;
    let lu = Lu::new(iteration_matrix(&lin.dfdy, h))?;
    let times = [t0, t0 + ALPHA[1] * h, t0 + ALPHA[2] * h, t0 + ALPHA[3] * h, t1, t1];
    let mut u = [[0.0; D]; 6];
    let mut arg = *y;
    for i in 0..6 {
        let fi = if i == 0 {
            lin.f
        } else {
            arg = add_scaled_vectors(y, &A[i], &u[..i]);
            stats.evaluations += 1;
            f(times[i], &arg)
        };
        if !all_finite(&fi) {
            return None;
        }
        let c_over_h: [f64; 5] = std::array::from_fn(|j| C[i][j] / h);
        let forced: [f64; D] = std::array::from_fn(|k| fi[k] + GAMMA_I[i] * h * lin.dfdt[k]);
        u[i] = lu.solve(&add_scaled_vectors(&forced, &c_over_h, &u[..i]));
    }
    let y_new: [f64; D] = std::array::from_fn(|k| arg[k] + u[5][k]);
    (all_finite(&y_new) && all_finite(&u[5])).then_some((y_new, u))
}

/// Hairer's starting step (as DOPRI5's `initial_step`), with the exact second derivative
/// y'' = J f + ∂f/∂t for the difference quotient of an explicit Euler step (no evaluation of f),
/// and the exponent 1/4 of the order-3 error estimate.
fn initial_step<const D: usize>(s: &Settings, t: f64, y: &[f64; D], lin: &Derivatives<D>, span: f64) -> f64 {
    let scaled = |v: &[f64; D]| {
        let acc = (0..D).fold(0.0, |acc, i| acc + (v[i] / (s.abs_tol + s.rel_tol * y[i].abs())).powi(2));
        (acc / D as f64).sqrt()
    };
    let d0 = scaled(y);
    let d1 = scaled(&lin.f);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    let h0 = h0.min(span).min(s.max_step);
    let dm = d1.max(scaled(&lin.second_derivative()));
    let h1 = if !dm.is_finite() {
        h0
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        libm::pow(0.01 / dm, ERR_EXPONENT)
    };
    // Not below what the time resolution at t allows (the underflow limit of `integrate`).
    let floor = 64.0 * f64::EPSILON * t.abs();
    (100.0 * h0).min(h1).max(floor).min(span).min(s.max_step)
}

/// The proposal after an accepted step of size `hs`, cut from the proposal `h`: h_s · 0.9
/// err^(−1/4) within [FAC_MIN, FAC_MAX], not above h_s right after a rejection. A step shortened
/// to land on t_end keeps the longer proposal unless the error asks for less (as DOPRI5).
fn next_proposal(s: &Settings, h: f64, hs: f64, err: f64, lands: bool, after_rejection: bool) -> f64 {
    let fac = if err == 0.0 { FAC_MAX } else { SAFETY * libm::pow(err, -ERR_EXPONENT) };
    let mut fac = fac.clamp(FAC_MIN, FAC_MAX);
    if after_rejection {
        fac = fac.min(1.0);
    }
    let proposal = (hs * fac).min(s.max_step);
    if lands && hs < h {
        h.min(proposal.max(h * fac.min(1.0)))
    } else {
        proposal
    }
}

/// The step after a rejection with error `err` (infinite: singular or not finite).
fn shrunk(hs: f64, err: f64) -> f64 {
    let fac = if err.is_finite() { (SAFETY * libm::pow(err, -ERR_EXPONENT)).clamp(FAC_MIN, 1.0) } else { FAC_MIN };
    hs * fac
}

/// Integrates `y' = f(t, y)` from `*t` to `t_end` (> `*t`) with Rodas4; `jac(t, y)` returns
/// (∂f/∂y, row i = ∂f_i/∂y; ∂f/∂t). `h` carries the step-size proposal between calls (≤ 0 or
/// non-finite: choose one). The last accepted step lands exactly on `t_end`, which is then stored
/// in `*t` bit for bit. `stats` counts one evaluation of f and of the Jacobian at the start and
/// at each accepted point short of `t_end`, and five evaluations and one LU factorisation per
/// attempted step.
#[allow(clippy::too_many_arguments)]
pub fn integrate<const D: usize, F, J>(
    f: F,
    jac: J,
    s: &Settings,
    t: &mut f64,
    y: &mut [f64; D],
    t_end: f64,
    h: &mut f64,
    stats: &mut Stats,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
    J: FnMut(f64, &[f64; D]) -> ([[f64; D]; D], [f64; D]),
{
    integrate_observed(f, jac, s, t, y, t_end, h, stats, None::<&mut fn(&Dense<D>, &mut [f64; D])>)
}

/// As [`integrate`], with `observe(step, y)` called after every accepted step with the step's
/// continuous extension ([`Dense`]) and the new state, which it may change (a projection such as
/// the anti-windup's hold: the next step starts from the changed state, its derivatives are
/// evaluated there anyway). With `None` this is exactly [`integrate`] (the same operations in the
/// same order).
#[allow(clippy::too_many_arguments)]
pub fn integrate_observed<const D: usize, F, J, O>(
    mut f: F,
    mut jac: J,
    s: &Settings,
    t: &mut f64,
    y: &mut [f64; D],
    t_end: f64,
    h: &mut f64,
    stats: &mut Stats,
    mut observe: Option<&mut O>,
) -> Result<(), SolverError>
where
    F: FnMut(f64, &[f64; D]) -> [f64; D],
    J: FnMut(f64, &[f64; D]) -> ([[f64; D]; D], [f64; D]),
    O: FnMut(&Dense<D>, &mut [f64; D]),
{
    if *t >= t_end {
        return Ok(());
    }
    let mut lin = Derivatives::at(&mut f, &mut jac, *t, y, stats);
    if !(*h > 0.0 && h.is_finite()) {
        *h = initial_step(s, *t, y, &lin, t_end - *t);
    }
    let mut attempts: u64 = 0;
    let mut last_rejected = false;
    loop {
        let mut hs = h.min(s.max_step);
        let lands = *t + 1.01 * hs >= t_end;
        if lands {
            hs = t_end - *t;
        }
        if hs <= 16.0 * f64::EPSILON * t.abs().max(1.0) && !lands {
            return Err(SolverError::StepSizeUnderflow { t: *t, h: hs });
        }
        if attempts >= s.max_steps {
            return Err(SolverError::TooManySteps { t: *t, steps: attempts });
        }
        attempts += 1;
        if lands && hs < TINY_STEP && lin.finite {
            // a landing remainder too short for the iteration matrix (I/(γh) would overflow, and
            // its products with zeros be invalid operations): one explicit Euler step, whose
            // error O(h² |y''|) is far below the round-off of y
            let y_new: [f64; D] = std::array::from_fn(|k| y[k] + hs * lin.f[k]);
            if all_finite(&y_new) {
                stats.accepted += 1;
                let (t0, y0) = (*t, *y);
                (*t, *y) = (t_end, y_new);
                if let Some(obs) = observe.as_deref_mut() {
                    // no stages: the continuous extension is the straight line between the ends
                    obs(&Dense::new(t0, hs, &y0, &y_new, &[[0.0; D]; 6]), y);
                }
                return Ok(());
            }
        }
        let t_new = if lands { t_end } else { *t + hs };
        let step = attempt(&mut f, &lin, *t, y, hs, t_new, stats);
        let err = step.as_ref().map_or(f64::INFINITY, |(y_new, u)| err_norm(s, y, y_new, &u[5]));
        match step {
            Some((y_new, u)) if err <= 1.0 => {
                stats.accepted += 1;
                *h = next_proposal(s, *h, hs, err, lands, last_rejected);
                last_rejected = false;
                let t0 = *t;
                let y0 = *y;
                *t = t_new;
                *y = y_new;
                if let Some(obs) = observe.as_deref_mut() {
                    obs(&Dense::new(t0, hs, &y0, &y_new, &u), y);
                }
                if lands {
                    return Ok(());
                }
                lin = Derivatives::at(&mut f, &mut jac, *t, y, stats);
            }
            _ => {
                stats.rejected += 1;
                last_rejected = true;
                *h = shrunk(hs, err);
            }
        }
    }
}

// Dense output: rodas.f's D21 … D25, D31 … D35 for METH = 1 (subroutine ROCOE), the continuous
// extension of order 3 of Hairer and Wanner, Sect. VI.4, evaluated as the code's CONTRO.
const D2: [f64; 5] = [10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823, 1.025137723295662];
const D3: [f64; 5] = [-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386, -6.594389125716872];

/// The continuous extension of one accepted Rodas4 step from `t0` of size `h` (rodas.f's CONT):
///
/// ```text
/// y(t0 + θh) = (1−θ) y0 + θ (y1 + (1−θ) (c2 + θ c3)),   c2 = Σ_j d2j u_j,  c3 = Σ_j d3j u_j
/// ```
/// (j = 1 … 5), exact at both ends; no further evaluation of f.
#[derive(Clone, Copy, Debug)]
pub struct Dense<const D: usize> {
    pub t0: f64,
    pub h: f64,
    y0: [f64; D],
    y1: [f64; D],
    c2: [f64; D],
    c3: [f64; D],
}

impl<const D: usize> Dense<D> {
    fn new(t0: f64, h: f64, y0: &[f64; D], y1: &[f64; D], u: &[[f64; D]; 6]) -> Self {
        Dense {
            t0,
            h,
            y0: *y0,
            y1: *y1,
            c2: add_scaled_vectors(&[0.0; D], &D2, &u[..5]),
            c3: add_scaled_vectors(&[0.0; D], &D3, &u[..5]),
        }
    }

    /// The end of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The solution at `t` (within the step: t0 ≤ t ≤ t0 + h).
    pub fn at(&self, t: f64) -> [f64; D] {
        let s = (t - self.t0) / self.h;
        let s1 = 1.0 - s;
        std::array::from_fn(|i| self.y0[i] * s1 + s * (self.y1[i] + s1 * (self.c2[i] + s * self.c3[i])))
    }
}

#[cfg(test)]
mod tests;
