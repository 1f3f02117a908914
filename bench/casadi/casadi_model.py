#!/usr/bin/env python3
"""CasADi SX model of an N-caster platform (C3P by default), formed independently of modelgen.

This is the way a CasADi user writes the reduced dynamics of c3p-model.md §4–§5 by hand:

* the Lagrangian T(q, q̇) of §4 in SX,
* M = hessian of T with respect to q̇, G = (∂(M q̇)/∂q) q̇ − ∂T/∂q,
* the six no-slip constraints of §2.1, whose Jacobian is solved with SX for the dependent
  speeds, giving J_ins and J_inx (nothing typed in from eqs. (2), (3)),
* S = [I₃; J_ins; J_inx], M_r = SᵀMS, h_r = Sᵀ(M Ṡṗ + G(q, Sṗ)),
* rhs: p̈ = solve(M_r, J_inxᵀτ − h_r), θ̇s = J_ins ṗ, θ̇x = J_inx ṗ.

Two SX functions, same signature as the bench harness expects from the C side:

    c3p_mr_hr(q[NQ], pdot[3], params[11])            -> (Mr[3x3] column-major, hr[3])
    c3p_rhs  (q[NQ], pdot[3], tau[N], params[11])    -> (pdd[3], theta_s_dot[N], theta_x_dot[N])

params = (h, d, r, M_p, I_p, m_w, I_wx, I_wz, m_l, I_l, e_l); the hip angles are constants.

Usage: casadi_model.py --alpha-deg 30,150,270 --out DIR [--no-cse]
writes DIR/c3p_casadi.c and DIR/casadi_info.json (op counts, casadi version) and prints the JSON.
The C file is compiled by the bench with `gcc -O3 -fPIC -shared`.
"""
import argparse
import json
import math
import os
import sys

import casadi as ca

PARAM_NAMES = ["h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l"]


def build(alpha_deg):
    n = len(alpha_deg)
    alpha = [a * math.pi / 180.0 for a in alpha_deg]
    nq = 3 + 2 * n

    q = ca.SX.sym("q", nq)
    qd = ca.SX.sym("qd", nq)
    pd = ca.SX.sym("pdot", 3)
    tau = ca.SX.sym("tau", n)
    par = ca.SX.sym("params", len(PARAM_NAMES))
    h, d, r, Mp, Ip, mw, Iwx, Iwz, ml, Il, el = ca.vertsplit(par)

    X, Y, phi = q[0], q[1], q[2]
    ths = [q[3 + i] for i in range(n)]
    thx_d = [qd[3 + n + i] for i in range(n)]
    phid = qd[2]

    # ---- Lagrangian (spec §4), positions in the world frame N -------------------------------
    T = 0.5 * Mp * (qd[0] ** 2 + qd[1] ** 2) + 0.5 * Ip * phid ** 2
    hips, ws, as_ = [], [], []
    for i in range(n):
        H = ca.vertcat(X + h * ca.cos(phi + alpha[i]), Y + h * ca.sin(phi + alpha[i]))
        beta = phi + ths[i]
        w = ca.vertcat(-ca.sin(beta), ca.cos(beta))
        a = ca.vertcat(ca.cos(beta), ca.sin(beta))
        rL = H - el * d * w
        rW = H - d * w
        vL = ca.jtimes(rL, q, qd)
        vW = ca.jtimes(rW, q, qd)
        Om = phid + qd[3 + i]
        T += (0.5 * ml * ca.dot(vL, vL) + 0.5 * Il * Om ** 2 + 0.5 * mw * ca.dot(vW, vW)
              + 0.5 * Iwz * Om ** 2 + 0.5 * Iwx * thx_d[i] ** 2)
        hips.append(H)
        ws.append(w)
        as_.append(a)

    M, _ = ca.hessian(T, qd)
    G = ca.jtimes(ca.mtimes(M, qd), q, qd) - ca.gradient(T, q)
    G_fun = ca.Function("G", [q, qd, par], [G])

    # ---- no-slip constraints (§2.1), solved for the dependent speeds ------------------------
    cons = []
    for i in range(n):
        vH = ca.jtimes(hips[i], q, qd)
        vC = vH + (phid + qd[3 + i]) * d * as_[i]
        cons.append(ca.dot(vC, as_[i]))                 # lateral: v_C·a = 0
    for i in range(n):
        vH = ca.jtimes(hips[i], q, qd)
        vC = vH + (phid + qd[3 + i]) * d * as_[i]
        cons.append(ca.dot(vC, ws[i]) - r * thx_d[i])   # rolling: v_C·w = r θ̇x
    cons = ca.vertcat(*cons)
    A = ca.jacobian(cons, qd)                     # constant in qd (constraints are linear)
    A_p, A_dep = A[:, 0:3], A[:, 3:]
    J_dep = -ca.solve(A_dep, A_p)                 # [J_ins; J_inx], 2N x 3
    J_ins, J_inx = J_dep[0:n, :], J_dep[n:, :]

    # ---- projection (§5) ----------------------------------------------------------------------
    S = ca.vertcat(ca.SX.eye(3), J_ins, J_inx)    # 9x3 for the C3P
    qd_S = ca.mtimes(S, pd)
    Mr = ca.mtimes([S.T, M, S])
    Sdot_pd = ca.jtimes(qd_S, q, qd_S)            # Σ_k ∂(Sṗ)/∂q_k (Sṗ)_k, ṗ held fixed
    hr = ca.mtimes(S.T, ca.mtimes(M, Sdot_pd) + G_fun(q, qd_S, par))

    pdd = ca.solve(Mr, ca.mtimes(J_inx.T, tau) - hr)
    ths_d = ca.mtimes(J_ins, pd)
    thx_dd = ca.mtimes(J_inx, pd)
    return dict(n=n, nq=nq, q=q, pd=pd, tau=tau, par=par, Mr=Mr, hr=hr, pdd=pdd,
                ths_d=ths_d, thx_d=thx_dd, J_inx=J_inx, J_ins=J_ins)


