#!/usr/bin/env python3
"""Top view of C3P, animated from a scenario CSV: platform, hips, steering links, wheels, the
rolling directions and the path, with the time and the steering angles on screen.

    python examples/animate.py                          # fig9p -> examples/out/fig9p.gif (+ .mp4)
    python examples/animate.py --csv examples/out/fig7.csv --speed 1
    python examples/animate.py --frame 0.55             # also one PNG frame at t = 0.55 s
    python examples/animate.py --smoke                  # 1 s, a few frames, small (CI)

The CSV is the one `paper_scenarios.py` writes (columns time, X, Y, phi, theta_s[i],
theta_x_dot[i], v[k], ...).  If it is missing, the scenario (--scenario, default fig9p) is run
through C3P.fmu first and the CSV written to --out (--smoke always runs 1 s of it into
<out>/<scenario>_smoke.csv).

Geometry (c3p-model.md §1-§2, world frame): hip i at H_i = (X, Y) + R(phi) h (cos alpha_i,
sin alpha_i); leg heading beta_i = phi + theta_s_i; rolling direction w_i = (-sin beta_i,
cos beta_i); the wheel centre and contact point at C_i = H_i - d w_i (trailing offset).  The wheel
is drawn to scale (diameter 2r along w_i, width --wheel-width), its arrow is the contact-point
velocity r theta_x_dot_i w_i.  A caster whose wheel rolls backwards (theta_x_dot < 0) leads its
hip, the unstable orientation, and is drawn red; a trailing one (theta_x_dot > 0) green.
The view follows the platform; the full path is drawn in world coordinates.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import shutil
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
REPO = HERE.parent

ALPHA_DEG = (30.0, 150.0, 270.0)      # hip angles of robots/c3p.toml (structural)
LEAD, TRAIL, IDLE = "#d62728", "#2ca02c", "0.4"


def load_csv(path: pathlib.Path) -> dict:
    with open(path) as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, j] for j, n in enumerate(names)}


def ensure_csv(args) -> pathlib.Path:
    """The CSV to animate: --csv, or <out>/<scenario>.csv, run through the FMU if missing."""
    if args.csv:
        p = pathlib.Path(args.csv)
        if not p.is_file():
            sys.exit(f"error: {p} not found")
        return p
    out = pathlib.Path(args.out)
    p = out / (f"{args.scenario}_smoke.csv" if args.smoke else f"{args.scenario}.csv")
    if p.is_file() and not args.smoke:
        return p
    from c3p_fmu import SCENARIOS, C3PFmu
    import paper_scenarios
    fmu_path = pathlib.Path(args.fmu)
    if not fmu_path.is_file():
        sys.exit(f"error: {p} missing and {fmu_path} not found; build it with `cargo xtask fmu` or pass --fmu")
    sc = SCENARIOS[args.scenario]
    t_end = args.t_end if args.smoke else sc.t_end     # the whole scenario, as paper_scenarios.py
    out.mkdir(parents=True, exist_ok=True)
    with C3PFmu(str(fmu_path)) as f:
        res = f.run(sc, t_end=t_end)
    paper_scenarios.write_csv(p, res)
    print(f"ran {args.scenario} through {fmu_path} for {t_end:g} s -> {p}")
    return p


def geometry(res: dict, k: int, h: float, d: float, n: int):
    """Hips H (n,2), wheel centres C (n,2), rolling directions w (n,2) at sample k
    (k a slice: arrays (samples, n, 2))."""
    X, Y, phi = (np.asarray(res[c][k])[..., None] for c in ("X", "Y", "phi"))
    al = np.radians(ALPHA_DEG[:n]) if n <= 3 else 2 * np.pi * np.arange(n) / n
    H = np.stack([X + h * np.cos(phi + al), Y + h * np.sin(phi + al)], axis=-1)
    beta = phi + np.stack([res[f"theta_s[{i + 1}]"][k] for i in range(n)], axis=-1)
    w = np.stack([-np.sin(beta), np.cos(beta)], axis=-1)
    C = H - d * w
    return H, C, w


def wheel_outline(c, w, r, width):
    """Rectangle (5,2) centred at c: length 2r along w, `width` across."""
    a = np.array([w[1], -w[0]])          # axle direction a = w rotated by -90 deg
    pts = [c + r * w + 0.5 * width * a, c - r * w + 0.5 * width * a,
           c - r * w - 0.5 * width * a, c + r * w - 0.5 * width * a]
    return np.array(pts + [pts[0]])


def build(res, args, n):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    t = res["time"]
    ts_deg = np.stack([res[f"theta_s[{i + 1}]"] for i in range(n)], axis=1) / (math.pi / 180)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(args.width, args.width * 0.5),
                                  gridspec_kw={"width_ratios": [1.0, 1.0]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.plot(res["X"], res["Y"], color="0.6", lw=1, ls="--", zorder=1)           # whole path
    trail, = ax.plot([], [], color="k", lw=1.5, zorder=2, label="path of the centre")
    contact = [ax.plot([], [], color=colors[i], lw=0.8, alpha=0.8, zorder=2)[0] for i in range(n)]
    plat = Polygon(np.zeros((n, 2)), closed=True, fc="#c6dbef", ec="#08519c", lw=1.5, alpha=0.6, zorder=1.5)
    ax.add_patch(plat)
    front, = ax.plot([], [], color="#08519c", lw=1.5, zorder=4)            # platform +x axis
    links = [ax.plot([], [], color="k", lw=2.5, solid_capstyle="round", zorder=5)[0] for _ in range(n)]
    hips = ax.scatter(np.zeros(n), np.zeros(n), s=30, c="k", zorder=6)
    wheels = [Polygon(np.zeros((5, 2)), closed=True, fc=IDLE, ec="k", lw=0.8, zorder=6) for _ in range(n)]
    for p in wheels:
        ax.add_patch(p)
    arrows = [ax.annotate("", xy=(0, 0), xytext=(0, 0), zorder=7,
                          arrowprops=dict(arrowstyle="->", color="k", lw=1.2)) for _ in range(n)]
    varrow = ax.annotate("", xy=(0, 0), xytext=(0, 0), zorder=7,
                         arrowprops=dict(arrowstyle="-|>", color="#08519c", lw=1.5))
    labels = [ax.text(0, 0, str(i + 1), fontsize=9, ha="center", va="center", zorder=8,
                      color=colors[i], fontweight="bold") for i in range(n)]
    info = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", ha="left", family="monospace",
                   fontsize=9, bbox=dict(fc="white", ec="0.7", alpha=0.85), zorder=9)
    ax.text(0.98, 0.98, "wheel: green trailing, red leading\nblack arrow: contact velocity x "
            f"{args.arrow_scale:g} s\nblue arrow: platform velocity x {args.arrow_scale:g} s\n"
            "blue line: platform +x axis; dashed: whole path",
            transform=ax.transAxes, va="top", ha="right", fontsize=7,
            bbox=dict(fc="white", ec="0.7", alpha=0.85), zorder=9)
    title = args.title or pathlib.Path(args.csv_path).stem
    ax.set_title(f"{title}: top view (to scale), view follows the platform", fontsize=10)

    for i in range(n):
        ax2.plot(t, ts_deg[:, i], color=colors[i], label=rf"$\theta_{{s{i + 1}}}$")
    cursor = ax2.axvline(t[0], color="k", lw=1)
    dots = ax2.scatter(np.full(n, t[0]), ts_deg[0], c=colors[:n], zorder=5)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("steering angle relative to the platform [deg]")
    ax2.set_title("steering angles (continuous, not wrapped)", fontsize=10)
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8, loc="best")
    fig.tight_layout()

    half = args.view
    path_xy = np.stack([res["X"], res["Y"]], axis=1)
    txd = np.stack([res[f"theta_x_dot[{i + 1}]"] for i in range(n)], axis=1)
    v = np.stack([res["v[1]"], res["v[2]"]], axis=1)

    def draw(k):
        H, C, w = geometry(res, k, args.h, args.d, n)
        plat.set_xy(H)
        X, Y, phi = res["X"][k], res["Y"][k], res["phi"][k]
        front.set_data([X, X + 0.5 * args.h * math.cos(phi)], [Y, Y + 0.5 * args.h * math.sin(phi)])
        trail.set_data(path_xy[:k + 1, 0], path_xy[:k + 1, 1])
        hips.set_offsets(H)
        lines = []
        for i in range(n):
            links[i].set_data([H[i, 0], C[i, 0]], [H[i, 1], C[i, 1]])
            wheels[i].set_xy(wheel_outline(C[i], w[i], args.r, args.wheel_width))
            s = txd[k, i]
            wheels[i].set_facecolor(TRAIL if s > 1e-9 else LEAD if s < -1e-9 else IDLE)
            tip = C[i] + args.arrow_scale * args.r * s * w[i]
            arrows[i].xy, arrows[i].xyann = tuple(tip), tuple(C[i])
            rad = (H[i] - (X, Y)) / args.h                 # label beside the hip, inside
            labels[i].set_position(tuple(H[i] - 0.035 * rad + 0.05 * np.array([rad[1], -rad[0]])))
            contact[i].set_data(res["_cx"][i][:k + 1], res["_cy"][i][:k + 1])
            lead = "lead " if s < -1e-9 else "trail" if s > 1e-9 else "     "
            lines.append(f"θs{i + 1} = {ts_deg[k, i]:8.2f}°  {lead}")
        varrow.xy = (X + args.arrow_scale * v[k, 0], Y + args.arrow_scale * v[k, 1])
        varrow.xyann = (X, Y)
        info.set_text(f"t = {t[k]:6.3f} s   |v| = {np.hypot(*v[k]):.3f} m/s\n" + "\n".join(lines))
        ax.set_xlim(X - half, X + half)
        ax.set_ylim(Y - half, Y + half)
        cursor.set_xdata([t[k], t[k]])
        dots.set_offsets(np.stack([np.full(n, t[k]), ts_deg[k]], axis=1))

    # contact-point paths (world frame), all samples at once (geometry() broadcasts over k)
    _, C_all, _ = geometry(res, slice(None), args.h, args.d, n)
    res["_cx"], res["_cy"] = [C_all[:, i, 0] for i in range(n)], [C_all[:, i, 1] for i in range(n)]
    return fig, draw


def main(argv=None) -> int:
    from c3p_fmu import add_io_arguments, fmu_and_out  # noqa: F401 (c3p_fmu imports fmpy)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv", default=None, help="scenario CSV (default <out>/<scenario>.csv)")
    ap.add_argument("--scenario", default="fig9p", help="scenario run through the FMU if the CSV is missing")
    add_io_arguments(ap, REPO, HERE)
    ap.add_argument("--t-end", type=float, default=3.0, help="animate up to this time [s] (default 3; 0 = all)")
    ap.add_argument("--speed", type=float, default=0.5, help="simulated seconds per second of animation (0.5)")
    ap.add_argument("--fps", type=float, default=12.0, help="frames per second (12)")
    ap.add_argument("--dpi", type=float, default=80.0, help="resolution of the GIF/MP4 (80)")
    ap.add_argument("--width", type=float, default=12.0, help="figure width [in] (12)")
    ap.add_argument("--view", type=float, default=0.5, help="half width of the view [m] (0.5)")
    ap.add_argument("--frame", type=float, action="append", default=[],
                    help="also write a PNG of the frame at this time [s] (repeatable)")
    ap.add_argument("--no-mp4", action="store_true", help="GIF only, even if ffmpeg is present")
    ap.add_argument("--h", type=float, default=0.343, help="hip radius [m]")
    ap.add_argument("--d", type=float, default=0.04, help="caster offset [m]")
    ap.add_argument("--r", type=float, default=0.04, help="wheel radius [m]")
    ap.add_argument("--wheel-width", type=float, default=0.03, help="drawn wheel width [m]")
    ap.add_argument("--arrow-scale", type=float, default=0.25, help="arrow length = velocity x this [s]")
    ap.add_argument("--title", default=None)
    ap.add_argument("--smoke", action="store_true", help="CI mode: 1 s of fig9p, 6 small frames, GIF only")
    args = ap.parse_args(argv)
    if args.smoke:
        args.t_end = 1.0
        args.speed, args.fps, args.dpi, args.width, args.no_mp4 = 1.0, 6.0, 40.0, 10.0, True
        args.frame = args.frame or [0.55]

    csv_path = ensure_csv(args)
    args.csv_path = str(csv_path)
    res = load_csv(csv_path)
    t = res["time"]
    if args.t_end:
        keep = t <= args.t_end + 1e-12
        res = {k: v[keep] for k, v in res.items()}
        t = res["time"]
    n = sum(1 for k in res if k.startswith("theta_s["))
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = csv_path.stem

    fig, draw = build(res, args, n)
    for tf in args.frame:
        k = int(np.argmin(np.abs(t - tf)))
        draw(k)
        p = out / f"{stem}_frame_{t[k]:.3f}s.png"
        fig.savefig(p, dpi=100)
        print(f"frame t = {t[k]:.3f} s -> {p}")

    # frame times: one every speed/fps simulated seconds, always the last sample
    dt_frame = args.speed / args.fps
    ft = np.arange(t[0], t[-1] + 1e-12, dt_frame)
    ks = np.unique(np.searchsorted(t, ft - 1e-9).clip(0, len(t) - 1))
    if ks[-1] != len(t) - 1:
        ks = np.append(ks, len(t) - 1)

    from matplotlib.animation import FuncAnimation, PillowWriter, FFMpegWriter
    from tqdm import tqdm
    anim = FuncAnimation(fig, lambda j: draw(ks[j]), frames=len(ks), blit=False)
    targets = [("gif", PillowWriter(fps=args.fps))]
    if not args.no_mp4:
        if shutil.which("ffmpeg"):
            targets.append(("mp4", FFMpegWriter(fps=args.fps, bitrate=2000)))
        else:
            print("ffmpeg not found: GIF only (apt-get install ffmpeg for an MP4)")
    for ext, writer in targets:
        p = out / f"{stem}.{ext}"
        t0 = time.perf_counter()
        with tqdm(total=len(ks), desc=f"{stem}.{ext}", unit="frame") as bar:
            anim.save(p, writer=writer, dpi=args.dpi, progress_callback=lambda i, nf: bar.update(1))
        print(f"{p}: {len(ks)} frames, t = {t[ks[0]]:.3f}..{t[ks[-1]]:.3f} s at {args.speed:g}x, "
              f"{args.fps:g} fps, {p.stat().st_size / 1e3:.0f} kB, {time.perf_counter() - t0:.1f} s to render")
    ts_end = [math.degrees(res[f"theta_s[{i + 1}]"][-1]) for i in range(n)]
    print(f"final theta_s = ({', '.join(f'{x:.3f}' for x in ts_end)}) deg at t = {t[-1]:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
