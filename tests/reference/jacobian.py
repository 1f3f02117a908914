"""Reference Model Exchange right-hand side f(x, u) and outputs y(x, u) of the C3P FMU, and their
Jacobians with respect to the 15 continuous states and the 9 inputs, for mode 0 and mode 1.

Written from c3p-model.md §2, §5, §6 and fmu-interface.md "Model Exchange" / "Directional
derivatives"; nothing here uses the Rust code or values produced by it.

State order (fmu-interface.md): x = (X, Y, phi, theta_s[1..3], theta_x[1..3], v[1..3], e_int[1..3]).
Inputs: u = (tau[1..3], v_ref[1..3], a_ref[1..3]); mode 0 uses tau, mode 1 v_ref and a_ref.
Derivatives: (v, theta_s_dot = J_ins v, theta_x_dot = J_inx v, a, der(e_int)), with

* mode 0: a = M_r^-1 (J_inx^T tau - h_r), der(e_int) = 0;
* mode 1: pdd_d = a_ref + K_p (v_ref - v) + K_i e_int,
  tau = (J M_r^-1 J^T + lambda2 I)^-1 J (pdd_d + M_r^-1 h_r) (J = J_inx),
  a = M_r^-1 (J^T tau - h_r), der(e_int) = v_ref - v.

Outputs: X, Y, phi, v, v_body = R3(phi)^T v, a, theta_s, theta_s_dot, theta_s_ddot, theta_x,
theta_x_dot, theta_x_ddot ([qxdd; qsdd] = A a - g_cs, eq. 7), tau_applied, det_J_inx,
kinetic_energy = 1/2 v^T M_r v, power = tau . theta_x_dot.

Three independent ways to the Jacobian:

1. ``jacobian`` (the reference): the primitive closed-form pieces J_inx, J_ins, M_r, h_r, g_cs,
   det J_inx, v_body, T are written in sympy (below, from the spec formulas) and differentiated
   symbolically with respect to (phi, theta_s, v); the generated code (cse + Python printer) is
   cached under tests/.cache/ keyed by a hash of this file.  The linear solves of the forward and
   the DLS inverse dynamics are then differentiated exactly by matrix calculus,
   d(M^-1 b) = M^-1 (db - dM M^-1 b).  Exact to round-off (about 1e-15 relative).
2. ``jacobian_complex_step``: the complex step f'(x) = Im f(x + i eps e_k)/eps (eps = 1e-30) on
   ``rhs_outputs``, a plain numpy evaluation built from reference/kinematics.py and complex-safe
   copies of closed_form.M_r / h_r (numpy's solve is analytic in complex arithmetic, the model
   has no branches or abs(); test_reference_jacobian.py checks it against simulate.py's rhs).  No truncation error (O(eps^2) = 1e-60), no cancellation: also exact to
   round-off.  It also differentiates with respect to the parameters (InitialUnknowns).
3. ``jacobian_fd8``: 8th-order central differences of ``rhs_outputs`` (sanity check of the two,
   accurate to about 1e-9 relative).
"""
from __future__ import annotations

import hashlib
import math
import importlib.util
import os
import pathlib

import numpy as np

from .params import Params, DEFAULT, ALPHA, K_P, K_I, LAMBDA2, PHYSICAL
from . import kinematics as K

CACHE_DIR = pathlib.Path(__file__).resolve().parent.parent / ".cache"

STATES = (["X", "Y", "phi"] + [f"theta_s[{i}]" for i in (1, 2, 3)]
          + [f"theta_x[{i}]" for i in (1, 2, 3)] + [f"v[{i}]" for i in (1, 2, 3)]
          + [f"e_int[{i}]" for i in (1, 2, 3)])
INPUTS = ([f"tau[{i}]" for i in (1, 2, 3)] + [f"v_ref[{i}]" for i in (1, 2, 3)]
          + [f"a_ref[{i}]" for i in (1, 2, 3)])
KNOWNS = STATES + INPUTS
# derivative variables of the states, in state order (fmu-interface.md "Derivatives")
DERIVATIVES = ([f"v[{i}]" for i in (1, 2, 3)] + [f"theta_s_dot[{i}]" for i in (1, 2, 3)]
               + [f"theta_x_dot[{i}]" for i in (1, 2, 3)] + [f"a[{i}]" for i in (1, 2, 3)]
               + [f"der(e_int[{i}])" for i in (1, 2, 3)])
