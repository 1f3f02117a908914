"""Independent sympy reference for the real-robot extensions (c3p-model.md §10; fmu-interface.md
"Real-robot extensions"), for N casters with hip angles `alpha` (default robots/c3p.toml).

Written from the spec only (§1-§6, §10); nothing here reads the Rust code or generated code.

Sign conventions (those of §4-§6, extended):

* q = (X, Y, phi, theta_s[1..N], theta_x[1..N]); p = (X, Y, phi) is the geometric centre, the
  platform CoM G sits at r_G = (X, Y) + R(phi) p_PG, p_PG = (x_G, y_G) (§10.1).
* Reduced dynamics  M_r pdd + h_r = J_inx^T tau + S^T Q(q, S pdot)   (§5 with §10.2):
  h_r = S^T (M Sdot pdot + G(q, S pdot)) is the ideal bias ON THE LEFT-HAND SIDE (what the applied
  generalized force must supply at pdd = 0), G = (d(M qdot)/dq) qdot - dT/dq; Q is the
  dissipative generalized force on q (negative along the motion), so
  pdd = M_r^-1 (J_inx^T tau + S^T Q - h_r).
* Q_theta_s_i = -b_s ts_dot - f_s sigma(ts_dot/omega_c), Q_theta_x_i = -b_x tx_dot
  - (f_x + c_rr r N_i) sigma(tx_dot/omega_c), sigma(z) = z/sqrt(1 + z^2); Q_X = Q_Y = Q_phi = 0.
* power_drive = tau . theta_x_dot (tau after the limit), power_dissipated = -Q . qdot >= 0,
  dT/dt = power_drive - power_dissipated.
* Mode 1 (§6, §10.3): pdd_d = a_ref + K_p (v_ref - v) + K_i clamp(e_int, +-e_int_max);
  F = M_r pdd_d + h_r - S^T Q; tau_DLS = (J M_r^-1 J^T + lambda2 I_N)^-1 J M_r^-1 F;
  tau_cmd = tau_DLS + k_ax (J v_ref - J v) (pdot_d = v_ref: the ME reference, or the extrapolated
  one in CS); tau = clamp(tau_cmd, -tau_max, tau_max) per wheel.  Mode 0: tau = clamp(tau_in).
  der(e_int) = v_ref - v, except 0 on an axis whose |e_int| >= e_int_max while the error points
  outwards (conditional integration; default e_int_max = inf: plain PI).
* Static normal loads (§10.2): sum N_i = m_tot g, sum N_i p_PH_i = g (M_p p_PG + (m_l + m_w)
  sum p_PH_i), p_PH_i = h (cos alpha_i, sin alpha_i) (2-vectors: 3 equations, N unknowns);
  N = 3: the unique solution; N > 3: the least-norm one.  g = 9.81, m_tot = M_p + N (m_l + m_w).

Two independent formings of the dynamics (both symbolic, compiled into a module cached under
tests/.cache/, keyed by a hash of the derivation's source, the sympy version and N):

1. ``kane_``: sympy.physics.mechanics KanesMethod from the 3-D bodies (platform with its CoM at G,
   steering links, wheels), the 2N nonholonomic contact constraints, the motor torque pairs and the
   friction torques as body loads (steering pair on link/platform, axle pair on wheel/link).
2. ``lagrange_``/``projection_``: T written by hand from §4/§10.1 (planar point velocities),
   M = d2T/dqdot2, G; S = [I; J_ins; J_inx] typed from eqs (2), (3); Sdot pdot by differentiation.
   The numeric side projects: M_r = S^T M S, h_r = S^T (M Sdot pdot + G), and adds S^T Q.

Everything numeric is complex-safe (complex step: ``jacobian_complex_step``).
"""
from __future__ import annotations

import cmath
import functools
import hashlib
import importlib.util
import math
import os
import pathlib
import re
import sys
from dataclasses import asdict, dataclass, field, make_dataclass, replace

import numpy as np

from .params import Params, DEFAULT, ALPHA, K_P, K_I, LAMBDA2

CACHE_DIR = pathlib.Path(__file__).resolve().parent.parent / ".cache"

G_ACC = 9.81                                   # m/s2 (§10.2)
DBL_MAX = sys.float_info.max                   # tau_max default: no limit
BASE_NAMES = ("h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l")
EXTENSION_DEFAULTS = {          # fmu-interface.md "Real-robot extensions": every one switched off
    "x_G": 0.0, "y_G": 0.0,
    "b_s": 0.0, "f_s": 0.0,
    "b_x": 0.0, "f_x": 0.0,
    "c_rr": 0.0, "omega_c": 1e-2,
    "k_ax": 0.0, "tau_max": DBL_MAX,
}
EXTENSION_NAMES = tuple(EXTENSION_DEFAULTS)
PAR_NAMES = BASE_NAMES + ("x_G", "y_G")        # the symbols of M(q) (argument `par` below)
FRICTION_NAMES = ("b_s", "f_s", "b_x", "f_x", "c_rr", "omega_c")


