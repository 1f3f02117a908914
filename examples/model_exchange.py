#!/usr/bin/env python3
"""The same scenario through C3P.fmu twice, with fmpy: as Model Exchange (fmpy's CVode
integrates the FMU's derivatives) and as Co-Simulation (the FMU's own integrator), timed side
by side, with the difference plotted.

    python examples/model_exchange.py                   # fig9p, 8 s -> examples/out/model_exchange_fig9p.{png,csv}
    python examples/model_exchange.py --scenario fig7 --rel-tol 1e-10
    python examples/model_exchange.py --smoke           # 1.5 s (CI)

Both runs get the same parameters (mode 1, K_p, K_i, theta_s_0) and the same inputs through
fmpy's `input=` table.  In ME the importer supplies v_ref(t) itself (fmu-interface.md, "Model
Exchange": no extrapolation inside the FMU), so a ramp is a linear v_ref column with a_ref as
the feed-forward; the table has a repeated time where a_ref jumps (fmpy treats that as a time
event).  Tolerances: --rel-tol for both (CVode: atol = rel_tol x nominal = rel_tol; the FMU's
rel_tol / abs_tol = rel_tol / (rel_tol / 100)).  Wall time is the best of --repeat runs of
fmpy.simulate_fmu on the extracted FMU (instantiate, initialise, simulate, terminate).
"""
from __future__ import annotations

import argparse
import pathlib
import shutil
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent
from c3p_fmu import DEG, SCENARIOS, alignment_times, fmt  # noqa: E402

OUTPUTS = ["X", "Y", "phi"] + [f"v[{k}]" for k in (1, 2, 3)] + [f"theta_s[{i}]" for i in (1, 2, 3)] \
    + [f"tau_applied[{i}]" for i in (1, 2, 3)]


def input_table(sc, t_end: float) -> np.ndarray:
    """fmpy input signals (structured array) for the scenario's reference segments."""
    names = [f"v_ref[{k}]" for k in (1, 2, 3)] + [f"a_ref[{k}]" for k in (1, 2, 3)] \
        + [f"tau[{k}]" for k in (1, 2, 3)]                  # unused in mode 1, held at 0
    segs = sorted(sc.segments, key=lambda g: g.t_start)
    rows = []
    for j, g in enumerate(segs):
        t1 = segs[j + 1].t_start if j + 1 < len(segs) else t_end
        v0, a = np.asarray(g.v_ref, float), np.asarray(g.a_ref, float)
        rows.append((g.t_start, *v0, *a, 0.0, 0.0, 0.0))
        rows.append((t1, *(v0 + a * (t1 - g.t_start)), *a, 0.0, 0.0, 0.0))
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])


def simulate(unzipdir, md, sc, t_end, dt, rel_tol, fmi_type, repeat):
    from fmpy import simulate_fmu
    start = {"mode": 1, "K_p": sc.k_p, "K_i": sc.k_i, **sc.params}
    start.update({f"theta_s_0[{i + 1}]": sc.theta_s0_deg[i] * DEG for i in range(len(sc.theta_s0_deg))})
    kw = {}
    if fmi_type == "CoSimulation":
        start.update({"rel_tol": rel_tol, "abs_tol": rel_tol / 100.0})
    else:
        kw = {"solver": "CVode", "relative_tolerance": rel_tol}
    best, res = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate_fmu(unzipdir, model_description=md, fmi_type=fmi_type, stop_time=t_end,
                           output_interval=dt, start_values=start, input=input_table(sc, t_end),
                           output=OUTPUTS, validate=False, **kw)
        best = min(best, time.perf_counter() - t0)
    return res, best


def on_grid(res, t):
    """The result's outputs interpolated onto t (ME results can carry extra event rows)."""
    tr = res["time"]
    if len(tr) == len(t) and np.allclose(tr, t, atol=1e-12):
        return {n: np.asarray(res[n], float) for n in OUTPUTS}
    _, keep = np.unique(tr[::-1], return_index=True)        # last row per time
    keep = len(tr) - 1 - keep
    return {n: np.interp(t, tr[keep], np.asarray(res[n], float)[keep]) for n in OUTPUTS}


