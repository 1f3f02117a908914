//! Exact directional derivatives of the state derivative and of every output, for
//! `fmi2GetDirectionalDerivative` (ME and CS) and the Model Exchange Jacobian.
//!
//! Where the Jacobians come from: modelgen differentiates the derived model symbolically and
//! emits `rhs_jacobian` (the whole torque-mode right-hand side) and `terms_jacobian` (`J_inx`,
//! `J_ins`, `M_r`, `h_r`, `g_cs` with their partials). Torque mode uses the first directly;
//! the velocity loop (PI + damped inverse dynamics) and the outputs chain the second here by
//! the product rule and `d(A⁻¹) = −A⁻¹ dA A⁻¹` — exact to round-off, no finite differences.
//!
//! The sensed velocity of eq. (5) is `A⁺ A ṗ = ṗ` on the constraint manifold (A has full rank
//! everywhere, spec §2.4), so its derivative is `dṗ`.

use crate::control::{desired_acceleration, dls_gram};
use crate::linalg::{dot, mat_t_vec, mat_vec, Cholesky};
use crate::{det_j_inx, evaluate, Inputs, ModelParams, Outputs, I_EINT, I_PDOT, NS};
use c3p_generated::{self as gen, N_CASTERS as N, N_Q};

/// A direction in the knowns: the continuous states and the inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Direction {
    pub y: [f64; NS],
    pub tau: [f64; N],
    pub v_ref: [f64; 3],
    pub a_ref: [f64; 3],
}

/// Directional derivatives along a [`Direction`]: of the state derivative `ẏ` and of every
/// output (the fields of [`Outputs`] hold derivatives here).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    pub dy: [f64; NS],
    pub outputs: Outputs,
}

/// `Σ_m T[..][m] dq_m`.
/// `Σ_m T[..][m] dq_m` over the non-zero `dq_m` only (a Jacobian column has one).
fn along<const R: usize, const C: usize>(t: &[[[f64; N_Q]; C]; R], dq: &[f64; N_Q]) -> [[f64; C]; R] {
    let mut out = [[0.0; C]; R];
    for (m, &d) in dq.iter().enumerate().filter(|(_, d)| **d != 0.0) {
        for (o, row) in out.iter_mut().zip(t) {
            for (x, col) in o.iter_mut().zip(row) {
                *x += col[m] * d;
            }
        }
    }
    out
}

/// `Σ_m A[i][m] dq_m` over the non-zero `dq_m` only.
fn along_rows<const R: usize>(a: &[[f64; N_Q]; R], dq: &[f64; N_Q]) -> [f64; R] {
    let mut out = [0.0; R];
    for (m, &d) in dq.iter().enumerate().filter(|(_, d)| **d != 0.0) {
        for (o, row) in out.iter_mut().zip(a) {
            *o += row[m] * d;
        }
    }
    out
}

fn add<const K: usize>(a: &[f64; K], b: &[f64; K]) -> [f64; K] {
    let mut o = *a;
    for (x, y) in o.iter_mut().zip(b) {
        *x += y;
    }
    o
}

fn sub<const K: usize>(a: &[f64; K], b: &[f64; K]) -> [f64; K] {
    let mut o = *a;
    for (x, y) in o.iter_mut().zip(b) {
        *x -= y;
    }
    o
}

/// `d det[a0; a1; a2] = da0·(a1×a2) + a0·(da1×a2) + a0·(a1×da2)`: exact also where the matrix
/// is singular.
fn d_det3(a: &[[f64; 3]; 3], da: &[[f64; 3]; 3]) -> f64 {
    let cross =
        |u: &[f64; 3], v: &[f64; 3]| [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    dot(&da[0], &cross(&a[1], &a[2])) + dot(&a[0], &cross(&da[1], &a[2])) + dot(&a[0], &cross(&a[1], &da[2]))
}

/// Derivative of [`det_j_inx`] along `dj`.
pub fn d_det_j_inx(j: &[[f64; 3]; N], dj: &[[f64; 3]; N]) -> f64 {
    if N == 3 {
        let mut a = [[0.0; 3]; 3];
        let mut da = [[0.0; 3]; 3];
        a.copy_from_slice(&j[..3]);
        da.copy_from_slice(&dj[..3]);
        return d_det3(&a, &da);
    }
    // sqrt(det G), G = JᵀJ: d = d det G / (2 sqrt det G); not differentiable where it is zero.
    let g = crate::linalg::gram(j);
    let mut dg = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            dg[a][b] = (0..N).map(|i| dj[i][a] * j[i][b] + j[i][a] * dj[i][b]).sum();
        }
    }
    let s = det_j_inx(j);
    if s > 0.0 {
        d_det3(&g, &dg) / (2.0 * s)
    } else {
        0.0
    }
}

