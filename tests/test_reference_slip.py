"""The slip reference itself (reference/slip_sympy.py, c3p-model.md §11), no FMU, against what it
cannot be fitted to:

(0) its pieces against the other references and the spec's formulas: M, G and T equal the
    hand-written Lagrangian of extensions_sympy, Q_d its §10.2 forces, the slip velocities the
    §2.1 contact velocity (s_l = r (J_inx pdot - theta_x_dot), s_t = d (theta_s_dot - J_ins pdot)),
    the friction the §11 law with Q_c = sum J_K^T F; the §11 initial state rolls;
(1) the limit v_c -> 0 (§11 "Limit"): fig6b (0.5 s) against the no-slip simulate.py trajectory,
    the differences shrink in proportion to v_c (three values, ratio 2 each);
(2) energy: dT/dt = P_drive - P_diss - P_slip, pointwise (complex step of T along the motion)
    and integrated along a sliding run with §10 friction on;
(3) the Jacobians (symbolic in mode 0, chained in mode 1) against the complex step and central
    differences;
(4) P_slip >= 0; the eq. (5) slip residual vanishes for a rolling state, equals
    (I - A A^+)[-s_l/r; s_t/d] in general and is nonzero when a wheel slips;
(5) frame symmetry: rotating the robot rotates the accelerations; translations and wheel angles
    change nothing; relabelling the casters of the 120-degree-symmetric C3P turns the robot.

The 4- and 6-caster robots (bench/robots/c4p.toml, c6p.toml) need a sympy derivation each (about
30 s and more, cold): those tests run with C3P_SLOW=1 only.
"""
from __future__ import annotations

import math
import os
import pathlib
import time
import tomllib

import numpy as np
import pytest

from reference import extensions_sympy as E
from reference import slip_sympy as S
from reference import slip_simulate as SS
from reference.params import ALPHA, ROBOT
from reference.scenarios import SCENARIOS
from reference.simulate import simulate as simulate_no_slip

BENCH = pathlib.Path(__file__).resolve().parents[1] / "bench" / "robots"
SLOW = pytest.mark.skipif(os.environ.get("C3P_SLOW") != "1",
                          reason="a cold sympy derivation of 30 s or more: set C3P_SLOW=1")
FRICTION = dict(x_G=0.04, y_G=-0.025, b_s=0.01, f_s=0.02, b_x=0.005, f_x=0.01, c_rr=0.015,
                omega_c=0.1)


def robot(n):
    return ALPHA if n == 3 else S.robot_alpha(BENCH / f"c{n}p.toml")


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def random_state(rng, P, n, slip=1.0, e_int=False):
    """(q, qdot) with the rates rolling (for P's geometry) plus a random slip of size `slip`
    (rad/s); with e_int, a random integrator state appended."""
    q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, n),
                        rng.uniform(-5, 5, n)])
    v = rng.normal(0, 0.4, 3)
    J, Js = E.jacobians(q, P.xparams(), robot(n))
    x = np.concatenate([q, v, Js @ v + slip * rng.normal(0, 1, n),
                        J @ v + slip * rng.normal(0, 1, n)])
    return np.concatenate([x, rng.normal(0, 0.2, 3)]) if e_int else x


def random_slip_params(rng):
    """Every parameter drawn (extensions_sympy.random_xparams: the body parameters around the
    defaults, CoM offset, friction, k_ax) and mu, v_c."""
    return S.slip_params(E.random_xparams(rng), mu=rng.uniform(0.1, 1.0),
                         v_c=10 ** rng.uniform(-3, -1))


# ====================================================================== parameters
def test_the_contact_parameters_are_the_spec_defaults_or_the_slip_description():
    assert (S.SDEFAULT.mu, S.SDEFAULT.v_c) == (S.CONTACT_DEFAULTS["mu"], S.CONTACT_DEFAULTS["v_c"])
    if not S.SLIP_ROBOT.exists():
        assert (S.SDEFAULT.mu, S.SDEFAULT.v_c) == (0.8, 1e-3)      # fmu-interface.md
        return
    slip = tomllib.loads(S.SLIP_ROBOT.read_text())
    base = tomllib.loads(ROBOT.read_text())
    assert slip["contact"]["model"] == "friction"
    assert slip["casters"] == base["casters"]
    for name, row in base["parameters"]["physical"].items():     # the same robot
        assert slip["parameters"]["physical"][name]["value"] == row["value"], name
    assert S.SDEFAULT.xparams() == E.XDEFAULT


