#!/usr/bin/env python
"""Make the committed, labelled synthetic clip set ``synthetic_videos/`` (deterministic).

Every clip is a 640x480 marker video of the synthetic walker rendered by
:func:`vision_motion.render.render_clip`, with its ``.json`` sidecar and
``.truth.npz``, plus ``manifest.csv`` (one row per clip). Content: all four
styles; parallel views (the paper's simulated data, walking on the spot) at
azimuths and elevations within +-25 degrees; perspective clips walking along
directions from -45 to 45 degrees; march degrees 0, 0.25, 0.5, 0.75, 1; sensor
noise sigma 2 and a textured background; some clips show seeded members of
the walker population and start at another gait phase.

No clip is an exact side view at eye level (azimuth 0 and elevation 0): there
the walker's far shoulder sits exactly behind the near one for the whole
cycle, so its marker is never seen (the truth says so) and no tracker can
follow it. A camera 8-15 degrees above the walker, as when filming from eye
height, separates the shoulders; every marker is then seen in most frames,
with occlusion gaps of at most about a third of a cycle. Seen from below, the
far arm hides behind the near one for long stretches, so the low views are
turned partly to the front. Every marker is visible (truth) in more than half
of the frames of every clip, the rule the tracker applies to real video.

The labels (manifest rows and JSON sidecars) regenerate byte-for-byte; the
videos may differ between OpenCV/codec versions.

    .venv/bin/python scripts/make_synthetic_videos.py            # the whole set into synthetic_videos/
    .venv/bin/python scripts/make_synthetic_videos.py --quick    # the first 4 clips, 160x120, into reports/synthetic_videos_quick/
    .venv/bin/python scripts/make_synthetic_videos.py --check    # labels in synthetic_videos/ up to date? (no rendering)
"""
from __future__ import annotations

import argparse
import csv
import io
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "synthetic_videos"

MANIFEST = "manifest.csv"
MANIFEST_COLUMNS: tuple[str, ...] = (
    "file", "style", "direction", "azimuth", "elevation", "march_degree", "projection", "seed", "fps", "n_frames",
    "walker_seed", "start_phase", "cycles", "noise", "width", "height",
)
"""Columns of manifest.csv (the first ten are the documented labels)."""

COMMON: dict[str, Any] = {"fps": 25.0, "size": (640, 480), "noise": 2.0, "background": True}

# (style, march degree, projection, direction, azimuth, elevation, cycles, walker seed, start phase)
_TABLE: tuple[tuple[Any, ...], ...] = (
    ("walk", None, "parallel", 0, 0, 10, 2.5, None, 0.0),
    ("walk", None, "parallel", 0, 25, 0, 2.5, None, 0.25),
    ("walk", None, "parallel", 0, -25, 10, 2.5, 1, 0.0),
    ("walk", None, "parallel", 0, -20, 25, 2.5, None, 0.6),
    ("walk", None, "parallel", 0, 25, -10, 2.5, 2, 0.0),
    ("run", None, "parallel", 0, 0, 8, 2.5, None, 0.0),
    ("run", None, "parallel", 0, -20, 15, 2.5, 3, 0.4),
    ("run", None, "parallel", 0, 10, -25, 2.5, None, 0.0),
    ("limp", None, "parallel", 0, 0, 10, 2.5, None, 0.0),
    ("limp", None, "parallel", 0, 15, 20, 2.5, 4, 0.3),
    ("march", 0.0, "parallel", 0, 15, 10, 2.5, None, 0.0),
    ("march", 0.25, "parallel", 0, -10, 0, 2.5, None, 0.5),
    ("march", 0.5, "parallel", 0, 20, 10, 2.5, 5, 0.0),
    ("march", 0.75, "parallel", 0, -20, -20, 2.5, None, 0.0),
    ("march", 1.0, "parallel", 0, 0, 12, 2.5, None, 0.0),
    ("walk", None, "perspective", -15, 0, 15, 2.5, None, 0.0),
    ("walk", None, "perspective", 45, 0, 10, 2.5, None, 0.2),
    ("walk", None, "perspective", -45, 0, 0, 2.5, 6, 0.0),
    ("run", None, "perspective", 30, 0, -10, 2.5, 7, 0.7),
    ("limp", None, "perspective", 20, 0, 10, 2.5, None, 0.0),
    ("march", 1.0, "perspective", -30, 0, 15, 2.5, 8, 0.1),
)


def _signed(x: float) -> str:
    return f"{'m' if x < 0 else 'p'}{abs(int(round(x))):02d}"


def clip_name(index: int, style: str, march_degree: float | None, projection: str, direction: float,
              azimuth: float, elevation: float) -> str:
    """File name of a clip, e.g. ``03_walk_par_azm25_elp10.mp4`` (p = plus, m = minus)."""
    tag = style if march_degree is None else f"{style}{int(round(100 * march_degree)):03d}"
    if projection == "parallel":
        view = f"par_az{_signed(azimuth)}_el{_signed(elevation)}"
    else:
        view = f"per_dir{_signed(direction)}_el{_signed(elevation)}"
    return f"{index:02d}_{tag}_{view}.mp4"


def clip_specs(*, quick: bool = False) -> list[dict[str, Any]]:
    """The clips of the set: ``{"file": name, **render_clip keyword arguments}`` in manifest order.

    ``quick``: only the first four clips, small (160x120) and short (1 cycle).
    """
    specs = []
    for i, (style, md, proj, direction, az, el, cycles, wseed, phase) in enumerate(_TABLE, start=1):
        spec = {"file": clip_name(i, style, md, proj, direction, az, el), "style": style, "march_degree": md,
                "projection": proj, "direction": float(direction), "azimuth": float(az), "elevation": float(el),
                "cycles": cycles, "walker_seed": wseed, "start_phase": phase, "seed": i, **COMMON}
        if quick:
            spec.update(size=(160, 120), cycles=1.0)
        specs.append(spec)
    return specs[:4] if quick else specs


