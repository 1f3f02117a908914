#!/usr/bin/env python3
"""Figures of the c3p package against its targets (issue 22, item 4; architecture.md):

* fig9p runs per second per core: through fmpy (C3P.fmu's Co-Simulation, driven as the
  project's examples/c3p_fmu.py ``C3PFmu.run`` does: a doStep/getReal loop on the 5 ms grid), through
  ``c3p.simulate(grid="land")`` on the same grid (the same outputs: checked here to 1e-12),
  ``c3p.simulate`` (``grid="dense"``, the default: the samples from the continuous extension,
  within the tolerance's scale of the FMU's), and the bare
  integration of that grid in Rust (no outputs, no Python: what any run on this grid costs at
  least, so fmpy / integration is the ceiling of the simulate-vs-fmpy ratio); target >= 100x;
* fig9p on a 1 ms grid (8 001 samples, all outputs), ``c3p.simulate`` landing against dense;
* ``simulate_many``: a batch of fig9p variants on 1 and on 2 threads, runs/s and runs/s per
  core, and the scaling ratio (target >= 1.8x);
* ``c3p.rhs`` per state: one state per call, and batches of 1 000 and 20 000 states, against
  the bare runtime right-hand side over the same states in the same process (target for the
  batch: <= 2x).

    tests/.venv/bin/python bench/c3p_package.py [--fmu target/fmu/C3P.fmu] [--smoke] [--json FILE]

Every figure is printed or the script fails (exit 1, naming what could not be measured): no
figure is silently left out. Timings are the best of several repetitions (wall clock), the
two sides of a ratio measured in alternation; on a machine busy with other work the thread
scaling in particular says little (the load average is printed beside it).
Needs the c3p wheel (`cargo xtask wheel`), fmpy, and two cpus for the 2-thread figure.
"""
from __future__ import annotations

import os

# numpy's OpenBLAS starts a thread per cpu that spins after BLAS calls; on 2 cores it takes
# cycles from the second simulate_many thread. None of these figures uses BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import pathlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))


class Missing(Exception):
    """A figure that cannot be produced."""


def best(fn, n: int) -> float:
    ts = []
    for _ in range(max(1, n)):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def alternate(fa, fb, n: int, cpu: bool = False):
    """Best times of fa and fb, measured in alternation (a load change hits both); with `cpu`,
    also the process CPU time (all threads) of each best run."""
    ta, tb = [], []
    for _ in range(max(1, n)):
        for f, ts in ((fa, ta), (fb, tb)):
            t0, c0 = time.perf_counter(), time.process_time()
            f()
            ts.append((time.perf_counter() - t0, time.process_time() - c0))
    a, b = min(ta), min(tb)
    return (a, b) if cpu else (a[0], b[0])


def fmpy_run(fmu, p, reference: dict, grid: np.ndarray) -> dict:
    """C3P.fmu's Co-Simulation through fmpy as examples/c3p_fmu.py ``C3PFmu.run`` drives it (a
    fresh instance, parameters and the reference set before initialization, then a doStep and
    a getReal of every output per communication point), with the communication steps taken
    from ``grid`` (``grid[k] - grid[k-1]``: the FMU's own time, which adds them up, then lands
    on c3p's grid points ``k dt`` bit for bit; C3PFmu.run's constant ``dt`` adds up to times a
    few ulps off them, enough for fig9p's unstable start to drift apart by 1e-10)."""
    from fmpy.fmi2 import FMU2Slave

    s = FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.dir,
                  modelIdentifier=fmu.md.coSimulation.modelIdentifier, instanceName="c3p_bench")
    s.instantiate()
    s.setupExperiment(startTime=float(grid[0]), stopTime=float(grid[-1]))
    values = dict(p.as_dict())
    for k in range(3):
        values[f"v_ref[{k + 1}]"] = reference["v_ref"][k]
        values[f"a_ref[{k + 1}]"] = reference["a_ref"][k]
    fmu._set(s, values)
    s.enterInitializationMode()
    s.exitInitializationMode()
    vrs = [fmu.vr[n] for n in fmu.out_names]
    rows = np.empty((len(grid), len(vrs)))
    rows[0] = s.getReal(vrs)
    for k in range(1, len(grid)):
        s.doStep(currentCommunicationPoint=float(grid[k - 1]), communicationStepSize=float(grid[k] - grid[k - 1]))
        rows[k] = s.getReal(vrs)
    s.terminate()
    s.freeInstance()
    out = {"time": grid}
    for j, name in enumerate(fmu.out_names):
        out[name] = rows[:, j]
    return out


