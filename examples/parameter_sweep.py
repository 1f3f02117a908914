#!/usr/bin/env python3
"""Parameter sweep on Dask: a physical parameter or a gain × the initial steering perturbation.

The base case is the paper's Fig. 9 (step v_ref = (0.5, 0.5, 0), PI velocity loop), started
near its unstable (leading) equilibrium: theta_s0 = (135, 135 + delta, 135 - delta) deg (delta
= 0.5 is fig9p).  The smaller delta, the longer the casters sit on the unstable equilibrium
before they flip; the parameter changes how violently they flip.  Two engines:

* --engine fmu (the default): every grid point is one Dask task, a run of C3P.fmu through fmpy;
* --engine native: the same runtime natively through the Python package c3p (`cargo xtask
  wheel`, pip install target/wheels/c3p-*.whl; no FMU needed): every Dask task runs a chunk of
  grid points (--chunk) through ``c3p.simulate_many`` and returns only their summaries (rows),
  not the trajectories.  By default (--grid dense) the outputs come from the solver's continuous
  extension, the solver not stopping at the samples: the same results within the tolerance's
  scale (a threshold time such as align_t by at most one grid interval); --grid land stops at
  every sample and gives the FMU's results to round-off (see
  python/tests/test_examples_native.py), without FMI calls per step, so sweeps of 10^5 runs and
  more are practical.

    python examples/parameter_sweep.py                           # K_p x delta, LocalCluster(2)
    python examples/parameter_sweep.py --param e_l --values 0,0.25,0.5,0.75,1
    python examples/parameter_sweep.py --scheduler tcp://host:8786   # a running cluster
    python examples/parameter_sweep.py --smoke                   # 2 x 2 grid, threads (CI)
    python examples/parameter_sweep.py --engine native           # the runs through c3p, no FMU
    python examples/parameter_sweep.py --engine native --scheduler tcp://127.0.0.1:8786 \
        --values 1:8:400 --deltas 0.01:10:250                    # 10^5 runs, 500 per task

--values and --deltas take comma-separated numbers or lo:hi:n (n values, evenly spaced for
--values, geometrically for --deltas: the perturbations span decades).  --param K_p also sets
K_i = K_p²/4 (critically damped PI for an ideal inverse, as the defaults 4/4).  Any other FMU
parameter name (e_l, m_w, m_l, lambda2, d, ...) is set as is.  Writes <out>/sweep_<param>.csv
and sweep_<param>.png (maps of alignment time and peak torque), shows a progress bar (tqdm)
and ends with a summary: runs, failures, wall time, runs/s (and what 10^6 runs would take at
that rate).  On a scheduler the workers need numpy (and fmpy for --engine fmu, c3p for
--engine native) in their Python; the driver module c3p_fmu.py is uploaded to them.
"""
from __future__ import annotations

import os

# numpy's OpenBLAS starts a spinning thread per cpu; the sweep uses no BLAS, and on few cores
# those threads take cycles from the runs (the Dask workers of a LocalCluster inherit this).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import pathlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent

DEFAULT_VALUES = {"K_p": [1.0, 2.0, 4.0, 8.0], "e_l": [0.0, 0.25, 0.5, 0.75, 1.0],
                  "m_w": [0.25, 0.5, 1.0, 2.0], "lambda2": [1e-4, 1e-3, 1e-2, 1e-1]}
DEFAULT_DELTAS = [0.01, 0.1, 0.5, 2.0, 10.0]   # deg


def scenario(param: str, value: float, delta_deg: float):
    """The grid point's scenario: fig9 from theta_s0 = (135, 135 + delta, 135 - delta) deg,
    with `param` = `value` (K_p: with K_i = K_p²/4)."""
    import c3p_fmu as c

    extra = {param: value}
    kp = ki = 4.0
    if param == "K_p":
        kp, ki = value, value * value / 4.0
        extra = {}
    base = c.SCENARIOS["fig9"]
    return base.with_(id=f"{param}={value:g},delta={delta_deg:g}",
                      theta_s0_deg=(135.0, 135.0 + delta_deg, 135.0 - delta_deg),
                      k_p=kp, k_i=ki, params=extra)