OUT_VEC = ("v", "v_body", "a", "theta_s", "theta_s_dot", "theta_s_ddot", "theta_x",
           "theta_x_dot", "theta_x_ddot", "tau_applied")
OUT_SCALAR = ("X", "Y", "phi", "det_J_inx", "kinetic_energy", "power")
OUTPUTS = list(OUT_SCALAR) + [f"{n}[{i}]" for n in OUT_VEC for i in (1, 2, 3)]
# every unknown the reference knows (derivatives and outputs, plus the PI integrator local)
UNKNOWNS = list(dict.fromkeys(DERIVATIVES + OUTPUTS))
PHYS = PHYSICAL   # the description's physical parameters
CTRL = ("K_p", "K_i", "lambda2")

_ALPHA = np.array(ALPHA)


# ===================================================================== plain numeric f and y
def _split(x, u):
    x = np.asarray(x)
    u = np.asarray(u)
    return x[2], x[3:6], x[9:12], x[12:15], u[0:3], u[3:6], u[6:9]


def _M_r(phi, ts, P):
    """M_r of spec §5 (complex-safe copy of closed_form.M_r)."""
    nw, na = K.n_w(phi, ts, P), K.n_a(phi, ts, P)
    return np.diag([P.M_p, P.M_p, P.I_p]) + P.k_w * nw.T @ nw + P.k_a * na.T @ na


def _h_r(phi, ts, v, P):
    """h_r of spec §5 (complex-safe copy of closed_form.h_r)."""
    nw, na = K.n_w(phi, ts, P), K.n_a(phi, ts, P)
    ndw, nda = K.n_dots(phi, ts, v, P)
    sw, sa = nw @ v, na @ v
    return nw.T @ (P.k_w * (ndw @ v) - P.k_c * sa**2) + na.T @ (P.k_a * (nda @ v) + P.k_c * sw * sa)


def static_normal_loads(P: Params = DEFAULT) -> np.ndarray:
    """The static normal loads N_i of c3p-model.md §10.2 (outputs of the ideal model too): the
    weight m_tot g at the hips, sum N_i = m_tot g, sum N_i p_PH_i = g (M_p p_PG + (m_l + m_w)
    sum p_PH_i), least-norm."""
    g, n = 9.81, len(ALPHA)
    legs = P.m_l + P.m_w
    hips = np.array([[P.h * math.cos(a), P.h * math.sin(a)] for a in ALPHA])
    C = np.vstack([np.ones(n), hips.T])
    b = g * np.array([P.M_p + n * legs, P.M_p * P.x_G + legs * hips[:, 0].sum(),
                      P.M_p * P.y_G + legs * hips[:, 1].sum()])
    return np.linalg.pinv(C) @ b


def rhs_outputs(x, u, mode, P: Params = DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2):
    """(f (15), y dict name -> value) at state x (15) and inputs u (9).  Complex-safe."""
    phi, ts, v, e, tau_in, v_ref, a_ref = _split(x, u)
    J = K.J_inx(phi, ts, P)
    Js = K.J_ins(phi, ts, P)
    M = _M_r(phi, ts, P)
    hr = _h_r(phi, ts, v, P)
    if mode == 1:
        pdd_d = a_ref + K_p * (v_ref - v) + K_i * e
        MiJt = np.linalg.solve(M, J.T)
        G = J @ MiJt
        tau = np.linalg.solve(G + lambda2 * np.eye(3), J @ (pdd_d + np.linalg.solve(M, hr)))
        de = v_ref - v
    else:
        tau = tau_in
        de = 0.0 * v
    a = np.linalg.solve(M, J.T @ tau - hr)
    tsd = Js @ v
    txd = J @ v
    g = K.g_cs(phi, ts, v, P)
    qdd = np.concatenate([J, Js]) @ a - g
    f = np.concatenate([v, tsd, txd, a, de])
    c, s = np.cos(phi), np.sin(phi)
    vb = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
    y = dict(X=x[0], Y=x[1], phi=phi, det_J_inx=np.linalg.det(J),
             kinetic_energy=0.5 * v @ M @ v, power=tau @ txd,
             # §10.2 without dissipation: the drive's power is the power; nothing dissipates
             power_drive=tau @ txd, power_dissipated=0.0 * (tau @ txd))
    for i, n_i in enumerate(static_normal_loads(P)):
        y[f"normal_load[{i + 1}]"] = n_i + 0.0 * v[0]
    vecs = dict(v=v, v_body=vb, a=a, theta_s=ts, theta_s_dot=tsd, theta_s_ddot=qdd[3:],
                theta_x=np.asarray(x)[6:9], theta_x_dot=txd, theta_x_ddot=qdd[:3],
                tau_applied=tau, e_int=e)
    for n, val in vecs.items():
        for i in range(3):
            y[f"{n}[{i + 1}]"] = val[i]
    for i in range(3):
        y[f"der(e_int[{i + 1}])"] = de[i]
    return f, y


