"""Parameter set of the C3P model (spec c3p-model.md §3; names of fmu-interface.md), read from
the robot description robots/c3p.toml."""
from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import asdict, dataclass, field, make_dataclass, replace

import numpy as np

# The one source of the parameters' names, defaults and ranges is the robot description
# robots/c3p.toml (the generator's input, not the code under test); test_static.py checks its
# defaults against the values of spec c3p-model.md §3.
ROBOT = pathlib.Path(__file__).resolve().parents[2] / "robots" / "c3p.toml"
_DESC = tomllib.loads(ROBOT.read_text())
_PHYS = _DESC["parameters"]["physical"]
_RUNTIME = _DESC["parameters"]["runtime"]

ALPHA = tuple(math.radians(c["alpha_deg"]) for c in _DESC["casters"])  # hip angles (structural)
PHYSICAL = tuple(_PHYS)                          # names of the physical parameters, in order
RANGES = {n: tuple(v["range"]) for n, v in {**_PHYS, **_RUNTIME}.items() if "range" in v}
UNITS = {n: v["unit"] for n, v in {**_PHYS, **_RUNTIME}.items()}


@dataclass(frozen=True)
class _Base:
    # derived leg constants (spec §3)
    @property
    def k_w(self) -> float:
        return self.m_w + self.m_l + self.I_wx / self.r**2

    @property
    def k_a(self) -> float:
        return self.m_l * (1.0 - self.e_l) ** 2 + (self.I_l + self.I_wz) / self.d**2

    @property
    def k_c(self) -> float:
        return self.m_l * (1.0 - self.e_l) / self.d

    def as_dict(self) -> dict:
        return asdict(self)

    def with_(self, **kw) -> "Params":
        return replace(self, **kw)


# One field per physical parameter of the description, its default the description's value.
Params = make_dataclass("Params", [(n, float, field(default=float(v["value"]))) for n, v in _PHYS.items()],
                        bases=(_Base,), frozen=True)
Params.__doc__ = "The physical parameters (robots/c3p.toml [parameters.physical]), SI units."

DEFAULT = Params()

# Controller defaults ([parameters.runtime])
K_P = float(_RUNTIME["K_p"]["value"])
K_I = float(_RUNTIME["K_i"]["value"])
LAMBDA2 = float(_RUNTIME["lambda2"]["value"])


def random_params(rng: np.random.Generator, spread: float = 0.5) -> Params:
    """Physical parameters drawn around the defaults (factor in [1-spread, 1+spread]); e_l in [0,1].

    h is kept larger than d (a physically sensible caster)."""
    f = lambda: 1.0 + spread * (2.0 * rng.random() - 1.0)
    # drawn in the description's order, e_l last (the random stream of before)
    vals = {n: getattr(DEFAULT, n) * f() for n in PHYSICAL if n != "e_l"}
    return Params(**vals, e_l=float(rng.random()))
