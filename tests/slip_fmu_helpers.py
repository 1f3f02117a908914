"""Helpers of test_slip_fmu.py (C3Pslip.fmu / C3Pslip3.fmu, fmu-interface.md "Slip model"): the
variable names written from the spec, random test points, the FMU parameter map, the reference
(reference/slip_sympy.py) as vectors and Jacobians, and the FMU's Jacobian by unit seeds and by
central differences of its own f.  Nothing here reads the Rust code."""
from __future__ import annotations

import numpy as np

from fmi3_helpers import Fmu3
from me_helpers import MeInstance, inputs_dict
from reference import slip_sympy as S
from test_reference_slip import central_differences, complex_step, random_slip_params, random_state

N = 3


def _vec(name, n=N):
    return [f"{name}[{i}]" for i in range(1, n + 1)]


# ---------------------------------------------------------------------- FMI 2.0 names (spec)
STATES = S.state_names(N, 1)            # X, Y, phi, theta_s, theta_x, v, theta_s_dot, theta_x_dot, e_int
DERIVATIVES = (_vec("v", 3) + _vec("theta_s_dot") + _vec("theta_x_dot") + _vec("a", 3)
               + _vec("theta_s_ddot") + _vec("theta_x_ddot") + [f"der(e_int[{i}])" for i in (1, 2, 3)])
INPUTS = S.input_names(N)
KNOWNS = STATES + INPUTS
SLIP_GROUPS = {"v_sensed": 3, "slip_residual": 2 * N, "slip_long": N, "slip_lat": N,
               "friction_force_long": N, "friction_force_lat": N}
SLIP_OUTPUTS = [n for g, k in SLIP_GROUPS.items() for n in _vec(g, k)] + ["slip_indicator",
                                                                          "power_slip"]
# the outputs whose Jacobian test 3 checks (beside the derivatives)
DD_OUTPUTS = SLIP_OUTPUTS + ["kinetic_energy", "power_drive", "power_dissipated"] + _vec("tau_applied")
UNKNOWNS = DERIVATIVES + DD_OUTPUTS

# ---------------------------------------------------------------------- FMI 3.0 names (spec rules)
STATES3 = ["X", "Y", "phi", "theta_s", "theta_x", "X_dot", "Y_dot", "phi_dot", "theta_s_dot",
           "theta_x_dot", "e_int_X", "e_int_Y", "e_int_phi"]
DERIVATIVES3 = ["X_dot", "Y_dot", "phi_dot", "theta_s_dot", "theta_x_dot", "X_ddot", "Y_ddot",
                "phi_ddot", "theta_s_ddot", "theta_x_ddot", "der(e_int_X)", "der(e_int_Y)",
                "der(e_int_phi)"]
INPUTS3 = ["tau", "X_dot_ref", "Y_dot_ref", "phi_dot_ref", "X_ddot_ref", "Y_ddot_ref",
           "phi_ddot_ref"]
SENSED3 = {"X_dot_sensed": "v_sensed[1]", "Y_dot_sensed": "v_sensed[2]",
           "phi_dot_sensed": "v_sensed[3]"}
SLIP_ARRAYS3 = {g: k for g, k in SLIP_GROUPS.items() if g != "v_sensed"}


class SlipFmu3(Fmu3):
    """C3Pslip3.fmu: fmi3_helpers.Fmu3 with the slip outputs in the name mapping."""

    def flat_names(self, names):
        out = []
        for n in names:
            if n in SLIP_ARRAYS3:
                out += _vec(n, self.size[n])
            elif n in SENSED3:
                out.append(SENSED3[n])
            else:
                out += super().flat_names([n])
        return out


