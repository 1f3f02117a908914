"""The slip model in the package (``c3p.Params(model="c3p-slip")``, c3p-model.md §11) against
the independent sympy reference (tests/reference/slip_sympy.py, slip_simulate.py: Radau on its own
Jacobian): a mode-1 run, the right-hand side and its Jacobian in both modes; simulate_many against
a loop of simulate; the names of the spec; bad input."""
import math
import pickle

import numpy as np
import pytest

import c3p
from reference import extensions_sympy as E
from reference import slip_simulate as SS
from reference import slip_sympy as S

DEG = math.pi / 180.0


def package_params(P, **extra):
    """c3p.Params of the slip model with the reference's SlipParams P."""
    return c3p.Params(model="c3p-slip", **{n: getattr(P, n) for n in S.XNAMES + S.CONTACT_NAMES}, **extra)


def test_the_models_and_their_names():
    assert c3p.models() == ["c3p", "c3p-slip"]
    names = [n for n, _ in c3p.output_names("c3p-slip")]
    spec = (["v_sensed[%d]" % i for i in (1, 2, 3)] + ["slip_residual[%d]" % i for i in range(1, 7)]
            + ["slip_indicator", "power_slip"]
            + [f"{g}[{i}]" for g in ("slip_long", "slip_lat", "friction_force_long", "friction_force_lat")
               for i in (1, 2, 3)])
    assert set(spec) <= set(names), set(spec) - set(names)
    states = [n for n, _ in c3p.state_names("c3p-slip")]
    assert states == S.state_names(3, mode=1)
    units = dict(c3p.output_names("c3p-slip"))
    assert units["slip_long[1]"] == "m/s" and units["friction_force_lat[2]"] == "N" and units["power_slip"] == "W"
    info = c3p.Params.info("c3p-slip")
    assert info["mu"][1:4] == (S.SDEFAULT.mu, 0.0, 100.0) and info["v_c"][1] == S.SDEFAULT.v_c


def test_a_mode1_run_is_the_references():
    """fig6b's start (mode 1, the loop open: K = 0) with a ramp, 0.3 s, against Radau on the
    sympy reference, both at tight tolerances."""
    P = S.SDEFAULT.with_(mu=0.5, v_c=5e-3)
    ts0 = (45.0, -45.0, 90.0)
    p = package_params(P, mode=1, K_p=0.0, K_i=0.0, theta_s_0=[a * DEG for a in ts0], rel_tol=1e-11, abs_tol=1e-13)
    res = c3p.simulate(p, 0.3, reference={"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.0, 0.17, 0.0]}, output_interval=0.01)
    x0 = S.initial_state(ts0=[a * DEG for a in ts0], P=P, mode=1)
    inputs = lambda t: np.array([0, 0, 0, 0.0, 0.17 * t, 0.0, 0.0, 0.17, 0.0])
    ref = SS.simulate(x0, res["time"], 1, inputs, P, K_p=0.0, K_i=0.0, rtol=1e-11, atol=1e-13)
    names = [n for n, _ in c3p.state_names("c3p-slip")]
    ours = {n: res[n] for n in ("X", "Y", "phi", "v[1]", "v[2]", "v[3]") + tuple(f"theta_s[{i}]" for i in (1, 2, 3))}
    for n, v in ours.items():
        theirs = ref["x"][:, names.index(n)]
        err = np.max(np.abs(v - theirs)) / max(np.max(np.abs(theirs)), 1e-3)
        assert err < 1e-7, (n, err)
    rates = [f"theta_{k}_dot[{i}]" for k in ("s", "x") for i in (1, 2, 3)]
    x_ours = np.stack([res[n] for n in rates]).T
    x_ref = ref["x"][:, [names.index(n) for n in rates]]
    assert np.max(np.abs(x_ours - x_ref)) < 1e-6 * np.max(np.abs(x_ref))
    # the loop saw the sensed velocity; the wheels slip a little while the casters swing
    assert res["slip_indicator"].max() > 0 and res["power_slip"].min() >= 0


@pytest.mark.parametrize("mode", [0, 1])
def test_rhs_and_jacobian_are_the_references(mode):
    rng = np.random.default_rng(90 + mode)
    for _ in range(4):
        P = S.slip_params(E.random_xparams(rng), mu=rng.uniform(0.1, 1.0), v_c=10 ** rng.uniform(-3, -1))
        q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3)])
        x = np.concatenate([q, rng.normal(0, 0.4, 3), rng.normal(0, 1, 6), rng.normal(0, 0.2, 3)])
        tau, v_ref, a_ref = rng.uniform(-1, 1, 3), rng.normal(0, 0.4, 3), rng.normal(0, 0.2, 3)
        p = package_params(P, mode=mode, K_p=2.0, K_i=3.0)
        u = np.concatenate([tau, v_ref, a_ref]) if mode == 1 else tau
        f = c3p.rhs(x, u, p)
        J = c3p.jacobian(x, u, p)
        if mode == 0:
            f_ref, J_ref = S.derivatives(x, tau, P), S.jacobian(x, tau, P)
            J_cmp = J
        else:
            f_ref = S.derivatives_mode1(x, v_ref, a_ref, P, K_p=2.0, K_i=3.0, lambda2=p["lambda2"])
            J_ref = S.jacobian_mode1(x, v_ref, a_ref, P, K_p=2.0, K_i=3.0, lambda2=p["lambda2"])
            assert np.all(J[:, 21:24] == 0.0), "the torques are not an input of mode 1"
            J_cmp = np.hstack([J[:, :21], J[:, 24:]])
        np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-11 * np.max(np.abs(f_ref)))
        np.testing.assert_allclose(J_cmp, J_ref, rtol=0, atol=1e-9 * np.max(np.abs(J_ref)))
    # a batch is the points one by one
    xs = np.stack([x, 0.5 * x])
    np.testing.assert_array_equal(c3p.rhs(xs, u, p)[1], c3p.rhs(0.5 * x, u, p))