def _half_batch(conn, batch, t_end, kw):
    import c3p

    c3p.simulate_many(batch, t_end, threads=1, **kw)
    conn.send(True)
    conn.close()


def two_processes(batch, t_end, kw) -> None:
    """The batch split over two forked processes running at once, 1 thread each."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    half = len(batch) // 2
    procs = []
    for part in (batch[:half], batch[half:]):
        a, b = ctx.Pipe()
        pr = ctx.Process(target=_half_batch, args=(b, part, t_end, kw))
        pr.start()
        procs.append((pr, a))
    for pr, a in procs:
        if not a.recv():
            raise Missing("the 2-process control: a process failed")
        pr.join()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "C3P.fmu"))
    ap.add_argument("--smoke", action="store_true", help="few repetitions (CI: only that it runs)")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args(argv)
    try:
        fig = measure(args)
    except Missing as e:
        print(f"bench/c3p_package.py: error: cannot measure {e}", file=sys.stderr)
        return 1
    if args.json:
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.json).write_text(json.dumps(fig, indent=2) + "\n")
        print(f"-> {args.json}")
    return 0


def measure(args) -> dict:
    try:
        import c3p
    except ImportError as e:
        raise Missing(f"anything: the c3p package is not installed ({e}); `cargo xtask wheel --test`")
    try:
        import c3p_fmu
    except ImportError as e:
        raise Missing(f"the fmpy figure: {e} (pip install -r tests/requirements.txt)")
    if not pathlib.Path(args.fmu).is_file():
        raise Missing(f"the fmpy figure: {args.fmu} missing (`cargo xtask fmu`)")
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if cpus < 2:
        raise Missing(f"simulate_many on 2 threads: this process may run on {cpus} cpu only")
    reps = 1 if args.smoke else 5
    fig = {"date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
           "load_average": list(os.getloadavg()), "cpus": cpus, "c3p_version": c3p.__version__}

    # ---------------------------------------------------------------- fig9p per run, 1 core
    sc = c3p_fmu.SCENARIOS["fig9p"]
    dt, rel_tol, abs_tol = 0.005, 1e-10, 1e-12      # C3PFmu.run's grid and tolerances
    seg = sc.segments[0]
    if len(sc.segments) != 1 or seg.t_start != 0.0:
        raise Missing("fig9p as one constant reference (its scenario changed)")
    reference = {"v_ref": list(seg.v_ref), "a_ref": list(seg.a_ref)}
    p = c3p.Params(mode=1, K_p=sc.k_p, K_i=sc.k_i, rel_tol=rel_tol, abs_tol=abs_tol,
                   theta_s_0=[math.radians(a) for a in sc.theta_s0_deg], **sc.params)
    fmu = c3p_fmu.C3PFmu(args.fmu)

    def run_c3p():
        return c3p.simulate(p, sc.t_end, reference=reference, output_interval=dt, grid="land")

    def run_dense(step=dt):
        return c3p.simulate(p, sc.t_end, reference=reference, output_interval=step)

    res = run_c3p()
    grid = np.array(res["time"])

    def run_c3p_1ms():
        return c3p.simulate(p, sc.t_end, reference=reference, output_interval=0.001, grid="land")

    def run_fmpy():
        return fmpy_run(fmu, p, reference, grid)

    ref = run_fmpy()
    dev = max(float(np.max(np.abs(res[n] - ref[n]) / np.maximum(1.0, np.abs(ref[n]))))
              for n in ref if n != "time")
    if not dev <= 1e-12:
        raise Missing(f"the fmpy/c3p ratio: c3p.simulate deviates from C3P.fmu by {dev:.2e} (> 1e-12)")
    dense = run_dense()
    dev_dense = max(float(np.max(np.abs(dense[n] - ref[n])) / max(1.0, float(np.max(np.abs(ref[n])))))
                    for n in ref if n != "time")
    n_fmpy = max(2, reps)
    t_fmpy, t_c3p = alternate(run_fmpy, run_c3p, n_fmpy)
    t_c3p = min(t_c3p, best(run_c3p, 4 * reps))
    t_dense = best(run_dense, 4 * reps)
    t_land_1ms = best(lambda: run_c3p_1ms(), 2 * reps)
    t_dense_1ms = best(lambda: run_dense(0.001), 2 * reps)
    t_int, evals = c3p._native._integration_seconds(p, sc.t_end, 0.0, dt, None, None, reference,
                                                   None, None, None, 4 * reps)
    if evals != res.stats["rhs_evaluations"]:
        raise Missing(f"the integration floor: {evals} rhs evaluations, simulate made {res.stats['rhs_evaluations']}")
    fig.update(fig9p_points=len(res), fig9p_rhs_evaluations=evals, fig9p_max_dev_vs_fmu=dev,
               fig9p_fmpy_s=t_fmpy, fig9p_c3p_s=t_c3p, fig9p_integration_s=t_int,
               fig9p_fmpy_runs_per_s_per_core=1 / t_fmpy, fig9p_c3p_runs_per_s_per_core=1 / t_c3p,
               fig9p_ratio=t_fmpy / t_c3p, fig9p_ratio_ceiling=t_fmpy / t_int,
               fig9p_dense_s=t_dense, fig9p_dense_ratio=t_fmpy / t_dense, fig9p_dense_steps=dense.stats["steps"],
               fig9p_dense_rhs_evaluations=dense.stats["rhs_evaluations"], fig9p_dense_max_dev_vs_fmu=dev_dense,
               fig9p_1ms_land_s=t_land_1ms, fig9p_1ms_dense_s=t_dense_1ms)
    print(f"fig9p ({sc.t_end:g} s, {dt * 1e3:g} ms grid, {len(res)} points, {evals} rhs evaluations; "
          f"c3p = C3P.fmu to {dev:.1e}), per core:")
    print(f"  fmpy (C3P.fmu CS, doStep loop)   {t_fmpy * 1e3:8.2f} ms  {1 / t_fmpy:8.1f} runs/s")
    print(f"  c3p.simulate                     {t_c3p * 1e3:8.2f} ms  {1 / t_c3p:8.1f} runs/s   "
          f"{t_fmpy / t_c3p:.1f}x fmpy (target >= 100x)")
    print(f"  the integration alone (Rust)     {t_int * 1e3:8.2f} ms  {1 / t_int:8.1f} runs/s   "
          f"{t_fmpy / t_int:.1f}x fmpy: the ceiling of any run landing on this grid")
    print(f"  c3p.simulate, grid=\"dense\"       {t_dense * 1e3:8.2f} ms  {1 / t_dense:8.1f} runs/s   "
          f"{t_fmpy / t_dense:.1f}x fmpy ({dense.stats['steps']} steps, {dense.stats['rhs_evaluations']} rhs; "
          f"within {dev_dense:.1e} of each output's scale of C3P.fmu)")
    print(f"fig9p on a 1 ms grid (8 001 samples, all outputs): c3p.simulate landing {t_land_1ms * 1e3:.2f} ms, "
          f"dense {t_dense_1ms * 1e3:.2f} ms ({t_land_1ms / t_dense_1ms:.1f}x)")

    # ---------------------------------------------------------------- simulate_many, 1 and 2 threads
    batch = [p.replace(K_p=1.0 + 0.25 * k) for k in range(8 if args.smoke else 32)]
    kw = dict(reference=reference, output_interval=dt, progress=False)

    def many(threads):
        out = c3p.simulate_many(batch, sc.t_end, threads=threads, **kw)
        bad = [r for r in out if not isinstance(r, c3p.Result)]
        if bad:
            raise Missing(f"simulate_many: {len(bad)} of {len(out)} runs failed ({bad[0]})")
        return out

    (t1, c1), (t2, c2) = alternate(lambda: many(1), lambda: many(2), max(2, reps // 2 + 1), cpu=True)
    n = len(batch)
    fig.update(many_runs=n, many_1_thread_s=t1, many_2_threads_s=t2,
               many_1_thread_runs_per_s=n / t1, many_2_threads_runs_per_s=n / t2,
               many_1_thread_runs_per_s_per_core=n / t1, many_2_threads_runs_per_s_per_core=n / t2 / 2,
               many_speedup=t1 / t2, many_2_threads_cpus_used=c2 / t2,
               many_1_thread_runs_per_cpu_s=n / c1, many_2_threads_runs_per_cpu_s=n / c2)
    # The control: the same runs as two processes of 1 thread each, at the same time. If that
    # takes as long as 2 threads, the machine (not the package) set the 2-thread figure.
    t_procs = best(lambda: two_processes(batch, sc.t_end, kw), max(2, reps // 2 + 1))
    fig.update(many_2_processes_s=t_procs, many_2_processes_speedup=t1 / t_procs)
    la = os.getloadavg()
    print(f"simulate_many, {n} fig9p runs: 1 thread {t1:.3f} s ({n / t1:.1f} runs/s per core), "
          f"2 threads {t2:.3f} s ({n / t2:.1f} runs/s, {n / t2 / 2:.1f} per core): "
          f"{t1 / t2:.2f}x (target >= 1.8x; load average {la[0]:.1f} on {cpus} cpus)")
    print(f"  the 2-thread run got {c2 / t2:.2f} cpus of {cpus} (process CPU time / wall); runs per "
          f"CPU-second {n / c1:.1f} on 1 thread, {n / c2:.1f} on 2")
    print(f"  control: the same runs as 2 processes x 1 thread at once {t_procs:.3f} s ({t1 / t_procs:.2f}x)")
    if t1 / t2 < 1.8:
        verdict = ("the machine: 2 processes are no faster than 2 threads" if t_procs >= 0.9 * t2 else
                   "the package: 2 processes are faster than 2 threads")
        print(f"  below 1.8x because of {verdict}")

    # ---------------------------------------------------------------- c3p.rhs per state
    rng = np.random.default_rng(1)
    for mode in (0, 1):
        pm = p.replace(mode=mode)
        for size in (1, 1000, 20000):
            x = np.zeros((size, 15))
            x[:, 3:6] = rng.uniform(-np.pi, np.pi, (size, 3))
            x[:, 9:12] = rng.normal(0, 0.3, (size, 3))
            u = rng.normal(0, 0.3, (size, 3 if mode == 0 else 9))
            loops = max(1, 20000 // size)
            xs, us = (x[0], u[0]) if size == 1 else (x, u)     # one state: 1-D arrays

            def calls():
                for _ in range(loops):
                    c3p.rhs(xs, us, pm)

            t_call = best(calls, 3 * reps) / loops / size
            t_bare = c3p._native._bare_rhs_seconds(x, u, pm, repeats=3 * reps)
            key = f"rhs_mode{mode}_{'single' if size == 1 else size}"
            fig.update({f"{key}_ns": t_call * 1e9, f"{key}_bare_ns": t_bare * 1e9, f"{key}_ratio": t_call / t_bare})
            what = "one state per call " if size == 1 else f"batch of {size:<6d}    "
            target = "" if size == 1 else " (target <= 2x)"
            print(f"c3p.rhs mode {mode}, {what}: {t_call * 1e9:7.0f} ns/state, bare runtime "
                  f"{t_bare * 1e9:4.0f} ns/state: {t_call / t_bare:5.2f}x{target}")
    return fig


if __name__ == "__main__":
    sys.exit(main())
