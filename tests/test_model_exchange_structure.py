"""ModelStructure of C3P.fmu against the structure observed in the independent reference of the
whole model, §10 included (reference/extensions_sympy.py): Outputs and Derivatives dependencies /
dependenciesKind over both modes, random parameter sets (the default, and sets with every §10
extension on) and states; InitialUnknowns complete, with the observed dependencies and exact
kinds (issue 10), the torque limit acting at some of the points.
"""
from __future__ import annotations

import numpy as np
import pytest

from me_helpers import random_point
from reference import extensions_sympy as E


class RJ:
    """The reference's names and Jacobians, by the names of this file (of the §1-§6 reference
    before §10): every parameter of the model, the §10 ones included."""
    UNKNOWNS, KNOWNS = E.unknown_names(3), E.known_names(3)
    STATES, DERIVATIVES, INPUTS = E.state_names(3), E.derivative_names(3), E.input_names(3)
    PARAMS = E.BASE_NAMES + E.EXTENSION_NAMES + ("K_p", "K_i", "lambda2")

    @staticmethod
    def jacobian_matrix(x, u, mode, names, P, K_p, K_i, lambda2):
        return E.jacobian_complex_step(x, u, mode, names, P, K_p, K_i, lambda2)

    @staticmethod
    def unknown_vector(x, u, mode, names, P, K_p, K_i, lambda2):
        return E.unknown_vector(x, u, mode, names, P, K_p, K_i, lambda2)

    @staticmethod
    def param_gradient_complex_step(x, u, mode, names, P, K_p, K_i, lambda2, eps=1e-30):
        """d(unknowns)/d(parameter) for every parameter, by the complex step."""
        out = {}
        x, u = np.asarray(x, complex), np.asarray(u, complex)
        for p in RJ.PARAMS:
            ctrl = dict(K_p=K_p, K_i=K_i, lambda2=lambda2)
            if p in ctrl:
                ctrl[p] = ctrl[p] + 1j * eps
                PP = P
            else:
                PP = P.with_(**{p: getattr(P, p) + 1j * eps})
            out[p] = np.imag(E.unknown_vector(x, u, mode, names, PP, **ctrl)) / eps
        return out


def _limited(P, x, u, mode, ctrl):
    """P with tau_max between the two smallest |tau_cmd| at (x, u): two wheels limited."""
    _, y = E.rhs_outputs_ext(x, u, mode, P, **ctrl)
    mags = np.sort(np.abs([y[f"tau_cmd[{i}]"] for i in (1, 2, 3)]))
    return P.with_(tau_max=float(0.5 * (mags[0] + mags[1])))


# ====================================================================== sparsity
KIND_ORDER = ("constant", "fixed", "tunable", "discrete", "dependent")


def _observed_structure(unknowns, knowns_idx, n_states=6, n_params=3):
    """Nonzero pattern and kind per (unknown, known) over both modes, random parameter sets and
    random states/inputs.  kind: 'constant' if the entry is the same everywhere, 'fixed' if it
    only changes with the parameters (mode included), else 'dependent'."""
    vals = {}          # (mode, param set) -> array (n_states, n_unknowns, n_knowns)
    for mode in (0, 1):
        for p in range(n_params):
            rng = np.random.default_rng(900 + p)
            P = E.XDEFAULT if p == 0 else E.random_xparams(rng)
            ctrl = dict(K_p=float(rng.uniform(0.5, 8)), K_i=float(rng.uniform(0.5, 8)),
                        lambda2=float(10 ** rng.uniform(-2, 0)))
            mats = []
            for s in range(n_states):
                c = random_point(950 + s, params=False)
                mats.append(RJ.jacobian_matrix(c["x"], c["u"], mode, unknowns, P, **ctrl)
                            [:, knowns_idx])
            vals[(mode, p)] = np.array(mats)
    allv = np.concatenate(list(vals.values()))
    # entries that vanish mathematically but not in floating point (cancellation) count as zero
    row = np.max(np.abs(allv), axis=(0, 2), keepdims=True)
    nz = np.any(np.abs(allv) > 1e-12 * row, axis=0)

    def same(a):                     # entries equal over axis 0 (to round-off)
        return np.all(np.abs(a - a[0]) <= 1e-12 * np.maximum(np.abs(a[0]), 1.0), axis=0)

    const = same(allv)
    fixed = np.all([same(v) for v in vals.values()], axis=0)
    kind = np.where(const, "constant", np.where(fixed, "fixed", "dependent"))
    return nz, kind