# ====================================================================== (0) the pieces
@pytest.mark.parametrize("k", range(6))
def test_M_G_T_and_Q_d_equal_the_extensions_reference(k):
    rng = np.random.default_rng(10 + k)
    n = 3
    P = random_slip_params(rng)
    x = random_state(rng, P, n)
    q, qd = x[:9], x[9:]
    eq = S.equations(q, qd, P)
    M, G, T = E.lagrange_M_G_T(q, qd, P.xparams())
    assert rel(eq["M"], M) < 1e-13 and abs(eq["T"] - T) < 1e-13 * T
    Qd = E.generalized_forces(qd, P.xparams())
    frictionless = S.equations(q, qd, P.with_(mu=0.0))
    assert rel(frictionless["r0"], Qd - G) < 1e-12
    assert abs(eq["power_dissipated"] + Qd @ qd) < 1e-14 * max(1.0, abs(Qd @ qd))


@pytest.mark.parametrize("k", range(6))
def test_slip_velocities_are_the_contact_velocity_of_section_2_1(k):
    """s_l = v_C . w - r theta_x_dot, s_t = v_C . a with v_C = v_H + (phidot + theta_s_dot) d a
    (§2.1, written here from the spec), i.e. r (J_inx pdot - theta_x_dot), d (theta_s_dot -
    J_ins pdot)."""
    rng = np.random.default_rng(20 + k)
    n = 3
    P = random_slip_params(rng)
    x = random_state(rng, P, n)
    q, qd = x[:9], x[9:]
    phi, ts, v = q[2], q[3:6], qd[:3]
    tsd, txd = qd[3:6], qd[6:9]
    b = phi + ts
    w = np.column_stack([-np.sin(b), np.cos(b)])
    a = np.column_stack([np.cos(b), np.sin(b)])
    al = np.asarray(ALPHA)
    v_H = np.column_stack([v[0] - v[2] * P.h * np.sin(phi + al),
                           v[1] + v[2] * P.h * np.cos(phi + al)])
    v_C = v_H + ((v[2] + tsd) * P.d)[:, None] * a
    eq = S.equations(q, qd, P)
    assert rel(eq["slip_long"], np.sum(v_C * w, axis=1) - P.r * txd) < 1e-13
    assert rel(eq["slip_lat"], np.sum(v_C * a, axis=1)) < 1e-13
    J, Js = E.jacobians(q, P.xparams())
    assert rel(eq["slip_long"], P.r * (J @ v - txd)) < 1e-13
    assert rel(eq["slip_lat"], P.d * (tsd - Js @ v)) < 1e-13


@pytest.mark.parametrize("k", range(6))
def test_friction_is_the_regularised_coulomb_law_and_Q_c_its_generalized_force(k):
    rng = np.random.default_rng(30 + k)
    n = 3
    P = random_slip_params(rng)
    x = random_state(rng, P, n, slip=[1.0, 0.03, 1e-3][k % 3])
    q, qd = x[:9], x[9:]
    eq = S.equations(q, qd, P)
    Nl = E.normal_loads(P.xparams())
    sl, st = eq["slip_long"], eq["slip_lat"]
    D = np.sqrt(sl ** 2 + st ** 2 + P.v_c ** 2)
    assert rel(eq["friction_force_long"], -P.mu * Nl * sl / D) < 1e-13
    assert rel(eq["friction_force_lat"], -P.mu * Nl * st / D) < 1e-13
    Fn = np.hypot(eq["friction_force_long"], eq["friction_force_lat"])
    assert np.all(Fn < P.mu * Nl)
    # Q_c = sum J_K,i^T F_i, J_K,i = d v_s,i / d qdot: v_s is linear in qdot, so column k of
    # J_K,i is the (world) slip velocity at qdot = e_k
    b = q[2] + q[3:6]
    w = np.column_stack([-np.sin(b), np.cos(b)])
    a = np.column_stack([np.cos(b), np.sin(b)])
    F = eq["friction_force_long"][:, None] * w + eq["friction_force_lat"][:, None] * a
    Qc = np.zeros(9)
    for kk in range(9):
        ek = S.equations(q, np.eye(9)[kk], P)
        vs = ek["slip_long"][:, None] * w + ek["slip_lat"][:, None] * a   # J_K,i e_k
        Qc[kk] = np.sum(vs * F)
    Qc_ref = eq["r0"] - S.equations(q, qd, P.with_(mu=0.0))["r0"]
    assert rel(Qc_ref, Qc) < 1e-11
    assert abs(eq["power_slip"] + np.sum(F * (sl[:, None] * w + st[:, None] * a))) \
        < 1e-13 * max(1.0, eq["power_slip"])


