"""The c3p package (the wheel of `cargo xtask wheel`) against C3P.fmu through fmpy.

* ``c3p.simulate`` on the FMU's communication grid gives the FMU's Co-Simulation outputs (the
  FMU driven step by step as tests/fmu_helpers drives it), to 1e-12;
* ``c3p.rhs`` is the FMU's Model Exchange derivatives, ``c3p.jacobian`` its directional
  derivatives column by column, ``c3p.linearize`` its output directional derivatives;
* ``simulate_many`` is a loop of ``simulate`` bit for bit on 1 and 2 threads, and a failed run
  is a ``RunError`` in its slot;
* bad parameters, arguments and shapes raise clear exceptions and leave the interpreter usable.
"""
from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import c3p
import fmu_helpers as FH
import me_helpers as MH
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS

TOL = 1e-12
FIG9P = SCENARIOS["fig9p"]
# the outputs C3P.fmu has as outputs (the package adds the locals v_ref_eff, e_int, der(e_int))
FMU_OUTPUTS = list(FH.OUT_SCALAR) + [f"{n}[{i}]" for n in FH.OUT_VEC for i in (1, 2, 3)]


def fig9p_params(**extra):
    d = FH.scenario_params(FIG9P, DEFAULT, rel_tol=1e-10, abs_tol=1e-12)
    d.update(extra)
    return c3p.Params(**d)


def fmu_run(fmu, p: c3p.Params, grid, inputs_at):
    """C3P.fmu (CS) step by step on `grid`; `inputs_at(t, outputs)` -> dict of inputs to set at t
    (before reading the outputs there) or None."""
    inst = fmu.instance("c3p_package")
    inst.initialize(p.as_dict())
    rows = []
    for k, t in enumerate(grid):
        if k > 0:
            inst.step(grid[k] - grid[k - 1], grid[k - 1])
        before = inst.get(FMU_OUTPUTS)
        u = inputs_at(t, dict(zip(FMU_OUTPUTS, before)))
        if u:
            inst.set(u)
        rows.append(inst.get(FMU_OUTPUTS))
    inst.free()
    rows = np.array(rows)
    return {n: rows[:, j] for j, n in enumerate(FMU_OUTPUTS)}


def assert_same_as_fmu(res, ref):
    for n in FMU_OUTPUTS:
        a, b = res[n], ref[n]
        dev = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))
        assert dev <= TOL, f"{n}: deviates from C3P.fmu by {dev:.3e}"


# ------------------------------------------------------------------ simulate = the FMU (CS)
def test_fig9p_simulated_by_the_package_is_the_fmu_to_1e_12(fmu):
    p = fig9p_params()
    v_ref = list(FIG9P.segments[0][1])
    res = c3p.simulate(p, FIG9P.T_end, reference={"v_ref": v_ref, "a_ref": [0.0, 0.0, 0.0]}, grid="land")
    assert len(res) == FIG9P.n_steps + 1 and res["time"][-1] == FIG9P.T_end
    ref = fmu_run(fmu, p, res["time"], lambda t, o: {"v_ref": v_ref, "a_ref": [0.0] * 3} if t == 0 else None)
    assert_same_as_fmu(res, ref)
    assert res.stats["steps"] > 0 and res.stats["rhs_evaluations"] >= 6 * res.stats["steps"]


def test_a_torque_run_with_a_feedback_callable_is_the_fmu_to_1e_12(fmu):
    p = c3p.Params(theta_s_0=[math.radians(45), math.radians(-45), math.radians(90)],
                   v_0=[0.1, -0.2, 0.3], phi_0=0.4)

    def tau(t, o):   # torques from time and a damping of the measured wheel rates
        return [0.5 * math.sin(t + 0.1) - 0.01 * o["theta_x_dot[1]"], -0.3, 0.2 - 0.01 * o["theta_x_dot[3]"]]

    res = c3p.simulate(p, 1.5, tau=tau, output_interval=0.01)   # a feedback callable lands
    ref = fmu_run(fmu, p, res["time"], lambda t, o: {"tau": tau(t, o)})
    assert_same_as_fmu(res, ref)
    assert np.allclose(res["tau_applied[2]"], -0.3)


