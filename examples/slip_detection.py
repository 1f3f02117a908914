#!/usr/bin/env python3
"""Wheel slip and the paper's slip detection (eq. 5) on the slip model, through the c3p package.

fig9p (c3p-model.md §7: mode 1, theta_s0 = (135, 135.5, 134.5) deg, step v_ref = (0.5, 0.5, 0))
on the slip model of §11 (`c3p.Params(model="c3p-slip")`: the wheels held by regularised
Coulomb friction, not by constraints), on a dry floor (mu = 0.8) and a slippery one (mu = 0.2).
The velocity loop senses what a real robot senses: the platform velocity of eq. (5) from the
wheel and steering rates, v_sensed = A+ [theta_x_dot; theta_s_dot]. Shown:

* true against sensed velocity: they part while the wheels slip;
* the eq. (5) residual (slip_indicator, the norm of (I - A A+)[theta_x_dot; theta_s_dot]) beside
  the largest slip speed of the wheels, and the share of the slip that eq. (5) can see at all;
* the friction the flips ask for, F / (mu N) per wheel: 1 means sliding;
* where the robot is against where its own odometry (v_sensed integrated) says it is: the drift
  the controller cannot see.

    python examples/slip_detection.py              # -> examples/out/slip_detection.{png,csv}
    python examples/slip_detection.py --smoke      # 1.5 s (CI)

Needs the c3p wheel (`cargo xtask wheel`, pip install target/wheels/c3p-*.whl) and matplotlib.
"""
from __future__ import annotations

import argparse
import csv
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent

V_REF = [0.5, 0.5, 0.0]          # m/s, m/s, rad/s
FLOORS = {"dry": 0.8, "slippery": 0.2}
SLIPPING = 0.01                  # m/s: a wheel slides faster than this


def run(mu: float, t_end: float):
    """fig9p on the slip model with friction coefficient mu; the result and derived series."""
    import c3p

    p = c3p.Params(model="c3p-slip", mode=1, mu=mu, theta_s_0=np.radians([135.0, 135.5, 134.5]))
    res = c3p.simulate(p, t_end, reference={"v_ref": V_REF}, output_interval=0.005)
    t = res["time"]
    slip = np.hypot(res["slip_long"], res["slip_lat"])                     # (n, 3) m/s
    use = np.hypot(res["friction_force_long"], res["friction_force_lat"]) / (mu * res["normal_load"])
    # the slip as the wheel and steering rates see it: theta_x_dot = w.v/r - s_l/r,
    # theta_s_dot = ... + s_t/d (c3p-model.md §11): its part outside the range of A is the residual
    seen = np.hypot.reduce(np.column_stack([res["slip_long"] / p["r"], res["slip_lat"] / p["d"]]), axis=1)
    vs = res["v_sensed"]
    odo = np.vstack([np.zeros(2), np.cumsum(0.5 * (vs[1:, :2] + vs[:-1, :2]) * np.diff(t)[:, None], axis=0)])
    drift = np.hypot(res["X"] - odo[:, 0], res["Y"] - odo[:, 1])
    return dict(res=res, t=t, slip=slip, use=use, seen=seen, odo=odo, drift=drift, mu=mu)


def summary(name: str, r: dict) -> dict:
    res, t, slip = r["res"], r["t"], r["slip"]
    fastest = slip.max(axis=1)
    sliding = fastest > SLIPPING
    ind = res["slip_indicator"]
    visible = np.where(r["seen"] > 1e-9, ind / np.maximum(r["seen"], 1e-300), np.nan)
    return {
        "floor": name,
        "mu": r["mu"],
        "max_slip_m_s": float(fastest.max()),
        "at_s": float(t[fastest.argmax()]),
        "sliding_s": float(sliding.sum() * (t[1] - t[0])),
        "max_friction_use": float(r["use"].max()),
        "max_indicator_rad_s": float(ind.max()),
        "indicator_while_sliding_min": float(ind[sliding].min()) if sliding.any() else float("nan"),
        "indicator_rolling_max": float(ind[~sliding].max()),
        "visible_share_while_sliding": (float(np.nanmedian(visible[sliding])) if sliding.any() else float("nan")),
        "max_true_minus_sensed_m_s": float(np.abs(res["v"] - res["v_sensed"]).max()),
        "odometry_drift_m": float(r["drift"][-1]),
        "final_theta_s_deg": [float(a) for a in np.degrees(res["theta_s"][-1])],
        "steps": res.stats["steps"],
    }


