"""The committed, labelled clip set ``synthetic_videos/``: which clips it holds, their labels and how to write it.

Every clip is a 640x480 marker video of the synthetic walker (:func:`render_clip`),
with its ``.json`` sidecar and ``.truth.npz``, plus ``manifest.csv`` (one row
per clip). Content: all four styles; parallel views (the paper's simulated
data, walking on the spot) at azimuths and elevations within +-25 degrees;
perspective clips walking along directions from -45 to 45 degrees; march
degrees 0, 0.25, 0.5, 0.75, 1; sensor noise sigma 2 and a textured
background; some clips show seeded members of the walker population and start
at another gait phase.

No clip is an exact side view at eye level (azimuth 0 and elevation 0): there
the walker's far shoulder sits exactly behind the near one for the whole
cycle, so its marker is never seen. A camera 8-15 degrees above the walker
separates the shoulders; seen from below, the far arm hides behind the near
one for long stretches, so the low views are turned partly to the front.
Every marker is visible (truth) in more than half of the frames of every
clip, the rule the tracker applies to real video.

The labels (manifest rows and JSON sidecars) regenerate byte-for-byte; the
videos may differ between OpenCV/codec versions. ``scripts/make_synthetic_videos.py``
writes and checks the set.
"""
from __future__ import annotations

import csv
import io
import time
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_path
from .._log import get_logger
from .._log import progress as _progress
from ..markers import MARKER_NAMES
from ._clip import ClipParams, ClipPlan, clip_paths, load_clip_truth, plan_clip, sidecar_text, write_clip

log = get_logger("vision_motion.render")

CLIP_SET_MANIFEST: str = "manifest.csv"
"""File name of the clip set's manifest."""

CLIP_SET_COLUMNS: tuple[str, ...] = (
    "file", "style", "direction", "azimuth", "elevation", "march_degree", "projection", "seed", "fps", "n_frames",
    "walker_seed", "start_phase", "cycles", "noise", "width", "height",
)
"""Columns of manifest.csv (the first ten are the documented labels)."""

_COMMON: dict[str, Any] = {"fps": 25.0, "size": (640, 480), "noise": 2.0, "background": True}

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
    ("march", 1.0, "parallel", 0, 0, 12, 2.5, None, 0.0),  # literal: elevation 12 deg
    ("walk", None, "perspective", -15, 0, 15, 2.5, None, 0.0),
    ("walk", None, "perspective", 45, 0, 10, 2.5, None, 0.2),
    ("walk", None, "perspective", -45, 0, 0, 2.5, 6, 0.0),
    ("run", None, "perspective", 30, 0, -10, 2.5, 7, 0.7),
    ("limp", None, "perspective", 20, 0, 10, 2.5, None, 0.0),
    ("march", 1.0, "perspective", -30, 0, 15, 2.5, 8, 0.1),
)


def _signed(x: float) -> str:
    return f"{'m' if x < 0 else 'p'}{abs(int(round(x))):02d}"


def _clip_name(index: int, style: str, march_degree: float | None, projection: str, direction: float,
               azimuth: float, elevation: float) -> str:
    """File name of a clip, e.g. ``03_walk_par_azm25_elp10.mp4`` (p = plus, m = minus)."""
    tag = style if march_degree is None else f"{style}{int(round(100 * march_degree)):03d}"
    if projection == "parallel":
        view = f"par_az{_signed(azimuth)}_el{_signed(elevation)}"
    else:
        view = f"per_dir{_signed(direction)}_el{_signed(elevation)}"
    return f"{index:02d}_{tag}_{view}.mp4"


def clip_set_specs(*, quick: bool = False) -> list[dict[str, Any]]:
    """The clips of the set: ``{"file": name, **ClipParams fields}`` in manifest order.

    ``quick``: only the first four clips, small (160x120) and short (1 cycle).
    """
    specs = []
    for i, (style, md, proj, direction, az, el, cycles, wseed, phase) in enumerate(_TABLE, start=1):
        spec = {"file": _clip_name(i, style, md, proj, direction, az, el), "style": style, "march_degree": md,
                "projection": proj, "direction": float(direction), "azimuth": float(az), "elevation": float(el),
                "cycles": cycles, "walker_seed": wseed, "start_phase": phase, "seed": i, **_COMMON}
        if quick:
            spec.update(size=(160, 120), cycles=1.0)
        specs.append(spec)
    return specs[:4] if quick else specs