def test_constant_torques_are_set_once_and_held_as_in_the_fmu(fmu):
    p = c3p.Params(theta_s_0=[0.3, -1.2, 2.0])
    res = c3p.simulate(p, 1.0, tau=(0.3, -0.2, 0.1), output_interval=0.02, rel_tol=1e-9, grid="land")
    ref = fmu_run(fmu, p.replace(rel_tol=1e-9), res["time"],
                  lambda t, o: {"tau": [0.3, -0.2, 0.1]} if t == 0 else None)
    assert_same_as_fmu(res, ref)


def _native_item(fn, p, t_end, dt, tau=None, reference=None):
    return fn(p, float(t_end), 0.0, float(dt), None, tau, reference, None, None, None)  # lands


def _assert_items_identical(a, b):
    assert len(a) == len(b)
    if len(a) == 2:      # (reason, partial or None)
        assert a[0] == b[0]
        assert (a[1] is None) == (b[1] is None)
        if a[1] is not None:
            _assert_items_identical(a[1], b[1])
        return
    assert a[2] == b[2]                      # solver counts
    assert a[0].tobytes() == b[0].tobytes()  # times, bit for bit
    assert a[1].shape == b[1].shape and a[1].tobytes() == b[1].tobytes()


@pytest.mark.parametrize("case", ["fig9p", "reference callable", "tau feedback", "constant tau", "solver stop"])
def test_the_packages_grid_loop_is_the_runtimes_simulate_bit_for_bit(case):
    """simulate's own grid loop (outputs computed once per point, written straight into the
    result) against c3p_model::simulate itself (``_native._model_simulate``): the same bits."""
    segs = {0: {"v_ref": [0.5, 0.5, 0.0]}, 100: {"v_ref": [0.0, 0.3, 0.2], "a_ref": [0.1, 0.0, 0.0]}}
    runs = {
        "fig9p": (fig9p_params(), FIG9P.T_end, 0.005, None, {"v_ref": [0.5, 0.5, 0.0], "a_ref": [0.0] * 3}),
        "reference callable": (fig9p_params(), 1.5, 0.005, None, lambda t: segs.get(int(round(t / 0.005)))),
        "tau feedback": (c3p.Params(theta_s_0=[0.8, -0.8, 1.6], v_0=[0.1, -0.2, 0.3]), 1.0, 0.01,
                         lambda t, o: [0.5 * math.sin(t) - 0.01 * o["theta_x_dot[1]"], -0.3, 0.2], None),
        "constant tau": (c3p.Params(theta_s_0=[0.3, -1.2, 2.0]), 1.0, 0.02, (0.3, -0.2, 0.1), None),
        "solver stop": (fig9p_params(max_internal_steps=3, max_step=1e-4), 1.0, 0.01, None,
                        {"v_ref": [0.5, 0.5, 0.0]}),
    }
    p, t_end, dt, tau, ref = runs[case]
    lean = _native_item(c3p._native.simulate, p, t_end, dt, tau, ref)
    model = _native_item(c3p._native._model_simulate, p, t_end, dt, tau, ref)
    _assert_items_identical(lean, model)
    assert (len(lean) == 2) == (case == "solver stop")


# ------------------------------------------------------------------ grid="dense" against "land"
def _scaled_deviation(a, b, names, rel, abs_):
    """The largest |a - b| of the outputs `names`, each relative to abs_ + rel max|b| (its scale
    over the run), and which output."""
    return max((np.max(np.abs(a[n] - b[n])) / (abs_ + rel * np.max(np.abs(b[n]))), n) for n in names)


STATE_OUTPUTS = [f"{g}[{i}]" for g in ("theta_s", "theta_s_dot", "theta_x", "theta_x_dot") for i in (1, 2, 3)] + \
    ["X", "Y", "phi", "v[1]", "v[2]", "v[3]"]


def test_fig9p_dense_agrees_with_landing_within_the_tolerance_in_far_fewer_steps():
    """fig9p, 8 s on a 1 ms grid, default tolerances (rel 1e-8): the samples from DOPRI5's
    continuous extension against the run that stops at every sample, within 1e3 tolerances of
    each output's scale (where the casters turn over, near 0.75 s, the two step sequences' global
    errors differ most), with a thirtieth of the steps."""
    p = c3p.Params(**FH.scenario_params(FIG9P, DEFAULT))
    kw = dict(reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.001)
    land = c3p.simulate(p, 8.0, grid="land", **kw)
    dense = c3p.simulate(p, 8.0, **kw)
    assert np.array_equal(dense["time"], land["time"]) and len(dense) == 8001
    dev, name = _scaled_deviation(dense, land, STATE_OUTPUTS, 1e3 * p["rel_tol"], 1e3 * p["abs_tol"])
    assert dev < 1.0, f"{name}: {dev}"
    assert dense.stats["steps"] * 10 < land.stats["steps"], (dense.stats, land.stats)
    assert land.stats["steps"] >= 8000