def plan(spec: dict[str, Any]):
    """The :class:`vision_motion.render.ClipPlan` of one spec (no drawing, no I/O)."""
    from vision_motion.render import plan_clip

    kwargs = {k: v for k, v in spec.items() if k != "file"}
    return plan_clip(kwargs.pop("style"), **kwargs)


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def manifest_row(spec: dict[str, Any], clip_plan: Any) -> dict[str, str]:
    """One manifest row (strings) from the normalised parameters of the plan."""
    p = clip_plan.params
    values = {"file": spec["file"], "style": p["style"], "direction": p["direction"], "azimuth": p["azimuth"],
              "elevation": p["elevation"], "march_degree": p["march_degree"], "projection": p["projection"],
              "seed": p["seed"], "fps": p["fps"], "n_frames": clip_plan.n_frames, "walker_seed": p["walker_seed"],
              "start_phase": p["start_phase"], "cycles": p["cycles"], "noise": p["noise"], "width": p["size"][0],
              "height": p["size"][1]}
    return {k: _fmt(values[k]) for k in MANIFEST_COLUMNS}


def manifest_text(rows: list[dict[str, str]]) -> str:
    """The exact text of manifest.csv."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(MANIFEST_COLUMNS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def labels(specs: list[dict[str, Any]]) -> dict[str, str]:
    """Every label file of the set, ``{file name: exact text}`` (sidecars and manifest), without rendering."""
    from vision_motion.render import clip_paths, sidecar_text

    out: dict[str, str] = {}
    rows = []
    for spec in specs:
        cp = plan(spec)
        out[clip_paths(spec["file"])["sidecar"].name] = sidecar_text(cp.sidecar(spec["file"]))
        rows.append(manifest_row(spec, cp))
    out[MANIFEST] = manifest_text(rows)
    return out


def longest_gap(visible) -> int:
    """Longest run of consecutive frames in which a marker is not visible."""
    best = run = 0
    for v in visible:
        run = 0 if v else run + 1
        best = max(best, run)
    return best


def write_set(out_dir: Path, specs: list[dict[str, Any]], *, progress: bool = True) -> list[dict[str, Any]]:
    """Render every clip into ``out_dir`` and write the manifest; return one summary per clip."""
    import numpy as np

    from vision_motion._io import atomic_path
    from vision_motion.markers import MARKER_NAMES
    from vision_motion.render import load_clip_truth, write_clip

    out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    rows = []
    for k, spec in enumerate(specs, start=1):
        t0 = time.perf_counter()
        cp = plan(spec)
        write_clip(out_dir / spec["file"], cp)
        rows.append(manifest_row(spec, cp))
        size = (out_dir / spec["file"]).stat().st_size
        vis = load_clip_truth(out_dir / spec["file"])["visible"]
        gaps = [longest_gap(vis[:, m]) for m in range(vis.shape[1])]
        worst = int(np.argmax(gaps))
        # visible_pct: the least visible marker's share of frames (the tracker wants > 50 %)
        results.append({"file": spec["file"], "n_frames": cp.n_frames, "kbytes": size / 1e3,
                        "seconds": time.perf_counter() - t0, "visible_pct": 100.0 * float(vis.mean(axis=0).min()),
                        "longest_gap": gaps[worst], "gap_marker": MARKER_NAMES[worst]})
        if progress:
            print(f"[{k:2d}/{len(specs)}] {spec['file']:40s} {cp.n_frames:4d} frames {size / 1e3:7.1f} kB "
                  f"{results[-1]['seconds']:5.1f} s", file=sys.stderr)
    with atomic_path(out_dir / MANIFEST) as tmp:
        tmp.write_text(manifest_text(rows), encoding="utf-8")
    return results


def check(out_dir: Path, specs: list[dict[str, Any]]) -> list[str]:
    """Names of label files in ``out_dir`` that differ from what the script would write."""
    bad = []
    for name, text in labels(specs).items():
        path = out_dir / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            bad.append(name)
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)}; "
                                                           "--quick: reports/synthetic_videos_quick)")
    ap.add_argument("--quick", action="store_true", help="only 4 small, short clips")
    ap.add_argument("--check", action="store_true", help="only check that the labels in --out are up to date")
    args = ap.parse_args(argv)
    specs = clip_specs(quick=args.quick)
    out = args.out or (ROOT / "reports" / "synthetic_videos_quick" if args.quick else DEFAULT_OUT)
    if args.check:
        bad = check(out, specs)
        for name in bad:
            print(f"out of date: {out / name}")
        print("labels up to date" if not bad else f"{len(bad)} label files out of date; rerun without --check")
        return 1 if bad else 0
    t0 = time.perf_counter()
    results = write_set(out, specs)
    total = sum(r["kbytes"] for r in results)
    print(f"{'file':36s} {'frames':>6s} {'kB':>7s} {'s':>5s} {'min vis%':>8s}  longest occlusion (frames)")
    for r in results:
        print(f"{r['file']:36s} {r['n_frames']:6d} {r['kbytes']:7.1f} {r['seconds']:5.2f} {r['visible_pct']:8.1f}  "
              f"{r['longest_gap']:3d} {r['gap_marker']}")
    print(f"{len(results)} clips, {total / 1e3:.2f} MB of video, {time.perf_counter() - t0:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
