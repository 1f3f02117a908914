"""Numeric reference values of c3p-model.md §8, read from tests/data/section8.toml (the one copy,
shared with the Rust tests).

STATES[name] = dict(q=[9], pdot=[3]); VALUES[name][key] = vector (list) or matrix (list of
rows); TAU, PDD_DES, LAMBDA2: the inputs of the forward and inverse (DLS) dynamics values.
"""

import math
import pathlib
import tomllib

DATA = pathlib.Path(__file__).resolve().parent.parent / "data" / "section8.toml"
_STATE_KEYS = ("pose", "theta_s_deg", "theta_x", "pdot")

with DATA.open("rb") as _f:
    _DOC = tomllib.load(_f)

TAU = _DOC["tau"]
PDD_DES = _DOC["pdd_des"]
LAMBDA2 = _DOC["lambda2"]
_CASES = {k: v for k, v in _DOC.items() if isinstance(v, dict)}

STATES = {
    name: dict(q=c["pose"] + [d * math.pi / 180 for d in c["theta_s_deg"]] + c["theta_x"], pdot=c["pdot"])
    for name, c in _CASES.items()
}
VALUES = {name: {k: v for k, v in c.items() if k not in _STATE_KEYS} for name, c in _CASES.items()}