def test_a_reference_callable_of_t_is_sampled_dense_with_its_changes_as_stops():
    """A piecewise reference as a callable of t (a step at 0.4 s, a ramp from 0.7 s): the dense
    run stops only where it changes and agrees with the landing run (which sets it at every
    grid point); the reference in effect is exactly the callable's at every sample."""
    p = fig9p_params()

    def ref(t):
        if t < 0.4:
            return {"v_ref": [0.2, 0.0, 0.0]}
        if t < 0.7:
            return {"v_ref": [0.2, 0.3, 0.0]}
        return {"v_ref": [0.2, 0.3 + 0.5 * (t - 0.7), 0.0], "a_ref": [0.0, 0.5, 0.0]}

    land = c3p.simulate(p, 1.2, reference=ref, output_interval=0.01, grid="land")
    dense = c3p.simulate(p, 1.2, reference=ref, output_interval=0.01)
    want = np.array([ref(t)["v_ref"][1] for t in dense["time"]])
    assert np.max(np.abs(dense["v_ref_eff[2]"] - want)) < 1e-14
    dev, name = _scaled_deviation(dense, land, STATE_OUTPUTS, 1e3 * p["rel_tol"], 1e3 * p["abs_tol"])
    assert dev < 1.0, f"{name}: {dev}"
    assert dense.stats["steps"] < land.stats["steps"], (dense.stats, land.stats)


def test_grid_takes_dense_or_land():
    with pytest.raises(ValueError, match='grid = .exact. must be "dense"'):
        c3p.simulate(c3p.Params(), 0.1, grid="exact")


def test_a_reference_callable_is_set_at_every_grid_point():
    p = fig9p_params()
    # the same ramp set once (extrapolated by the runtime) or re-set at every point
    once = c3p.simulate(p, 1.0, reference={"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.0, 0.2, 0.0]})
    every = c3p.simulate(p, 1.0, reference=lambda t: {"v_ref": [0.0, 0.2 * t, 0.0], "a_ref": [0.0, 0.2, 0.0]})
    assert np.max(np.abs(once["v[2]"] - every["v[2]"])) < 1e-9
    assert np.max(np.abs(once["v_ref_eff[2]"] - 0.2 * once["time"])) < 1e-12


def test_the_result_holds_every_output_by_name_and_groups_as_columns():
    res = c3p.simulate(c3p.Params(), 0.1, tau=[0.1, 0.1, 0.1])
    assert res.names == [n for n, _ in c3p.output_names()]
    assert set(FMU_OUTPUTS) <= set(res.names) and "der(e_int[1])" in res.names
    assert res["theta_s"].shape == (len(res), 3)
    assert np.array_equal(res["theta_s"][:, 1], res["theta_s[2]"])
    with pytest.raises(KeyError, match="no output"):
        res["theta"]
    assert res["X"].dtype == np.float64 and not res["X"].flags.writeable


def test_to_pandas_gives_a_frame_indexed_by_time():
    pd = pytest.importorskip("pandas")
    res = c3p.simulate(c3p.Params(), 0.05, tau=[0.1, 0.0, 0.0])
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "time"
    assert np.array_equal(df["power"].to_numpy(), res["power"])


# ------------------------------------------------------------------ rhs / jacobian = the FMU (ME)
POINTS = [MH.random_point(k) for k in range(6)] + [MH.fig9p_start(), MH.trailing()]


def me_instance(fmu, pt, mode):
    inst = MH.MeInstance(fmu, f"me_{mode}")
    inst.initialize(MH.me_params(pt["P"], mode=mode, K_p=pt["K_p"], K_i=pt["K_i"], lambda2=pt["lambda2"]))
    inst.set(MH.inputs_dict(pt["u"]))
    inst.set_x(pt["x"])
    return inst


def params_of(pt, mode):
    return c3p.Params(**MH.me_params(pt["P"], mode=mode, K_p=pt["K_p"], K_i=pt["K_i"], lambda2=pt["lambda2"]))


def u_of(pt, mode):
    return pt["u"] if mode == 1 else pt["u"][:3]


@pytest.mark.parametrize("mode", [0, 1])
def test_rhs_is_the_fmus_model_exchange_derivatives(fmu, mode):
    for pt in POINTS:
        inst = me_instance(fmu, pt, mode)
        want = inst.get_dx()
        inst.free()
        got = c3p.rhs(pt["x"], u_of(pt, mode), params_of(pt, mode))
        dev = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))
        assert dev <= TOL, f"rhs deviates from the FMU by {dev:.3e}"


