"""Independent sympy reference of the wheel-slip model (c3p-model.md §11; fmu-interface.md "Slip
model"), for N casters with hip angles `alpha` (default robots/c3p.toml; ``robot_alpha`` reads
bench/robots/c4p.toml, c6p.toml, ...).

Written from the spec only (§1, §2.1, §2.5, §4, §6, §10, §11); nothing here reads the Rust code
or the generated code.

Derivation (``_derive``, symbolic, compiled with cse into a module cached under tests/.cache/,
keyed by a hash of the derivation's source, the sympy version and N):

* The 3-D bodies of §4 with the CoM offset of §10.1, in sympy.physics.mechanics frames: platform
  B (yaw phi), per caster a steering link L_i (theta_s_i about B.z; L.x = a_i, L.y = w_i) with its
  CoM at H_i - e_l d w_i, and a wheel W_i (spin -theta_x_i about L.x) centred above
  C_i = H_i - d w_i.  T = sum of the bodies' kinetic energies, all 3 + 2N speeds independent (no
  constraint): M(q) = d2T/dqdot2, G(q, qdot) = (d(M qdot)/dq) qdot - dT/dq.
* Slip velocity: the velocity of the wheel's material point at the floor, v_C + w_W x (-r z),
  resolved along w_i and a_i: s_l,i = v_NC,i . w_i - r theta_x_dot_i, s_t,i = v_NC,i . a_i
  (§11; the identity with the §2.1 formula is checked in tests/test_reference_slip.py).
* Friction on wheel i, F_i = -mu N_i v_s,i / sqrt(|v_s,i|^2 + v_c^2), N_i the static normal loads
  of §10.2 (numeric, from ``extensions_sympy.normal_loads``); in components
  F_l,i = F_i . w_i, F_t,i = F_i . a_i.  Q_c = sum_i J_K,i^T F_i with J_K,i = d v_s,i / d qdot, i.e.
  Q_c = sum_i (ds_l,i/dqdot F_l,i + ds_t,i/dqdot F_t,i) since w_i, a_i do not depend on qdot.
* Q_d of §10.2 (steering joint and axle dissipation); B tau puts tau_i on the theta_x_i row.
* Unconstrained equations  M(q) qdd + G(q, qdot) = B tau + Q_c + Q_d  (§11).  The compiled module
  returns M and r0 = Q_c + Q_d - G; qdd = M^-1 (B tau + r0) is solved numerically.
* Jacobian, symbolic: dM/dz and dr0/dz (z = phi, theta_s: nothing else of q enters), dr0/dqdot;
  the solve is differentiated exactly, d(qdd) = M^-1 (d r - dM qdd).

State (mode 0): x = (X, Y, phi, theta_s[1..N], theta_x[1..N], v[1..3] (true pdot, world frame),
theta_s_dot[1..N], theta_x_dot[1..N]) = (q, qdot); mode 1 appends e_int[1..3] (the FMU's layout;
mode 0 accepts it too, with der(e_int) = 0).  Inputs u = (tau[1..N], v_ref[1..3], a_ref[1..3]).

Mode 1 (§11 with §6, §10.3): the controller senses theta_x_dot, theta_s_dot and q, and takes
pdot_s = A^+ [theta_x_dot; theta_s_dot] (eq. 5, A = [J_inx; J_ins]) as its velocity; its model is
the no-slip one at (q, pdot_s): tau_DLS = ``extensions_sympy.dls_tau`` (F = M_r pdd_d + h_r - S^T Q
at qdot = S pdot_s), pdd_d = a_ref + K_p (v_ref - pdot_s) + K_i clamp(e_int, +-e_int_max);
tau_cmd = tau_DLS + k_ax (J_inx v_ref - theta_x_dot) (§10.3 with the measured wheel rate);
tau = clamp(tau_cmd, +-tau_max); der(e_int) = v_ref - pdot_s, held at 0 on an axis whose
|e_int| >= e_int_max while the error points outwards (as ``extensions_sympy``).  Its Jacobian is
the symbolic plant Jacobian chained with the controller's by the complex step (exact to
round-off).

Parameters: ``SlipParams`` = the §3/§10 parameters (``extensions_sympy.XParams``, defaults from
robots/c3p.toml) and mu [1], v_c [m/s].  mu and v_c are not in robots/c3p.toml: the slip
description robots/c3p-slip.toml carries them ([parameters.physical]); their defaults are read
from it when it exists, else the values of fmu-interface.md (0.8, 1e-3).
"""
from __future__ import annotations