def test_simulate_many_is_a_loop_of_simulate_bit_for_bit():
    base = c3p.Params(model="c3p-slip", mode=1, theta_s_0=[135 * DEG, 135.5 * DEG, 134.5 * DEG])
    params = [base.replace(mu=m) for m in (0.2, 0.5, 0.8)]
    kw = dict(reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.01)
    loop = [c3p.simulate(p, 1.0, **kw) for p in params]
    for threads in (1, 2):
        many = c3p.simulate_many(params, 1.0, threads=threads, progress=False, **kw)
        for a, b in zip(many, loop):
            assert a.model == "c3p-slip" and a.names == b.names
            for n in b.names:
                np.testing.assert_array_equal(a[n], b[n])


def test_the_slip_model_dense_agrees_with_landing_within_the_tolerance():
    """fig9p on μ = 0.2, 1 s, 1 ms grid: the samples from Rodas4's continuous extension (rodas.f's
    CONTRO, order 3) against the run that stops at every sample, within 1e3 tolerances of each
    output's scale, in fewer steps (Rodas4's steps are the stiffness's, not the grid's)."""
    p = c3p.Params(model="c3p-slip", mode=1, mu=0.2, theta_s_0=[135 * DEG, 135.5 * DEG, 134.5 * DEG])
    kw = dict(reference={"v_ref": [0.5, 0.5, 0.0]}, output_interval=0.001)
    land = c3p.simulate(p, 1.0, grid="land", **kw)
    dense = c3p.simulate(p, 1.0, **kw)
    assert np.array_equal(dense["time"], land["time"])
    names = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]"] + [f"theta_s[{i}]" for i in (1, 2, 3)]
    rel, abs_ = 1e3 * p["rel_tol"], 1e3 * p["abs_tol"]
    for n in names:
        dev = np.max(np.abs(dense[n] - land[n])) / (abs_ + rel * np.max(np.abs(land[n])))
        assert dev < 1.0, (n, dev)
    assert dense.stats["steps"] < land.stats["steps"], (dense.stats, land.stats)