def plot(path, sc, t, me, cs, wall_me, wall_cs, rel_tol):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axs = plt.subplots(2, 2, figsize=(13, 8.5))
    axs = axs.ravel()
    for i in range(3):
        axs[0].plot(t, cs[f"theta_s[{i + 1}]"] / DEG, color=colors[i], lw=2.4, label=rf"$\theta_{{s{i + 1}}}$ CS")
        axs[0].plot(t, me[f"theta_s[{i + 1}]"] / DEG, color="k", ls="--", lw=0.9)
    axs[0].set_ylabel("steering angle [deg]")
    axs[0].set_title("(a) steering angles: CS (colour), ME + CVode (black dashed)")
    lab = [r"$\dot X$", r"$\dot Y$", r"$\dot\phi$"]
    for k in range(3):
        axs[1].plot(t, cs[f"v[{k + 1}]"], color=colors[k], lw=3.0 - 0.9 * k, label=lab[k] + " CS")
        axs[1].plot(t, me[f"v[{k + 1}]"], color="k", ls="--", lw=0.9)
    axs[1].set_ylabel("[m/s], [rad/s]")
    axs[1].set_title("(b) platform velocity: CS (colour), ME (black dashed)")
    for i in range(3):
        axs[2].semilogy(t, np.abs(me[f"theta_s[{i + 1}]"] - cs[f"theta_s[{i + 1}]"]) + 1e-18, color=colors[i],
                        label=rf"$|\Delta\theta_{{s{i + 1}}}|$ [rad]")
    for k in range(3):
        axs[2].semilogy(t, np.abs(me[f"v[{k + 1}]"] - cs[f"v[{k + 1}]"]) + 1e-18, color=colors[k], ls=":",
                        label=r"$|\Delta$" + lab[k] + "|")
    axs[2].set_ylim(1e-14, None)
    axs[2].set_title("(c) |ME − CS| (log)")
    for i in range(3):
        axs[3].plot(t, me[f"tau_applied[{i + 1}]"] - cs[f"tau_applied[{i + 1}]"], color=colors[i],
                    label=rf"$\Delta\tau_{i + 1}$")
    axs[3].set_ylabel("ME − CS [N m]")
    axs[3].set_title("(d) torque difference")
    for ax in axs:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"{sc.id} through C3P.fmu: ME + fmpy CVode {wall_me:.3f} s vs CS {wall_cs:.3f} s wall time "
                 f"(rel. tol. {rel_tol:g}, {t[-1]:g} s simulated)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "C3P.fmu"), help="path of C3P.fmu (with ME)")
    ap.add_argument("--out", default=str(HERE / "out"), help="output directory")
    ap.add_argument("--scenario", default="fig9p", help="a scenario of c3p_fmu.SCENARIOS (fig9p)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    ap.add_argument("--dt", type=float, default=0.005, help="output / communication interval [s] (0.005)")
    ap.add_argument("--rel-tol", type=float, default=1e-8, help="relative tolerance of both solvers (1e-8)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per interface, best wall time reported (3)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 1.5 s, one run each")
    args = ap.parse_args(argv)
    if args.scenario not in SCENARIOS:
        ap.error(f"unknown scenario {args.scenario}; known: {list(SCENARIOS)}")
    sc = SCENARIOS[args.scenario]
    t_end = 1.5 if args.smoke else (args.t_end or sc.t_end)
    repeat = 1 if args.smoke else max(1, args.repeat)
    fmu_path = pathlib.Path(args.fmu)
    if not fmu_path.is_file():
        print(f"error: {fmu_path} not found; build it with `cargo xtask fmu` or pass --fmu", file=sys.stderr)
        return 2
    from fmpy import extract, read_model_description
    from tqdm import tqdm
    md = read_model_description(str(fmu_path))
    if md.modelExchange is None:
        print(f"error: {fmu_path} has no <ModelExchange> interface; this example needs the ME build "
              "of C3P.fmu (fmu-interface.md, 'Model Exchange')", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    unzipdir = extract(str(fmu_path))
    try:
        runs = {}
        for fmi_type in tqdm(["ModelExchange", "CoSimulation"], desc=f"{sc.id} ME / CS", unit="interface"):
            runs[fmi_type] = simulate(unzipdir, md, sc, t_end, args.dt, args.rel_tol, fmi_type, repeat)
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    (res_me, wall_me), (res_cs, wall_cs) = runs["ModelExchange"], runs["CoSimulation"]
    t = np.asarray(res_cs["time"], float)
    me, cs = on_grid(res_me, t), on_grid(res_cs, t)

    ts_me = np.stack([me[f"theta_s[{i}]"] for i in (1, 2, 3)], axis=1)
    ts_cs = np.stack([cs[f"theta_s[{i}]"] for i in (1, 2, 3)], axis=1)
    dts = np.max(np.abs(ts_me - ts_cs))
    dv = max(np.max(np.abs(me[f"v[{k}]"] - cs[f"v[{k}]"])) for k in (1, 2, 3))
    dtau = max(np.max(np.abs(me[f"tau_applied[{k}]"] - cs[f"tau_applied[{k}]"])) for k in (1, 2, 3))
    dpos = max(np.max(np.abs(me[n] - cs[n])) for n in ("X", "Y"))
    print(f"{sc.id}: {t_end:g} s, outputs every {args.dt:g} s, rel. tol. {args.rel_tol:g}, best of {repeat}")
    print(f"  wall time  ME + fmpy CVode: {wall_me:.3f} s   CS (FMU's own solver): {wall_cs:.3f} s   "
          f"ratio ME/CS = {wall_me / wall_cs:.2f}")
    print(f"  max |ME - CS|: theta_s {dts:.2e} rad ({dts / DEG:.2e} deg), v {dv:.2e}, X/Y {dpos:.2e} m, tau {dtau:.2e} N m")
    print(f"  aligned within 5 deg [s]: ME {fmt(alignment_times(t, ts_me))}   CS {fmt(alignment_times(t, ts_cs))}")
    print(f"  final theta_s [deg]:      ME {fmt(ts_me[-1] / DEG)}   CS {fmt(ts_cs[-1] / DEG)}")
    print(f"  final v:                  ME {fmt([me[f'v[{k}]'][-1] for k in (1, 2, 3)], '{:.6f}')}   "
          f"CS {fmt([cs[f'v[{k}]'][-1] for k in (1, 2, 3)], '{:.6f}')}")
    stem = f"model_exchange_{sc.id}"
    cols = [t] + [me[n] for n in OUTPUTS] + [cs[n] for n in OUTPUTS]
    hdr = ",".join(["time"] + [f"me_{n}" for n in OUTPUTS] + [f"cs_{n}" for n in OUTPUTS])
    np.savetxt(out / f"{stem}.csv", np.column_stack(cols), delimiter=",", header=hdr, comments="", fmt="%.12g")
    plot(out / f"{stem}.png", sc, t, me, cs, wall_me, wall_cs, args.rel_tol)
    print(f"  -> {out / stem}.png, .csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
