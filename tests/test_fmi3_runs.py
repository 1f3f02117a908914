"""C3P3.fmu runs against C3P.fmu (FMI 2.0): the step-by-step scenario driver and fmpy
simulate_fmu, CS and ME, bit for bit; arrays set and read whole, in part and mixed; Int32 `mode`;
FMU state get/set/serialize through fmi3 functions."""
from __future__ import annotations


import numpy as np
import pytest
from fmpy import simulate_fmu

from fmi3_helpers import (from2, to3,
                          raw_f64, raw_i32, raw_vrs, call_status, OK)
from fmu_helpers import OUT_SCALAR, OUT_VEC, expand, run_scenario, scenario_params
from me_helpers import rk4, MeInstance, inputs_dict, me_params
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS
from traj_common import fmu_run
from fmi3_helpers import record as _record, fig9p_start as _fig9p_start, outputs3 as _outputs3, unknowns3_me as _unknowns3_me


# ====================================================================== FMI 3.0 vs FMI 2.0 runs
# compared groups of FMI 2.0 names (all outputs)
OUTPUT_NAMES2 = list(OUT_SCALAR) + [f"{b}[{i}]" for b in OUT_VEC for i in (1, 2, 3)]
RTOL_VS_FMI2 = 1e-12


def _rel_dev(a, b):
    """max |a - b| / max(1, max |b|) per column, the worst column."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(1.0, np.max(np.abs(b), axis=0))
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


@pytest.mark.parametrize("sc_id", ["fig9p", "torque_steps"])
def test_fmi3_step_by_step_run_equals_fmi2(fmu3, fmu, sc_id):
    """The scenario driver of test_trajectories.py (same grid, same inputs, outputs read after
    every step) through fmi3 calls on C3P3.fmu: every output as C3P.fmu gives it."""
    out2, _ = fmu_run(fmu, sc_id)
    out3, log = run_scenario(fmu3, SCENARIOS[sc_id])
    assert np.array_equal(out2["t"], out3["t"])
    devs = {k: _rel_dev(out3[k], out2[k]) for k in out2 if k != "t"}
    worst = max(devs.values())
    n_diff = sum(int(np.count_nonzero(out3[k] != out2[k])) for k in out2)
    print(f"\n{sc_id}: FMI 3.0 vs FMI 2.0 CS step by step: worst rel dev {worst:.2e}, "
          f"{n_diff} values not bit-identical")
    _record(f"CS step-by-step {sc_id} FMI 3.0 vs FMI 2.0", worst)
    assert worst <= RTOL_VS_FMI2, devs
    assert not [m for s, _, m in log if s >= 2], log
    if sc_id == "fig9p":      # the run went through the flips (spec §7)
        assert np.degrees(out3["theta_s"][-1, 1]) == pytest.approx(315.0, abs=1.0)


SIM_CASES = {
    # scenario, stop time, output interval; constant inputs as start values
    "fig9p": (SCENARIOS["fig9p"], 8.0, 0.005, {"v_ref": [0.5, 0.5, 0.0]}),
    "torque_const": (SCENARIOS["torque_const"], 3.0, 0.01, {"tau": [0.3, -0.2, 0.1]}),
}



@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("case", list(SIM_CASES))
def test_fmpy_simulate_fmu3_equals_fmi2(fmu3, fmu, case, fmi_type):
    """fmpy's simulate_fmu on both FMUs with the same start values, tolerance and grid (CS: the
    FMU's own solver between the points; ME: fmpy's CVode, rtol 1e-10): C3P3.fmu's outputs
    (arrays recorded as arrays) equal C3P.fmu's at every point."""
    sc, t_end, dt, inputs = SIM_CASES[case]
    p = scenario_params(sc)
    p.update(inputs)
    kw = dict(fmi_type=fmi_type, stop_time=t_end, output_interval=dt, relative_tolerance=1e-10)
    if fmi_type == "ModelExchange":
        kw["solver"] = "CVode"
    r2 = simulate_fmu(fmu.path, start_values=expand(p), output=OUTPUT_NAMES2,
                      model_description=fmu.md, **kw)
    outs3 = _outputs3(fmu3)
    r3 = simulate_fmu(fmu3.path, start_values=from2(p), output=outs3,
                      model_description=fmu3.md, **kw)
    assert np.array_equal(r2["time"], r3["time"]), (len(r2), len(r3))
    assert len(r3) >= round(t_end / dt) + 1
    assert r3["theta_s"].shape == (len(r3), 3)
    worst, n_diff = 0.0, 0
    for n2 in OUTPUT_NAMES2:
        n3, i = to3(n2)
        a = r3[n3] if i is None else r3[n3][:, i]
        worst = max(worst, _rel_dev(a, r2[n2]))
        n_diff += int(np.count_nonzero(a != r2[n2]))
    print(f"\n{case} {fmi_type}: simulate_fmu C3P3.fmu vs C3P.fmu: worst rel dev {worst:.2e}, "
          f"{n_diff} values not bit-identical")
    _record(f"simulate_fmu {fmi_type} {case} FMI 3.0 vs FMI 2.0", worst)
    assert worst <= RTOL_VS_FMI2
    assert np.hypot(r3["X"][-1], r3["Y"][-1]) > 0.1      # it went somewhere


