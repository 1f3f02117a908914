//! The velocity loop of \[P\] Fig. 4: sensed forward kinematics (eq. 5), PI on the platform
//! velocity, and the dynamically consistent damped-least-squares inverse dynamics of spec §6.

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