class _XBase:
    @property
    def k_w(self):
        return self.m_w + self.m_l + self.I_wx / self.r ** 2

    @property
    def k_a(self):
        return self.m_l * (1.0 - self.e_l) ** 2 + (self.I_l + self.I_wz) / self.d ** 2

    @property
    def k_c(self):
        return self.m_l * (1.0 - self.e_l) / self.d

    def as_dict(self) -> dict:
        return asdict(self)

    def with_(self, **kw):
        return replace(self, **kw)

    def base(self) -> Params:
        """The §3 parameter set (reference.params.Params) of the existing references."""
        return Params(**{n: getattr(self, n) for n in BASE_NAMES})

    def extensions(self) -> dict:
        return {n: getattr(self, n) for n in EXTENSION_NAMES}


XParams = make_dataclass(
    "XParams",
    [(n, float, field(default=float(getattr(DEFAULT, n)))) for n in BASE_NAMES]
    + [(n, float, field(default=v)) for n, v in EXTENSION_DEFAULTS.items()],
    bases=(_XBase,), frozen=True)
XParams.__doc__ = ("Physical parameters of §3 (defaults from robots/c3p.toml) plus the §10 "
                   "extension parameters (defaults of fmu-interface.md: all off).")
XDEFAULT = XParams()


def xparams(P: Params = DEFAULT, **ext) -> "XParams":
    """An XParams from a §3 Params and extension values."""
    base = {n: getattr(P, n) for n in BASE_NAMES}
    return XParams(**base, **ext)


def random_xparams(rng: np.random.Generator, spread: float = 0.5, base: bool = True,
                   friction: bool = True, offset: bool = True, k_ax: bool = True):
    """Physical parameters around the defaults (factor in [1-spread, 1+spread], e_l in [0, 1])
    and extension values switched on (x_G, y_G up to 0.1 m, friction of plausible size)."""
    f = lambda: 1.0 + spread * (2.0 * rng.random() - 1.0)
    vals = {n: getattr(DEFAULT, n) * (f() if base else 1.0) for n in BASE_NAMES if n != "e_l"}
    vals["e_l"] = float(rng.random()) if base else DEFAULT.e_l
    if offset:
        vals["x_G"], vals["y_G"] = rng.uniform(-0.1, 0.1, 2)
    if friction:
        vals.update(b_s=rng.uniform(0.001, 0.02), f_s=rng.uniform(0.005, 0.05),
                    b_x=rng.uniform(0.001, 0.01), f_x=rng.uniform(0.005, 0.03),
                    c_rr=rng.uniform(0.005, 0.03), omega_c=10 ** rng.uniform(-2, 0))
    if k_ax:
        vals["k_ax"] = rng.uniform(0.0, 0.05)
    return XParams(**{k: float(v) for k, v in vals.items()})


# ============================================================================ names (N casters)
def _vec(name, n):
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def state_names(n: int = 3):
    return ["X", "Y", "phi"] + _vec("theta_s", n) + _vec("theta_x", n) + _vec("v", 3) \
        + _vec("e_int", 3)


def input_names(n: int = 3):
    return _vec("tau", n) + _vec("v_ref", 3) + _vec("a_ref", 3)


def derivative_names(n: int = 3):
    return _vec("v", 3) + _vec("theta_s_dot", n) + _vec("theta_x_dot", n) + _vec("a", 3) \
        + [f"der(e_int[{i}])" for i in (1, 2, 3)]


OUT_SCALAR = ("X", "Y", "phi", "det_J_inx", "kinetic_energy", "power", "power_drive",
              "power_dissipated")
OUT_PLATFORM = ("v", "v_body", "a")
OUT_CASTER = ("theta_s", "theta_s_dot", "theta_s_ddot", "theta_x", "theta_x_dot", "theta_x_ddot",
              "tau_applied", "normal_load")


def output_names(n: int = 3):
    return list(OUT_SCALAR) + [x for g in OUT_PLATFORM for x in _vec(g, 3)] \
        + [x for g in OUT_CASTER for x in _vec(g, n)]


def unknown_names(n: int = 3):
    """Derivatives and outputs (the ME unknowns of fmi2GetDirectionalDerivative), no repeats."""
    return list(dict.fromkeys(derivative_names(n) + output_names(n)))


def known_names(n: int = 3):
    return state_names(n) + input_names(n)