def plan_clip_spec(spec: dict[str, Any]) -> ClipPlan:
    """The :class:`ClipPlan` of one spec of :func:`clip_set_specs` (no drawing, no I/O)."""
    return plan_clip(ClipParams(**{k: v for k, v in spec.items() if k != "file"}))


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def _manifest_row(spec: dict[str, Any], clip_plan: ClipPlan) -> dict[str, str]:
    """One manifest row (strings) from the normalised parameters of the plan."""
    p = clip_plan.params
    values = {"file": spec["file"], "style": p.style, "direction": p.direction, "azimuth": p.azimuth,
              "elevation": p.elevation, "march_degree": p.march_degree, "projection": p.projection,
              "seed": p.seed, "fps": p.fps, "n_frames": clip_plan.n_frames, "walker_seed": p.walker_seed,
              "start_phase": p.start_phase, "cycles": p.cycles, "noise": p.noise, "width": p.size[0],
              "height": p.size[1]}
    return {k: _fmt(values[k]) for k in CLIP_SET_COLUMNS}


def _manifest_text(rows: list[dict[str, str]]) -> str:
    """The exact text of manifest.csv."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(CLIP_SET_COLUMNS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def clip_set_labels(specs: list[dict[str, Any]]) -> dict[str, str]:
    """Every label file of the set, ``{file name: exact text}`` (sidecars and manifest), without rendering."""
    out: dict[str, str] = {}
    rows = []
    for spec in specs:
        cp = plan_clip_spec(spec)
        out[clip_paths(spec["file"])["sidecar"].name] = sidecar_text(cp.sidecar(spec["file"]))
        rows.append(_manifest_row(spec, cp))
    out[CLIP_SET_MANIFEST] = _manifest_text(rows)
    return out


def _longest_gap(visible: np.ndarray) -> int:
    """Longest run of consecutive frames in which a marker is not visible."""
    best = run = 0
    for v in visible:
        run = 0 if v else run + 1
        best = max(best, run)
    return best


def write_clip_set(out_dir: str | Path, specs: list[dict[str, Any]], *, progress: bool = False) -> list[dict[str, Any]]:
    """Render every clip into ``out_dir`` and write the manifest; return one summary per clip.

    Returns
    -------
    list of dict
        ``file``, ``n_frames``, ``kbytes`` (video size), ``seconds``,
        ``visible_pct`` (the least visible marker's share of frames; the
        tracker wants > 50 %), ``longest_gap`` (frames) and ``gap_marker``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    rows = []
    for spec in _progress(specs, enabled=progress, desc="clips", unit="clip"):
        t0 = time.perf_counter()
        cp = plan_clip_spec(spec)
        write_clip(out_dir / spec["file"], cp)
        rows.append(_manifest_row(spec, cp))
        size = (out_dir / spec["file"]).stat().st_size
        vis = load_clip_truth(out_dir / spec["file"])["visible"]
        gaps = [_longest_gap(vis[:, m]) for m in range(vis.shape[1])]
        worst = int(np.argmax(gaps))
        results.append({"file": spec["file"], "n_frames": cp.n_frames, "kbytes": size / 1e3,
                        "seconds": time.perf_counter() - t0, "visible_pct": 100.0 * float(vis.mean(axis=0).min()),
                        "longest_gap": gaps[worst], "gap_marker": MARKER_NAMES[worst]})
        log.info("%s: %d frames, %.1f kB, %.1f s", spec["file"], cp.n_frames, size / 1e3, results[-1]["seconds"])
    with atomic_path(out_dir / CLIP_SET_MANIFEST) as tmp:
        tmp.write_text(_manifest_text(rows), encoding="utf-8")
    return results


def check_clip_set(out_dir: str | Path, specs: list[dict[str, Any]]) -> list[str]:
    """Names of label files in ``out_dir`` that differ from what :func:`write_clip_set` would write."""
    out_dir = Path(out_dir)
    bad = []
    for name, text in clip_set_labels(specs).items():
        path = out_dir / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            bad.append(name)
    return bad
