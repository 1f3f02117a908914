//! The model runtime: parameters, inputs, the continuous state vector, its time derivative in
//! both modes, and every output of the contract. Safe Rust on top of the generated equations.
//!
//! State vector `y` (length [`NS`]):
//! `q = (X, Y, φ, θs[1..N], θx[1..N])`, then `ṗ = (Ẋ, Ẏ, φ̇)`, then the PI integrator `∫e` (3).

use crate::control::{desired_acceleration, dls_torque, sensed_velocity};
use crate::linalg::{det, dot, gram, mat_t_vec, mat_vec, Cholesky};
use c3p_generated::{self as gen, Params, PreparedParams, N_CASTERS as N, N_Q};
use std::borrow::Cow;

/// Length of the continuous state vector.
pub const NS: usize = N_Q + 3 + 3;
/// Offset of ṗ in the state vector.
pub const I_PDOT: usize = N_Q;
/// Offset of the PI integrator in the state vector.
pub const I_EINT: usize = N_Q + 3;

/// Defaults of the controller and solver parameters: robots/c3p.toml `[parameters.runtime]`.
pub const DEFAULT_K_P: f64 = gen::runtime_param("K_p").default;
pub const DEFAULT_K_I: f64 = gen::runtime_param("K_i").default;
pub const DEFAULT_LAMBDA2: f64 = gen::runtime_param("lambda2").default;
pub const DEFAULT_REL_TOL: f64 = gen::runtime_param("rel_tol").default;
pub const DEFAULT_ABS_TOL: f64 = gen::runtime_param("abs_tol").default;
pub const DEFAULT_MAX_STEP: f64 = gen::runtime_param("max_step").default;
/// Not in the robot description: limit of attempted internal steps per communication step.
pub const DEFAULT_MAX_INTERNAL_STEPS: i32 = 100_000;

/// Every parameter of the FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    pub phys: Params,
    pub mode: i32,
    pub k_p: f64,
    pub k_i: f64,
    pub lambda2: f64,
    pub x_0: f64,
    pub y_0: f64,
    pub phi_0: f64,
    pub theta_s_0: [f64; N],
    pub theta_x_0: [f64; N],
    pub v_0: [f64; 3],
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_step: f64,
    pub max_internal_steps: i32,
    /// Anti-windup bound of the PI integrator per axis (m, m, rad); `E_INT_NO_LIMIT` = none.
    pub e_int_max: [f64; 3],
    /// `phys` prepared for the generated functions; see [`ModelParams::prepared`].
    pub prepared: Prepared,
}

/// The physical parameters prepared ([`Params::prepare`]: their parameter-only subexpressions),
/// kept beside them so that they are computed once per parameter change, not per evaluation.
/// Derived from `phys`: not part of the FMU state (never serialized) and not of the identity of
/// a [`ModelParams`] (equality ignores it; it may be stale, see [`ModelParams::prepared`]).
#[derive(Clone, Copy)]
pub struct Prepared(PreparedParams);

impl Prepared {
    pub fn of(p: &Params) -> Prepared {
        Prepared(p.prepare())
    }
}

impl PartialEq for Prepared {
    fn eq(&self, _: &Prepared) -> bool {
        true
    }
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Prepared(..)")
    }
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            phys: Params::DEFAULT,
            mode: 0,
            k_p: DEFAULT_K_P,
            k_i: DEFAULT_K_I,
            lambda2: DEFAULT_LAMBDA2,
            x_0: 0.0,
            y_0: 0.0,
            phi_0: 0.0,
            theta_s_0: [0.0; N],
            theta_x_0: [0.0; N],
            v_0: [0.0; 3],
            rel_tol: DEFAULT_REL_TOL,
            abs_tol: DEFAULT_ABS_TOL,
            max_step: DEFAULT_MAX_STEP,
            max_internal_steps: DEFAULT_MAX_INTERNAL_STEPS,
            e_int_max: [crate::variables::E_INT_NO_LIMIT; 3],
            prepared: Prepared::of(&Params::DEFAULT),
        }
    }
}