# ---------------------------------------------------------------------- parameters, test points
def fmu_params(P, mode, K_p=4.0, K_i=4.0, lambda2=1e-2, extra=None) -> dict:
    """{FMU name: value}: the §3/§10 parameters and mu, v_c (the same names in FMI 2.0 and 3.0)."""
    p = dict(P.as_dict(), mode=int(mode), K_p=float(K_p), K_i=float(K_i), lambda2=float(lambda2))
    p.update(extra or {})
    return p


def point(k: int, mode: int, slip: float, clamp: bool = False) -> dict:
    """Random parameters (§10 on, mu in [0.1, 1], v_c in [1e-3, 1e-1]), a state rolling plus a
    random slip of size `slip` (rad/s) with an integrator, inputs and gains; with `clamp`,
    tau_max between the two largest |tau_cmd|: exactly one wheel at its limit."""
    rng = np.random.default_rng(4200 + 10 * k + mode)
    P = random_slip_params(rng)
    x = random_state(rng, P, N, slip=slip, e_int=True)
    u = rng.normal(0, 0.6, N + 6)
    ctrl = dict(K_p=float(rng.uniform(0, 10)), K_i=float(rng.uniform(0, 10)),
                lambda2=float(10 ** rng.uniform(-3, 0)))
    if clamp:
        tau = u[:N] if mode == 0 else S.controller(x, u[N:N + 3], u[N + 3:], P, **ctrl)["tau_cmd"]
        m = np.sort(np.abs(tau))
        P = P.with_(tau_max=float(0.5 * (m[1] + m[2])))
    return dict(P=P, x=x, u=u, mode=mode, **ctrl)


def me_instance(fmu, c, name="slip_me"):
    """An FMI 2.0 (fmu_helpers.Fmu) or FMI 3.0 (SlipFmu3) ME instance at the point c."""
    p = fmu_params(c["P"], c["mode"], c["K_p"], c["K_i"], c["lambda2"])
    inst = fmu.instance(name, kind="me") if isinstance(fmu, Fmu3) else MeInstance(fmu, name)
    inst.initialize(p)
    inst.set_x(c["x"])
    inst.set(inputs_dict(c["u"]))
    return inst


# ---------------------------------------------------------------------- the reference
def ref_outputs(c, x=None, u=None):
    """(f, y) of the reference at c (or at x, u with c's parameters); complex-safe."""
    return S.rhs_outputs(c["x"] if x is None else x, c["u"] if u is None else u, c["mode"],
                         c["P"], c["K_p"], c["K_i"], c["lambda2"])


def ref_vector(c, names, z=None):
    """The reference's unknowns `names` at z = (x, u) (default c's)."""
    z = np.concatenate([c["x"], c["u"]]) if z is None else z
    _, y = ref_outputs(c, z[:len(STATES)], z[len(STATES):])
    return np.array([y[n] for n in names])


def ref_derivative_jacobian(c):
    """d(dx/dt)/d(states, inputs) (21 x 30) from the symbolic Jacobian of the reference."""
    x, u, P, nx = c["x"], c["u"], c["P"], len(STATES)
    J = np.zeros((nx, nx + len(INPUTS)))
    if c["mode"] == 0:
        Jf = S.jacobian(x, u[:N], P)
        J[:, :nx], J[:, nx:nx + N] = Jf[:, :nx], Jf[:, nx:]
    else:
        Jf = S.jacobian_mode1(x, u[N:N + 3], u[N + 3:], P, c["K_p"], c["K_i"], c["lambda2"])
        J[:, :nx], J[:, nx + N:] = Jf[:, :nx], Jf[:, nx:]
    return J


def ref_output_jacobian(c, names):
    """d(outputs)/d(states, inputs) by the complex step of the reference (exact to round-off)."""
    return complex_step(lambda z: ref_vector(c, names, z), np.concatenate([c["x"], c["u"]]))


