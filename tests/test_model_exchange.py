"""Model Exchange of C3P.fmu as an importer runs it (fmu-interface.md "Model Exchange"):

* the ME description (states in spec order, derivatives, capabilities, the 10 ME functions) and
  the initial state and nominals;
* fmpy's CVode on the ME interface against CS and the reference (fig6b, fig9p), and the ME
  right-hand side through the reference's own integrator with exact inputs (fig6b, fig7p);
* FMU state get/set/serialize in ME, bit for bit;
* bad ME calls, one subprocess per case (me_cases.py).

The derivatives and directional derivatives are in test_model_exchange_derivatives.py, the
ModelStructure in test_model_exchange_structure.py; shared helpers and test points in
me_helpers.py.
"""
from __future__ import annotations

import ctypes
import subprocess
import sys

import numpy as np
import pytest

import me_cases
from conftest import TESTS_DIR
from fmu_helpers import expand
from me_helpers import (rk4, MeInstance, state_names, derivative_names, me_params, inputs_dict,
                        fig9p_start, record)
from reference import jacobian as RJ
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS
from reference.simulate import simulate
from traj_common import fmu_run

ME_FUNCTIONS = """fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode
fmi2CompletedIntegratorStep fmi2SetTime fmi2SetContinuousStates fmi2GetDerivatives
fmi2GetEventIndicators fmi2GetContinuousStates fmi2GetNominalsOfContinuousStates""".split()


# ====================================================================== description
def test_me_description(me):
    md = me.md
    mex = md.modelExchange
    assert mex.modelIdentifier == "C3P" == md.coSimulation.modelIdentifier
    assert md.numberOfContinuousStates == 15
    assert md.numberOfEventIndicators == 0
    assert state_names(me) == RJ.STATES, state_names(me)
    assert derivative_names(me) == RJ.DERIVATIVES, derivative_names(me)
    assert mex.providesDirectionalDerivative and md.coSimulation.providesDirectionalDerivative
    assert mex.canGetAndSetFMUstate and mex.canSerializeFMUstate
    for i in (1, 2, 3):
        e, de = me.vars[f"e_int[{i}]"], me.vars[f"der(e_int[{i}])"]
        assert e.variability == "continuous" and de.variability == "continuous"
        assert de.derivative is e
        assert de.causality == "local", de.causality
    lib = ctypes.CDLL(str(me.dir) + "/binaries/linux64/C3P.so")
    missing = [f for f in ME_FUNCTIONS if not hasattr(lib, f)]
    assert not missing, missing


def test_me_initial_state_and_nominals(me):
    """After initialization the continuous states are the start values (e_int = 0), in order."""
    P = DEFAULT
    inst = MeInstance(me)
    p = me_params(P, 1, extra=dict(X_0=0.3, Y_0=-0.2, phi_0=0.1, theta_s_0=[0.4, -1.0, 2.0],
                                   theta_x_0=[1.0, 2.0, 3.0], v_0=[0.1, -0.05, 0.2]))
    inst.initialize(p, inputs_dict([0.1, 0.2, 0.3, 0.5, 0.5, 0.0, 0.0, 0.1, 0.0]))
    x = inst.get_x()
    exp = [0.3, -0.2, 0.1, 0.4, -1.0, 2.0, 1.0, 2.0, 3.0, 0.1, -0.05, 0.2, 0, 0, 0]
    assert np.array_equal(x, exp), x
    assert np.array_equal(inst.nominals(), np.ones(15))
    assert np.array_equal(inst.get(RJ.STATES), x)      # the state variables read the same
    inst.free()


# ====================================================================== ME simulation (CVode)
def _signals(sc):
    """fmpy input signal: v_ref(t) itself (ME: no extrapolation) and a_ref, with a duplicated
    time row at every kink (an input event)."""
    rows = []
    segs = list(sc.segments)
    for k, (t0, v, a) in enumerate(segs):
        t1 = segs[k + 1][0] if k + 1 < len(segs) else sc.T_end
        for t in (t0, t1):
            vr = [v[i] + a[i] * (t - t0) for i in range(3)]
            rows.append((t, *vr, *a))
    names = [f"v_ref[{i}]" for i in (1, 2, 3)] + [f"a_ref[{i}]" for i in (1, 2, 3)]
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    return np.array(rows, dtype=dtype)


ME_CVODE_RTOL = 1e-10
ME_SIM_TOL = {"fig6b": (1e-6, 1e-6), "fig9p": (3e-5, 3e-5)}   # (vs reference, vs CS), abs


