"""Damped-least-squares inverse dynamics (c3p-model.md §6) and the PI velocity loop (Fig. 4)."""
from __future__ import annotations

import numpy as np

from .params import Params, DEFAULT, LAMBDA2
from . import kinematics as K
from .closed_form import M_r, h_r


def dls_tau(phi, ts, pdot, pdd_des, lambda2: float = LAMBDA2, P: Params = DEFAULT):
    """tau = (J M_r^-1 J^T + lambda2 I)^-1 J M_r^-1 (M_r pdd_des + h_r)."""
    J = K.J_inx(phi, ts, P)
    M = M_r(phi, ts, P)
    F = M @ np.asarray(pdd_des, float) + h_r(phi, ts, pdot, P)
    MiJt = np.linalg.solve(M, J.T)          # M^-1 J^T
    G = J @ MiJt
    return np.linalg.solve(G + lambda2 * np.eye(3), MiJt.T @ F)


def dls_tau_second_form(phi, ts, pdot, pdd_des, lambda2: float = LAMBDA2, P: Params = DEFAULT):
    """Second expression of §6: (G + lambda2 I)^-1 J (pdd_des + M_r^-1 h_r)."""
    J = K.J_inx(phi, ts, P)
    M = M_r(phi, ts, P)
    G = J @ np.linalg.solve(M, J.T)
    rhs = J @ (np.asarray(pdd_des, float) + np.linalg.solve(M, h_r(phi, ts, pdot, P)))
    return np.linalg.solve(G + lambda2 * np.eye(3), rhs)


def dls_mu(phi, ts, P: Params = DEFAULT):
    """Eigenvalues mu_1 <= mu_2 <= mu_3 of G = J M_r^-1 J^T."""
    J = K.J_inx(phi, ts, P)
    G = J @ np.linalg.solve(M_r(phi, ts, P), J.T)
    return np.linalg.eigvalsh(0.5 * (G + G.T))


def pi_desired_acc(v_ref, a_ref, pdot, integ, K_p, K_i):
    """pdd_d = a_ref + K_p e + K_i int(e),  e = v_ref - pdot."""
    return np.asarray(a_ref, float) + K_p * (np.asarray(v_ref, float) - pdot) + K_i * np.asarray(integ, float)
