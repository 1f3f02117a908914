"""Trajectory cross-checks: the §7 scenarios (mode 1) and torque runs (mode 0) through the FMU
against scipy DOP853 (rtol 1e-10, atol 1e-12, max step 2 ms, restarted at ramp kinks) of the
reference equations, and the §7 reference outcomes read from the FMU's outputs."""
from __future__ import annotations


import numpy as np
import pytest

from reference.scenarios import SCENARIOS
from traj_common import fmu_run, ref_run, deviations

COMPARED = [k for k, s in SCENARIOS.items() if s.tol is not None]


@pytest.mark.parametrize("sc_id", COMPARED)
def test_trajectory_matches_reference(fmu, sc_id):
    sc = SCENARIOS[sc_id]
    out, log = fmu_run(fmu, sc_id)
    ref = ref_run(sc_id)
    assert np.array_equal(out["t"], ref["t"])
    dev = deviations(out, ref)
    print(f"\n{sc_id}: worst deviations FMU - reference: " +
          ", ".join(f"{k} {v:.2e}" for k, v in dev.items()))
    for k in ("pose", "velocity", "steering"):
        assert dev[k] <= sc.tol, f"{sc_id}: worst {k} deviation {dev[k]:.3e} > {sc.tol:g} ({dev})"
    # wheel angles grow large: relative to their range; torques: loose (spikes in flips)
    rng = max(1.0, float(np.max(np.abs(ref["y"][:, 6:9]))))
    assert dev["wheel"] <= sc.tol * rng, dev
    assert dev["tau"] <= (100 if sc.tol >= 1e-5 else 1000) * sc.tol, dev


def test_fig6a_outcomes(fmu):
    out, _ = fmu_run(fmu, "fig6a")
    assert out["t"][-1] == 6.0
    assert round(out["v"][-1, 1], 6) == 0.543912, out["v"][-1, 1]
    assert round(out["Y"][-1], 6) == 2.393214, out["Y"][-1]
    assert np.max(np.abs(out["theta_s"])) < 1e-9          # steering stays 0
    assert np.max(np.abs(out["X"])) < 1e-9 and np.max(np.abs(out["phi"])) < 1e-9
    assert round(np.max(np.abs(out["tau_applied"])), 4) == 0.0686


def test_fig6a_exact_at_kink(fmu):
    """The reference switches at exactly 3.2 s: the acceleration output jumps there."""
    out, _ = fmu_run(fmu, "fig6a")
    t = out["t"]
    i = int(np.flatnonzero(t == 3.2)[0])
    # right after the switch (inputs of the new segment set at 3.2): a_ref = 0, K = 0 -> tau = DLS(0)
    assert abs(out["a"][i, 1]) < 1e-3 < out["a"][i - 1, 1]
    assert abs(out["v"][i, 1] - 0.544) < 2e-4


def _settle(t, ang, final, tol_deg=5.0):
    off = np.where(np.abs(np.degrees(ang - final)) > tol_deg)[0]
    return t[off[-1] + 1] if len(off) else t[0]


def test_fig6b_outcomes(fmu):
    out, _ = fmu_run(fmu, "fig6b")
    t, ts = out["t"], out["theta_s"]
    assert np.round(np.degrees(ts[-1]), 3).tolist() == [0.056, 0.056, 0.058]
    st = [_settle(t, ts[:, i], ts[-1, i]) for i in range(3)]
    assert st == pytest.approx([1.03, 1.04, 1.22], abs=0.011), st
    assert abs(out["v"][-1, 0]) == pytest.approx(4.4e-4, abs=0.06e-4)
    vr = np.where(t < 3.2, 0.17 * t, 0.544)
    assert np.max(np.abs(out["v"][:, 1] - vr)) <= 1.25e-4


def test_fig7p_outcomes(fmu):
    out, _ = fmu_run(fmu, "fig7p")
    t, ts = out["t"], out["theta_s"]
    assert _settle(t, ts[:, 2], ts[-1, 2]) == pytest.approx(1.9, abs=0.1)
    assert np.ptp(ts[-1]) < 1e-6 and np.degrees(ts[-1, 0]) == pytest.approx(-90.0, abs=1.0)
    # casters 1, 2 turn monotonically towards -90 deg until they are done (~1.0 / 1.4 s)
    m = t <= 1.4
    assert np.all(np.diff(ts[m, 0]) < 0) and np.all(np.diff(ts[m, 1]) < 0)
    assert abs(out["v"][-1, 0] - 0.544) < 1e-3


