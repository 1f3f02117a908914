"""C3P.fmu with the real-robot extensions (c3p-model.md §10; fmu-interface.md "Real-robot
extensions") against the independent reference reference/extensions_sympy.py, every extension on:

* Model Exchange: fmi2GetDerivatives and every output (incl. power_drive, power_dissipated,
  normal_load, tau_applied after the limit) at random states and parameter sets, both modes, with
  the torque limit acting on some wheels and on none; rel 1e-12 (or the round-off the DLS solve
  amplifies, 4 eps cond, where that is larger);
* fmi2GetDirectionalDerivative in ME (unknowns = derivatives and outputs, knowns = states and
  inputs) and CS (unknowns = outputs, knowns = inputs) against the complex-step Jacobian of the
  reference (slope 0 where the limit clamps);
* a Co-Simulation trajectory (mode 1, a velocity step then a ramp the FMU extrapolates) with
  the torque limit active for about 0.4 s of 3 s, against scipy DOP853 of the reference.
"""
from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from me_helpers import MeInstance, inputs_dict, state_names as fmu_state_names
from reference import extensions_sympy as E

N = 3
RTOL_DX = 1e-12          # derivatives and outputs vs the reference
RTOL_DD = 1e-9           # directional derivatives vs the reference Jacobian (as for §1-§6)
STATES, INPUTS = E.state_names(N), E.input_names(N)
DERIVS, OUTPUTS, UNKNOWNS = E.derivative_names(N), E.output_names(N), E.unknown_names(N)
KNOWNS = E.known_names(N)


def _point(k: int, limit: bool, mode: int):
    """Random parameters (every extension on), state, inputs, gains; with `limit` tau_max lies
    between the two smallest |tau_cmd| of `mode` (N - 1 wheels clamp), else tau_max stays off."""
    rng = np.random.default_rng(9100 + k)
    P = E.random_xparams(rng)
    x = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, N),
                        rng.uniform(-5, 5, N), rng.normal(0, 0.4, 3), rng.normal(0, 0.3, 3)])
    u = rng.normal(0, 0.6, N + 6)
    ctrl = dict(K_p=float(rng.uniform(0, 10)), K_i=float(rng.uniform(0, 10)),
                lambda2=float(10 ** rng.uniform(-3, 0)))
    if limit:
        _, y = E.rhs_outputs_ext(x, u, mode, P, **ctrl)
        mags = np.sort(np.abs([y[f"tau_cmd[{i}]"] for i in range(1, N + 1)]))
        P = P.with_(tau_max=float(0.5 * (mags[0] + mags[1])))
    return dict(P=P, x=x, u=u, **ctrl)


def _instance(me, c, mode, name):
    inst = MeInstance(me, name)
    inst.initialize(E.fmu_parameters(c["P"], mode=mode, K_p=c["K_p"], K_i=c["K_i"],
                                     lambda2=c["lambda2"]))
    return inst


def _tol(c, mode):
    """1e-12, or 4 eps cond(J M_r^-1 J^T + lambda2 I) in mode 1 where that is larger."""
    if mode == 0:
        return RTOL_DX
    R = E.reduced(c["x"][:3 + 2 * N], c["x"][3 + 2 * N:6 + 2 * N], c["P"])
    J = R["S"][3 + N:]
    kappa = np.linalg.cond(J @ np.linalg.solve(R["M_r"], J.T) + c["lambda2"] * np.eye(N))
    return max(RTOL_DX, 4e-16 * kappa)


def _rel(a, b, floor=0.0):
    s = max(float(np.max(np.abs(b))), floor, 1e-300)
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / s


