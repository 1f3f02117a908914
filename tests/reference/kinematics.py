"""Kinematics of the C3P, written straight from c3p-model.md §1-§2 (world-frame velocities).

Generalized coordinates q = (X, Y, phi, ts1, ts2, ts3, tx1, tx2, tx3); platform velocity
pdot = (Xdot, Ydot, phidot).  All functions take phi (float) and ts (3 steering angles) so that
the complex step can be used on them (numpy ufuncs only).
"""
from __future__ import annotations

import numpy as np

from .params import ALPHA, Params, DEFAULT

_ALPHA = np.array(ALPHA)


def beta(phi, ts):
    """Leg headings beta_i = phi + theta_s_i."""
    return phi + np.asarray(ts)


def w_vec(phi, ts):
    """Rolling directions w_i = (-sin beta_i, cos beta_i), rows."""
    b = beta(phi, ts)
    return np.stack([-np.sin(b), np.cos(b)], axis=1)


def a_vec(phi, ts):
    """Axle directions a_i = (cos beta_i, sin beta_i), rows."""
    b = beta(phi, ts)
    return np.stack([np.cos(b), np.sin(b)], axis=1)


def n_w(phi, ts, P: Params = DEFAULT):
    """Hip-line rows n_w,i = [w_i, h cos(alpha_i - ts_i)] (= r J_inx,i)."""
    ts = np.asarray(ts)
    return np.column_stack([w_vec(phi, ts), P.h * np.cos(_ALPHA - ts)])


def n_a(phi, ts, P: Params = DEFAULT):
    """Rows n_a,i = [a_i, -h sin(alpha_i - ts_i)], with v_Hi . a_i = n_a,i . pdot."""
    ts = np.asarray(ts)
    return np.column_stack([a_vec(phi, ts), -P.h * np.sin(_ALPHA - ts)])


def J_inx(phi, ts, P: Params = DEFAULT):
    """Eq. (2): theta_x_dot = J_inx pdot.  Row i = (1/r)[-sin b, cos b, h cos(alpha - ts)]."""
    ts = np.asarray(ts)
    b = beta(phi, ts)
    return (1.0 / P.r) * np.column_stack([-np.sin(b), np.cos(b), P.h * np.cos(_ALPHA - ts)])


def J_ins(phi, ts, P: Params = DEFAULT):
    """Eq. (3): theta_s_dot = J_ins pdot.  Row i = -(1/d)[cos b, sin b, -h sin(alpha - ts) + d]."""
    ts = np.asarray(ts)
    b = beta(phi, ts)
    return (-1.0 / P.d) * np.column_stack(
        [np.cos(b), np.sin(b), -P.h * np.sin(_ALPHA - ts) + P.d]
    )


def J_inc(phi, ts, P: Params = DEFAULT):
    """Corrected eq. (4) (spec §2.3): contact-point yaw rate = J_ins + [0 0 1]."""
    return J_ins(phi, ts, P) + np.array([0.0, 0.0, 1.0])


def A_stack(phi, ts, P: Params = DEFAULT):
    """A = [J_inx; J_ins] (6x3)."""
    return np.vstack([J_inx(phi, ts, P), J_ins(phi, ts, P)])


def S_matrix(phi, ts, P: Params = DEFAULT):
    """qdot = S pdot, S = [I3; J_ins; J_inx] (9x3), coordinate order of q."""
    return np.vstack([np.eye(3), J_ins(phi, ts, P), J_inx(phi, ts, P)])


def det_J_inx(phi, ts, P: Params = DEFAULT) -> float:
    return float(np.linalg.det(J_inx(phi, ts, P)))


def det_J_inx_formula(ts, P: Params = DEFAULT) -> float:
    """Spec §2.2 closed form (body frame == world frame for the determinant)."""
    t1, t2, t3 = ts
    s3 = np.sqrt(3.0)
    val = (
        1.5 * np.sin(t3) * np.sin(t1 - t2)
        + s3 * np.sin(t3) * np.cos(t1) * np.cos(t2)
        - (s3 / 2.0) * np.sin(t1 + t2) * np.cos(t3)
    )
    return float(val * P.h / P.r**3)


