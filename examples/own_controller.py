#!/usr/bin/env python3
"""Your own controller around the plant: C3P.fmu in mode 0 (wheel torques in), a velocity
controller written here in Python, stepped through fmpy's FMU2Slave every 1 ms; compared with
the FMU's built-in loop (mode 1) on the same scenario (fig9p by default).

    python examples/own_controller.py                    # fig9p, 8 s -> examples/out/own_controller_fig9p.{png,csv}
    python examples/own_controller.py --scenario fig7p --dt 0.002
    python examples/own_controller.py --smoke            # 1.5 s (CI)

The controller is the paper's Fig. 4 loop from the published equations (c3p-model.md §2, §5, §6),
coded below in plain numpy so it can be copied and changed:

* sensing: steering angles theta_s, wheel rates theta_x_dot, steering rates theta_s_dot (encoders)
  and the yaw phi (the world-frame loop needs it); platform velocity from the sensed forward
  kinematics (eq. 5), p_dot = A^+ [theta_x_dot; theta_s_dot], A = [J_inx; J_ins];
* PI on the world-frame velocity: pdd_d = a_ref + K_p (v_ref - p_dot) + K_i z, z += e dt;
* damped-least-squares inverse dynamics with the closed-form M_r, h_r (§5):
  tau = (J M_r^-1 J^T + lambda2 I)^-1 J (pdd_d + M_r^-1 h_r),  J = J_inx;
* the torque is held over the 1 ms step (zero-order hold), like a real sampled controller.

The FMU's mode 1 runs the same law continuously inside its integrator, so the two runs differ
by the sampling (1 ms hold, rectangle-rule integrator) only.  The first torque is checked
against the FMU's own controller (same state, same formula).  The model parameters are read
from the FMU's modelDescription (start values), so the controller matches the plant.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent
from c3p_fmu import add_io_arguments, fmu_and_out, fmt, DEG, SCENARIOS, C3PFmu, alignment_times, vec  # noqa: E402


# --------------------------------------------------------------------------------------------
# The controller (copy from here).  q = (phi, theta_s), pdot = (Xdot, Ydot, phidot), world frame.
# --------------------------------------------------------------------------------------------
class Model:
    """Closed-form kinematics and reduced dynamics of c3p-model.md §2 and §5."""

    def __init__(self, p: dict, alpha):
        self.h, self.d, self.r = p["h"], p["d"], p["r"]
        self.alpha = np.asarray(alpha, float)
        self.Mp, self.Ip = p["M_p"], p["I_p"]
        self.k_w = p["m_w"] + p["m_l"] + p["I_wx"] / self.r**2                     # §3
        self.k_a = p["m_l"] * (1 - p["e_l"]) ** 2 + (p["I_l"] + p["I_wz"]) / self.d**2
        self.k_c = p["m_l"] * (1 - p["e_l"]) / self.d

    def hip_lines(self, phi, ts):
        """n_w,i = r J_inx,i and n_a,i (rows), and the trig terms they are made of."""
        beta, ga = phi + ts, self.alpha - ts
        cb, sb, cg, sg = np.cos(beta), np.sin(beta), np.cos(ga), np.sin(ga)
        nw = np.stack([-sb, cb, self.h * cg], axis=1)
        na = np.stack([cb, sb, -self.h * sg], axis=1)
        return nw, na, (cb, sb, cg, sg)

    def jacobians(self, phi, ts):
        """J_inx (eq. 2) and J_ins (eq. 3), world frame."""
        nw, na, _ = self.hip_lines(phi, ts)
        J_ins = -(na + np.array([0.0, 0.0, self.d])) / self.d
        return nw / self.r, J_ins

    def M_h(self, phi, ts, pdot):
        """M_r(q) and h_r(q, pdot) of §5."""
        nw, na, (cb, sb, cg, sg) = self.hip_lines(phi, ts)
        sw, sa = nw @ pdot, na @ pdot
        Om = -sa / self.d                    # leg yaw rates
        tsd = Om - pdot[2]                   # steering rates
        ndw = np.stack([-cb * Om, -sb * Om, self.h * sg * tsd], axis=1)
        nda = np.stack([-sb * Om, cb * Om, self.h * cg * tsd], axis=1)
        M = np.diag([self.Mp, self.Mp, self.Ip]) + self.k_w * nw.T @ nw + self.k_a * na.T @ na
        cw = self.k_w * (ndw @ pdot) - self.k_c * sa**2
        ca = self.k_a * (nda @ pdot) + self.k_c * sw * sa
        return M, nw.T @ cw + na.T @ ca


class VelocityController:
    """PI on (Xdot, Ydot, phidot) + damped-least-squares inverse dynamics, sampled every dt."""

    def __init__(self, model: Model, K_p=4.0, K_i=4.0, lambda2=1e-2):
        self.m, self.K_p, self.K_i, self.lambda2 = model, K_p, K_i, lambda2
        self.z = np.zeros(3)                 # integral of the velocity error

    def sensed_velocity(self, phi, ts, txd, tsd):
        """Eq. (5): least-squares solution of [J_inx; J_ins] pdot = [theta_x_dot; theta_s_dot]."""
        J_inx, J_ins = self.m.jacobians(phi, ts)
        A = np.vstack([J_inx, J_ins])
        return np.linalg.lstsq(A, np.concatenate([txd, tsd]), rcond=None)[0]

    def torque(self, phi, ts, pdot, v_ref, a_ref):
        M, hr = self.m.M_h(phi, ts, pdot)
        J, _ = self.m.jacobians(phi, ts)
        pdd_d = a_ref + self.K_p * (v_ref - pdot) + self.K_i * self.z
        G = J @ np.linalg.solve(M, J.T)
        return np.linalg.solve(G + self.lambda2 * np.eye(len(ts)), J @ (pdd_d + np.linalg.solve(M, hr)))

    def step(self, phi, ts, txd, tsd, v_ref, a_ref, dt):
        """One sample: measure, compute tau, then integrate the error over the coming step."""
        pdot = self.sensed_velocity(phi, ts, txd, tsd)
        tau = self.torque(phi, ts, pdot, v_ref, a_ref)
        self.z += (v_ref - pdot) * dt
        return tau, pdot
# --------------------------------------------------------------------------------------------


def fmu_params(fmu: C3PFmu) -> tuple[dict, list]:
    """The plant's parameters (start values) and hip angles from modelDescription.xml."""
    start = {v.name: v.start for v in fmu.md.modelVariables}
    names = ("h", "d", "r", "M_p", "I_p", "m_w", "I_wx", "I_wz", "m_l", "I_l", "e_l", "lambda2")
    p = {k: float(start[k]) for k in names}
    alpha = [float(start[f"alpha[{i + 1}]"]) for i in range(fmu.n)]
    return p, alpha