@pytest.mark.parametrize("sc_id", ["torque_steps", "fig9p"])
def test_the_initial_state_of_section_11_rolls(sc_id):
    sc = SCENARIOS[sc_id]
    x0 = S.scenario_initial_state(sc)
    assert len(x0) == len(S.state_names(3, sc.mode))
    assert np.array_equal(x0[:3], sc.pose0) and np.array_equal(x0[3:6], sc.ts0)
    assert np.array_equal(x0[9:12], sc.v0)
    u = np.concatenate([np.zeros(3), sc.segments[0][1] if sc.mode else np.zeros(3), np.zeros(3)])
    _, y = S.rhs_outputs(x0, u, sc.mode)
    for g in ("slip_long", "slip_lat", "slip_residual"):
        assert np.max(np.abs(S.output_vector(y, g))) < 1e-14, g
    muN = S.SDEFAULT.mu * S.output_vector(y, "normal_load")        # round-off times mu N / v_c
    for g in ("friction_force_long", "friction_force_lat"):
        assert np.all(np.abs(S.output_vector(y, g)) < 1e-12 * muN), g
    assert np.max(np.abs(S.output_vector(y, "v_sensed") - sc.v0)) < 1e-14


# ====================================================================== (1) the no-slip limit
LIMIT_T = 0.5
V_CS = (1e-3, 5e-4, 2.5e-4)


@pytest.fixture(scope="module")
def limit_runs():
    """fig6b (mode 1, open loop: the DLS feed-forward of the ramp, c3p-model.md §7) for 0.5 s,
    with the default mu = 0.8 (the friction used stays below 5 % of mu N_i) and three v_c;
    and the no-slip simulate.py trajectory on the same 5 ms grid."""
    sc = SCENARIOS["fig6b"]
    ref = simulate_no_slip(sc)
    k = int(round(LIMIT_T / sc.dt)) + 1
    grid = ref["t"][:k]
    inputs = lambda t: np.concatenate([np.zeros(3), *sc.inputs_at(t, 0)])
    runs = {}
    for v_c in V_CS:
        P = S.SDEFAULT.with_(v_c=v_c)
        t0 = time.perf_counter()
        out = SS.simulate(S.scenario_initial_state(sc, P), grid, 1, inputs, P, K_p=sc.K_p,
                          K_i=sc.K_i, lambda2=sc.lambda2, outputs=("a", "friction_force_long",
                                                                   "friction_force_lat"))
        out["seconds"] = time.perf_counter() - t0
        runs[v_c] = out
    return ref["y"][:k], ref["dy"][:k], runs