def _declared(md_list, fmu, knowns, need_kinds=True):
    """name -> {known name: kind}; without dependenciesKind every kind is 'dependent' (FMI 2.0)."""
    out = {}
    for u in md_list:
        deps = u.dependencies
        assert deps is not None, f"{u.variable.name}: no dependencies attribute (not exact)"
        kinds = u.dependenciesKind
        if kinds is None:
            assert not need_kinds, f"{u.variable.name}: no dependenciesKind attribute"
            kinds = ["dependent"] * len(deps)
        assert len(kinds) == len(deps), u.variable.name
        out[u.variable.name] = {d.name: k for d, k in zip(deps, kinds)}
    return out


@pytest.mark.parametrize("section", ["Outputs", "Derivatives"])
def test_model_structure_sparsity(me, section):
    md = me.md
    lst = md.outputs if section == "Outputs" else md.derivatives
    names = [u.variable.name for u in lst]
    if section == "Outputs":
        assert set(names) == {v.name for v in md.modelVariables if v.causality == "output"}
    unknown_ref = [n for n in names if n in RJ.UNKNOWNS]
    assert unknown_ref == names, f"outputs the reference does not know: " \
                                 f"{sorted(set(names) - set(RJ.UNKNOWNS))}"
    decl = _declared(lst, me, RJ.KNOWNS)
    nz, kind = _observed_structure(names, list(range(len(RJ.KNOWNS))))
    problems = []
    for i, n in enumerate(names):
        obs = {RJ.KNOWNS[j]: str(kind[i, j]) for j in range(len(RJ.KNOWNS)) if nz[i, j]}
        d = decl[n]
        extra = set(d) - set(obs)
        missing = set(obs) - set(d)
        if extra:
            problems.append(f"{n}: declared but never nonzero: {sorted(extra)}")
        if missing:
            problems.append(f"{n}: nonzero but not declared: {sorted(missing)}")
        for k in set(d) & set(obs):
            if d[k] != obs[k]:
                how = ("claims more structure than there is"
                       if KIND_ORDER.index(d[k]) < KIND_ORDER.index(obs[k]) else "not exact")
                problems.append(f"{n} wrt {k}: declared {d[k]!r}, observed {obs[k]!r} ({how})")
    assert not problems, f"{section}: {len(problems)} mismatches:\n" + "\n".join(problems)


# parameters that map 1:1 onto a state at initialization
START_OF = {"X_0": "X", "Y_0": "Y", "phi_0": "phi",
            **{f"theta_s_0[{i}]": f"theta_s[{i}]" for i in (1, 2, 3)},
            **{f"theta_x_0[{i}]": f"theta_x[{i}]" for i in (1, 2, 3)},
            **{f"v_0[{i}]": f"v[{i}]" for i in (1, 2, 3)}}
NO_INITIAL_EFFECT = {"rel_tol", "abs_tol", "max_step", "e_int_max", "max_internal_steps"}