/// Everything the tangents at one point share: the values, the model terms and their
/// partials, and the factors of `M_r` and of the DLS matrix. Build it once with
/// [`Linearization::at`], then take as many directions as needed with [`Linearization::along`].
pub struct Linearization {
    mp: ModelParams,
    q: [f64; N_Q],
    a_ref: [f64; 3],
    /// The reference in effect (what the axes loop compares the wheels with).
    v_ref_eff: [f64; 3],
    t: f64,
    t_set: [f64; 3],
    phi: f64,
    pdot: [f64; 3],
    ev: crate::Eval,
    terms: gen::Terms,
    tj: gen::TermsJacobian,
    /// Torque mode: the emitted Jacobian of the right-hand side.
    rj: Option<gen::RhsJacobian>,
    /// Velocity loop: `p̈_d`, the factor of `M_r`, `M_r⁻¹ J_iᵀ` and the DLS factor.
    dls: Option<Dls>,
}

/// What every direction of the velocity loop's tangent shares.
#[derive(Clone, Debug)]
struct Dls {
    /// `M_r⁻¹ h_r`.
    minv_h: [f64; 3],
    /// `c = p̈_d + M_r⁻¹ h_r`.
    c: [f64; 3],
    /// The factor of `M_r`.
    chol_m: Cholesky<3>,
    /// `W = M_r⁻¹ J_iᵀ`.
    w: [[f64; 3]; N],
    /// The factor of the DLS matrix.
    chol_g: Cholesky<N>,
}

/// Number of inputs (`τ`, `v_ref`, `a_ref`), the other knowns beside the states.
pub const N_INPUTS: usize = N + 6;

