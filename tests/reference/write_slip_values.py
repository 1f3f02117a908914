"""Writes tests/data/slip_reference.json: the slip model of c3p-model.md §11 evaluated by the
independent sympy reference (slip_sympy.py) at random states and parameters, for the Rust test
generated/tests/slip_model.rs, which holds the generated `c3p_slip::unconstrained` against it
(no Python at cargo-test time). tests/test_slip_values.py checks that the file is what this
script writes now, so it cannot go stale.

    cd tests && ../tests/.venv/bin/python -m reference.write_slip_values
"""
from __future__ import annotations

import json
import math
import pathlib

import numpy as np

from . import extensions_sympy as E
from . import slip_sympy as S

OUT = pathlib.Path(__file__).resolve().parent.parent / "data" / "slip_reference.json"
N = 3


def _state(rng, P, slip):
    """(q, qdot): rolling rates for P's geometry plus a random slip of size `slip` (rad/s)."""
    q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, N), rng.uniform(-5, 5, N)])
    v = rng.normal(0, 0.4, 3)
    jx, js = E.jacobians(q, P.xparams(), S.ALPHA)
    qdot = np.concatenate([v, js @ v + slip * rng.normal(0, 1, N), jx @ v + slip * rng.normal(0, 1, N)])
    return q, qdot


def cases():
    """Defaults (a sliding state), then random parameters from sliding down to near rolling."""
    out = []
    for k in range(8):
        rng = np.random.default_rng(500 + k)
        if k == 0:
            P = S.SDEFAULT
        else:
            P = S.slip_params(E.random_xparams(rng, k_ax=False), mu=rng.uniform(0.1, 1.0),
                              v_c=10 ** rng.uniform(-3, -1))
        q, qdot = _state(rng, P, [1.0, 0.1, 1e-3][k % 3])
        tau = rng.uniform(-1.0, 1.0, N)
        x = np.concatenate([q, qdot])
        nq = len(q)
        f = S.derivatives(x, tau, P)
        jac = S.jacobian(x, tau, P)
        eq = S.equations(q, qdot, P)
        params = {n: float(getattr(P, n)) for n in S.XNAMES + S.CONTACT_NAMES if n not in ("k_ax", "tau_max")}
        out.append(dict(
            params=params, q=q.tolist(), qdot=qdot.tolist(), tau=tau.tolist(),
            qdd=f[nq:2 * nq].tolist(),
            d_qdd_dq=jac[nq:2 * nq, :nq].tolist(),
            d_qdd_dqdot=jac[nq:2 * nq, nq:2 * nq].tolist(),
            d_qdd_dtau=jac[nq:2 * nq, 2 * nq:].tolist(),
            kinetic_energy=float(eq["T"]), power_dissipated=float(eq["power_dissipated"]),
            **{k: np.asarray(eq[k]).tolist()
               for k in ("slip_long", "slip_lat", "friction_force_long", "friction_force_lat")},
        ))
    return out


def loop_cases():
    """Mode 1 (the loop on the eq. (5) velocity): random parameters, a slipping state with an
    integrator, the reference; one case with the axes loop, the limit on a wheel and an
    anti-windup bound that clamps an axis."""
    out = []
    for k in range(4):
        rng = np.random.default_rng(600 + k)
        P = S.slip_params(E.random_xparams(rng, k_ax=(k % 2 == 1)), mu=rng.uniform(0.1, 1.0),
                          v_c=10 ** rng.uniform(-3, -1))
        q, qdot = _state(rng, P, [0.3, 1e-2][k % 2])
        e_int = rng.normal(0.0, 0.2, 3)
        gains = dict(K_p=float(rng.uniform(1, 5)), K_i=float(rng.uniform(1, 5)), lambda2=float(10 ** rng.uniform(-3, -1)))
        v_ref, a_ref = rng.normal(0, 0.4, 3), rng.normal(0, 0.2, 3)
        e_int_max = [math.inf] * 3
        x = np.concatenate([q, qdot, e_int])
        if k == 3:
            c = S.controller(x, v_ref, a_ref, P, **gains)
            P = P.with_(tau_max=float(0.5 * np.max(np.abs(c["tau_cmd"]))))
            e_int_max = [abs(float(e_int[0])) * 0.5, math.inf, math.inf]
        f = S.derivatives_mode1(x, v_ref, a_ref, P, e_int_max=e_int_max, **gains)
        jac = S.jacobian_mode1(x, v_ref, a_ref, P, e_int_max=e_int_max, **gains)
        nx = len(x)
        params = {n: float(getattr(P, n)) for n in S.XNAMES + S.CONTACT_NAMES if n not in ("k_ax", "tau_max")}
        big = 1.7976931348623157e308
        out.append(dict(
            params=params, k_ax=float(P.k_ax), tau_max=min(float(P.tau_max), big), **gains,
            e_int_max=[min(v, big) for v in e_int_max], v_ref=v_ref.tolist(), a_ref=a_ref.tolist(),
            y=x.tolist(), dy=f.tolist(), d_dy_dy=jac[:, :nx].tolist(), d_dy_dref=jac[:, nx:].tolist()))
    return out


def text() -> str:
    return json.dumps({"about": __doc__.splitlines()[0], "cases": cases(), "loop_cases": loop_cases()},
                      indent=1) + "\n"


if __name__ == "__main__":
    OUT.write_text(text())
    print(f"wrote {OUT}")