@pytest.mark.parametrize("mode", [0, 1])
def test_jacobian_is_the_fmus_directional_derivatives(fmu, mode):
    states, ders = MH.state_names(fmu), MH.derivative_names(fmu)
    knowns = states + [n for n, _ in c3p.input_names(mode)]
    assert [n for n, _ in c3p.state_names()] == states
    for pt in POINTS[::2]:
        inst = me_instance(fmu, pt, mode)
        want = np.column_stack([inst.dd(ders, [k], [1.0]) for k in knowns])
        inst.free()
        got = c3p.jacobian(pt["x"], u_of(pt, mode), params_of(pt, mode))
        assert got.shape == (15, len(knowns))
        scale = np.maximum(1.0, np.abs(want).max())
        dev = np.max(np.abs(got - want)) / scale
        assert dev <= 1e-11, f"jacobian deviates from the FMU by {dev:.3e} (scaled by {scale:.3g})"


def test_linearize_is_the_jacobian_and_the_fmus_output_derivatives(fmu):
    mode, pt = 1, POINTS[1]
    p = params_of(pt, mode)
    a, b, c, d = c3p.linearize(pt["x"], pt["u"], p)
    j = c3p.jacobian(pt["x"], pt["u"], p)
    assert np.array_equal(np.hstack([a, b]), j)
    names = [n for n, _ in c3p.output_names()]
    rows = [names.index(n) for n in FMU_OUTPUTS]
    knowns = MH.state_names(fmu) + [n for n, _ in c3p.input_names(mode)]
    inst = me_instance(fmu, pt, mode)
    want = np.column_stack([inst.dd(FMU_OUTPUTS, [k], [1.0]) for k in knowns])
    inst.free()
    got = np.hstack([c, d])[rows]
    dev = np.max(np.abs(got - want)) / max(1.0, np.abs(want).max())
    assert dev <= 1e-11, f"C, D deviate from the FMU by {dev:.3e}"


def test_batched_rhs_and_jacobian_are_the_points_one_by_one():
    p = params_of(POINTS[0], 1)
    xs = np.array([pt["x"] for pt in POINTS]).reshape(2, 4, 15)
    us = np.array([pt["u"] for pt in POINTS]).reshape(2, 4, 9)
    f, j = c3p.rhs(xs, us, p), c3p.jacobian(xs, us, p)
    assert f.shape == (2, 4, 15) and j.shape == (2, 4, 15, 24)
    for i in range(2):
        for k in range(4):
            assert np.array_equal(f[i, k], c3p.rhs(xs[i, k], us[i, k], p))
            assert np.array_equal(j[i, k], c3p.jacobian(xs[i, k], us[i, k], p))
    # one u for every x
    assert np.array_equal(c3p.rhs(xs, us[0, 0], p)[1, 2], c3p.rhs(xs[1, 2], us[0, 0], p))


# ------------------------------------------------------------------ simulate_many
def sweep():
    return [fig9p_params(K_p=kp, K_i=ki) for kp, ki in [(4, 4), (2, 1), (8, 4), (1, 0.5), (6, 2)]]


@pytest.mark.parametrize("threads", [1, 2])
def test_simulate_many_is_a_loop_of_simulate_bit_for_bit(threads):
    ps = sweep()
    kw = dict(reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.01)
    many = c3p.simulate_many(ps, 2.0, threads=threads, progress=False, **kw)
    assert len(many) == len(ps)
    for p, r in zip(ps, many):
        one = c3p.simulate(p, 2.0, **kw)
        assert isinstance(r, c3p.Result) and r.stats == one.stats
        assert np.array_equal(r["time"], one["time"])
        for n in one.names:
            assert np.array_equal(r[n], one[n]), n


