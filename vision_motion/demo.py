"""The end-to-end demonstration behind ``make demo`` / ``vision-motion demo``.

Stage 1 (rendering): one marker clip of each locomotion style, with its truth
sidecars, written into the output folder. Later stages (tracking, pattern,
recognition) append their own entry to the returned ``stages`` list, so the
demo grows into the full video-to-recognition run without changing its shape.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ._log import get_logger

log = get_logger(__name__)

DEFAULT_OUT_DIR = Path("reports") / "demo"
"""Where ``vision-motion demo`` writes by default (relative to the working folder)."""

DEMO_CLIPS: tuple[dict[str, Any], ...] = (
    {"style": "walk", "projection": "parallel", "azimuth": 0.0, "elevation": 10.0},
    {"style": "run", "projection": "parallel", "azimuth": 15.0, "elevation": 10.0},
    {"style": "limp", "projection": "perspective", "direction": 20.0, "elevation": 5.0},
    {"style": "march", "projection": "parallel", "march_degree": 1.0, "azimuth": -10.0, "elevation": 0.0},
)
"""The clips of the rendering stage (keyword arguments of :func:`vision_motion.render.render_clip`)."""

DEMO_RENDER: dict[str, Any] = {"cycles": 3.0, "fps": 30.0, "size": (640, 480), "noise": 2.0, "seed": 0}


def _render_stage(out_dir: Path, *, progress: bool, quick: bool) -> dict[str, Any]:
    from .render import clip_paths, render_clip

    common = dict(DEMO_RENDER)
    if quick:
        common.update(cycles=1.0, size=(160, 120))
    clips = []
    for spec in DEMO_CLIPS:
        view = f"dir{spec['direction']:+.0f}" if spec["projection"] == "perspective" else f"az{spec['azimuth']:+.0f}"
        video = out_dir / f"{spec['style']}_{spec['projection'][:3]}_{view}.mp4"
        sidecar = render_clip(video, **spec, **common, progress=progress)
        paths = clip_paths(video)
        clips.append({"style": spec["style"], "projection": spec["projection"],
                      "direction_deg": sidecar["direction_deg"], "azimuth_deg": sidecar["azimuth_deg"],
                      "elevation_deg": sidecar["elevation_deg"], "march_degree": sidecar["march_degree"],
                      "n_frames": sidecar["n_frames"], "fps": sidecar["fps"],
                      "video": str(paths["video"]), "sidecar": str(paths["sidecar"]), "truth": str(paths["truth"])})
        log.info("demo: rendered %s", video)
    return {"name": "render", "clips": clips}


def run_demo(out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, progress: bool = False, quick: bool = False) -> dict[str, Any]:
    """Run the demonstration and return where everything is.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if missing).
    progress : bool
        Show progress bars.
    quick : bool
        Small, one-cycle clips (for tests).

    Returns
    -------
    dict
        ``{"out_dir": str, "stages": [{"name": "render", "clips": [...]}, ...]}``;
        each clip entry names its style, view, frame count and the paths of
        its video, sidecar and truth files.
    """
    out = Path(os.fspath(out_dir))
    out.mkdir(parents=True, exist_ok=True)
    stages = [_render_stage(out, progress=progress, quick=quick)]
    return {"out_dir": str(out), "stages": stages}