impl ModelParams {
    /// The prepared physical parameters that the generated functions take: the stored ones when
    /// they are those of `phys` (bit for bit), else prepared now. So a change of `phys` can never
    /// be missed; [`ModelParams::refresh`] after it keeps this free.
    pub fn prepared(&self) -> Cow<'_, PreparedParams> {
        if self.prepared.0.is_of(&self.phys) {
            Cow::Borrowed(&self.prepared.0)
        } else {
            Cow::Owned(self.phys.prepare())
        }
    }

    /// Prepares `phys` again if it changed (call after setting parameters).
    pub fn refresh(&mut self) {
        if !self.prepared.0.is_of(&self.phys) {
            self.prepared = Prepared::of(&self.phys);
        }
    }

    /// The physical-validity rules of the contract; the error names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        // The physical parameters: the ranges of the robot description (below, with the rest).
        let positive = [("rel_tol", self.rel_tol), ("abs_tol", self.abs_tol), ("max_step", self.max_step)];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("parameter {name} = {v:e} must be positive and finite"));
            }
        }
        for (name, v) in [("K_p", self.k_p), ("K_i", self.k_i), ("lambda2", self.lambda2)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("parameter {name} = {v:e} must be non-negative and finite"));
            }
        }
        if self.mode != 0 && self.mode != 1 {
            return Err(format!("parameter mode = {} must be 0 or 1", self.mode));
        }
        if self.max_internal_steps < 1 {
            return Err(format!("parameter max_internal_steps = {} must be >= 1", self.max_internal_steps));
        }
        let mut initial = vec![("X_0", self.x_0), ("Y_0", self.y_0), ("phi_0", self.phi_0)];
        initial.extend(self.theta_s_0.iter().map(|&v| ("theta_s_0", v)));
        initial.extend(self.theta_x_0.iter().map(|&v| ("theta_x_0", v)));
        initial.extend(self.v_0.iter().map(|&v| ("v_0", v)));
        for (name, v) in initial {
            if !v.is_finite() {
                return Err(format!("parameter {name} = {v:e} must be finite"));
            }
        }
        // The ranges declared as min/max in modelDescription.xml (one source: the table's).
        for f in crate::variables::real_param_fields() {
            let v = crate::variables::real_param(self, f).unwrap_or(f64::NAN);
            let (min, max) = crate::variables::param_range(f).unwrap_or((f64::NAN, f64::NAN));
            if !(v >= min && v <= max) {
                return Err(format!(
                    "parameter {} = {v:e} is outside its range [{min:e}, {max:e}] (min/max in modelDescription.xml)",
                    crate::variables::param_name(f)
                ));
            }
        }
        Ok(())
    }

    /// The state at the start: pose, steering and wheel angles, velocity from the parameters,
    /// integrator zero.
    pub fn initial_state(&self) -> [f64; NS] {
        let mut y = [0.0; NS];
        y[0] = self.x_0;
        y[1] = self.y_0;
        y[2] = self.phi_0;
        y[3..3 + N].copy_from_slice(&self.theta_s_0);
        y[3 + N..3 + 2 * N].copy_from_slice(&self.theta_x_0);
        y[I_PDOT..I_PDOT + 3].copy_from_slice(&self.v_0);
        y
    }
}

/// Inputs as last set, and when each reference velocity was set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    pub tau: [f64; N],
    pub v_ref: [f64; 3],
    pub a_ref: [f64; 3],
    /// t_set of the contract, per component of `v_ref`.
    pub t_set: [f64; 3],
}

impl Inputs {
    pub fn new(t_start: f64) -> Self {
        Self { tau: [0.0; N], v_ref: [0.0; 3], a_ref: [0.0; 3], t_set: [t_start; 3] }
    }

    /// The reference in effect at time t: v_ref + a_ref·(t − t_set).
    pub fn v_ref_at(&self, t: f64) -> [f64; 3] {
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = self.v_ref[k] + self.a_ref[k] * (t - self.t_set[k]);
        }
        v
    }
}

fn split(y: &[f64; NS]) -> ([f64; N_Q], [f64; 3], [f64; 3]) {
    let mut q = [0.0; N_Q];
    q.copy_from_slice(&y[..N_Q]);
    let pdot = [y[I_PDOT], y[I_PDOT + 1], y[I_PDOT + 2]];
    let e_int = [y[I_EINT], y[I_EINT + 1], y[I_EINT + 2]];
    (q, pdot, e_int)
}

/// One evaluation of the model at (t, y) with the held inputs.
#[derive(Clone, Copy, Debug)]
pub struct Eval {
    pub pdd: [f64; 3],
    pub theta_s_dot: [f64; N],
    pub theta_x_dot: [f64; N],
    /// Torques acting on the wheels (input in mode 0, controller output in mode 1).
    pub tau: [f64; N],
    /// The velocity error `e = v_ref_eff − ṗ_meas` the PI law sees (zero in mode 0).
    pub velocity_error: [f64; 3],
    /// The anti-windup's view of the integrator: what the law uses and `d(e_int)/dt`.
    pub windup: AntiWindup,
}

