"""The energy balance of c3p-model.md §10.2 through C3P.fmu with every real-robot extension on:
T(t_end) - T(0) = integral over [0, t_end] of (power_drive - power_dissipated), to 1e-9 J.

The FMU runs as Model Exchange (fmpy FMU2Model) inside scipy's DOP853 at rtol = atol = 1e-12:
before every derivative evaluation the time, the continuous states and the inputs are set (in
mode 0 the wheel torques are smooth sinusoids of time), then the derivatives and the outputs
power_drive, power_dissipated are read; the energy integral is one more state of the integrator,
so it is as accurate as the trajectory.  kinetic_energy is read from the FMU at the two ends.

* mode 0: sinusoidal wheel torques from a regular steering start (k_ax has no effect in mode 0;
  tau_max is set above the largest torque, so the input stays smooth);
* mode 1: the fig9p start (c3p-model.md §7) with the velocity step (0.5, 0.5, 0), the axes-level
  loop k_ax > 0 and a torque limit tau_max that clamps for a part of the run.

Along both runs power_dissipated >= 0, and the dissipated work is a sizeable part of the
energy budget (so the balance tests the dissipation, not only T = integral of power_drive).
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from me_helpers import MeInstance, inputs_dict, state_names as fmu_state_names
from reference import extensions_sympy as E
from reference.scenarios import SCENARIOS

N = 3
T_END = 5.0
RTOL = ATOL = 1e-12
ENERGY_TOL = 1e-9                     # J
P_EXT = E.XDEFAULT.with_(x_G=0.04, y_G=-0.025, b_s=0.01, f_s=0.02, b_x=0.005, f_x=0.01,
                         c_rr=0.015, omega_c=0.1)
CTRL = dict(K_p=4.0, K_i=4.0, lambda2=1e-2)

# mode 0: tau_i(t) = A_i sin(w_i t + ph_i) + c_i
TAU_A = np.array([0.50, 0.40, 0.55])
TAU_W = np.array([2.1, 3.3, 1.4])
TAU_PH = np.array([0.0, 1.0, -0.7])
TAU_C = np.array([0.05, -0.04, 0.02])
TS0_MODE0 = np.radians([45.0, -45.0, 90.0])

# mode 1: fig9p
F9 = SCENARIOS["fig9p"]
V_REF = np.array(F9.segments[0][1], float)
K_AX = 0.03
TAU_MAX = 1.0
TAU_MAX_MODE0 = 2.0                   # above max |torques(t)|: set, never reached


def torques(t):
    return TAU_A * np.sin(TAU_W * t + TAU_PH) + TAU_C


def _run(me, mode, P, ts0, inputs_of_t, label):
    """solve_ivp DOP853 of the FMU's ME derivatives plus the work integral; returns the balance
    error, the integrals and the outputs on a 10 ms grid."""
    inst = MeInstance(me, f"energy_{label}")
    names = ["power_drive", "power_dissipated", "kinetic_energy"]
    taus = [f"tau_applied[{i}]" for i in range(1, N + 1)]
    try:
        inst.initialize(E.fmu_parameters(P, mode=mode, **CTRL), inputs_dict(inputs_of_t(0.0)))
        assert fmu_state_names(me) == E.state_names(N)
        x0 = E.initial_state(P, ts0=ts0)
        nx = x0.size
        vr_out = inst.vr(names)
        vr_in = inst.vr(E.input_names(N))
        n_eval = [0]

        def set_point(t, x):
            inst.set_time(t)
            inst.set_x(x)
            inst.s.setReal(vr_in, [float(v) for v in inputs_of_t(t)])

        def rhs(t, z):
            n_eval[0] += 1
            set_point(t, z[:nx])
            dx = inst.get_dx()
            p_drive, p_diss, _ = inst.s.getReal(vr_out)
            return np.concatenate([dx, [p_drive - p_diss, p_diss]])

        t_grid = np.linspace(0.0, T_END, 501)
        t0 = time.perf_counter()
        sol = solve_ivp(rhs, (0.0, T_END), np.concatenate([x0, [0.0, 0.0]]), method="DOP853",
                        rtol=RTOL, atol=ATOL, t_eval=t_grid, dense_output=False)
        wall = time.perf_counter() - t0
        assert sol.success, sol.message
        rows = []
        for k, t in enumerate(sol.t):
            set_point(t, sol.y[:nx, k])
            rows.append(inst.get(names + taus))
        Y = np.array(rows)
    finally:
        inst.free()
    T = Y[:, 2]
    W_net, W_diss = sol.y[nx, -1], sol.y[nx + 1, -1]
    err = (T[-1] - T[0]) - W_net
    print(f"\n{label}: T(0) = {T[0]:.6f} J, T({T_END:g}) = {T[-1]:.6f} J, "
          f"int P_drive = {W_net + W_diss:.6f} J, int P_diss = {W_diss:.6f} J, "
          f"energy-balance error {err:.3e} J ({sol.t.size} samples, {n_eval[0]} evaluations, "
          f"{wall:.1f} s)")
    return dict(t=sol.t, err=err, W_net=W_net, W_diss=W_diss, T=T, p_diss=Y[:, 1], p_drive=Y[:, 0],
                tau=Y[:, 3:3 + N], x=sol.y[:nx].T)


def test_energy_balance_mode0_sinusoidal_torques(me):
    P = P_EXT.with_(k_ax=K_AX, tau_max=TAU_MAX_MODE0)
    r = _run(me, 0, P, TS0_MODE0,
             lambda t: np.concatenate([torques(t), np.zeros(6)]), "mode 0")
    assert abs(r["err"]) <= ENERGY_TOL, \
        f"mode 0: T(5) - T(0) - int(P_drive - P_diss) = {r['err']:.3e} J > {ENERGY_TOL:g} J"
    assert np.all(r["p_diss"] >= 0.0), f"power_dissipated < 0: min {r['p_diss'].min():.3e}"
    assert r["W_diss"] > 0.2 * max(r["W_net"] + r["W_diss"], 0.0) and r["W_diss"] > 0.05, \
        f"the run must dissipate: {r['W_diss']:.4f} J"
    assert r["T"].max() > 0.05, "it moved"
    assert np.allclose(r["tau"], [torques(t) for t in r["t"]], rtol=0, atol=1e-15), \
        "tau_applied = the input (the limit not reached)"


def test_energy_balance_mode1_fig9p_with_torque_limit(me):
    P = P_EXT.with_(k_ax=K_AX, tau_max=TAU_MAX)
    r = _run(me, 1, P, np.array(F9.ts0),
             lambda t: np.concatenate([np.zeros(N), V_REF, np.zeros(3)]), "mode 1")
    assert abs(r["err"]) <= ENERGY_TOL, \
        f"mode 1: T(5) - T(0) - int(P_drive - P_diss) = {r['err']:.3e} J > {ENERGY_TOL:g} J"
    assert np.all(r["p_diss"] >= 0.0), f"power_dissipated < 0: min {r['p_diss'].min():.3e}"
    assert r["W_diss"] > 0.2 * (r["W_net"] + r["W_diss"]) and r["W_diss"] > 0.05, \
        f"the run must dissipate: {r['W_diss']:.4f} J"
    clamped = np.any(np.abs(r["tau"]) == TAU_MAX, axis=1)
    frac = clamped.mean()
    print(f"mode 1: tau_max {TAU_MAX} N m clamps at {frac:.0%} of the samples")
    assert 0.02 < frac < 0.8, f"the torque limit must act part of the time ({frac:.2f})"
    assert np.all(np.abs(r["tau"]) <= TAU_MAX)
    v_end = r["x"][-1, 3 + 2 * N:6 + 2 * N]
    assert np.linalg.norm(v_end - V_REF) < 0.05, f"it follows the reference: v(5) = {v_end}"
