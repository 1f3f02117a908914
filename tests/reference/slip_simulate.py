"""Stiff integration of the slip reference (reference/slip_sympy.py, c3p-model.md §11).

§11: the contact's time constant is about (I_wx/r^2) v_c / (mu N_i) (3e-6 s for a default
wheel), so the model is integrated implicitly (scipy's Radau or BDF) with the reference's exact
Jacobian (``slip_sympy.jacobian`` in mode 0, ``slip_sympy.jacobian_mode1`` in mode 1).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from .params import ALPHA, K_P, K_I, LAMBDA2
from . import slip_sympy as S


def simulate(x0, t_grid, mode, inputs, P: "S.SlipParams" = S.SDEFAULT, K_p=K_P, K_i=K_I,
             lambda2=LAMBDA2, e_int_max=math.inf, alpha=ALPHA, method="Radau", rtol=1e-10,
             atol=1e-12, max_step=np.inf, energy=False, outputs=()):
    """solve_ivp from x0 (slip_sympy.state_names(N, mode) layout) over t_grid, u = inputs(t) =
    (tau[1..N], v_ref[1..3], a_ref[1..3]) (N + 6 values).  With energy, three more states
    integrate power_drive, power_dissipated and power_slip (their Jacobian rows are left zero:
    exact for quadratures, which feed nothing back).  Returns dict t, x, nfev, njev, and with
    energy W_drive, W_diss, W_slip; and the requested outputs of slip_sympy.rhs_outputs on the
    grid (a vector output by its name without index, as an array)."""
    n = len(alpha)
    nx = len(x0)
    ctrl = dict(K_p=K_p, K_i=K_i, lambda2=lambda2, e_int_max=e_int_max, alpha=alpha)

    nq = 3 + 2 * n

    def f(t, z):
        fx, c, Eq = S.evaluate(z[:nx], inputs(t), mode, P, **ctrl)
        if not energy:
            return fx
        p_drive = c["tau"] @ z[nq + 3 + n:2 * nq]                 # tau . theta_x_dot
        return np.concatenate([fx, [p_drive, Eq["power_dissipated"], Eq["power_slip"]]])

    def jac(t, z):
        u = inputs(t)
        if mode == 1:
            Jx = S.jacobian_mode1(z[:nx], u[n:n + 3], u[n + 3:], P, **ctrl)[:, :nx]
        else:
            Jx = S.jacobian(z[:nx], u[:n], P, alpha)[:, :nx]
        if not energy:
            return Jx
        Jz = np.zeros((nx + 3, nx + 3))
        Jz[:nx, :nx] = Jx
        return Jz

    z0 = np.concatenate([x0, np.zeros(3)]) if energy else np.asarray(x0, float)
    sol = solve_ivp(f, (t_grid[0], t_grid[-1]), z0, method=method, jac=jac, t_eval=t_grid,
                    rtol=rtol, atol=atol, max_step=max_step)
    assert sol.success, sol.message
    Z = sol.y.T
    out = dict(t=sol.t, x=Z[:, :nx], nfev=sol.nfev, njev=sol.njev)
    if energy:
        out["W_drive"], out["W_diss"], out["W_slip"] = Z[:, nx], Z[:, nx + 1], Z[:, nx + 2]
    ys = [S.rhs_outputs(Z[k, :nx], inputs(sol.t[k]), mode, P, **ctrl)[1]
          for k in range(len(sol.t))]
    for name in outputs:
        out[name] = np.array([y[name] if name in y else S.output_vector(y, name) for y in ys])
    return out