def run_own(fmu: C3PFmu, sc, t_end: float, dt: float, rel_tol: float, abs_tol: float,
            progress: bool = True) -> dict:
    """Mode 0: the Python controller closes the loop around the FMU, one FMU2Slave step per sample."""
    from fmpy.fmi2 import FMU2Slave
    from tqdm import tqdm

    p, alpha = fmu_params(fmu)
    ctrl = VelocityController(Model(p, alpha), sc.k_p, sc.k_i, p["lambda2"])
    n = fmu.n
    s = FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.dir,
                  modelIdentifier=fmu.md.coSimulation.modelIdentifier, instanceName="c3p_own")
    s.instantiate()
    s.setupExperiment(startTime=0.0, stopTime=t_end)
    pars = {"mode": 0, "rel_tol": rel_tol, "abs_tol": abs_tol}
    ts0 = list(sc.theta_s0_deg) + [sc.theta_s0_deg[-1]] * (n - len(sc.theta_s0_deg))
    pars.update({f"theta_s_0[{i + 1}]": ts0[i] * DEG for i in range(n)})
    pars.update(sc.params)
    fmu._set(s, pars)
    s.enterInitializationMode()
    s.exitInitializationMode()

    vr = fmu.vr
    vr_phi = [vr["phi"]]
    vr_ts = [vr[f"theta_s[{i + 1}]"] for i in range(n)]
    vr_txd = [vr[f"theta_x_dot[{i + 1}]"] for i in range(n)]
    vr_tsd = [vr[f"theta_s_dot[{i + 1}]"] for i in range(n)]
    vr_tau = [vr[f"tau[{i + 1}]"] for i in range(n)]
    vr_log = [vr[k] for k in ("X", "Y", "phi", "v[1]", "v[2]", "v[3]")] + vr_ts
    segs = sorted(sc.segments, key=lambda g: g.t_start)
    n_steps = int(round(t_end / dt))
    t = np.arange(n_steps + 1) * dt
    log = np.empty((n_steps + 1, 6 + n))
    taus = np.empty((n_steps + 1, n))
    sensed = np.empty((n_steps + 1, 3))
    for k in tqdm(range(n_steps + 1), desc=f"{sc.id} mode 0 + Python PI/DLS", unit="step",
                  mininterval=0.5, disable=not progress):
        tk = k * dt
        seg = [g for g in segs if g.t_start <= tk + 1e-12][-1]
        v_ref = np.asarray(seg.v_ref) + np.asarray(seg.a_ref) * (tk - seg.t_start)
        phi = s.getReal(vr_phi)[0]
        ts = np.array(s.getReal(vr_ts))
        txd = np.array(s.getReal(vr_txd))
        tsd = np.array(s.getReal(vr_tsd))
        tau, pdot = ctrl.step(phi, ts, txd, tsd, v_ref, np.asarray(seg.a_ref, float), dt)
        s.setReal(vr_tau, list(tau))             # direct feedthrough: outputs now use this tau
        log[k] = s.getReal(vr_log)
        taus[k], sensed[k] = tau, pdot
        if k < n_steps:
            s.doStep(currentCommunicationPoint=tk, communicationStepSize=dt)
    s.terminate()
    s.freeInstance()
    out = {"time": t, "X": log[:, 0], "Y": log[:, 1], "phi": log[:, 2]}
    for j in range(3):
        out[f"v[{j + 1}]"] = log[:, 3 + j]
        out[f"v_sensed[{j + 1}]"] = sensed[:, j]
    for i in range(n):
        out[f"theta_s[{i + 1}]"] = log[:, 6 + i]
        out[f"tau_applied[{i + 1}]"] = taus[:, i]
    return out


