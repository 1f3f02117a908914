"""scipy reference simulation of the closed-form equations (c3p-model.md §5-§7).

State (15): X, Y, phi, ts1..3, tx1..3, Xd, Yd, phid, z1..3 (PI integral of e = v_ref - pdot).
DOP853, rtol 1e-10, atol 1e-12, max step 2 ms, restarted at every segment boundary; samples on
the grid t_k = k / (1/dt) (so 3.2 s is hit exactly).  Results are cached under tests/.cache keyed
by a hash of the reference sources and the scenario.
"""
from __future__ import annotations

import hashlib
import os
import pathlib

import numpy as np
from scipy.integrate import solve_ivp

from .params import Params, DEFAULT
from .closed_form import terms
from .scenarios import Scenario
from . import kinematics as K

CACHE_DIR = pathlib.Path(__file__).resolve().parent.parent / ".cache"
RTOL, ATOL, MAX_STEP = 1e-10, 1e-12, 2e-3


def _control(M, hr, J, pdot, z, v_ref, a_ref, sc: Scenario):
    """DLS torque for pdd_d = a_ref + K_p e + K_i z."""
    pdd_d = np.asarray(a_ref) + sc.K_p * (np.asarray(v_ref) - pdot) + sc.K_i * z
    MiJt = np.linalg.solve(M, J.T)
    G = J @ MiJt
    return np.linalg.solve(G + sc.lambda2 * np.eye(3), MiJt.T @ (M @ pdd_d + hr))


def rhs_and_outputs(t, y, sc: Scenario, k_seg: int, P: Params = DEFAULT):
    phi, ts, pdot, z = y[2], y[3:6], y[9:12], y[12:15]
    M, hr, J, tsd, txd = terms(phi, ts, pdot, P)
    if sc.mode == 1:
        v_ref, a_ref = sc.inputs_at(t, k_seg)
        tau = _control(M, hr, J, pdot, z, v_ref, a_ref, sc)
        e = np.asarray(v_ref) - pdot
    else:
        tau = np.asarray(sc.inputs_at(t, k_seg), float)
        e = np.zeros(3)
    pdd = np.linalg.solve(M, J.T @ tau - hr)
    dy = np.concatenate([pdot, tsd, txd, pdd, e])
    return dy, tau


def initial_state(sc: Scenario):
    y = np.zeros(15)
    y[0:3] = sc.pose0
    y[3:6] = sc.ts0
    y[9:12] = sc.v0
    return y


def _source_hash(sc: Scenario, P: Params) -> str:
    h = hashlib.sha256()
    here = pathlib.Path(__file__).resolve().parent
    for name in ("simulate.py", "closed_form.py", "kinematics.py", "params.py", "scenarios.py"):
        h.update((here / name).read_bytes())
    h.update(repr(sc).encode())
    h.update(repr(P).encode())
    return h.hexdigest()[:16]


def simulate(sc: Scenario, P: Params = DEFAULT, use_cache: bool = True):
    """Returns dict with t (n), y (n x 15), tau (n x 3), outputs evaluated on the grid.

    At a segment boundary the sample belongs to the *new* segment (inputs right-continuous)."""
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    path = CACHE_DIR / f"traj_{sc.id}_{_source_hash(sc, P)}.npz"
    if use_cache and path.exists():
        try:
            with np.load(path) as d:
                return {k: d[k] for k in d.files}
        except Exception:        # truncated / concurrent write: recompute
            pass
    n = sc.n_steps
    per = int(round(1.0 / sc.dt))
    grid = np.array([k / per for k in range(n + 1)])
    bps = list(sc.breakpoints()) + [sc.T_end]
    y = initial_state(sc)
    Y = np.zeros((n + 1, 15))
    Y[0] = y
    nfev = 0
    for k in range(len(bps) - 1):
        ta, tb = bps[k], bps[k + 1]
        mask = (grid > ta) & (grid <= tb)
        sol = solve_ivp(
            lambda t, yy: rhs_and_outputs(t, yy, sc, k, P)[0],
            (ta, tb), y, method="DOP853", rtol=RTOL, atol=ATOL, max_step=MAX_STEP,
            t_eval=grid[mask], dense_output=False,
        )
        assert sol.success, sol.message
        nfev += sol.nfev
        Y[mask] = sol.y.T
        y = sol.y[:, -1]
    seg_of = np.searchsorted(np.array(bps[:-1]), grid, side="right") - 1
    tau = np.zeros((n + 1, 3))
    dY = np.zeros((n + 1, 15))
    for j in range(n + 1):
        dY[j], tau[j] = rhs_and_outputs(grid[j], Y[j], sc, int(seg_of[j]), P)
    det = np.array([K.det_J_inx(Y[j, 2], Y[j, 3:6], P) for j in range(n + 1)])
    out = dict(t=grid, y=Y, dy=dY, tau=tau, det=det, nfev=np.array(nfev))
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, **out)
    os.replace(tmp, path)
    return out