impl Linearization {
    pub fn at(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS]) -> Linearization {
        let p = &*mp.prepared();
        let mut q = [0.0; N_Q];
        q.copy_from_slice(&y[..N_Q]);
        let pdot = [y[I_PDOT], y[I_PDOT + 1], y[I_PDOT + 2]];
        let ev = evaluate(mp, inp, t, y);
        let (terms, _, tj) = gen::terms_jacobian(p, &q, &pdot);
        let (rj, dls) = if mp.mode != 1 {
            // at the torque applied (after the limit)
            (Some(gen::rhs_jacobian(p, &q, &pdot, &ev.tau).1), None)
        } else {
            // The law as evaluated: the velocity error and the integrator as the anti-windup
            // hands it over (clamped to ±e_int_max).
            let e_int = &ev.windup.e_int;
            let pdd_d = desired_acceleration(&inp.a_ref, &ev.velocity_error, e_int, mp.k_p, mp.k_i);
            let dls = Cholesky::new(&terms.m_r).and_then(|chol| {
                let (w, g) = dls_gram(&terms.j_inx, &chol, mp.lambda2);
                let minv_h = chol.solve(&terms.h_r);
                Some(Dls { minv_h, c: add(&pdd_d, &minv_h), chol_m: chol, w, chol_g: g? })
            });
            (None, dls)
        };
        let v_ref_eff = inp.v_ref_at(t);
        Linearization {
            mp: *mp,
            q,
            a_ref: inp.a_ref,
            v_ref_eff,
            t,
            t_set: inp.t_set,
            phi: q[2],
            pdot,
            ev,
            terms,
            tj,
            rj,
            dls,
        }
    }

    /// The directional derivative of `ẏ` and of the outputs along `dir`. `t − t_set` enters
    /// through the reference in effect (zero in Model Exchange).
    pub fn along(&self, dir: &Direction) -> Tangent {
        let (dy, _, outputs) = self.parts(dir, true);
        Tangent { dy, outputs: outputs.expect("asked for") }
    }

    /// Only the derivative's tangent (what a Jacobian of `ẏ` needs).
    pub fn along_dy(&self, dir: &Direction) -> [f64; NS] {
        self.parts(dir, false).0
    }

    /// The tangents of `ẏ` and of the applied torques, without the other outputs (what a
    /// Jacobian chained through the torques needs, as the slip model's loop).
    pub fn along_dy_tau(&self, dir: &Direction) -> ([f64; NS], [f64; N]) {
        let (dy, dtau, _) = self.parts(dir, false);
        (dy, dtau)
    }

    /// The partials of the model terms at the point (`J_inx`, `J_ins`, `M_r`, `h_r`, `g_cs`).
    pub fn terms_jacobian(&self) -> &gen::TermsJacobian {
        &self.tj
    }

    fn parts(&self, dir: &Direction, with_outputs: bool) -> ([f64; NS], [f64; N], Option<Outputs>) {
        let (tj, pdot, ev) = (&self.tj, &self.pdot, &self.ev);
        let gen::Terms { j_inx: jx, j_ins: js, m_r: m, h_r: _ } = self.terms;
        let mut dq = [0.0; N_Q];
        dq.copy_from_slice(&dir.y[..N_Q]);
        let dv = [dir.y[I_PDOT], dir.y[I_PDOT + 1], dir.y[I_PDOT + 2]];
        let de_int = [dir.y[I_EINT], dir.y[I_EINT + 1], dir.y[I_EINT + 2]];
        let djx = along(&tj.d_j_inx_dq, &dq);
        let djs = along(&tj.d_j_ins_dq, &dq);
        let dm = along(&tj.d_m_r_dq, &dq);
        let dh = add(&along_rows(&tj.d_h_r_dq, &dq), &mat_vec(&tj.d_h_r_dpdot, &dv));
        let dv_ref_eff: [f64; 3] = std::array::from_fn(|k| dir.v_ref[k] + dir.a_ref[k] * (self.t - self.t_set[k]));

        let (dpdd, dtau, de) = match (&self.rj, &self.dls) {
            (Some(rj), _) => {
                // the input through the torque limit (slope 0 on a limited wheel)
                let dtau = ev.limit.d_tau(&dir.tau);
                let dpdd = add(
                    &add(&mat_vec(&rj.d_pdd_dq, &dq), &mat_vec(&rj.d_pdd_dpdot, &dv)),
                    &mat_vec(&rj.d_pdd_dtau, &dtau),
                );
                (dpdd, dtau, [0.0; 3])
            }
            (None, Some(dls)) => {
                let errors = (&dv_ref_eff, &dv, &de_int, &dir.a_ref);
                self.velocity_loop_tangent(dls, (&djx, &dm, &dh), errors)
            }
            (None, None) => ([f64::NAN; 3], [f64::NAN; N], self.ev.windup.d_de_int(&sub(&dv_ref_eff, &dv))),
        };
        let dtsd = add(&mat_vec(&djs, pdot), &mat_vec(&js, &dv));
        let dtxd = add(&mat_vec(&djx, pdot), &mat_vec(&jx, &dv));

        let mut dy = [0.0; NS];
        dy[..3].copy_from_slice(&dv);
        dy[3..3 + N].copy_from_slice(&dtsd);
        dy[3 + N..3 + 2 * N].copy_from_slice(&dtxd);
        dy[I_PDOT..I_PDOT + 3].copy_from_slice(&dpdd);
        dy[I_EINT..I_EINT + 3].copy_from_slice(&de);
        if !with_outputs {
            return (dy, dtau, None);
        }

        let dg = add(&along_rows(&tj.d_g_cs_dq, &dq), &mat_vec(&tj.d_g_cs_dpdot, &dv));
        let mut d_theta_s_ddot = [0.0; N];
        let mut d_theta_x_ddot = [0.0; N];
        for i in 0..N {
            d_theta_x_ddot[i] = dot(&djx[i], &ev.pdd) + dot(&jx[i], &dpdd) - dg[i];
            d_theta_s_ddot[i] = dot(&djs[i], &ev.pdd) + dot(&js[i], &dpdd) - dg[N + i];
        }
        let [(s, c)] = gen::sin_cos_batch([self.phi]);
        let dphi = dq[2];
        let v_body = [
            -s * dphi * pdot[0] + c * dphi * pdot[1] + c * dv[0] + s * dv[1],
            -c * dphi * pdot[0] - s * dphi * pdot[1] - s * dv[0] + c * dv[1],
            dv[2],
        ];
        let m_dv = mat_vec(&m, &dv);
        let dm_v = mat_vec(&dm, pdot);
        let mut d_theta_s = [0.0; N];
        let mut d_theta_x = [0.0; N];
        d_theta_s.copy_from_slice(&dq[3..3 + N]);
        d_theta_x.copy_from_slice(&dq[3 + N..3 + 2 * N]);
        let outputs = Outputs {
            pose: [dq[0], dq[1], dq[2]],
            v: dv,
            v_body,
            a: dpdd,
            theta_s: d_theta_s,
            theta_s_dot: dtsd,
            theta_s_ddot: d_theta_s_ddot,
            theta_x: d_theta_x,
            theta_x_dot: dtxd,
            theta_x_ddot: d_theta_x_ddot,
            tau_applied: dtau,
            det_j_inx: d_det_j_inx(&jx, &djx),
            kinetic_energy: dot(pdot, &m_dv) + 0.5 * dot(pdot, &dm_v),
            power: dot(&dtau, &ev.theta_x_dot) + dot(&ev.tau, &dtxd),
            power_drive: dot(&dtau, &ev.theta_x_dot) + dot(&ev.tau, &dtxd),
            power_dissipated: {
                let (_, d_dq, d_dpdot) = gen::dissipated_power(&self.mp.prepared(), &self.q, pdot);
                dot(&d_dq, &dq) + dot(&d_dpdot, &dv)
            },
            // parameters only
            normal_load: [0.0; N],
            v_ref_eff: dv_ref_eff,
            e_int: de_int,
            der_e_int: de,
        };
        (dy, dtau, Some(outputs))
    }

    /// Mode 1: `p̈_d = a_ref + K_p e + K_i ∫e`, `τ_DLS = G⁻¹ J (p̈_d + M⁻¹h)` with
    /// `G = J M⁻¹ Jᵀ + λ² I`, the axes loop `τ_cmd = τ_DLS + k_ax J (v_ref − ṗ)`, the limit
    /// `τ = clamp(τ_cmd, ±τ_max)`, and `p̈ = M⁻¹ (Jᵀτ − h)`, differentiated:
    /// `dτ_DLS = G⁻¹ (db − dG τ_DLS)`, `dτ_cmd = dτ_DLS + k_ax (dJ (v_ref − ṗ) + J (dv_ref − dṗ))`,
    /// `dτ = dτ_cmd` but 0 on a limited wheel, `dp̈ = M⁻¹ (dJᵀτ + Jᵀdτ − dh − dM p̈)`. `∫e` is the
    /// integrator as the anti-windup hands it over (slope 0 on a clamped axis), and the returned
    /// `d(d(e_int)/dt)` is zero on an axis whose integration is held.
    fn velocity_loop_tangent(
        &self,
        Dls { minv_h, c, chol_m: chol, w, chol_g: g }: &Dls,
        (djx, dm, dh): (&[[f64; 3]; N], &[[f64; 3]; 3], &[f64; 3]),
        (dv_ref_eff, dv, de_int, da_ref): (&[f64; 3], &[f64; 3], &[f64; 3], &[f64; 3]),
    ) -> ([f64; 3], [f64; N], [f64; 3]) {
        let mp = &self.mp;
        let (jx, tau, pdd) = (&self.terms.j_inx, &self.ev.tau_dls, &self.ev.pdd);
        let de = sub(dv_ref_eff, dv);
        let de_int_law = self.ev.windup.d_e_int(de_int);
        let dpdd_d: [f64; 3] = std::array::from_fn(|k| da_ref[k] + mp.k_p * de[k] + mp.k_i * de_int_law[k]);
        let dc = add(&dpdd_d, &chol.solve(&sub(dh, &mat_vec(dm, minv_h))));
        let mut rhs: [f64; N] = std::array::from_fn(|i| dot(&jx[i], &dc));
        // The configuration terms (zero along directions that leave q alone):
        // dW_j = M⁻¹ (dJ_jᵀ − dM W_j), dG_ij = dJ_i·W_j + J_i·dW_j, db_i += dJ_i·c.
        let moves_q = djx.iter().flatten().chain(dm.iter().flatten()).any(|&x| x != 0.0);
        if moves_q {
            let dw: [[f64; 3]; N] = std::array::from_fn(|j| chol.solve(&sub(&djx[j], &mat_vec(dm, &w[j]))));
            for i in 0..N {
                let dg_tau: f64 = (0..N).map(|j| (dot(&djx[i], &w[j]) + dot(&jx[i], &dw[j])) * tau[j]).sum();
                rhs[i] += dot(&djx[i], c) - dg_tau;
            }
        }
        let mut dtau = g.solve(&rhs);
        if mp.k_ax != 0.0 {
            let lag = sub(&self.v_ref_eff, &self.pdot);
            let dlag = sub(dv_ref_eff, dv);
            for i in 0..N {
                dtau[i] += mp.k_ax * (dot(&djx[i], &lag) + dot(&jx[i], &dlag));
            }
        }
        let dtau = self.ev.limit.d_tau(&dtau);
        let tau = &self.ev.tau; // applied
        let f = add(&mat_t_vec(djx, tau), &mat_t_vec(jx, &dtau));
        let dpdd = chol.solve(&sub(&sub(&f, dh), &mat_vec(dm, pdd)));
        (dpdd, dtau, self.ev.windup.d_de_int(&de))
    }

    /// The full Jacobian of `ẏ`: `∂ẏ/∂y` (NS × NS) and `∂ẏ/∂(τ, v_ref, a_ref)` (NS × N_INPUTS).
    /// Torque mode: the columns of the emitted `rhs_jacobian`; the velocity loop with `λ² > 0`:
    /// the emitted `loop_jacobian` (the whole loop differentiated in the generator); otherwise
    /// one chained direction per column.
    pub fn state_jacobian(&self) -> ([[f64; NS]; NS], [[f64; N_INPUTS]; NS]) {
        // the emitted loop Jacobian is that of the DLS law alone: not with the axes loop or a
        // limited wheel
        if self.mp.mode == 1 && self.mp.lambda2 > 0.0 && self.mp.k_ax == 0.0 && !self.ev.limit.any() {
            return self.loop_state_jacobian();
        }
        self.chained_state_jacobian()
    }

    /// The velocity loop's full Jacobian from the emitted `loop_jacobian`.
    pub fn loop_state_jacobian(&self) -> ([[f64; NS]; NS], [[f64; N_INPUTS]; NS]) {
        let mp = &self.mp;
        let windup = &self.ev.windup;
        let v_ref: [f64; 3] = std::array::from_fn(|k| self.ev.velocity_error[k] + self.pdot[k]);
        let lj = gen::loop_jacobian(
            &mp.prepared(),
            &self.q,
            &self.pdot,
            &windup.e_int,
            &v_ref,
            &self.a_ref,
            &[mp.k_p, mp.k_i, mp.lambda2],
        );
        let gen::Terms { j_inx: jx, j_ins: js, .. } = self.terms;
        let mut a = [[0.0; NS]; NS];
        let mut b = [[0.0; N_INPUTS]; NS];
        // Loop columns: q, ṗ, e_int, then the inputs v_ref and a_ref.
        let state_col = |c: usize| {
            if c < N_Q {
                c
            } else if c < N_Q + 3 {
                I_PDOT + c - N_Q
            } else {
                I_EINT + c - N_Q - 3
            }
        };
        // The integrator's columns vanish on the axes the anti-windup clamps.
        let clamped = |c: usize| c >= N_Q + 3 && windup.clamped[c - N_Q - 3];
        for c in (0..N_Q + 6).filter(|&c| !clamped(c)) {
            for k in 0..3 {
                a[I_PDOT + k][state_col(c)] = lj.d_pdd[k][c];
            }
        }
        for k in 0..3 {
            a[k][I_PDOT + k] = 1.0;
            // d(e_int)/dt = v_ref_eff − ṗ, or 0 where the integration is held.
            let slope = if windup.held[k] { 0.0 } else { 1.0 };
            a[I_EINT + k][I_PDOT + k] = -slope;
            b[I_EINT + k][N + k] = slope;
            for r in 0..3 {
                b[I_PDOT + r][N + k] = lj.d_pdd[r][N_Q + 6 + k];
                // a_ref also moves the reference in effect by (t − t_set) in Co-Simulation.
                b[I_PDOT + r][N + 3 + k] =
                    lj.d_pdd[r][N_Q + 9 + k] + (self.t - self.t_set[k]) * lj.d_pdd[r][N_Q + 6 + k];
            }
            b[I_EINT + k][N + 3 + k] = slope * (self.t - self.t_set[k]);
        }
        for i in 0..N {
            for m in 0..N_Q {
                a[3 + i][m] = lj.d_theta_s_dot_dq[i][m];
                a[3 + N + i][m] = lj.d_theta_x_dot_dq[i][m];
            }
            for k in 0..3 {
                a[3 + i][I_PDOT + k] = js[i][k];
                a[3 + N + i][I_PDOT + k] = jx[i][k];
            }
        }
        (a, b)
    }

    /// One chained direction ([`Linearization::along_dy`]) per column.
    pub fn chained_state_jacobian(&self) -> ([[f64; NS]; NS], [[f64; N_INPUTS]; NS]) {
        let mut a = [[0.0; NS]; NS];
        let mut b = [[0.0; N_INPUTS]; NS];
        // Columns of the coordinates nothing depends on (X, Y, θx here) are zero.
        let t = &gen::TERMS_JACOBIAN_NZ;
        let active = |m: usize| {
            t.d_j_inx_dq.iter().chain(&t.d_j_ins_dq).chain(&t.d_m_r_dq).flatten().any(|c| c[m])
                || t.d_h_r_dq.iter().chain(&t.d_g_cs_dq).any(|c| c[m])
        };
        for j in (0..NS).filter(|&j| j >= N_Q || active(j)) {
            let mut dir = Direction::default();
            dir.y[j] = 1.0;
            let dy = self.along_dy(&dir);
            for i in 0..NS {
                a[i][j] = dy[i];
            }
        }
        for j in 0..N_INPUTS {
            let mut dir = Direction::default();
            match j {
                _ if j < N => dir.tau[j] = 1.0,
                _ if j < N + 3 => dir.v_ref[j - N] = 1.0,
                _ => dir.a_ref[j - N - 3] = 1.0,
            }
            let dy = self.along_dy(&dir);
            for i in 0..NS {
                b[i][j] = dy[i];
            }
        }
        (a, b)
    }
}