# ============================================================================ FMU parameter map
def fmu_parameters(P: "XParams" = XDEFAULT, version: int = 2, mode: int | None = None,
                   K_p=None, K_i=None, lambda2=None, e_int_max=None, extra: dict | None = None):
    """{FMU variable name: value} for a parameter set (fmu-interface.md names; the §10 ones are
    the same in FMI 2.0 and 3.0).  Controller values and `mode` only when given; e_int_max as
    `e_int_max[1..3]` (FMI 2.0) or `e_int_max_X/_Y/_phi` (FMI 3.0)."""
    out = {n: getattr(P, n) for n in BASE_NAMES + EXTENSION_NAMES}
    if mode is not None:
        out["mode"] = int(mode)
    for k, v in (("K_p", K_p), ("K_i", K_i), ("lambda2", lambda2)):
        if v is not None:
            out[k] = float(v)
    if e_int_max is not None:
        em = np.broadcast_to(np.asarray(e_int_max, float), (3,))
        names = (_vec("e_int_max", 3) if version == 2
                 else ["e_int_max_X", "e_int_max_Y", "e_int_max_phi"])
        out.update({nm: float(min(v, DBL_MAX)) for nm, v in zip(names, em)})
    if extra:
        out.update(extra)
    return out


# ============================================================================ symbolic derivation
def _derive(n: int):
    import sympy as sm
    import sympy.physics.mechanics as me

    nq = 3 + 2 * n
    t = me.dynamicsymbols._t
    qnames = ["X", "Y", "phi"] + [f"ts{i}" for i in range(1, n + 1)] \
        + [f"tx{i}" for i in range(1, n + 1)]
    qf = me.dynamicsymbols(" ".join(qnames))
    uf = me.dynamicsymbols(f"u1:{nq + 1}")
    h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el = sm.symbols(" ".join(BASE_NAMES), positive=True)
    xG, yG = sm.symbols("x_G y_G", real=True)
    par = (h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el, xG, yG)
    al = sm.symbols(f"alpha1:{n + 1}", real=True)
    tau = sm.symbols(f"tau1:{n + 1}", real=True)
    bs, fs, bx, fx, crr = sm.symbols("b_s f_s b_x f_x c_rr", real=True)
    wc = sm.Symbol("omega_c", positive=True)
    fric = (bs, fs, bx, fx, crr, wc)
    Nl = sm.symbols(f"Nload1:{n + 1}", real=True)

    def sigma(z):
        return z / sm.sqrt(1 + z ** 2)

    # ------------------------------------------------------------------ 1. Kane (3-D bodies)
    X, Y, phi = qf[:3]
    tsf, txf = qf[3:3 + n], qf[3 + n:]
    Nf = me.ReferenceFrame("N")
    B = Nf.orientnew("B", "Axis", (phi, Nf.z))
    O = me.Point("O")
    O.set_vel(Nf, 0)
    PB = O.locatenew("PB", X * Nf.x + Y * Nf.y)          # geometric centre (the pose)
    PB.set_vel(Nf, PB.pos_from(O).dt(Nf))
    Gp = PB.locatenew("G", xG * B.x + yG * B.y)          # platform CoM (§10.1)
    Gp.set_vel(Nf, Gp.pos_from(O).dt(Nf))
    bodies = [me.RigidBody("platform", Gp, B, Mp, (me.outer(B.z, B.z) * Ip, Gp))]
    loads, constraints = [], []
    for i in range(n):
        L = B.orientnew(f"L{i}", "Axis", (tsf[i], B.z))        # L.x = a_i, L.y = w_i
        W = L.orientnew(f"W{i}", "Axis", (-txf[i], L.x))       # spin -theta_x about the axle
        H = PB.locatenew(f"H{i}", h * (sm.cos(al[i]) * B.x + sm.sin(al[i]) * B.y))
        Wc = H.locatenew(f"Wc{i}", -d * L.y + r * Nf.z)
        Lc = H.locatenew(f"Lc{i}", -el * d * L.y)
        for pnt in (H, Wc, Lc):
            pnt.set_vel(Nf, pnt.pos_from(O).dt(Nf))
        link = me.RigidBody(f"link{i}", Lc, L, ml, (me.outer(L.z, L.z) * Il, Lc))
        I_wheel = Iwx * me.outer(L.x, L.x) + Iwz * (me.outer(L.y, L.y) + me.outer(L.z, L.z))
        bodies += [link, me.RigidBody(f"wheel{i}", Wc, W, mw, (I_wheel, Wc))]
        u_s, u_x = uf[3 + i], uf[3 + n + i]                     # theta_s_dot_i, theta_x_dot_i
        Q_s = -bs * u_s - fs * sigma(u_s / wc)
        Q_x = -bx * u_x - (fx + crr * r * Nl[i]) * sigma(u_x / wc)
        # axle: motor torque + axle friction as a pair wheel/link; steering joint: pair link/platform
        loads += [(W, -(tau[i] + Q_x) * L.x), (L, (tau[i] + Q_x) * L.x),
                  (L, Q_s * B.z), (B, -Q_s * B.z)]
        v_contact = Wc.vel(Nf) + W.ang_vel_in(Nf).cross(-r * Nf.z)
        constraints += [v_contact.dot(L.x), v_contact.dot(L.y)]

    qd_f = [sm.diff(x, t) for x in qf]
    kd = {qd_f[k]: uf[k] for k in range(nq)}
    cons_u = [sm.expand(c.subs(kd)) for c in constraints]
    kane = me.KanesMethod(Nf, q_ind=qf, u_ind=uf[:3], kd_eqs=[qd_f[k] - uf[k] for k in range(nq)],
                          u_dependent=uf[3:], velocity_constraints=cons_u)
    kane.kanes_equations(bodies, loads)
    MM, FF = kane.mass_matrix, kane.forcing

    qs = sm.symbols(f"q0:{nq}", real=True)
    us = sm.symbols(f"u0:{nq}", real=True)
    sub = {qf[k]: qs[k] for k in range(nq)}
    sub.update({uf[k]: us[k] for k in range(nq)})

    def plain(e):
        return sm.Matrix(e).subs(kd).subs(sub)

    # ------------------------------------------------------------------ 2. Lagrange (by hand)
    qd = sm.symbols(f"qd0:{nq}", real=True)
    pv = sm.symbols("p0:3", real=True)
    qdv = sm.Matrix(qd)
    Xs, Ys, ph = qs[:3]
    ts, tx = qs[3:3 + n], qs[3 + n:]

    def vel(rv):
        return rv.jacobian(qs) * qdv

    Rm = sm.Matrix([[sm.cos(ph), -sm.sin(ph)], [sm.sin(ph), sm.cos(ph)]])
    P0 = sm.Matrix([Xs, Ys])
    vG = vel(P0 + Rm * sm.Matrix([xG, yG]))
    T = Mp / 2 * vG.dot(vG) + Ip / 2 * qd[2] ** 2
    Jx_rows, Js_rows = [], []
    for i in range(n):
        b = ph + ts[i]
        Hi = P0 + h * sm.Matrix([sm.cos(ph + al[i]), sm.sin(ph + al[i])])
        wi = sm.Matrix([-sm.sin(b), sm.cos(b)])
        vL = vel(Hi - el * d * wi)
        vW = vel(Hi - d * wi)
        Om = qd[2] + qd[3 + i]
        T += ml / 2 * vL.dot(vL) + Il / 2 * Om ** 2 + mw / 2 * vW.dot(vW) + Iwz / 2 * Om ** 2 \
            + Iwx / 2 * qd[3 + n + i] ** 2
        Jx_rows.append([-sm.sin(b) / r, sm.cos(b) / r, h * sm.cos(al[i] - ts[i]) / r])   # eq. (2)
        Js_rows.append([-sm.cos(b) / d, -sm.sin(b) / d,
                        (h * sm.sin(al[i] - ts[i]) - d) / d])                           # eq. (3)
    T = sm.expand(T)
    M = sm.hessian(T, qd)
    G = (M * qdv).jacobian(qs) * qdv - sm.Matrix([sm.diff(T, x) for x in qs])
    S = sm.eye(3).col_join(sm.Matrix(Js_rows)).col_join(sm.Matrix(Jx_rows))
    Spd = S * sm.Matrix(pv)
    Sdot_pd = Spd.jacobian(qs) * Spd

    return dict(
        syms=dict(q=qs, u=us, qd=qd, p=pv, par=par, al=al, tau=tau, fric=fric, Nl=Nl),
        kane_MM=plain(MM), kane_F=plain(FF), constraints=plain(sm.Matrix(cons_u)),
        M=M, G=G, T=sm.Matrix([T]), S=S, Sdot_pd=Sdot_pd)


