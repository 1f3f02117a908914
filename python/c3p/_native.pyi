"""Type stubs of the extension module c3p._native (the engine of the c3p package; use the
functions of ``c3p`` itself, which document units and arguments)."""
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
N_CASTERS: int
N_STATES: int
N_SLIP_STATES: int
MODELS: List[str]

_Run = Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], Tuple[int, int, int]]
_Failed = Tuple[str, Optional[_Run]]

class Params:
    """Parameters of a C3P run: every parameter of C3P.fmu by its FMI 2.0 name (SI units),
    defaults from robots/c3p.toml, checked when set (ValueError naming the parameter and its
    range). Groups as sequences (``theta_s_0=[...]``, ``v_0=[...]``, ``e_int_max=[...]``) or by
    element (``**{"theta_s_0[1]": 2.356}``). Immutable; ``replace`` makes a changed copy.
    ``model="c3p-slip"``: the slip model's, with ``mu`` (1) and ``v_c`` (m/s) besides."""

    def __init__(self, model: str = "c3p", **overrides: Any) -> None: ...
    @property
    def model(self) -> str:
        """``"c3p"`` or ``"c3p-slip"``."""
        ...
    def replace(self, **overrides: Any) -> "Params": ...
    def as_dict(self) -> Dict[str, Union[float, int]]: ...
    def __getitem__(self, name: str) -> Union[float, int, List[float]]: ...
    @staticmethod
    def info(model: str = "c3p") -> Dict[str, Tuple[str, Union[float, int], Union[float, int], Union[float, int], str]]:
        """``{name: (unit, default, min, max, description)}`` of every parameter."""
        ...
    def __eq__(self, other: object) -> bool: ...

def simulate(params: Params, t_end: float, t_start: float, output_interval: float,
             mode: Optional[int], tau: Any, reference: Any, rel_tol: Any, abs_tol: Any,
             max_step: Any, grid: str = "land") -> Union[_Run, _Failed]: ...
def _model_simulate(params: Params, t_end: float, t_start: float, output_interval: float,
                    mode: Optional[int], tau: Any, reference: Any, rel_tol: Any, abs_tol: Any,
                    max_step: Any) -> Union[_Run, _Failed]:
    """As ``simulate``, through the runtime's own ``c3p_model::simulate`` (for the tests)."""
    ...
def _integration_seconds(params: Params, t_end: float, t_start: float, output_interval: float,
                         mode: Optional[int], tau: Any, reference: Any, rel_tol: Any,
                         abs_tol: Any, max_step: Any, repeats: int) -> Tuple[float, int]:
    """Seconds (best of ``repeats``) and rhs evaluations of the bare integration (bench)."""
    ...
def simulate_many(params: List[Params], t_end: float, t_start: float, output_interval: float,
                  mode: Optional[int], tau: Any, reference: Any, rel_tol: Any, abs_tol: Any,
                  max_step: Any, threads: Optional[int],
                  progress: bool, grid: str = "land") -> List[Union[_Run, _Failed]]: ...
def rhs(x: npt.NDArray[np.float64], u: npt.NDArray[np.float64], params: Params,
        mode: Optional[int] = None) -> npt.NDArray[np.float64]: ...
def jacobian(x: npt.NDArray[np.float64], u: npt.NDArray[np.float64], params: Params,
             mode: Optional[int] = None) -> npt.NDArray[np.float64]: ...
def linearize(x: npt.NDArray[np.float64], u: npt.NDArray[np.float64], params: Params,
              mode: Optional[int] = None) -> List[npt.NDArray[np.float64]]: ...
def output_names() -> List[Tuple[str, str]]: ...
def state_names() -> List[Tuple[str, str]]: ...
def input_names(mode: int) -> List[Tuple[str, str]]: ...
def slip_output_names() -> List[Tuple[str, str]]: ...
def slip_state_names() -> List[Tuple[str, str]]: ...
def _bare_rhs_seconds(x: npt.NDArray[np.float64], u: npt.NDArray[np.float64], params: Params,
                      mode: Optional[int] = None, repeats: int = 5) -> float: ...
