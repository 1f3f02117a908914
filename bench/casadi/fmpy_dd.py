#!/usr/bin/env python3
"""Cost of fmi2GetDirectionalDerivative through fmpy in Model Exchange (issue 29 item 5): at a
moved mode-1 state of fig9p, the whole Jacobian of the derivatives and outputs as an ME importer
asks for it, one known (state or input) per call, and one call at a new state (the first column
after a state change: the slip FMU linearizes there once and answers the other columns from it).

Usage: fmpy_dd.py --fmu target/fmu/C3Pslip.fmu [--reps 20]   prints one JSON line:
{"per_column_us", "first_column_us", "columns"}.
"""
import argparse
import ctypes
import json
import math
import shutil
import tempfile
import time

import fmpy
from fmpy.fmi2 import FMU2Model


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", required=True)
    ap.add_argument("--reps", type=int, default=20)
    args = ap.parse_args()
    unzipdir = tempfile.mkdtemp(prefix="c3p-fmpy-dd-")
    try:
        fmpy.extract(args.fmu, unzipdir=unzipdir)
        md = fmpy.read_model_description(unzipdir)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        m = FMU2Model(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName="dd")
        m.instantiate()
        m.setupExperiment(startTime=0.0)
        deg = math.pi / 180.0
        m.setInteger([vr["mode"]], [1])
        m.setReal([vr["theta_s_0[%d]" % i] for i in (1, 2, 3)], [135.0 * deg, 135.5 * deg, 134.5 * deg])
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.newDiscreteStates()
        m.enterContinuousTimeMode()
        m.setReal([vr["v_ref[1]"], vr["v_ref[2]"]], [0.5, 0.5])
        nx = md.numberOfContinuousStates
        x = (ctypes.c_double * nx)()
        m.getContinuousStates(x, nx)
        knowns = [u.variable.derivative.valueReference for u in md.derivatives]
        knowns += [v.valueReference for v in md.modelVariables if v.causality == "input"]
        unknowns = [u.variable.valueReference for u in md.derivatives]
        unknowns += [v.valueReference for v in md.modelVariables if v.causality == "output"]
        first, whole = math.inf, math.inf
        for r in range(args.reps):
            x[0] += 1e-6            # a new state: nothing kept from the last one applies
            m.setContinuousStates(x, nx)
            t0 = time.perf_counter()
            m.getDirectionalDerivative(unknowns, [knowns[0]], [1.0])
            t1 = time.perf_counter()
            for k in knowns[1:]:
                m.getDirectionalDerivative(unknowns, [k], [1.0])
            t2 = time.perf_counter()
            first = min(first, t1 - t0)
            whole = min(whole, t2 - t0)
        m.terminate()
        m.freeInstance()
        print(json.dumps({"first_column_us": first * 1e6, "per_column_us": whole * 1e6 / len(knowns),
                          "columns": len(knowns), "unknowns": len(unknowns)}))
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    main()
