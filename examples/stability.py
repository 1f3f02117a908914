#!/usr/bin/env python3
"""Why the casters of Fig. 9 flip: eigenvalues of the mode-1 closed loop, linearised through
C3P.fmu as Model Exchange with its exact Jacobian (fmi2GetDirectionalDerivative, unit seeds).

    python examples/stability.py                  # -> examples/out/stability_{map,locus}.png, stability.csv
    python examples/stability.py --speed 0.3 --kp 0.5,1,2,4,8,16
    python examples/stability.py --smoke          # coarse grids (CI)

The loop: ME states x = (X, Y, phi, theta_s[1..3], theta_x[1..3], v[1..3], e_int[1..3]), inputs
v_ref, a_ref; in mode 1 the FMU's derivatives are the platform with the PI + damped inverse
dynamics closed around it (fmu-interface.md, "Model Exchange").

Equilibria while driving.  With v = v_ref = speed (cos g, sin g, 0) (motion direction g, no yaw
rate), a_ref = 0 and e_int = 0, the steering rates theta_s_dot = J_ins v vanish exactly when
every axle is perpendicular to the motion: each wheel's rolling direction w_i is parallel
(trailing, theta = 0) or antiparallel (leading, theta = 180 deg) to v.  Then h_r = 0, tau = 0,
a = 0: x moves along a straight line at constant speed, only X, Y and theta_x change.  "theta"
is the angle from v to w_i, so the steering angle is theta_s_i = g + theta_i - 90 deg - phi.
fig9 starts at theta = 180 deg (all leading: theta_s = 135 deg for v along (1, 1)); its final
state is theta = 0 (aligned, trailing: theta_s = -45 deg).

Reduction.  Nothing in the equations depends on X, Y (translation invariance) or theta_x (a
wheel's spin angle enters nowhere): their Jacobian columns are exactly zero (checked and printed
below).  With those columns zero the Jacobian is block triangular, so its eigenvalues are those
of the block of the other states plus one 0 per removed state; the removed states are cyclic
(they just integrate).  phi is not cyclic here: v_ref is a world-frame velocity, and turning the
platform turns the casters against the motion, so its column is not zero and phi stays.

Checks printed: |f| of the reduced states at each equilibrium (must be ~0), and the exact
Jacobian against central differences of the FMU's own fmi2GetDerivatives (must agree to 1e-6).
"""
from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys
import time
from ctypes import POINTER, c_double

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent

DEG = math.pi / 180.0
ZERO_EIG = 1e-5         # |lambda| below this [1/s] counts as a structural zero
FD_TOL = 1e-6


# --------------------------------------------------------------------------------------------
# The FMU as Model Exchange: f(x) and its exact Jacobian
# --------------------------------------------------------------------------------------------
def require_me(md, path) -> None:
    me = getattr(md, "modelExchange", None)
    if me is None:
        raise SystemExit(f"error: {path} has no <ModelExchange> interface; this example needs the "
                         "ME build of C3P.fmu (fmu-interface.md, 'Model Exchange')")
    if not getattr(me, "providesDirectionalDerivative", False):
        raise SystemExit(f"error: {path} does not declare providesDirectionalDerivative=\"true\" "
                         "for Model Exchange")


