"""Parameter set of the C3P model (spec c3p-model.md §3; names of fmu-interface.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict, replace

import numpy as np

ALPHA = (math.pi / 6.0, 5.0 * math.pi / 6.0, 3.0 * math.pi / 2.0)  # hip angles (structural)


@dataclass(frozen=True)
class Params:
    h: float = 0.343
    d: float = 0.04
    r: float = 0.04
    M_p: float = 25.0
    I_p: float = 3.51
    m_w: float = 0.5
    I_wx: float = 4.0e-4
    I_wz: float = 2.0e-4
    m_l: float = 1.0
    I_l: float = 1.0e-3
    e_l: float = 0.5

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


DEFAULT = Params()

# Controller defaults (spec §3)
K_P = 4.0
K_I = 4.0
LAMBDA2 = 1.0e-2


def random_params(rng: np.random.Generator, spread: float = 0.5) -> Params:
    """Physical parameters drawn around the defaults (factor in [1-spread, 1+spread]); e_l in [0,1].

    h is kept larger than d (a physically sensible caster)."""
    f = lambda: 1.0 + spread * (2.0 * rng.random() - 1.0)
    p = DEFAULT
    return Params(
        h=p.h * f(),
        d=p.d * f(),
        r=p.r * f(),
        M_p=p.M_p * f(),
        I_p=p.I_p * f(),
        m_w=p.m_w * f(),
        I_wx=p.I_wx * f(),
        I_wz=p.I_wz * f(),
        m_l=p.m_l * f(),
        I_l=p.I_l * f(),
        e_l=float(rng.random()),
    )