@pytest.mark.parametrize("sc_id", ["fig6b", "fig9p"])
def test_me_cvode_matches_cs_and_reference(me, fmu_file, sc_id):
    from fmpy import simulate_fmu
    sc = SCENARIOS[sc_id]
    ref = simulate(sc)
    start = expand(me_params(DEFAULT, sc.mode, sc.K_p, sc.K_i, sc.lambda2,
                             extra=dict(theta_s_0=list(sc.ts0), v_0=list(sc.v0),
                                        X_0=sc.pose0[0], Y_0=sc.pose0[1], phi_0=sc.pose0[2])))
    res = simulate_fmu(fmu_file, fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=ME_CVODE_RTOL, stop_time=sc.T_end,
                       output_interval=sc.dt, start_values=start, input=_signals(sc),
                       output=RJ.STATES + [f"tau_applied[{i}]" for i in (1, 2, 3)],
                       model_description=me.md)
    t = res["time"]
    # one row per grid time (events repeat a time: keep the last)
    idx = []
    for tk in ref["t"]:
        j = np.flatnonzero(np.abs(t - tk) <= 1e-9)
        assert len(j), f"no ME sample at t = {tk}"
        idx.append(j[-1])
    me_y = np.column_stack([res[n][idx] for n in RJ.STATES])
    dev_ref = np.max(np.abs(me_y - ref["y"]), axis=0)
    cs, _ = fmu_run(me, sc_id)
    cs_y = np.column_stack([cs["X"], cs["Y"], cs["phi"], cs["theta_s"], cs["theta_x"], cs["v"]])
    dev_cs = np.max(np.abs(me_y[:, :12] - cs_y), axis=0)
    cs_ref = np.max(np.abs(cs_y - ref["y"][:, :12]), axis=0)
    groups = dict(pose=slice(0, 3), steering=slice(3, 6), wheel=slice(6, 9),
                  velocity=slice(9, 12), e_int=slice(12, 15))
    report = {g: (float(np.max(dev_ref[s])),
                  float(np.max(dev_cs[s])) if s.stop <= 12 else float("nan"),
                  float(np.max(cs_ref[s])) if s.stop <= 12 else float("nan"))
              for g, s in groups.items()}
    print(f"\n{sc_id} (CVode rtol {ME_CVODE_RTOL:g}): worst abs deviation "
          "ME-ref / ME-CS / CS-ref: " +
          ", ".join(f"{g} {a:.2e}/{b:.2e}/{c:.2e}" for g, (a, b, c) in report.items()))
    record(f"CVode {sc_id} vs reference (pose, steering, velocity)",
            max(report[g][0] for g in ("pose", "steering", "velocity")))
    tol_ref, tol_cs = ME_SIM_TOL[sc_id]
    wheel_scale = max(1.0, float(np.max(np.abs(ref["y"][:, 6:9]))))
    # fmpy 0.3.32's CVode right-hand side does not re-apply the inputs (sundials/__init__.py
    # CVodeSolver.f: set_time, set_x, get_dx only), so v_ref is held between output points and
    # CVode's overshoot: e_int (= integral of v_ref - v) is comparable only where v_ref is constant
    groups_checked = ["pose", "steering", "velocity"]
    if all(all(a == 0 for a in seg[2]) for seg in sc.segments):
        groups_checked.append("e_int")
    for g in groups_checked:
        assert report[g][0] <= tol_ref, f"{sc_id}: ME vs reference {g}: {report[g][0]:.3e}"
    assert report["wheel"][0] <= tol_ref * wheel_scale, report
    for g in ("pose", "steering", "velocity"):
        assert report[g][1] <= tol_cs, f"{sc_id}: ME vs CS {g}: {report[g][1]:.3e}"