def ulp_sensitivity(c, metric, n=8):
    """How far the reference moves when x and u are perturbed by one ulp (relative), by `metric`
    (a function of (f, y), (f0, y0)): the spread any correctly rounded implementation may show."""
    rng = np.random.default_rng(99)
    base = ref_outputs(c)
    worst = 0.0
    for _ in range(n):
        xp = c["x"] * (1 + 2.2e-16 * rng.normal(0, 1, c["x"].size))
        up = c["u"] * (1 + 2.2e-16 * rng.normal(0, 1, c["u"].size))
        worst = max(worst, metric(ref_outputs(c, xp, up), base))
    return worst


# ---------------------------------------------------------------------- the FMU's Jacobian
def fmu_jacobian(inst, unknowns, knowns):
    """fmi2GetDirectionalDerivative with unit seeds, one known per call."""
    return np.column_stack([inst.dd(unknowns, [k], [1.0]) for k in knowns])


def fmu_fd_jacobian(inst, unknowns):
    """6th-order central differences of the FMU's own fmi2GetDerivatives and outputs over the
    states and inputs (test_reference_slip.central_differences); the state is restored."""
    x0, nx = inst.get_x(), len(STATES)
    outs = [n for n in unknowns if n not in DERIVATIVES]
    rows = [DERIVATIVES.index(n) if n in DERIVATIVES else nx + outs.index(n) for n in unknowns]

    def g(z):
        inst.set_x(z[:nx])
        inst.set(inputs_dict(z[nx:]))
        return np.concatenate([inst.get_dx(), inst.get(outs)])[rows]

    z0 = np.concatenate([x0, inst.get(INPUTS)])
    J = central_differences(g, z0)
    g(z0)
    return J


def row_scaled(J, J_ref):
    """max |J - J_ref| / (largest entry of the row, of either)."""
    scale = np.maximum(np.max(np.abs(J_ref), axis=1), np.max(np.abs(J), axis=1))[:, None]
    return float(np.max(np.abs(J - J_ref) / np.maximum(scale, 1e-300)))


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


# ---------------------------------------------------------------------- Co-Simulation runs
TS_6B = np.radians([45.0, -45.0, 90.0])          # the fig6b start (c3p-model.md §7)
RUN_OUT = STATES[:18] + SLIP_OUTPUTS + ["kinetic_energy", "power_drive"]


def ramp_run(fmu, mu, accel, t_end=0.5, h=0.005, name="ramp"):
    """CS, mode 1 from the fig6b start at rest: v_ref = (0, accel t, 0), a_ref = (0, accel, 0) set
    once (the FMU extrapolates); the instance after t_end and the rows (slip_indicator,
    slip_residual[1..6]) on the grid."""
    inst = fmu.instance(name)
    inst.initialize(fmu_params(S.SDEFAULT.with_(mu=mu), 1, extra=dict(theta_s_0=list(TS_6B))),
                    {"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.0, accel, 0.0]})
    names = ["slip_indicator"] + _vec("slip_residual", 2 * N)
    rows = [inst.get(names)]
    for j in range(int(round(t_end / h))):
        inst.step(h, j * h)
        rows.append(inst.get(names))
    return inst, np.array(rows)


def advance(inst, t0, n=20, h=0.005):
    """n CS steps of h from t0 without touching the inputs; the rows of RUN_OUT after each."""
    rows = []
    for j in range(n):
        inst.step(h, t0 + j * h)
        rows.append(inst.get(RUN_OUT))
    return np.array(rows)


__all__ = ["STATES", "DERIVATIVES", "INPUTS", "KNOWNS", "UNKNOWNS", "SLIP_OUTPUTS", "DD_OUTPUTS",
           "STATES3", "DERIVATIVES3", "INPUTS3", "SlipFmu3", "fmu_params", "point", "me_instance",
           "ref_outputs", "ref_vector", "ref_derivative_jacobian", "ref_output_jacobian",
           "ulp_sensitivity", "fmu_jacobian", "fmu_fd_jacobian", "row_scaled", "rel", "TS_6B",
           "RUN_OUT", "ramp_run", "advance"]