def test_fig9p_outcomes(fmu):
    out, _ = fmu_run(fmu, "fig9p")
    t, ts = out["t"], out["theta_s"]
    d = np.degrees(ts)
    assert d[-1].tolist() == pytest.approx([-45.0, 315.0, -45.0], abs=0.1)
    assert np.round(np.mod(d[-1] + 180, 360) - 180, 2).tolist() == [-45.04] * 3
    done = [_settle(t, ts[:, i], ts[-1, i]) for i in range(3)]
    assert done == pytest.approx([0.92, 0.67, 0.67], abs=0.011), done
    assert np.max(np.abs(out["tau_applied"])) == pytest.approx(2.7, abs=0.05)
    assert out["v"][-1, :2] - 0.5 == pytest.approx([3.8e-4, -3.8e-4], abs=0.05e-4)


def test_fig7_fig9_nominal_outcomes(fmu):
    """Unstable-equilibrium starts: compare end states only (spec §9.5)."""
    out, _ = fmu_run(fmu, "fig7")
    ts = out["theta_s"]
    assert np.ptp(ts[-1]) < 1e-5 and np.degrees(ts[-1, 0]) == pytest.approx(-90.25, abs=1.0)
    assert np.max(np.abs(out["tau_applied"])) < 5.0
    assert abs(out["v"][-1, 0] - 0.544) < 5e-3
    out, _ = fmu_run(fmu, "fig9")
    assert np.abs(out["v"][-1, :2] - 0.5).max() < 2e-3
    assert np.max(np.abs(out["tau_applied"])) < 5.0
    # either exactly on the equilibrium (no flip, as in exact arithmetic) or flipped to -45 deg
    d = np.mod(np.degrees(out["theta_s"][-1]) + 180, 360) - 180
    assert np.all(np.abs(d - 135) < 1e-3) or np.all(np.abs(d + 45) < 1.0), d


def test_reference_extrapolation_equals_resetting(fmu):
    """fig7p (PI on): commanding the ramp once (v_ref(0), a_ref; the FMU extrapolates) and
    re-setting v_ref(t_k) at every point give the same run (no sawtooth)."""
    a, _ = fmu_run(fmu, "fig7p", set_every_step=False)
    b, _ = fmu_run(fmu, "fig7p", set_every_step=True)
    for k in ("X", "Y", "v", "theta_s", "tau_applied"):
        err = np.max(np.abs(a[k] - b[k]))
        assert err <= 1e-8 * max(1.0, np.max(np.abs(b[k]))), (k, err)


def test_fmpy_simulate_fmu_fig9p(fmu_file):
    """The same scenario through fmpy's high-level simulate_fmu (structured input array)."""
    from fmpy import simulate_fmu
    from traj_common import ref_run

    sc = SCENARIOS["fig9p"]
    names = ["v_ref[1]", "v_ref[2]", "v_ref[3]", "a_ref[1]", "a_ref[2]", "a_ref[3]",
             "tau[1]", "tau[2]", "tau[3]"]
    row = (0.5, 0.5) + (0.0,) * 7
    inp = np.array([(0.0,) + row, (sc.T_end,) + row],
                   dtype=[("time", float)] + [(n, float) for n in names])
    start = {"mode": 1, "rel_tol": 1e-10, "abs_tol": 1e-12}
    for i, x in enumerate(sc.ts0):
        start[f"theta_s_0[{i + 1}]"] = x
    res = simulate_fmu(fmu_file, start_values=start, input=inp, stop_time=sc.T_end,
                       output_interval=sc.dt, output=["X", "Y", "phi", "v[1]", "v[2]", "v[3]",
                                                      "theta_s[1]", "theta_s[2]", "theta_s[3]"])
    ref = ref_run("fig9p")
    assert len(res) == len(ref["t"]) and np.allclose(res["time"], ref["t"], rtol=0, atol=1e-9)
    cols = ["X", "Y", "phi", "theta_s[1]", "theta_s[2]", "theta_s[3]", "v[1]", "v[2]", "v[3]"]
    got = np.column_stack([res[c] for c in cols])
    exp = np.column_stack([ref["y"][:, 0:3], ref["y"][:, 3:6], ref["y"][:, 9:12]])
    dev = np.max(np.abs(got - exp))
    print(f"\nfig9p via simulate_fmu: worst deviation {dev:.2e}")
    assert dev <= sc.tol
