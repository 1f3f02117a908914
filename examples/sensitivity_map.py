#!/usr/bin/env python3
"""Sensitivity map of the Fig. 9 flip through the Python package c3p (no FMU needed).

fig9p (c3p-model.md §7: mode 1, theta_s0 = (135, 135.5, 134.5) deg, step v_ref = (0.5, 0.5, 0))
is simulated with c3p.simulate; at every sample the exact Jacobian of the closed loop
(c3p.jacobian, from the symbolic derivation: the same as C3P.fmu's directional derivatives) is
taken over the whole trajectory in one batched call. The map shows, over time, how strongly the
platform acceleration a = dv/dt reacts to each state and input (log10 of the largest |d a_k/d z_j|
over the three axes k), and below it the largest real part of the eigenvalues of d rhs/d x
without the cyclic states X, Y, theta_x: positive while the casters lead (the unstable start),
zero to round-off (no growing mode left) once they trail.

    python examples/sensitivity_map.py            # -> examples/out/sensitivity_map.{png,csv}
    python examples/sensitivity_map.py --smoke    # 2 s (CI)

Needs the c3p wheel (`cargo xtask wheel`, pip install target/wheels/c3p-*.whl) and matplotlib.
"""
from __future__ import annotations

import argparse
import csv
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent

V_REF = [0.5, 0.5, 0.0]   # m/s, m/s, rad/s


def trajectory_jacobians(t_end: float):
    """(result, states (n, 15), inputs (n, 9), Jacobians (n, 15, 24)) of fig9p."""
    import c3p

    p = c3p.Params(mode=1, theta_s_0=np.radians([135.0, 135.5, 134.5]))
    res = c3p.simulate(p, t_end, reference={"v_ref": V_REF})
    x = np.column_stack([res[n] for n, _ in c3p.state_names()])
    n = len(res)
    # Model Exchange inputs: the reference in effect at each sample, no feed-forward
    u = np.column_stack([np.zeros((n, 3)), np.column_stack([res[f"v_ref_eff[{k}]"] for k in (1, 2, 3)]),
                         np.zeros((n, 3))])
    return res, x, u, c3p.jacobian(x, u, p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE / "out"), help="output directory")
    ap.add_argument("--t-end", type=float, default=4.0, help="simulated time (s)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 2 s")
    args = ap.parse_args(argv)
    try:
        import c3p
    except ImportError:
        print("error: needs the c3p package: `cargo xtask wheel`, then pip install target/wheels/c3p-*.whl",
              file=sys.stderr)
        return 2
    t_end = min(args.t_end, 2.0) if args.smoke else args.t_end
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    res, x, u, jac = trajectory_jacobians(t_end)
    t = res["time"]
    knowns = [n for n, _ in c3p.state_names()] + [n for n, _ in c3p.input_names(1)]
    rows_a = [i for i, (n, _) in enumerate(c3p.state_names()) if n.startswith("v[")]   # d v/dt = a
    sens = np.max(np.abs(jac[:, rows_a, :]), axis=1)                  # (n, 24)
    # X, Y and theta_x are cyclic (their Jacobian columns are exactly zero, see stability.py):
    # the eigenvalues of the other states' block are the loop's, beside one 0 per cyclic state
    names = [n for n, _ in c3p.state_names()]
    keep = [i for i, n in enumerate(names) if n not in ("X", "Y") and not n.startswith("theta_x")]
    assert not np.any(jac[:, :, [i for i in range(15) if i not in keep]]), "cyclic columns not zero"
    growth = np.max(np.linalg.eigvals(jac[:, keep][:, :, keep]).real, axis=1)  # 1/s
    k_max = int(np.argmax(growth))
    calm = np.nonzero(growth[k_max:] <= 1e-9)[0]
    k_stable = k_max + int(calm[0]) if calm.size else len(t) - 1

    csv_path = out / "sensitivity_map.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "max_re_eig"] + [f"max|d a/d {n}|" for n in knowns])
        for k in range(len(t)):
            w.writerow([f"{t[k]:.3f}", f"{growth[k]:.6e}"] + [f"{v:.6e}" for v in sens[k]])

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(10, 8), sharex=True, layout="constrained",
                                   gridspec_kw={"height_ratios": [3, 1]})
    with np.errstate(divide="ignore"):
        img = np.log10(sens.T)
    img[~np.isfinite(img)] = np.nan
    m = ax0.imshow(img, aspect="auto", origin="lower", extent=(t[0], t[-1], -0.5, len(knowns) - 0.5),
                   cmap="viridis", interpolation="nearest")
    ax0.set_yticks(range(len(knowns)), knowns, fontsize=7)
    ax0.set_title("fig9p: log10 max_k |d a_k / d z_j| along the run (exact, c3p.jacobian)")
    fig.colorbar(m, ax=[ax0, ax1], label="log10 (SI units of a per unit of z)")
    ax1.plot(t, growth)
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.set_ylabel("max Re eig (1/s)")
    ax1.set_xlabel("t (s)")
    png_path = out / "sensitivity_map.png"
    fig.savefig(png_path, dpi=110)

    print(f"{len(t)} Jacobians (15 x 24) along fig9p, {t_end:g} s -> {csv_path}, {png_path}")
    print(f"largest growth rate {growth[k_max]:.3f} 1/s at t = {t[k_max]:.3f} s; no growing mode "
          f"from t = {t[k_stable]:.3f} s on (max Re eig {growth[k_stable]:.1e} 1/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
