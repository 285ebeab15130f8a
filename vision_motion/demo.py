"""The end-to-end demonstration behind ``make demo`` / ``vision-motion demo``.

On the bundled, labelled clips (``synthetic_videos/``; rendered afresh into the
output folder when that folder is not available), with the built-in model and
no network:

1. every clip goes through the whole chain: tracking -> gap filling ->
   normalised 21-step pattern -> classification (MSRM weights, D_k) ->
   estimation (direction / view angles, degree of marching);
2. a table of true vs recognised style and parameters with the time per clip,
   and the overall accuracy;
3. a report folder with PNG figures (tracked markers over a frame, the
   normalised pattern, the weight bars, the confusion matrix), ``results.csv``
   and ``results.json``, and one synthesised walk/run morph video.
"""
from __future__ import annotations

import csv
import io
import os
import time
from pathlib import Path
from typing import Any

from ._io import save_json, atomic_path
from ._validation import check_choice, check_not_input, check_number, check_path, fail
from ._log import get_logger, progress as _progress

log = get_logger(__name__)

DEFAULT_OUT_DIR = Path("reports") / "demo"
"""Where ``vision-motion demo`` writes by default (relative to the working folder)."""

BUNDLED_CLIPS = Path(__file__).resolve().parents[1] / "synthetic_videos"
"""The committed clip set (present in a source checkout / editable install)."""

DEMO_CLIPS: tuple[dict[str, Any], ...] = (
    {"style": "walk", "projection": "parallel", "azimuth": 0.0, "elevation": 10.0},
    {"style": "run", "projection": "parallel", "azimuth": 15.0, "elevation": 10.0},
    {"style": "limp", "projection": "perspective", "direction": 20.0, "elevation": 5.0},
    {"style": "march", "projection": "parallel", "march_degree": 1.0, "azimuth": -10.0, "elevation": 0.0},
)
"""Clips rendered when the bundled set is missing (keyword arguments of :func:`vision_motion.render.render_clip`)."""

DEMO_RENDER: dict[str, Any] = {"cycles": 3.0, "fps": 30.0, "size": (640, 480), "noise": 2.0, "seed": 0}

MORPH_WEIGHTS: dict[str, float] = {"walk": 0.5, "run": 0.5}
"""The morph the demo synthesises (paper Fig. 6c: "fast walking")."""

TABLE_COLUMNS: tuple[str, ...] = (
    "clip", "true_style", "expected", "predicted", "score", "true_view_deg", "est_view_deg",
    "true_elevation_deg", "est_elevation_deg", "true_march_degree", "est_march_degree", "seconds", "error",
)


OUTPUT_NAMES: tuple[str, ...] = ("results.csv", "results.json", "tracks.png", "pattern.png", "weights.png", "confusion.png",
                                 "morph_walk_run.mp4", "morph_walk_run.pattern.npz")
"""The files :func:`run_demo` writes into its report folder."""


def expected_label(style: str, march_degree: float) -> str:
    """The label a correct recogniser gives: marching of degree 0 *is* walking (issue 2's definition)."""
    return "walk" if style == "march" and march_degree == 0 else style


MANIFEST_COLUMNS: tuple[str, ...] = ("file", "style", "projection", "march_degree", "direction", "azimuth", "elevation")
"""Columns :func:`run_demo` reads from a clip folder's ``manifest.csv`` (others are ignored)."""


def _manifest_number(row: dict[str, Any], key: str, where: str, default: float | None = None) -> float:
    text = (row.get(key) or "").strip()
    if not text and default is not None:
        return default
    try:
        value = float(text)
    except ValueError:
        value = text
    return check_number(value, f"{where}: {key}", fix="Write a number in that column.")


