"""The 4- and 6-caster FMUs that `cargo xtask test` regenerates from bench/robots/c4p.toml and
c6p.toml and builds (xtask/src/casters.rs): their structure follows the number of casters N, and
a torque-driven run (mode 0) keeps the energy balance dT/dt = power with finite outputs, and
with every §10 extension on (CoM offset, so unequal normal loads; friction; rolling resistance;
k_ax; a torque limit) their ME derivatives and outputs match reference/extensions_sympy.py for
the robot's hip angles (both modes, lambda2 > 0).

The FMUs come from $C3P_FMU_N4 / $C3P_FMU_N6 (FMI 2.0) and $C3P3_FMU_N4 / $C3P3_FMU_N6
(FMI 3.0); see conftest.py for what happens when they are not set.
"""
from __future__ import annotations

import math
import pathlib
import tomllib

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import REPO_ROOT, n_caster_fmu

CASES = [(4, "c4p.toml"), (6, "c6p.toml")]


def hip_angles_deg(robot: str) -> list[float]:
    with open(REPO_ROOT / "bench" / "robots" / robot, "rb") as f:
        return [c["alpha_deg"] for c in tomllib.load(f)["casters"]]


@pytest.mark.parametrize("n,robot", CASES)
def test_the_fmi2_structure_follows_the_casters(n, robot):
    md = read_model_description(n_caster_fmu(2, n))
    names = {v.name: v for v in md.modelVariables}
    assert len(md.derivatives) == 3 + 2 * n + 3 + 3, "states X, Y, phi, theta_s, theta_x, v, e_int"
    inputs = sorted(v.name for v in md.modelVariables if v.causality == "input" and v.name.startswith("tau["))
    assert inputs == sorted(f"tau[{i}]" for i in range(1, n + 1))
    for group in ("theta_s", "theta_x", "theta_s_0", "tau_applied"):
        assert f"{group}[{n}]" in names and f"{group}[{n + 1}]" not in names, group
    alpha = [float(names[f"alpha[{i}]"].start) for i in range(1, n + 1)]
    assert np.allclose(alpha, np.radians(hip_angles_deg(robot)), rtol=0, atol=1e-15)


@pytest.mark.parametrize("n,robot", CASES)
def test_the_fmi3_arrays_have_one_element_per_caster(n, robot):
    md = read_model_description(n_caster_fmu(3, n))
    names = {v.name: v for v in md.modelVariables}
    for group in ("tau", "theta_s", "theta_x", "theta_s_0", "alpha"):
        dims = names[group].dimensions
        assert len(dims) == 1 and int(dims[0].start) == n, (group, dims)
    assert names["tau"].causality == "input"


