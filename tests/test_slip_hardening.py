"""C3Pslip.fmu against hostile callers and careful importers (issue 29), through fmpy: its
ModelStructure is the exact linearization's (no dependency left out that the independent sympy
reference shows, none listed that is zero everywhere; a_ref[1] used to be listed for
der(e_int[1]) from the Co-Simulation extrapolation), and the library runs on the thread stack
that fmu-interface.md states for it."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from slip_fmu_helpers import (DERIVATIVES, KNOWNS, point, ref_derivative_jacobian,
                              ref_output_jacobian, ref_outputs)

POINTS = [(k, mode, slip) for k, slip in enumerate((1.0, 0.1, 1e-3, 0.3)) for mode in (0, 1)]


def _declared(lst):
    return {u.variable.name: {d.name for d in (u.dependencies or [])} for u in lst}


def _observed(names, jacobian_of):
    """Per unknown: the knowns whose entry is nonzero at one of POINTS (row-scaled 1e-12: what
    vanishes mathematically may be round-off in floating point)."""
    seen = {n: set() for n in names}
    for k, mode, slip in POINTS:
        c = point(k, mode, slip)
        J = jacobian_of(c)
        scale = np.max(np.abs(J), axis=1, keepdims=True)
        nz = np.abs(J) > 1e-12 * np.maximum(scale, 1e-300)
        for i, n in enumerate(names):
            seen[n] |= {KNOWNS[j] for j in np.flatnonzero(nz[i])}
    return seen


@pytest.mark.parametrize("section", ["Derivatives", "Outputs"])
def test_model_structure_is_the_exact_linearization(slip_fmu, section):
    md = slip_fmu.md
    lst = md.derivatives if section == "Derivatives" else md.outputs
    decl = _declared(lst)
    if section == "Derivatives":
        names = [u.variable.name for u in lst]
        assert names == DERIVATIVES
        obs = _observed(names, ref_derivative_jacobian)
    else:
        _, y = ref_outputs(point(0, 0, 1.0))
        names = [u.variable.name for u in lst if u.variable.name in y]
        assert len(names) >= len(lst) - 2, sorted(set(decl) - set(names))
        obs = _observed(names, lambda c: np.real(ref_output_jacobian(c, names)))
    problems = []
    for n in names:
        extra, missing = decl[n] - obs[n], obs[n] - decl[n]
        if extra:
            problems.append(f"{n}: declared but zero at every point: {sorted(extra)}")
        if missing:
            problems.append(f"{n}: nonzero but not declared: {sorted(missing)}")
    assert not problems, f"{section}: {len(problems)} mismatches\n" + "\n".join(problems)


def test_no_false_dependency_of_the_integrator_on_a_ref(slip_fmu):
    decl = _declared(slip_fmu.md.derivatives)
    for k in (1, 2, 3):
        assert not {f"a_ref[{j}]" for j in (1, 2, 3)} & decl[f"der(e_int[{k}])"], decl[f"der(e_int[{k}])"]


# The stack a thread needs to run every call of C3Pslip.fmu, as fmu-interface.md states it
# (measured: 80 KiB suffice on a Python thread, 72 KiB do not; C3P.fmu needs 32 KiB).
STATED_STACK_KIB = {"C3Pslip": 128, "C3P": 32}

_SESSION = textwrap.dedent("""
    import ctypes, math, sys, threading
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    path, kib = sys.argv[1], int(sys.argv[2])
    md = read_model_description(path)
    d = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    done = []
    def session():
        # the first instantiate of a load computes the GUID (the slip model's sampled structure)
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="cs")
        s.instantiate(); s.setupExperiment(startTime=0.0)
        s.setInteger([vr["mode"]], [1])
        s.setReal([vr["theta_s_0[%d]" % i] for i in (1, 2, 3)], [math.radians(a) for a in (135, 135.5, 134.5)])
        s.enterInitializationMode(); s.exitInitializationMode()
        s.setReal([vr["v_ref[1]"], vr["v_ref[2]"]], [0.5, 0.5])
        for k in range(20):
            s.doStep(0.01 * k, 0.01)
        s.getReal(outs)
        s.getDirectionalDerivative(outs, [vr["v_ref[1]"]], [1.0])
        st = s.getFMUstate(); s.setFMUstate(st); s.freeFMUstate(st)
        s.terminate(); s.freeInstance()
        m = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName="me")
        m.instantiate(); m.setupExperiment(startTime=0.0); m.setInteger([vr["mode"]], [1])
        m.enterInitializationMode(); m.exitInitializationMode()
        m.newDiscreteStates(); m.enterContinuousTimeMode()
        nx = md.numberOfContinuousStates
        dx = (ctypes.c_double * nx)()
        m.getDerivatives(dx, nx)
        der = [u.variable.valueReference for u in md.derivatives]
        for u in md.derivatives:
            m.getDirectionalDerivative(der + outs, [u.variable.derivative.valueReference], [1.0])
        m.terminate(); m.freeInstance()
        done.append(True)
    threading.stack_size(kib * 1024)
    t = threading.Thread(target=session)
    t.start(); t.join()
    sys.exit(0 if done else 3)
""")


@pytest.mark.parametrize("which", ["C3Pslip", "C3P"])
def test_every_call_runs_on_the_stated_thread_stack(which, slip_fmu_file, fmu_file):
    path = slip_fmu_file if which == "C3Pslip" else fmu_file
    r = subprocess.run([sys.executable, "-c", _SESSION, str(path), str(STATED_STACK_KIB[which])],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{which} on a {STATED_STACK_KIB[which]} KiB thread: exit {r.returncode}\n{r.stderr[-2000:]}"
