#!/usr/bin/env python3
"""The paper's Fig. 6, 7 and 9 (spec §7 scenarios) through C3P.fmu, with plots and CSVs.

    python examples/paper_scenarios.py                      # all six scenarios -> examples/out/
    python examples/paper_scenarios.py --scenarios fig9p    # one
    python examples/paper_scenarios.py --smoke              # short, two scenarios (CI)

Per scenario it writes <out>/<id>.png (the paper's panels: steering angles, platform velocities
against the reference, accelerations, steering and wheel angular accelerations, torques,
det J_inx, and the path) and <out>/<id>.csv (every output on the 5 ms grid), then prints a
summary table and writes it to <out>/summary.csv.
"""
from __future__ import annotations

import argparse
import csv
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from c3p_fmu import add_io_arguments, fmu_and_out, fmt, DEG, SCENARIOS, C3PFmu, summary, vec  # noqa: E402

REPO = HERE.parent
SMOKE = {"fig6b": 1.5, "fig9p": 1.5}     # scenario -> shortened duration [s]


def write_csv(path: pathlib.Path, res: dict):
    names = list(res)
    data = np.column_stack([res[n] for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")


def plot(path: pathlib.Path, sc, res: dict, summ: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["time"]
    n = vec(res, "theta_s").shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axs = plt.subplots(4, 2, figsize=(13, 13), sharex=False)
    axs = axs.ravel()

    def caster_lines(ax, base, scale=1.0, label="{}"):
        m = vec(res, base) * scale
        for i in range(n):
            ax.plot(t, m[:, i], color=colors[i], label=label.format(i + 1))

    ax = axs[0]
    caster_lines(ax, "theta_s", 1 / DEG, r"$\theta_{{s{}}}$")
    for i, ta in enumerate(summ["align_t"]):
        if ta > 0:
            ax.axvline(ta, color=colors[i], ls=":", lw=1)
    ax.set_ylabel("steering angle [deg]")
    ax.set_title("(a) steering angles (dotted: aligned within 5° for good)")

    ax = axs[1]
    v, vr = vec(res, "v"), vec(res, "v_ref_eff")
    lab = [r"$\dot X$ [m/s]", r"$\dot Y$ [m/s]", r"$\dot\phi$ [rad/s]"]
    for k in range(3):   # decreasing widths, so equal curves (fig9: Xdot = Ydot) stay visible
        ax.plot(t, v[:, k], color=colors[k], label=lab[k], lw=3.0 - 0.9 * k)
        ax.plot(t, vr[:, k], color=colors[k], ls="--", lw=1)
    ax.set_ylabel("velocity (world frame)")
    ax.set_title("(b) platform velocities (dashed: reference)")

    ax = axs[2]
    a = vec(res, "a")
    lab = [r"$\ddot X$ [m/s²]", r"$\ddot Y$ [m/s²]", r"$\ddot\phi$ [rad/s²]"]
    for k in range(3):
        ax.plot(t, a[:, k], color=colors[k], label=lab[k], lw=3.0 - 0.9 * k)
    ax.set_ylabel("acceleration")
    ax.set_title("(c) platform accelerations")

    ax = axs[3]
    caster_lines(ax, "theta_s_ddot", 1.0, r"$\ddot\theta_{{s{}}}$")
    ax.set_ylabel("[rad/s²]")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_title("(d) steering angular accelerations (symlog)")

    ax = axs[4]
    caster_lines(ax, "theta_x_ddot", 1.0, r"$\ddot\theta_{{x{}}}$")
    ax.set_ylabel("[rad/s²]")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_title("(e) wheel angular accelerations (symlog)")

    ax = axs[5]
    caster_lines(ax, "tau_applied", 1.0, r"$\tau_{}$")
    ax.set_ylabel("wheel torque [N m]")
    ax.set_title(f"(f) wheel torques (peak |τ| = {summ['tau_peak']:.3g} N m)")

    ax = axs[6]
    ax.plot(t, res["det_J_inx"], color="k")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_yscale("symlog", linthresh=1.0)
    # For N != 3 casters the FMU reports sqrt(det(J_inx^T J_inx)), also 0 exactly when singular.
    what = r"det $J_{in_x}$" if n == 3 else r"$\sqrt{\det J_{in_x}^T J_{in_x}}$"
    ax.set_ylabel(what + " [1/m²]")
    ax.set_title(f"(g) {what} (symlog; 0 = singular; final {summ['det_final']:.2g})")

    for ax in axs[:7]:
        # A curve that is zero up to round-off (fig9: no steering motion) would otherwise be
        # auto-scaled to 1e-14: show it on a unit range and say so.
        ys = [np.max(np.abs(l.get_ydata())) for l in ax.get_lines() if len(l.get_ydata()) > 2]
        if ys and max(ys) < 1e-9:
            ax.set_ylim(-1.0, 1.0)
            ax.text(0.5, 0.85, f"zero up to round-off (max |y| = {max(ys):.1e})", ha="center",
                    transform=ax.transAxes, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")

    ax = axs[7]
    ax.plot(res["X"], res["Y"], color="k")
    ax.plot(res["X"][0], res["Y"][0], "go", label="start")
    ax.plot(res["X"][-1], res["Y"][-1], "rs", label="end")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("(h) path of the platform centre")

    fig.suptitle(f"{sc.id}: {sc.title}  (C3P.fmu, mode 1, t = 0..{t[-1]:g} s)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=90)
    plt.close(fig)




def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_io_arguments(ap, REPO, HERE)
    ap.add_argument("--scenarios", default=None,
                    help="comma-separated ids (default: all of " + ",".join(SCENARIOS) + ")")
    ap.add_argument("--smoke", action="store_true",
                    help="CI mode: " + ", ".join(f"{k} for {v} s" for k, v in SMOKE.items()))
    ap.add_argument("--dt", type=float, default=0.005, help="communication step [s] (default 0.005)")
    ap.add_argument("--rel-tol", type=float, default=1e-10, help="FMU parameter rel_tol (default 1e-10)")
    ap.add_argument("--abs-tol", type=float, default=1e-12, help="FMU parameter abs_tol (default 1e-12)")
    ap.add_argument("--no-plots", action="store_true", help="CSV and table only")
    args = ap.parse_args(argv)

    if args.scenarios:
        ids = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    else:
        ids = list(SMOKE) if args.smoke else list(SCENARIOS)
    unknown = [i for i in ids if i not in SCENARIOS]
    if unknown:
        ap.error(f"unknown scenario(s) {unknown}; known: {list(SCENARIOS)}")
    fmu_path, out = fmu_and_out(args)
    if fmu_path is None:
        return 2

    rows = []
    with C3PFmu(str(fmu_path)) as f:
        for sid in ids:
            sc = SCENARIOS[sid]
            t_end = SMOKE.get(sid, 1.0) if args.smoke else sc.t_end
            t0 = time.perf_counter()
            res = f.run(sc, dt=args.dt, t_end=t_end, rel_tol=args.rel_tol, abs_tol=args.abs_tol)
            wall = time.perf_counter() - t0
            s = summary(sc, res)
            s["wall_s"] = wall
            rows.append(s)
            write_csv(out / f"{sid}.csv", res)
            if not args.no_plots:
                plot(out / f"{sid}.png", sc, res, s)
            print(f"{sid}: {t_end:g} s simulated in {wall:.3f} s -> {out / sid}.csv"
                  + ("" if args.no_plots else ", .png"), flush=True)

    print()
    hdr = f"{'id':7} {'T':>5} {'aligned at (5 deg) [s]':>24} {'final theta_s [deg]':>30} " \
          f"{'peak|tau| [N m] @t':>19} {'|v_err(T)|':>10} {'det J(T)':>10}"
    print(hdr)
    print("-" * len(hdr))
    for s in rows:
        al = fmt(s["align_t"], "{:.3f}")
        fin = fmt(s["theta_s_final_deg"], "{:.3f}")
        print(f"{s['id']:7} {s['t_end']:5.1f} {al:>24} {fin:>30} "
              f"{s['tau_peak']:8.4f} @{s['t_tau_peak']:6.3f}  {s['v_err_final']:10.2e} {s['det_final']:10.3g}")
    with open(out / "summary.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        n = len(rows[0]["align_t"])
        w.writerow(["id", "t_end"] + [f"align_t[{i+1}]" for i in range(n)]
                   + [f"theta_s_final_deg[{i+1}]" for i in range(n)]
                   + ["tau_peak", "t_tau_peak", "v_err_final", "det_J_inx_final", "X", "Y", "phi", "wall_s"])
        for s in rows:
            w.writerow([s["id"], s["t_end"]] + s["align_t"] + s["theta_s_final_deg"]
                       + [s["tau_peak"], s["t_tau_peak"], s["v_err_final"], s["det_final"]]
                       + s["pose_final"] + [s["wall_s"]])
    return 0


if __name__ == "__main__":
    sys.exit(main())
