//! The velocity loop of \[P\] Fig. 4: sensed forward kinematics (eq. 5), PI on the platform
//! velocity, the dynamically consistent damped-least-squares inverse dynamics of spec §6, the
//! axes-level wheel-velocity loop and the torque limit (c3p-model.md §10.3).

use crate::linalg::{from_na, to_na, Cholesky};
use c3p_generated::N_CASTERS as N;
use nalgebra::{SMatrix, SVector};

/// ṗ_meas = A⁺ [θ̇x; θ̇s], A = [J_inx; J_ins] (2N×3, full rank everywhere, spec §2.4), by the
/// normal equations (AᵀA) ṗ = Aᵀ [θ̇x; θ̇s]. `None` only for non-finite input.
pub fn sensed_velocity(
    j_inx: &[[f64; 3]; N],
    j_ins: &[[f64; 3]; N],
    theta_x_dot: &[f64; N],
    theta_s_dot: &[f64; N],
) -> Option<[f64; 3]> {
    let (jx, js) = (to_na(j_inx), to_na(j_ins));
    let ata = jx.tr_mul(&jx) + js.tr_mul(&js);
    let b = jx.tr_mul(&SVector::from(*theta_x_dot)) + js.tr_mul(&SVector::from(*theta_s_dot));
    Some(Cholesky::from_na(ata)?.solve(&b.into()))
}

/// τ = (J M_r⁻¹ Jᵀ + λ² I)⁻¹ J (p̈_d + M_r⁻¹ h_r), J = J_inx. Also returns the Cholesky factor
/// of M_r so the caller can reuse it for the forward dynamics.
///
/// With λ² = 0 this is the exact computed torque where J_inx is regular; at an exact
/// singularity (G not positive definite) a relative damping of 1e-12·tr(G)/N keeps it finite.
pub fn dls_torque(
    j_inx: &[[f64; 3]; N],
    m_r: &Cholesky<3>,
    h_r: &[f64; 3],
    pdd_desired: &[f64; 3],
    lambda2: f64,
) -> [f64; N] {
    let (_, g) = dls_gram(j_inx, m_r, lambda2);
    let acc = SVector::from(*pdd_desired) + SVector::from(m_r.solve(h_r));
    let b: [f64; N] = (to_na(j_inx) * acc).into();
    match g {
        Some(c) => c.solve(&b),
        None => [f64::NAN; N],
    }
}

/// The columns `M_r⁻¹ J_iᵀ` and the factor of the DLS matrix `J M_r⁻¹ Jᵀ + λ² I`; at an exact
/// singularity (not positive definite) with the relative damping 1e-12·tr/N added. `None`
/// only for non-finite input.
pub fn dls_gram(j_inx: &[[f64; 3]; N], m_r: &Cholesky<3>, lambda2: f64) -> ([[f64; 3]; N], Option<Cholesky<N>>) {
    let j = to_na(j_inx);
    // M_r⁻¹ Jᵀ (3×N); its column i is M_r⁻¹ J_iᵀ, row i of the returned array.
    let minv_jt = m_r.solve_na(&j.transpose());
    let cols = from_na(&minv_jt.transpose());
    let mut g: SMatrix<f64, N, N> = j * minv_jt;
    for i in 0..N {
        g[(i, i)] += lambda2;
    }
    if let Some(c) = Cholesky::from_na(g) {
        return (cols, Some(c));
    }
    let eps = 1e-12 * (g.trace() / N as f64).max(f64::MIN_POSITIVE);
    for i in 0..N {
        g[(i, i)] += eps;
    }
    (cols, Cholesky::from_na(g))
}