def _emit(name, argspec, exprs, sm, modarg=False):
    """Source of def name(args) -> tuple, args unpacked into their symbols; with modarg the math
    functions go through `_m` (math, or cmath for the complex step)."""
    from sympy.printing.pycode import PythonCodePrinter

    pr = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    flat = []
    for e in exprs:
        flat += list(e)
    repl, red = sm.cse(flat, symbols=sm.numbered_symbols("x_"), optimizations="basic")
    fix = (lambda s: re.sub(r"\bmath\.", "_m.", s)) if modarg else (lambda s: s)
    args = [a for a, _ in argspec] + (["_m=math"] if modarg else [])
    lines = [f"def {name}({', '.join(args)}):"]
    for a, syms in argspec:
        lines.append("    " + ", ".join(str(s) for s in syms) + ", = " + a)
    for s, v in repl:
        lines.append(f"    {s} = {fix(pr.doprint(v))}")
    lines.append("    return (")
    for v in red:
        lines.append(f"        {fix(pr.doprint(v))},")
    lines.append("    )")
    return "\n".join(lines) + "\n"


def _generate_source(n: int) -> str:
    import sympy as sm

    D = _derive(n)
    s = D["syms"]
    return "".join([
        f"# generated by tests/reference/extensions_sympy.py for N = {n} -- do not edit (cache)\n",
        "import math\n\n",
        _emit("kane_", [("q", s["q"]), ("u", s["u"]), ("par", s["par"]), ("al", s["al"]),
                        ("tau", s["tau"]), ("fric", s["fric"]), ("nl", s["Nl"])],
              [D["kane_MM"], D["kane_F"]], sm), "\n",
        _emit("constraints_", [("q", s["q"]), ("u", s["u"]), ("par", s["par"]), ("al", s["al"])],
              [D["constraints"]], sm), "\n",
        _emit("lagrange_", [("q", s["q"]), ("qd", s["qd"]), ("par", s["par"]), ("al", s["al"])],
              [D["M"], D["G"], D["T"]], sm, modarg=True), "\n",
        _emit("projection_", [("q", s["q"]), ("p", s["p"]), ("par", s["par"]), ("al", s["al"])],
              [D["S"], D["Sdot_pd"]], sm, modarg=True),
    ])


