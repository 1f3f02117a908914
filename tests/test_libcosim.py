"""A third FMI importer that we did not write: libcosim of the Open Simulation Platform (its C
library through `libcosimpy`, pinned in requirements.txt) loads C3P.fmu, runs fig9p and a torque
case, and agrees with fmpy driving the same FMU step by step at the same communication points;
two C3P instances in one libcosim execution do not disturb each other (each equals its solo run).

libcosim counts time in integer nanoseconds and passes currentCommunicationPoint and
communicationStepSize as doubles converted from them (e.g. a 10 ms step arrives as
0.009999999999999787 s), while fmpy here passes k*h and h; the FMU lands exactly on every
communication point, so the two agree to round-off (asserted: 1e-9 relative, with values below 1
compared absolutely).

libcosim reads modelDescription.xml through FMI Library (FMIL, also the XML reader of OpenModelica,
PyFMI and the FMI Compliance Checker) and passes FMIL's messages to its own log, which it writes to
the process's stdout from C. Every libcosim run here captures that log (file descriptors 1 and 2
redirected around it) and fails on any FMIL warning or error; FMIL must also report that it found
both interfaces ("Found model identifiers for ModelExchange and CoSimulation"). A negative control
shows that the capture sees FMIL's complaint about a C3P.fmu copy with the old element order
(CoSimulation before ModelExchange: FMIL skips the ModelExchange, issue 23 item 1).

libcosimpy 0.0.6 reads FMI 1.0 and 2.0 only: it refuses C3P3.fmu ("Unsupported FMI version", before
FMIL parses the XML), so FMIL's verdict here covers C3P.fmu; a test pins the refusal, so a
libcosimpy that reads FMI 3.0 shows up. (libcosimpy does not check the refusal: passing the
refused slave to `add_local_slave` dereferences NULL and crashes the process.)
"""
from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import tempfile
import zipfile

import numpy as np
import pytest

# Not importorskip: libcosimpy is in tests/requirements.txt, so its absence is a failure.
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy._internal import get_last_error_message

OUTPUTS = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]", "theta_s[2]", "theta_s[3]",
           "theta_x[1]", "tau_applied[1]", "tau_applied[2]", "tau_applied[3]", "kinetic_energy"]
TOL = 1e-9
STEP_NS = 10_000_000  # 10 ms communication steps

# name -> (parameters, inputs held from initialization on, t_end [s]); angles in rad.
SCENARIOS = {
    # c3p-model.md §7 fig9p: velocity loop, casters near the unstable 135° equilibrium.
    "fig9p": (
        {"mode": 1, "theta_s_0[1]": math.radians(135.0), "theta_s_0[2]": math.radians(135.5),
         "theta_s_0[3]": math.radians(134.5)},
        {"v_ref[1]": 0.5, "v_ref[2]": 0.5, "v_ref[3]": 0.0},
        8.0,
    ),
    # mode 0: constant wheel torques.
    "torque": (
        {"mode": 0, "theta_s_0[1]": math.radians(45.0), "theta_s_0[2]": math.radians(-45.0),
         "theta_s_0[3]": math.radians(90.0)},
        {"tau[1]": 0.5, "tau[2]": -0.3, "tau[3]": 0.2},
        3.0,
    ),
}


def n_steps(name: str) -> int:
    return round(SCENARIOS[name][2] * 1e9 / STEP_NS)


# FMIL's messages in libcosim's log: "[<level>] [FMI Library: <module>] <text>".
FMIL_LINE = re.compile(r"\[(trace|debug|info|warning|error|fatal)\]\s+\[FMI Library: [^]]*\] (.*)")
FMIL_FOUND_BOTH = "Found model identifiers for ModelExchange and CoSimulation"
FMIL_OLD_ORDER = "XML element 'ModelExchange' cannot be placed after element 'CoSimulation', skipping"


class CapturedLog:
    text = ""


@contextlib.contextmanager
def captured_output():
    """Everything written to file descriptors 1 and 2 inside the block (libcosim's log, from C),
    in `.text` afterwards; the descriptors are restored on exit."""
    log = CapturedLog()
    with tempfile.TemporaryFile() as f:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = {fd: os.dup(fd) for fd in (1, 2)}
        try:
            for fd in saved:
                os.dup2(f.fileno(), fd)
            yield log
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            f.seek(0)
            log.text = f.read().decode(errors="replace")


