"""Reduced (constrained) dynamics in the closed form of c3p-model.md §5.

    J_inx^T tau = M_r(q) pdd + h_r(q, pdot)
"""
from __future__ import annotations

import numpy as np

from .params import Params, DEFAULT
from . import kinematics as K


def M_r(phi, ts, P: Params = DEFAULT):
    nw = K.n_w(phi, ts, P)
    na = K.n_a(phi, ts, P)
    M = np.diag([P.M_p, P.M_p, P.I_p]).astype(float)
    M = M + P.k_w * nw.T @ nw + P.k_a * na.T @ na
    return M


def h_r(phi, ts, pdot, P: Params = DEFAULT):
    pdot = np.asarray(pdot, dtype=float)
    nw = K.n_w(phi, ts, P)
    na = K.n_a(phi, ts, P)
    ndw, nda = K.n_dots(phi, ts, pdot, P)
    sw = nw @ pdot          # n_w,i . pdot
    sa = na @ pdot          # n_a,i . pdot
    cw = P.k_w * (ndw @ pdot) - P.k_c * sa**2   # coefficient of n_w,i
    ca = P.k_a * (nda @ pdot) + P.k_c * sw * sa  # coefficient of n_a,i
    return nw.T @ cw + na.T @ ca


def forward_dynamics(phi, ts, pdot, tau, P: Params = DEFAULT):
    """pdd = M_r^-1 (J_inx^T tau - h_r)."""
    J = K.J_inx(phi, ts, P)
    return np.linalg.solve(M_r(phi, ts, P), J.T @ np.asarray(tau, float) - h_r(phi, ts, pdot, P))


def kinetic_energy_reduced(phi, ts, pdot, P: Params = DEFAULT) -> float:
    pdot = np.asarray(pdot, float)
    return float(0.5 * pdot @ M_r(phi, ts, P) @ pdot)


def kinetic_energy_bodies(phi, ts, pdot, P: Params = DEFAULT) -> float:
    """T of spec §4, summed body by body from point velocities (independent of M_r)."""
    pdot = np.asarray(pdot, float)
    vH = K.hip_velocities(phi, pdot, P)
    a = K.a_vec(phi, ts)
    Om, _ = K.leg_rates(phi, ts, pdot, P)
    qxd = K.J_inx(phi, ts, P) @ pdot
    # r_L = H - e_l d w, wdot = -Omega a  =>  rdot_L = v_H + e_l d Omega a
    vL = vH + (P.e_l * P.d * Om)[:, None] * a
    vW = vH + (P.d * Om)[:, None] * a
    T = 0.5 * P.M_p * (pdot[0] ** 2 + pdot[1] ** 2) + 0.5 * P.I_p * pdot[2] ** 2
    T += np.sum(
        0.5 * P.m_l * np.sum(vL**2, axis=1)
        + 0.5 * P.I_l * Om**2
        + 0.5 * P.m_w * np.sum(vW**2, axis=1)
        + 0.5 * P.I_wz * Om**2
        + 0.5 * P.I_wx * qxd**2
    )
    return float(T)


def terms(phi, ts, pdot, P: Params = DEFAULT):
    """Everything the simulation needs in one pass (same closed form as above):
    (M_r, h_r, J_inx, theta_s_dot, theta_x_dot)."""
    ts = np.asarray(ts, float)
    pd0, pd1, pd2 = pdot[0], pdot[1], pdot[2]
    b = phi + ts
    cb, sb = np.cos(b), np.sin(b)
    da = np.array(K.ALPHA) - ts
    ca, sa = np.cos(da), np.sin(da)
    nw = np.empty((3, 3))
    na = np.empty((3, 3))
    nw[:, 0] = -sb
    nw[:, 1] = cb
    nw[:, 2] = P.h * ca
    na[:, 0] = cb
    na[:, 1] = sb
    na[:, 2] = -P.h * sa
    sw = nw @ pdot
    s_a = na @ pdot
    Om = -s_a / P.d
    tsd = Om - pd2
    ndw_pd = -cb * Om * pd0 - sb * Om * pd1 + P.h * sa * tsd * pd2
    nda_pd = -sb * Om * pd0 + cb * Om * pd1 + P.h * ca * tsd * pd2
    M = P.k_w * (nw.T @ nw) + P.k_a * (na.T @ na)
    M[0, 0] += P.M_p
    M[1, 1] += P.M_p
    M[2, 2] += P.I_p
    hr = nw.T @ (P.k_w * ndw_pd - P.k_c * s_a**2) + na.T @ (P.k_a * nda_pd + P.k_c * sw * s_a)
    return M, hr, nw / P.r, tsd, sw / P.r