import cmath
import functools
import hashlib
import importlib.util
import math
import os
import pathlib
import tomllib
from dataclasses import asdict, field, make_dataclass, replace

import numpy as np

from .params import ALPHA, K_P, K_I, LAMBDA2, ROBOT
from . import extensions_sympy as E

CACHE_DIR = pathlib.Path(__file__).resolve().parent.parent / ".cache"
SLIP_ROBOT = ROBOT.with_name("c3p-slip.toml")


def _contact_defaults():
    """mu, v_c of robots/c3p-slip.toml if it exists, else those of fmu-interface.md."""
    vals = {"mu": 0.8, "v_c": 1e-3}
    if SLIP_ROBOT.exists():
        phys = tomllib.loads(SLIP_ROBOT.read_text())["parameters"]["physical"]
        vals.update({k: float(phys[k]["value"]) for k in vals if k in phys})
    return vals


CONTACT_DEFAULTS = _contact_defaults()
CONTACT_NAMES = tuple(CONTACT_DEFAULTS)              # ("mu", "v_c")
XNAMES = E.BASE_NAMES + E.EXTENSION_NAMES


class _SBase:
    def xparams(self) -> "E.XParams":
        """The §3/§10 part (extensions_sympy.XParams) for the existing references."""
        return _xparams(self)

    def as_dict(self) -> dict:
        return asdict(self)

    def with_(self, **kw):
        return replace(self, **kw)


SlipParams = make_dataclass(
    "SlipParams",
    [(n, float, field(default=float(getattr(E.XDEFAULT, n)))) for n in XNAMES]
    + [(n, float, field(default=v)) for n, v in CONTACT_DEFAULTS.items()],
    bases=(_SBase,), frozen=True)
SlipParams.__doc__ = "The §3 and §10 parameters (robots/c3p.toml) and mu, v_c of §11."
SDEFAULT = SlipParams()


@functools.lru_cache(maxsize=256)
def _xparams(P) -> "E.XParams":
    return E.XParams(**{n: getattr(P, n) for n in XNAMES})


def slip_params(P: "E.XParams" = E.XDEFAULT, **contact) -> "SlipParams":
    """A SlipParams from an XParams (or Params-like) and mu=..., v_c=... ."""
    return SlipParams(**{n: getattr(P, n) for n in XNAMES}, **contact)


def robot_alpha(path) -> tuple:
    """The hip angles (rad) of a robot description (robots/*.toml, bench/robots/*.toml)."""
    desc = tomllib.loads(pathlib.Path(path).read_text())
    return tuple(math.radians(c["alpha_deg"]) for c in desc["casters"])


# ============================================================================ names (N casters)
def _vec(name, n):
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def state_names(n: int = 3, mode: int = 0):
    """The state layout: q, qdot (= v, theta_s_dot, theta_x_dot), and in mode 1 e_int."""
    names = ["X", "Y", "phi"] + _vec("theta_s", n) + _vec("theta_x", n) + _vec("v", 3) \
        + _vec("theta_s_dot", n) + _vec("theta_x_dot", n)
    return names + (_vec("e_int", 3) if mode == 1 else [])


def input_names(n: int = 3):
    return _vec("tau", n) + _vec("v_ref", 3) + _vec("a_ref", 3)