def fmil_messages(log: str, levels=("warning", "error", "fatal")) -> list[str]:
    """FMIL's messages at `levels` in a captured libcosim log."""
    return [m.group(0) for m in map(FMIL_LINE.search, log.splitlines()) if m and m.group(1) in levels]


def assert_fmil_content(log: str, what: str):
    """FMIL read the description without a warning or error and found both interfaces."""
    bad = fmil_messages(log)
    assert not bad, f"{what}: FMIL complains about the description:\n" + "\n".join(bad)
    assert FMIL_FOUND_BOTH in log, \
        f"{what}: FMIL did not report both interfaces (log level INFO). Captured log:\n{log}"


def load_libcosim(fmu_file: str, ex: CosimExecution, instance_name: str) -> tuple[CosimLocalSlave, int]:
    """Adds one slave of `fmu_file` to `ex` at log level INFO (FMIL's report of the interfaces
    is an INFO message); returns the slave (keep it alive as long as the execution) and its
    index."""
    log_output_level(CosimLogLevel.INFO)
    try:
        s = CosimLocalSlave(fmu_path=fmu_file, instance_name=instance_name)
        # a NULL slave would crash add_local_slave
        assert s.ptr(), f"libcosim refused {fmu_file}: {get_last_error_message()}"
        return s, ex.add_local_slave(local_slave=s)
    finally:
        log_output_level(CosimLogLevel.WARNING)


def run_libcosim(fmu_file: str, names: list[str]) -> dict[str, np.ndarray]:
    """One libcosim execution with one C3P slave per scenario name; returns per name the
    outputs after every communication step (rows 1..n). Fails if FMIL, in libcosim's log of the
    whole run, complains about the description or misses an interface."""
    with captured_output() as log:
        rows = _run_libcosim(fmu_file, names)
    print(log.text, end="")  # back to pytest's capture, shown for a failing test
    assert_fmil_content(log.text, f"libcosim run of {', '.join(names)}")
    return rows


def _run_libcosim(fmu_file: str, names: list[str]) -> dict[str, np.ndarray]:
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=STEP_NS)
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(observer=obs)
    slaves, idx, refs = [], {}, {}
    for k, name in enumerate(names):
        s, i = load_libcosim(fmu_file, ex, f"c3p_{k}_{name}")
        slaves.append(s)  # keep alive as long as the execution
        assert i >= 0, f"libcosim refused the FMU for {name}"
        idx[name] = i
        vr = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
        params, inputs, _ = SCENARIOS[name]
        for var, val in {**params, **inputs}.items():
            ok = (ex.integer_initial_value(i, vr[var], int(val)) if var == "mode"
                  else ex.real_initial_value(i, vr[var], float(val)))
            assert ok, f"libcosim: initial value {var} = {val} refused"
        refs[name] = [vr[o] for o in OUTPUTS]
    rows: dict[str, list] = {n: [] for n in names}
    for _ in range(max(n_steps(n) for n in names)):
        assert ex.step(1), f"libcosim step failed: {ex.status()}"
        for n in names:
            if len(rows[n]) < n_steps(n):
                rows[n].append(obs.last_real_values(idx[n], refs[n]))
    assert ex.status().error_code == 0, ex.status()  # CosimErrorCode.SUCCESS
    ex.stop()
    return {n: np.array(r) for n, r in rows.items()}


def run_fmpy(fmu, name: str) -> np.ndarray:
    params, inputs, _ = SCENARIOS[name]
    h = STEP_NS * 1e-9
    inst = fmu.instance(name=f"c3p-fmpy-{name}", logging=False)
    try:
        inst.initialize(params, inputs)
        rows = []
        for k in range(n_steps(name)):
            inst.s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(inst.get(OUTPUTS))
    finally:
        inst.free()
    return np.array(rows)


def max_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| / max(|a|, |b|, 1)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    return float((np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), 1.0)).max())


@pytest.fixture(scope="module")
def solo(fmu_file):
    return {n: run_libcosim(fmu_file, [n])[n] for n in SCENARIOS}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_libcosim_agrees_with_fmpy(solo, fmu, name):
    data = solo[name]
    assert data.shape == (n_steps(name), len(OUTPUTS))
    assert np.all(np.isfinite(data))
    ref = run_fmpy(fmu, name)
    d = max_diff(data, ref)
    print(f"{name}: {data.size} values, {int(np.count_nonzero(data != ref))} not bit-identical, "
          f"max diff {d:.3g}")
    assert d <= TOL, f"{name}: libcosim vs fmpy differ by {d:.3g} > {TOL}"
    # The run went somewhere.
    assert math.hypot(data[-1, 0], data[-1, 1]) > 0.1