def run_point(fmu_path: str, param: str, value: float, delta_deg: float, t_end: float,
              engine: str = "fmu") -> dict:
    """One grid point, executed on a Dask worker.  Imports inside so the task is self-contained
    (the worker only needs examples/ on its path, and c3p installed for --engine native: see
    --scheduler in the README)."""
    import c3p_fmu as c

    t0 = time.perf_counter()
    sc = scenario(param, value, delta_deg)
    try:
        res = native_run(sc, t_end) if engine == "native" else _cached_fmu(fmu_path).run(sc, t_end=t_end)
        s = c.summary(sc, res)
        err = ""
    except Exception as e:  # a discard/refusal of the FMU is a result, not a crash of the sweep
        s, err = None, f"{type(e).__name__}: {e}"
    return make_row(param, value, delta_deg, sc, s, err, time.perf_counter() - t0)


def run_chunk(param: str, points: list, t_end: float, threads: int = 1, dt: float = 0.005,
              rel_tol: float = 1e-10, abs_tol: float = 1e-12, grid: str = "dense") -> list:
    """A chunk of grid points [(value, delta_deg), ...] as one Dask task: their runs through
    ``c3p.simulate_many`` on `threads` native threads (the GIL released), then only their
    summaries (rows), not the trajectories.  ``grid``: c3p.simulate's ("dense": sampled from
    the continuous extension; "land": every sample a stop, the FMU's Co-Simulation).  The same
    runs as `native_run` (bit for bit: simulate_many is a loop of simulate).  A run that fails (c3p.RunError) or whose parameters
    are refused is a row with its error; the others complete.  ``wall_s`` of a row is the
    chunk's wall time over its runs."""
    import math

    import c3p
    import c3p_fmu as c

    t0 = time.perf_counter()
    scs = [scenario(param, v, dl) for v, dl in points]
    params, ok, errors = [], [], {}
    for i, sc in enumerate(scs):
        try:
            params.append(c3p.Params(mode=1, K_p=sc.k_p, K_i=sc.k_i, rel_tol=rel_tol, abs_tol=abs_tol,
                                     theta_s_0=[math.radians(a) for a in sc.theta_s0_deg], **sc.params))
            ok.append(i)
        except (ValueError, TypeError) as e:
            errors[i] = f"{type(e).__name__}: {e}"
    # every point of a sweep shares the scenario's reference (fig9's step)
    segs = {int(round(g.t_start / dt)): {"v_ref": list(g.v_ref), "a_ref": list(g.a_ref)}
            for g in scs[0].segments} if scs else {0: None}
    reference = segs[0] if len(segs) == 1 else (lambda t: segs.get(int(round(t / dt))))
    results = c3p.simulate_many(params, t_end, reference=reference, output_interval=dt,
                                threads=threads, progress=False, grid=grid) if params else []
    summaries = {}
    for i, res in zip(ok, results):
        if isinstance(res, c3p.RunError):
            errors[i] = f"RunError: {res.reason}"
            continue
        try:
            summaries[i] = c.summary(scs[i], res)
        except Exception as e:  # noqa: BLE001 - a bad summary is this run's error, not the chunk's
            errors[i] = f"{type(e).__name__}: {e}"
    wall = (time.perf_counter() - t0) / max(1, len(points))
    return [make_row(param, v, dl, scs[i], summaries.get(i), errors.get(i, ""), wall)
            for i, (v, dl) in enumerate(points)]


def make_row(param: str, value: float, delta_deg: float, sc, s, err: str, wall_s: float) -> dict:
    row = {"param": param, "value": value, "delta_deg": delta_deg, "K_p": sc.k_p, "K_i": sc.k_i,
           "error": err, "wall_s": wall_s}
    if s is not None:
        al = s["align_t"]
        row.update({
            "align_t_max": max(al), **{f"align_t[{i+1}]": a for i, a in enumerate(al)},
            **{f"theta_s_final_deg[{i+1}]": x for i, x in enumerate(s["theta_s_final_deg"])},
            "tau_peak": s["tau_peak"], "t_tau_peak": s["t_tau_peak"],
            "v_err_final": s["v_err_final"], "det_J_inx_final": s["det_final"],
        })
    return row