pub fn evaluate(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> Eval {
    let (q, pdot, e_int) = split(y);
    let p = &*mp.prepared();
    if mp.mode != 1 {
        let r = gen::rhs(p, &q, &pdot, &inp.tau);
        let windup = AntiWindup::inactive(&e_int);
        let (tsd, txd) = (r.theta_s_dot, r.theta_x_dot);
        return Eval { pdd: r.pdd, theta_s_dot: tsd, theta_x_dot: txd, tau: inp.tau, velocity_error: [0.0; 3], windup };
    }
    let gen::Terms { j_inx: jx, j_ins: js, m_r: m, h_r: h } = gen::dynamics_terms(p, &q, &pdot);
    let tsd = mat_vec(&js, &pdot);
    let txd = mat_vec(&jx, &pdot);
    let nan3 = [f64::NAN; 3];
    let v_meas = sensed_velocity(&jx, &js, &txd, &tsd).unwrap_or(nan3);
    let v_ref = inp.v_ref_at(t);
    let e = [v_ref[0] - v_meas[0], v_ref[1] - v_meas[1], v_ref[2] - v_meas[2]];
    let windup = AntiWindup::of(&e_int, &e, &mp.e_int_max);
    let pdd_d = desired_acceleration(&inp.a_ref, &e, &windup.e_int, mp.k_p, mp.k_i);
    let Some(chol) = Cholesky::new(&m) else {
        let tau = [f64::NAN; N];
        return Eval { pdd: nan3, theta_s_dot: tsd, theta_x_dot: txd, tau, velocity_error: e, windup };
    };
    let tau = dls_torque(&jx, &chol, &h, &pdd_d, mp.lambda2);
    let f = mat_t_vec(&jx, &tau);
    let pdd = chol.solve(&[f[0] - h[0], f[1] - h[1], f[2] - h[2]]);
    Eval { pdd, theta_s_dot: tsd, theta_x_dot: txd, tau, velocity_error: e, windup }
}

/// Anti-windup of the PI integrator (`e_int_max`, per axis): the law sees the integrator
/// clamped to ±e_int_max, and d(e_int)/dt = e except that the integrator does not grow
/// outwards at the bound (conditional integration). With the default bound (no limit) both
/// are the identity, bit for bit.
///
/// The function is piecewise smooth; its slopes (for the exact tangent) are those of the
/// piece evaluated: ∂(clamped e_int)/∂e_int = 0 on an axis where the bound clamps it
/// (|e_int| ≥ e_int_max), else 1; ∂(d(e_int)/dt)/∂e = 0 where the integration is held, else 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AntiWindup {
    /// The integrator as the PI law sees it: clamped to ±e_int_max.
    pub e_int: [f64; 3],
    /// d(e_int)/dt.
    pub de_int: [f64; 3],
    /// Per axis: the bound clamps the integrator (|e_int| ≥ e_int_max).
    pub clamped: [bool; 3],
    /// Per axis: the integration is held (at the bound, error pointing outwards).
    pub held: [bool; 3],
}

impl AntiWindup {
    pub fn of(e_int: &[f64; 3], e: &[f64; 3], e_int_max: &[f64; 3]) -> AntiWindup {
        let mut w = AntiWindup { e_int: *e_int, de_int: *e, clamped: [false; 3], held: [false; 3] };
        for k in 0..3 {
            let m = e_int_max[k];
            // not f64::clamp: that panics for a (not yet validated) negative bound
            w.e_int[k] = e_int[k].max(-m).min(m);
            w.clamped[k] = !(e_int[k] > -m && e_int[k] < m);
            w.held[k] = (e_int[k] >= m && e[k] > 0.0) || (e_int[k] <= -m && e[k] < 0.0);
            if w.held[k] {
                w.de_int[k] = 0.0;
            }
        }
        w
    }

    /// Mode 0: no loop, the integrator stands still and nothing is clamped.
    pub fn inactive(e_int: &[f64; 3]) -> AntiWindup {
        AntiWindup { e_int: *e_int, de_int: [0.0; 3], clamped: [false; 3], held: [false; 3] }
    }

    /// The tangent of the clamped integrator along `de_int` (zero on the clamped axes).
    pub fn d_e_int(&self, de_int: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| if self.clamped[k] { 0.0 } else { de_int[k] })
    }

    /// The tangent of d(e_int)/dt along the error's tangent `de` (zero on the held axes).
    pub fn d_de_int(&self, de: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| if self.held[k] { 0.0 } else { de[k] })
    }
}