def test_libcosim_fig9p_outcome(solo):
    """fig9p through libcosim ends as §7 says: the casters flipped to ≡ -45° (mod 360°) and the
    platform follows v_ref = (0.5, 0.5)."""
    last = solo["fig9p"][-1]
    for i in range(3):
        a = math.degrees(last[OUTPUTS.index(f"theta_s[{i + 1}]")])
        assert abs(((a + 45.0 + 180.0) % 360.0) - 180.0) < 0.5, a
    assert abs(last[OUTPUTS.index("v[1]")] - 0.5) < 1e-2
    assert abs(last[OUTPUTS.index("v[2]")] - 0.5) < 1e-2


def test_two_instances_in_one_execution_are_independent(solo, fmu_file):
    """fig9p and the torque case as two slaves of one execution (libcosim steps them on its
    worker threads): each trajectory equals its solo run bit for bit."""
    both = run_libcosim(fmu_file, ["fig9p", "torque"])
    for name in SCENARIOS:
        assert both[name].shape == solo[name].shape
        n_diff = int(np.count_nonzero(both[name] != solo[name]))
        assert n_diff == 0, f"{name}: {n_diff} values differ with a second instance beside it " \
                            f"(max diff {max_diff(both[name], solo[name]):.3g})"


def old_order_copy(fmu_file: str, out: str) -> str:
    """A copy of C3P.fmu whose modelDescription.xml has CoSimulation before ModelExchange (the
    order before issue 23 item 1), everything else unchanged."""
    with zipfile.ZipFile(fmu_file) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                xml = data.decode()
                me = re.search(r"[ \t]*<ModelExchange\b[^>]*/>\n", xml).group(0)
                cs = re.search(r"[ \t]*<CoSimulation\b[^>]*/>\n", xml).group(0)
                swapped = xml.replace(me, "").replace(cs, cs + me)
                assert swapped.index("<CoSimulation") < swapped.index("<ModelExchange"), "not swapped"
                data = swapped.encode()
            dst.writestr(item, data)
    return out


def load_log(fmu_file: str) -> tuple[int, str]:
    """Loads `fmu_file` into a fresh libcosim execution; returns the slave index and the captured
    log of the load."""
    with captured_output() as log:
        ex = CosimExecution.from_step_size(step_size=STEP_NS)
        s, i = load_libcosim(fmu_file, ex, "c3p")
        del s, ex
    print(log.text, end="")
    return i, log.text


def test_fmil_reads_the_description_without_complaint(fmu_file):
    i, log = load_log(fmu_file)
    assert i >= 0
    assert_fmil_content(log, "C3P.fmu")


def test_fmil_complains_about_the_old_element_order(fmu_file, tmp_path):
    """Negative control: the capture sees FMIL skip the ModelExchange of a copy with the old
    order, and then no report of both interfaces (libcosim still loads its Co-Simulation)."""
    i, log = load_log(old_order_copy(fmu_file, str(tmp_path / "C3P.fmu")))
    assert i >= 0, "libcosim loads the Co-Simulation of the old order"
    assert any(FMIL_OLD_ORDER in m for m in fmil_messages(log, levels=("error",))), \
        f"FMIL's complaint not in the captured log:\n{log}"
    assert FMIL_FOUND_BOTH not in log
    with pytest.raises(AssertionError, match="FMIL complains about the description"):
        assert_fmil_content(log, "old order")


def test_libcosim_refuses_fmi3(fmu3_file):
    """libcosimpy 0.0.6 reads FMI 1.0 and 2.0 only, so FMIL's verdict on C3P3.fmu cannot be had
    through it. If this fails, libcosim reads FMI 3.0: check C3P3.fmu like C3P.fmu above."""
    with captured_output() as log:
        s = CosimLocalSlave(fmu_path=fmu3_file, instance_name="c3p3")
    print(log.text, end="")
    assert not s.ptr(), "libcosim now reads C3P3.fmu (FMI 3.0): add its FMIL check"
    assert "Unsupported FMI version" in get_last_error_message()