# ====================================================================== arrays, Int32
def _instantiated(fmu3, name="arr"):
    return fmu3.instance(name)


def test_fmi3_arrays_set_whole_and_read_back(fmu3):
    inst = _instantiated(fmu3)
    s = inst.s
    vr = fmu3.vr
    ts0 = [0.3, -1.2, 2.5]
    assert call_status(lambda: s.fmi3SetFloat64(s.component, raw_vrs(vr["theta_s_0"]), 1,
                                                raw_f64(*ts0), 3)) == OK
    assert call_status(lambda: s.fmi3SetInt32(s.component, raw_vrs(vr["mode"]), 1,
                                              raw_i32(1), 1)) == OK
    s.enterInitializationMode(startTime=0.0)
    assert list(s.getFloat64([vr["theta_s_0"]], 3)) == ts0
    assert s.getInt32([vr["mode"]], 1) == [1]
    s.exitInitializationMode()
    assert list(s.getFloat64([vr["theta_s"]], 3)) == ts0
    alpha = s.getFloat64([vr["alpha"]], 3)
    assert alpha == pytest.approx([np.pi / 6, 5 * np.pi / 6, 3 * np.pi / 2], rel=1e-15)
    inst.free()


def test_fmi3_arrays_and_scalars_mixed_in_one_call(fmu3):
    """Several value references of arrays and scalars in one fmi3SetFloat64 / fmi3GetFloat64
    (values flattened in the order of the references, an array contributing its elements);
    the same as setting and reading them one by one, also with a reference repeated."""
    vr = fmu3.vr
    names = ["X_0", "theta_s_0", "phi_dot_0", "theta_x_0", "d"]
    vals = [0.25, 0.4, -0.7, 1.9, 0.3, 1.0, 2.0, 3.0, 0.05]
    a = fmu3.instance("mixed")
    a.s.setFloat64([vr[n] for n in names], vals)
    b = fmu3.instance("single")
    k = 0
    for n in names:
        m = fmu3.size[n]
        b.s.setFloat64([vr[n]], vals[k:k + m])
        k += m
    for i in (a, b):
        i.s.enterInitializationMode(startTime=0.0)
        i.s.setFloat64([vr["tau"], vr["X_dot_ref"]], [0.1, -0.2, 0.3, 0.0])
        i.s.exitInitializationMode()
    ga = a.get3(names)
    assert list(ga) == vals
    reads = ["X", "theta_s", "Y", "theta_x_dot", "alpha", "phi_dot", "tau_applied", "theta_s"]
    got_a = a.get3(reads)
    got_b = np.concatenate([b.get3([n]) for n in reads])
    assert np.array_equal(got_a, got_b)
    _, off, n = fmu3.layout(reads)
    assert len(got_a) == n == 1 + 3 + 1 + 3 + 3 + 1 + 3 + 3
    assert list(got_a[off["X"]:off["X"] + 1]) == [0.25]
    assert list(got_a[1:4]) == [0.4, -0.7, 1.9] == list(got_a[-3:])
    assert list(got_a[off["tau_applied"]:off["tau_applied"] + 3]) == [0.1, -0.2, 0.3]
    for i in (a, b):
        i.step(0.1, 0.0)
    assert np.array_equal(a.get3(reads), b.get3(reads))
    a.free()
    b.free()


def test_fmi3_int32_mode_selects_the_loop(fmu3):
    """mode is an Int32 parameter: mode 1 through fmi3SetInt32 runs the velocity loop."""
    inst = fmu3.instance("mode")
    inst.s.setInt32([fmu3.vr["mode"]], [1])
    inst.s.enterInitializationMode(startTime=0.0)
    inst.s.setFloat64([fmu3.vr["Y_dot_ref"]], [0.1])
    inst.s.exitInitializationMode()
    assert inst.get3_int(["mode", "max_internal_steps"]) == [1, 100000]
    inst.step(0.2, 0.0)
    assert inst.get3(["Y_dot"])[0] > 0.0
    inst.free()


# ====================================================================== FMU state
F7 = SCENARIOS["fig7p"]


