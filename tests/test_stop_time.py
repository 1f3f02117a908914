"""stopTime (FMI 2.0, fmi2SetupExperiment): with stopTimeDefined = fmi2True, a fmi2DoStep that
would compute past stopTime returns fmi2Error. The FMU allows a rounding tolerance of
1e-9*max(1, |stopTime|), so masters that add step sizes up still land "on" stopTime; a refused
step keeps the state and the instance stays usable."""
from __future__ import annotations

import numpy as np
import pytest

from fmu_helpers import ERROR, OK, call_status


def _start(fmu, stop, start=0.0, name="stop", v0=(0.0, 0.5, 0.0)):
    i = fmu.instance(name)
    i.s.setupExperiment(startTime=start, stopTime=stop)
    i.set({f"v_0[{k + 1}]": v for k, v in enumerate(v0)})
    i.s.enterInitializationMode()
    i.s.exitInitializationMode()
    i.t = start
    return i


def _errors(i):
    return [m for (s, _, m) in i.log if s == ERROR]


def test_step_past_stop_time_is_refused_and_state_kept(fmu):
    i = _start(fmu, stop=0.5)
    try:
        for _ in range(4):
            i.step(0.1)
        t = i.last_successful_time()
        before = i.outputs()
        n_err = len(_errors(i))
        # 0.4 + 0.2 = 0.6 > 0.5: refused
        assert call_status(i.s.doStep, currentCommunicationPoint=t, communicationStepSize=0.2) == ERROR
        errs = _errors(i)
        assert len(errs) == n_err + 1
        msg = errs[-1]
        assert "fmi2DoStep" in msg and "stopTime = 0.5" in msg and "0.2" in msg, msg
        # nothing moved
        assert i.last_successful_time() == t
        after = i.outputs()
        for k, v in before.items():
            np.testing.assert_array_equal(after[k], v, err_msg=k)
        # and the instance goes on: the rest of the way to stopTime is fine
        assert call_status(i.s.doStep, currentCommunicationPoint=t, communicationStepSize=0.5 - t) == OK
        assert i.last_successful_time() == pytest.approx(0.5, abs=1e-15)
        assert i.get1("Y") == pytest.approx(0.25, rel=1e-9)
        # at stopTime, any further step is past it
        assert call_status(i.s.doStep, currentCommunicationPoint=0.5, communicationStepSize=1e-3) == ERROR
    finally:
        i.free()


@pytest.mark.parametrize("start,stop,h,n", [
    (0.0, 0.3, 0.03, 10),        # 10 * 0.03 adds up to 0.30000000000000004
    (0.0, 1.0, 0.1, 10),         # 0.9999999999999999
    (1e4, 1e4 + 0.7, 0.07, 10),  # large start time: the tolerance is relative
])
def test_accumulated_steps_land_on_stop_time(fmu, start, stop, h, n):
    i = _start(fmu, stop=stop, start=start)
    try:
        t = start
        for _ in range(n):
            assert call_status(i.s.doStep, currentCommunicationPoint=t, communicationStepSize=h) == OK
            t = t + h
        assert abs(t - stop) <= 1e-9 * max(1.0, abs(stop))
        assert i.last_successful_time() == t
        assert not _errors(i)
    finally:
        i.free()


def test_tolerance_boundary(fmu):
    i = _start(fmu, stop=2.0, name="b1")
    try:
        assert call_status(i.s.doStep, currentCommunicationPoint=0.0, communicationStepSize=2.0 + 3e-9) == ERROR
        assert i.last_successful_time() == 0.0
        assert call_status(i.s.doStep, currentCommunicationPoint=0.0, communicationStepSize=2.0 + 5e-10) == OK
    finally:
        i.free()


def test_no_limit_without_stop_time(fmu):
    i = fmu.instance("nostop")
    try:
        i.initialize()
        for _ in range(3):
            i.step(1.0)
        assert i.last_successful_time() == 3.0
    finally:
        i.free()


@pytest.mark.parametrize("stop_time,output_interval", [(1.0, 0.1), (0.7, 0.03), (2.05, 0.01)])
def test_fmpy_simulate_fmu_ends_on_stop_time(fmu_file, stop_time, output_interval):
    """fmpy's simulate_fmu passes stopTime to fmi2SetupExperiment and ends exactly on it."""
    from fmpy import simulate_fmu

    res = simulate_fmu(fmu_file, start_values={"v_0[2]": 0.5}, stop_time=stop_time,
                       output_interval=output_interval, output=["Y"])
    assert res["time"][-1] == pytest.approx(stop_time, abs=1e-12)
    assert res["Y"][-1] == pytest.approx(0.5 * stop_time, rel=1e-9)
