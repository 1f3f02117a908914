"""Static cross-checks: outputs right after initialization against the reference equations, at
random states and parameter sets (mode 0 with random torques, mode 1 with random references and
gains), plus the §8 test states.  Relative tolerance 1e-9 (per vector, relative to its size)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from reference import kinematics as K
from reference import closed_form as C
from reference import inverse as INV
from reference.params import DEFAULT, random_params
from reference.spec_values import STATES, VALUES, TAU, PDD_DES, LAMBDA2

RTOL = 1e-9
N_CASES = 24


def vec_err(actual, ref, floor=0.0):
    a, r = np.atleast_1d(np.asarray(actual, float)), np.atleast_1d(np.asarray(ref, float))
    return float(np.max(np.abs(a - r)) / max(np.max(np.abs(r)), floor, 1e-300))


def random_case(k):
    rng = np.random.default_rng(1000 + k)
    P = DEFAULT if k < 2 else random_params(rng)
    ts = rng.uniform(-math.pi, math.pi, 3)
    if k == 3:
        ts = np.zeros(3)                      # singular (all parallel)
    if k == 4:
        ts = np.radians([-60.0, 60.0, 180.0])  # singular (concurrent, radial)
    return dict(
        P=P,
        pose=rng.uniform(-2, 2, 3),
        ts=ts,
        tx=rng.uniform(-5, 5, 3),
        v=rng.normal(0, 0.4, 3),
        tau=rng.normal(0, 0.8, 3),
        v_ref=rng.normal(0, 0.5, 3),
        a_ref=rng.normal(0, 0.5, 3),
        K_p=rng.uniform(0, 10),
        K_i=rng.uniform(0, 10),
        lambda2=10 ** rng.uniform(-4, 0),
    )


def init_instance(fmu, c, mode, inputs):
    inst = fmu.instance(f"static{mode}")
    params = dict(mode=mode, X_0=c["pose"][0], Y_0=c["pose"][1], phi_0=c["pose"][2],
                  theta_s_0=list(c["ts"]), theta_x_0=list(c["tx"]), v_0=list(c["v"]))
    params.update(c["P"].as_dict())
    for k in ("K_p", "K_i", "lambda2"):
        if k in c:
            params[k] = c[k]
    inst.initialize(params, inputs)
    return inst


def expected_outputs(c, tau):
    P, phi, ts, v = c["P"], c["pose"][2], np.asarray(c["ts"]), np.asarray(c["v"])
    pdd = C.forward_dynamics(phi, ts, v, tau, P)
    qxdd, qsdd = K.joint_accelerations(phi, ts, v, pdd, P)
    qxd = K.J_inx(phi, ts, P) @ v
    return dict(
        X=c["pose"][0], Y=c["pose"][1], phi=phi, v=v, v_body=K.body_velocity(phi, v),
        theta_s=ts, theta_x=np.asarray(c["tx"]),
        a=pdd, theta_s_dot=K.J_ins(phi, ts, P) @ v, theta_x_dot=qxd,
        theta_s_ddot=qsdd, theta_x_ddot=qxdd,
        kinetic_energy=C.kinetic_energy_bodies(phi, ts, v, P),
        det_J_inx=K.det_J_inx(phi, ts, P), power=float(np.dot(tau, qxd)), tau_applied=tau,
    )


def compare(out, exp, c, label):
    P = c["P"]
    floors = dict(det_J_inx=P.h / P.r**3)   # det is ~0 at singular states: compare on its scale
    bad = {}
    for k, ref in exp.items():
        e = vec_err(out[k], ref, floors.get(k, 0.0))
        if not e <= RTOL:
            bad[k] = (e, np.asarray(out[k]).tolist(), np.asarray(ref).tolist())
    assert not bad, f"{label}: relative errors above {RTOL}: {bad}"


@pytest.mark.parametrize("k", range(N_CASES))
def test_static_mode0(fmu, k):
    c = random_case(k)
    inst = init_instance(fmu, c, 0, {"tau": list(c["tau"])})
    try:
        compare(inst.outputs(), expected_outputs(c, c["tau"]), c, f"mode 0 case {k}")
        # direct feedthrough: new torques after initialization are seen at once
        tau2 = -0.5 * c["tau"] + 0.1
        inst.set({"tau": list(tau2)})
        compare(inst.outputs(), expected_outputs(c, tau2), c, f"mode 0 case {k}, re-set tau")
    finally:
        inst.free()


@pytest.mark.parametrize("k", range(N_CASES))
def test_static_mode1(fmu, k):
    c = random_case(k)
    inst = init_instance(fmu, c, 1, {"v_ref": list(c["v_ref"]), "a_ref": list(c["a_ref"])})
    try:
        P, phi, ts, v = c["P"], c["pose"][2], np.asarray(c["ts"]), np.asarray(c["v"])
        # t = 0: integrator is 0, pdd_d = a_ref + K_p (v_ref - pdot)
        pdd_d = c["a_ref"] + c["K_p"] * (c["v_ref"] - v)
        tau = INV.dls_tau(phi, ts, v, pdd_d, c["lambda2"], P)
        out = inst.outputs()
        e = vec_err(out["tau_applied"], tau)
        assert e <= RTOL, f"tau_applied rel err {e:.2e}: {out['tau_applied']} vs {tau}"
        compare(out, expected_outputs(c, tau), c, f"mode 1 case {k}")
        # direct feedthrough of the references
        inst.set({"a_ref": [0.0, 0.0, 0.0], "v_ref": list(v)})
        tau0 = INV.dls_tau(phi, ts, v, np.zeros(3), c["lambda2"], P)
        out = inst.outputs()
        assert vec_err(out["tau_applied"], tau0) <= RTOL, (out["tau_applied"], tau0)
    finally:
        inst.free()


@pytest.mark.parametrize("name", ["TS1", "TS2", "TS3"])
def test_section8_states_through_fmu(fmu, name):
    """The FMU at the §8 test states: forward dynamics for tau = (0.5, -0.3, 0.2) and the DLS
    torque for pdd_des = (0.1, 0.2, 0.3) (mode 1 with K_p = K_i = 0, a_ref = pdd_des)."""
    q, pd = np.array(STATES[name]["q"]), np.array(STATES[name]["pdot"])
    V = VALUES[name]
    c = dict(P=DEFAULT, pose=q[:3], ts=q[3:6], tx=q[6:9], v=pd)
    inst = init_instance(fmu, c, 0, {"tau": TAU})
    try:
        out = inst.outputs()
        for key, ref, floor in (("a", V["pdd_fwd"], 0), ("theta_s_dot", V["qsdot"], 0),
                                ("theta_x_dot", V["qxdot"], 0), ("kinetic_energy", V["T"], 0),
                                ("det_J_inx", V["det"], DEFAULT.h / DEFAULT.r**3)):
            assert vec_err(out[key], ref, floor) <= 1e-11, (key, out[key], ref)
    finally:
        inst.free()
    c.update(K_p=0.0, K_i=0.0, lambda2=LAMBDA2)
    inst = init_instance(fmu, c, 1, {"v_ref": list(pd), "a_ref": PDD_DES})
    try:
        out = inst.outputs()
        assert vec_err(out["tau_applied"], V["tau_dls"]) <= 1e-11, (out["tau_applied"], V["tau_dls"])
        assert vec_err(out["a"], V["pdd_achieved"]) <= 1e-11, (out["a"], V["pdd_achieved"])
    finally:
        inst.free()
