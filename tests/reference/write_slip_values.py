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


def text() -> str:
    return json.dumps({"about": __doc__.splitlines()[0], "cases": cases()}, indent=1) + "\n"


if __name__ == "__main__":
    OUT.write_text(text())
    print(f"wrote {OUT}")