def _check_dx_and_outputs(inst, c, mode, label):
    x, u = c["x"], c["u"]
    inst.set_x(x)
    inst.set(inputs_dict(u))
    dx = inst.get_dx()
    f, y = E.rhs_outputs_ext(x, u, mode, c["P"], c["K_p"], c["K_i"], c["lambda2"])
    tol = _tol(c, mode)
    n2 = 2 * N
    for blk in (slice(0, 3), slice(3, 3 + N), slice(3 + N, 3 + n2), slice(3 + n2, 6 + n2),
                slice(6 + n2, 9 + n2)):
        if not np.any(f[blk]):
            assert np.all(dx[blk] == 0.0), (label, blk, dx[blk])
            continue
        e = _rel(dx[blk], f[blk])
        assert e <= tol, f"{label}: derivatives {blk}: rel err {e:.2e}\n{dx[blk]}\n{f[blk]}"
    names = UNKNOWNS
    got = inst.get(names)
    groups: dict = {}
    for k, nm in enumerate(names):
        groups.setdefault(nm.split("[")[0], []).append(k)
    floors = dict(det_J_inx=c["P"].h / c["P"].r ** 3)
    for g, idx in groups.items():
        ref = np.array([y[names[k]] for k in idx])
        e = _rel(got[idx], ref, floors.get(g, 0.0))
        assert e <= tol, f"{label}: {g}: rel err {e:.2e}: {got[idx]} vs {ref}"
    assert y["power_dissipated"] > 0.0
    return f, y


def test_the_fmu_has_the_extension_variables(me):
    assert fmu_state_names(me) == STATES
    for nm in list(E.fmu_parameters(E.XDEFAULT)) + ["power_drive", "power_dissipated"] \
            + [f"normal_load[{i}]" for i in range(1, N + 1)]:
        assert nm in me.vars, nm
    for nm, v in E.EXTENSION_DEFAULTS.items():
        assert float(me.vars[nm].start) == v, (nm, me.vars[nm].start, v)
        assert me.vars[nm].causality == "parameter", nm


@pytest.mark.parametrize("limit", [True, False], ids=["limit", "nolimit"])
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(4))
def test_me_derivatives_and_outputs_with_every_extension(me, mode, k, limit):
    c = _point(k, limit, mode)
    inst = _instance(me, c, mode, f"ext_dx{mode}")
    try:
        inst.set_time(0.3 * k)
        f, y = _check_dx_and_outputs(inst, c, mode, f"mode {mode} point {k}")
        tau = np.array([y[f"tau_applied[{i}]"] for i in range(1, N + 1)])
        clamped = np.abs(tau) == c["P"].tau_max
        assert clamped.any() == limit and (not limit or not clamped.all()), (tau, c["P"].tau_max)
        # more states with the same parameters
        rng = np.random.default_rng(9200 + k)
        for j in range(3):
            cj = dict(c, x=c["x"] + rng.normal(0, 0.2, c["x"].size),
                      u=c["u"] + rng.normal(0, 0.2, c["u"].size))
            _check_dx_and_outputs(inst, cj, mode, f"mode {mode} point {k}.{j}")
    finally:
        inst.free()