def unknown_vector(x, u, mode, names, P=DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2):
    _, y = rhs_outputs(x, u, mode, P, K_p, K_i, lambda2)
    return np.array([y[n] for n in names])


# ===================================================================== sympy primitives
_QUANT = ("J", "Js", "M", "h", "g", "det", "vb", "T")


def _derive_source() -> str:
    import sympy as sm
    from sympy.printing.pycode import PythonCodePrinter

    phi = sm.Symbol("phi")
    t = sm.symbols("t1:4")
    v = sm.symbols("v1:4")
    h, d, r, Mp, Ip, kw, ka, kc = sm.symbols("h d r Mp Ip kw ka kc")
    al = sm.symbols("al1:4")
    z = (phi, *t, *v)
    vv = sm.Matrix(v)
    nw, na, ndw, nda = [], [], [], []
    for i in range(3):
        b = phi + t[i]
        da = al[i] - t[i]
        nw.append(sm.Matrix([[-sm.sin(b), sm.cos(b), h * sm.cos(da)]]))
        na.append(sm.Matrix([[sm.cos(b), sm.sin(b), -h * sm.sin(da)]]))
        Om = -(na[i] * vv)[0] / d
        tsd = Om - v[2]
        ndw.append(sm.Matrix([[-sm.cos(b) * Om, -sm.sin(b) * Om, h * sm.sin(da) * tsd]]))
        nda.append(sm.Matrix([[-sm.sin(b) * Om, sm.cos(b) * Om, h * sm.cos(da) * tsd]]))
    J = sm.Matrix.vstack(*nw) / r
    Js = -sm.Matrix.vstack(*[na[i] + sm.Matrix([[0, 0, d]]) for i in range(3)]) / d
    M = sm.diag(Mp, Mp, Ip)
    hvec = sm.zeros(3, 1)
    for i in range(3):
        M += kw * nw[i].T * nw[i] + ka * na[i].T * na[i]
        sw = (nw[i] * vv)[0]
        sa = (na[i] * vv)[0]
        hvec += nw[i].T * (kw * (ndw[i] * vv)[0] - kc * sa**2) \
            + na[i].T * (ka * (nda[i] * vv)[0] + kc * sw * sa)
    g = sm.Matrix([-(ndw[i] * vv)[0] / r for i in range(3)]
                  + [(nda[i] * vv)[0] / d for i in range(3)])
    det = sm.Matrix([J.det(method="berkowitz")])
    vb = sm.Matrix([sm.cos(phi) * v[0] + sm.sin(phi) * v[1],
                    -sm.sin(phi) * v[0] + sm.cos(phi) * v[1], v[2]])
    T = sm.Matrix([(vv.T * M * vv)[0] / 2])
    quants = dict(J=J, Js=Js, M=M, h=hvec, g=g, det=det, vb=vb, T=T)
    flat = []
    for name in _QUANT:
        for e in quants[name]:          # per entry: value, then its 7 derivatives
            flat += [e] + [sm.diff(e, zk) for zk in z]
    repl, red = sm.cse(flat, symbols=sm.numbered_symbols("x_"), optimizations="basic")
    pr = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    lines = ["# generated by tests/reference/jacobian.py -- do not edit (cache)", "import math", "",
             "def primitives(z, par, al):",
             "    phi, t1, t2, t3, v1, v2, v3 = z",
             "    h, d, r, Mp, Ip, kw, ka, kc = par",
             "    al1, al2, al3 = al"]
    for s_, e in repl:
        lines.append(f"    {s_} = {pr.doprint(e)}")
    lines.append("    return (")
    for e in red:
        lines.append(f"        {pr.doprint(e)},")
    lines.append("    )")
    return "\n".join(lines) + "\n"


_SIZES = dict(J=9, Js=9, M=9, h=3, g=6, det=1, vb=3, T=1)
_MOD = None


def _key() -> str:
    import sympy

    src = pathlib.Path(__file__).read_bytes()
    return hashlib.sha256(src + sympy.__version__.encode()).hexdigest()[:16]


