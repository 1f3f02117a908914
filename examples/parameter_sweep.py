#!/usr/bin/env python3
"""Parameter sweep on Dask: a physical parameter or a gain × the initial steering perturbation.

The base case is the paper's Fig. 9 (step v_ref = (0.5, 0.5, 0), PI velocity loop), started
near its unstable (leading) equilibrium: theta_s0 = (135, 135 + delta, 135 - delta) deg.  The
smaller delta, the longer the casters sit on the unstable equilibrium before they flip; the
parameter changes how violently they flip.  Every grid point is one run in a Dask task: of
C3P.fmu through fmpy (--engine fmu, the default), or of the same runtime natively through the
Python package c3p (--engine native: `cargo xtask wheel`, pip install target/wheels/c3p-*.whl;
the same results bit for bit, without FMI calls per step; no FMU needed).

    python examples/parameter_sweep.py                           # K_p x delta, LocalCluster(2)
    python examples/parameter_sweep.py --param e_l --values 0,0.25,0.5,0.75,1
    python examples/parameter_sweep.py --scheduler tcp://host:8786   # a running cluster
    python examples/parameter_sweep.py --smoke                   # 2 x 2 grid, threads (CI)
    python examples/parameter_sweep.py --engine native           # the runs through c3p, no FMU

--param K_p also sets K_i = K_p²/4 (critically damped PI for an ideal inverse, as the
defaults 4/4).  Any other FMU parameter name (e_l, m_w, m_l, lambda2, d, ...) is set as is.
Writes <out>/sweep_<param>.csv and sweep_<param>.png (maps of alignment time and peak torque).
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
REPO = HERE.parent

DEFAULT_VALUES = {"K_p": [1.0, 2.0, 4.0, 8.0], "e_l": [0.0, 0.25, 0.5, 0.75, 1.0],
                  "m_w": [0.25, 0.5, 1.0, 2.0], "lambda2": [1e-4, 1e-3, 1e-2, 1e-1]}
DEFAULT_DELTAS = [0.01, 0.1, 0.5, 2.0, 10.0]   # deg


def run_point(fmu_path: str, param: str, value: float, delta_deg: float, t_end: float,
              engine: str = "fmu") -> dict:
    """One grid point, executed on a Dask worker.  Imports inside so the task is self-contained
    (the worker only needs examples/ on its path, and c3p installed for --engine native: see
    --scheduler in the README)."""
    import c3p_fmu as c

    t0 = time.perf_counter()
    extra = {param: value}
    kp = ki = 4.0
    if param == "K_p":
        kp, ki = value, value * value / 4.0
        extra = {}
    base = c.SCENARIOS["fig9"]
    sc = base.with_(id=f"{param}={value:g},delta={delta_deg:g}",
                    theta_s0_deg=(135.0, 135.0 + delta_deg, 135.0 - delta_deg),
                    k_p=kp, k_i=ki, params=extra)
    try:
        res = native_run(sc, t_end) if engine == "native" else _cached_fmu(fmu_path).run(sc, t_end=t_end)
        s = c.summary(sc, res)
        err = ""
    except Exception as e:  # a discard/refusal of the FMU is a result, not a crash of the sweep
        s, err = None, f"{type(e).__name__}: {e}"
    row = {"param": param, "value": value, "delta_deg": delta_deg, "K_p": kp, "K_i": ki,
           "error": err, "wall_s": time.perf_counter() - t0}
    if s is not None:
        al = s["align_t"]
        row.update({
            "align_t_max": max(al), **{f"align_t[{i+1}]": a for i, a in enumerate(al)},
            **{f"theta_s_final_deg[{i+1}]": x for i, x in enumerate(s["theta_s_final_deg"])},
            "tau_peak": s["tau_peak"], "t_tau_peak": s["t_tau_peak"],
            "v_err_final": s["v_err_final"], "det_J_inx_final": s["det_final"],
        })
    return row


def native_run(sc, t_end: float, dt: float = 0.005, rel_tol: float = 1e-10, abs_tol: float = 1e-12):
    """`sc` through c3p.simulate, as C3PFmu.run drives C3P.fmu: the same grid, tolerances and
    segment inputs (each set once at its start), so the same outputs."""
    import math

    import c3p

    p = c3p.Params(mode=1, K_p=sc.k_p, K_i=sc.k_i, rel_tol=rel_tol, abs_tol=abs_tol,
                   theta_s_0=[math.radians(a) for a in sc.theta_s0_deg], **sc.params)
    segs = {int(round(g.t_start / dt)): {"v_ref": list(g.v_ref), "a_ref": list(g.a_ref)}
            for g in sc.segments}
    reference = segs[0] if len(segs) == 1 else (lambda t: segs.get(int(round(t / dt))))
    return c3p.simulate(p, t_end, reference=reference, output_interval=dt)


_FMUS: dict = {}


def _cached_fmu(path: str):
    """One unzipped FMU per worker process (instances are created per run)."""
    import c3p_fmu as c
    if path not in _FMUS:
        _FMUS[path] = c.C3PFmu(path)
    return _FMUS[path]


def plot(path: pathlib.Path, rows: list, param: str, values: list, deltas: list, t_end: float):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = {(r["value"], r["delta_deg"]): r for r in rows}
    A = np.full((len(values), len(deltas)), np.nan)
    T = np.full_like(A, np.nan)
    for i, v in enumerate(values):
        for j, dl in enumerate(deltas):
            r = idx.get((v, dl))
            if r and not r["error"]:
                A[i, j] = r["align_t_max"]
                T[i, j] = r["tau_peak"]
    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, M, title, unit in ((axs[0], A, "time until all casters aligned (5°, for good)", "s"),
                               (axs[1], T, "peak wheel torque |τ|", "N m")):
        im = ax.imshow(M, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(deltas)), [f"{d:g}" for d in deltas])
        ax.set_yticks(range(len(values)), [f"{v:g}" for v in values])
        ax.set_xlabel(r"perturbation δ [deg]: $\theta_{s0}$ = (135, 135+δ, 135−δ)")
        ax.set_ylabel(param + (" (K_i = K_p²/4)" if param == "K_p" else ""))
        ax.set_title(title)
        for i in range(M.shape[0]):
            for j in range(M.shape[1]):
                if np.isfinite(M[i, j]):
                    ax.text(j, i, f"{M[i, j]:.2f}", ha="center", va="center", fontsize=9,
                            color="w" if M[i, j] < np.nanmean(M) else "k")
        fig.colorbar(im, ax=ax, label=unit)
    fig.suptitle(f"C3P.fmu, Fig. 9 step v_ref = (0.5, 0.5, 0) m/s, {t_end:g} s per run "
                 f"({len(rows)} runs on Dask)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def floats(s: str) -> list:
    return [float(x) for x in s.split(",") if x.strip()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "C3P.fmu"))
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--param", default="K_p", help="FMU parameter to sweep (default K_p)")
    ap.add_argument("--values", type=floats, default=None, help="comma-separated values of --param")
    ap.add_argument("--deltas", type=floats, default=None,
                    help="comma-separated steering perturbations delta [deg] (default "
                         + ",".join(f"{d:g}" for d in DEFAULT_DELTAS) + ")")
    ap.add_argument("--t-end", type=float, default=8.0, help="simulated time per run [s]")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    ap.add_argument("--threads", action="store_true",
                    help="LocalCluster with processes=False (one process, worker threads)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 2 x 2 grid, 3 s, 1 threaded worker")
    ap.add_argument("--engine", choices=("fmu", "native"), default="fmu",
                    help="fmu: C3P.fmu through fmpy (default); native: the Python package c3p")
    args = ap.parse_args(argv)

    values = args.values or DEFAULT_VALUES.get(args.param)
    if not values:
        ap.error(f"--values is needed for --param {args.param}")
    deltas = args.deltas or DEFAULT_DELTAS
    t_end = args.t_end
    if args.smoke:
        values, deltas, t_end = values[:1] + values[-1:], [0.5, 10.0], min(t_end, 3.0)
        args.threads, args.workers = True, 1
    fmu_path = str(pathlib.Path(args.fmu).resolve())
    if args.engine == "native":
        try:
            import c3p  # noqa: F401  (the workers need it too)
        except ImportError:
            print("error: --engine native needs the c3p package: `cargo xtask wheel`, then "
                  "pip install target/wheels/c3p-*.whl", file=sys.stderr)
            return 2
    elif not pathlib.Path(fmu_path).is_file():
        print(f"error: {fmu_path} not found; build it with `cargo xtask fmu` or pass --fmu", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
        # Ship the driver module to the workers (they need fmpy and numpy installed).
        client.upload_file(str(HERE / "c3p_fmu.py"))
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                               processes=not args.threads, dashboard_address=None)
        client = Client(cluster)
    print(f"Dask: {client}", flush=True)

    t0 = time.perf_counter()
    grid = [(v, dl) for v in values for dl in deltas]
    futures = [client.submit(run_point, fmu_path, args.param, v, dl, t_end, args.engine, pure=False)
               for v, dl in grid]
    rows = []
    for fut in tqdm(as_completed(futures), total=len(futures), desc=f"sweep {args.param} ({args.engine})", unit="run"):
        rows.append(fut.result())
    wall = time.perf_counter() - t0
    client.close()
    if cluster is not None:
        cluster.close()

    rows.sort(key=lambda r: (r["value"], r["delta_deg"]))
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    csv_path = out / f"sweep_{args.param}.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    png_path = out / f"sweep_{args.param}.png"
    plot(png_path, rows, args.param, values, deltas, t_end)

    print(f"\n{len(rows)} runs in {wall:.2f} s wall -> {csv_path}, {png_path}")
    print(f"{args.param:>8} {'delta':>6} {'aligned_at':>10} {'peak|tau|':>9} {'|v_err(T)|':>10}  final theta_s [deg]")
    for r in rows:
        if r["error"]:
            print(f"{r['value']:8g} {r['delta_deg']:6g}  ERROR {r['error']}")
            continue
        fin = ", ".join(f"{r[f'theta_s_final_deg[{i}]']:.2f}" for i in (1, 2, 3))
        print(f"{r['value']:8g} {r['delta_deg']:6g} {r['align_t_max']:10.3f} {r['tau_peak']:9.3f} "
              f"{r['v_err_final']:10.2e}  ({fin})")
    return 1 if any(r["error"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