/// The directional derivative of `ẏ` and of the outputs at `(t, y)` with the held inputs.
pub fn tangent(mp: &ModelParams, inp: &Inputs, t: f64, y: &[f64; NS], dir: &Direction) -> Tangent {
    Linearization::at(mp, inp, t, y).along(dir)
}

#[cfg(test)]
mod tests {
    //! The tangents against 4th-order central differences of the runtime's own `derivative`
    //! and `outputs` (a consistency check; the independent reference is in `tests/`).
    use super::*;
    use crate::{derivative, outputs};

    fn flat(o: &Outputs) -> Vec<f64> {
        let mut v: Vec<f64> = o.pose.iter().chain(&o.v).chain(&o.v_body).chain(&o.a).copied().collect();
        for a in [o.theta_s, o.theta_s_dot, o.theta_s_ddot, o.theta_x, o.theta_x_dot, o.theta_x_ddot, o.tau_applied] {
            v.extend(a);
        }
        v.extend([o.det_j_inx, o.kinetic_energy, o.power, o.power_drive, o.power_dissipated]);
        v.extend(o.normal_load);
        v.extend(o.v_ref_eff.iter().chain(&o.e_int).chain(&o.der_e_int));
        v
    }

    fn all(mp: &ModelParams, inp: &Inputs, y: &[f64; NS]) -> Vec<f64> {
        let mut v = derivative(mp, inp, 0.3, y).to_vec();
        v.extend(flat(&outputs(mp, inp, 0.3, y)));
        v
    }