def _dd_dev(got, J, seed, rowmax):
    exp = J @ seed
    dev = np.abs(got - exp) / (rowmax * np.sum(np.abs(seed)) + 1e-300)
    return float(np.max(dev)), exp, int(np.argmax(dev))


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(4))
def test_me_directional_derivatives_with_every_extension(me, mode, k):
    c = _point(20 + k, k % 2 == 0, mode)
    inst = _instance(me, c, mode, f"ext_dd{mode}")
    try:
        inst.set_x(c["x"])
        inst.set(inputs_dict(c["u"]))
        Jref = E.jacobian_complex_step(c["x"], c["u"], mode, UNKNOWNS, c["P"], c["K_p"],
                                       c["K_i"], c["lambda2"])
        rowmax = np.max(np.abs(Jref), axis=1)
        for j, kn in enumerate(KNOWNS):
            got = inst.dd(UNKNOWNS, [kn], [1.0])
            e, exp, bad = _dd_dev(got, Jref[:, [j]], np.array([1.0]), rowmax)
            assert e <= RTOL_DD, (f"mode {mode}: d/d{kn}: dev {e:.2e} at {UNKNOWNS[bad]}: "
                                  f"FMU {got[bad]!r} vs reference {exp[bad]!r}")
        rng = np.random.default_rng(zlib.crc32(b"ext") + 10 * k + mode)
        for _ in range(6):
            ui = rng.permutation(len(UNKNOWNS))[: rng.integers(1, len(UNKNOWNS) + 1)]
            ki = rng.permutation(len(KNOWNS))[: rng.integers(1, len(KNOWNS) + 1)]
            seed = rng.normal(0, 1, len(ki)) * 10.0 ** rng.uniform(-3, 3)
            got = inst.dd([UNKNOWNS[i] for i in ui], [KNOWNS[i] for i in ki], seed)
            e, _, _ = _dd_dev(got, Jref[np.ix_(ui, ki)], seed, rowmax[ui])
            assert e <= RTOL_DD, f"mode {mode}: random seed: dev {e:.2e}"
        assert np.array_equal(inst.get_x(), c["x"])
    finally:
        inst.free()


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(3))
def test_cs_directional_derivatives_with_every_extension(fmu, mode, k):
    """CS at initialization (t = t_set: the inputs in effect are u; e_int = 0)."""
    c = _point(40 + k, k != 1, mode)
    x = c["x"].copy()
    x[3 + 2 * N + 3:] = 0.0
    inst = fmu.instance(f"ext_cs_dd{mode}")
    p = E.fmu_parameters(c["P"], mode=mode, K_p=c["K_p"], K_i=c["K_i"], lambda2=c["lambda2"],
                         extra=dict(X_0=x[0], Y_0=x[1], phi_0=x[2]))
    p.update({f"theta_s_0[{i + 1}]": x[3 + i] for i in range(N)})
    p.update({f"theta_x_0[{i + 1}]": x[3 + N + i] for i in range(N)})
    p.update({f"v_0[{i + 1}]": x[3 + 2 * N + i] for i in range(3)})
    inst.initialize(p, inputs_dict(c["u"]))
    try:
        assert np.max(np.abs(inst.get(STATES) - x)) == 0.0
        names = OUTPUTS
        Jref = E.jacobian_complex_step(x, c["u"], mode, names, c["P"], c["K_p"], c["K_i"],
                                       c["lambda2"], knowns=INPUTS)
        rowmax = np.max(np.abs(E.jacobian_complex_step(x, c["u"], mode, names, c["P"], c["K_p"],
                                                       c["K_i"], c["lambda2"])), axis=1)
        for j, kn in enumerate(INPUTS):
            got = np.array(inst.s.getDirectionalDerivative(inst.vr(names), inst.vr([kn]), [1.0]))
            e, exp, bad = _dd_dev(got, Jref[:, [j]], np.array([1.0]), rowmax)
            assert e <= RTOL_DD, (f"CS mode {mode}: d/d{kn}: dev {e:.2e} at {names[bad]}: "
                                  f"{got[bad]!r} vs {exp[bad]!r}")
    finally:
        inst.free()


# ====================================================================== CS trajectory
TRAJ_P = E.XDEFAULT.with_(x_G=0.04, y_G=-0.02, b_s=0.01, f_s=0.02, b_x=0.005, f_x=0.01,
                          c_rr=0.01, omega_c=0.05, k_ax=0.02, tau_max=1.0)
TS0 = np.radians([45.0, -45.0, 90.0])                      # regular start (TS2's steering)
SEGMENTS = [(0.0, (0.4, 0.2, 0.3), (0.0, 0.0, 0.0)),       # (t_set, v_ref, a_ref): a step
            (1.5, (0.4, 0.2, 0.3), (-0.1, 0.05, -0.1))]    # then a ramp the FMU extrapolates
T_END, H = 3.0, 0.01
RTOL, ATOL = 1e-10, 1e-12                                  # reference and FMU solver
TRAJ_TOL = 1e-5                                            # as the §7 scenarios


def _ref_trajectory():
    x0 = E.initial_state(TRAJ_P, ts0=TS0)
    rows_t, rows_x, rows_tau = [], [], []
    for s, (t0, v, a) in enumerate(SEGMENTS):
        t1 = SEGMENTS[s + 1][0] if s + 1 < len(SEGMENTS) else T_END
        k0, k1 = round(t0 / H), round(t1 / H)
        grid = np.array([k * H for k in range(k0, k1 + 1)])
        v, a = np.array(v), np.array(a)

        def inputs(t, v=v, a=a, t0=t0):
            return np.concatenate([np.zeros(N), v + a * (t - t0), a])

        out = E.simulate_ext(x0, grid, 1, inputs, TRAJ_P, rtol=RTOL, atol=ATOL,
                             max_step=2e-3, outputs=("tau_applied", "tau_cmd", "power_dissipated",
                                                     "kinetic_energy"))
        last = s + 1 == len(SEGMENTS)
        sl = slice(None) if last else slice(None, -1)      # the boundary sample: new segment
        rows_t.append(out["t"][sl])
        rows_x.append(out["x"][sl])
        rows_tau.append(np.column_stack([out["tau_applied"], out["tau_cmd"],
                                         out["power_dissipated"], out["kinetic_energy"]])[sl])
        x0 = out["x"][-1]
    return np.concatenate(rows_t), np.concatenate(rows_x), np.concatenate(rows_tau)


