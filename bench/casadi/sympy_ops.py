#!/usr/bin/env python3
"""sympy's op count of M_r + h_r after cse(optimizations="basic"), for the bench table.

The model is formed the way a sympy user would, by the same projection as the CasADi script
(c3p-model.md §4–§5): T in sympy, M = hessian(T, q̇), G = (∂(M q̇)/∂q) q̇ − ∂T/∂q, the no-slip
constraints of §2.1 solved for the dependent speeds (the small constraint Jacobian is trigsimp'ed,
nothing else is simplified), S = [I₃; J_ins; J_inx], M_r = SᵀMS, h_r = Sᵀ(M Ṡṗ + G(q, Sṗ)).
The count is sympy.count_ops over the cse replacements and the reduced expressions of the 12
entries of (M_r, h_r).

Usage: sympy_ops.py [--alpha-deg 30,150,270]   prints one JSON line. Takes minutes.
"""
import argparse
import json
import sys
import time

import sympy as sp


def build(alpha_deg):
    n = len(alpha_deg)
    nq = 3 + 2 * n
    q = sp.Matrix(sp.symbols(f"q0:{nq}"))
    qd = sp.Matrix(sp.symbols(f"qd0:{nq}"))
    pd = sp.Matrix(sp.symbols("pd0:3"))
    h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el = sp.symbols(
        "h d r M_p I_p m_w I_wx I_wz m_l I_l e_l", positive=True)
    X, Y, phi = q[0], q[1], q[2]
    alpha = [sp.rad(sp.Rational(a).limit_denominator(10**6)) for a in alpha_deg]

    def vel(v):
        return v.jacobian(q) * qd

    T = Mp * (qd[0] ** 2 + qd[1] ** 2) / 2 + Ip * qd[2] ** 2 / 2
    cons_lat, cons_roll = [], []
    for i in range(n):
        H = sp.Matrix([X + h * sp.cos(phi + alpha[i]), Y + h * sp.sin(phi + alpha[i])])
        beta = phi + q[3 + i]
        w = sp.Matrix([-sp.sin(beta), sp.cos(beta)])
        a = sp.Matrix([sp.cos(beta), sp.sin(beta)])
        vL = vel(H - el * d * w)
        vW = vel(H - d * w)
        Om = qd[2] + qd[3 + i]
        T += (ml * vL.dot(vL) / 2 + Il * Om ** 2 / 2 + mw * vW.dot(vW) / 2 + Iwz * Om ** 2 / 2
              + Iwx * qd[3 + n + i] ** 2 / 2)
        vC = vel(H) + Om * d * a
        cons_lat.append(vC.dot(a))
        cons_roll.append(vC.dot(w) - r * qd[3 + n + i])

    M = sp.hessian(T, qd)
    G = (M * qd).jacobian(q) * qd - sp.Matrix([sp.diff(T, qi) for qi in q])

    cons = sp.Matrix(cons_lat + cons_roll)
    A = cons.jacobian(qd).applyfunc(sp.trigsimp)
    A_p, A_dep = A[:, 0:3], A[:, 3:]
    J_dep = -A_dep.LUsolve(A_p)
    S = sp.eye(3).col_join(J_dep)
    qd_S = S * pd
    Mr = S.T * M * S
    Sdot_pd = qd_S.jacobian(q) * qd_S
    G_S = G.subs(dict(zip(qd, qd_S)), simultaneous=True)
    hr = S.T * (M * Sdot_pd + G_S)
    return list(Mr) + list(hr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--alpha-deg", default="30,150,270")
    args = ap.parse_args()
    alpha_deg = [float(a) for a in args.alpha_deg.split(",")]
    t0 = time.time()
    exprs = build(alpha_deg)
    t1 = time.time()
    repl, reduced = sp.cse(exprs, optimizations="basic")
    t2 = time.time()
    ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in reduced)
    print(json.dumps({"sympy_version": sp.__version__, "alpha_deg": alpha_deg,
                      "sympy_cse_ops": int(ops), "n_replacements": len(repl),
                      "form_s": round(t1 - t0, 1), "cse_s": round(t2 - t1, 1)}))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