def _initial_observed(me):
    """InitialUnknowns names, observed dependencies (start parameters, physical and controller
    parameters by the complex step, inputs, mode) and the values of each entry."""
    md = me.md
    names = [u.variable.name for u in md.initialUnknowns]
    known_to_ref = set(RJ.UNKNOWNS) | set(RJ.STATES)     # e_int (local, initial calculated)
    assert set(names) <= known_to_ref, sorted(set(names) - known_to_ref)
    obs = {n: set() for n in names}
    vals = {}
    for mode in (0, 1):
        for s in range(4):
            c = random_point(970 + s)
            x = c["x"].copy()
            x[12:15] = 0.0                                   # e_int starts at 0
            ctrl = dict(K_p=c["K_p"], K_i=c["K_i"], lambda2=c["lambda2"])
            # every §10 extension on; the torque limit acting at every other point
            P = E.random_xparams(np.random.default_rng(990 + s))
            if s % 2:
                P = _limited(P, x, c["u"], mode, ctrl)
            J = RJ.jacobian_matrix(x, c["u"], mode, names, P, **ctrl)
            pg = RJ.param_gradient_complex_step(x, c["u"], mode, names, P, **ctrl)
            for i, n in enumerate(names):
                entries = {p: J[i, RJ.KNOWNS.index(st)] for p, st in START_OF.items()}
                entries.update({inp: J[i, RJ.KNOWNS.index(inp)] for inp in RJ.INPUTS})
                entries.update({p: g[i] for p, g in pg.items()})
                # the complex step leaves round-off where a factor vanishes (det J_inx in phi)
                floor = 1e-13 * max(1.0, max(abs(e) for e in entries.values()))
                for k, e in entries.items():
                    vals.setdefault((n, k), []).append(e)
                    if abs(e) > floor:
                        obs[n].add(k)
    # mode (Integer): a dependency where the value differs between the modes
    for s in range(4):
        c = random_point(970 + s)
        x = c["x"].copy()
        x[12:15] = 0.0
        P = E.random_xparams(np.random.default_rng(990 + s))
        y0 = RJ.unknown_vector(x, c["u"], 0, names, P, c["K_p"], c["K_i"], c["lambda2"])
        y1 = RJ.unknown_vector(x, c["u"], 1, names, P, c["K_p"], c["K_i"], c["lambda2"])
        for i, n in enumerate(names):
            if y0[i] != y1[i]:
                obs[n].add("mode")
    return names, obs, vals


def _constant(v):
    v = np.asarray(v)
    return np.ptp(v) <= 1e-12 * max(1.0, float(np.max(np.abs(v))))


def test_initial_unknowns_sparsity(me):
    """InitialUnknowns: the list is complete, and the declared dependencies = the observed ones;
    declared kinds (if any) claim no more structure than there is."""
    md = me.md
    names, obs, vals = _initial_observed(me)
    must = {v.name for v in md.modelVariables if v.causality == "output"
            and v.initial in ("approx", "calculated", None)}
    must |= set(RJ.DERIVATIVES) | {n for n in RJ.STATES
                                   if me.vars[n].initial in ("approx", "calculated")}
    assert must <= set(names), f"missing InitialUnknowns: {sorted(must - set(names))}"
    decl = _declared(md.initialUnknowns, me, None, need_kinds=False)
    problems = []
    for n in names:
        d = {k for k in decl[n] if k not in NO_INITIAL_EFFECT}
        if d != obs[n]:
            problems.append(f"{n}: declared-only {sorted(d - obs[n])}, "
                            f"observed-only {sorted(obs[n] - d)}")
        for k in NO_INITIAL_EFFECT & set(decl[n]):
            problems.append(f"{n}: declares {k}, which has no effect at initialization")
        for k, kind in decl[n].items():
            if me.vars[k].type != "Real" and kind != "dependent":
                problems.append(f"{n} wrt {k} (not Real): kind {kind!r}, must be 'dependent'")
            if kind == "constant" and (n, k) in vals and not _constant(vals[(n, k)]):
                problems.append(f"{n} wrt {k}: declared 'constant' but the factor varies")
    assert not problems, "\n".join(problems)


def test_initial_unknowns_kinds_exact(me):
    """Issue 10 asks for exact dependenciesKind for InitialUnknowns too: 'constant' exactly where
    the factor is the same everywhere (e.g. X wrt X_0), 'dependent' elsewhere (the kinds 'fixed',
    'tunable', 'discrete' do not apply in Initialization Mode)."""
    names, obs, vals = _initial_observed(me)
    missing = [u.variable.name for u in me.md.initialUnknowns if u.dependenciesKind is None]
    assert not missing, f"InitialUnknowns without dependenciesKind: {missing}"
    decl = _declared(me.md.initialUnknowns, me, None)
    problems = []
    for n in names:
        for k in obs[n] & set(decl[n]):
            want = "constant" if (n, k) in vals and _constant(vals[(n, k)]) else "dependent"
            if decl[n][k] != want:          # fixed/tunable/discrete: not for InitialUnknowns
                problems.append(f"{n} wrt {k}: declared {decl[n][k]!r}, observed {want!r}")
    assert not problems, "\n".join(problems)
