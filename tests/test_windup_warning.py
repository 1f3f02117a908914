"""The mode-1 wind-up warning (fmu-interface.md, Robustness guarantees: a singular start that
cannot follow the reference logs one warning naming the cause per episode), in Co-Simulation
and Model Exchange, FMI 2.0 and 3.0, and its criterion (fmu/src/instance/windup.rs): the
un-actuated error persists for 0.5 s of model time; a transient passage through a singular
configuration that the loop recovers from (fig9p at t ≈ 1.0–1.24 s) does not warn.

The ME runs are the scenario of issue 23 item 5: debug logging on, `v_ref[1] = 0.5` from the
default start (θs = 0: the wheels cannot drive the platform along X), 20 s of fixed RK4 steps
through the ME interface with fmi2CompletedIntegratorStep / fmi3CompletedIntegratorStep.
"""
from __future__ import annotations

import math

import pytest

from me_helpers import MeInstance, rk4

WARNING = 1          # fmi2Warning = fmi3Warning
FIG9P = {"mode": 1, "theta_s_0[1]": math.radians(135.0), "theta_s_0[2]": math.radians(135.5),
         "theta_s_0[3]": math.radians(134.5)}


def _warnings(inst):
    return [m for (st, _, m) in inst.log if st == WARNING]


def _me_instance(version, fmu, fmu3, name):
    if version == 2:
        return MeInstance(fmu, name)
    return fmu3.instance(name, kind="me")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("e_int_max", [None, 0.2])
def test_model_exchange_singular_start_warns_once(fmu, fmu3, version, e_int_max):
    inst = _me_instance(version, fmu, fmu3, f"windup-me{version}")
    params = {"mode": 1}
    if e_int_max is not None:
        params["e_int_max[1]"] = e_int_max
    inst.initialize(params, {"v_ref[1]": 0.5})
    try:
        rk4(inst, 0.0, n=400, h=0.05)            # 20 s
        e_int = inst.get(["e_int[1]"])[0]
        warnings = _warnings(inst)
    finally:
        inst.free()
    assert len(warnings) == 1, warnings
    w = warnings[0]
    assert "CompletedIntegratorStep" in w and "singular" in w and "along X" in w, w
    assert ("e_int_max" if version == 2 else "e_int_max_X") in w, w
    # the integrator grows as the paper's law says (no bound: 0.5 m/s for 20 s) or stops at it
    # (the state itself is the importer's in ME: the bound holds d(e_int)/dt at 0)
    if e_int_max is None:
        assert abs(e_int - 10.0) < 1e-9, e_int
    else:
        assert e_int_max <= e_int < e_int_max + 0.05 * 0.5, e_int


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_followable_reference_does_not_warn(fmu, fmu3, version):
    """The same start along Y (the rolling direction at θs = 0): followed, no warning."""
    inst = _me_instance(version, fmu, fmu3, f"windup-me-y{version}")
    inst.initialize({"mode": 1}, {"v_ref[2]": 0.5})
    try:
        rk4(inst, 0.0, n=100, h=0.05)
        warnings = _warnings(inst)
    finally:
        inst.free()
    assert warnings == []


@pytest.mark.parametrize("step", [0.005, 0.001])
def test_fig9p_in_co_simulation_does_not_warn(fmu, step):
    """The paper's own fig9p run passes a singular configuration while the casters flip and
    recovers: no warning, at fmpy's usual grids (the earlier criterion warned at t ≈ 1.0 s)."""
    inst = fmu.instance("windup-fig9p")
    inst.initialize(FIG9P, {"v_ref[1]": 0.5, "v_ref[2]": 0.5})
    try:
        n = round(8.0 / step)
        for k in range(n):
            inst.step(step, k * step)
        v = inst.get(["v[1]", "v[2]"])
        warnings = _warnings(inst)
    finally:
        inst.free()
    assert warnings == [], warnings
    assert abs(v[0] - 0.5) < 1e-2 and abs(v[1] - 0.5) < 1e-2, v


def test_co_simulation_singular_start_warns_once_per_episode(fmu):
    """Co-Simulation, 5 ms steps: one warning after the persistence time, none while there is
    no error, one more in a second episode."""
    inst = fmu.instance("windup-cs")
    inst.initialize({"mode": 1}, {"v_ref[1]": 0.5})
    t, h = 0.0, 0.005
    try:
        def run(seconds):
            nonlocal t
            for _ in range(round(seconds / h)):
                inst.step(h, t)
                t += h

        run(0.45)
        assert _warnings(inst) == [], "warned before the persistence time"
        run(2.0)
        assert len(_warnings(inst)) == 1
        assert "DoStep" in _warnings(inst)[0]
        inst.set({"v_ref[1]": 0.0})       # nothing to follow: no error, the episode ends
        run(1.0)
        assert len(_warnings(inst)) == 1
        inst.set({"v_ref[1]": 0.5})       # stuck again: a second episode
        run(2.0)
        warnings = _warnings(inst)
    finally:
        inst.free()
    assert len(warnings) == 2, warnings