    fn check(mode: i32, y: [f64; NS], seed: u64) {
        check_with(&ModelParams { mode, k_p: 3.0, k_i: 2.0, ..Default::default() }, y, seed);
    }

    fn check_with(mp: &ModelParams, y: [f64; NS], seed: u64) {
        let (mp, mode) = (*mp, mp.mode);
        let mut inp = Inputs::new(0.1);
        inp.tau = [0.3, -0.2, 0.5];
        inp.v_ref = [0.4, -0.3, 0.2];
        inp.a_ref = [0.1, 0.2, -0.3];
        let mut r = seed;
        let mut rnd = || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r % 2000) as f64 / 1000.0 - 1.0
        };
        let mut dir = Direction::default();
        for v in dir.y.iter_mut() {
            *v = rnd();
        }
        for k in 0..3 {
            dir.tau[k] = rnd();
            dir.v_ref[k] = rnd();
            dir.a_ref[k] = rnd();
        }
        let tg = tangent(&mp, &inp, 0.3, &y, &dir);
        let mut got = tg.dy.to_vec();
        got.extend(flat(&tg.outputs));
        let h = 1e-4;
        let at = |s: f64| {
            let mut yy = y;
            for (a, b) in yy.iter_mut().zip(&dir.y) {
                *a += s * h * b;
            }
            let mut ii = inp;
            for k in 0..3 {
                ii.tau[k] += s * h * dir.tau[k];
                ii.v_ref[k] += s * h * dir.v_ref[k];
                ii.a_ref[k] += s * h * dir.a_ref[k];
            }
            all(&mp, &ii, &yy)
        };
        let (a, b, c, d) = (at(-2.0), at(-1.0), at(1.0), at(2.0));
        for i in 0..got.len() {
            let want = (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h);
            let tol = 1e-6 * want.abs().max(1.0);
            assert!((got[i] - want).abs() < tol, "mode {mode}, entry {i}: tangent {:e}, differences {want:e}", got[i]);
        }
    }

    #[test]
    fn the_emitted_loop_jacobian_is_the_chained_one() {
        let mp = ModelParams { mode: 1, k_p: 3.0, k_i: 2.5, lambda2: 2e-2, ..Default::default() };
        let mut inp = Inputs::new(0.1);
        inp.v_ref = [0.4, -0.3, 0.2];
        inp.a_ref = [0.1, 0.2, -0.3];
        let mut y = [0.0; NS];
        for (k, start) in [0.3, 1.7, -2.9].into_iter().enumerate() {
            for (i, v) in y.iter_mut().enumerate() {
                *v = start + 0.37 * i as f64 * (k as f64 + 1.0);
            }
            let l = Linearization::at(&mp, &inp, 0.35, &y);
            let (a, b) = l.loop_state_jacobian();
            let (a2, b2) = l.chained_state_jacobian();
            let scale = a2.iter().flatten().chain(b2.iter().flatten()).fold(1.0f64, |m, x| m.max(x.abs()));
            for (x, z) in
                a.iter().flatten().chain(b.iter().flatten()).zip(a2.iter().flatten().chain(b2.iter().flatten()))
            {
                assert!((x - z).abs() <= 1e-11 * scale, "emitted {x:e}, chained {z:e}");
            }
        }
    }

    /// The real robot (c3p-model.md §10): every extension on, the axes loop on, and the torque
    /// limit cutting one wheel's command, in both modes: the tangents (directional and the full
    /// Jacobians) are those of the function evaluated, with slope 0 on the limited wheel.
    #[test]
    fn tangents_match_differences_for_the_real_robot_with_a_limited_wheel() {
        let phys = c3p_generated::Params {
            x_g: 0.04,
            y_g: -0.03,
            b_s: 0.05,
            f_s: 0.2,
            b_x: 0.02,
            f_x: 0.1,
            c_rr: 0.01,
            omega_c: 0.5,
            ..c3p_generated::Params::DEFAULT
        };
        let y = {
            let mut y = [0.0; NS];
            y.copy_from_slice(&[0.3, -0.2, 0.7, 0.9, -1.3, 2.2, 0.1, 0.2, 0.3, 0.25, -0.15, 0.3, 0.02, -0.01, 0.03]);
            y
        };
        let mut inp = Inputs::new(0.1);
        inp.tau = [0.3, -0.2, 0.5];
        inp.v_ref = [0.4, -0.3, 0.2];
        inp.a_ref = [0.1, 0.2, -0.3];
        for mode in [0, 1] {
            let mut mp = ModelParams { mode, k_p: 3.0, k_i: 2.0, k_ax: 0.7, phys, ..Default::default() };
            mp.refresh();
            // a limit between the two largest commands: one wheel limited, away from the kink
            let mut mags = evaluate(&mp, &inp, 0.3, &y).tau.map(f64::abs);
            mags.sort_by(f64::total_cmp);
            mp.tau_max = 0.5 * (mags[N - 1] + mags[N - 2]);
            let ev = evaluate(&mp, &inp, 0.3, &y);
            assert_eq!(ev.limit.limited.iter().filter(|&&l| l).count(), 1, "mode {mode}: one wheel limited");
            assert!(outputs(&mp, &inp, 0.3, &y).power_dissipated > 0.0);
            for seed in [41, 42, 43] {
                check_with(&mp, y, seed);
            }
            let (a, b) = Linearization::at(&mp, &inp, 0.3, &y).state_jacobian();
            let h = 1e-5;
            let cols = (0..NS).map(|j| (j, None)).chain((0..N_INPUTS).map(|j| (j, Some(()))));
            for (j, input) in cols {
                let at = |s: f64| {
                    let (mut yy, mut ii) = (y, inp);
                    match (input, j) {
                        (None, _) => yy[j] += s * h,
                        (Some(_), _) if j < N => ii.tau[j] += s * h,
                        (Some(_), _) if j < N + 3 => ii.v_ref[j - N] += s * h,
                        (Some(_), _) => ii.a_ref[j - N - 3] += s * h,
                    }
                    derivative(&mp, &ii, 0.3, &yy)
                };
                let (lo, hi) = (at(-1.0), at(1.0));
                for i in 0..NS {
                    let want = (hi[i] - lo[i]) / (2.0 * h);
                    let got = if input.is_none() { a[i][j] } else { b[i][j] };
                    assert!(
                        (got - want).abs() < 1e-6 * want.abs().max(1.0),
                        "mode {mode}: d ydot[{i}] / d {}[{j}] = {got:e}, differences {want:e}",
                        if input.is_none() { "y" } else { "u" }
                    );
                }
            }
        }
    }

    /// The anti-windup on every axis at once: X clamped with its integration held (error
    /// outwards), Y clamped but integrating back (error inwards), φ free inside its bound.
    /// The tangent is that of the function evaluated, so it must match the differences (the
    /// points are away from the kinks), directional and through the full Jacobian.
    #[test]
    fn tangents_match_differences_while_the_anti_windup_acts() {
        let mp = ModelParams { mode: 1, k_p: 3.0, k_i: 2.0, e_int_max: [0.05, 0.08, 0.5], ..Default::default() };
        let mut y = [0.0; NS];
        let start = [0.3, -0.2, 0.7, 0.9, -1.3, 2.2, 0.1, 0.2, 0.3, 0.25, -0.15, 0.3, 0.2, 0.3, 0.1];
        y.copy_from_slice(&start);
        // the errors at t = 0.3 with check's inputs: v_ref + a_ref (0.3 − 0.1) − ṗ
        let inp = {
            let mut i = Inputs::new(0.1);
            i.v_ref = [0.4, -0.3, 0.2];
            i.a_ref = [0.1, 0.2, -0.3];
            i
        };
        let ev = evaluate(&mp, &inp, 0.3, &y);
        assert_eq!(ev.windup.clamped, [true, true, false]);
        assert_eq!(ev.windup.held, [true, false, false]);
        for seed in [31, 32, 33] {
            check_with(&mp, y, seed);
        }
        // The full Jacobians, emitted (λ² > 0) and chained, against differences of ẏ.
        for lambda2 in [0.0, 2e-2] {
            let mp = ModelParams { lambda2, ..mp };
            let (a, b) = Linearization::at(&mp, &inp, 0.3, &y).state_jacobian();
            let h = 1e-5;
            for j in 0..NS {
                let at = |s: f64| {
                    let mut yy = y;
                    yy[j] += s * h;
                    derivative(&mp, &inp, 0.3, &yy)
                };
                let (lo, hi) = (at(-1.0), at(1.0));
                for i in 0..NS {
                    let want = (hi[i] - lo[i]) / (2.0 * h);
                    let tol = 1e-6 * want.abs().max(1.0);
                    assert!(
                        (a[i][j] - want).abs() < tol,
                        "lambda2 {lambda2}: d ydot[{i}] / d y[{j}] = {:e}, differences {want:e}",
                        a[i][j]
                    );
                }
            }
            for j in 0..N_INPUTS {
                let at = |s: f64| {
                    let mut ii = inp;
                    match j {
                        _ if j < N => ii.tau[j] += s * h,
                        _ if j < N + 3 => ii.v_ref[j - N] += s * h,
                        _ => ii.a_ref[j - N - 3] += s * h,
                    }
                    derivative(&mp, &ii, 0.3, &y)
                };
                let (lo, hi) = (at(-1.0), at(1.0));
                for i in 0..NS {
                    let want = (hi[i] - lo[i]) / (2.0 * h);
                    let tol = 1e-6 * want.abs().max(1.0);
                    assert!(
                        (b[i][j] - want).abs() < tol,
                        "lambda2 {lambda2}: d ydot[{i}] / d u[{j}] = {:e}, differences {want:e}",
                        b[i][j]
                    );
                }
            }
        }
    }

    #[test]
    fn tangents_match_differences_in_both_modes() {
        let mut y = [0.0; NS];
        let start = [0.3, -0.2, 0.7, 0.9, -1.3, 2.2, 0.1, 0.2, 0.3, 0.25, -0.15, 0.3, 0.05, -0.02, 0.01];
        y.copy_from_slice(&start);
        for (mode, seed) in [(0, 11), (1, 12), (0, 13), (1, 14)] {
            check(mode, y, seed);
        }
        // a regular configuration far from the singular set, and the fig9 start (135°)
        let mut y9 = [0.0; NS];
        for i in 0..N {
            y9[3 + i] = 135f64.to_radians();
        }
        y9[I_PDOT] = 0.3;
        y9[I_PDOT + 1] = 0.3;
        check(1, y9, 21);
        check(0, y9, 22);
    }
}