class MEPlant:
    """One ME instance of C3P.fmu with fixed parameters (mode 1 by default)."""

    def __init__(self, md, unzipdir: str, params: dict, name: str = "c3p_me"):
        from fmpy.fmi2 import FMU2Model

        self.md = md
        vars_ = {v.name: v for v in md.modelVariables}
        self.names = [u.variable.derivative.name for u in md.derivatives]     # the state order
        self.vr_x = [vars_[n].valueReference for n in self.names]
        self.vr_dx = [u.variable.valueReference for u in md.derivatives]
        self.dx_names = [u.variable.name for u in md.derivatives]
        self.vr = {n: v.valueReference for n, v in vars_.items()}
        self.types = {n: v.type for n, v in vars_.items()}
        self.nx = len(self.names)
        self.x = np.zeros(self.nx)
        self.dx = np.zeros(self.nx)
        self._px = self.x.ctypes.data_as(POINTER(c_double))
        self._pdx = self.dx.ctypes.data_as(POINTER(c_double))
        self.fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.set(params)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        while True:   # no events in C3P, but follow the FMI 2.0 ME protocol
            needed, terminate, *_ = self.fmu.newDiscreteStates()
            if not needed or terminate:
                break
        self.fmu.enterContinuousTimeMode()
        self.fmu.setTime(0.0)

    def set(self, values: dict):
        reals = {k: v for k, v in values.items() if self.types[k] == "Real"}
        ints = {k: v for k, v in values.items() if self.types[k] == "Integer"}
        if ints:
            self.fmu.setInteger([self.vr[k] for k in ints], [int(v) for v in ints.values()])
        if reals:
            self.fmu.setReal([self.vr[k] for k in reals], [float(v) for v in reals.values()])

    def set_inputs(self, v_ref, a_ref=(0.0, 0.0, 0.0)):
        self.set({**{f"v_ref[{k + 1}]": v_ref[k] for k in range(3)},
                  **{f"a_ref[{k + 1}]": a_ref[k] for k in range(3)}})

    def f(self, x) -> np.ndarray:
        """fmi2SetContinuousStates + fmi2GetDerivatives."""
        self.x[:] = x
        self.fmu.setContinuousStates(self._px, self.nx)
        self.fmu.getDerivatives(self._pdx, self.nx)
        return self.dx.copy()

    def jacobian(self, x) -> np.ndarray:
        """df/dx, column j = fmi2GetDirectionalDerivative(derivatives, states, e_j)."""
        self.x[:] = x
        self.fmu.setContinuousStates(self._px, self.nx)
        A = np.empty((self.nx, self.nx))
        seed = np.zeros(self.nx)
        for j in range(self.nx):
            seed[:] = 0.0
            seed[j] = 1.0
            A[:, j] = self.fmu.getDirectionalDerivative(self.vr_dx, self.vr_x, list(seed))
        return A

    def jacobian_fd(self, x, rel_step: float = 1e-6) -> np.ndarray:
        """Central differences of fmi2GetDerivatives (the cross-check only)."""
        x = np.asarray(x, float)
        A = np.empty((self.nx, self.nx))
        for j in range(self.nx):
            h = rel_step * max(1.0, abs(x[j]))
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            A[:, j] = (self.f(xp) - self.f(xm)) / (2.0 * h)
        return A

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


class Plants:
    """ME instances keyed by (K_p, K_i); parameters are fixed after initialisation."""

    def __init__(self, fmu_path: str, extra: dict):
        from fmpy import extract, read_model_description
        self.md = read_model_description(fmu_path)
        require_me(self.md, fmu_path)
        self.dir = extract(fmu_path)
        self.extra = extra
        self._cache = {}

    def get(self, k_p: float, k_i: float) -> MEPlant:
        key = (k_p, k_i)
        if key not in self._cache:
            self._cache[key] = MEPlant(self.md, self.dir, {"mode": 1, "K_p": k_p, "K_i": k_i, **self.extra},
                                       name=f"c3p_me_{len(self._cache)}")
        return self._cache[key]

    def close(self):
        import shutil
        for p in self._cache.values():
            p.close()
        shutil.rmtree(self.dir, ignore_errors=True)


# --------------------------------------------------------------------------------------------
# Equilibria and the reduced closed loop
# --------------------------------------------------------------------------------------------
def driving_state(plant: MEPlant, theta_rel_deg, gamma_deg: float, speed: float, phi: float = 0.0):
    """x with v = v_ref = speed (cos g, sin g, 0), e_int = 0 and caster i at angle theta_i from
    the motion (theta_s_i = g + theta_i - 90 deg - phi).  An equilibrium iff every theta_i is 0 or
    180 deg; otherwise a frozen (local) operating point."""
    idx = {n: i for i, n in enumerate(plant.names)}
    x = np.zeros(plant.nx)
    g = gamma_deg * DEG
    v = (speed * math.cos(g), speed * math.sin(g), 0.0)
    x[idx["phi"]] = phi
    for i, th in enumerate(theta_rel_deg):
        x[idx[f"theta_s[{i + 1}]"]] = g + th * DEG - math.pi / 2 - phi
    for k in range(3):
        x[idx[f"v[{k + 1}]"]] = v[k]
    plant.set_inputs(v, (0.0, 0.0, 0.0))
    return x


def cyclic_states(A: np.ndarray, names) -> list:
    """States whose Jacobian column is zero (nothing depends on them)."""
    scale = max(1.0, float(np.max(np.abs(A))))
    return [j for j in range(len(names)) if np.max(np.abs(A[:, j])) <= 1e-14 * scale]