def run_torques(path: str, tau: np.ndarray, theta_s_0: np.ndarray, stop: float, h: float) -> dict:
    """Mode 0 with constant wheel torques from rest, communication step h; the outputs at every
    communication point, t = 0 included."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = len(tau)
    d = extract(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="n_casters")
    s.instantiate()
    try:
        s.setupExperiment(startTime=0.0)
        s.setInteger([vr["mode"]], [0])
        s.setReal([vr["rel_tol"], vr["abs_tol"]], [1e-10, 1e-12])
        s.setReal([vr[f"theta_s_0[{i}]"] for i in range(1, n + 1)], list(theta_s_0))
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([vr[f"tau[{i}]"] for i in range(1, n + 1)], list(tau))
        scalars = ["kinetic_energy", "power", "det_J_inx", "X", "Y", "phi"]
        vectors = ["theta_x", "theta_x_dot", "theta_s", "v"]
        names = scalars + [f"{g}[{i}]" for g in vectors for i in range(1, (3 if g == "v" else n) + 1)]
        refs = [vr[x] for x in names]
        rows = [s.getReal(refs)]
        steps = round(stop / h)
        for k in range(steps):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.getReal(refs))
        s.terminate()
    finally:
        s.freeInstance()
    a = np.array(rows)
    out = {x: a[:, j] for j, x in enumerate(scalars)}
    j = len(scalars)
    for g in vectors:
        m = 3 if g == "v" else n
        out[g] = a[:, j:j + m]
        j += m
    out["t"] = h * np.arange(steps + 1)
    out["all"] = a
    return out


@pytest.mark.parametrize("n,robot", CASES)
def test_a_torque_run_keeps_the_energy_balance(n, robot):
    """T(t) - T(0) = integral of `power` over [0, t].

    The integral is the trapezoid rule on the 1 ms communication grid; its error over [0, T] is at
    most T h^2 / 12 max|P''|, with P'' estimated from the second differences of the samples (twice
    that is allowed, plus 1e-8 J for the solver, rtol 1e-10 on energies of order 1 J). With
    constant torques the work is also exactly tau . (theta_x(t) - theta_x(0)), held to 1e-7 J.
    """
    rng = np.random.default_rng(n)
    tau = 0.2 * rng.uniform(-1.0, 1.0, n)
    theta_s_0 = rng.uniform(-math.pi, math.pi, n)
    stop, h = 1.0, 1e-3
    out = run_torques(n_caster_fmu(2, n), tau, theta_s_0, stop, h)
    assert np.all(np.isfinite(out["all"])), "every output finite"
    assert np.all(np.isfinite(out["det_J_inx"]))
    P, T = out["power"], out["kinetic_energy"]
    assert np.allclose(P, out["theta_x_dot"] @ tau, rtol=1e-12, atol=1e-14), "power = tau . theta_x_dot"
    dT = T - T[0]
    W = np.concatenate([[0.0], np.cumsum(0.5 * h * (P[1:] + P[:-1]))])
    p2 = np.max(np.abs(np.diff(P, 2))) / h**2
    tol = 2.0 * stop * h**2 / 12.0 * p2 + 1e-8
    err = np.max(np.abs(dT - W))
    exact = np.max(np.abs(dT - (out["theta_x"] - out["theta_x"][0]) @ tau))
    print(f"\n{n} casters: T_end = {T[-1]:.4f} J, max|dT - trapz(power)| = {err:.2e} J (tol {tol:.2e}), "
          f"max|dT - tau.dtheta_x| = {exact:.2e} J")
    assert T[-1] > 1e-3, "it moved"
    assert err <= tol
    assert exact <= 1e-7


# ====================================================================== §10 extensions, N casters
# (N, robot, random states per mode): N = 4 only, since the sympy reference of a 6-caster robot
# takes about 2 min to derive on a cold cache (it passes too: rel 3.2e-13 at most, 2026-12-22)
EXT_CASES = [(4, "c4p.toml", 3)]
RTOL_EXT = 1e-10


def _ext_point(n: int, k: int, mode: int):
    """Random parameters with every §10 extension on (x_G, y_G != 0: unequal normal loads; a
    torque limit between the two smallest |tau_cmd| of the reference, so some wheels clamp and
    some do not), a random state and inputs, controller gains with lambda2 > 0."""
    from reference import extensions_sympy as E

    rng = np.random.default_rng(9600 + 10 * n + k + 100 * mode)
    P = E.random_xparams(rng)
    x = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, n),
                        rng.uniform(-5, 5, n), rng.normal(0, 0.4, 3), rng.normal(0, 0.3, 3)])
    u = rng.normal(0, 0.6, n + 6)
    ctrl = dict(K_p=float(rng.uniform(0, 10)), K_i=float(rng.uniform(0, 10)),
                lambda2=float(10 ** rng.uniform(-2, 0)))
    return P, x, u, ctrl


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("n,robot,n_points", EXT_CASES)
def test_me_derivatives_and_outputs_with_every_extension(n, robot, n_points, mode):
    """The N-caster FMU's ME derivatives and outputs (normal_load[i], power_dissipated,
    power_drive, the accelerations, tau_applied after the limit, ...) at random states against
    reference/extensions_sympy.py for the robot's hip angles, rel 1e-10 (or 4 eps cond of the
    DLS system in mode 1 where that is larger); the normal loads sum to m_tot g."""
    from fmu_helpers import Fmu
    from me_helpers import MeInstance, state_names as fmu_state_names
    from reference import extensions_sympy as E

    alpha = tuple(math.radians(a) for a in hip_angles_deg(robot))
    assert len(alpha) == n
    fmu = Fmu(n_caster_fmu(2, n))
    try:
        assert fmu_state_names(fmu) == E.state_names(n)
        outputs = E.output_names(n)     # det_J_inx for N > 3: sqrt det(J^T J), as the reference
        missing = [nm for nm in outputs if nm not in fmu.vars]
        assert not missing, missing
        worst: dict = {}
        clamped_any = unclamped_any = False
        for k in range(n_points):
            P, x, u, ctrl = _ext_point(n, k, mode)
            _, y = E.rhs_outputs_ext(x, u, mode, P, alpha=alpha, **ctrl)
            cmd = np.sort(np.abs([y[f"tau_cmd[{i}]"] for i in range(1, n + 1)]))
            P = P.with_(tau_max=float(0.5 * (cmd[0] + cmd[1])))
            f, y = E.rhs_outputs_ext(x, u, mode, P, alpha=alpha, **ctrl)
            tol = RTOL_EXT
            if mode == 1:
                R = E.reduced(x[:3 + 2 * n], x[3 + 2 * n:6 + 2 * n], P, alpha)
                J = R["S"][3 + n:]
                A = J @ np.linalg.solve(R["M_r"], J.T) + ctrl["lambda2"] * np.eye(n)
                tol = max(tol, 4e-16 * np.linalg.cond(A))
            inst = MeInstance(fmu, f"ext_n{n}")
            try:
                inst.initialize(E.fmu_parameters(P, mode=mode, **ctrl))
                inst.set_time(0.1 * k)
                inst.set_x(x)
                inst.set({**{nm: float(v) for nm, v in zip(E.input_names(n), u)}})
                dx = inst.get_dx()
                got = dict(zip(outputs, inst.get(outputs)))
            finally:
                inst.free()
            label = f"N={n} mode {mode} point {k}"
            blocks = {"v": slice(0, 3), "theta_s_dot": slice(3, 3 + n),
                      "theta_x_dot": slice(3 + n, 3 + 2 * n), "a": slice(3 + 2 * n, 6 + 2 * n),
                      "der(e_int)": slice(6 + 2 * n, 9 + 2 * n)}
            for g, blk in blocks.items():
                if not np.any(f[blk]):
                    assert np.all(dx[blk] == 0.0), (label, g, dx[blk])
                    continue
                e = float(np.max(np.abs(dx[blk] - f[blk])) / np.max(np.abs(f[blk])))
                worst[f"der {g}"] = max(worst.get(f"der {g}", 0.0), e)
                assert e <= tol, f"{label}: derivatives {g}: rel {e:.2e}\n{dx[blk]}\n{f[blk]}"
            groups: dict = {}
            for nm in outputs:
                groups.setdefault(nm.split("[")[0], []).append(nm)
            for g, names in groups.items():
                a = np.array([got[nm] for nm in names])
                b = np.array([y[nm] for nm in names])
                scale = float(np.max(np.abs(b)))
                if g == "det_J_inx":
                    scale = max(scale, P.h / P.r ** 3)       # near-singular states: absolute
                e = float(np.max(np.abs(a - b))) / scale if scale > 0 else float(np.max(np.abs(a)))
                worst[g] = max(worst.get(g, 0.0), e)
                assert e <= tol, f"{label}: {g}: rel {e:.2e}: FMU {a} vs reference {b}"
            loads = np.array([got[f"normal_load[{i}]"] for i in range(1, n + 1)])
            m_tot = P.M_p + n * (P.m_l + P.m_w)
            assert abs(loads.sum() - m_tot * E.G_ACC) <= 1e-12 * m_tot * E.G_ACC, \
                (label, loads.sum(), m_tot * E.G_ACC)
            assert np.ptp(loads) > 1e-3 * loads.mean(), f"{label}: the loads differ: {loads}"
            assert got["power_dissipated"] > 0.0
            tau = np.array([got[f"tau_applied[{i}]"] for i in range(1, n + 1)])
            lim = np.abs(tau) == P.tau_max
            clamped_any |= bool(lim.any())
            unclamped_any |= bool((~lim).any())
        assert clamped_any and unclamped_any, "the limit clamps some wheels, not all"
        print(f"\nN={n} mode {mode}: largest relative differences vs extensions_sympy: "
              + ", ".join(f"{g} {e:.1e}" for g, e in sorted(worst.items())))
    finally:
        fmu.cleanup()