def test_the_slip_model_tends_to_the_no_slip_model_in_proportion_to_v_c(limit_runs):
    y_ref, dy_ref, runs = limit_runs
    devs = {}
    for v_c, out in runs.items():
        x = out["x"]
        devs[v_c] = dict(
            pose=np.max(np.abs(x[:, :3] - y_ref[:, :3])),
            theta_s=np.max(np.abs(x[:, 3:6] - y_ref[:, 3:6])),
            theta_x=np.max(np.abs(x[:, 6:9] - y_ref[:, 6:9])),
            v=np.max(np.abs(x[:, 9:12] - y_ref[:, 9:12])),
            # the acceleration after the contact's initial layer (about 1e-5 s), from 5 ms on
            a=np.max(np.abs(out["a"][1:] - dy_ref[1:, 9:12])))
        Nl = E.normal_loads(E.XDEFAULT)
        use = np.hypot(out["friction_force_long"], out["friction_force_lat"]) / (0.8 * Nl)
        print(f"largest friction use |F_i| / (mu N_i) = {use.max():.4f}")
        assert use.max() < 0.05                      # far from sliding: the §11 limit applies
        print(f"v_c = {v_c:.2e}: " + ", ".join(f"{k} {v:.3e}" for k, v in devs[v_c].items())
              + f"  ({out['seconds']:.1f} s, {out['nfev']} f, {out['njev']} J)")
    for big, small in zip(V_CS, V_CS[1:]):
        ratios = {k: devs[big][k] / devs[small][k] for k in devs[big]}
        print(f"ratio {big:.2e}/{small:.2e}: "
              + ", ".join(f"{k} {r:.4f}" for k, r in ratios.items()))
        for k, r in ratios.items():
            assert 1.9 < r < 2.1, (k, r)
    d = devs[V_CS[0]]                    # and small in absolute terms (0.5 s, v about 0.085 m/s)
    assert d["pose"] < 1e-6 and d["v"] < 1e-5 and d["theta_s"] < 1e-4 and d["a"] < 1e-3


# ====================================================================== (2) energy
def _dT_dt(q, qd, qdd, P, alpha):
    """dT/dt = dT/dq qdot + dT/dqdot qdd by the complex step of T (exact to round-off)."""
    h = 1e-30
    return S.equations(q + 1j * h * qd, qd + 1j * h * qdd, P, alpha)["T"].imag / h


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(5))
def test_the_power_balance_holds_at_every_state(mode, k):
    rng = np.random.default_rng(40 + 10 * mode + k)
    n = 3
    P = random_slip_params(rng).with_(tau_max=0.8)
    x = random_state(rng, P, n, slip=[1.0, 0.05, 0.0][k % 3], e_int=True)
    u = rng.normal(0, 0.6, n + 6)
    f, y = S.rhs_outputs(x, u, mode, P)
    q, qd, qdd = x[:9], x[9:18], f[9:18]
    rhs = y["power_drive"] - y["power_dissipated"] - y["power_slip"]
    scale = y["power_dissipated"] + y["power_slip"] + abs(y["power_drive"])
    assert abs(_dT_dt(q, qd, qdd, P, ALPHA) - rhs) < 1e-12 * scale
    assert y["power_slip"] >= 0.0 and y["power_dissipated"] >= 0.0


def test_energy_balance_along_a_sliding_run_with_friction():
    """Mode 0, sinusoidal torques up to 1 N m from a moving start, mu = 0.1 (mu N_i r = 0.36 N m:
    the wheels spin and slide), the §10 friction and CoM offset on: T(t) - T(0) =
    W_drive - W_diss - W_slip over 0.5 s, and P_slip >= 0 all along."""
    P = S.SDEFAULT.with_(mu=0.1, **FRICTION)
    amp, om, ph, c = (np.array(a) for a in ([0.9, 0.7, 1.0], [2.1, 3.3, 1.4], [0.0, 1.0, -0.7],
                                            [0.05, -0.04, 0.02]))
    inputs = lambda t: np.concatenate([amp * np.sin(om * t + ph) + c, np.zeros(6)])
    x0 = S.initial_state((0.1, -0.2, 0.3), np.radians([45.0, -45.0, 90.0]), (0.1, 0.05, 0.2),
                         P=P)
    t0 = time.perf_counter()
    out = SS.simulate(x0, np.linspace(0.0, 0.5, 51), 0, inputs, P, energy=True,
                      outputs=("kinetic_energy", "power_slip", "power_dissipated",
                               "slip_indicator"))
    T = out["kinetic_energy"]
    err = np.max(np.abs(T - T[0] - (out["W_drive"] - out["W_diss"] - out["W_slip"])))
    print(f"|T - T0 - (W_drive - W_diss - W_slip)| <= {err:.2e} J; W_drive "
          f"{out['W_drive'][-1]:.4f}, W_diss {out['W_diss'][-1]:.4f}, W_slip "
          f"{out['W_slip'][-1]:.4f} J; max slip indicator {out['slip_indicator'].max():.3g}; "
          f"{time.perf_counter() - t0:.1f} s")
    assert err < 1e-9
    assert out["W_slip"][-1] > 1.0 and out["W_diss"][-1] > 1.0     # both are real sinks
    assert np.all(out["power_slip"] >= 0.0) and np.all(out["power_dissipated"] >= 0.0)