# ============================================================================ symbolic derivation
def _derive(n: int):
    import sympy as sm
    import sympy.physics.mechanics as me

    nq = 3 + 2 * n
    t = me.dynamicsymbols._t
    qf = me.dynamicsymbols(" ".join(["X", "Y", "phi"] + [f"ts{i}" for i in range(1, n + 1)]
                                    + [f"tx{i}" for i in range(1, n + 1)]))
    h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el = sm.symbols(" ".join(E.BASE_NAMES), positive=True)
    xG, yG = sm.symbols("x_G y_G", real=True)
    par = (h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el, xG, yG)
    al = sm.symbols(f"alpha1:{n + 1}", real=True)
    mu, vc = sm.symbols("mu v_c", positive=True)
    Nl = sm.symbols(f"Nload1:{n + 1}", positive=True)
    bs, fs, bx, fx, crr = sm.symbols("b_s f_s b_x f_x c_rr", real=True)
    wc = sm.Symbol("omega_c", positive=True)
    con = (mu, vc) + Nl + (bs, fs, bx, fx, crr, wc)

    # ------------------------------------------------------------------ bodies (§4, §10.1)
    X, Y, phi = qf[:3]
    tsf, txf = qf[3:3 + n], qf[3 + n:]
    Nf = me.ReferenceFrame("N")
    B = Nf.orientnew("B", "Axis", (phi, Nf.z))
    O = me.Point("O")
    O.set_vel(Nf, 0)
    P_B = O.locatenew("P_B", X * Nf.x + Y * Nf.y)            # geometric centre: the pose
    G_B = P_B.locatenew("G_B", xG * B.x + yG * B.y)          # platform CoM
    points = [P_B, G_B]
    bodies = [me.RigidBody("platform", G_B, B, Mp, (me.outer(B.z, B.z) * Ip, G_B))]
    slips = []
    for i in range(n):
        L = B.orientnew(f"L{i}", "Axis", (tsf[i], B.z))      # L.x = a_i, L.y = w_i
        W = L.orientnew(f"W{i}", "Axis", (-txf[i], L.x))     # theta_x_dot > 0 rolls along w_i
        H = P_B.locatenew(f"H{i}", h * (sm.cos(al[i]) * B.x + sm.sin(al[i]) * B.y))
        C = H.locatenew(f"C{i}", -d * L.y)                   # above the contact point
        W_c = C.locatenew(f"Wc{i}", r * Nf.z)                # wheel centre
        L_c = H.locatenew(f"Lc{i}", -el * d * L.y)           # link CoM
        points += [H, C, W_c, L_c]
        I_W = Iwx * me.outer(L.x, L.x) + Iwz * (me.outer(L.y, L.y) + me.outer(L.z, L.z))
        bodies += [me.RigidBody(f"link{i}", L_c, L, ml, (me.outer(L.z, L.z) * Il, L_c)),
                   me.RigidBody(f"wheel{i}", W_c, W, mw, (I_W, W_c))]
        slips.append((W_c, W, L))
    for pnt in points:
        pnt.set_vel(Nf, pnt.pos_from(O).dt(Nf))

    qs = sm.symbols(f"q0:{nq}", real=True)
    qd = sm.symbols(f"qd0:{nq}", real=True)
    sub_d = {sm.diff(qf[k], t): qd[k] for k in range(nq)}
    sub_q = {qf[k]: qs[k] for k in range(nq)}

    def plain(e):
        return sm.sympify(e).subs(sub_d).subs(sub_q)

    # ------------------------------------------------------------------ M, G (§4)
    T = sm.expand(plain(sum(b.kinetic_energy(Nf) for b in bodies)))
    qdv = sm.Matrix(qd)
    M = sm.hessian(T, qd)
    G = (M * qdv).jacobian(qs) * qdv - sm.Matrix([sm.diff(T, x) for x in qs])

    # ------------------------------------------------------------------ contact (§11)
    Qc = sm.zeros(nq, 1)
    s_l, s_t, F_l, F_t = [], [], [], []
    for i, (W_c, W, L) in enumerate(slips):
        v_K = W_c.vel(Nf) + W.ang_vel_in(Nf).cross(-r * Nf.z)     # W's point at the floor
        sl = sm.expand(plain(v_K.dot(L.y)))
        st = sm.expand(plain(v_K.dot(L.x)))
        D = sm.sqrt(sl ** 2 + st ** 2 + vc ** 2)
        fl, ft = -mu * Nl[i] * sl / D, -mu * Nl[i] * st / D
        Qc += sm.Matrix([sl]).jacobian(qd).T * fl + sm.Matrix([st]).jacobian(qd).T * ft
        s_l.append(sl)
        s_t.append(st)
        F_l.append(fl)
        F_t.append(ft)

    # ------------------------------------------------------------------ dissipation (§10.2)
    def sigma(z):
        return z / sm.sqrt(1 + z ** 2)

    Qd = sm.zeros(nq, 1)
    for i in range(n):
        u_s, u_x = qd[3 + i], qd[3 + n + i]
        Qd[3 + i] = -bs * u_s - fs * sigma(u_s / wc)
        Qd[3 + n + i] = -bx * u_x - (fx + crr * r * Nl[i]) * sigma(u_x / wc)

    r0 = Qc + Qd - G
    P_slip = -sum(F_l[i] * s_l[i] + F_t[i] * s_t[i] for i in range(n))
    P_diss = -(Qd.T * qdv)[0]
    z = [qs[2]] + list(qs[3:3 + n])                          # the coordinates M, r0 depend on
    dM = [M.diff(zk) for zk in z]
    return dict(
        syms=dict(q=qs, qd=qd, par=par, al=al, con=con),
        plant=[M, r0, sm.Matrix([T, P_slip, P_diss]), sm.Matrix(s_l), sm.Matrix(s_t),
               sm.Matrix(F_l), sm.Matrix(F_t)],
        plant_jac=dM + [r0.jacobian(z), r0.jacobian(qd)])


