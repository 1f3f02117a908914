"""Independent derivation of the C3P dynamics with sympy.physics.mechanics.

Built from the 3-D geometry only (spec §1 conventions and §4 bodies), without using eqs (2)-(5):

* platform B (yaw phi about N.z), per caster a steering link frame L_i (theta_s_i about B.z; L.x is
  the axle a_i, L.y the rolling direction w_i) and a wheel frame W_i (spin -theta_x_i about L.x,
  so that theta_x_dot > 0 is forward rolling along w_i);
* hip H_i = O_B + h (cos alpha_i B.x + sin alpha_i B.y), wheel centre H_i - d L.y + r N.z, link
  CoM H_i - e_l d L.y; the wheel's contact material point has zero velocity (6 nonholonomic
  constraints: its L.x and L.y components; the z component vanishes identically);
* motor torque -tau_i L.x on the wheel, +tau_i L.x on the link.

Two equation-forming methods:

1. ``KanesMethod`` with u_ind = pdot, u_dep = (theta_s_dot, theta_x_dot) and the 6 velocity
   constraints: a 9x9 linear system for all 9 accelerations.
2. Lagrange: T from the rigid bodies, M = d2T/dqdot2 (9x9), G = (d(M qdot)/dq) qdot - dT/dq,
   and projection with S = [I; A_dep] solved symbolically from the constraints:
   M_r = S^T M S, h_r = S^T (M Sdot pdot + G(q, S pdot)).

The symbolic work takes tens of seconds, so the expressions are compiled (cse + Python source
printer) into a module cached under tests/.cache/, keyed by a hash of this file and the sympy
version.  ``load()`` returns that module, regenerating it when needed.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import pathlib
import sys

import numpy as np

from .params import Params, DEFAULT, ALPHA

CACHE_DIR = pathlib.Path(__file__).resolve().parent.parent / ".cache"
PARAM_NAMES = ("h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l")


def _derive():
    import sympy as sm
    import sympy.physics.mechanics as me

    t = me.dynamicsymbols._t
    qf = me.dynamicsymbols("X Y phi ts1 ts2 ts3 tx1 tx2 tx3")
    uf = me.dynamicsymbols("u1:10")
    par = sm.symbols("h d r M_p I_p m_w I_wx I_wz m_l I_l e_l", positive=True)
    h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el = par
    alpha = sm.symbols("alpha1:4", real=True)
    tau = sm.symbols("tau1:4", real=True)

    X, Y, phi = qf[:3]
    ts = qf[3:6]
    tx = qf[6:9]

    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (phi, N.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    PB = O.locatenew("PB", X * N.x + Y * N.y)
    PB.set_vel(N, PB.pos_from(O).dt(N))

    bodies = [me.RigidBody("platform", PB, B, Mp, (me.outer(B.z, B.z) * Ip, PB))]
    loads = []
    constraints = []
    for i in range(3):
        L = B.orientnew(f"L{i}", "Axis", (ts[i], B.z))
        W = L.orientnew(f"W{i}", "Axis", (-tx[i], L.x))
        H = PB.locatenew(f"H{i}", h * (sm.cos(alpha[i]) * B.x + sm.sin(alpha[i]) * B.y))
        Wc = H.locatenew(f"Wc{i}", -d * L.y + r * N.z)
        Lc = H.locatenew(f"Lc{i}", -el * d * L.y)
        for pnt in (H, Wc, Lc):
            pnt.set_vel(N, pnt.pos_from(O).dt(N))
        link = me.RigidBody(f"link{i}", Lc, L, ml, (me.outer(L.z, L.z) * Il, Lc))
        I_wheel = Iwx * me.outer(L.x, L.x) + Iwz * (me.outer(L.y, L.y) + me.outer(L.z, L.z))
        wheel = me.RigidBody(f"wheel{i}", Wc, W, mw, (I_wheel, Wc))
        bodies += [link, wheel]
        loads += [(W, -tau[i] * L.x), (L, tau[i] * L.x)]
        v_contact = Wc.vel(N) + W.ang_vel_in(N).cross(-r * N.z)
        constraints += [v_contact.dot(L.x), v_contact.dot(L.y)]
        assert sm.simplify(v_contact.dot(N.z)) == 0

    qd = [sm.diff(qq, t) for qq in qf]
    kd = {qd[k]: uf[k] for k in range(9)}
    cons_u = [sm.expand(c.subs(kd)) for c in constraints]

    # --- Kane -------------------------------------------------------------------------------
    kane = me.KanesMethod(
        N,
        q_ind=qf,
        u_ind=uf[:3],
        kd_eqs=[qd[k] - uf[k] for k in range(9)],
        u_dependent=uf[3:],
        velocity_constraints=cons_u,
    )
    kane.kanes_equations(bodies, loads)
    MM = kane.mass_matrix      # 9x9: [k_d; k_dnh]
    FF = kane.forcing          # 9x1
    # --- dependent speeds from the constraints: u_dep = A_dep u_ind -------------------------
    Cmat = sm.Matrix(cons_u).jacobian(uf)
    Cd = Cmat[:, 3:]
    Ci = Cmat[:, :3]
    A_dep = -Cd.LUsolve(Ci)
    A_dep = A_dep.applyfunc(sm.simplify)
    S = sm.eye(3).col_join(A_dep)  # 9x3, q order (u4..6 = ts_dot, u7..9 = tx_dot)
    # --- Lagrange: M, G ---------------------------------------------------------------------
    T = sum(b.kinetic_energy(N) for b in bodies)
    T = sm.expand(T)
    qdv = sm.Matrix(qd)
    M = sm.hessian(T, qd)
    dTdq = sm.Matrix([sm.diff(T, qq) for qq in qf])
    G = (M * qdv).jacobian(qf) * qdv - dTdq
    # --- projection helpers: S, Sdot pdot ---------------------------------------------------
    pdv = sm.Matrix(uf[:3])
    Spd = S * pdv
    Sdot_pd = Spd.jacobian(qf) * Spd

    # plain symbols for printing
    qs = sm.symbols("q0:9")
    us = sm.symbols("u0:9")
    qds = sm.symbols("qd0:9")
    sub = {qd[k]: qds[k] for k in range(9)}
    sub2 = {qf[k]: qs[k] for k in range(9)}
    sub2.update({uf[k]: us[k] for k in range(9)})

    def plain(e):
        return sm.Matrix(e).subs(sub).subs(sub2)

    return dict(
        syms=dict(q=qs, u=us, qd=qds, par=par, alpha=alpha, tau=tau),
        kane_MM=plain(MM),
        kane_F=plain(FF),
        S=plain(S),
        Sdot_pd=plain(Sdot_pd),
        M=plain(M),
        G=plain(G),
        T=plain(sm.Matrix([T])),
        constraints=plain(sm.Matrix(cons_u)),
    )


def _emit_function(name, args, exprs, sm):
    """Python source of def name(args...) -> tuple of floats, with common subexpressions."""
    from sympy.printing.pycode import PythonCodePrinter

    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    flat = []
    for e in exprs:
        flat += list(e)
    repl, red = sm.cse(flat, symbols=sm.numbered_symbols("x_"), optimizations="basic")
    lines = [f"def {name}({', '.join(args)}):"]
    for s, v in repl:
        lines.append(f"    {s} = {printer.doprint(v)}")
    lines.append("    return (")
    for v in red:
        lines.append(f"        {printer.doprint(v)},")
    lines.append("    )")
    return "\n".join(lines) + "\n"


def _generate_source() -> str:
    import sympy as sm

    D = _derive()
    s = D["syms"]
    pre = ["    {} = q".format(", ".join(str(x) for x in s["q"]) + ","),
           ]

    def unpack(names, seq):
        return "    " + ", ".join(str(x) for x in seq) + ", = " + names + "\n"

    def func(name, argspec, exprs):
        # argspec: list of (argname, symbols)
        src = _emit_function(name + "_", [a for a, _ in argspec], exprs, sm)
        head, body = src.split("\n", 1)
        unp = "".join(unpack(a, syms) for a, syms in argspec)
        return head + "\n" + unp + body

    par_all = tuple(s["par"]) + tuple(s["alpha"])
    out = [
        "# generated by tests/reference/dynamics_sympy.py -- do not edit (cache)\n",
        "import math\n\n",
        func("kane", [("q", s["q"]), ("u", s["u"]), ("par", par_all), ("tau", s["tau"])],
             [D["kane_MM"], D["kane_F"]]),
        "\n",
        func("projection", [("q", s["q"]), ("u", s["u"][:3]), ("par", par_all)],
             [D["S"], D["Sdot_pd"]]),
        "\n",
        func("lagrange", [("q", s["q"]), ("qd", s["qd"]), ("par", par_all)],
             [D["M"], D["G"], D["T"]]),
        "\n",
        func("constraints", [("q", s["q"]), ("u", s["u"]), ("par", par_all)],
             [D["constraints"]]),
    ]
    return "".join(out)


def _key() -> str:
    import sympy

    src = pathlib.Path(__file__).read_bytes()
    return hashlib.sha256(src + sympy.__version__.encode()).hexdigest()[:16]


_MOD = None


def load(regenerate: bool = False):
    """The compiled derivation (module with kane_, projection_, lagrange_, constraints_)."""
    global _MOD
    if _MOD is not None and not regenerate:
        return _MOD
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    path = CACHE_DIR / f"dynamics_{_key()}.py"
    if regenerate or not path.exists():
        src = _generate_source()
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(f"c3p_dyn_{_key()}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _MOD = mod
    return mod


def _par(P: Params):
    return tuple(getattr(P, n) for n in PARAM_NAMES) + tuple(ALPHA)


def _q(X, Y, phi, ts, tx):
    return (X, Y, phi, *ts, *tx)


def speeds(phi, ts, pdot, P: Params = DEFAULT, X=0.0, Y=0.0, tx=(0.0, 0.0, 0.0)):
    """(S (9x3), Sdot pdot (9)) from the symbolic constraint solution."""
    m = load()
    out = m.projection_(_q(X, Y, phi, ts, tx), tuple(pdot), _par(P))
    S = np.array(out[:27]).reshape(9, 3)
    return S, np.array(out[27:36])


def kane_accelerations(phi, ts, pdot, tau, P: Params = DEFAULT, X=0.0, Y=0.0, tx=(0.0, 0.0, 0.0)):
    """All 9 accelerations (q order) from Kane's equations with the 6 nonholonomic constraints."""
    m = load()
    S, _ = speeds(phi, ts, pdot, P, X, Y, tx)
    u = S @ np.asarray(pdot, float)
    out = m.kane_(_q(X, Y, phi, ts, tx), tuple(u), _par(P), tuple(tau))
    MM = np.array(out[:81]).reshape(9, 9)
    F = np.array(out[81:90])
    return np.linalg.solve(MM, F)