def reduced(A, names, drop):
    keep = [j for j in range(len(names)) if j not in drop]
    return A[np.ix_(keep, keep)], [names[j] for j in keep]


def eig_sorted(A):
    w, V = np.linalg.eig(A)
    o = np.lexsort((-w.imag, -w.real))
    return w[o], V[:, o]


def describe(w, V, names, n_show=None):
    """One line per eigenvalue: value, time constant, the states that carry its eigenvector."""
    lines = []
    for k in range(len(w) if n_show is None else n_show):
        lam, vec = w[k], np.abs(V[:, k])
        top = np.argsort(-vec)[:3]
        carry = ", ".join(f"{names[j]} {vec[j] / vec[top[0]]:.2f}" for j in top if vec[j] > 0.2 * vec[top[0]])
        kind = "zero (neutral)" if abs(lam) < ZERO_EIG else "UNSTABLE" if lam.real > ZERO_EIG else "stable"
        lam_s = f"{lam.real:+10.4f}" + (f" {lam.imag:+8.4f}j" if abs(lam.imag) > 1e-9 else " " * 10)
        lines.append(f"    {lam_s}  {kind:14}  [{carry}]")
    return lines


def max_real(w):
    """Largest real part of the eigenvalues that are not structural zeros (|lambda| > ZERO_EIG):
    the zeros are neutral directions (see the README), the rest decide stability."""
    w = np.asarray(w)
    w = w[np.abs(w) > ZERO_EIG]
    return float(np.max(w.real)) if w.size else 0.0


def n_unstable(w):
    return int(np.sum(w.real > ZERO_EIG))


# --------------------------------------------------------------------------------------------
def main(argv=None) -> int:
    from c3p_fmu import add_io_arguments, fmu_and_out  # noqa: F401 (c3p_fmu imports fmpy)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(REPO / "target" / "fmu" / "C3P.fmu"),
                    help="path of C3P.fmu with Model Exchange and directional derivatives")
    ap.add_argument("--out", default=str(HERE / "out"), help="output directory")
    ap.add_argument("--speed", type=float, default=math.hypot(0.5, 0.5),
                    help="driving speed [m/s] (default |(0.5, 0.5)| of fig9)")
    ap.add_argument("--kp", default="0.25,0.5,1,1.5,2,3,4,6,8,12,16,24,32",
                    help="K_p values of the root locus (K_i = K_p^2/4, critically damped; 4/4 is the default)")
    ap.add_argument("--speeds", default="0.05,0.1,0.2,0.3,0.5,0.7071,1.0,1.5",
                    help="speeds [m/s] of the speed scan (at fig9's motion direction)")
    ap.add_argument("--gamma-step", type=float, default=15.0, help="grid step of the motion direction [deg]")
    ap.add_argument("--smoke", action="store_true", help="CI mode: coarse grids, 3 K_p values")
    args = ap.parse_args(argv)
    if args.smoke:
        args.gamma_step, args.kp, args.speeds = 90.0, "1,4,16", "0.2,0.7071"
    fmu_path, out = fmu_and_out(args)
    if fmu_path is None:
        return 2
    from tqdm import tqdm

    t_start = time.perf_counter()
    plants = Plants(str(fmu_path), {})
    try:
        return run(args, plants, out, tqdm, t_start)
    finally:
        plants.close()