def load():
    global _MOD
    if _MOD is None:
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        path = CACHE_DIR / f"jacobian_{_key()}.py"
        if not path.exists():
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            tmp.write_text(_derive_source())
            os.replace(tmp, path)
        spec = importlib.util.spec_from_file_location(f"c3p_jac_{_key()}", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        _MOD = mod
    return _MOD


def primitives(phi, ts, v, P: Params = DEFAULT):
    """dict name -> (value, derivative w.r.t. z = (phi, ts1..3, v1..3) as trailing axis 7)."""
    m = load()
    out = np.array(m.primitives((phi, *ts, *v),
                                (P.h, P.d, P.r, P.M_p, P.I_p, P.k_w, P.k_a, P.k_c), ALPHA))
    res = {}
    k = 0
    for name in _QUANT:
        n = _SIZES[name]
        blk = out[k:k + 8 * n].reshape(n, 8)
        k += 8 * n
        shape = {9: (3, 3), 6: (6,), 3: (3,), 1: ()}[n]
        res[name] = (blk[:, 0].reshape(shape), blk[:, 1:].reshape(shape + (7,)))
    return res


# ===================================================================== the reference Jacobian
def _unit_block(first, nk):
    """(3, nk): d(w[1..3])/d(knowns) = I for the three knowns starting at `first`."""
    out = np.zeros((3, nk))
    k = KNOWNS.index(first)
    out[:, k:k + 3] = np.eye(3)
    return out


def jacobian(x, u, mode, P: Params = DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2):
    """(values, Jac): values dict unknown -> value; Jac dict unknown -> gradient over KNOWNS (24).

    Symbolic derivatives of the primitives (sympy) chained exactly through the solves."""
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    phi, ts, v, e, tau_in, v_ref, a_ref = _split(x, u)
    pr = primitives(phi, ts, v, P)
    J, dJz = pr["J"]
    Js, dJsz = pr["Js"]
    M, dMz = pr["M"]
    hr, dhz = pr["h"]
    g, dgz = pr["g"]
    det, ddetz = pr["det"]
    vb, dvbz = pr["vb"]
    T, dTz = pr["T"]
    nk = len(KNOWNS)
    iz = [2, 3, 4, 5, 9, 10, 11]              # columns of z = (phi, ts, v) among the knowns

    def lift(dz):                            # (..., 7) -> (..., 24)
        out = np.zeros(dz.shape[:-1] + (nk,))
        out[..., iz] = dz
        return out

    dJ, dJs, dM, dh, dg = lift(dJz), lift(dJsz), lift(dMz), lift(dhz), lift(dgz)
    dv = _unit_block("v[1]", nk)
    Mi = np.linalg.inv(M)

    def dsolve_M(b, db):
        """d(M^-1 b) given db (3, nk)."""
        s = Mi @ b
        return Mi @ (db - np.einsum("ijk,j->ik", dM, s))

    if mode == 1:
        de, dvr, dar = (_unit_block(f"{n}[1]", nk) for n in ("e_int", "v_ref", "a_ref"))
        pdd_d = a_ref + K_p * (v_ref - v) + K_i * e
        dpdd_d = dar + K_p * (dvr - dv) + K_i * de
        Mih = Mi @ hr
        dMih = dsolve_M(hr, dh)
        b = pdd_d + Mih
        db = dpdd_d + dMih
        MiJt = Mi @ J.T
        # d(M^-1 J^T) = M^-1 (dJ^T - dM M^-1 J^T)
        dMiJt = np.einsum("ij,jlk->ilk", Mi,
                          np.transpose(dJ, (1, 0, 2)) - np.einsum("ijk,jl->ilk", dM, MiJt))
        Gm = J @ MiJt + lambda2 * np.eye(3)
        dGm = np.einsum("ijk,jl->ilk", dJ, MiJt) + np.einsum("ij,jlk->ilk", J, dMiJt)
        tau = np.linalg.solve(Gm, J @ b)
        rhs = np.einsum("ijk,j->ik", dJ, b) + J @ db - np.einsum("ijk,j->ik", dGm, tau)
        dtau = np.linalg.solve(Gm, rhs)
        dder_e = dvr - dv
        der_e = v_ref - v
    else:
        tau = tau_in
        dtau = _unit_block("tau[1]", nk)
        der_e = np.zeros(3)
        dder_e = np.zeros((3, nk))
    a = Mi @ (J.T @ tau - hr)
    da = Mi @ (np.einsum("jik,j->ik", dJ, tau) + J.T @ dtau - dh - np.einsum("ijk,j->ik", dM, a))
    tsd = Js @ v
    dtsd = np.einsum("ijk,j->ik", dJs, v) + Js @ dv
    txd = J @ v
    dtxd = np.einsum("ijk,j->ik", dJ, v) + J @ dv
    A = np.vstack([J, Js])
    dA = np.concatenate([dJ, dJs], axis=0)
    qdd = A @ a - g
    dqdd = np.einsum("ijk,j->ik", dA, a) + A @ da - dg
    power = tau @ txd
    dpower = txd @ dtau + tau @ dtxd

    vals, jac = {}, {}

    def put(name, val, grad):
        vals[name] = float(val)
        jac[name] = np.asarray(grad, float)

    for k, n in enumerate(STATES):
        if n.startswith(("X", "Y", "phi", "theta_s[", "theta_x[", "v[", "e_int[")):
            unit = np.zeros(nk)
            unit[k] = 1.0
            put(n, x[k], unit)
    put("det_J_inx", det, lift(ddetz))
    put("kinetic_energy", T, lift(dTz))
    put("power", power, dpower)
    put("power_drive", power, dpower)
    put("power_dissipated", 0.0, np.zeros(nk))
    for i, n_i in enumerate(static_normal_loads(P)):
        put(f"normal_load[{i + 1}]", n_i, np.zeros(nk))
    vecs = dict(v_body=(vb, lift(dvbz)), a=(a, da), theta_s_dot=(tsd, dtsd),
                theta_x_dot=(txd, dtxd), theta_x_ddot=(qdd[:3], dqdd[:3]),
                theta_s_ddot=(qdd[3:], dqdd[3:]), tau_applied=(tau, dtau))
    for n, (val, grad) in vecs.items():
        for i in range(3):
            put(f"{n}[{i + 1}]", val[i], grad[i])
    for i in range(3):
        put(f"der(e_int[{i + 1}])", der_e[i], dder_e[i])
    return vals, jac


def jacobian_matrix(x, u, mode, names, P=DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                    knowns=KNOWNS):
    """Rows = names (unknowns), columns = knowns, by the sympy reference."""
    _, jac = jacobian(x, u, mode, P, K_p, K_i, lambda2)
    cols = [KNOWNS.index(k) for k in knowns]
    return np.array([jac[n][cols] for n in names])


# ===================================================================== cross-checks
def jacobian_complex_step(x, u, mode, names, P=DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                          eps=1e-30):
    """Jacobian of the unknowns `names` over KNOWNS by the complex step on rhs_outputs."""
    x = np.asarray(x, complex)
    u = np.asarray(u, complex)
    cols = []
    for k in range(len(KNOWNS)):
        xx, uu = x.copy(), u.copy()
        if k < 15:
            xx[k] += 1j * eps
        else:
            uu[k - 15] += 1j * eps
        cols.append(np.imag(unknown_vector(xx, uu, mode, names, P, K_p, K_i, lambda2)) / eps)
    return np.array(cols).T


def param_gradient_complex_step(x, u, mode, names, P=DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                                eps=1e-30):
    """d(unknowns)/d(parameter) for PHYS + CTRL, by the complex step (dict param -> vector)."""
    out = {}
    base = P.as_dict()
    ctrl = dict(K_p=K_p, K_i=K_i, lambda2=lambda2)
    for p in PHYS + CTRL:
        b = dict(base)
        c = dict(ctrl)
        if p in b:
            b[p] = b[p] + 1j * eps
        else:
            c[p] = c[p] + 1j * eps
        val = unknown_vector(np.asarray(x, complex), np.asarray(u, complex), mode, names,
                             Params(**b), **c)
        out[p] = np.imag(val) / eps
    return out


_FD8 = (np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280]),
        np.arange(-4, 5))


def jacobian_fd8(x, u, mode, names, P=DEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2, step=1e-3):
    """8th-order central differences (steps `step` scaled by max(1, |x_k|))."""
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    w, offs = _FD8
    cols = []
    for k in range(len(KNOWNS)):
        base = x[k] if k < 15 else u[k - 15]
        hk = step * max(1.0, abs(base))
        acc = 0.0
        for wj, oj in zip(w, offs):
            if wj == 0.0:
                continue
            xx, uu = x.copy(), u.copy()
            if k < 15:
                xx[k] += oj * hk
            else:
                uu[k - 15] += oj * hk
            acc = acc + wj * unknown_vector(xx, uu, mode, names, P, K_p, K_i, lambda2)
        cols.append(acc / hk)
    return np.array(cols).T