def halfway_times(t, ts):
    """Per caster: first time theta_s is half-way between its start and final value (nan if it
    moved less than 90 deg)."""
    out = []
    for i in range(ts.shape[1]):
        a0, a1 = ts[0, i], ts[-1, i]
        if abs(a1 - a0) < 90 * DEG:
            out.append(float("nan"))
            continue
        mid = 0.5 * (a0 + a1)
        k = np.nonzero(np.sign(ts[:, i] - mid) == np.sign(a1 - a0))[0][0]
        out.append(float(t[k]))
    return out


def plot(path, sc, own, ref, dt):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = own["time"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axs = plt.subplots(2, 2, figsize=(13, 8.5))
    axs = axs.ravel()
    n = vec(own, "theta_s").shape[1]
    for i in range(n):
        axs[0].plot(t, vec(own, "theta_s")[:, i] / DEG, color=colors[i], lw=2.2, label=rf"$\theta_{{s{i + 1}}}$ own (mode 0)")
        axs[0].plot(ref["time"], vec(ref, "theta_s")[:, i] / DEG, color="k", ls="--", lw=0.9)
    axs[0].set_ylabel("steering angle [deg]")
    axs[0].set_title("(a) steering angles: own controller (colour), FMU mode 1 (black dashed)")
    lab = [r"$\dot X$", r"$\dot Y$", r"$\dot\phi$"]
    for k in range(3):
        axs[1].plot(t, own[f"v[{k + 1}]"], color=colors[k], lw=3.0 - 0.9 * k, label=lab[k] + " own")
        axs[1].plot(ref["time"], ref[f"v[{k + 1}]"], color="k", ls="--", lw=0.9)
    axs[1].set_ylabel("[m/s], [rad/s]")
    axs[1].set_title("(b) platform velocity: own (colour), mode 1 (black dashed)")
    dv = vec(own, "v") - vec(ref, "v")
    for k in range(3):
        axs[2].plot(t, dv[:, k], color=colors[k], label=r"$\Delta$" + lab[k])
    axs[2].set_yscale("symlog", linthresh=1e-6)
    axs[2].set_ylabel("own − mode 1 [m/s], [rad/s]")
    axs[2].set_title(f"(c) velocity difference (symlog), max |Δv| = {np.max(np.abs(dv)):.2e}")
    for i in range(n):
        axs[3].plot(t, own[f"tau_applied[{i + 1}]"], color=colors[i], lw=2.2, label=rf"$\tau_{i + 1}$ own")
        axs[3].plot(ref["time"], ref[f"tau_applied[{i + 1}]"], color="k", ls="--", lw=0.9)
    axs[3].set_ylabel("wheel torque [N m]")
    axs[3].set_title("(d) wheel torques: own (colour, held 1 ms), mode 1 (black dashed)")
    for ax in axs:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"{sc.id}: Python PI + DLS inverse dynamics around C3P.fmu in mode 0 (held {dt * 1e3:g} ms) "
                 "vs the FMU's mode 1", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=90)
    plt.close(fig)