def _key(n: int) -> str:
    """Hash of the derivation's source (not of the numeric part), the sympy version and N."""
    import inspect

    import sympy

    src = "".join(inspect.getsource(f) for f in (_derive, _emit, _generate_source))
    src += repr((BASE_NAMES, PAR_NAMES, FRICTION_NAMES, sympy.__version__, n))
    return hashlib.sha256(src.encode()).hexdigest()[:16]


_MODS: dict = {}


def load(n: int = 3, regenerate: bool = False):
    """The compiled derivation for N = n casters (kane_, constraints_, lagrange_, projection_)."""
    if n in _MODS and not regenerate:
        return _MODS[n]
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    key = _key(n)
    path = CACHE_DIR / f"extensions_N{n}_{key}.py"
    if regenerate or not path.exists():
        src = _generate_source(n)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(f"c3p_ext_N{n}_{key}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _MODS[n] = mod
    return mod


# ============================================================================ numeric pieces
_ALL_NAMES = BASE_NAMES + EXTENSION_NAMES


def _is_complex(*objs) -> bool:
    for o in objs:
        if isinstance(o, XParams):
            if any(isinstance(getattr(o, k), complex) for k in _ALL_NAMES):
                return True
        elif np.iscomplexobj(o):
            return True
    return False


def _par(P):
    return tuple(getattr(P, k) for k in PAR_NAMES)


def _arr(vals, cplx):
    return np.array(vals, dtype=complex if cplx else float)


def projection(q, pdot, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """(S (nq x 3), Sdot pdot (nq)) with S = [I; J_ins; J_inx] of eqs (2), (3)."""
    n = len(alpha)
    nq = 3 + 2 * n
    cplx = _is_complex(q, pdot, P)
    out = load(n).projection_(tuple(q), tuple(pdot), _par(P), tuple(alpha),
                              cmath if cplx else math)
    out = _arr(out, cplx)
    return out[:3 * nq].reshape(nq, 3), out[3 * nq:]


def lagrange_M_G_T(q, qdot, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """(M (nq x nq), G (nq), T) of the hand-written Lagrangian (§4 with §10.1)."""
    n = len(alpha)
    nq = 3 + 2 * n
    cplx = _is_complex(q, qdot, P)
    out = load(n).lagrange_(tuple(q), tuple(qdot), _par(P), tuple(alpha),
                            cmath if cplx else math)
    out = _arr(out, cplx)
    return out[:nq * nq].reshape(nq, nq), out[nq * nq:nq * nq + nq], out[-1]


def jacobians(q, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """(J_inx (N x 3), J_ins (N x 3)) from S."""
    n = len(alpha)
    S, _ = projection(q, np.zeros(3), P, alpha)
    return S[3 + n:], S[3:3 + n]


def reduced(q, pdot, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """dict with M_r = S^T M S, h_r = S^T (M Sdot pdot + G(q, S pdot)) (ideal bias, left-hand
    side), S, Sdot_pd, qdot = S pdot, M, G and T(q, pdot)."""
    S, Sdpd = projection(q, pdot, P, alpha)
    qdot = S @ np.asarray(pdot)
    M, G, T = lagrange_M_G_T(q, qdot, P, alpha)
    return dict(M_r=S.T @ M @ S, h_r=S.T @ (M @ Sdpd + G), S=S, Sdot_pd=Sdpd, qdot=qdot, M=M,
                G=G, T=T)


def kinetic_energy(q, pdot, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """T(q, qdot = S(q) pdot) of the hand-written Lagrangian (not via M_r)."""
    S, _ = projection(q, pdot, P, alpha)
    return lagrange_M_G_T(q, S @ np.asarray(pdot), P, alpha)[2]


def sigma(z):
    """Smooth sign of §10.2 (complex-safe)."""
    return z / np.sqrt(1.0 + z * z)


def normal_loads(P: "XParams" = XDEFAULT, alpha=ALPHA):
    """Static normal loads N_i of §10.2 (N = 3: the solution; N > 3: the least-norm one)."""
    return _normal_loads(P, tuple(float(a) for a in alpha)).copy()


@functools.lru_cache(maxsize=256)
def _normal_loads(P, alpha):
    al = np.asarray(alpha, float)
    n = len(al)
    c, s = P.h * np.cos(al), P.h * np.sin(al)
    A = np.vstack([np.ones(n), c, s])
    m_leg = P.m_l + P.m_w
    b = G_ACC * np.array([P.M_p + n * m_leg,
                          P.M_p * P.x_G + m_leg * np.sum(c),
                          P.M_p * P.y_G + m_leg * np.sum(s)])
    if n == 3:
        return np.linalg.solve(A, b)
    return A.T @ np.linalg.solve(A @ A.T, b)


def generalized_forces(qdot, P: "XParams" = XDEFAULT, alpha=ALPHA, N_load=None):
    """Q (nq) of §10.2 at the generalized velocities qdot (Q_X = Q_Y = Q_phi = 0)."""
    n = len(alpha)
    qdot = np.asarray(qdot)
    tsd, txd = qdot[3:3 + n], qdot[3 + n:]
    Nl = normal_loads(P, alpha) if N_load is None else N_load
    Qs = -P.b_s * tsd - P.f_s * sigma(tsd / P.omega_c)
    Qx = -P.b_x * txd - (P.f_x + P.c_rr * P.r * Nl) * sigma(txd / P.omega_c)
    return np.concatenate([0.0 * qdot[:3], Qs, Qx])


def clamp(z, lo, hi):
    """min(max(z, lo), hi) on the real part (complex-safe: slope 0 where it clamps)."""
    zr = np.real(z)
    return np.where(zr > hi, hi, np.where(zr < lo, lo, z))


def forward_dynamics(q, pdot, tau, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """pdd = M_r^-1 (J_inx^T tau + S^T Q - h_r); tau as given (no limit applied here)."""
    R = reduced(q, pdot, P, alpha)
    n = len(alpha)
    J = R["S"][3 + n:]
    Q = generalized_forces(R["qdot"], P, alpha)
    return np.linalg.solve(R["M_r"], J.T @ np.asarray(tau) + R["S"].T @ Q - R["h_r"])


def dls_tau(q, pdot, pdd_d, P: "XParams" = XDEFAULT, lambda2=LAMBDA2, alpha=ALPHA):
    """§6 with §10.3: tau_DLS = (J M_r^-1 J^T + lambda2 I)^-1 J M_r^-1 F,
    F = M_r pdd_d + h_r - S^T Q."""
    R = reduced(q, pdot, P, alpha)
    n = len(alpha)
    J = R["S"][3 + n:]
    Q = generalized_forces(R["qdot"], P, alpha)
    F = R["M_r"] @ np.asarray(pdd_d) + R["h_r"] - R["S"].T @ Q
    MiJt = np.linalg.solve(R["M_r"], J.T)
    return np.linalg.solve(J @ MiJt + lambda2 * np.eye(n), MiJt.T @ F)


def kane_accelerations(q, pdot, tau, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """All nq accelerations from Kane's equations with the 2N nonholonomic constraints and the
    friction loads (tau as given).  The speeds are u = S pdot."""
    n = len(alpha)
    nq = 3 + 2 * n
    S, _ = projection(q, pdot, P, alpha)
    u = S @ np.asarray(pdot, float)
    out = np.array(load(n).kane_(tuple(q), tuple(u), _par(P), tuple(alpha), tuple(tau),
                                 tuple(getattr(P, k) for k in FRICTION_NAMES),
                                 tuple(normal_loads(P, alpha))))
    return np.linalg.solve(out[:nq * nq].reshape(nq, nq), out[nq * nq:])


def kane_constraint_residual(q, qdot, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """Kane's 2N contact constraints (3-D geometry) at (q, qdot)."""
    return np.array(load(len(alpha)).constraints_(tuple(q), tuple(qdot), _par(P), tuple(alpha)))


def lagrange_accelerations(q, pdot, tau, P: "XParams" = XDEFAULT, alpha=ALPHA):
    """All nq accelerations by the projection: qdd = S pdd + Sdot pdot."""
    R = reduced(q, pdot, P, alpha)
    pdd = forward_dynamics(q, pdot, tau, P, alpha)
    return R["S"] @ pdd + R["Sdot_pd"]


# ============================================================================ ME f(x, u), y(x, u)
def _split(x, u, n):
    x, u = np.asarray(x), np.asarray(u)
    q = x[:3 + 2 * n]
    v = x[3 + 2 * n:6 + 2 * n]
    e = x[6 + 2 * n:9 + 2 * n]
    return q, v, e, u[:n], u[n:n + 3], u[n + 3:n + 6]


def rhs_outputs_ext(x, u, mode, P: "XParams" = XDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                    e_int_max=math.inf, alpha=ALPHA):
    """(f, y) of the Model Exchange FMU with the §10 extensions, N = len(alpha) casters.

    x = (X, Y, phi, theta_s[1..N], theta_x[1..N], v[1..3], e_int[1..3]),
    u = (tau[1..N], v_ref[1..3], a_ref[1..3]); f in state order (derivative_names), y: every
    output by FMI 2.0 name (output_names) plus e_int[i], der(e_int[i]) and tau_cmd[i] (the
    controller's torque before the limit; the input in mode 0).  Complex-safe."""
    n = len(alpha)
    q, v, e, tau_in, v_ref, a_ref = _split(x, u, n)
    R = reduced(q, v, P, alpha)
    S, M, hr = R["S"], R["M_r"], R["h_r"]
    J, Js = S[3 + n:], S[3:3 + n]
    qdot = R["qdot"]
    Nl = normal_loads(P, alpha)
    Q = generalized_forces(qdot, P, alpha, Nl)
    StQ = S.T @ Q
    em = np.broadcast_to(np.asarray(e_int_max, float), (3,))
    if mode == 1:
        err = v_ref - v
        e_c = clamp(e, -em, em)
        pdd_d = a_ref + K_p * err + K_i * e_c
        F = M @ pdd_d + hr - StQ
        MiJt = np.linalg.solve(M, J.T)
        tau_dls = np.linalg.solve(J @ MiJt + lambda2 * np.eye(n), MiJt.T @ F)
        tau_cmd = tau_dls + P.k_ax * (J @ v_ref - J @ v)
        er, xr = np.real(err), np.real(e)
        held = ((xr >= em) & (er > 0)) | ((xr <= -em) & (er < 0))
        de = np.where(held, 0.0 * err, err)
    else:
        tau_cmd = tau_in
        de = 0.0 * v
    tau = clamp(tau_cmd, -P.tau_max, P.tau_max)
    a = np.linalg.solve(M, J.T @ tau + StQ - hr)
    qdd = S @ a + R["Sdot_pd"]            # eq. (7): [qsdd; qxdd] = A a - g_cs
    tsd, txd = qdot[3:3 + n], qdot[3 + n:]
    f = np.concatenate([v, tsd, txd, a, de])
    c, s = np.cos(q[2]), np.sin(q[2])
    vb = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
    det = np.linalg.det(J) if n == 3 else np.sqrt(np.linalg.det(J.T @ J))
    p_drive = tau @ txd
    y = dict(X=q[0], Y=q[1], phi=q[2], det_J_inx=det, kinetic_energy=R["T"], power=p_drive,
             power_drive=p_drive, power_dissipated=-(Q @ qdot))
    vecs = dict(v=v, v_body=vb, a=a, e_int=e, theta_s=q[3:3 + n], theta_s_dot=tsd,
                theta_s_ddot=qdd[3:3 + n], theta_x=q[3 + n:], theta_x_dot=txd,
                theta_x_ddot=qdd[3 + n:], tau_applied=tau, normal_load=Nl, tau_cmd=tau_cmd)
    for nm, val in vecs.items():
        for i in range(len(val)):
            y[f"{nm}[{i + 1}]"] = val[i]
    for i in range(3):
        y[f"der(e_int[{i + 1}])"] = de[i]
    return f, y


def unknown_vector(x, u, mode, names, P=XDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                   e_int_max=math.inf, alpha=ALPHA):
    _, y = rhs_outputs_ext(x, u, mode, P, K_p, K_i, lambda2, e_int_max, alpha)
    return np.array([y[n] for n in names])


def jacobian_complex_step(x, u, mode, names, P=XDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                          e_int_max=math.inf, alpha=ALPHA, knowns=None, eps=1e-30):
    """d(unknowns `names`)/d(knowns) (default: every state and input, known_names order) by the
    complex step on rhs_outputs_ext (exact to round-off; slope 0 where a clamp acts)."""
    n = len(alpha)
    allk = known_names(n)
    knowns = allk if knowns is None else knowns
    nx = 9 + 2 * n
    x = np.asarray(x, complex)
    u = np.asarray(u, complex)
    cols = []
    for kn in knowns:
        k = allk.index(kn)
        xx, uu = x.copy(), u.copy()
        if k < nx:
            xx[k] += 1j * eps
        else:
            uu[k - nx] += 1j * eps
        cols.append(np.imag(unknown_vector(xx, uu, mode, names, P, K_p, K_i, lambda2, e_int_max,
                                           alpha)) / eps)
    return np.array(cols).T


_FD8 = (np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280]),
        np.arange(-4, 5))


def jacobian_fd8(x, u, mode, names, P=XDEFAULT, K_p=K_P, K_i=K_I, lambda2=LAMBDA2,
                 e_int_max=math.inf, alpha=ALPHA, step=1e-3):
    """8th-order central differences (a sanity check of the complex step)."""
    n = len(alpha)
    nx = 9 + 2 * n
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    w, offs = _FD8
    cols = []
    for k in range(nx + len(u)):
        base = x[k] if k < nx else u[k - nx]
        hk = step * max(1.0, abs(base))
        acc = 0.0
        for wj, oj in zip(w, offs):
            if wj == 0.0:
                continue
            xx, uu = x.copy(), u.copy()
            if k < nx:
                xx[k] += oj * hk
            else:
                uu[k - nx] += oj * hk
            acc = acc + wj * unknown_vector(xx, uu, mode, names, P, K_p, K_i, lambda2,
                                            e_int_max, alpha)
        cols.append(acc / hk)
    return np.array(cols).T


# ============================================================================ simulation
def initial_state(P: "XParams" = XDEFAULT, alpha=ALPHA, pose0=(0.0, 0.0, 0.0), ts0=None,
                  tx0=None, v0=(0.0, 0.0, 0.0)):
    n = len(alpha)
    ts0 = np.zeros(n) if ts0 is None else np.asarray(ts0, float)
    tx0 = np.zeros(n) if tx0 is None else np.asarray(tx0, float)
    return np.concatenate([pose0, ts0, tx0, v0, np.zeros(3)])


def simulate_ext(x0, t_grid, mode, inputs, P: "XParams" = XDEFAULT, K_p=K_P, K_i=K_I,
                 lambda2=LAMBDA2, e_int_max=math.inf, alpha=ALPHA, rtol=1e-10, atol=1e-12,
                 max_step=2e-3, energy=False, outputs=("tau_applied",)):
    """solve_ivp DOP853 of rhs_outputs_ext with u = inputs(t) (N + 6 values; in mode 1 give the
    effective reference v_ref(t) and a_ref(t)).  With energy, two extra states integrate
    power_drive and power_dissipated.  Returns dict t, x (len(t) x nx), W_drive, W_diss and the
    requested outputs (vectors as arrays) on the grid."""
    from scipy.integrate import solve_ivp

    nx = len(x0)

    def rhs(t, z):
        f, y = rhs_outputs_ext(z[:nx], inputs(t), mode, P, K_p, K_i, lambda2, e_int_max, alpha)
        if energy:
            return np.concatenate([f, [y["power_drive"], y["power_dissipated"]]])
        return f

    z0 = np.concatenate([x0, [0.0, 0.0]]) if energy else np.asarray(x0, float)
    sol = solve_ivp(rhs, (t_grid[0], t_grid[-1]), z0, method="DOP853", t_eval=t_grid, rtol=rtol,
                    atol=atol, max_step=max_step)
    assert sol.success, sol.message
    Z = sol.y.T
    out = dict(t=sol.t, x=Z[:, :nx])
    if energy:
        out["W_drive"], out["W_diss"] = Z[:, nx], Z[:, nx + 1]
    n = len(alpha)
    rows = [rhs_outputs_ext(Z[k, :nx], inputs(sol.t[k]), mode, P, K_p, K_i, lambda2, e_int_max,
                            alpha)[1] for k in range(len(sol.t))]
    for name in outputs:
        if f"{name}[1]" in rows[0]:
            m = sum(1 for i in range(1, n + 4) if f"{name}[{i}]" in rows[0])
            out[name] = np.array([[r[f"{name}[{i}]"] for i in range(1, m + 1)] for r in rows])
        else:
            out[name] = np.array([r[name] for r in rows])
    return out


if __name__ == "__main__":
    import time

    for nn in (3, 4):
        t0 = time.time()
        load(nn, regenerate="--regen" in sys.argv)
        print(f"N = {nn}: derivation/cache load {time.time() - t0:.1f} s")
