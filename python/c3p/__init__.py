"""c3p — the C3P caster-wheeled holonomic robot for numpy.

The model runtime of C3P.fmu (the same Rust code: the generated equations, the PI velocity loop
with damped inverse dynamics, the adaptive Dormand-Prince solver) without FMI:

* ``Params(**overrides)`` — every parameter of C3P.fmu by its FMI 2.0 name, checked;
* ``simulate(p, t_end, ...)`` — a run sampled on an output grid: by default (``grid="dense"``)
  from the integrator's continuous extension, the solver stopping only where an input changes;
  with ``grid="land"`` the solver stops at every sample, bit for bit C3P.fmu's Co-Simulation
  outputs on the same communication grid;
* ``simulate_many(params, t_end, ...)`` — many runs on native threads;
* ``rhs``, ``jacobian``, ``linearize`` — the Model Exchange right-hand side and its exact
  Jacobians (from the symbolic derivation), over a leading batch axis.

Two models from the same robot (``models()``): ``"c3p"``, the no-slip C3P of C3P.fmu, and
``"c3p-slip"`` (c3p-model.md §11), its wheels held by regularised Coulomb friction instead of
the no-slip constraints (9 free coordinates, parameters ``mu`` and ``v_c`` besides C3P.fmu's),
integrated by Rodas4 on its exact Jacobian; in mode 1 its loop sees the velocity of eq. (5)
from the wheel and steering rates, as a real robot does. ``c3p.Params(model="c3p-slip",
mu=0.2)`` selects it; ``simulate``, ``simulate_many``, ``rhs``, ``jacobian`` and ``linearize`` follow the
model of their parameters.

Units are SI throughout: m, rad, s, kg, kg.m2, N.m; platform vectors (x, y, phi) are in the
world frame unless named ``_body``. The names are those of C3P.fmu (``theta_s[1]``, ``v[2]``);
``output_names()``, ``state_names()`` and ``input_names(mode)`` list them with their units.
The GIL is released while the runtime runs.

>>> import c3p
>>> p = c3p.Params(mode=1, theta_s_0=[2.356, 2.365, 2.347])
>>> res = c3p.simulate(p, 2.0, reference={"v_ref": [0.5, 0.5, 0.0]})
>>> float(res["time"][-1]), res["theta_s[1]"].shape
(2.0, (401,))
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import Params

__version__: str = _native.__version__
__all__ = [
    "Params", "Result", "RunError", "SimulationError", "simulate", "simulate_many", "rhs",
    "jacobian", "linearize", "models", "output_names", "state_names", "input_names",
    "__version__",
]

#: The models in this wheel: the no-slip C3P and the slip model (c3p-model.md §11).
_MODELS = tuple(_native.MODELS)

_NAMES = {"c3p": [n for n, _ in _native.output_names()],
          "c3p-slip": [n for n, _ in _native.slip_output_names()]}
_INDEX = {m: {n: j for j, n in enumerate(names)} for m, names in _NAMES.items()}


def models() -> List[str]:
    """Names of the generated models in this wheel: ``"c3p"`` (the no-slip C3P) and
    ``"c3p-slip"`` (its wheels on friction contacts, c3p-model.md §11)."""
    return list(_MODELS)


def output_names(model: str = "c3p") -> List[Tuple[str, str]]:
    """``[(name, unit)]`` of every output, FMI 2.0 names. ``"c3p"``: the order of C3P.fmu's
    variable table (its outputs, then the locals ``v_ref_eff[k]``, ``e_int[k]``,
    ``der(e_int[k])``); ``"c3p-slip"``: those that apply, and ``v_sensed`` (eq. 5),
    ``slip_residual[1..6]`` (its residual, wheels first) and ``slip_indicator`` (its norm, rad/s),
    ``slip_long``/``slip_lat`` (m/s), ``friction_force_long``/``friction_force_lat`` (N),
    ``power_slip`` (W)."""
    _check_model(model)
    return list(_native.slip_output_names() if model == "c3p-slip" else _native.output_names())


def state_names(model: str = "c3p") -> List[Tuple[str, str]]:
    """``[(name, unit)]`` of the continuous states in Model Exchange order: ``"c3p"``: X, Y, phi,
    theta_s[1..3], theta_x[1..3], v[1..3], e_int[1..3]; ``"c3p-slip"``: X, Y, phi,
    theta_s[1..3], theta_x[1..3], v[1..3] (the true velocity), theta_s_dot[1..3],
    theta_x_dot[1..3], e_int[1..3]."""
    _check_model(model)
    return list(_native.slip_state_names() if model == "c3p-slip" else _native.state_names())


def input_names(mode: int = 0, model: str = "c3p") -> List[Tuple[str, str]]:
    """``[(name, unit)]`` of the inputs ``u`` of ``rhs``/``jacobian``/``linearize``:
    ``tau[1..3]`` (N.m) in mode 0; ``tau, v_ref, a_ref`` (9) in mode 1."""
    _check_model(model)
    _check_mode(mode)
    return list(_native.input_names(int(mode)))


def _check_model(model: str) -> None:
    if model not in _MODELS:
        raise ValueError(f"unknown model {model!r}; this wheel has {', '.join(map(repr, _MODELS))}")


def _check_mode(mode: Any) -> Optional[int]:
    if mode is None:
        return None
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or int(mode) not in (0, 1):
        raise ValueError(f"mode must be 0 (torque input) or 1 (velocity loop), got {mode!r}")
    return int(mode)


def _check_params(p: Any, what: str = "p") -> None:
    if not isinstance(p, Params):
        raise TypeError(f"{what} must be a c3p.Params, got {type(p).__name__}")


def _model_of(p: Params, model: Optional[str], what: str = "p") -> str:
    """The model of a call: p's; ``model``, when given, must be it."""
    if model is not None:
        _check_model(model)
        if model != p.model:
            raise ValueError(f"model={model!r} but {what} are parameters of {p.model!r}: "
                             f"c3p.Params(model={model!r}, ...)")
    return p.model