# ====================================================================== (3) the Jacobians
_FD6 = ((1, 3 / 4), (2, -3 / 20), (3, 1 / 60))


def central_differences(f, z, h=1e-5):
    """6th-order central differences of f at z, step h max(1, |z_k|) per column (small: the
    friction force turns over on the scale v_c = 1e-3 m/s of the slip velocity)."""
    cols = []
    for k in range(len(z)):
        hk = h * max(1.0, abs(z[k]))
        acc = 0.0
        for m, w in _FD6:
            dz = np.zeros(len(z))
            dz[k] = m * hk
            acc = acc + w * (f(z + dz) - f(z - dz))
        cols.append(acc / hk)
    return np.array(cols).T


def complex_step(f, z, h=1e-30):
    return np.array([np.imag(f(z + 1j * h * np.eye(len(z))[k])) / h for k in range(len(z))]).T


def row_dev(J, J_ref):
    scale = np.maximum(np.max(np.abs(J_ref), axis=1, keepdims=True), 1e-300)
    return float(np.max(np.abs(J - J_ref) / scale))


JAC_POINTS = [(k, slip) for k, slip in enumerate((1.0, 0.3, 0.03, 1e-3, 0.0, 0.0))]


@pytest.mark.parametrize("k,slip", JAC_POINTS)
def test_the_mode_0_jacobian_equals_the_complex_step_and_central_differences(k, slip):
    """Sliding, creeping and rolling states (v_s from O(1) to 0, i.e. across the v_c region),
    §10 friction on, one torque beyond tau_max (slope 0)."""
    rng = np.random.default_rng(60 + k)
    n = 3
    P = random_slip_params(rng).with_(tau_max=0.8)
    x = random_state(rng, P, n, slip=slip)
    tau = np.array([0.3, -1.2, 0.5]) + rng.normal(0, 0.1, 3)
    nx = len(x)
    Jf = S.jacobian(x, tau, P)
    assert Jf.shape == (nx, nx + n) and np.all(Jf[:, nx + 1] == 0.0)       # clamped wheel 2
    f = lambda z: S.derivatives(z[:nx], z[nx:], P)
    z = np.concatenate([x, tau])
    d_cs = row_dev(Jf, complex_step(f, z))
    d_fd = row_dev(Jf, central_differences(f, z))
    print(f"slip {slip:g}: complex step {d_cs:.1e}, central differences {d_fd:.1e}")
    assert d_cs < 1e-12 and d_fd < 1e-7


@pytest.mark.parametrize("k,slip", JAC_POINTS[:4])
def test_the_mode_1_jacobian_equals_the_complex_step_and_central_differences(k, slip):
    rng = np.random.default_rng(70 + k)
    n = 3
    P = random_slip_params(rng)
    x = random_state(rng, P, n, slip=slip, e_int=True)
    v_ref, a_ref = rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3)
    e_int_max = np.array([np.inf, abs(x[-2]) * 0.5, np.inf])        # axis 2 at its limit
    ctrl = dict(K_p=3.0, K_i=2.0, lambda2=0.02, e_int_max=e_int_max)
    if k % 2:                        # the torque limit between the commands: one wheel clamped
        tau_cmd = S.controller(x, v_ref, a_ref, P, **ctrl)["tau_cmd"]
        P = P.with_(tau_max=float(np.median(np.abs(tau_cmd))) * 1.001)
        assert np.sum(np.abs(tau_cmd) > P.tau_max) == 1
    nx = len(x)
    Jf = S.jacobian_mode1(x, v_ref, a_ref, P, **ctrl)
    f = lambda z: S.derivatives_mode1(z[:nx], z[nx:nx + 3], z[nx + 3:], P, **ctrl)
    z = np.concatenate([x, v_ref, a_ref])
    d_cs = row_dev(Jf, complex_step(f, z))
    d_fd = row_dev(Jf, central_differences(f, z))
    print(f"slip {slip:g}: complex step {d_cs:.1e}, central differences {d_fd:.1e}")
    assert d_cs < 1e-12 and d_fd < 1e-7