def test_cs_trajectory_with_the_torque_limit_active(fmu):
    t_ref, x_ref, extra = _ref_trajectory()
    tau_ref, tau_cmd, pdiss_ref, T_ref = extra[:, :N], extra[:, N:2 * N], extra[:, 2 * N], \
        extra[:, 2 * N + 1]
    hard = np.abs(tau_cmd) > 1.02 * TRAJ_P.tau_max
    frac = hard.any(axis=1).mean()
    assert 0.05 < frac < 0.5, f"the limit must act for a while, not always ({frac:.2f})"
    inst = fmu.instance("ext_traj")
    p = E.fmu_parameters(TRAJ_P, mode=1, K_p=4.0, K_i=4.0, lambda2=1e-2,
                         extra=dict(rel_tol=RTOL, abs_tol=ATOL))
    p.update({f"theta_s_0[{i + 1}]": TS0[i] for i in range(N)})
    starts = {round(t0 / H): (v, a) for t0, v, a in SEGMENTS}
    v, a = starts[0]
    inst.initialize(p, {"v_ref": list(v), "a_ref": list(a)})
    names = STATES[:3 + 2 * N + 3] + [f"tau_applied[{i}]" for i in range(1, N + 1)] \
        + ["power_dissipated", "kinetic_energy"]
    rows = [inst.get(names)]
    try:
        n_steps = round(T_END / H)
        for k in range(1, n_steps + 1):
            inst.step(H, (k - 1) * H)
            if k in starts:
                v, a = starts[k]
                inst.set({"v_ref": list(v), "a_ref": list(a)})
            rows.append(inst.get(names))
    finally:
        inst.free()
    Y = np.array(rows)
    assert Y.shape[0] == t_ref.size
    m = 3 + 2 * N + 3
    dev_pose = np.max(np.abs(Y[:, :3] - x_ref[:, :3]))
    dev_steer = np.max(np.abs(Y[:, 3:3 + N] - x_ref[:, 3:3 + N]))
    dev_wheel = np.max(np.abs(Y[:, 3 + N:3 + 2 * N] - x_ref[:, 3 + N:3 + 2 * N]))
    dev_v = np.max(np.abs(Y[:, 3 + 2 * N:m] - x_ref[:, 3 + 2 * N:m]))
    dev_tau = np.max(np.abs(Y[:, m:m + N] - tau_ref))
    print(f"\nCS with the limit: pose {dev_pose:.2e}, steering {dev_steer:.2e}, wheel "
          f"{dev_wheel:.2e}, v {dev_v:.2e}, tau {dev_tau:.2e}")
    for nm, dv, tol in (("pose", dev_pose, TRAJ_TOL), ("steering", dev_steer, TRAJ_TOL),
                        ("v", dev_v, TRAJ_TOL),
                        ("wheel", dev_wheel, TRAJ_TOL * max(1.0, np.max(np.abs(x_ref[:, 3 + N:3 + 2 * N])))),
                        ("tau", dev_tau, 100 * TRAJ_TOL)):
        assert dv <= tol, f"{nm}: {dv:.3e} > {tol:.1e}"
    # where the reference clamps clearly, the FMU applies exactly +-tau_max
    assert np.array_equal(np.abs(Y[:, m:m + N][hard]), np.full(hard.sum(), TRAJ_P.tau_max))
    assert np.all(np.abs(Y[:, m:m + N]) <= TRAJ_P.tau_max)
    assert np.max(np.abs(Y[:, m + N] - pdiss_ref)) <= 100 * TRAJ_TOL * max(1.0, pdiss_ref.max())
    assert np.max(np.abs(Y[:, m + N + 1] - T_ref)) <= 100 * TRAJ_TOL * max(1.0, T_ref.max())