def test_bad_input_is_refused_by_name():
    with pytest.raises(ValueError, match="mu.*slip model"):
        c3p.Params(mu=0.3)
    with pytest.raises(ValueError, match=r"v_c = -1 is outside its range \[1e-9, 100\] m/s"):
        c3p.Params(model="c3p-slip", v_c=-1)
    with pytest.raises(ValueError, match='unknown model "slippery"'):
        c3p.Params(model="slippery")
    with pytest.raises(ValueError, match="model='c3p-slip' but p are parameters of 'c3p'"):
        c3p.simulate(c3p.Params(), 1.0, model="c3p-slip")
    p = c3p.Params(model="c3p-slip", mu=0.3)
    with pytest.raises(ValueError, match=r"x must have shape \(\.\.\., 21\)"):
        c3p.rhs(np.zeros(15), np.zeros(3), p)
    assert pickle.loads(pickle.dumps(p)) == p and p.replace(mu=0.4)["mu"] == 0.4
    assert c3p.Params(model="c3p-slip", **p.as_dict()) == p
    assert "mu" not in c3p.Params().as_dict()


@pytest.mark.parametrize("mode", [0, 1])
def test_linearize_is_the_references_complex_step(mode):
    """C and D of the slip model's outputs against the complex step of the sympy reference's
    outputs (rhs_outputs), A and B against its Jacobian; one state that slides."""
    rng = np.random.default_rng(70 + mode)
    P = S.slip_params(E.random_xparams(rng, k_ax=False), mu=0.4, v_c=0.02)
    q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3)])
    x = np.concatenate([q, rng.normal(0, 0.4, 3), rng.normal(0, 1, 6), rng.normal(0, 0.2, 3)])
    u = np.concatenate([rng.uniform(-1, 1, 3), rng.normal(0, 0.4, 3), rng.normal(0, 0.2, 3)])
    p = package_params(P, mode=mode, K_p=2.0, K_i=3.0)
    nu = 9 if mode == 1 else 3
    a, b, c, d = c3p.linearize(x, u[:nu], p)
    names = [n for n, _ in c3p.output_names("c3p-slip")]
    assert c.shape == (len(names), 21) and d.shape == (len(names), nu) and a.shape == (21, 21)
    np.testing.assert_array_equal(np.hstack([a, b]), c3p.jacobian(x, u[:nu], p))
    ctrl = dict(K_p=2.0, K_i=3.0, lambda2=p["lambda2"])
    uu = u if mode == 1 else np.concatenate([u[:3], np.zeros(6)])

    # the reference's outputs (all but v_ref_eff, the reference in effect: u itself in ME)
    have = set(S.rhs_outputs(x, uu, mode, P, **ctrl)[1])
    missing = [n for n in names if n not in have]
    assert all(n.startswith("v_ref_eff") for n in missing), missing
    for k, n in enumerate(names):
        if n.startswith("v_ref_eff"):
            i = int(n[-2]) - 1
            assert not c[k].any() and list(d[k]) == [1.0 if mode == 1 and j == 3 + i else 0.0 for j in range(nu)]
    names = [n for n in names if n in have]
    rows = [k for k, n in enumerate(c3p.output_names("c3p-slip")) if n[0] in have]
    c, d = c[rows], d[rows]

    def outputs(z):
        _, y = S.rhs_outputs(z[:21], z[21:], mode, P, **ctrl)
        return np.array([y[n] for n in names])

    z = np.concatenate([x, uu]).astype(complex)
    base = outputs(z.real)
    cols = list(range(21)) + [21 + k for k in range(nu)]
    for j, col in enumerate(cols):
        zz = z.copy()
        zz[col] += 1e-30j
        ref = np.imag(outputs(zz)) / 1e-30
        ours = c[:, j] if j < 21 else d[:, j - 21]
        scale = 1.0 + np.abs(ref)
        bad = np.abs(ours - ref) > 1e-8 * scale
        assert not bad.any(), (col, [(names[i], ours[i], ref[i]) for i in np.flatnonzero(bad)][:5])
    assert np.isfinite(base).all()
