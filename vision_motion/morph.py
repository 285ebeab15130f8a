"""Motion morphing (paper section 5.3): weighted prototypes -> new movement -> marker video.

:func:`morph` combines a model's prototypes with the given weights (eq. 4) and
checks the combination with the naturalness indicator (Table I);
:func:`pattern_to_joints` turns a normalised cycle into a walking-on-the-spot
3-D sequence the renderer can draw; :func:`write_morph` does both and writes
the video and the synthesised pattern, together or not at all.
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._log import get_logger
from ._validation import check_number
from .containers import Pattern, cycle_at, save
from .markers import MARKER_NAMES

log = get_logger(__name__)

HIP_HEAD_M: float = 0.62
"""Hip-head distance (metres) of the rendered figure (the pattern is in hip-head units)."""

SIDE_OFFSET_M: float = 0.12
"""Depth offset (metres) of left/right points, so the renderer draws the near side in front."""


@dataclass(frozen=True)
class Morph:
    """A synthesised movement.

    Attributes
    ----------
    pattern : Pattern
        The morph, ``points (N_STEPS, N_MARKERS, 2)``; ``meta`` holds the weights and the naturalness.
    weights : dict of str to float
        Non-zero weight of every prototype used.
    naturalness : dict or None
        The indicator of :func:`vision_motion.correspondence.naturalness`
        (``natural``, ``score``, ``threshold``, ``reason`` ...).
    """

    pattern: Pattern
    weights: dict[str, float]
    naturalness: dict[str, Any] | None


def morph(model: Any, weights: Mapping[str, float]) -> Morph:
    """Synthesise the movement ``sum_p c_p * prototype_p`` of a fitted model.

    Parameters
    ----------
    model : MorphableModel
        Its prototypes and their correspondence fields are combined.
    weights : mapping of str to float
        Weights by prototype name or by style (a style stands for its
        prototypes at the reference-most view). Any real values: convex blends,
        or weights above 1 to exaggerate a style.

    Returns
    -------
    Morph
    """
    from .correspondence import naturalness

    c = model.resolve_weights(weights)
    pattern = model.synthesize(c)
    nat = naturalness(model.reference, model.prototype_batch(), c, labels=model.names_, upsample=model.hyper_["upsample"])
    doc = dataclasses.asdict(nat)
    nat_doc = {k: doc[k] for k in ("natural", "score", "limb", "trunk", "threshold", "reason") if k in doc}
    if nat_doc.get("natural") is False:
        log.warning("this combination is flagged as unnatural (naturalness score %.3g > %.3g): it mixes different styles at "
                    "very different views (paper Table I), so limbs may contract and the trunk twist%s",
                    nat_doc["score"], nat_doc["threshold"], f" ({nat_doc['reason']})" if nat_doc.get("reason") else "")
    used = {n: float(v) for n, v in zip(model.names_, c) if v != 0}
    pattern = pattern.replace(label=None, meta={**pattern.meta, "weights_by_name": used, "naturalness": nat_doc})
    return Morph(pattern=pattern, weights=used, naturalness=nat_doc)


def pattern_to_joints(points: Any, n_frames: int, period_frames: float) -> np.ndarray:
    """A walking-on-the-spot 3-D sequence from a normalised cycle, for the renderer.

    Parameters
    ----------
    points : array_like, shape (N_STEPS, N_MARKERS, 2)
        The closed cycle (hip-head units, y up).
    n_frames : int
        Frames to produce.
    period_frames : float
        Frames per cycle.

    Returns
    -------
    ndarray, shape (n_frames, N_MARKERS, 3)
        Metres: x, y from the pattern (hip one metre above the ground), z a
        fixed side offset so left points are drawn behind right ones.
    """
    xy = cycle_at(points, (np.arange(n_frames) / period_frames) % 1.0) * HIP_HEAD_M
    side = np.array([-SIDE_OFFSET_M if m.startswith("left") else SIDE_OFFSET_M if m.startswith("right") else 0.0 for m in MARKER_NAMES])
    z = np.broadcast_to(side, xy.shape[:2])
    return np.concatenate([xy[..., :1], xy[..., 1:2] + 1.0, z[..., None]], axis=-1)


def write_morph(path: str | os.PathLike, model: Any, weights: Mapping[str, float], *, cycles: float = 3.0,
                period_s: float = 1.1, fps: float = 30.0, size: tuple[int, int] = (480, 480),
                progress: bool = False) -> dict[str, Any]:
    """Synthesise a morph, render it as a marker video and save its pattern beside it.

    Writes ``path`` (.mp4) and ``NAME.pattern.npz``; both paths are checked
    first and the two files replace earlier ones together or not at all
    (:func:`vision_motion._outputs.replace_together`).

    Returns
    -------
    dict
        ``video``, ``pattern`` (paths), ``weights``, ``n_frames``, ``naturalness``.
    """
    from ._outputs import check_targets, replace_together
    from .render import check_clip_path, check_video_size, render_motion
    from .tracking.video import write_video

    out = check_clip_path(path)
    pattern_path = out.with_name(out.stem + ".pattern.npz")
    check_targets({"video": out, "pattern": pattern_path})
    cycles = check_number(cycles, "cycles", low=0.25, high=30)
    period_s = check_number(period_s, "period", low=0.2, high=5.0)
    fps = check_number(fps, "fps", low=1, high=240)
    size = check_video_size(size)
    m = morph(model, weights)
    period_frames = period_s * fps
    n_frames = max(2, int(round(cycles * period_frames)))
    with replace_together({"video": out, "pattern": pattern_path}) as tmp:
        frames, _ = render_motion(pattern_to_joints(m.pattern.points, n_frames, period_frames), fps, size=size,
                                  background=False, progress=progress)
        write_video(tmp["video"], frames, fps)
        save(tmp["pattern"], m.pattern)
    return {"video": str(out), "pattern": str(pattern_path), "weights": m.weights, "n_frames": n_frames, "naturalness": m.naturalness}