/// dy/dt.
pub fn derivative(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> [f64; NS] {
    let ev = evaluate(mp, inp, t, y);
    let mut dy = [0.0; NS];
    dy[0] = y[I_PDOT];
    dy[1] = y[I_PDOT + 1];
    dy[2] = y[I_PDOT + 2];
    dy[3..3 + N].copy_from_slice(&ev.theta_s_dot);
    dy[3 + N..3 + 2 * N].copy_from_slice(&ev.theta_x_dot);
    dy[I_PDOT..I_PDOT + 3].copy_from_slice(&ev.pdd);
    dy[I_EINT..I_EINT + 3].copy_from_slice(&ev.windup.de_int);
    dy
}

/// Everything the FMU reports at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub pose: [f64; 3],
    pub v: [f64; 3],
    pub v_body: [f64; 3],
    pub a: [f64; 3],
    pub theta_s: [f64; N],
    pub theta_s_dot: [f64; N],
    pub theta_s_ddot: [f64; N],
    pub theta_x: [f64; N],
    pub theta_x_dot: [f64; N],
    pub theta_x_ddot: [f64; N],
    pub tau_applied: [f64; N],
    pub det_j_inx: f64,
    pub kinetic_energy: f64,
    pub power: f64,
    pub v_ref_eff: [f64; 3],
    pub e_int: [f64; 3],
    /// `der(e_int)`: the velocity error in mode 1, zero in mode 0.
    pub der_e_int: [f64; 3],
}

/// det J_inx for the square (3-caster) case; for N ≠ 3 the Gram determinant sqrt(det JᵀJ),
/// which is likewise zero exactly at the singular configurations.
pub fn det_j_inx(j: &[[f64; 3]; N]) -> f64 {
    if N == 3 {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            *row = j[i];
        }
        det(&m)
    } else {
        det(&gram(j)).max(0.0).sqrt()
    }
}

/// How far from singular the configuration is: |det J_inx| / ∏ ‖column j of J_inx‖ ∈ [0, 1]
/// (Hadamard's bound on the Gram determinant, square-rooted): 0 at a singular configuration,
/// 1 when the columns are orthogonal. Dimensionless, so one threshold fits every geometry.
pub fn conditioning(mp: &ModelParams, y: &[f64; NS]) -> f64 {
    let (q, _, _) = split(y);
    let jx = gen::j_inx(&mp.prepared(), &q);
    let g = gram(&jx);
    let norms: f64 = (0..3).map(|j| g[j][j]).product();
    let c = (det(&g).max(0.0) / norms).sqrt();
    if c.is_finite() {
        c.min(1.0)
    } else {
        0.0
    }
}

pub fn outputs(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> Outputs {
    let (q, pdot, e_int) = split(y);
    let p = &*mp.prepared();
    let ev = evaluate(mp, inp, t, y);
    let jx = gen::j_inx(p, &q);
    let js = gen::j_ins(p, &q);
    let g = gen::g_cs(p, &q, &pdot);
    let mut theta_s_ddot = [0.0; N];
    let mut theta_x_ddot = [0.0; N];
    for i in 0..N {
        theta_x_ddot[i] = dot(&jx[i], &ev.pdd) - g[i];
        theta_s_ddot[i] = dot(&js[i], &ev.pdd) - g[N + i];
    }
    let [(s, c)] = gen::sin_cos_batch([q[2]]); // the same bits on every platform
    let mut theta_s = [0.0; N];
    let mut theta_x = [0.0; N];
    theta_s.copy_from_slice(&q[3..3 + N]);
    theta_x.copy_from_slice(&q[3 + N..3 + 2 * N]);
    Outputs {
        pose: [q[0], q[1], q[2]],
        v: pdot,
        v_body: [c * pdot[0] + s * pdot[1], -s * pdot[0] + c * pdot[1], pdot[2]],
        a: ev.pdd,
        theta_s,
        theta_s_dot: ev.theta_s_dot,
        theta_s_ddot,
        theta_x,
        theta_x_dot: ev.theta_x_dot,
        theta_x_ddot,
        tau_applied: ev.tau,
        det_j_inx: det_j_inx(&jx),
        kinetic_energy: gen::kinetic_energy(p, &q, &pdot),
        power: dot(&ev.tau, &ev.theta_x_dot),
        v_ref_eff: inp.v_ref_at(t),
        e_int,
        der_e_int: ev.windup.de_int,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_parameters_follow_the_physical_parameters() {
        let mut mp = ModelParams::default();
        assert!(matches!(mp.prepared(), Cow::Borrowed(_)));
        mp.phys.d = 0.05;
        // Not refreshed yet: prepared now, from the new value.
        assert!(matches!(mp.prepared(), Cow::Owned(_)));
        assert_eq!(*mp.prepared(), mp.phys.prepare());
        mp.refresh();
        assert!(matches!(mp.prepared(), Cow::Borrowed(_)));
        assert_eq!(*mp.prepared(), mp.phys.prepare());
        // Derived, so not part of the value: a stale copy compares equal.
        let mut stale = mp;
        stale.prepared = Prepared::of(&Params::DEFAULT);
        assert_eq!(stale, mp);
    }
}