def forward_kinematics(phi, ts, qxdot, qsdot, P: Params = DEFAULT):
    """Eq. (5): pdot = J_fx qxdot + J_fs qsdot with [J_fx J_fs] = A^+ = (A^T A)^-1 A^T.

    Returns (pdot, residual) where residual = (I - A A^+)[qxdot; qsdot] is the slip indicator."""
    A = A_stack(phi, ts, P)
    Ap = np.linalg.solve(A.T @ A, A.T)
    qd = np.concatenate([qxdot, qsdot])
    pd = Ap @ qd
    return pd, qd - A @ pd


def forward_jacobians(phi, ts, P: Params = DEFAULT):
    """(J_fx, J_fs) of eq. (5)."""
    A = A_stack(phi, ts, P)
    Ap = np.linalg.solve(A.T @ A, A.T)
    return Ap[:, :3], Ap[:, 3:]


def leg_rates(phi, ts, pdot, P: Params = DEFAULT):
    """(Omega, theta_s_dot): Omega_i = -(n_a,i . pdot)/d, theta_s_dot_i = Omega_i - phidot."""
    pdot = np.asarray(pdot)
    Om = -(n_a(phi, ts, P) @ pdot) / P.d
    return Om, Om - pdot[2]


def n_dots(phi, ts, pdot, P: Params = DEFAULT):
    """Time derivatives of n_w,i and n_a,i along the motion (spec §5)."""
    ts = np.asarray(ts)
    b = beta(phi, ts)
    Om, tsd = leg_rates(phi, ts, pdot, P)
    ndw = np.column_stack([-np.cos(b) * Om, -np.sin(b) * Om, P.h * np.sin(_ALPHA - ts) * tsd])
    nda = np.column_stack([-np.sin(b) * Om, np.cos(b) * Om, P.h * np.cos(_ALPHA - ts) * tsd])
    return ndw, nda


def g_cs(phi, ts, pdot, P: Params = DEFAULT):
    """Eq. (7) velocity term, ordering [wheel(3); steer(3)]:
    [qxdd; qsdd] = A pdd - g_cs; wheel row -(1/r) ndot_w.pdot, steer row (1/d) ndot_a.pdot."""
    pdot = np.asarray(pdot)
    ndw, nda = n_dots(phi, ts, pdot, P)
    return np.concatenate([-(ndw @ pdot) / P.r, (nda @ pdot) / P.d])


def g_cs_definition(phi, ts, pdot, P: Params = DEFAULT):
    """Eq. (7) by its definition g_cs = -sum_k d(A pdot)/dq_k qdot_k, evaluated with the complex
    step (exact to round-off; only phi and ts enter A)."""
    pdot = np.asarray(pdot, dtype=float)
    ts = np.asarray(ts, dtype=float)
    tsd = J_ins(phi, ts, P) @ pdot
    eps = 1e-30
    Ac = A_stack(phi + 1j * eps * pdot[2], ts + 1j * eps * tsd, P)
    return -np.imag(Ac @ pdot) / eps


def joint_accelerations(phi, ts, pdot, pdd, P: Params = DEFAULT):
    """Eq. (7): returns (theta_x_ddot, theta_s_ddot)."""
    q = A_stack(phi, ts, P) @ np.asarray(pdd) - g_cs(phi, ts, pdot, P)
    return q[:3], q[3:]


def hip_positions(X, Y, phi, P: Params = DEFAULT):
    """H_i in N (rows)."""
    return np.column_stack(
        [X + P.h * np.cos(phi + _ALPHA), Y + P.h * np.sin(phi + _ALPHA)]
    )


def hip_velocities(phi, pdot, P: Params = DEFAULT):
    """v_Hi = (Xdot, Ydot) + phidot h (-sin(phi+alpha_i), cos(phi+alpha_i))."""
    return np.column_stack(
        [
            pdot[0] - pdot[2] * P.h * np.sin(phi + _ALPHA),
            pdot[1] + pdot[2] * P.h * np.cos(phi + _ALPHA),
        ]
    )


def body_velocity(phi, pdot):
    """pdot in the platform frame: R3(phi)^T pdot."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([c * pdot[0] + s * pdot[1], -s * pdot[0] + c * pdot[1], pdot[2]])