def plot(runs: dict, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(12, 8.5))
    colours = {"dry": "tab:blue", "slippery": "tab:red"}
    for name, r in runs.items():
        res, t, c = r["res"], r["t"], colours[name]
        ax[0, 0].plot(t, res["v[1]"], color=c, label=f"{name} (μ = {r['mu']}): true ẋ")
        ax[0, 0].plot(t, res["v_sensed[1]"], color=c, ls="--", label="sensed (eq. 5)")
        ax[0, 1].semilogy(t, np.maximum(r["slip"].max(axis=1), 1e-9), color=c, label=f"{name}: fastest wheel slip [m/s]")
        ax[0, 1].semilogy(t, np.maximum(res["slip_indicator"], 1e-9), color=c, ls=":", label="eq. (5) residual [rad/s]")
        for i in range(3):
            ax[1, 0].plot(t, r["use"][:, i], color=c, alpha=0.5 + 0.25 * i, label=f"{name}: wheel {i + 1}" if i == 0 else None)
        ax[1, 1].plot(t, 100 * r["drift"], color=c, label=f"{name}: {r['drift'][-1] * 100:.2f} cm at the end")
    ax[0, 0].set(xlabel="t [s]", ylabel="velocity [m/s]", title="true and sensed velocity", xlim=(0, 2))
    ax[0, 1].set(xlabel="t [s]", ylim=(1e-6, 50), title="slip and the eq. (5) residual")
    ax[0, 1].axhline(SLIPPING, color="grey", lw=0.7)
    ax[1, 0].set(xlabel="t [s]", ylabel="|F| / (μ N)", title="friction used (1: sliding)", xlim=(0, 2))
    ax[1, 1].set(xlabel="t [s]", ylabel="|p - p_odometry| [cm]", title="where the robot is against where its odometry says")
    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("fig9p on the slip model (c3p-model.md §11): a dry and a slippery floor")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE / "out"), help="output directory")
    ap.add_argument("--t-end", type=float, default=8.0, help="simulated time (s)")
    ap.add_argument("--smoke", action="store_true", help="CI mode: 1.5 s")
    args = ap.parse_args(argv)
    try:
        import c3p  # noqa: F401
    except ImportError:
        print("error: needs the c3p package: `cargo xtask wheel`, then pip install target/wheels/c3p-*.whl",
              file=sys.stderr)
        return 2
    t_end = min(args.t_end, 1.5) if args.smoke else args.t_end
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = {name: run(mu, t_end) for name, mu in FLOORS.items()}
    rows = [summary(name, r) for name, r in runs.items()]
    with open(out / "slip_detection.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["floor", "t", "X", "Y", "v_x", "v_y", "v_sensed_x", "v_sensed_y", "fastest_slip", "slip_indicator",
                    "max_friction_use", "odometry_drift"])
        for name, r in runs.items():
            res = r["res"]
            for k in range(len(r["t"])):
                w.writerow([name, r["t"][k], res["X"][k], res["Y"][k], res["v[1]"][k], res["v[2]"][k],
                            res["v_sensed[1]"][k], res["v_sensed[2]"][k], r["slip"][k].max(),
                            res["slip_indicator"][k], r["use"][k].max(), r["drift"][k]])
    plot(runs, out / "slip_detection.png")
    for s in rows:
        print(f"{s['floor']:>9} floor, mu = {s['mu']}: fastest slip {s['max_slip_m_s']:.3g} m/s at {s['at_s']:.3f} s, "
              f"sliding (> {SLIPPING} m/s) for {s['sliding_s']:.3f} s, friction used up to {s['max_friction_use']:.3f}; "
              f"eq. (5) residual up to {s['max_indicator_rad_s']:.3g} rad/s (rolling: <= {s['indicator_rolling_max']:.3g}, "
              f"sliding: >= {s['indicator_while_sliding_min']:.3g}), share of the slip it sees while sliding "
              f"{s['visible_share_while_sliding']:.2f}; true - sensed velocity up to {s['max_true_minus_sensed_m_s']:.3g} m/s; "
              f"odometry drift {s['odometry_drift_m'] * 100:.3f} cm; final theta_s "
              f"{', '.join(f'{a:.2f}' for a in s['final_theta_s_deg'])} deg; {s['steps']} Rodas4 steps")
    print(f"wrote {out / 'slip_detection.png'} and {out / 'slip_detection.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
