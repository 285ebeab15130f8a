"""Stick-figure snapshots of the synthetic walker, to check that the gaits look natural.

Writes ``<out>/walker_snapshots.png`` (one row per style / march degree: side
view of one cycle in the world frame, spread apart, left limbs blue, right
limbs red, ground line, phase under each figure), ``<out>/walker_views.png``
(the normalised patterns at a few azimuths / elevations),
``<out>/walker_ankle_paths.png`` (world paths of the ankles and pelvis: planted
feet are flat stretches) and ``<out>/gait_figures.json``, and prints a table of
gait figures (cadence, speed, stride, duty factor, share of time with both
ankles up, stance-foot slip relative to the speed, ground error, swing
clearance, pelvis bounce, hip/knee/elbow angle ranges).

Run: ``.venv/bin/python scripts/plot_walker.py [--quick] [--out reports/plot_walker] [--seed S]``
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from vision_motion import walker as W
from vision_motion.markers import MARKER_INDEX, SKELETON_SEGMENTS

ROWS = [("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.25), ("march", 0.5), ("march", 0.75), ("march", 1.0)]


def _side(a: int, b: int) -> str:
    names = {v: k for k, v in MARKER_INDEX.items()}
    pair = names[a] + names[b]
    return "left" if "left" in pair else "right" if "right" in pair else "mid"


COLORS = {"left": "tab:blue", "right": "tab:red", "mid": "k"}


def gait_figures(style: str, m: float, seed: int | None) -> dict[str, float]:
    """Cadence, speed, flight, stance-foot slip and ground error, swing clearance and angle ranges."""
    fps = 400.0
    mot = W.simulate_walker(style, march_degree=m, cycles=1.0, fps=fps, random_state=seed)
    path = W.pelvis_path(style, march_degree=m, params=mot.params)
    j = mot.joints3d
    h = mot.params.ankle_height
    phase = W.limp_warp(mot.phase) % 1.0 if style == "limp" else mot.phase
    speed = mot.stride_m * mot.params.cadence_hz
    slip, yerr, clear = [], [], []
    for name, start in (("left_ankle", 0.0), ("right_ankle", 0.5)):
        ank = j[:, MARKER_INDEX[name]]
        rel = np.mod(phase - start, 1.0)
        flat = rel <= W.FLAT_FOOT_SHARE * path.duty
        swing = (rel > path.duty + 0.03) & (rel < 0.97)
        vx = np.gradient(ank[:, 0], 1.0 / fps)
        slip.append(np.abs(vx[flat]))
        yerr.append(np.abs(ank[flat, 1] - h))
        clear.append(ank[swing, 1] - h)
    ank_y = j[:, [MARKER_INDEX["left_ankle"], MARKER_INDEX["right_ankle"]], 1]
    ang = W.joint_angles(style, np.linspace(0, 1, 401), march_degree=m, params=mot.params)
    return {
        "cadence_hz": mot.params.cadence_hz,
        "steps_per_min": 120 * mot.params.cadence_hz,
        "speed_mps": speed,
        "stride_m": mot.stride_m,
        "duty": path.duty,
        "both_feet_up": float(np.mean((ank_y > h + 0.02).all(1))),
        "slip_rel_speed": float(np.concatenate(slip).mean() / speed),
        "ground_err_cm": 100 * float(np.concatenate(yerr).mean()),
        "min_ankle_cm": 100 * float(ank_y.min() - h),
        "swing_clear_cm": 100 * float(np.concatenate(clear).min()),
        "bounce_cm": 100 * float(np.ptp(j[:, MARKER_INDEX["hip"], 1])),
        "hip_min_deg": float(ang["hip_flexion"].min()),
        "hip_max_deg": float(ang["hip_flexion"].max()),
        "knee_min_deg": float(ang["knee_flexion"].min()),
        "knee_max_deg": float(ang["knee_flexion"].max()),
        "elbow_max_deg": float(ang["elbow_flexion"].max()),
    }


def plot_snapshots(path: Path, seed: int | None, n_snap: int, rows: list[tuple[str, float]] = ROWS) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(16, 2.6 * len(rows)) if len(rows) > 1 else (1.3 * n_snap, 3.4), squeeze=False)
    for ax, (style, m) in zip(axes[:, 0], rows):
        mot = W.simulate_walker(style, march_degree=m, cycles=1.0, fps=n_snap * W.sample_params(style).cadence_hz, random_state=seed)
        j = mot.joints3d.copy()
        spread = np.arange(j.shape[0]) * 0.9  # separate the snapshots beyond the real translation
        j[..., 0] += spread[:, None] - np.arange(j.shape[0])[:, None] * 0.0
        for k in range(j.shape[0]):
            # draw far (left, -z) side first, near side on top
            for a, b in sorted(SKELETON_SEGMENTS, key=lambda s: _side(*s) != "left"):
                ax.plot(j[k, [a, b], 0], j[k, [a, b], 1], color=COLORS[_side(a, b)], lw=1.6)
            ax.plot(j[k, :, 0], j[k, :, 1], "k.", ms=3)
            ax.text(j[k, MARKER_INDEX["hip"], 0], -0.15, f"{mot.phase[k]:.2f}", ha="center", fontsize=7)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_aspect("equal")
        ax.set_ylim(-0.25, 1.9)
        ax.set_title(f"{style}" + (f" degree {m:g}" if style == "march" else "") + " (side view, phase under each figure; blue = left, red = right)", fontsize=9)
        ax.set_yticks([0, 1])
    fig.tight_layout()
    fig.savefig(path, dpi=80 if len(rows) > 1 else 110)
    plt.close(fig)


def plot_views(path: Path, seed: int | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    views = [(0, 0), (25, 0), (-25, 0), (0, 25), (0, -25), (45, 20)]
    fig, axes = plt.subplots(2, len(views), figsize=(3 * len(views), 6))
    for col, (az, el) in enumerate(views):
        for row, style in enumerate(("walk", "run")):
            pat = W.walker_pattern(style, azimuth=az, elevation=el, random_state=seed).points
            ax = axes[row, col]
            for k in range(0, pat.shape[0] - 1, 4):
                for a, b in SKELETON_SEGMENTS:
                    ax.plot(pat[k, [a, b], 0] + 1.2 * (k // 4), pat[k, [a, b], 1], color=COLORS[_side(a, b)], lw=1)
            ax.set_aspect("equal")
            ax.set_title(f"{style} az {az} el {el}", fontsize=8)
            ax.set_xticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


def plot_ankle_paths(path: Path, seed: int | None) -> None:
    """World paths (side view) of both ankles and the pelvis over two cycles: planted feet show as flat stretches."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(ROWS), 1, figsize=(12, 1.9 * len(ROWS)), squeeze=False)
    for ax, (style, m) in zip(axes[:, 0], ROWS):
        mot = W.simulate_walker(style, march_degree=m, cycles=2.0, fps=100.0, random_state=seed)
        j = mot.joints3d
        for name, color in (("left_ankle", "tab:blue"), ("right_ankle", "tab:red")):
            ax.plot(j[:, MARKER_INDEX[name], 0], j[:, MARKER_INDEX[name], 1], color=color, lw=1.2, label=name)
        ax.plot(j[:, MARKER_INDEX["hip"], 0], j[:, MARKER_INDEX["hip"], 1] - 0.6, color="k", lw=1, label="hip - 0.6 m")
        ax.axhline(mot.params.ankle_height, color="0.6", lw=0.6, ls="--")
        ax.set_title(f"{style}" + (f" degree {m:g}" if style == "march" else "") + f": ankle and pelvis paths (m), stride {mot.stride_m:.2f} m", fontsize=8)
        ax.set_ylim(0.0, 0.6)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports/plot_walker")
    ap.add_argument("--seed", type=int, default=None, help="population member (default: canonical walker)")
    ap.add_argument("--quick", action="store_true", help="fewer snapshots")
    ap.add_argument("--only", default=None, help="also write <out>/walker_<STYLE>[_<M>].png for one row, e.g. run or march:1")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plot_snapshots(out / "walker_snapshots.png", args.seed, 8 if args.quick else 12)
    plot_views(out / "walker_views.png", args.seed)
    plot_ankle_paths(out / "walker_ankle_paths.png", args.seed)
    if args.only:
        style, _, m = args.only.partition(":")
        plot_snapshots(out / f"walker_{style}{'_' + m if m else ''}.png", args.seed, 10, [(style, float(m or 0.0))])
    table = {f"{s}{'' if s != 'march' else f' {m:g}'}": gait_figures(s, m, args.seed) for s, m in ROWS}
    cols = list(next(iter(table.values())))[1:]
    print(f"{'style':<11}" + "".join(f"{c[:9]:>10}" for c in cols))
    for name, row in table.items():
        print(f"{name:<11}" + "".join(f"{row[c]:>10.3f}" for c in cols))
    (out / "gait_figures.json").write_text(json.dumps(table, indent=1))
    print(f"wrote {out / 'walker_snapshots.png'}, {out / 'walker_views.png'}, {out / 'walker_ankle_paths.png'}, {out / 'gait_figures.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