class SimulationError(RuntimeError):
    """A run that could not go on: the solver could not meet the tolerance within its step
    limits (the FMU's fmi2Discard), or an output became non-finite. ``result`` holds the
    samples up to the failure (a ``Result``, or None)."""

    def __init__(self, reason: str, result: Optional["Result"] = None):
        super().__init__(reason)
        self.reason = reason
        self.result = result


class RunError(Exception):
    """A failed run of ``simulate_many`` in its slot of the results: ``index`` is its position,
    ``reason`` why it failed, ``result`` the samples up to the failure (or None)."""

    def __init__(self, index: int, reason: str, result: Optional["Result"] = None):
        super().__init__(index, reason)
        self.index = index
        self.reason = reason
        self.result = result

    def __repr__(self) -> str:
        return f"c3p.RunError({self.index}, {self.reason!r})"

    def __str__(self) -> str:
        return f"run {self.index}: {self.reason}"


class Result:
    """The sampled outputs of a run, by FMI 2.0 name.

    ``res["time"]`` the grid times (s); ``res["X"]``, ``res["theta_s[1]"]``, … each output as a
    1-D numpy array over the grid (the units of ``output_names()``); ``res["theta_s"]`` a group
    as a ``(n, 3)`` array. ``res.names`` the output names; ``res.stats`` the solver's counts
    (``steps``: accepted internal steps, ``rejected_steps``, ``rhs_evaluations``);
    ``res.to_pandas()`` a DataFrame indexed by time (needs pandas)."""

    __slots__ = ("_time", "_data", "stats", "model", "_names", "_index")

    def __init__(self, time: np.ndarray, data: np.ndarray, stats: Tuple[int, int, int],
                 model: str = "c3p"):
        self._time = time
        self._data = data
        #: The model that ran (``"c3p"`` or ``"c3p-slip"``).
        self.model = model
        self._names = _NAMES[model]
        self._index = _INDEX[model]
        for a in (time, data):
            a.flags.writeable = False
        steps, rejected, evaluations = stats
        self.stats: Dict[str, int] = {
            "steps": int(steps), "rejected_steps": int(rejected), "rhs_evaluations": int(evaluations)}

    @property
    def names(self) -> List[str]:
        """The output names (FMI 2.0), in the order of ``output_names(model)``."""
        return list(self._names)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self._time
        j = self._index.get(name)
        if j is not None:
            return self._data[j]
        rows = [self._index[f"{name}[{i}]"] for i in range(1, 10) if f"{name}[{i}]" in self._index]
        if rows:
            return self._data[rows].T
        raise KeyError(f"no output {name!r}; the outputs are time, {', '.join(self._names)}")

    def __contains__(self, name: object) -> bool:
        return name == "time" or name in self._index

    def __len__(self) -> int:
        return len(self._time)

    def keys(self) -> List[str]:
        return ["time"] + list(self._names)

    def as_dict(self) -> Dict[str, np.ndarray]:
        """``{name: array}`` of the time and every output."""
        return {k: self[k] for k in self.keys()}

    def to_pandas(self):
        """The outputs as a ``pandas.DataFrame`` indexed by ``time`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Result.to_pandas() needs pandas: pip install pandas") from e
        df = pd.DataFrame(self._data.T.copy(), columns=self._names)
        df.index = pd.Index(self._time.copy(), name="time")
        return df

    def __repr__(self) -> str:
        t = self._time
        span = f"{t[0]:g}..{t[-1]:g} s" if len(t) else "empty"
        return f"<c3p.Result ({self.model}): {len(t)} points, {span}, {len(self._names)} outputs, {self.stats}>"


Torques = Union[Sequence[float], np.ndarray, Callable[[float, Dict[str, float]], Sequence[float]]]
Reference = Union[Mapping[str, Sequence[float]], Callable[[float], Optional[Mapping[str, Sequence[float]]]]]


def _outcome(item: tuple, model: str = "c3p") -> Union[Result, Tuple[str, Optional[Result]]]:
    if len(item) == 3:
        return Result(*item, model=model)
    reason, partial = item
    return reason, (Result(*partial, model=model) if partial is not None else None)


def _check_grid(grid: str) -> str:
    if grid not in ("dense", "land"):
        raise ValueError(f'grid = {grid!r} must be "dense" (samples from the continuous '
                         f'extension) or "land" (the solver stops at every sample)')
    return grid


def simulate(p: Params, t_end: float, *, model: Optional[str] = None, mode: Optional[int] = None,
             tau: Optional[Torques] = None, reference: Optional[Reference] = None,
             output_interval: float = 0.005, t_start: float = 0.0,
             rel_tol: Optional[float] = None, abs_tol: Optional[float] = None,
             max_step: Optional[float] = None, grid: str = "dense") -> Result:
    """Simulates the C3P from ``t_start`` to ``t_end`` (s) on the output grid of step
    ``output_interval`` (s), with the runtime and solver of C3P.fmu. With ``grid="land"`` it runs
    as a Co-Simulation master drives C3P.fmu with that communication step: on the same grid with
    the same settings the outputs are the FMU's (to round-off: bit for bit).

    p: the parameters (``c3p.Params``); ``mode`` (0 torque input, 1 velocity loop), ``rel_tol``,
        ``abs_tol`` (1) and ``max_step`` (s) override p's when given.
    model: the model of p (``p.model``; given, it must be that). The slip model
        (``Params(model="c3p-slip")``) runs on the same grid with Rodas4 on its exact Jacobian.
    tau: mode 0, the wheel torques (N.m): a sequence of 3 set at ``t_start`` and held, or a
        callable ``tau(t, outputs) -> 3 torques`` called at every grid point with the outputs
        there before the new inputs (``{name: float}``); None: zero torques.
    reference: mode 1, ``{"v_ref": [vx, vy, wz], "a_ref": [ax, ay, az]}`` (m/s, m/s, rad/s;
        m/s2, m/s2, rad/s2) set at ``t_start`` and held as in the FMU (the reference in effect is
        ``v_ref + a_ref (t - t_set)``), or a callable ``reference(t) -> dict or None`` called at
        every grid point (what it returns is set there; None sets nothing); None: at rest.
    Grid points: ``t_k = t_start + k output_interval``, the last exactly ``t_end``.
    grid: ``"dense"`` (default, the fast one): the solver takes the steps its tolerance needs and
        the outputs at the grid points come from the integrator's continuous extension (DOPRI5's
        of order 4, Rodas4's of order 3 for the slip model); it stops only where an input changes
        (a constant input: never; a ``reference`` callable is asked at every grid point before
        the run and a stop is made where what it returns changes the reference function of t).
        The same ODE as ``"land"``, other internal steps: the outputs agree within the
        tolerance's scale, not bit for bit; the anti-windup's hold acts after every internal
        step instead of at every grid point. A ``tau(t, outputs)`` callable reads the outputs,
        so it lands whatever ``grid`` says. ``"land"``: the solver stops at every grid point
        (C3P.fmu's Co-Simulation; ``res.stats`` counts a step per grid point at least).

    Returns a ``Result``: ``res["time"]``, ``res["X"]``, ``res["theta_s[1]"]``, … (numpy
    arrays over the grid, outputs after the inputs of each point), ``res.names``, ``res.stats``.
    Raises ValueError for bad arguments (naming the argument and its range), the callable's own
    exception if it raises, and ``SimulationError`` if the solver cannot go on (with the samples
    up to there in ``.result``)."""
    _check_params(p)
    model = _model_of(p, model)
    item = _native.simulate(p, float(t_end), float(t_start), float(output_interval),
                            _check_mode(mode), tau, reference, rel_tol, abs_tol, max_step,
                            _check_grid(grid))
    out = _outcome(item, model)
    if isinstance(out, Result):
        return out
    raise SimulationError(*out)


def simulate_many(params: Sequence[Params], t_end: float, *,
                  initial: Optional[Sequence[Mapping[str, Any]]] = None,
                  threads: Optional[int] = None, progress: bool = True,
                  model: Optional[str] = None, mode: Optional[int] = None,
                  tau: Optional[Torques] = None, reference: Optional[Reference] = None,
                  output_interval: float = 0.005, t_start: float = 0.0,
                  rel_tol: Optional[float] = None, abs_tol: Optional[float] = None,
                  max_step: Optional[float] = None, grid: str = "dense") -> List[Union[Result, RunError]]:
    """Runs ``simulate(p, t_end, **kwargs)`` for every ``p`` of ``params`` on native threads
    (``threads``; None: all cores), the GIL released; the results are identical to a loop of
    ``simulate``, bit for bit, whatever the thread count.

    initial: optional, one mapping per run of parameter overrides (by the names of ``Params``,
        e.g. ``{"theta_s_0": [...], "v_0": [...]}``) applied to that run's parameters.
    progress: a line on stderr counting the finished runs (only when stderr is a terminal).
    The other keywords are those of ``simulate``, the same for every run (a callable input takes
    the GIL at each of its grid points, so such runs do not run in parallel).

    Returns a list in the order of ``params``: a ``Result`` per run, or a ``RunError(index,
    reason)`` in the slot of a run that failed (the others complete). Raises ValueError at once
    for arguments that no run can use."""
    params = list(params)
    for i, p in enumerate(params):
        _check_params(p, f"params[{i}]")
        _model_of(p, model, f"params[{i}]")
    if initial is not None:
        initial = list(initial)
        if len(initial) != len(params):
            raise ValueError(f"initial has {len(initial)} entries for {len(params)} runs")
        runs = []
        for i, (p, init) in enumerate(zip(params, initial)):
            try:
                runs.append(p.replace(**dict(init or {})))
            except ValueError as e:
                raise ValueError(f"initial[{i}]: {e}") from None
        params = runs
    if threads is not None and (isinstance(threads, bool) or int(threads) != threads or threads < 1):
        raise ValueError(f"threads must be a positive integer or None (all cores), got {threads!r}")
    items = _native.simulate_many(params, float(t_end), float(t_start), float(output_interval),
                                  _check_mode(mode), tau, reference, rel_tol, abs_tol, max_step,
                                  None if threads is None else int(threads), bool(progress),
                                  _check_grid(grid))
    out: List[Union[Result, RunError]] = []
    for i, item in enumerate(items):
        r = _outcome(item, params[i].model)
        out.append(r if isinstance(r, Result) else RunError(i, *r))
    return out


def _points(x: Any, u: Any) -> Tuple[np.ndarray, np.ndarray]:
    try:
        xa = np.ascontiguousarray(x, dtype=np.float64)
        ua = np.ascontiguousarray(u, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"x and u must be arrays of real numbers: {e}") from None
    return xa, ua


def rhs(x: Any, u: Any, p: Params, *, model: Optional[str] = None, mode: Optional[int] = None) -> np.ndarray:
    """The Model Exchange right-hand side of C3P.fmu: ``dx/dt = f(x, u)``.

    x: ``(..., 15)`` the continuous states in ME order (``state_names()``: m, rad, m/s, …);
        for the slip model ``(..., 21)`` (``state_names("c3p-slip")``).
    u: ``(..., 3)`` the torques tau (N.m) in mode 0; ``(..., 9)`` ``[tau, v_ref, a_ref]`` in
        mode 1 (m/s, rad/s; m/s2, rad/s2; the reference is not extrapolated, as in ME).
    x and u have the same leading (batch) shape, or one of them is a single point.
    mode: None takes p's; model: p's (given, it must be that). Returns ``(..., 15)`` (slip
    model: ``(..., 21)``): the derivatives of the states."""
    _check_params(p)
    _model_of(p, model)
    return _native.rhs(*_points(x, u), p, _check_mode(mode))


def jacobian(x: Any, u: Any, p: Params, *, model: Optional[str] = None, mode: Optional[int] = None) -> np.ndarray:
    """The exact Jacobian of ``rhs``: ``(..., n, n + n_u)`` = ``[d rhs/dx | d rhs/du]`` (n = 15,
    or 21 for the slip model), from the symbolic derivation (no finite differences); arguments
    as for ``rhs``."""
    _check_params(p)
    _model_of(p, model)
    return _native.jacobian(*_points(x, u), p, _check_mode(mode))


def linearize(x: Any, u: Any, p: Params, *, model: Optional[str] = None, mode: Optional[int] = None
              ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The exact linearization at ``(x, u)``: ``A = d rhs/dx (..., 15, 15)``,
    ``B = d rhs/du (..., 15, n_u)``, ``C = d y/dx (..., n_y, 15)``, ``D = d y/du (..., n_y, n_u)``
    with ``y`` the outputs in the order of ``output_names()``; arguments as for ``rhs``. For the
    slip model the states and outputs are its own (21 and ``output_names("c3p-slip")``)."""
    _check_params(p)
    _model_of(p, model)
    a, b, c, d = _native.linearize(*_points(x, u), p, _check_mode(mode))
    return a, b, c, d
