"""The §10 extension reference itself (reference/extensions_sympy.py), no FMU:

(a) with every extension at its default it equals the existing references (dynamics_sympy Kane and
    Lagrange, closed_form, jacobian.rhs_outputs and the sympy reference Jacobian) to 1e-12;
(b) Kane (3-D bodies, friction as body loads) and Lagrange + projection (hand-written T, S of
    eqs 2-3, S^T Q) agree with x_G, y_G != 0 and friction on, for N = 3 and N = 4; a third,
    hand-derived closed form of the CoM-offset terms agrees as well;
(c) energy balance T(t) - T(0) = int (P_drive - P_diss) dt over 5 s runs (friction, offset,
    torque limit active), mode 0 and mode 1, N = 3 and N = 4;
(d) the static normal loads (sum m_tot g, moments, symmetric default, least-norm for N > 3);
(e) a 4-caster robot (45, 135, 225, 315 deg) throughout;
and the controller of §10.3 (dissipation compensation, k_ax, limit, anti-windup), the complex-step
Jacobian against 8th-order differences, the FMU parameter map.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from reference import extensions_sympy as E
from reference import dynamics_sympy as DS
from reference import closed_form as C
from reference import kinematics as K
from reference import jacobian as RJ
from reference.params import DEFAULT, ALPHA, random_params
from me_helpers import random_point, SINGULAR

ALPHA4 = tuple(math.radians(a) for a in (45.0, 135.0, 225.0, 315.0))
ROBOTS = {3: ALPHA, 4: ALPHA4}


def rel(a, b):
    """max |a - b| / max |b| (or |a| if b is all zero)."""
    a, b = np.asarray(a), np.asarray(b)
    s = np.max(np.abs(b)) if np.any(b) else max(np.max(np.abs(a)), 1e-300)
    return float(np.max(np.abs(a - b)) / max(s, 1e-300))


def random_q(rng, n):
    return np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, n),
                           rng.uniform(-5, 5, n)])


def random_x(rng, n):
    return np.concatenate([random_q(rng, n), rng.normal(0, 0.4, 3), rng.normal(0, 0.3, 3)])


# ====================================================================== (a) defaults
@pytest.mark.parametrize("k", range(8))
def test_defaults_equal_the_existing_reduced_dynamics(k):
    rng = np.random.default_rng(100 + k)
    P3 = random_params(rng) if k % 2 else DEFAULT
    P = E.xparams(P3)
    q = random_q(rng, 3)
    pd = rng.normal(0, 0.5, 3)
    tau = rng.normal(0, 0.5, 3)
    phi, ts = q[2], q[3:6]
    R = E.reduced(q, pd, P)
    Mr_ds, hr_ds = DS.projected(phi, ts, pd, P3, X=q[0], Y=q[1], tx=q[6:9])
    for ref_M, ref_h in ((Mr_ds, hr_ds), (C.M_r(phi, ts, P3), C.h_r(phi, ts, pd, P3))):
        assert rel(R["M_r"], ref_M) < 1e-12
        assert rel(R["h_r"], ref_h) < 1e-12
    J, Js = E.jacobians(q, P)
    assert rel(J, K.J_inx(phi, ts, P3)) < 1e-13 and rel(Js, K.J_ins(phi, ts, P3)) < 1e-13
    M9, G9, T9 = DS.lagrange_M_G_T(phi, ts, R["qdot"], P3, X=q[0], Y=q[1], tx=q[6:9])
    assert rel(R["M"], M9) < 1e-12 and rel(R["G"], G9) < 1e-12
    for T in (R["T"], E.kinetic_energy(q, pd, P)):
        assert abs(T - C.kinetic_energy_bodies(phi, ts, pd, P3)) < 1e-12 * T
    qdd_ds = DS.kane_accelerations(phi, ts, pd, tau, P3, X=q[0], Y=q[1], tx=q[6:9])
    assert rel(E.kane_accelerations(q, pd, tau, P), qdd_ds) < 1e-12
    assert rel(E.lagrange_accelerations(q, pd, tau, P), qdd_ds) < 1e-12
    assert rel(E.forward_dynamics(q, pd, tau, P), C.forward_dynamics(phi, ts, pd, tau, P3)) < 1e-12
    # the default dissipation is exactly zero
    assert np.all(E.generalized_forces(R["qdot"], P) == 0.0)


def _blockwise(f, f_ref, blocks):
    worst = 0.0
    for b in blocks:
        worst = max(worst, rel(f[b], f_ref[b]))
    return worst


POINTS = [(k, None) for k in range(8)] + [(100 + i, ts) for i, ts in enumerate(SINGULAR.values())]


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k,ts", POINTS, ids=[f"p{k}" for k, _ in POINTS])
def test_defaults_equal_rhs_outputs_and_its_jacobian(mode, k, ts):
    c = random_point(k, ts)
    x, u = c["x"], c["u"]
    ctrl = (c["K_p"], c["K_i"], c["lambda2"])
    P = E.xparams(c["P"])
    f, y = RJ.rhs_outputs(x, u, mode, c["P"], *ctrl)
    fe, ye = E.rhs_outputs_ext(x, u, mode, P, *ctrl)
    # 1e-12, or the round-off the DLS solve amplifies at singular configurations (mode 1)
    R = E.reduced(x[:9], x[9:12], P)
    J = R["S"][6:]
    kappa = np.linalg.cond(J @ np.linalg.solve(R["M_r"], J.T) + c["lambda2"] * np.eye(3))
    tol = max(1e-12, 4e-16 * kappa) if mode == 1 else 1e-12
    blocks = [slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)]
    assert _blockwise(fe, f, blocks) < tol
    groups = {}
    for n in y:
        groups.setdefault(n.split("[")[0], []).append(n)
    for g, names in groups.items():
        a = np.array([ye[n] for n in names])
        b = np.array([y[n] for n in names])
        if g == "det_J_inx":     # exactly singular points: on the scale h/r^3
            assert abs(a[0] - b[0]) < 1e-12 * max(abs(b[0]), P.h / P.r ** 3), (a, b)
            continue
        assert rel(a, b) < tol, (g, a, b, tol)
    assert ye["power_drive"] == ye["power"] and ye["power_dissipated"] == 0.0
    # the complex-step Jacobian of the extended f, y equals the sympy reference Jacobian
    names = RJ.UNKNOWNS
    Jref = RJ.jacobian_matrix(x, u, mode, names, c["P"], *ctrl)
    Jext = E.jacobian_complex_step(x, u, mode, names, P, *ctrl)
    scale = np.maximum(np.max(np.abs(Jref), axis=1, keepdims=True), 1e-300)
    assert float(np.max(np.abs(Jext - Jref) / scale)) < 1e-11


# ====================================================================== (b) Kane vs Lagrange
@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("k", range(6))
def test_kane_equals_lagrange_with_offset_and_friction(n, k):
    rng = np.random.default_rng(200 + 10 * n + k)
    al = ROBOTS[n]
    P = E.random_xparams(rng)
    assert P.x_G != 0.0 and P.y_G != 0.0
    q = random_q(rng, n)
    pd = rng.normal(0, 0.5, 3)
    tau = rng.normal(0, 0.5, n)
    S, _ = E.projection(q, pd, P, al)
    # Kane's 3-D contact constraints hold for qdot = S pdot (S typed from eqs 2, 3)
    assert np.max(np.abs(E.kane_constraint_residual(q, S @ pd, P, al))) < 1e-13
    a_k = E.kane_accelerations(q, pd, tau, P, al)
    a_l = E.lagrange_accelerations(q, pd, tau, P, al)
    assert rel(a_l, a_k) < 1e-12, (a_l, a_k)
    # and the extensions matter: the same state without them differs clearly
    a0 = E.lagrange_accelerations(q, pd, tau, E.xparams(P.base()), al)
    assert rel(a0, a_k) > 1e-4
    no_friction = P.with_(b_s=0.0, f_s=0.0, b_x=0.0, f_x=0.0, c_rr=0.0)
    assert rel(E.kane_accelerations(q, pd, tau, no_friction, al), a_k) > 1e-4
    no_offset = P.with_(x_G=0.0, y_G=0.0)
    assert rel(E.kane_accelerations(q, pd, tau, no_offset, al), a_k) > 1e-4


def _closed_form_N(q, pd, P, al):
    """§5 closed form for N casters (x_G = 0) plus the CoM-offset terms derived by hand:
    r_G = P + rho, rho = R(phi) p_PG: T_G = 1/2 Mp |Pdot + phidot J rho|^2 gives
    dM_r = Mp [[0, 0, -rho_y], [0, 0, rho_x], [-rho_y, rho_x, |rho|^2]], dh_r = -Mp phidot^2 (rho, 0)."""
    n = len(al)
    al = np.asarray(al)
    phi, ts = q[2], q[3:3 + n]
    b = phi + ts
    nw = np.column_stack([-np.sin(b), np.cos(b), P.h * np.cos(al - ts)])
    na = np.column_stack([np.cos(b), np.sin(b), -P.h * np.sin(al - ts)])
    Om = -(na @ pd) / P.d
    tsd = Om - pd[2]
    ndw = np.column_stack([-np.cos(b) * Om, -np.sin(b) * Om, P.h * np.sin(al - ts) * tsd])
    nda = np.column_stack([-np.sin(b) * Om, np.cos(b) * Om, P.h * np.cos(al - ts) * tsd])
    Mr = np.diag([P.M_p, P.M_p, P.I_p]) + P.k_w * nw.T @ nw + P.k_a * na.T @ na
    sw, sa = nw @ pd, na @ pd
    hr = nw.T @ (P.k_w * (ndw @ pd) - P.k_c * sa ** 2) + na.T @ (P.k_a * (nda @ pd) + P.k_c * sw * sa)
    rx = math.cos(phi) * P.x_G - math.sin(phi) * P.y_G
    ry = math.sin(phi) * P.x_G + math.cos(phi) * P.y_G
    Mr = Mr + P.M_p * np.array([[0, 0, -ry], [0, 0, rx], [-ry, rx, rx * rx + ry * ry]])
    hr = hr - P.M_p * pd[2] ** 2 * np.array([rx, ry, 0.0])
    return Mr, hr, nw / P.r


@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("offset", [False, True])
def test_reduced_dynamics_equal_a_hand_closed_form(n, offset):
    rng = np.random.default_rng(300 + n + 7 * offset)
    al = ROBOTS[n]
    for _ in range(10):
        P = E.random_xparams(rng, offset=offset)
        q = random_q(rng, n)
        pd = rng.normal(0, 0.5, 3)
        R = E.reduced(q, pd, P, al)
        Mr, hr, J = _closed_form_N(q, pd, P, al)
        assert rel(R["M_r"], Mr) < 1e-12 and rel(R["h_r"], hr) < 1e-12
        assert rel(E.jacobians(q, P, al)[0], J) < 1e-13
        assert abs(E.kinetic_energy(q, pd, P, al) - 0.5 * pd @ Mr @ pd) < 1e-12 * (pd @ Mr @ pd)
        assert np.all(np.linalg.eigvalsh(R["M_r"]) > 0)


# ====================================================================== (c) energy balance
FRICTION = dict(x_G=0.05, y_G=-0.03, b_s=0.01, f_s=0.02, b_x=0.005, f_x=0.01, c_rr=0.01,
                omega_c=0.05)


def _torques(n):
    def inputs(t):
        tau = [0.5 * math.sin(1.3 * t + 0.7 * i) + 0.1 * (-1) ** i for i in range(n)]
        return np.array(tau + [0.0] * 6)
    return inputs


def _energy_run(n, mode, P, inputs, x0, K_p=E.K_P, K_i=E.K_I):
    tg = np.linspace(0.0, 5.0, 101)
    out = E.simulate_ext(x0, tg, mode, inputs, P, K_p=K_p, K_i=K_i, alpha=ROBOTS[n], rtol=1e-11,
                         atol=1e-12, max_step=np.inf, energy=True,
                         outputs=("kinetic_energy", "tau_applied", "tau_cmd", "power_dissipated"))
    T = out["kinetic_energy"]
    # T by the hand Lagrangian along the run equals 1/2 pdot^T M_r pdot
    k = len(tg) // 2
    xk = out["x"][k]
    q, v = xk[:3 + 2 * n], xk[3 + 2 * n:6 + 2 * n]
    assert abs(T[k] - 0.5 * v @ E.reduced(q, v, P, ROBOTS[n])["M_r"] @ v) < 1e-12 * T[k]
    resid = T - T[0] - (out["W_drive"] - out["W_diss"])
    return out, float(np.max(np.abs(resid)))


@pytest.mark.parametrize("n", [3, 4])
def test_energy_balance_mode0_friction_offset_and_torque_limit(n):
    P = E.XDEFAULT.with_(tau_max=0.4, **FRICTION)
    ts0 = np.radians([45.0, -45.0, 90.0, 10.0][:n])
    x0 = E.initial_state(P, ROBOTS[n], ts0=ts0, v0=(0.1, 0.0, 0.0))
    out, dev = _energy_run(n, 0, P, _torques(n), x0)
    print(f"N = {n} mode 0: |T - T0 - W| <= {dev:.2e} J, W_diss = {out['W_diss'][-1]:.4f} J")
    assert dev < 1e-9
    assert out["W_diss"][-1] > 1.0                          # friction did real work
    assert np.all(out["power_dissipated"] >= 0.0)
    lim = np.abs(out["tau_applied"]) == 0.4
    assert 0.05 < lim.mean() < 0.5                           # the limit acted for a while
    assert np.all(np.abs(out["tau_applied"]) <= 0.4)
    assert np.array_equal(out["tau_applied"][~lim], out["tau_cmd"][~lim])


def test_energy_balance_mode1_axes_loop_and_torque_limit():
    n = 3
    P = E.XDEFAULT.with_(tau_max=1.0, k_ax=0.02, **FRICTION)
    x0 = E.initial_state(P, ALPHA, ts0=np.radians([135.0, 135.5, 134.5]))

    def inputs(t):                                   # a step like fig9p, then a turn
        return np.array([0.0] * n + [0.5, 0.5, 0.3 * (t > 2.5), 0.0, 0.0, 0.0])

    out, dev = _energy_run(n, 1, P, inputs, x0)
    print(f"mode 1: |T - T0 - W| <= {dev:.2e} J")
    assert dev < 1e-9
    assert (np.abs(out["tau_applied"]) == 1.0).any()


# ====================================================================== (d) normal loads
@pytest.mark.parametrize("n", [3, 4])
def test_normal_loads(n):
    al = np.asarray(ROBOTS[n])
    m_tot = DEFAULT.M_p + n * (DEFAULT.m_l + DEFAULT.m_w)
    N0 = E.normal_loads(E.XDEFAULT, al)
    assert abs(N0.sum() - m_tot * 9.81) < 1e-12 * m_tot * 9.81
    assert np.max(np.abs(N0 - m_tot * 9.81 / n)) < 1e-12 * m_tot * 9.81    # symmetric robot
    rng = np.random.default_rng(40 + n)
    for _ in range(5):
        P = E.random_xparams(rng)
        Nl = E.normal_loads(P, al)
        H = P.h * np.column_stack([np.cos(al), np.sin(al)])
        mt = P.M_p + n * (P.m_l + P.m_w)
        assert abs(Nl.sum() - 9.81 * mt) < 1e-12 * 9.81 * mt
        mom = 9.81 * (P.M_p * np.array([P.x_G, P.y_G]) + (P.m_l + P.m_w) * H.sum(axis=0))
        assert np.max(np.abs(Nl @ H - mom)) < 1e-12 * 9.81 * mt * P.h
        A = np.vstack([np.ones(n), H.T])
        assert np.max(np.abs(Nl - np.linalg.pinv(A) @ A @ Nl)) < 1e-12 * Nl.max()  # least norm
        assert np.all(Nl > 0)


# ====================================================================== §10.2 / §10.3 pieces
@pytest.mark.parametrize("n", [3, 4])
def test_dissipation_is_nonnegative_and_sigma(n):
    rng = np.random.default_rng(50 + n)
    z = np.linspace(-50, 50, 1001)
    s = E.sigma(z)
    assert np.all(np.abs(s) < 1) and np.all(np.diff(s) > 0) and np.array_equal(s, -E.sigma(-z))
    for _ in range(20):
        P = E.random_xparams(rng)
        qd = rng.normal(0, 3, 3 + 2 * n)
        Q = E.generalized_forces(qd, P, ROBOTS[n])
        assert np.all(Q[:3] == 0.0) and -(Q @ qd) >= 0.0
        Nl = E.normal_loads(P, ROBOTS[n])
        i = n + 3                                                     # wheel 1
        exp = -P.b_x * qd[i] - (P.f_x + P.c_rr * P.r * Nl[0]) * qd[i] / P.omega_c \
            / math.sqrt(1 + (qd[i] / P.omega_c) ** 2)
        assert abs(Q[i] - exp) < 1e-14 * max(1.0, abs(exp))


@pytest.mark.parametrize("n", [3, 4])
def test_controller_compensates_the_dissipation_and_adds_the_axes_loop(n):
    """lambda2 = 0 at a regular configuration, no limit: a = pdd_d exactly (F = M_r pdd_d + h_r
    - S^T Q), and the axes loop adds k_ax J (v_ref - v); the limit clamps per wheel."""
    rng = np.random.default_rng(60 + n)
    al = ROBOTS[n]
    for j in range(5):
        P = E.random_xparams(rng)
        x = random_x(rng, n)
        u = rng.normal(0, 0.6, n + 6)
        # N = 3: undamped; N = 4: J M_r^-1 J^T is singular (rank 3), a tiny damping
        ctrl = dict(K_p=3.0, K_i=2.0, lambda2=0.0 if n == 3 else 1e-10, alpha=al)
        f, y = E.rhs_outputs_ext(x, u, 1, P.with_(k_ax=0.0), **ctrl)
        v, e = x[3 + 2 * n:6 + 2 * n], x[6 + 2 * n:]
        pdd_d = u[n + 3:] + 3.0 * (u[n:n + 3] - v) + 2.0 * e
        assert rel(f[3 + 2 * n:6 + 2 * n], pdd_d) < (1e-10 if n == 3 else 1e-7)
        J = E.jacobians(x[:3 + 2 * n], P, al)[0]
        _, y2 = E.rhs_outputs_ext(x, u, 1, P, **ctrl)
        t0 = np.array([y[f"tau_applied[{i}]"] for i in range(1, n + 1)])
        t2 = np.array([y2[f"tau_applied[{i}]"] for i in range(1, n + 1)])
        assert rel(t2 - t0, P.k_ax * J @ (u[n:n + 3] - v)) < 1e-9
        # the limit: between the smallest and largest |tau_cmd|
        tmax = float(np.sort(np.abs(t2))[n // 2])
        _, y3 = E.rhs_outputs_ext(x, u, 1, P.with_(tau_max=tmax), **ctrl)
        t3 = np.array([y3[f"tau_applied[{i}]"] for i in range(1, n + 1)])
        assert np.array_equal(t3, np.clip(t2, -tmax, tmax))
        # mode 0: the input is clamped
        _, y0 = E.rhs_outputs_ext(x, u, 0, P.with_(tau_max=0.3), **ctrl)
        t0 = np.array([y0[f"tau_applied[{i}]"] for i in range(1, n + 1)])
        assert np.array_equal(t0, np.clip(u[:n], -0.3, 0.3))


def test_anti_windup_matches_the_existing_description():
    """e_int_max (jacobian.rhs_outputs has none): the law sees the clamped integrator, which stops
    integrating outwards at the bound (held), integrates back inwards, is free inside."""
    em = np.array([0.05, 0.08, 0.5])
    x = np.array([0.3, -0.2, 0.7, 0.9, -1.3, 2.2, 0.1, 0.2, 0.3, 0.25, -0.15, 0.3, 0.0, 0.0, 0.0])
    u = np.array([0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 0.1, 0.2, -0.3])
    cases = {"held": (2.0, 0.3), "back": (1.5, -0.25), "free": (0.3, 0.2)}
    for k, case in enumerate(("held", "back", "free")):
        x[12 + k] = cases[case][0] * em[k]
        u[3 + k] = x[9 + k] + cases[case][1]
    P = E.XDEFAULT.with_(**FRICTION)
    names = E.derivative_names(3)
    Jc = E.jacobian_complex_step(x, u, 1, names, P, 3.0, 2.0, 1e-2, em)
    f, _ = E.rhs_outputs_ext(x, u, 1, P, 3.0, 2.0, 1e-2, em)
    assert f[12] == 0.0 and f[13] == u[4] - x[10] and f[14] == u[5] - x[11]
    assert np.all(Jc[9:12, 12] == 0) and np.all(Jc[9:12, 13] == 0) and np.any(Jc[9:12, 14] != 0)
    assert list(Jc[12, [9, 18]]) == [0.0, 0.0] and list(Jc[13, [10, 19]]) == [-1.0, 1.0]
    # the law sees +-e_int_max
    xs = x.copy()
    xs[12:14] = np.sign(x[12:14]) * em[:2]
    assert np.array_equal(E.rhs_outputs_ext(xs, u, 1, P, 3.0, 2.0, 1e-2, em)[0][9:12], f[9:12])


@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("mode", [0, 1])
def test_complex_step_jacobian_vs_differences_with_extensions(n, mode):
    rng = np.random.default_rng(70 + 2 * n + mode)
    al = ROBOTS[n]
    P = E.random_xparams(rng).with_(omega_c=0.5)
    x = random_x(rng, n)
    u = rng.normal(0, 0.6, n + 6)
    names = E.unknown_names(n)
    Jc = E.jacobian_complex_step(x, u, mode, names, P, 2.0, 1.0, 0.05, alpha=al)
    Jf = E.jacobian_fd8(x, u, mode, names, P, 2.0, 1.0, 0.05, alpha=al)
    rowmax = np.max(np.abs(Jc), axis=1)
    live = rowmax > 0
    assert float(np.max(np.abs(Jc - Jf)[live] / rowmax[live, None])) < 1e-7
    # rows that are exactly zero (X.. by the states only, normal_load: parameters only)
    yv = np.abs(E.unknown_vector(x, u, mode, names, P, 2.0, 1.0, 0.05, alpha=al))
    assert np.all(np.abs(Jf[~live]) < 1e-9 * np.maximum(1.0, yv[~live, None]))
    # with the limit active on some wheels its columns vanish for a (mode 0: d a / d tau_i = 0)
    if mode == 0:
        tm = float(np.sort(np.abs(u[:n]))[n // 2])
        Jl = E.jacobian_complex_step(x, u, 0, E.derivative_names(n), P.with_(tau_max=tm),
                                     alpha=al)
        ia = slice(3 + 2 * n, 6 + 2 * n)
        for i in range(n):
            col = Jl[ia, 9 + 2 * n + i]
            assert np.all(col == 0) == (abs(u[i]) > tm), (i, col)


# ====================================================================== (e) N = 4, misc
def test_four_casters_rhs_outputs_shapes_and_defaults():
    rng = np.random.default_rng(80)
    n = 4
    x = random_x(rng, n)
    u = rng.normal(0, 0.6, n + 6)
    for mode in (0, 1):
        f, y = E.rhs_outputs_ext(x, u, mode, E.XDEFAULT, alpha=ALPHA4)
        assert f.shape == (9 + 2 * n,) and np.all(np.isfinite(f))
        assert set(E.output_names(n)) <= set(y) and set(E.derivative_names(n)) - {
            "v[1]", "v[2]", "v[3]", "a[1]", "a[2]", "a[3]"} <= set(y)
        J = E.jacobians(x[:3 + 2 * n], E.XDEFAULT, ALPHA4)[0]
        assert abs(y["det_J_inx"] - math.sqrt(np.linalg.det(J.T @ J))) < 1e-12 * y["det_J_inx"]
        assert rel(f[3 + 2 * n:6 + 2 * n], _closed_form_fwd(x, y, n)) < 1e-12


def _closed_form_fwd(x, y, n):
    q, v = x[:3 + 2 * n], x[3 + 2 * n:6 + 2 * n]
    Mr, hr, J = _closed_form_N(q, v, E.XDEFAULT, ALPHA4)
    tau = np.array([y[f"tau_applied[{i}]"] for i in range(1, n + 1)])
    return np.linalg.solve(Mr, J.T @ tau - hr)


def test_fmu_parameters_map():
    P = E.XDEFAULT.with_(x_G=0.1, tau_max=2.0)
    p2 = E.fmu_parameters(P, mode=1, K_p=3.0, e_int_max=[0.1, 0.2, 0.3])
    for nm in ("h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l", "x_G",
               "y_G", "b_s", "f_s", "b_x", "f_x", "c_rr", "omega_c", "k_ax", "tau_max"):
        assert nm in p2
    assert p2["x_G"] == 0.1 and p2["tau_max"] == 2.0 and p2["mode"] == 1 and p2["K_p"] == 3.0
    assert p2["e_int_max[3]"] == 0.3 and "K_i" not in p2
    p3 = E.fmu_parameters(P, version=3, e_int_max=math.inf)
    assert p3["e_int_max_phi"] == E.DBL_MAX
    assert E.fmu_parameters()["tau_max"] == 1.7976931348623157e308
    assert E.fmu_parameters()["omega_c"] == 1e-2