def lagrange_M_G_T(phi, ts, qdot, P: Params = DEFAULT, X=0.0, Y=0.0, tx=(0.0, 0.0, 0.0)):
    m = load()
    out = m.lagrange_(_q(X, Y, phi, ts, tx), tuple(qdot), _par(P))
    return np.array(out[:81]).reshape(9, 9), np.array(out[81:90]), float(out[90])


def projected(phi, ts, pdot, P: Params = DEFAULT, X=0.0, Y=0.0, tx=(0.0, 0.0, 0.0)):
    """(M_r, h_r) by Lagrange + projection: S^T M S, S^T (M Sdot pdot + G(q, S pdot))."""
    pdot = np.asarray(pdot, float)
    S, Sdpd = speeds(phi, ts, pdot, P, X, Y, tx)
    M, G, _ = lagrange_M_G_T(phi, ts, S @ pdot, P, X, Y, tx)
    return S.T @ M @ S, S.T @ (M @ Sdpd + G)


def constraint_residual(phi, ts, qdot, P: Params = DEFAULT, X=0.0, Y=0.0, tx=(0.0, 0.0, 0.0)):
    m = load()
    return np.array(m.constraints_(_q(X, Y, phi, ts, tx), tuple(qdot), _par(P)))


if __name__ == "__main__":
    import time

    t0 = time.time()
    load(regenerate="--regen" in sys.argv)
    print(f"derivation/cache load: {time.time() - t0:.1f} s")
