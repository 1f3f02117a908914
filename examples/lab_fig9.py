#!/usr/bin/env python3
"""Which steering friction and loop make fig9p flip when [P]'s lab robot flips?

[P] §5 (Fig. 9, the real prototype): from theta_s = 135° (all three) with the step
v_ref = (0.5, 0.5, 0), theta_s2 and theta_s3 flip "after 2 seconds" in opposite directions and
theta_s1 "after the fourth second".  The ideal model (spec §7, fig9p) flips at 0.5 s and 0.76 s.
This script fits the real-robot parameters of c3p-model.md §10 to those three times, every run
through C3P.fmu (mode 1) with fmpy, and then asks how unique the answer is.

    python examples/lab_fig9.py                        # fit + uniqueness checks -> examples/out/lab_fig9*.png
    python examples/lab_fig9.py --out examples/figures # regenerate the committed figures
    python examples/lab_fig9.py --quick                # 2 iterations, coarse scans (CI; also --smoke)

Flip time (the definition used throughout): the first time at which a caster's steering angle
has turned by pi/2 from its start, |theta_s,i(t) - theta_s,i(0)| = 90° (half-way through its
180° flip; linear interpolation between the samples).  spec §7 gives no definition; its fig9p
range "0.5-0.67 s" spans this half-way time (0.49 s) and the 5°-alignment time (0.665 s).
The time of the fastest steering rate is printed beside it.  A caster that has not turned 90°
by the end (8 s) gets t_end·90°/max|Δtheta_s| (>= t_end, continuous at the boundary), so the fit
still sees a slope.

Fitted: K_p, K_i (PI velocity loop, all three axes) and f_s (steering Coulomb friction), in
log coordinates, scipy.optimize.least_squares (trf, 2-point Jacobian).  Residuals: the three flip
times minus (4, 2, 2) s, plus a weak prior 0.05 s · ln(4 K_i / K_p²) towards a critically damped
loop (the rule of the defaults 4/4): t2 = t3 by the symmetry of fig9p's ±0.5° start, so three
flip times carry two numbers and without a prior K_p and K_i form a valley (shown below).
Two stages, because t1(f_s) has a cliff with a plateau behind it: (K_p, K_i) to t2, t3 first,
then all three.  b_s, k_ax, omega_c and tau_max stay at their defaults in the fit; the
uniqueness part refits along the K_i valley, fits another mechanism (PI 4/4 with a torque
limit tau_max) and varies b_s, k_ax, omega_c and the start perturbation one at a time.
Everything else is fig9p: theta_s0 = (135, 135.5, 134.5)°, DLS lambda2 = 1e-2, 8 s, FMU
rel_tol 1e-8 on a 10 ms grid for the fit, 1 ms for the plotted runs.  About 250 runs, ~20 s.
Writes <out>/lab_fig9.png, lab_fig9_uniqueness.png and lab_fig9_runs.csv (every fit run).
"""
from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent
from c3p_fmu import add_io_arguments, fmu_and_out, fmt, DEG, SCENARIOS, C3PFmu, vec  # noqa: E402

TARGET = np.array([4.0, 2.0, 2.0])      # [P] §5: theta_s1 after the 4th second, theta_s2,3 after 2 s
T_END = 8.0                             # fig9p's duration [s]
DT_FIT = 0.01                           # communication grid of the fit runs [s]
PRIOR_W = 0.05                          # [s] per unit of ln(4 K_i / K_p^2)
UNITS = {"K_p": "1/s", "K_i": "1/s²", "f_s": "N m", "b_s": "N m s/rad", "k_ax": "N m s/rad",
         "omega_c": "rad/s", "tau_max": "N m"}
IDEAL = {"K_p": 4.0, "K_i": 4.0}        # fig9p as in spec §7 (every §10 parameter at its default)
START = {"K_p": 4.0, "K_i": 4.0, "f_s": 0.05}
EXTRA_OUT = ("power_drive", "power_dissipated", "normal_load[1]", "normal_load[2]", "normal_load[3]")