# ====================================================================== (4) slip power, residual
@pytest.mark.parametrize("k", range(6))
def test_the_slip_residual_is_the_projected_slip(k):
    """[theta_x_dot; theta_s_dot] = A pdot + [-s_l/r; s_t/d] (§2.1, §11), so the eq. (5)
    residual is (I - A A^+)[-s_l/r; s_t/d] and v_sensed - pdot = A^+ [-s_l/r; s_t/d]; it is 0
    for a rolling state."""
    rng = np.random.default_rng(80 + k)
    n = 3
    P = random_slip_params(rng)
    for slip in (0.0, 0.5):
        x = random_state(rng, P, n, slip=slip, e_int=True)
        _, y = S.rhs_outputs(x, rng.normal(0, 0.5, n + 6), k % 2, P)
        res = S.output_vector(y, "slip_residual")
        assert len(res) == 2 * n and abs(y["slip_indicator"] - np.linalg.norm(res)) < 1e-15
        J, Js = E.jacobians(x[:9], P.xparams())
        A = np.vstack([J, Js])
        Ap = np.linalg.pinv(A)
        sv = np.concatenate([-S.output_vector(y, "slip_long") / P.r,
                             S.output_vector(y, "slip_lat") / P.d])
        scale = max(np.linalg.norm(x[12:18]), 1.0)
        assert np.max(np.abs(res - (sv - A @ (Ap @ sv)))) < 1e-12 * scale
        assert np.max(np.abs(S.output_vector(y, "v_sensed") - x[9:12] - Ap @ sv)) < 1e-12 * scale
        if slip == 0.0:
            assert y["slip_indicator"] < 1e-13 * scale and np.max(np.abs(sv)) < 1e-12 * scale


@pytest.mark.parametrize("which", ["spin", "skid"])
def test_one_slipping_wheel_shows_in_the_residual(which):
    """A rolling state, then wheel 1 spins 1 rad/s faster (or its steering turns 1 rad/s faster
    than the platform allows): its slip is exactly -r (or +d) times that, the others roll, and
    the eq. (5) residual is nonzero."""
    rng = np.random.default_rng(90)
    x = random_state(rng, S.SDEFAULT, 3, slip=0.0)
    k = 6 if which == "spin" else 3
    x[9 + k] += 1.0
    eq = S.equations(x[:9], x[9:])
    s = eq["slip_long"] if which == "spin" else eq["slip_lat"]
    other = eq["slip_lat"] if which == "spin" else eq["slip_long"]
    expected = -S.SDEFAULT.r if which == "spin" else S.SDEFAULT.d
    assert abs(s[0] - expected) < 1e-14 and np.max(np.abs(s[1:])) < 1e-14
    assert np.max(np.abs(other)) < 1e-14
    _, res = S.sensed_velocity(x[:9], x[9:])
    print(f"{which}: |residual| = {np.linalg.norm(res):.4f} per rad/s")
    assert np.linalg.norm(res) > 0.1
    assert eq["power_slip"] > 0.0


def test_the_slip_power_is_never_negative():
    rng = np.random.default_rng(95)
    for j in range(200):
        P = random_slip_params(rng)
        x = random_state(rng, P, 3, slip=10 ** rng.uniform(-6, 1))
        eq = S.equations(x[:9], x[9:], P)
        vs2 = eq["slip_long"] ** 2 + eq["slip_lat"] ** 2
        assert eq["power_slip"] >= 0.0
        # = sum mu N |v_s|^2 / sqrt(|v_s|^2 + v_c^2)
        Nl = E.normal_loads(P.xparams())
        exp = np.sum(P.mu * Nl * vs2 / np.sqrt(vs2 + P.v_c ** 2))
        assert abs(eq["power_slip"] - exp) < 1e-12 * exp


