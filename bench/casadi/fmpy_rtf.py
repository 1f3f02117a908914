#!/usr/bin/env python3
"""Real-time factor of the fig9p scenario (c3p-model.md §7) through fmpy, 1 ms communication steps.

fig9p: mode 1 (velocity loop inside the FMU), θs0 = (135, 135.5, 134.5) deg, step reference
ṗ_r = (0.5 m/s, 0.5 m/s, 0). The FMU is unpacked once before timing; the figure is
stop_time / wall time of fmpy.simulate_fmu, best of --runs.

Usage: fmpy_rtf.py --fmu target/fmu/C3P.fmu [--stop-time 10] [--runs 3]   prints one JSON line.
"""
import argparse
import json
import math
import shutil
import tempfile
import time

import fmpy


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", required=True)
    ap.add_argument("--stop-time", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()

    deg = math.pi / 180.0
    start = {
        "mode": 1,
        "theta_s_0[1]": 135.0 * deg, "theta_s_0[2]": 135.5 * deg, "theta_s_0[3]": 134.5 * deg,
        "v_ref[1]": 0.5, "v_ref[2]": 0.5, "v_ref[3]": 0.0,
    }
    unzipdir = tempfile.mkdtemp(prefix="c3p-fmpy-")
    try:
        fmpy.extract(args.fmu, unzipdir=unzipdir)
        md = fmpy.read_model_description(unzipdir)
        best, res = math.inf, None
        for _ in range(max(1, args.runs)):
            t0 = time.perf_counter()
            res = fmpy.simulate_fmu(unzipdir, model_description=md, fmi_type="CoSimulation",
                                    start_values=start, stop_time=args.stop_time,
                                    output_interval=args.step, step_size=args.step,
                                    output=["theta_s[1]", "theta_s[2]", "theta_s[3]", "v[1]", "v[2]"])
            best = min(best, time.perf_counter() - t0)
        last = res[-1]
        print(json.dumps({
            "rtf": args.stop_time / best, "wall_s": best, "stop_time": args.stop_time,
            "step": args.step, "steps": len(res) - 1,
            "final_theta_s_deg": [last["theta_s[%d]" % i] / deg for i in (1, 2, 3)],
            "final_v": [last["v[1]"], last["v[2]"]],
            "fmpy_version": fmpy.__version__,
        }))
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    main()