def run(args, plants, out, tqdm, t_start) -> int:
    speed = args.speed
    gamma9 = 45.0                                 # fig9's motion (0.5, 0.5): 45 deg
    P = plants.get(4.0, 4.0)
    names = P.names
    print(f"C3P.fmu as Model Exchange: {P.nx} states {names}")
    print(f"driving at {speed:.4f} m/s; K_p = K_i = 4 (mode 1 defaults); "
          f"caster growth rate |v|/d of an isolated leading caster = {speed / 0.04:.3f} 1/s")

    # ---- 1. the two named configurations ------------------------------------------------------
    configs = [("fig9 start (all leading, theta_s = 135 deg)", (180.0, 180.0, 180.0)),
               ("aligned (all trailing, theta_s = -45 deg, fig9's end)", (0.0, 0.0, 0.0)),
               ("fig9p start (135, 135.5, 134.5) deg, frozen", (180.0, 180.5, 179.5))]
    rows = []
    fd_dev = []
    summary = {}
    for label, th in configs:
        x = driving_state(P, th, gamma9, speed)
        A = P.jacobian(x)
        f = P.f(x)
        drop = cyclic_states(A, names)
        Ar, rn = reduced(A, names, drop)
        fr = np.array([f[names.index(n)] for n in rn])
        w, V = eig_sorted(Ar)
        summary[label] = w
        print(f"\n{label}:")
        print(f"  zero columns (cyclic, removed): {[names[j] for j in drop]}; "
              f"max |column| of phi = {np.max(np.abs(A[:, names.index('phi')])):.4g} (kept)")
        print(f"  |f| of the reduced states = {np.max(np.abs(fr)):.2e}"
              + ("  (an equilibrium)" if np.max(np.abs(fr)) < 1e-9 else "  (not an equilibrium: frozen linearisation)"))
        print(f"  eigenvalues of the reduced {len(rn)}x{len(rn)} closed loop [1/s] "
              f"(rank {np.linalg.matrix_rank(Ar, 1e-9)}):")
        print("\n".join(describe(w, V, rn)))
        A_fd = P.jacobian_fd(x)
        dev = float(np.max(np.abs(A - A_fd)))
        fd_dev.append((label, dev, float(np.max(np.abs(A)))))

    # a generic state away from any equilibrium, for the FD check too
    rng = np.random.default_rng(14)
    x = driving_state(P, (37.0, -121.0, 75.0), 110.0, 0.4)
    idx = {n: i for i, n in enumerate(names)}
    x[idx["v[3]"]] = -0.3
    x[idx["phi"]] = 0.7
    for k in range(3):
        x[idx[f"e_int[{k + 1}]"]] = rng.uniform(-0.1, 0.1)
    P.set_inputs((0.2, -0.3, 0.1), (0.05, 0.0, -0.02))
    A, A_fd = P.jacobian(x), P.jacobian_fd(x)
    fd_dev.append(("generic state (non-equilibrium, a_ref != 0)", float(np.max(np.abs(A - A_fd))), float(np.max(np.abs(A)))))
    print("\nexact Jacobian (fmi2GetDirectionalDerivative) vs central differences of fmi2GetDerivatives "
          "(step 1e-6 max(1, |x_j|)):")
    worst = 0.0
    for label, dev, amax in fd_dev:
        print(f"  {label:55s} max |J - J_fd| = {dev:.2e}   (max |J| = {amax:.3g})")
        worst = max(worst, dev)
    ok = worst < FD_TOL
    print(f"  worst {worst:.2e} -> {'agree to 1e-6' if ok else 'DISAGREE beyond 1e-6'}")

    # ---- 2. stability map over the straight-driving equilibria --------------------------------
    # every caster trailing (T, theta = 0) or leading (L, theta = 180 deg), every motion direction
    gammas = np.arange(0.0, 360.0 - 1e-9, args.gamma_step)
    speeds = np.array([float(v) for v in args.speeds.split(",")])
    patterns = [tuple(180.0 * ((m >> i) & 1) for i in range(3)) for m in range(8)]
    tags = ["".join("L" if p else "T" for p in pat) for pat in patterns]
    pmap = np.empty((len(patterns), len(gammas)))
    punst = np.empty((len(patterns), len(gammas)), int)
    pres = 0.0
    t0 = time.perf_counter()
    for a, pat in enumerate(tqdm(patterns, desc="equilibria x motion direction", unit="pattern")):
        for b, g in enumerate(gammas):
            x = driving_state(P, pat, g, speed)
            A = P.jacobian(x)
            drop = cyclic_states(A, names)
            Ar, rn = reduced(A, names, drop)
            pres = max(pres, float(np.max(np.abs([P.f(x)[names.index(n)] for n in rn]))))
            w = np.linalg.eigvals(Ar)
            pmap[a, b], punst[a, b] = max_real(w), n_unstable(w)
    vmap = np.empty((len(patterns), len(speeds)))
    for a, pat in enumerate(patterns):
        for b, sp in enumerate(speeds):
            x = driving_state(P, pat, gamma9, sp)
            A = P.jacobian(x)
            vmap[a, b] = max_real(np.linalg.eigvals(reduced(A, names, cyclic_states(A, names))[0]))
    print(f"\nstability map: {len(patterns)} patterns x {len(gammas)} motion directions + "
          f"{len(speeds)} speeds, {len(patterns) * (len(gammas) + len(speeds))} linearisations in "
          f"{time.perf_counter() - t0:.1f} s; all equilibria (max |f| of the reduced states {pres:.1e})")
    print("equilibria (caster 1, 2, 3: T trailing, L leading), over all motion directions at "
          f"{speed:.3f} m/s; largest non-zero real part [1/s]; its ratio to |v|/d over the speeds:")
    for a, tag in enumerate(tags):
        ratio = vmap[a] / (speeds / 0.04)
        print(f"  {tag}: unstable eigenvalues {punst[a].min()}..{punst[a].max()}, "
              f"max Re {pmap[a].min():+.4f}..{pmap[a].max():+.4f}; "
              f"max Re / (|v|/d) = {ratio.min():+.4f}..{ratio.max():+.4f}")

    # ---- 3. root locus over K_p --------------------------------------------------------------
    kps = [float(s) for s in args.kp.split(",")]
    locus = {lab: [] for lab, _ in configs[:2]}
    for kp in tqdm(kps, desc="root locus over K_p", unit="K_p"):
        Pk = plants.get(kp, kp * kp / 4.0)
        for lab, th in configs[:2]:
            x = driving_state(Pk, th, gamma9, speed)
            A = Pk.jacobian(x)
            Ar, _ = reduced(A, names, cyclic_states(A, names))
            locus[lab].append(np.linalg.eigvals(Ar))
    print("root locus (K_i = K_p^2/4): largest real part of the non-zero eigenvalues [1/s]")
    for lab in locus:
        print(f"  {lab:55s} " + "  ".join(f"K_p={kp:g}: {max_real(w):+.3f}" for kp, w in zip(kps, locus[lab])))

    # ---- 4. the flip of fig9p, predicted from the leading eigenvalue ------------------------
    try:
        predict_flip(args, out)
    except Exception as e:   # CS part; keep the ME results
        print(f"(flip prediction skipped: {type(e).__name__}: {e})")

    # ---- outputs -----------------------------------------------------------------------------
    with open(out / "stability.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["what", "pattern", "gamma_deg", "speed", "K_p", "max_re_nonzero", "n_unstable"])
        for a, tag in enumerate(tags):
            for b, g in enumerate(gammas):
                wr.writerow(["equilibrium", tag, g, speed, 4.0, pmap[a, b], punst[a, b]])
            for b, sp in enumerate(speeds):
                wr.writerow(["speed_scan", tag, gamma9, sp, 4.0, vmap[a, b], ""])
        for lab in locus:
            for kp, w in zip(kps, locus[lab]):
                wr.writerow(["locus", "LLL" if "lead" in lab else "TTT", gamma9, speed, kp, max_real(w), n_unstable(w)])
        for label, dev, amax in fd_dev:
            wr.writerow(["fd_check: " + label, "", "", "", 4.0, dev, ""])
    plot(out, args, gammas, speeds, tags, pmap, punst, vmap, kps, locus, summary, configs)
    print(f"-> {out / 'stability_map.png'}, {out / 'stability_locus.png'}, {out / 'stability.csv'} "
          f"({time.perf_counter() - t_start:.1f} s)")
    return 0 if ok else 1


def predict_flip(args, out):
    """Isolated leading caster in pure translation: tan(eps/2) = tan(eps0/2) e^{s/d}, eps the
    deviation from leading, s the distance travelled.  Half-way (eps = 90 deg) after
    s = d ln(1/tan(eps0/2)).  Compare with fig9p run through the same FMU as Co-Simulation."""
    from c3p_fmu import SCENARIOS, C3PFmu, vec
    sc = SCENARIOS["fig9p"]
    with C3PFmu(args.fmu) as f:
        res = f.run(sc, t_end=1.5)
    t = res["time"]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res["X"]), np.diff(res["Y"])))])
    ts = vec(res, "theta_s")
    d = 0.04
    print("fig9p (CS, same FMU): flip of casters 2 and 3 from 0.5 deg off leading")
    for i in (1, 2):
        eps0 = abs(sc.theta_s0_deg[i] - 135.0) * DEG
        s_pred = d * math.log(1.0 / math.tan(eps0 / 2))
        k = int(np.nonzero(np.abs(ts[:, i] - 135.0 * DEG) >= 90 * DEG)[0][0])
        print(f"  caster {i + 1}: half-way at t = {t[k]:.3f} s after s = {s[k]:.4f} m travelled; "
              f"isolated-caster prediction s = d ln(1/tan(eps0/2)) = {s_pred:.4f} m")