def _start_fig7p(fmu3, name="st"):
    inst = fmu3.instance(name)
    inst.initialize(dict(mode=1, theta_s_0=list(F7.ts0), rel_tol=1e-10, abs_tol=1e-12),
                    {"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.17, 0.0, 0.0]})
    return inst


def _advance(inst, t0, n, h=0.01):
    rows = []
    outs = _outputs3(inst.fmu) + ["e_int_X", "e_int_Y", "e_int_phi", "X_dot_ref_eff"]
    for k in range(n):
        inst.step(h, t0 + k * h if k else t0)
        rows.append(inst.get3(outs))
    return np.array(rows)


def test_fmi3_fmu_state_get_set_bit_for_bit(fmu3):
    inst = _start_fig7p(fmu3)
    _advance(inst, 0.0, 150)
    st = inst.s.getFMUState()
    a = _advance(inst, 1.5, 100)
    inst.set({"a_ref": [0.0, 0.0, 0.0], "v_ref": [1.0, 1.0, 1.0]})   # inputs are state too
    inst.s.setFMUState(st)
    b = _advance(inst, 1.5, 100)
    assert np.array_equal(a, b), np.max(np.abs(a - b))
    inst.s.freeFMUState(st)
    inst.free()


def test_fmi3_fmu_state_serialize_into_other_instances(fmu3):
    inst = _start_fig7p(fmu3, "src")
    _advance(inst, 0.0, 150)
    st = inst.s.getFMUState()
    blob = inst.s.serializeFMUState(st)
    assert isinstance(blob, bytes) and len(blob) > 0
    a = _advance(inst, 1.5, 100)
    st2 = inst.s.deserializeFMUState(blob)
    inst.s.setFMUState(st2)
    assert np.array_equal(_advance(inst, 1.5, 100), a)
    # another instance, initialized with other parameters, mode and inputs, moved on
    other = fmu3.instance("dst")
    other.initialize(dict(mode=0, d=0.05, K_p=1.0, theta_s_0=[1.0, 2.0, 3.0]),
                     {"tau": [1.0, 2.0, 3.0]})
    other.step(0.3, 0.0)
    st3 = other.s.deserializeFMUState(blob)
    other.s.setFMUState(st3)
    assert other.get3(["d"])[0] == 0.04 and other.get3_int(["mode"]) == [1]
    assert np.array_equal(_advance(other, 1.5, 100), a)
    # a fresh instance, only instantiated
    fresh = fmu3.instance("fresh")
    st4 = fresh.s.deserializeFMUState(blob)
    fresh.s.setFMUState(st4)
    assert np.array_equal(_advance(fresh, 1.5, 100), a)
    # serialize -> deserialize -> serialize gives the same bytes
    assert fresh.s.serializeFMUState(st4) == blob
    for i, s_ in ((inst, st), (inst, st2), (other, st3), (fresh, st4)):
        i.s.freeFMUState(s_)
    for i in (inst, other, fresh):
        i.free()


def _snapshot3(inst):
    return np.concatenate([inst.get_x(), inst.get_dx(), inst.get3(_unknowns3_me(inst.fmu))])


def _rk4(inst, t0, n=20, h=0.01):
    return rk4(inst, t0, n, h, _snapshot3)

def test_fmi3_me_fmu_state_bit_for_bit(fmu3):
    c = _fig9p_start()
    inst = fmu3.instance("me_state", kind="me")
    inst.initialize(me_params(DEFAULT, 1, extra=dict(theta_s_0=list(c["x"][3:6]))),
                    inputs_dict(c["u"]))
    _rk4(inst, 0.0, n=30)
    st = inst.s.getFMUState()
    run_a = _rk4(inst, 0.3)
    inst.set_time(5.0)
    inst.set_x(np.full(15, 0.1))
    inst.set(inputs_dict(np.ones(9)))
    inst.s.setFMUState(st)
    assert np.array_equal(_rk4(inst, 0.3), run_a)
    blob = inst.s.serializeFMUState(st)
    other = fmu3.instance("me_state_dst", kind="me")
    other.initialize(me_params(DEFAULT.with_(d=0.05), 0, K_p=1.0), inputs_dict(np.ones(9)))
    other.set_x(np.full(15, -0.2))
    st2 = other.s.deserializeFMUState(blob)
    other.s.setFMUState(st2)
    assert other.get3_int(["mode"]) == [1]
    assert np.array_equal(_rk4(other, 0.3), run_a)
    inst.s.freeFMUState(st)
    other.s.freeFMUState(st2)
    inst.free()
    other.free()


def test_fmi3_me_run_equals_fmi2_me_run(fmu3, fmu):
    """The same RK4 through fmi3 ME calls and fmi2 ME calls: identical states, derivatives and
    outputs (ME vs ME, bit for bit expected, 1e-12 asserted)."""
    c = _fig9p_start()
    p = me_params(DEFAULT, 1, extra=dict(theta_s_0=list(c["x"][3:6])))
    i3 = fmu3.instance("me3", kind="me")
    i3.initialize(p, inputs_dict(c["u"]))
    i2 = MeInstance(fmu, "me2")
    i2.initialize(p, inputs_dict(c["u"]))
    U3 = _unknowns3_me(fmu3)
    names2 = fmu3.flat_names(U3)

    a = _rk4(i3, 0.0, n=100)
    b = rk4(i2, 0.0, 100, 0.01, lambda i: np.concatenate([i.get_x(), i.get_dx(), i.get(names2)]))
    d = _rel_dev(a, b)
    print(f"\nME RK4 1 s of fig9p, FMI 3.0 vs FMI 2.0: {d:.2e}, "
          f"{int(np.count_nonzero(a != b))} values not bit-identical")
    _record("ME RK4 fig9p FMI 3.0 vs FMI 2.0", d)
    assert d <= RTOL_VS_FMI2
    i3.free()
    i2.free()