# ====================================================================== (5) frames and symmetry
def _rot(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(3))
def test_turning_the_whole_robot_turns_its_accelerations(mode, k):
    """x' = the state seen in a frame turned by psi (pose, world velocities, e_int and the
    references turned, the joint coordinates unchanged): f' is f turned the same way; shifting
    X, Y and the wheel angles changes nothing."""
    rng = np.random.default_rng(100 + 10 * mode + k)
    n = 3
    P = random_slip_params(rng)
    x = random_state(rng, P, n, slip=0.2, e_int=True)
    u = rng.normal(0, 0.5, n + 6)
    psi = rng.uniform(-math.pi, math.pi)
    R = _rot(psi)

    def turn(z, idx_xy, idx_phi=None):
        z = z.copy()
        z[idx_xy] = R @ z[idx_xy]
        if idx_phi is not None:
            z[idx_phi] += psi
        return z

    xr = turn(turn(turn(x, [0, 1], 2), [9, 10]), [18, 19])
    ur = turn(turn(u, [n, n + 1]), [n + 3, n + 4])
    f, y = S.rhs_outputs(x, u, mode, P)
    fr, yr = S.rhs_outputs(xr, ur, mode, P)
    expect = turn(turn(turn(f, [0, 1]), [9, 10]), [18, 19])
    assert rel(fr, expect) < 1e-12
    for g in ("slip_long", "slip_lat", "friction_force_long", "tau_applied", "slip_residual"):
        assert rel(S.output_vector(yr, g), S.output_vector(y, g)) < 1e-12, g
    assert abs(yr["kinetic_energy"] - y["kinetic_energy"]) < 1e-13 * y["kinetic_energy"]
    xs = x.copy()
    xs[[0, 1, 6, 7, 8]] += rng.normal(0, 3, 5)
    assert rel(S.rhs_outputs(xs, u, mode, P)[0][9:], f[9:]) < 1e-13


@pytest.mark.parametrize("mode", [0, 1])
def test_relabelling_the_casters_of_the_symmetric_robot_turns_it(mode):
    """C3P's hips are 120 degrees apart: caster i of a platform turned by -120 degrees sits where
    caster i-1 sat, so (phi - 2pi/3, theta_s[i-1] + 2pi/3, theta_x[i-1], the same world
    velocities and rates relabelled) is the same physical state: the same pdd, the joint
    accelerations relabelled.  (CoM at the centre: equal normal loads.)"""
    assert np.allclose(np.diff(np.degrees(ALPHA)), 120.0)
    rng = np.random.default_rng(120 + mode)
    n = 3
    P = random_slip_params(rng).with_(x_G=0.0, y_G=0.0)
    x = random_state(rng, P, n, slip=0.3, e_int=True)
    u = rng.normal(0, 0.5, n + 6)
    perm = [2, 0, 1]
    xp = x.copy()
    xp[2] -= 2 * math.pi / 3
    xp[3:6] = x[3:6][perm] + 2 * math.pi / 3
    for blk in (slice(6, 9), slice(12, 15), slice(15, 18)):
        xp[blk] = x[blk][perm]
    up = u.copy()
    up[:3] = u[:3][perm]
    f, _ = S.rhs_outputs(x, u, mode, P)
    fp, _ = S.rhs_outputs(xp, up, mode, P)
    assert rel(fp[9:12], f[9:12]) < 1e-11
    for blk in (slice(12, 15), slice(15, 18)):
        assert rel(fp[blk], f[blk][perm]) < 1e-11