@pytest.mark.parametrize("sc_id", ["fig6b", "fig7p"])
def test_me_with_exact_inputs_matches_reference(me, sc_id):
    """The FMU's ME right-hand side integrated by the reference's own integrator (solve_ivp DOP853,
    rtol 1e-10, atol 1e-12, max step 2 ms, restarted at the ramp kinks), with v_ref(t), a_ref(t)
    set in every evaluation: the whole state including e_int matches the reference run."""
    from scipy.integrate import solve_ivp
    from reference.simulate import RTOL, ATOL, MAX_STEP, initial_state
    sc = SCENARIOS[sc_id]
    ref = simulate(sc)
    inst = MeInstance(me, f"exact_{sc_id}")
    inst.initialize(me_params(DEFAULT, sc.mode, sc.K_p, sc.K_i, sc.lambda2,
                              extra=dict(theta_s_0=list(sc.ts0))))
    try:
        def rhs(t, x, k):
            v, a = sc.inputs_at(t, k)
            inst.set_time(t)
            inst.set({"v_ref": v, "a_ref": a})
            inst.set_x(x)
            return inst.get_dx()

        bps = list(sc.breakpoints()) + [sc.T_end]
        y = initial_state(sc)
        assert np.array_equal(inst.get_x(), y)
        Y = np.zeros_like(ref["y"])
        Y[0] = y
        for k in range(len(bps) - 1):
            mask = (ref["t"] > bps[k]) & (ref["t"] <= bps[k + 1])
            sol = solve_ivp(rhs, (bps[k], bps[k + 1]), y, method="DOP853", rtol=RTOL, atol=ATOL,
                            max_step=MAX_STEP, t_eval=ref["t"][mask], args=(k,))
            assert sol.success, sol.message
            Y[mask] = sol.y.T
            y = sol.y[:, -1]
    finally:
        inst.free()
    dev = np.max(np.abs(Y - ref["y"]), axis=0)
    groups = dict(pose=slice(0, 3), steering=slice(3, 6), wheel=slice(6, 9),
                  velocity=slice(9, 12), e_int=slice(12, 15))
    rep = {g: float(np.max(dev[s_])) for g, s_ in groups.items()}
    print(f"\n{sc_id} through ME + DOP853: worst abs deviation from the reference: " +
          ", ".join(f"{g} {v:.2e}" for g, v in rep.items()))
    record(f"ME + DOP853 {sc_id} vs reference (all states)", max(rep.values()))
    wheel_scale = max(1.0, float(np.max(np.abs(ref["y"][:, 6:9]))))
    for g, v in rep.items():
        assert v <= 1e-9 * (wheel_scale if g == "wheel" else 1.0), rep


# ====================================================================== FMU state in ME
def _me_snapshot(inst):
    return np.concatenate([inst.get_x(), inst.get_dx(), inst.get(RJ.UNKNOWNS)])


def _rk4(inst, t0, n=20, h=0.01):
    """A fixed-step RK4 run through the ME interface (states, derivatives, time)."""
    return rk4(inst, t0, n, h, _me_snapshot)

def test_me_fmu_state_bit_for_bit(me):
    c = fig9p_start()
    inst = MeInstance(me, "me_state")
    inst.initialize(me_params(DEFAULT, 1), inputs_dict(c["u"]))
    _rk4(inst, 0.0, n=30)                       # to 0.3 s
    snap = _me_snapshot(inst)
    st = inst.s.getFMUstate()
    run_a = _rk4(inst, 0.3)
    # disturb everything the state holds, then restore
    inst.set_time(5.0)
    inst.set_x(np.full(15, 0.1))
    inst.set(inputs_dict(np.ones(9)))
    inst.s.setFMUstate(st)
    assert np.array_equal(_me_snapshot(inst), snap)
    run_b = _rk4(inst, 0.3)
    assert np.array_equal(run_a, run_b), np.max(np.abs(run_a - run_b))
    # serialized into another ME instance initialized with other parameters, mode and inputs
    blob = inst.s.serializeFMUstate(st)
    other = MeInstance(me, "me_state_dst")
    other.initialize(me_params(DEFAULT.with_(d=0.05), 0, K_p=1.0), inputs_dict(np.ones(9)))
    other.set_x(np.full(15, -0.2))
    st2 = other.s.deSerializeFMUstate(blob)
    other.s.setFMUstate(st2)
    assert np.array_equal(_me_snapshot(other), snap)
    assert other.get(["d"])[0] == DEFAULT.d and other.s.getInteger([me.vr["mode"]])[0] == 1
    run_c = _rk4(other, 0.3)
    assert np.array_equal(run_a, run_c), np.max(np.abs(run_a - run_c))
    for s_, i in ((st, inst), (st2, other)):
        i.s.freeFMUstate(s_)
    inst.free()
    other.free()


# ====================================================================== bad ME calls
@pytest.mark.parametrize("case", list(me_cases.CASES))
def test_bad_me_call(me, fmu_file, case):
    p = subprocess.run([sys.executable, str(TESTS_DIR / "me_cases.py"), fmu_file, case],
                       capture_output=True, text=True, timeout=120, cwd=str(TESTS_DIR))
    detail = f"\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-5000:]}"
    assert p.returncode == 0 and "CASE OK" in p.stdout, \
        f"case {case}: exit code {p.returncode} (negative = killed by signal){detail}"