/// The PI law: p̈_d = a_ref + K_p e + K_i ∫e.
pub fn desired_acceleration(a_ref: &[f64; 3], e: &[f64; 3], e_int: &[f64; 3], k_p: f64, k_i: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for k in 0..3 {
        out[k] = a_ref[k] + k_p * e[k] + k_i * e_int[k];
    }
    out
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

/// The axes-level loop of \[P\] Fig. 4 (c3p-model.md §10.3): `τ_cmd = τ_DLS + k_ax (J_inx ṗ_d − θ̇x)`
/// with `ṗ_d` the reference in effect. With `k_ax = 0` (the default) `τ_DLS`, bit for bit.
pub fn axes_loop(
    tau_dls: &[f64; N],
    k_ax: f64,
    j_inx: &[[f64; 3]; N],
    v_ref: &[f64; 3],
    theta_x_dot: &[f64; N],
) -> [f64; N] {
    if k_ax == 0.0 {
        return *tau_dls;
    }
    std::array::from_fn(|i| {
        let wheel_ref: f64 = (0..3).map(|k| j_inx[i][k] * v_ref[k]).sum();
        tau_dls[i] + k_ax * (wheel_ref - theta_x_dot[i])
    })
}

/// The wheel torque limit (`tau_max`, c3p-model.md §10.3), in both modes: `τ = clamp(τ_cmd,
/// −τ_max, τ_max)` per wheel. With the default (the largest double: no limit) `τ_cmd`, bit for
/// bit. Its slope (for the exact tangent) is that of the piece evaluated: 0 on a wheel whose
/// command exceeds the limit, else 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimit {
    /// The torque applied to the wheels.
    pub tau: [f64; N],
    /// Per wheel: the limit cuts the command (|τ_cmd| > τ_max).
    pub limited: [bool; N],
}

impl TorqueLimit {
    pub fn of(tau_cmd: &[f64; N], tau_max: f64) -> TorqueLimit {
        let mut l = TorqueLimit { tau: *tau_cmd, limited: [false; N] };
        // the default (and a not yet validated NaN) is no limit
        if tau_max.is_nan() || tau_max >= f64::MAX {
            return l;
        }
        for i in 0..N {
            // not f64::clamp: that panics for a (not yet validated) negative bound
            if tau_cmd[i].abs() > tau_max {
                l.tau[i] = tau_max.copysign(tau_cmd[i]);
                l.limited[i] = true;
            }
        }
        l
    }

    /// The tangent of the applied torque along the command's tangent (zero on limited wheels).
    pub fn d_tau(&self, d_tau_cmd: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|i| if self.limited[i] { 0.0 } else { d_tau_cmd[i] })
    }

    pub fn any(&self) -> bool {
        self.limited.iter().any(|&l| l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_cuts_at_the_bound_and_the_default_is_the_identity() {
        let cmd: [f64; N] = std::array::from_fn(|i| [2.5, -0.4, -3.0, 1.0, 0.2, -7.0][i % 6]);
        let same = TorqueLimit::of(&cmd, f64::MAX);
        assert_eq!(same.tau.map(f64::to_bits), cmd.map(f64::to_bits));
        assert!(!same.any());
        let l = TorqueLimit::of(&cmd, 1.0);
        for i in 0..N {
            assert_eq!(l.tau[i], cmd[i].clamp(-1.0, 1.0));
            assert_eq!(l.limited[i], cmd[i].abs() > 1.0);
        }
        assert_eq!(l.d_tau(&[1.0; N]), std::array::from_fn(|i| if cmd[i].abs() > 1.0 { 0.0 } else { 1.0 }));
        let nan = TorqueLimit::of(&[f64::NAN; N], 1.0);
        assert!(nan.tau.iter().all(|v| v.is_nan()), "a NaN command stays NaN (caught by the callers)");
    }

    #[test]
    fn the_axes_loop_adds_the_wheel_velocity_error() {
        let j: [[f64; 3]; N] = std::array::from_fn(|i| [1.0 + i as f64, -0.5, 0.25]);
        let tau = [0.1; N];
        assert_eq!(axes_loop(&tau, 0.0, &j, &[1.0, 2.0, 3.0], &[9.0; N]), tau);
        let out = axes_loop(&tau, 2.0, &j, &[1.0, 2.0, 3.0], &[0.5; N]);
        for i in 0..N {
            let w = j[i][0] * 1.0 + j[i][1] * 2.0 + j[i][2] * 3.0;
            assert!((out[i] - (0.1 + 2.0 * (w - 0.5))).abs() < 1e-15);
        }
    }
}