def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_io_arguments(ap, REPO, HERE)
    ap.add_argument("--scenario", default="fig9p", help="a scenario of c3p_fmu.SCENARIOS (fig9p)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    ap.add_argument("--dt", type=float, default=0.001, help="controller sample = communication step [s] (0.001)")
    ap.add_argument("--rel-tol", type=float, default=1e-10, help="FMU rel_tol (1e-10)")
    ap.add_argument("--abs-tol", type=float, default=1e-12, help="FMU abs_tol (1e-12)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 1.5 s")
    args = ap.parse_args(argv)
    if args.scenario not in SCENARIOS:
        ap.error(f"unknown scenario {args.scenario}; known: {list(SCENARIOS)}")
    sc = SCENARIOS[args.scenario]
    t_end = 1.5 if args.smoke else (args.t_end or sc.t_end)
    fmu_path, out = fmu_and_out(args)
    if fmu_path is None:
        return 2

    with C3PFmu(str(fmu_path)) as f:
        t0 = time.perf_counter()
        own = run_own(f, sc, t_end, args.dt, args.rel_tol, args.abs_tol)
        wall_own = time.perf_counter() - t0
        t0 = time.perf_counter()
        ref = f.run(sc, dt=args.dt, t_end=t_end, rel_tol=args.rel_tol, abs_tol=args.abs_tol)
        wall_ref = time.perf_counter() - t0

    t = own["time"]
    assert np.allclose(t, ref["time"])
    dv = vec(own, "v") - vec(ref, "v")
    ts_own, ts_ref = vec(own, "theta_s"), vec(ref, "theta_s")
    tau_own, tau_ref = vec(own, "tau_applied"), vec(ref, "tau_applied")
    k_max = int(np.argmax(np.max(np.abs(dv), axis=1)))
    print(f"{sc.id}: {t_end:g} s, controller sample {args.dt * 1e3:g} ms "
          f"({len(t) - 1} FMU2Slave steps in {wall_own:.2f} s; mode 1 on the same grid in {wall_ref:.2f} s)")
    print(f"  first torque, own vs FMU mode 1 (same state): max |dtau| = {np.max(np.abs(tau_own[0] - tau_ref[0])):.2e} N m "
          f"(tau = {fmt(tau_own[0], '{:.6f}')})")
    print(f"  sensed-velocity error (eq. 5 vs the FMU's v): max {np.max(np.abs(vec(own, 'v_sensed') - vec(own, 'v'))):.2e}")
    print(f"  max |v_own - v_mode1| = {np.max(np.abs(dv)):.3e} at t = {t[k_max]:.3f} s "
          f"(Xdot, Ydot, phidot: {fmt(np.max(np.abs(dv), axis=0), '{:.2e}')})")
    print(f"  max |theta_s own - mode1| = {np.max(np.abs(ts_own - ts_ref)) / DEG:.3f} deg, "
          f"max |tau own - mode1| = {np.max(np.abs(tau_own - tau_ref)):.3f} N m")
    h_own, h_ref = halfway_times(t, ts_own), halfway_times(t, ts_ref)
    a_own, a_ref = alignment_times(t, ts_own), alignment_times(t, ts_ref)
    print(f"  flips, half-way [s]:          own {fmt(h_own)}   mode 1 {fmt(h_ref)}")
    print(f"  aligned within 5 deg [s]:     own {fmt(a_own)}   mode 1 {fmt(a_ref)}")
    print(f"  final theta_s [deg]:          own {fmt(ts_own[-1] / DEG)}   mode 1 {fmt(ts_ref[-1] / DEG)}")
    print(f"  peak |tau| [N m]:             own {np.max(np.abs(tau_own)):.4f}   mode 1 {np.max(np.abs(tau_ref)):.4f}")
    print(f"  final v:                      own {fmt(vec(own, 'v')[-1], '{:.6f}')}   mode 1 {fmt(vec(ref, 'v')[-1], '{:.6f}')}")

    stem = f"own_controller_{sc.id}"
    names = ["time"] + [f"v[{k}]" for k in (1, 2, 3)] + [f"theta_s[{i + 1}]" for i in range(ts_own.shape[1])] \
        + [f"tau_applied[{i + 1}]" for i in range(ts_own.shape[1])]
    cols = [t] + [own[nm] for nm in names[1:]] + [ref[nm] for nm in names[1:]]
    hdr = ",".join(["time"] + [f"own_{nm}" for nm in names[1:]] + [f"mode1_{nm}" for nm in names[1:]])
    np.savetxt(out / f"{stem}.csv", np.column_stack(cols), delimiter=",", header=hdr, comments="", fmt="%.10g")
    plot(out / f"{stem}.png", sc, own, ref, args.dt)
    print(f"  -> {out / stem}.png, .csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