def test_energy_balance_in_mode_1_with_the_axes_loop_and_the_torque_limit():
    """fig7p's start and ramp (PI 4/4, c3p-model.md §7), §10 friction, k_ax and a torque limit
    that clamps: T(t) - T(0) = W_drive - W_diss - W_slip over 0.5 s."""
    sc = SCENARIOS["fig7p"]
    P = S.SDEFAULT.with_(k_ax=0.02, tau_max=0.2, **FRICTION)
    inputs = lambda t: np.concatenate([np.zeros(3), *sc.inputs_at(t, 0)])
    t0 = time.perf_counter()
    out = SS.simulate(S.scenario_initial_state(sc, P), np.linspace(0.0, 0.5, 51), 1, inputs, P,
                      K_p=sc.K_p, K_i=sc.K_i, lambda2=sc.lambda2, energy=True,
                      outputs=("kinetic_energy", "tau_applied", "power_slip"))
    T = out["kinetic_energy"]
    err = np.max(np.abs(T - T[0] - (out["W_drive"] - out["W_diss"] - out["W_slip"])))
    clamped = np.mean(np.abs(out["tau_applied"]) == 0.2)
    print(f"mode 1: |T - T0 - W| <= {err:.2e} J (W_drive {out['W_drive'][-1]:.4f} J), clamped "
          f"{clamped:.0%} of the samples; {time.perf_counter() - t0:.1f} s")
    assert err < 1e-10
    assert 0.0 < clamped < 1.0
    assert np.all(out["power_slip"] >= 0.0)


# ====================================================================== N casters
@SLOW
@pytest.mark.parametrize("n", [4, 6])
def test_n_casters_from_the_bench_descriptions(n):
    """c4p / c6p: the pieces against extensions_sympy and §2.1, the power balance, the rolling
    residual and both Jacobians, at a sliding and a rolling state."""
    al = robot(n)
    assert len(al) == n
    nq = 3 + 2 * n
    rng = np.random.default_rng(130 + n)
    P = random_slip_params(rng).with_(tau_max=0.8)
    for slip in (0.5, 0.0):
        x = random_state(rng, P, n, slip=slip, e_int=True)
        q, qd = x[:nq], x[nq:2 * nq]
        u = rng.normal(0, 0.6, n + 6)
        eq = S.equations(q, qd, P, al)
        M, G, T = E.lagrange_M_G_T(q, qd, P.xparams(), al)
        assert rel(eq["M"], M) < 1e-13 and abs(eq["T"] - T) < 1e-13 * T
        assert rel(S.equations(q, qd, P.with_(mu=0.0), al)["r0"],
                   E.generalized_forces(qd, P.xparams(), al) - G) < 1e-12
        J, Js = E.jacobians(q, P.xparams(), al)
        scale = max(1.0, np.linalg.norm(qd))
        assert np.max(np.abs(eq["slip_long"] - P.r * (J @ qd[:3] - qd[3 + n:]))) < 1e-13 * scale
        assert np.max(np.abs(eq["slip_lat"] - P.d * (qd[3:3 + n] - Js @ qd[:3]))) < 1e-13 * scale
        for mode in (0, 1):
            f, y = S.rhs_outputs(x, u, mode, P, alpha=al)
            assert len(f) == len(S.state_names(n, 1)) == 9 + 4 * n
            rhs = y["power_drive"] - y["power_dissipated"] - y["power_slip"]
            scale = y["power_dissipated"] + y["power_slip"] + abs(y["power_drive"]) + 1e-300
            assert abs(_dT_dt(q, qd, f[nq:2 * nq], P, al) - rhs) < 1e-12 * max(scale, 1.0)
            if slip == 0.0:
                assert y["slip_indicator"] < 1e-13 * max(1.0, np.linalg.norm(qd))
        nx = 2 * nq
        f0 = lambda z: S.derivatives(z[:nx], z[nx:], P, al)
        z0 = np.concatenate([x[:nx], u[:n]])
        assert row_dev(S.jacobian(x[:nx], u[:n], P, al), complex_step(f0, z0)) < 1e-12
        ctrl = dict(K_p=3.0, K_i=2.0, lambda2=0.02, alpha=al)
        f1 = lambda z: S.derivatives_mode1(z[:nx + 3], z[nx + 3:nx + 6], z[nx + 6:], P, **ctrl)
        z1 = np.concatenate([x, u[n:]])
        J1 = S.jacobian_mode1(x, u[n:n + 3], u[n + 3:], P, **ctrl)
        assert row_dev(J1, complex_step(f1, z1)) < 1e-12
        assert row_dev(J1, central_differences(f1, z1)) < 1e-7