def _manifest(clips_dir: Path) -> list[dict[str, Any]]:
    """The clips a ``manifest.csv`` lists, with their true style and view (clean errors naming the line)."""
    path = clips_dir / "manifest.csv"
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            rows = list(reader)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise fail("clips_dir", f"a manifest.csv in UTF-8 CSV with the columns {', '.join(MANIFEST_COLUMNS)}",
                   f"{path} (unreadable: {exc})") from exc
    missing = [c for c in MANIFEST_COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise fail("clips_dir", f"a manifest.csv with the columns {', '.join(MANIFEST_COLUMNS)}",
                   f"{path} without {', '.join(missing)}", "Write the manifest as scripts/make_synthetic_videos.py does.")
    if not rows:
        raise fail("clips_dir", "a manifest.csv listing at least one clip", f"{path} (no rows)")
    out = []
    for i, r in enumerate(rows, start=2):
        where = f"{path}:{i}"
        projection = (r["projection"] or "").strip()
        check_choice(projection, f"{where}: projection", ("parallel", "perspective"))
        perspective = projection == "perspective"
        name = (r["file"] or "").strip()
        if not name:
            raise fail(f"{where}: file", "a clip file name", "an empty cell")
        out.append({"file": clips_dir / check_path(name, f"{where}: file"), "style": (r["style"] or "").strip(),
                    "march_degree": _manifest_number(r, "march_degree", where, default=0.0),
                    "view": _manifest_number(r, "direction" if perspective else "azimuth", where),
                    "elevation": _manifest_number(r, "elevation", where),
                    "view_kind": "direction" if perspective else "azimuth"})
    return out


def _render_fallback(out_dir: Path, *, progress: bool, quick: bool) -> list[dict[str, Any]]:
    from .render import render_clip

    common = dict(DEMO_RENDER, cycles=2.0) if quick else dict(DEMO_RENDER)
    rows = []
    clip_dir = out_dir / "clips"
    clip_dir.mkdir(parents=True, exist_ok=True)
    for spec in DEMO_CLIPS:
        perspective = spec["projection"] == "perspective"
        view = spec.get("direction" if perspective else "azimuth", 0.0)
        video = clip_dir / f"{spec['style']}_{spec['projection'][:3]}_{view:+.0f}.mp4"
        render_clip(video, **spec, **common, progress=progress)
        rows.append({"file": video, "style": spec["style"], "march_degree": spec.get("march_degree", 0.0), "view": view,
                     "elevation": spec["elevation"], "view_kind": "direction" if perspective else "azimuth"})
    return rows


def _select(rows: list[dict[str, Any]], quick: bool) -> list[dict[str, Any]]:
    """With ``quick``, one clip per style (the first of each in the manifest)."""
    if not quick:
        return rows
    seen, out = set(), []
    for r in rows:
        if r["style"] not in seen:
            seen.add(r["style"])
            out.append(r)
    return out


def _analyse(row: dict[str, Any], model: Any) -> tuple[dict[str, Any], Any, Any]:
    from .errors import VisionMotionError
    from .pipeline import alignment_reference, load_trajectories
    from .preprocess import make_pattern

    t0 = time.perf_counter()
    est_key = "direction_deg" if row["view_kind"] == "direction" else "azimuth_deg"
    out = {"clip": row["file"].name, "true_style": row["style"], "expected": expected_label(row["style"], row["march_degree"]),
           "true_view_deg": row["view"], "true_elevation_deg": row["elevation"],
           "true_march_degree": row["march_degree"] if row["style"] == "march" else None, "error": ""}
    traj = pattern = None
    try:
        traj = load_trajectories(row["file"])
        pattern = make_pattern(traj, reference=alignment_reference(model))
        res = model.analyse(pattern)
    except VisionMotionError as exc:
        out.update(predicted="error", error=str(exc))
        res = None
    if res is not None:
        out.update(predicted=res["label"], score=res["scores"].get(res["label"], max(res["scores"].values())),
                   est_view_deg=res[est_key], est_elevation_deg=res["elevation_deg"], est_march_degree=res["march_degree"],
                   scores=res["scores"], weights=res["weights"])
    out["seconds"] = time.perf_counter() - t0
    return out, traj, pattern


def _figures(out_dir: Path, first: dict[str, Any], traj: Any, pattern: Any, rows: list[dict[str, Any]]) -> dict[str, str]:
    from . import plots
    from .tracking.video import iter_frames

    figs: dict[str, str] = {}
    if traj is not None:
        mid = traj.n_frames // 2
        frame = next(f for i, f in enumerate(iter_frames(first["file"])) if i == mid)
        figs["tracks"] = str(plots.tracks_on_frame(frame, traj, mid, out_dir / "tracks.png"))
    if pattern is not None:
        figs["pattern"] = str(plots.pattern_figure(pattern, out_dir / "pattern.png", title=f"normalised cycle of {first['file'].name}"))
    ok = [r for r in rows if not r["error"]]
    if ok and "weights" in ok[0]:
        r = ok[0]
        figs["weights"] = str(plots.weight_bars(r["weights"], out_dir / "weights.png", scores=r["scores"],
                                               title=f"MSRM weights of {r['clip']}"))
    classes = sorted({r["expected"] for r in rows})
    figs["confusion"] = str(plots.confusion_matrix([r["expected"] for r in rows], [r["predicted"] for r in rows],
                                                   out_dir / "confusion.png", classes=classes))
    return figs


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TABLE_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    with atomic_path(path) as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")


def run_demo(out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, clips_dir: str | os.PathLike | None = None,
             progress: bool = False, quick: bool = False) -> dict[str, Any]:
    """Run the whole pipeline on the bundled clips and write the report folder.

    Parameters
    ----------
    out_dir : path-like
        Report folder (created if missing).
    clips_dir : path-like, optional
        A folder of clips with a ``manifest.csv`` (default: the bundled
        ``synthetic_videos/``; when it is missing, a small labelled set is
        rendered into ``out_dir/clips``).
    progress : bool
        Show progress bars.
    quick : bool
        One clip per style and a short morph (for tests).

    Returns
    -------
    dict
        ``rows`` (one per clip, :data:`TABLE_COLUMNS` plus scores and weights),
        ``accuracy``, ``n_correct``, ``n_clips``, ``figures`` (PNG paths),
        ``morph`` (video and pattern paths, weights, naturalness),
        ``model_seconds``, ``seconds`` and ``out_dir``.
    """
    from .model import default_model
    from .morph import write_morph

    t0 = time.perf_counter()
    out = check_path(out_dir, "out_dir")
    if out.exists() and not out.is_dir():
        raise fail("out_dir", "a report folder", f"{out} (a file)", "Choose a folder name.")
    src = check_path(clips_dir, "clips_dir") if clips_dir is not None else BUNDLED_CLIPS
    if clips_dir is not None and not (src / "manifest.csv").is_file():
        raise fail("clips_dir", "a folder of clips with a manifest.csv", f"{src} ({'no manifest.csv' if src.is_dir() else 'no such folder'})",
                   "Point it at a folder made by scripts/make_synthetic_videos.py, or leave it out to use the bundled clips.")
    listed = _select(_manifest(src), quick) if (src / "manifest.csv").is_file() else None
    if listed is not None:
        for name in OUTPUT_NAMES:
            check_not_input(out / name, [c["file"] for c in listed], "out_dir")
    out.mkdir(parents=True, exist_ok=True)
    if listed is not None:
        clips = listed
    else:
        log.info("no bundled clips at %s: rendering a small set", src)
        clips = _render_fallback(out, progress=progress, quick=quick)
    model = default_model()
    t_model = time.perf_counter() - t0
    rows, first = [], None
    for row in _progress(clips, enabled=progress, desc="clips", unit="clip"):
        res, traj, pattern = _analyse(row, model)
        rows.append(res)
        if first is None and traj is not None:
            first = (row, traj, pattern)
    figs = _figures(out, *(first or (clips[0], None, None)), rows)
    morph_doc = write_morph(out / "morph_walk_run.mp4", model, MORPH_WEIGHTS, cycles=1.0 if quick else 3.0, progress=progress)
    n_ok = sum(r["predicted"] == r["expected"] for r in rows)
    result = {"out_dir": str(out), "rows": rows, "n_clips": len(rows), "n_correct": n_ok, "accuracy": n_ok / max(1, len(rows)),
              "figures": figs, "morph": morph_doc, "model_seconds": t_model, "seconds": time.perf_counter() - t0,
              "clips_dir": str(src)}
    _write_csv(out / "results.csv", rows)
    save_json(out / "results.json", result)
    return result
