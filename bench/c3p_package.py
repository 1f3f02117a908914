#!/usr/bin/env python3
"""Figures of the c3p package against its targets (architecture.md, Performance targets):

* fig9p per run: ``c3p.simulate`` against the project's fmpy driver of C3P.fmu
  (examples/c3p_fmu.py ``C3PFmu.run``, a doStep/getReal loop), the same runs (target >= 100x);
* ``simulate_many``: a batch of fig9p variants on 1 and on 2 threads (target >= 1.8x);
* a batched ``c3p.rhs`` per state against the bare runtime right-hand side over the same states
  in the same process (target <= 2x).

    tests/.venv/bin/python bench/c3p_package.py [--fmu target/fmu/C3P.fmu] [--smoke] [--json FILE]

Timings are the best of several repetitions (wall clock); on a machine busy with other work the
thread speed-up in particular says little (the script prints the load average beside it).
Needs the c3p wheel (`cargo xtask wheel`) and fmpy.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

import c3p  # noqa: E402
import c3p_fmu  # noqa: E402
from parameter_sweep import native_run  # noqa: E402


def best(fn, n: int) -> float:
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "C3P.fmu"))
    ap.add_argument("--smoke", action="store_true", help="few repetitions (CI: only that it runs)")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args(argv)
    reps = 1 if args.smoke else 5
    fig = {"load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count()}

    sc = c3p_fmu.SCENARIOS["fig9p"]
    fmu = c3p_fmu.C3PFmu(args.fmu)
    t_fmpy = best(lambda: fmu.run(sc), max(1, reps // 2))
    t_c3p = best(lambda: native_run(sc, sc.t_end), 4 * reps)
    fig.update(fig9p_fmpy_s=t_fmpy, fig9p_c3p_s=t_c3p, fig9p_ratio=t_fmpy / t_c3p)
    print(f"fig9p ({sc.t_end:g} s, 5 ms grid): c3p.simulate {t_c3p * 1e3:.2f} ms ({1 / t_c3p:.0f} runs/s), "
          f"fmpy {t_fmpy * 1e3:.1f} ms ({1 / t_fmpy:.1f} runs/s): {t_fmpy / t_c3p:.0f}x (target >= 100x)")

    p = c3p.Params(mode=1, theta_s_0=np.radians(sc.theta_s0_deg), rel_tol=1e-10, abs_tol=1e-12)
    batch = [p.replace(K_p=1.0 + 0.25 * k) for k in range(8 if args.smoke else 32)]
    kw = dict(reference={"v_ref": [0.5, 0.5, 0.0]}, progress=False)
    t1 = best(lambda: c3p.simulate_many(batch, sc.t_end, threads=1, **kw), max(1, reps // 2))
    t2 = best(lambda: c3p.simulate_many(batch, sc.t_end, threads=2, **kw), max(1, reps // 2))
    fig.update(many_runs=len(batch), many_1_thread_s=t1, many_2_threads_s=t2, many_speedup=t1 / t2)
    print(f"simulate_many, {len(batch)} fig9p runs: 1 thread {t1:.3f} s, 2 threads {t2:.3f} s: "
          f"{t1 / t2:.2f}x (target >= 1.8x; load average {fig['load_average_1min']:.1f} on {fig['cpus']} cpus)")

    rng = np.random.default_rng(1)
    n = 20000
    for mode in (0, 1):
        x = np.zeros((n, 15))
        x[:, 3:6] = rng.uniform(-np.pi, np.pi, (n, 3))
        x[:, 9:12] = rng.normal(0, 0.3, (n, 3))
        u = rng.normal(0, 0.3, (n, 3 if mode == 0 else 9))
        pm = p.replace(mode=mode)
        t_batch = best(lambda: c3p.rhs(x, u, pm), 3 * reps) / n
        t_bare = c3p._native._bare_rhs_seconds(x, u, pm, repeats=3 * reps)
        fig.update({f"rhs_mode{mode}_ns": t_batch * 1e9, f"rhs_mode{mode}_bare_ns": t_bare * 1e9,
                    f"rhs_mode{mode}_ratio": t_batch / t_bare})
        print(f"c3p.rhs mode {mode}, batch of {n}: {t_batch * 1e9:.0f} ns/state, bare runtime "
              f"{t_bare * 1e9:.0f} ns/state: {t_batch / t_bare:.2f}x (target <= 2x)")
    if args.json:
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.json).write_text(json.dumps(fig, indent=2) + "\n")
        print(f"-> {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
