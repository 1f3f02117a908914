"""The scenarios of c3p-model.md §7 (and torque-mode runs) as data.

A reference is a list of segments (t_start, v_ref_at_start, a_ref); inside a segment the reference
velocity is v_ref + a_ref (t - t_start) and the reference acceleration a_ref.  The simulation is
restarted at every segment boundary (ramp kink).  Torque runs (mode 0) give a list of
(t_start, tau) pieces, held constant.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

A_RAMP = 0.17   # m/s^2 (spec §7 DEFAULT)
T_RAMP = 3.2    # s
V_FINAL = 0.544  # m/s


@dataclass(frozen=True)
class Scenario:
    id: str
    ts0_deg: tuple
    T_end: float
    mode: int = 1
    K_p: float = 4.0
    K_i: float = 4.0
    lambda2: float = 1e-2
    segments: tuple = ()          # mode 1: ((t0, v_ref, a_ref), ...)
    torques: tuple = ()           # mode 0: ((t0, tau), ...)
    v0: tuple = (0.0, 0.0, 0.0)
    pose0: tuple = (0.0, 0.0, 0.0)
    dt: float = 0.005             # sample / communication interval
    tol: float | None = 1e-5      # FMU vs reference (pose, velocity, steering); None: the start
                                  # is an unstable equilibrium, compare outcomes only

    @property
    def ts0(self):
        return tuple(math.radians(x) for x in self.ts0_deg)

    @property
    def n_steps(self) -> int:
        return int(round(self.T_end / self.dt))

    def breakpoints(self):
        pieces = self.segments if self.mode == 1 else self.torques
        return [p[0] for p in pieces]

    def inputs_at(self, t: float, k_seg: int):
        """(v_ref, a_ref) or tau of segment k_seg at time t."""
        if self.mode == 1:
            t0, v, a = self.segments[k_seg]
            return tuple(v[i] + a[i] * (t - t0) for i in range(3)), tuple(a)
        return self.torques[k_seg][1]


_fig6_segments = (
    (0.0, (0.0, 0.0, 0.0), (0.0, A_RAMP, 0.0)),
    (T_RAMP, (0.0, V_FINAL, 0.0), (0.0, 0.0, 0.0)),
)
_fig7_segments = (
    (0.0, (0.0, 0.0, 0.0), (A_RAMP, 0.0, 0.0)),
    (T_RAMP, (V_FINAL, 0.0, 0.0), (0.0, 0.0, 0.0)),
)

SCENARIOS = {
    s.id: s
    for s in [
        Scenario("fig6a", (0.0, 0.0, 0.0), 6.0, K_p=0.0, K_i=0.0, segments=_fig6_segments),
        Scenario("fig6b", (45.0, -45.0, 90.0), 6.0, K_p=0.0, K_i=0.0, segments=_fig6_segments),
        Scenario("fig7p", (45.0, -45.0, 89.0), 10.0, segments=_fig7_segments, tol=1e-4),
        # nominal fig7 / fig9: perturbation-sensitive (spec §9.5), outcomes only
        Scenario("fig7", (45.0, -45.0, 90.0), 10.0, segments=_fig7_segments, tol=None),
        Scenario("fig9", (135.0, 135.0, 135.0), 8.0,
                 segments=((0.0, (0.5, 0.5, 0.0), (0.0, 0.0, 0.0)),), tol=None),
        Scenario("fig9p", (135.0, 135.5, 134.5), 8.0,
                 segments=((0.0, (0.5, 0.5, 0.0), (0.0, 0.0, 0.0)),), tol=1e-4),
        # torque mode (mode 0): constant torques from rest, and piecewise-constant torques from a
        # moving start at an arbitrary pose
        Scenario("torque_const", (45.0, -45.0, 90.0), 3.0, mode=0,
                 torques=((0.0, (0.3, -0.2, 0.1)),)),
        Scenario("torque_steps", (10.0, 100.0, -30.0), 3.0, mode=0,
                 v0=(0.1, -0.2, 0.3), pose0=(0.5, -0.25, 0.4),
                 torques=((0.0, (0.2, 0.1, -0.15)), (1.0, (-0.3, 0.25, 0.05)),
                          (2.0, (0.0, -0.1, 0.2)))),
    ]
}