def test_a_failing_run_is_a_run_error_in_its_slot_and_the_others_complete():
    """(Landing: the reason names the communication step that failed; a dense run's names the
    stretch between stops, here the whole run, and keeps the samples up to the failure.)"""
    ps = sweep()
    ps[2] = ps[2].replace(max_internal_steps=1, max_step=1e-4)   # cannot reach a 10 ms point
    ps.insert(4, ps[1].replace(max_internal_steps=2, max_step=1e-4))
    out = c3p.simulate_many(ps, 1.0, threads=2, progress=False,
                            reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.01, grid="land")
    bad = [i for i, r in enumerate(out) if isinstance(r, c3p.RunError)]
    assert bad == [2, 4]
    e = out[2]
    assert e.index == 2 and "t = 0.01" in e.reason, e.reason
    assert e.result is not None and len(e.result) == 1    # the start sample
    assert all(isinstance(out[i], c3p.Result) and len(out[i]) == 101 for i in (0, 1, 3, 5))
    with pytest.raises(c3p.SimulationError, match="t = 0.01"):
        c3p.simulate(ps[2], 1.0, reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.01, grid="land")
    dense = c3p.simulate_many(ps, 1.0, threads=2, progress=False,
                              reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.01)
    assert [i for i, r in enumerate(dense) if isinstance(r, c3p.RunError)] == [2, 4]
    assert "the step to t = 1.0 s failed" in dense[2].reason and len(dense[2].result) == 1


def test_simulate_many_takes_initial_states_per_run():
    ps = [c3p.Params()] * 3
    init = [{"theta_s_0": [a, a + 0.1, a - 0.1]} for a in (0.2, 0.5, 0.9)]
    out = c3p.simulate_many(ps, 0.1, initial=init, tau=[0.1, 0.2, 0.3], progress=False)
    for r, i in zip(out, init):
        assert np.array_equal(r["theta_s"][0], i["theta_s_0"])
    with pytest.raises(ValueError, match=r"initial\[1\].*theta_s_0"):
        c3p.simulate_many(ps, 0.1, initial=[{}, {"theta_s_0": [1.0]}, {}], progress=False)


def test_the_gil_is_released_while_runs_go_on():
    """Python in the main thread goes on while another thread is inside simulate_many (with the
    GIL held, the main thread could not run a single bytecode until the call returned)."""
    import threading
    import time

    ps = sweep() * 8   # landing runs long enough (> 0.05 s) on a fast, idle machine too
    span = {}

    def runs():
        span["start"] = time.perf_counter()
        c3p.simulate_many(ps, 4.0, threads=1, progress=False, reference={"v_ref": [0.5, 0.5, 0.0]},
                          grid="land")   # the longer runs
        span["end"] = time.perf_counter()

    th = threading.Thread(target=runs)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    inside = [t for t in ticks if span["start"] + 0.01 < t < span["end"] - 0.01]
    assert span["end"] - span["start"] > 0.05
    assert len(inside) >= 5, f"{len(inside)} main-thread ticks during {span['end'] - span['start']:.3f} s of runs"


# ------------------------------------------------------------------ Params and bad input
def test_params_cover_every_fmu_parameter_by_name_with_defaults(fmu):
    d = c3p.Params().as_dict()
    fmu_params = {v.name: v for v in fmu.md.modelVariables if v.causality == "parameter"}
    assert set(d) == set(fmu_params)
    for n, v in fmu_params.items():
        assert float(d[n]) == float(v.start), n
        if v.type == "Real" and v.min is not None:
            unit, default, lo, hi, _ = c3p.Params.info()[n]
            assert (lo, hi) == (float(v.min), float(v.max)), n
    p = c3p.Params(mode=1, theta_s_0=[1.0, 2.0, 3.0], **{"v_0[2]": 0.5}, K_p=2)
    assert p["theta_s_0"] == [1.0, 2.0, 3.0] and p["v_0[2]"] == 0.5 and p["mode"] == 1
    assert c3p.Params(**p.as_dict()) == p and pickle.loads(pickle.dumps(p)) == p
    assert p.replace(K_p=3.0)["K_p"] == 3.0 and p["K_p"] == 2.0