def _generate_source(n: int) -> str:
    import sympy as sm

    D = _derive(n)
    s = D["syms"]
    args = [("q", s["q"]), ("qd", s["qd"]), ("par", s["par"]), ("al", s["al"]), ("con", s["con"])]
    return "".join([
        f"# generated by tests/reference/slip_sympy.py for N = {n} -- do not edit (cache)\n",
        "import math\n\n",
        E._emit("plant_", args, D["plant"], sm, modarg=True), "\n",
        E._emit("plant_jac_", args, D["plant_jac"], sm, modarg=True),
    ])


def _key(n: int) -> str:
    """Hash of the derivation's source (and of the emitter it uses), sympy's version and N."""
    import inspect

    import sympy

    src = "".join(inspect.getsource(f) for f in (_derive, _generate_source, E._emit))
    src += repr((E.BASE_NAMES, sympy.__version__, n))
    return hashlib.sha256(src.encode()).hexdigest()[:16]


_MODS: dict = {}


def load(n: int = 3, regenerate: bool = False):
    """The compiled derivation for N = n casters (plant_, plant_jac_)."""
    if n in _MODS and not regenerate:
        return _MODS[n]
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    key = _key(n)
    path = CACHE_DIR / f"slip_N{n}_{key}.py"
    if regenerate or not path.exists():
        src = _generate_source(n)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(f"c3p_slip_N{n}_{key}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _MODS[n] = mod
    return mod


# ============================================================================ the plant (mode 0)
def _is_complex(*objs) -> bool:
    return any(np.iscomplexobj(o) for o in objs)


def _par(P):
    return tuple(getattr(P, k) for k in E.PAR_NAMES)


def _con(P, alpha):
    Nl = E.normal_loads(P.xparams(), alpha)
    return (P.mu, P.v_c, *Nl, *(getattr(P, k) for k in E.FRICTION_NAMES))


def _call(fn, q, qdot, P, alpha):
    cplx = _is_complex(q, qdot)
    out = fn(tuple(q), tuple(qdot), _par(P), tuple(alpha), _con(P, alpha), cmath if cplx else math)
    return np.array(out, dtype=complex if cplx else float)


def equations(q, qdot, P: "SlipParams" = SDEFAULT, alpha=ALPHA):
    """The pieces of M(q) qdd + G(q, qdot) = B tau + Q_c + Q_d at (q, qdot): dict with M
    (nq x nq), r0 = Q_c + Q_d - G (nq), T, power_slip = -sum F_i . v_s,i, power_dissipated =
    -Q_d . qdot, slip_long s_l, slip_lat s_t, friction_force_long F_l, friction_force_lat F_t
    (N each).  Complex-safe."""
    n = len(alpha)
    nq = 3 + 2 * n
    o = _call(load(n).plant_, q, qdot, P, alpha)
    k = nq * nq
    out = dict(M=o[:k].reshape(nq, nq), r0=o[k:k + nq], T=o[k + nq],
               power_slip=o[k + nq + 1], power_dissipated=o[k + nq + 2])
    k += nq + 3
    for name in ("slip_long", "slip_lat", "friction_force_long", "friction_force_lat"):
        out[name] = o[k:k + n]
        k += n
    return out


def _split(x, n):
    x = np.asarray(x)
    nq = 3 + 2 * n
    return x[:nq], x[nq:2 * nq], x[2 * nq:]


def _qdd(Eq, tau, n):
    rhs = Eq["r0"].copy()
    rhs[3 + n:] = rhs[3 + n:] + tau
    return np.linalg.solve(Eq["M"], rhs)


def derivatives(x, tau, params: "SlipParams" = SDEFAULT, alpha=ALPHA):
    """Mode 0: dx/dt = (qdot, qdd) for x = (q, qdot) (6 + 4N values), tau the N wheel torques
    (clamped to +-tau_max, §10.3).  With the mode-1 layout (9 + 4N, e_int last) der(e_int) = 0."""
    u = np.concatenate([np.asarray(tau), np.zeros(6)])
    return evaluate(x, u, 0, params, alpha=alpha)[0]


def _plant_jacobian(q, qdot, qdd, Eq, P, alpha):
    """d(qdd)/d(q, qdot) (nq x 2 nq) at fixed tau, from the symbolic dM/dz, dr0/dz, dr0/dqdot."""
    n = len(alpha)
    nq = 3 + 2 * n
    nz = 1 + n
    o = _call(load(n).plant_jac_, q, qdot, P, alpha)
    dM = o[:nz * nq * nq].reshape(nz, nq, nq)
    k = nz * nq * nq
    dr_dz = o[k:k + nq * nz].reshape(nq, nz)
    dr_dqd = o[k + nq * nz:].reshape(nq, nq)
    Jq = np.zeros((nq, nq), dtype=o.dtype)
    Jq[:, [2] + list(range(3, 3 + n))] = np.linalg.solve(
        Eq["M"], dr_dz - np.einsum("kij,j->ik", dM, qdd))
    return np.hstack([Jq, np.linalg.solve(Eq["M"], dr_dqd)])


def _tau_slope(tau, tau_max):
    t = np.real(tau)
    return np.where((t > tau_max) | (t < -tau_max), 0.0, 1.0)


def jacobian(x, tau, params: "SlipParams" = SDEFAULT, alpha=ALPHA):
    """Mode 0: d(dx/dt)/d(x, tau), (nx) x (nx + N), nx = 6 + 4N (or 9 + 4N with e_int, whose
    rows and columns are zero).  Symbolic (see the module docstring); slope 0 on a clamped wheel."""
    n = len(alpha)
    nq = 3 + 2 * n
    q, qdot, rest = _split(x, n)
    nx = 2 * nq + len(rest)
    tau_c = E.clamp(np.asarray(tau), -params.tau_max, params.tau_max)
    Eq = equations(q, qdot, params, alpha)
    qdd = _qdd(Eq, tau_c, n)
    Jf = np.zeros((nx, nx + n))
    Jf[:nq, nq:2 * nq] = np.eye(nq)
    Jf[nq:2 * nq, :2 * nq] = _plant_jacobian(q, qdot, qdd, Eq, params, alpha)
    Bs = np.zeros((nq, n))
    Bs[3 + n:, :] = np.diag(_tau_slope(tau, params.tau_max))
    Jf[nq:2 * nq, nx:] = np.linalg.solve(Eq["M"], Bs)
    return Jf


# ============================================================================ mode 1: sensing
def sensed_velocity(q, qdot, P: "SlipParams" = SDEFAULT, alpha=ALPHA):
    """Eq. (5): (pdot_s, residual) with pdot_s = A^+ [theta_x_dot; theta_s_dot], A = [J_inx; J_ins]
    at q, and the slip residual (I - A A^+)[theta_x_dot; theta_s_dot] (2N, wheels first)."""
    n = len(alpha)
    J, Js = E.jacobians(q, P.xparams(), alpha)
    A = np.vstack([J, Js])
    m = np.concatenate([qdot[3 + n:], qdot[3:3 + n]])
    p_s = np.linalg.solve(A.T @ A, A.T @ m)
    return p_s, m - A @ p_s


def controller(x, v_ref, a_ref, P: "SlipParams" = SDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
               e_int_max=math.inf, alpha=ALPHA):
    """Mode 1 (§11, §6, §10.3) at the state x (9 + 4N): dict tau_cmd, tau (after the limit),
    der_e_int, v_sensed, slip_residual.  The controller reads q, theta_s_dot, theta_x_dot, e_int,
    never the true pdot.  Complex-safe."""
    n = len(alpha)
    q, qdot, e = _split(x, n)
    v_ref, a_ref = np.asarray(v_ref), np.asarray(a_ref)
    p_s, res = sensed_velocity(q, qdot, P, alpha)
    err = v_ref - p_s
    em = np.broadcast_to(np.asarray(e_int_max, float), (3,))
    pdd_d = a_ref + K_p * err + K_i * E.clamp(e, -em, em)
    Px = P.xparams()
    J = E.jacobians(q, Px, alpha)[0]
    tau_cmd = E.dls_tau(q, p_s, pdd_d, Px, lambda2, alpha) + P.k_ax * (J @ v_ref - qdot[3 + n:])
    er, xr = np.real(err), np.real(e)
    held = ((xr >= em) & (er > 0)) | ((xr <= -em) & (er < 0))
    return dict(tau_cmd=tau_cmd, tau=E.clamp(tau_cmd, -P.tau_max, P.tau_max),
                der_e_int=np.where(held, 0.0 * err, err), v_sensed=p_s, slip_residual=res)


def derivatives_mode1(x, v_ref, a_ref, params: "SlipParams" = SDEFAULT, K_p=K_P, K_i=K_I,
                      lambda2=LAMBDA2, e_int_max=math.inf, alpha=ALPHA):
    """Mode 1: dx/dt for x = (q, qdot, e_int) (9 + 4N values)."""
    n = len(alpha)
    u = np.concatenate([np.zeros(n), v_ref, a_ref])
    return evaluate(x, u, 1, params, K_p, K_i, lambda2, e_int_max, alpha)[0]


def jacobian_mode1(x, v_ref, a_ref, params: "SlipParams" = SDEFAULT, K_p=K_P, K_i=K_I,
                   lambda2=LAMBDA2, e_int_max=math.inf, alpha=ALPHA, eps=1e-30):
    """Mode 1: d(dx/dt)/d(x, v_ref, a_ref), (9 + 4N) x (15 + 4N): the symbolic plant Jacobian
    (``jacobian``) chained with d(tau, der_e_int)/d(x, v_ref, a_ref) by the complex step on
    ``controller`` (columns of the coordinates it does not read, X, Y, theta_x and the true v,
    are zero by construction and skipped)."""
    n = len(alpha)
    nq = 3 + 2 * n
    nx = 2 * nq + 3
    x, v_ref, a_ref = (np.asarray(a, float) for a in (x, v_ref, a_ref))
    ctl = lambda xx, vr, ar: controller(xx, vr, ar, params, K_p, K_i, lambda2, e_int_max, alpha)
    c = ctl(x, v_ref, a_ref)
    read = [2] + list(range(3, 3 + n)) + list(range(nq + 3, nx))   # phi, theta_s, rates, e_int
    dctl = np.zeros((n + 3, nx + 6))
    for k in read + list(range(nx, nx + 6)):
        z = np.concatenate([x, v_ref, a_ref]).astype(complex)
        z[k] += 1j * eps
        ck = ctl(z[:nx], z[nx:nx + 3], z[nx + 3:])
        dctl[:, k] = np.imag(np.concatenate([ck["tau"], ck["der_e_int"]])) / eps
    Jp = jacobian(x, c["tau"], params, alpha)      # at the clamped tau (slope 1; the clamp's
                                                   # slope is in dctl)
    Jf = np.zeros((nx, nx + 6))
    Jf[:, :nx] = Jp[:, :nx]
    Jf += Jp[:, nx:] @ dctl[:n]
    Jf[2 * nq:, :] = dctl[n:]
    return Jf


# ============================================================================ f and outputs
def evaluate(x, u, mode, P: "SlipParams" = SDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
             e_int_max=math.inf, alpha=ALPHA):
    """(f, c, Eq): dx/dt, the controller's dict (``controller``; in mode 0 tau = the clamped
    input, der_e_int = 0, and no sensing) and ``equations`` at x, u = (tau[1..N], v_ref[1..3],
    a_ref[1..3]); x with e_int (9 + 4N) or, in mode 0, without (6 + 4N)."""
    n = len(alpha)
    x, u = np.asarray(x), np.asarray(u)
    q, qdot, e = _split(x, n)
    if mode == 1:
        c = controller(x, u[n:n + 3], u[n + 3:n + 6], P, K_p, K_i, lambda2, e_int_max, alpha)
    else:
        c = dict(tau_cmd=u[:n], tau=E.clamp(u[:n], -P.tau_max, P.tau_max), der_e_int=0.0 * e)
    Eq = equations(q, qdot, P, alpha)
    return np.concatenate([qdot, _qdd(Eq, c["tau"], n), c["der_e_int"]]), c, Eq


def rhs_outputs(x, u, mode, P: "SlipParams" = SDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                e_int_max=math.inf, alpha=ALPHA):
    """(f, y) at the state x (9 + 4N, e_int last; in mode 0 also 6 + 4N, then f has no e_int
    part and y reports e_int = 0) and the inputs u = (tau[1..N], v_ref[1..3], a_ref[1..3]).
    y by name (FMI 2.0 names of fmu-interface.md): X, Y, phi, v, v_body, a (true pdd), theta_s,
    theta_s_dot, theta_s_ddot, theta_x, theta_x_dot, theta_x_ddot, tau_applied, tau_cmd,
    normal_load, det_J_inx, kinetic_energy, power = power_drive = tau . theta_x_dot,
    power_dissipated = -Q_d . qdot, power_slip, v_sensed, slip_residual[1..2N] (wheels, then
    steering), slip_indicator = |slip_residual|, slip_long, slip_lat, friction_force_long,
    friction_force_lat, e_int, der(e_int).  Complex-safe."""
    n = len(alpha)
    f, c, Eq = evaluate(x, u, mode, P, K_p, K_i, lambda2, e_int_max, alpha)
    q, qdot, e = _split(x, n)
    e = np.zeros(3) if len(e) == 0 else e
    der_e = np.zeros(3) if len(c["der_e_int"]) == 0 else c["der_e_int"]
    qdd = f[len(q):2 * len(q)]
    if mode == 1:
        p_s, res = c["v_sensed"], c["slip_residual"]
    else:
        p_s, res = sensed_velocity(q, qdot, P, alpha)
    J = E.jacobians(q, P.xparams(), alpha)[0]
    v, tsd, txd = qdot[:3], qdot[3:3 + n], qdot[3 + n:]
    cp, sp = np.cos(q[2]), np.sin(q[2])
    p_drive = c["tau"] @ txd
    y = dict(X=q[0], Y=q[1], phi=q[2], kinetic_energy=Eq["T"], power=p_drive,
             power_drive=p_drive, power_dissipated=Eq["power_dissipated"],
             power_slip=Eq["power_slip"], slip_indicator=np.sqrt(res @ res),
             det_J_inx=np.linalg.det(J) if n == 3 else np.sqrt(np.linalg.det(J.T @ J)))
    vecs = dict(v=v, v_body=np.array([cp * v[0] + sp * v[1], -sp * v[0] + cp * v[1], v[2]]),
                a=qdd[:3], theta_s=q[3:3 + n], theta_s_dot=tsd, theta_s_ddot=qdd[3:3 + n],
                theta_x=q[3 + n:], theta_x_dot=txd, theta_x_ddot=qdd[3 + n:],
                tau_applied=c["tau"], tau_cmd=c["tau_cmd"],
                normal_load=E.normal_loads(P.xparams(), alpha), v_sensed=p_s,
                slip_residual=res, e_int=e, **{k: Eq[k] for k in (
                    "slip_long", "slip_lat", "friction_force_long", "friction_force_lat")})
    for name, val in vecs.items():
        for i in range(len(val)):
            y[f"{name}[{i + 1}]"] = val[i]
    for i in range(3):
        y[f"der(e_int[{i + 1}])"] = der_e[i]
    return f, y


def output_vector(y, name):
    """A vector output of rhs_outputs as an array (name without the index)."""
    vals, i = [], 1
    while f"{name}[{i}]" in y:
        vals.append(y[f"{name}[{i}]"])
        i += 1
    return np.array(vals)


# ============================================================================ initial state (§11)
def initial_state(pose0=(0.0, 0.0, 0.0), ts0=None, v0=(0.0, 0.0, 0.0), tx0=None,
                  P: "SlipParams" = SDEFAULT, alpha=ALPHA, mode: int = 0):
    """q(0) = (pose0, ts0, tx0), pdot(0) = v0, theta_s_dot(0) = J_ins v0, theta_x_dot(0) =
    J_inx v0 (rolling without slip), and in mode 1 e_int(0) = 0."""
    n = len(alpha)
    ts0 = np.zeros(n) if ts0 is None else np.asarray(ts0, float)
    tx0 = np.zeros(n) if tx0 is None else np.asarray(tx0, float)
    q = np.concatenate([pose0, ts0, tx0])
    J, Js = E.jacobians(q, P.xparams(), alpha)
    v0 = np.asarray(v0, float)
    x = np.concatenate([q, v0, Js @ v0, J @ v0])
    return np.concatenate([x, np.zeros(3)]) if mode == 1 else x


def scenario_initial_state(sc, P: "SlipParams" = SDEFAULT, alpha=ALPHA):
    """initial_state from a reference.scenarios.Scenario (its pose0, ts0, v0 and mode)."""
    return initial_state(sc.pose0, sc.ts0, sc.v0, None, P, alpha, sc.mode)