def algebraic_ops(f):
    """Number of SX instructions that are arithmetic (not input, output or constant loads)."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--alpha-deg", default="30,150,270")
    ap.add_argument("--out", required=True)
    ap.add_argument("--no-cse", action="store_true",
                    help="do not ask CasADi for common-subexpression elimination")
    args = ap.parse_args()
    alpha_deg = [float(a) for a in args.alpha_deg.split(",")]
    m = build(alpha_deg)

    opts = {} if args.no_cse else {"cse": True}
    f_mrhr = ca.Function("c3p_mr_hr", [m["q"], m["pd"], m["par"]], [ca.densify(m["Mr"]), ca.densify(m["hr"])],
                         ["q", "pdot", "params"], ["Mr", "hr"], opts)
    f_rhs = ca.Function("c3p_rhs", [m["q"], m["pd"], m["tau"], m["par"]],
                        [ca.densify(m["pdd"]), ca.densify(m["ths_d"]), ca.densify(m["thx_d"])],
                        ["q", "pdot", "tau", "params"], ["pdd", "theta_s_dot", "theta_x_dot"],
                        opts)
    # Op counts without CasADi's cse too, for the table.
    f_mrhr_plain = ca.Function("p", [m["q"], m["pd"], m["par"]], [m["Mr"], m["hr"]])
    f_rhs_plain = ca.Function("p", [m["q"], m["pd"], m["tau"], m["par"]],
                              [m["pdd"], m["ths_d"], m["thx_d"]])

    os.makedirs(args.out, exist_ok=True)
    cg = ca.CodeGenerator("c3p_casadi.c", {"with_header": False, "casadi_real": "double",
                                           "casadi_int": "long long int"})
    cg.add(f_mrhr)
    cg.add(f_rhs)
    cwd = os.getcwd()
    os.chdir(args.out)
    try:
        cg.generate()
    finally:
        os.chdir(cwd)

    info = {
        "casadi_version": ca.__version__,
        "alpha_deg": alpha_deg,
        "n_casters": m["n"],
        "n_q": m["nq"],
        "cse": not args.no_cse,
        "mr_hr_ops": algebraic_ops(f_mrhr),
        "mr_hr_instructions": f_mrhr.n_instructions(),
        "mr_hr_ops_no_cse": algebraic_ops(f_mrhr_plain),
        "rhs_ops": algebraic_ops(f_rhs),
        "rhs_instructions": f_rhs.n_instructions(),
        "rhs_ops_no_cse": algebraic_ops(f_rhs_plain),
        "mr_hr_work": [f_mrhr.sz_arg(), f_mrhr.sz_res(), f_mrhr.sz_iw(), f_mrhr.sz_w()],
        "rhs_work": [f_rhs.sz_arg(), f_rhs.sz_res(), f_rhs.sz_iw(), f_rhs.sz_w()],
        "c_file": os.path.join(os.path.abspath(args.out), "c3p_casadi.c"),
    }
    with open(os.path.join(args.out, "casadi_info.json"), "w") as fh:
        json.dump(info, fh, indent=1)
    json.dump(info, sys.stdout)
    print()


if __name__ == "__main__":
    main()