def flip_times(t: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Per caster: first time |theta_s(t) - theta_s(0)| = pi/2 (see the module docstring)."""
    out = []
    for i in range(ts.shape[1]):
        dev = np.abs(ts[:, i] - ts[0, i])
        k = np.nonzero(dev >= math.pi / 2)[0]
        if k.size == 0:
            out.append(min(2 * t[-1], t[-1] * (math.pi / 2) / max(dev.max(), 1e-9)))
            continue
        k = int(k[0])
        out.append(float(t[k - 1] + (math.pi / 2 - dev[k - 1]) / (dev[k] - dev[k - 1]) * (t[k] - t[k - 1])))
    return np.array(out)


def rate_peak_times(res: dict) -> np.ndarray:
    """Per caster: the time of the fastest steering rate |theta_s_dot|."""
    return res["time"][np.argmax(np.abs(vec(res, "theta_s_dot")), axis=0)]


def pstr(p: dict) -> str:
    return ", ".join(f"{k} = {v:.4g} {UNITS.get(k, '')}".rstrip() for k, v in p.items())


class Lab:
    """fig9p through C3P.fmu with a parameter set; counts and caches the runs."""

    def __init__(self, fmu_path: str, delta_deg: float = 0.5):
        self.fmu = C3PFmu(fmu_path)
        self.fmu.out_names += [n for n in EXTRA_OUT if n in self.fmu.vr]
        self.base = SCENARIOS["fig9p"].with_(theta_s0_deg=(135.0, 135.0 + delta_deg, 135.0 - delta_deg))
        self.n_runs = 0
        self.cache: dict = {}
        self.log: list = []          # one row per fit run: parameters, flip times, rms error

    def close(self):
        self.fmu.close()

    def run(self, p: dict, dt: float = DT_FIT, t_end: float = T_END, delta_deg: float | None = None) -> dict:
        p = dict(p)
        kp, ki = p.pop("K_p", 4.0), p.pop("K_i", 4.0)
        sc = self.base.with_(k_p=kp, k_i=ki, params=p)
        if delta_deg is not None:
            sc = sc.with_(theta_s0_deg=(135.0, 135.0 + delta_deg, 135.0 - delta_deg))
        self.n_runs += 1
        return self.fmu.run(sc, dt=dt, t_end=t_end, rel_tol=1e-8, abs_tol=1e-10)

    def flips(self, p: dict) -> np.ndarray:
        key = tuple(sorted((k, round(v, 12)) for k, v in p.items()))
        if key not in self.cache:
            try:
                res = self.run(p)
                tf = flip_times(res["time"], vec(res, "theta_s"))
            except Exception as e:       # a discarded/refused run: a bad point, not a crash
                print(f"    run failed at {pstr(p)}: {type(e).__name__}: {e}", flush=True)
                tf = np.full(3, 2 * T_END)
            self.cache[key] = tf
            self.log.append({**p, **{f"t_flip[{i + 1}]": x for i, x in enumerate(tf)},
                             "rms_err": rms(tf)})
        return self.cache[key]


def rms(tf: np.ndarray) -> float:
    """rms of the flip-time errors against [P] [s] (the prior is not in it)."""
    return float(np.sqrt(np.mean((tf - TARGET) ** 2)))


def fit(lab: Lab, names: list, start: dict, fixed: dict, prior: bool, max_iter: int | None,
        label: str, x_scale: float = 0.1, casters=(0, 1, 2)):
    """least_squares over ln(names); returns (parameters, flip times, scipy result)."""
    from scipy.optimize import least_squares

    p0 = np.array([start[n] for n in names], float)

    def params(u):            # u = ln(p / p_start): 0 at the start, so trf's first trust region is x_scale
        return {**fixed, **{n: float(v) for n, v in zip(names, p0 * np.exp(u))}}

    def residuals(u):
        p = params(u)
        r = list((lab.flips(p) - TARGET)[list(casters)])
        if prior:
            r.append(PRIOR_W * math.log(4 * p["K_i"] / p["K_p"] ** 2))
        return np.array(r)

    it = [0]
    t0 = time.perf_counter()

    def callback(intermediate_result):
        it[0] += 1
        p = params(intermediate_result.x)
        tf = lab.flips(p)
        print(f"  {label} iter {it[0]:2d}: {pstr({n: p[n] for n in names})} | flips {fmt(tf)} s | "
              f"rms err {rms(tf):.4f} s, cost {intermediate_result.cost:.3e} | "
              f"{lab.n_runs} runs, {time.perf_counter() - t0:.1f} s", flush=True)
        if max_iter is not None and it[0] >= max_iter:
            raise StopIteration

    u0 = np.zeros(len(names))
    tf0 = lab.flips(params(u0))
    print(f"  {label} start  : {pstr({n: start[n] for n in names})} | flips {fmt(tf0)} s | rms err {rms(tf0):.4f} s",
          flush=True)
    # No bounds (ln p keeps p > 0; bounds would also rescale trf's steps by the distance to them).
    # x_scale: a first trust region of 0.1 in ln p, so that an early step does not jump over the
    # cliff of t1(f_s) onto its plateau (a local minimum; see the README).
    r = least_squares(residuals, u0, method="trf", diff_step=0.01, x_scale=x_scale,
                      xtol=1e-4, ftol=1e-6, max_nfev=60, callback=callback)
    p = params(r.x)
    return p, lab.flips(p), r


def summary_run(lab: Lab, p: dict, dt: float) -> dict:
    res = lab.run(p, dt=dt)
    t = res["time"]
    tau = vec(res, "tau_applied")
    pd = res.get("power_dissipated", np.zeros_like(t))
    v = vec(res, "v")
    k2 = int(round(2.0 / dt))
    return {"res": res, "flip": flip_times(t, vec(res, "theta_s")), "rate_peak": rate_peak_times(res),
            "tau_peak": np.max(np.abs(tau), axis=0), "t_tau_peak": float(t[np.argmax(np.max(np.abs(tau), axis=1))]),
            "E_diss": float(np.sum(0.5 * (pd[1:] + pd[:-1]) * np.diff(t))),
            "P_diss_peak": float(np.max(pd)), "speed_2s": float(np.hypot(v[k2, 0], v[k2, 1])),
            "speed_end": float(np.hypot(v[-1, 0], v[-1, 1])), "theta_end": vec(res, "theta_s")[-1] / DEG,
            "dist_flip": [float(np.interp(tf, t, np.hypot(res["X"], res["Y"])))
                          for tf in flip_times(t, vec(res, "theta_s"))],
            "N": [float(res[f"normal_load[{i}]"][0]) for i in (1, 2, 3)] if "normal_load[1]" in res else None}


def plot_main(path, runs: dict, fitted: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axs = plt.subplots(3, 2, figsize=(13, 12.5))
    axs = axs.ravel()
    ideal, fit_, fric = runs["ideal"], runs["fitted"], runs["friction_ideal_loop"]

    ax = axs[0]
    for i in range(3):
        for s, ls, lw, name in ((ideal, "--", 1.0, "ideal"), (fit_, "-", 2.0, "fitted")):
            t = s["res"]["time"]
            ax.plot(t, vec(s["res"], "theta_s")[:, i] / DEG, color=colors[i], ls=ls, lw=lw,
                    label=fr"$\theta_{{s{i + 1}}}$ {name}")
            tf = s["flip"][i]
            ax.plot(tf, np.interp(tf, t, vec(s["res"], "theta_s")[:, i] / DEG), "o", color=colors[i],
                    mfc="w" if name == "ideal" else colors[i], ms=6)
    for tp, txt in ((2.0, "[P]: θs2, θs3 flip ≈2 s"), (4.0, "[P]: θs1 flips ≈4 s")):
        ax.axvline(tp, color="k", ls=":", lw=1.2)
        ax.text(tp + 0.05, 250, txt, fontsize=8, rotation=90, va="center")
    ax.axhspan(45, 225, color="0.93", zorder=0)
    ax.set_ylabel("steering angle [deg]")
    ax.set_title("(a) θs: ideal fig9p (dashed), fitted (solid); dots: flip (90° turned)", fontsize=10)
    ax.legend(fontsize=7, ncol=3, loc="lower left")

    ax = axs[1]
    for s, ls, lw, name in ((ideal, "--", 1.0, "ideal PI 4/4"), (fit_, "-", 2.0, "fitted loop")):
        v = vec(s["res"], "v")
        ax.plot(s["res"]["time"], np.hypot(v[:, 0], v[:, 1]), color="k", ls=ls, lw=lw, label=f"speed, {name}")
        ax.plot(s["res"]["time"], v[:, 2], color=colors[3], ls=ls, lw=lw, label=fr"$\dot\phi$ [rad/s], {name}")
    ax.axhline(math.hypot(0.5, 0.5), color="0.5", lw=0.8, label="reference speed 0.707 m/s")
    ax.set_ylabel("[m/s], [rad/s]")
    ax.set_title(f"(b) speed |(Ẋ, Ẏ)|: the fitted loop (K_p = {fitted['K_p']:.3g} 1/s, "
                 f"K_i = {fitted['K_i']:.3g} 1/s²) is slow", fontsize=10)
    ax.legend(fontsize=8)

    ymax = 1.05 * max(np.max(np.abs(vec(s["res"], "tau_applied"))) for s in (ideal, fit_, fric))
    for ax, s, title in ((axs[2], ideal, "(c) wheel torques, ideal fig9p (no friction, PI 4/4)"),
                         (axs[3], fit_, f"(d) wheel torques, fitted (f_s = {fitted['f_s']:.3g} N m, slow loop)"),
                         (axs[4], fric, f"(e) wheel torques, fitted friction with the ideal loop PI 4/4")):
        tau = vec(s["res"], "tau_applied")
        for i in range(3):
            ax.plot(s["res"]["time"], tau[:, i], color=colors[i], lw=1.2,
                    label=fr"$\tau_{i + 1}$ (peak |τ| {s['tau_peak'][i]:.2f} N m)")
        ax.set_ylim(-ymax, ymax)
        ax.set_ylabel("tau_applied [N m]")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8, loc="upper right")

    ax = axs[5]
    for s, c, name in ((fit_, "C3", "fitted"), (fric, "C4", "fitted friction, PI 4/4")):
        ax.plot(s["res"]["time"], s["res"]["power_dissipated"], color=c, lw=1.5,
                label=f"power_dissipated, {name} ({s['E_diss']:.2f} J)")
        ax.plot(s["res"]["time"], s["res"]["power_drive"], color=c, lw=0.8, ls="--", label=f"power_drive, {name}")
    ax.plot(ideal["res"]["time"], ideal["res"]["power_drive"], color="k", lw=0.8, ls=":",
            label="power_drive, ideal (dissipated = 0)")
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_ylabel("[W] (symlog)")
    ax.set_title("(f) dissipated (solid) and drive (dashed) power")
    ax.legend(fontsize=7)

    for ax in axs:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    fig.suptitle("C3P.fmu, fig9p (θs0 = 135, 135.5, 134.5°; v_ref = (0.5, 0.5, 0) m/s) fitted to [P] Fig. 9 "
                 f"(flip times 4, 2, 2 s): {pstr(fitted)}", fontsize=10.5)
    fig.tight_layout(rect=(0, 0, 1, 0.975))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_uniqueness(path, scans: dict, lab: Lab, fitted: dict, valley: list, alt):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401  (NullFormatter)

    fig, axs = plt.subplots(1, 3, figsize=(18, 5.6))
    ax = axs[0]
    for name, (fac, errs, _) in scans.items():
        ax.plot(fac, errs, "o-", label=f"{name} × factor (others at the fit)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks([0.25, 0.5, 1, 2, 4], ["0.25", "0.5", "1", "2", "4"])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("factor on the fitted value")
    ax.set_ylabel("rms flip-time error vs [P] [s]")
    ax.set_title("(a) 1-D scans through the fit")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)

    ax = axs[1]
    fac, _, tfs = scans["f_s"]
    fs = np.array(fac) * fitted["f_s"]
    for i, m in enumerate("o^v"):
        ax.plot(fs, [x[i] for x in tfs], m + "-", label=f"t{i + 1} (flip of θs{i + 1})")
    ax.axhspan(4.0, 5.0, color="0.9", zorder=0, label="[P]: θs1 'after the fourth second'")
    ax.axhline(2.0, color="k", ls=":", lw=1)
    ax.axvline(fitted["f_s"], color="r", lw=1, label="fit")
    ax.set_xscale("log")
    ax.set_xlabel("f_s [N m] (K_p, K_i at the fit)")
    ax.set_ylabel("flip time [s]")
    ax.set_title("(b) flip times along f_s: a cliff, then a plateau")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)

    ax = axs[2]
    rows = sorted([{**fitted, "ki_factor": 1.0, "rms": rms(lab.flips(fitted))}] + valley, key=lambda v: v["ki_factor"])
    x = np.arange(len(rows))
    ax.plot(x, [v["K_p"] / fitted["K_p"] for v in rows], "o-", label="K_p / K_p(fit)")
    ax.plot(x, [v["f_s"] / fitted["f_s"] for v in rows], "s-", label="f_s / f_s(fit)")
    for xi, v in zip(x, rows):
        ax.annotate(f"K_p {v['K_p']:.3g}\nf_s {v['f_s']:.3g}\nrms {v['rms'] * 1e3:.1f} ms", (xi, 1.0), fontsize=8,
                    xytext=(0, -62), textcoords="offset points", ha="center")
    ax.set_xticks(x, [f"K_i = {v['K_i']:.3g}" + (" (fit)" if v["ki_factor"] == 1.0 else f" (×{v['ki_factor']:g})")
                      for v in rows], fontsize=8)
    ax.set_ylim(0.6, 1.25)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_ylabel("refitted value / fitted value")
    t = "(c) the K_i valley: (K_p, f_s) refitted with K_i held"
    if alt is not None:
        t += (f"\nanother mechanism: PI 4/4 with tau_max = {alt['tau_max']:.3g} N m, f_s = {alt['f_s']:.3g} N m"
              f"\nflips {fmt(alt['flip'], '{:.2f}')} s, rms {alt['rms']:.3f} s")
    ax.set_title(t, fontsize=9.5)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_io_arguments(ap, REPO, HERE)
    ap.add_argument("--quick", "--smoke", dest="quick", action="store_true",
                    help="CI mode: 2 fit iterations, 3-point scans, no refits, 5 ms plot grid")
    ap.add_argument("--max-iter", type=int, default=None, help="iterations of the main fit (default: to convergence)")
    ap.add_argument("--dt-plot", type=float, default=None, help="grid of the plotted runs [s] (default 1 ms)")
    args = ap.parse_args(argv)
    fmu_path, out = fmu_and_out(args)
    if fmu_path is None:
        return 2
    quick = args.quick
    max_iter = args.max_iter if args.max_iter is not None else (2 if quick else None)
    dt_plot = args.dt_plot or (0.005 if quick else 0.001)

    t_wall = time.perf_counter()
    lab = Lab(str(fmu_path))
    try:
        print(f"fig9p fitted to [P] Fig. 9: flip times (theta_s1, theta_s2, theta_s3) = {fmt(TARGET, '{:g}')} s; "
              f"flip = |theta_s(t) - theta_s(0)| reaches 90°; runs of {T_END:g} s on a {DT_FIT * 1e3:g} ms grid")
        t_ideal = lab.flips(dict(IDEAL))
        print(f"ideal fig9p (PI 4/4, no friction): flips {fmt(t_ideal)} s, rms err {rms(t_ideal):.3f} s\n")

        # 1. the fit
        # Two stages: t1 has a cliff in f_s (caster 1 stalls above a friction threshold) and a
        # plateau behind it, a local minimum.  Stage 1 brings the loop to t2 = t3 = 2 s (f_s barely
        # moves them); stage 2, all three from there, climbs the cliff from below.
        print("stage 1: (K_p, K_i) to t2, t3 with the weak prior K_i ≈ K_p²/4 (f_s held):")
        loop, _, _ = fit(lab, ["K_p", "K_i"], START, {"f_s": START["f_s"]}, prior=True, max_iter=max_iter,
                         label="stage 1", x_scale=0.3, casters=(1, 2))
        print("stage 2: (K_p, K_i, f_s) to t1, t2, t3 with the prior:")
        fitted, t_fit, r = fit(lab, ["K_p", "K_i", "f_s"], loop, {}, prior=True, max_iter=max_iter, label="stage 2")
        print(f"  -> {r.message.strip()} ({r.nfev} evaluations)")
        J = r.jac[:3]                                 # d t_flip / d ln(K_p, K_i, f_s) [s]
        sv = np.linalg.svd(J, compute_uv=True)
        null = sv[2][-1] * np.sign(sv[2][-1][0])
        cov = np.linalg.pinv(r.jac.T @ r.jac)
        sd = np.sqrt(np.diag(cov))
        corr = cov / np.outer(sd, sd)
        print(f"  sensitivities d t_flip / d ln(K_p, K_i, f_s) [s]:\n"
              + "\n".join(f"    t{i + 1}: {fmt(J[i], '{:+.3f}')}" for i in range(3)))
        print(f"  singular values of the flip-time Jacobian: {fmt(sv[1], '{:.3g}')} s; "
              f"null direction (ln K_p, ln K_i, ln f_s) = {fmt(null, '{:+.3f}')}")
        print(f"  correlations (with the prior): corr(K_p, f_s) = {corr[0, 2]:+.3f}, corr(K_p, K_i) = {corr[0, 1]:+.3f}, "
              f"corr(K_i, f_s) = {corr[1, 2]:+.3f}\n")

        # 2. uniqueness: 1-D scans, refits along the K_i valley, another mechanism, the perturbation
        facs = {"K_p": [0.5, 0.7, 0.85, 1.0, 1.2, 1.4, 2.0], "K_i": [0.25, 0.5, 0.7, 0.85, 1.0, 1.2, 1.4, 2.0, 4.0],
                "f_s": [0.25, 0.5, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 2.5]}
        if quick:
            facs = {"K_p": [0.5, 1.0, 2.0], "f_s": [0.5, 1.0, 2.0]}
        scans = {}
        for name, fac in facs.items():
            tfs = [lab.flips({**fitted, name: fitted[name] * f}) for f in fac]
            scans[name] = (fac, [rms(x) for x in tfs], tfs)
            print(f"scan {name:4}: factor {fmt(fac, '{:g}')}\n"
                  f"           rms err {fmt(scans[name][1], '{:.3f}')} s\n"
                  f"           t1      {fmt([x[0] for x in tfs], '{:.3f}')} s\n"
                  f"           t2      {fmt([x[1] for x in tfs], '{:.3f}')} s")
        valley, alt = [], None
        if not quick:
            print("\nrefits of (K_p, f_s) with K_i held at another value (no prior):")
            for kf in (0.0, 0.25, 4.0):
                fixed = {"K_i": fitted["K_i"] * kf}
                p, tf, _ = fit(lab, ["K_p", "f_s"], fitted, fixed, prior=False, max_iter=None, label=f"K_i x{kf:g}")
                valley.append({**p, "ki_factor": kf, "rms": rms(tf), "flip": tf})
                print(f"  K_i x{kf:g} -> {pstr(p)}: flips {fmt(tf)} s, rms err {rms(tf):.4f} s")
            print("\nanother mechanism: the ideal loop PI 4/4 with a wheel torque limit, fit of (tau_max, f_s):")
            p, tf, _ = fit(lab, ["tau_max", "f_s"], {"tau_max": 0.05, "f_s": 0.01}, dict(IDEAL), prior=False,
                           max_iter=None, label="tau_max")
            alt = {**p, "rms": rms(tf), "flip": tf}
            ra = lab.run(p)
            da = [float(np.interp(x, ra["time"], np.hypot(ra["X"], ra["Y"]))) for x in tf]
            print(f"  -> {pstr(p)}: flips {fmt(tf)} s, rms err {rms(tf):.4f} s, travelled {fmt(da)} m at the flips")
            print("\nthe other §10 parameters, one at a time at the fit:")
            for k, v in (("b_s", 0.01), ("b_s", 0.05), ("k_ax", 0.01), ("k_ax", 0.1), ("omega_c", 0.003),
                         ("omega_c", 0.03)):
                tf = lab.flips({**fitted, k: v})
                print(f"  {k} = {v:g} {UNITS[k]}: flips {fmt(tf)} s, rms err {rms(tf):.3f} s")
            print("\nthe unknown perturbation of the lab start (fig9p: ±0.5°), at the fitted parameters:")
            for dl in (0.05, 5.0):
                res = lab.run(fitted, delta_deg=dl)
                tf = flip_times(res["time"], vec(res, "theta_s"))
                print(f"  delta = {dl:g}°: flips {fmt(tf)} s, rms err {rms(tf):.3f} s")

        # 3. the plotted runs and their torques
        print(f"\nplotted runs on a {dt_plot * 1e3:g} ms grid:")
        runs = {"ideal": summary_run(lab, dict(IDEAL), dt_plot),
                "fitted": summary_run(lab, fitted, dt_plot),
                "friction_ideal_loop": summary_run(lab, {**IDEAL, "f_s": fitted["f_s"]}, dt_plot)}
        for k, s in runs.items():
            print(f"  {k:20}: flips {fmt(s['flip'])} s, fastest steering at {fmt(s['rate_peak'])} s, "
                  f"peak |tau| {fmt(s['tau_peak'])} N m (at {s['t_tau_peak']:.3f} s), "
                  f"E_diss {s['E_diss']:.3f} J, peak P_diss {s['P_diss_peak']:.3f} W, "
                  f"speed {s['speed_2s']:.3f} m/s at 2 s, {s['speed_end']:.3f} m/s at {T_END:g} s, "
                  f"travelled {fmt(s['dist_flip'])} m at the flips, "
                  f"final theta_s {fmt(s['theta_end'], '{:.2f}')} deg")
        png = out / "lab_fig9.png"
        plot_main(png, runs, fitted)
        png2 = out / "lab_fig9_uniqueness.png"
        plot_uniqueness(png2, scans, lab, fitted, valley, alt)
        with open(out / "lab_fig9_runs.csv", "w", newline="") as fh:
            keys = []
            for row in lab.log:
                keys += [k for k in row if k not in keys]
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(lab.log)

        N = runs["fitted"]["N"]
        print("\nfitted values:")
        for k in ("K_p", "K_i", "f_s"):
            print(f"  {k:4} = {fitted[k]:.4g} {UNITS[k]}")
        print(f"  (b_s = 0 N m s/rad, k_ax = 0 N m s/rad, omega_c = 1e-2 rad/s, tau_max: none)")
        if N:
            print(f"  static normal loads {fmt(N, '{:.1f}')} N: f_s / N_i = {fitted['f_s'] / np.mean(N) * 1e3:.2f} mm "
                  f"(friction torque per newton of load)")
        print(f"flip times [s]: [P] {fmt(TARGET, '{:g}')}, ideal {fmt(runs['ideal']['flip'])}, "
              f"fitted {fmt(runs['fitted']['flip'])} (rms err {rms(runs['fitted']['flip']):.4f} s)")
        print(f"peak wheel torque |tau| [N m]: ideal {np.max(runs['ideal']['tau_peak']):.3f}, "
              f"fitted {np.max(runs['fitted']['tau_peak']):.3f}, "
              f"fitted friction with PI 4/4 {np.max(runs['friction_ideal_loop']['tau_peak']):.3f}")
        print(f"{lab.n_runs} FMU runs in {time.perf_counter() - t_wall:.1f} s -> {png}, {png2}, {out / 'lab_fig9_runs.csv'}")
    finally:
        lab.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