def native_run(sc, t_end: float, dt: float = 0.005, rel_tol: float = 1e-10, abs_tol: float = 1e-12,
               grid: str = "dense"):
    """`sc` through c3p.simulate, as C3PFmu.run drives C3P.fmu: the same grid, tolerances and
    segment inputs (each set once at its start), so the same outputs (``grid="land"``: to
    round-off; "dense": within the tolerance's scale)."""
    import math

    import c3p

    p = c3p.Params(mode=1, K_p=sc.k_p, K_i=sc.k_i, rel_tol=rel_tol, abs_tol=abs_tol,
                   theta_s_0=[math.radians(a) for a in sc.theta_s0_deg], **sc.params)
    segs = {int(round(g.t_start / dt)): {"v_ref": list(g.v_ref), "a_ref": list(g.a_ref)}
            for g in sc.segments}
    reference = segs[0] if len(segs) == 1 else (lambda t: segs.get(int(round(t / dt))))
    return c3p.simulate(p, t_end, reference=reference, output_interval=dt, grid=grid)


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

    vi = {v: i for i, v in enumerate(values)}
    di = {d: j for j, d in enumerate(deltas)}
    A = np.full((len(values), len(deltas)), np.nan)
    T = np.full_like(A, np.nan)
    for r in rows:
        i, j = vi.get(r["value"]), di.get(r["delta_deg"])
        if i is not None and j is not None and not r["error"]:
            A[i, j] = r["align_t_max"]
            T[i, j] = r["tau_peak"]
    small = A.size <= 100                # numbers in the cells only on small grids

    def ticks(vals):
        step = max(1, len(vals) // 8)
        return range(0, len(vals), step), [f"{vals[k]:.3g}" for k in range(0, len(vals), step)]

    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, M, title, unit in ((axs[0], A, "time until all casters aligned (5°, for good)", "s"),
                               (axs[1], T, "peak wheel torque |τ|", "N m")):
        im = ax.imshow(M, origin="lower", aspect="auto", cmap="viridis", interpolation="nearest")
        ax.set_xticks(*ticks(deltas))
        ax.set_yticks(*ticks(values))
        ax.set_xlabel(r"perturbation δ [deg]: $\theta_{s0}$ = (135, 135+δ, 135−δ)")
        ax.set_ylabel(param + (" (K_i = K_p²/4)" if param == "K_p" else ""))
        ax.set_title(title)
        if small:
            for i in range(M.shape[0]):
                for j in range(M.shape[1]):
                    if np.isfinite(M[i, j]):
                        ax.text(j, i, f"{M[i, j]:.2f}", ha="center", va="center", fontsize=9,
                                color="w" if M[i, j] < np.nanmean(M) else "k")
        fig.colorbar(im, ax=ax, label=unit)
    fig.suptitle(f"C3P, Fig. 9 step v_ref = (0.5, 0.5, 0) m/s, {t_end:g} s per run "
                 f"({len(rows)} runs on Dask)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def floats(s: str, geometric: bool = False) -> list:
    """Comma-separated numbers, or lo:hi:n (n values from lo to hi, evenly or geometrically
    spaced)."""
    if s.count(":") == 2:
        lo, hi, n = s.split(":")
        space = np.geomspace if geometric else np.linspace
        return [float(x) for x in space(float(lo), float(hi), int(n))]
    return [float(x) for x in s.split(",") if x.strip()]


def hms(seconds: float) -> str:
    m, sec = divmod(seconds, 60)
    h, m = divmod(int(m), 60)
    return f"{h} h {m:02d} min" if h else (f"{m} min {sec:02.0f} s" if m else f"{sec:.1f} s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "C3P.fmu"))
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--param", default="K_p", help="FMU parameter to sweep (default K_p)")
    ap.add_argument("--values", default=None,
                    help="values of --param: comma-separated, or lo:hi:n (evenly spaced)")
    ap.add_argument("--deltas", default=None,
                    help="steering perturbations delta [deg]: comma-separated, or lo:hi:n "
                         "(geometrically spaced); default " + ",".join(f"{d:g}" for d in DEFAULT_DELTAS))
    ap.add_argument("--t-end", type=float, default=8.0, help="simulated time per run [s]")
    ap.add_argument("--scheduler", default=None,
                    help="address of a running Dask scheduler (e.g. tcp://127.0.0.1:8786); "
                         "default: a LocalCluster")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    ap.add_argument("--threads", action="store_true",
                    help="LocalCluster with processes=False (one process, worker threads)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 2 x 2 grid, 3 s, 1 threaded worker")
    ap.add_argument("--engine", choices=("fmu", "native"), default="fmu",
                    help="fmu: C3P.fmu through fmpy, a task per run (default); native: the "
                         "Python package c3p, a chunk of runs per task through c3p.simulate_many")
    ap.add_argument("--chunk", type=int, default=0,
                    help="--engine native: runs per Dask task (default: up to 500, at least "
                         "4 tasks per worker)")
    ap.add_argument("--grid", choices=("dense", "land"), default="dense",
                    help="--engine native: dense (default): outputs from the solver's continuous "
                         "extension; land: the solver stops at every output sample (the FMU's "
                         "Co-Simulation, to round-off)")
    ap.add_argument("--task-threads", type=int, default=1,
                    help="--engine native: native threads of simulate_many in a task (default 1: "
                         "one per worker thread)")
    ap.add_argument("--no-plot", action="store_true", help="only the CSV")
    ap.add_argument("--table-rows", type=int, default=40, help="rows of the table printed at the end")
    args = ap.parse_args(argv)

    values = floats(args.values) if args.values else DEFAULT_VALUES.get(args.param)
    if not values:
        ap.error(f"--values is needed for --param {args.param}")
    deltas = floats(args.deltas, geometric=True) if args.deltas else DEFAULT_DELTAS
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
        # Ship the driver module to the workers (they need numpy, and fmpy or c3p, installed).
        client.upload_file(str(HERE / "c3p_fmu.py"))
        if args.engine == "native":
            missing = {w: v for w, v in client.run(_c3p_version).items() if v is None}
            if missing:
                print(f"error: the workers {', '.join(missing)} cannot import c3p", file=sys.stderr)
                client.close()
                return 2
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                               processes=not args.threads, dashboard_address=None)
        client = Client(cluster)
    workers = client.scheduler_info()["workers"]
    n_threads = sum(w.get("nthreads", 1) for w in workers.values())
    print(f"Dask: {client} ({len(workers)} workers, {n_threads} threads)", flush=True)

    grid = [(v, dl) for v in values for dl in deltas]
    t0 = time.perf_counter()
    rows = []
    failed = 0
    with tqdm(total=len(grid), desc=f"sweep {args.param} ({args.engine})", unit="run",
              smoothing=0.05) as bar:
        if args.engine == "native":
            chunk = args.chunk or max(1, min(500, -(-len(grid) // (4 * max(1, n_threads)))))
            futures = [client.submit(run_chunk, args.param, grid[i:i + chunk], t_end, args.task_threads,
                                     grid=args.grid, pure=False) for i in range(0, len(grid), chunk)]
            bar.set_postfix(tasks=len(futures), chunk=chunk)
        else:
            futures = [client.submit(run_point, fmu_path, args.param, v, dl, t_end, args.engine, pure=False)
                       for v, dl in grid]
        for fut in as_completed(futures):
            got = fut.result()
            got = got if isinstance(got, list) else [got]
            rows += got
            failed += sum(1 for r in got if r["error"])
            bar.update(len(got))
            if failed:
                bar.set_postfix(failed=failed)
            fut.release()
    wall = time.perf_counter() - t0
    client.close()
    if cluster is not None:
        cluster.close()

    rows.sort(key=lambda r: (r["value"], r["delta_deg"]))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    csv_path = out / f"sweep_{args.param}.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    written = [str(csv_path)]
    if not args.no_plot:
        png_path = out / f"sweep_{args.param}.png"
        plot(png_path, rows, args.param, values, deltas, t_end)
        written.append(str(png_path))

    rate = len(rows) / wall if wall > 0 else float("inf")
    print(f"\n{len(rows)} runs ({failed} failed) in {wall:.2f} s wall on {len(workers)} workers / "
          f"{n_threads} threads ({args.engine}): {rate:.1f} runs/s ({rate / max(1, n_threads):.1f} per "
          f"worker thread); 10^6 runs at this rate: {hms(1e6 / rate)} -> {', '.join(written)}")
    shown = rows if len(rows) <= args.table_rows else rows[:: max(1, len(rows) // args.table_rows)]
    if len(shown) < len(rows):
        print(f"(every {len(rows) // len(shown)}th row of {len(rows)}; all in the CSV)")
    print(f"{args.param:>8} {'delta':>6} {'aligned_at':>10} {'peak|tau|':>9} {'|v_err(T)|':>10}  final theta_s [deg]")
    for r in shown:
        if r["error"]:
            print(f"{r['value']:8g} {r['delta_deg']:6g}  ERROR {r['error']}")
            continue
        fin = ", ".join(f"{r[f'theta_s_final_deg[{i}]']:.2f}" for i in (1, 2, 3))
        print(f"{r['value']:8g} {r['delta_deg']:6g} {r['align_t_max']:10.3f} {r['tau_peak']:9.3f} "
              f"{r['v_err_final']:10.2e}  ({fin})")
    return 1 if failed else 0


def _c3p_version():
    try:
        import c3p
        return c3p.__version__
    except ImportError:
        return None


if __name__ == "__main__":
    sys.exit(main())