@pytest.mark.parametrize("kw, match", [
    ({"dd": 1.0}, 'unknown parameter "dd"; the parameters are mode, h, d'),
    ({"d": -0.04}, r"parameter d = -0.04 is outside its range \[0.0001, 10\] m"),
    ({"d": "big"}, r"parameter d must be a real number in \["),
    ({"K_p": float("nan")}, r"parameter K_p = NaN is outside its range"),
    ({"theta_s_0": [1.0, 2.0]}, r"theta_s_0 must be a sequence of 3 real numbers"),
    ({"theta_s_0": [1.0, 2.0, "x"]}, r"theta_s_0\[3\] must be a real number"),
    ({"mode": 2}, "mode must be an integer 0 .* or 1"),
    ({"mode": True}, "mode must be an integer"),
    ({"e_int_max": [1.0, -1.0, 1.0]}, r"e_int_max\[2\] = -1 is outside its range \[0, "),
])
def test_bad_parameters_raise_a_value_error_naming_them(kw, match):
    with pytest.raises(ValueError, match=match):
        c3p.Params(**kw)


def test_bad_arguments_and_shapes_raise_and_the_interpreter_stays_usable():
    p = c3p.Params()
    cases = [
        (lambda: c3p.simulate(p, 1.0, reference={"v_ref": [1, 0, 0]}), "reference is the input of mode 1"),
        (lambda: c3p.simulate(p.replace(mode=1), 1.0, tau=[1, 0, 0]), "tau is the input of mode 0"),
        (lambda: c3p.simulate(p, 1.0, tau=[1, 0]), "tau must be a sequence of 3"),
        (lambda: c3p.simulate(p, 1.0, output_interval=0.0), "output interval"),
        (lambda: c3p.simulate(p, -1.0), "t_end"),
        (lambda: c3p.simulate(p, 1.0, rel_tol=-1.0), "rel_tol = -1 is outside"),
        (lambda: c3p.simulate(p, 1.0, model="c4p"), "unknown model 'c4p'"),
        (lambda: c3p.simulate(p, 1.0, mode=3), "mode must be 0"),
        (lambda: c3p.simulate(p, 1.0, mode=1, reference={"v": [0, 0, 0]}), "reference takes the keys"),
        (lambda: c3p.rhs(np.zeros(14), np.zeros(3), p), r"x must have shape \(..., 15\)"),
        (lambda: c3p.rhs(np.zeros(15), np.zeros(9), p), r"u must have shape \(..., 3\)"),
        (lambda: c3p.rhs(np.zeros(15), np.zeros(3), p, mode=1), r"u must have shape \(..., 9\)"),
        (lambda: c3p.jacobian(np.zeros((2, 15)), np.zeros((3, 3)), p), "batch shape"),
        (lambda: c3p.rhs(np.full(15, np.nan), np.zeros(3), p), "non-finite"),
        (lambda: c3p.linearize([["a"] * 15], np.zeros(3), p), "arrays of real numbers"),
        (lambda: c3p.simulate_many([p, "p"], 1.0), r"params\[1\] must be a c3p.Params"),
        (lambda: c3p.simulate_many([p], 1.0, threads=0), "threads must be a positive integer"),
    ]
    for call, match in cases:
        with pytest.raises(ValueError if "c3p.Params" not in match else TypeError, match=match):
            call()
    with pytest.raises(TypeError):
        c3p.simulate("p", 1.0)

    def broken(t, o):
        if t > 0.02:
            raise ZeroDivisionError("from the input function")
        return [0.1, 0.1, 0.1]

    with pytest.raises(ZeroDivisionError, match="from the input function"):
        c3p.simulate(p, 1.0, tau=broken)
    out = c3p.simulate_many([p, p], 0.1, tau=broken, progress=False, threads=2)
    assert all(isinstance(r, c3p.RunError) and "ZeroDivisionError" in r.reason for r in out)
    # still usable
    assert len(c3p.simulate(p, 0.1, tau=[0.1, 0.1, 0.1])) == 21


def test_the_package_names_itself():
    assert c3p.models() == ["c3p", "c3p-slip"]
    assert c3p.__version__ == "0.1.0"
    assert [n for n, _ in c3p.input_names(1)][3:6] == ["v_ref[1]", "v_ref[2]", "v_ref[3]"]
    for f in (c3p.simulate, c3p.simulate_many, c3p.rhs, c3p.jacobian, c3p.linearize, c3p.Params):
        assert f.__doc__ and len(f.__doc__) > 80, f
