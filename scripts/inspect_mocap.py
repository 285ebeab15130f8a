"""Inspect every BVH clip of ../shared/mocap and compare with the figures in its README.

Prints one row per file: skeleton, fps, frames, speed (m/s), heading change (deg, + = left turn), travel vs
facing (deg; 0 forward, +90 toward the performer's left, 180 backward) and cadence (steps/min), each next to the
README figure, and writes reports/inspect_mocap/inspect_mocap.json plus a top view of the hip paths (PNG).

Methods (vision_motion.bvh.motion_summary): speed = horizontal hip path / ((frames - 1) / fps); heading change =
mean shoulder-line facing over the last second minus the first second (stride-averaged; the README takes the
last minus the first frame, shown as "dh 1f"); travel vs facing = circular mean over the middle half; cadence
from the peaks of the horizontal ankle distance.

With --compare-bvhio (needs `pip install bvhio`), the forward kinematics of every file is compared with
bvhio's (max joint-position difference over all joints and frames).

Data credits (keep them with any output): Bandai-Namco Research Motion Dataset, CC BY-NC 4.0, Kobayashi et al.,
arXiv:2306.08861 (2023); CMU Graphics Lab Motion Capture Database: "The data used in this project was obtained
from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."

Usage: .venv/bin/python scripts/inspect_mocap.py [--mocap ../shared/mocap] [--out reports/inspect_mocap] [--quick]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from vision_motion import bvh as B
from vision_motion.evaluation import save_json
from vision_motion.markers import MARKER_INDEX

ROOT = Path(__file__).resolve().parents[1]


def readme_table(mocap: Path) -> dict[str, dict[str, float | str]]:
    """The per-clip table of the mocap README, keyed by relative path."""
    rows: dict[str, dict[str, float | str]] = {}
    readme = mocap / "README.md"
    if not readme.is_file():
        return rows
    for line in readme.read_text().splitlines():
        cells = [c.strip().strip("`") for c in line.strip().strip("|").split("|")]
        if len(cells) == 9 and cells[0].endswith(".bvh"):
            rows[cells[0]] = {
                "skeleton": cells[1], "licence": cells[2], "fps": float(cells[3]), "frames": int(cells[4]),
                "speed_mps": float(cells[5]), "heading_change_deg": float(cells[6]),
                "travel_vs_facing_deg": float(cells[7]), "cadence_steps_per_min": float(cells[8]),
            }
    return rows


def one_frame_heading_change(m: B.Motion3D) -> float:
    """Shoulder-line facing of the last frame minus the first (the README's method)."""
    lr = m.joints3d[:, MARKER_INDEX["right_shoulder"]] - m.joints3d[:, MARKER_INDEX["left_shoulder"]]
    yaw = np.unwrap(np.arctan2(lr[:, 0], lr[:, 2]))
    return float(np.degrees(yaw[-1] - yaw[0]))


def bvhio_difference(path: Path) -> dict[str, float]:
    """Max |our FK - bvhio FK| over all joints and frames, in file units, and both run times."""
    import bvhio  # optional, only for this comparison

    data = B.parse_bvh(path.read_text(), source=str(path))
    t0 = time.perf_counter()
    ours = B.forward_kinematics(data)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    root = bvhio.readAsHierarchy(str(path))
    by_name = {j.Name: j for j, _, _ in root.layout()}
    order = [by_name[n] for n in data.names]
    theirs = np.empty_like(ours)
    for k in range(data.n_frames):
        root.loadPose(k)
        for i, j in enumerate(order):
            theirs[k, i] = tuple(j.PositionWorld)
    t_theirs = time.perf_counter() - t0
    return {"max_abs_diff_file_units": float(np.abs(ours - theirs).max()), "ours_s": t_ours, "bvhio_s": t_theirs}


def _fmt(v: float, spec: str) -> str:
    return "nan" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def plot_paths(results: list[dict], motions: dict[str, B.Motion3D], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = sorted({r["file"].split("/")[0] for r in results})
    fig, axes = plt.subplots(1, len(groups), figsize=(6 * len(groups), 6), squeeze=False)
    for ax, g in zip(axes[0], groups):
        for r in results:
            if not r["file"].startswith(g + "/"):
                continue
            m = motions[r["file"]]
            hip = m.joints3d[:, MARKER_INDEX["hip"]]
            ax.plot(hip[:, 0], -hip[:, 2], lw=1)
            ax.plot(hip[0, 0], -hip[0, 2], "k.", ms=4)
            h = B.estimate_heading(m)
            step = max(1, m.n_frames // 6)
            for i in range(0, m.n_frames, step):
                a = np.radians(h.facing_deg[i])
                ax.arrow(hip[i, 0], -hip[i, 2], 0.3 * np.cos(a), 0.3 * np.sin(a), width=0.01, color="0.4", length_includes_head=True)
            ax.annotate(Path(r["file"]).stem.replace("dataset-", "d"), (hip[-1, 0], -hip[-1, 2]), fontsize=6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{g}/: hip paths seen from above (x right, -z up); arrows = facing")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("-z (m)")
    fig.text(0.01, 0.01, "Data: Bandai-Namco Research Motion Dataset (CC BY-NC 4.0, arXiv:2306.08861); CMU mocap.cs.cmu.edu (NSF EIA-0196217)", fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mocap", type=Path, default=ROOT.parent / "shared" / "mocap", help="folder with walk/, run/, other/")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "inspect_mocap", help="output folder")
    ap.add_argument("--quick", action="store_true", help="only the first file of each folder")
    ap.add_argument("--compare-bvhio", action="store_true", help="compare forward kinematics with bvhio (must be installed)")
    ap.add_argument("--no-png", action="store_true", help="skip the figure")
    args = ap.parse_args(argv)
    if not args.mocap.is_dir():
        print(f"error: mocap folder not found: {args.mocap}", file=sys.stderr)
        return 2
    files = sorted(args.mocap.glob("*/*.bvh"))
    if args.quick:
        files = [next(f for f in files if f.parent == d) for d in sorted({f.parent for f in files})]
    ref = readme_table(args.mocap)
    args.out.mkdir(parents=True, exist_ok=True)

    results, motions = [], {}
    for f in files:
        rel = f.relative_to(args.mocap).as_posix()
        t0 = time.perf_counter()
        m = B.read_bvh(f)
        t_read = time.perf_counter() - t0
        s = B.motion_summary(m)
        row = {"file": rel, **s, "heading_change_1frame_deg": one_frame_heading_change(m), "read_s": t_read,
               "units": m.units, "scale_m_per_unit": m.scale, "credit": m.meta.get("credit", ""), "readme": ref.get(rel)}
        if args.compare_bvhio:
            row["bvhio"] = bvhio_difference(f)
        results.append(row)
        motions[rel] = m

    hdr = (f"{'file':49s} {'skel':7s} {'fps':>4s} {'frames':>6s} | {'speed':>5s} {'README':>6s} {'d%':>5s} | "
           f"{'dh':>5s} {'dh 1f':>5s} {'README':>6s} | {'t-f':>5s} {'README':>6s} | {'cad':>4s} {'README':>6s}")
    if args.compare_bvhio:
        hdr += " | bvhio max|d| (units)"
    print(hdr)
    print("-" * len(hdr))
    worst = {"speed_rel": 0.0, "fps_frames_mismatch": 0}
    for r in results:
        rd = r["readme"] or {}
        sp_ref = rd.get("speed_mps", float("nan"))
        d_sp = 100 * (r["speed_mps"] - sp_ref) / sp_ref if rd else float("nan")
        if rd:
            worst["speed_rel"] = max(worst["speed_rel"], abs(d_sp) / 100)
            worst["fps_frames_mismatch"] += int(rd["frames"] != r["frames"] or abs(rd["fps"] - r["fps"]) > 0.01 * rd["fps"] or rd["skeleton"] != r["skeleton"])
        line = (f"{r['file']:49s} {r['skeleton']:7s} {r['fps']:4.0f} {r['frames']:6d} | {r['speed_mps']:5.2f} {_fmt(sp_ref, '6.2f')} {_fmt(d_sp, '+5.1f')} | "
                f"{r['heading_change_deg']:+5.0f} {r['heading_change_1frame_deg']:+5.0f} {_fmt(rd.get('heading_change_deg', float('nan')), '+6.0f')} | "
                f"{r['travel_vs_facing_deg']:+5.0f} {_fmt(rd.get('travel_vs_facing_deg', float('nan')), '+6.0f')} | "
                f"{_fmt(r['cadence_steps_per_min'], '4.0f')} {_fmt(rd.get('cadence_steps_per_min', float('nan')), '6.0f')}")
        if args.compare_bvhio:
            line += f" | {r['bvhio']['max_abs_diff_file_units']:.1e} ({r['bvhio']['bvhio_s'] / max(r['bvhio']['ours_s'], 1e-9):.0f}x slower)"
        print(line)
    print(f"\n{len(results)} files; largest speed difference from the README {100 * worst['speed_rel']:.1f} % "
          f"(README divides by frames/fps, we by (frames-1)/fps); skeleton/fps/frame-count mismatches: {worst['fps_frames_mismatch']}")
    print("dh = stride-averaged heading change (first vs last second); dh 1f = last minus first frame (README method, includes trunk sway)")
    print("Credits: " + " | ".join(sorted({r["credit"] for r in results if r["credit"]})))
    out_json = save_json(args.out / "inspect_mocap.json", {"files": results, "summary": worst, "mocap": str(args.mocap)})
    print(f"wrote {out_json}")
    if not args.no_png:
        png = args.out / "hip_paths.png"
        plot_paths(results, motions, png)
        print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