def plot(out, args, gammas, speeds, tags, pmap, punst, vmap, kps, locus, summary, configs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    fig, axs = plt.subplots(1, 3, figsize=(17, 5.4), gridspec_kw={"width_ratios": [1.15, 1.0, 1.0]})
    ax = axs[0]
    lim = max(1.0, float(np.max(np.abs(pmap))))
    im = ax.imshow(pmap, aspect="auto", cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -lim, lim),
                   extent=(gammas[0] - args.gamma_step / 2, gammas[-1] + args.gamma_step / 2, len(tags) - 0.5, -0.5))
    for a in range(len(tags)):
        u = sorted(set(punst[a].tolist()))
        ax.text(180.0, a, f"{'/'.join(map(str, u))} unstable, max Re {pmap[a].max():+.2f}",
                ha="center", va="center", fontsize=8, color="w" if abs(pmap[a].max()) > 0.5 * lim else "k")
    ax.set_yticks(range(len(tags)), tags)
    ax.set_xlabel("motion direction in the platform frame [deg]")
    ax.set_ylabel("caster 1, 2, 3: T = trailing, L = leading")
    ax.set_title(f"(a) all straight-driving equilibria at {args.speed:.3f} m/s:\n"
                 "largest real part of the non-zero eigenvalues", fontsize=10)
    fig.colorbar(im, ax=ax, label="[1/s]")

    ax = axs[1]
    for a, tag in enumerate(tags):
        ax.plot(speeds, vmap[a], "o-" if tag in ("TTT", "LLL") else ".--", lw=2 if tag in ("TTT", "LLL") else 1,
                label=tag)
    ax.plot(speeds, speeds / 0.04, "k:", lw=1, label="|v|/d")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("speed |v| [m/s] (motion along (1, 1))")
    ax.set_ylabel("largest non-zero real part [1/s]")
    ax.set_title("(b) the growth rate of a leading caster is |v|/d:\nthe same per metre travelled at any speed", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3)

    ax = axs[2]
    lead, trail = configs[0][0], configs[1][0]
    for lab, mk, col in ((lead, "x", "#d62728"), (trail, "o", "#2ca02c")):
        w = summary[lab]
        nz = w[np.abs(w) > ZERO_EIG]
        ax.plot(w.real, w.imag, mk, color=col, ms=9, mfc="none" if mk == "o" else col,
                label=lab.split(" (")[0] + ": " + ", ".join(f"{x:+.2f}" for x in sorted(set(np.round(nz.real, 2)), reverse=True)))
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xscale("symlog", linthresh=1.0)
    rmax = max(float(np.max(np.abs(summary[lab].real))) for lab in (lead, trail))
    ax.set_xlim(-1.8 * rmax, 1.8 * rmax)
    ax.set_xlabel("Re λ [1/s] (symlog)")
    ax.set_ylabel("Im λ [1/s]")
    ax.set_title("(c) eigenvalues of the reduced closed loop, K_p = K_i = 4\n"
                 f"(+{int(np.sum(np.abs(summary[lead]) <= ZERO_EIG))} structural zeros each)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("C3P mode-1 loop linearised through the FMU (ME, fmi2GetDirectionalDerivative)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(out / "stability_map.png", dpi=90)
    plt.close(fig)

    fig, axs = plt.subplots(1, 2, figsize=(13.5, 5.2))
    cmap = plt.get_cmap("viridis")
    from matplotlib.colors import LogNorm
    norm = LogNorm(min(kps), max(kps))
    for ax, lab in zip(axs, locus):
        for kp, w in zip(kps, locus[lab]):
            ax.scatter(w.real, w.imag, color=cmap(norm(kp)), s=22)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xscale("symlog", linthresh=1.0)
        allre = np.concatenate([w.real for w in locus[lab]])
        ax.set_xlim(-1.6 * max(1.0, -allre.min()), 1.6 * max(1.0, allre.max()))
        ax.set_xlabel("Re λ [1/s] (symlog)")
        ax.set_ylabel("Im λ [1/s]")
        ax.grid(True, alpha=0.3)
        w4 = locus[lab][int(np.argmin(np.abs(np.array(kps) - 4.0)))]
        lo, hi = float(np.min(w4.real)), float(np.max(w4.real))
        ax.set_title(f"{lab.split(' (')[0]}: root locus over K_p (K_i = K_p²/4)\n"
                     f"caster poles fixed at {hi if 'lead' in lab else lo:+.2f} 1/s", fontsize=10)
        fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="K_p [1/s]")
    fig.suptitle("The PI gain moves the velocity-loop poles; the caster poles ±|v|/d stay where they are", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(out / "stability_locus.png", dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
