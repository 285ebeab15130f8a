"""The whole chain for one input file: video or tracks or pattern -> Pattern -> recognition.

Every command that accepts "a clip" (``pattern``, ``classify``, ``estimate``,
``batch``, ``demo``) goes through :func:`load_pattern`, so a video, a
``.tracks.npz`` (from ``vision-motion track``) and a ``.pattern.npz`` (from
``vision-motion pattern``) are accepted everywhere in the same way.
"""
from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._io import VIDEO_EXTENSIONS
from ._log import get_logger
from ._validation import check_input_file, fail
from .containers import Pattern, Trajectories

log = get_logger(__name__)

INPUT_KINDS = ("video", "trajectories", "pattern")


def input_kind(path: str | os.PathLike, param: str = "input") -> str:
    """Tell what an input file is: ``"video"``, ``"trajectories"`` or ``"pattern"``.

    Videos are recognised by their extension (:data:`VIDEO_EXTENSIONS`), NPZ
    files by the kind stored in their header.
    """
    suffix = Path(os.fspath(path)).suffix.lower()
    what = "video file" if suffix in VIDEO_EXTENSIONS else "NPZ file" if suffix == ".npz" else "file"
    p = check_input_file(path, param, what=what)
    if suffix in VIDEO_EXTENSIONS:
        return "video"
    if suffix == ".npz":
        try:
            with np.load(p, allow_pickle=False) as data:
                header = json.loads(str(data["header_json"]))
            kind = header["kind"]
        except (KeyError, ValueError, OSError, EOFError, TypeError) as exc:
            raise fail(param, "a vision_motion .tracks.npz or .pattern.npz file", f"{p} (no vision_motion header)",
                       "Create it with 'vision-motion track' or 'vision-motion pattern'.") from exc
        if kind in ("trajectories", "pattern"):
            return kind
        raise fail(param, "a trajectories or pattern file", f"a {kind} file ({p})")
    exts = ", ".join(VIDEO_EXTENSIONS)
    raise fail(param, f"a video ({exts}), a .tracks.npz or a .pattern.npz", str(p), "Convert the input or pass another file.")


FILL_METHOD: str = "periodic"
"""Gap filling of the product chain (:func:`load_trajectories`, the CLI, batch, demo): the kinematic
splines, replaced by the gait-periodic series where that describes the marker. Gaps of <= 10 frames
over the 25 clips of ``scripts/bench_tracking.py``: after the whole chain (column pipe10) worst clip
2.15 px, 24 of 25 <= 2 px; ``fill_gaps`` alone 1.39 px with ``"periodic"`` (gap10), 2.28 px with
``"kinematic"`` (kin10)."""


def load_trajectories(path: str | os.PathLike, *, fill: bool = True, progress: bool = False, param: str = "input",
                      max_gap: int | None = None, method: str | None = None) -> Trajectories:
    """Track a video, or load a ``.tracks.npz``; fill gaps unless ``fill=False``.

    ``max_gap`` and ``method`` are passed to :func:`vision_motion.gaps.fill_gaps`
    (``method`` None = :data:`FILL_METHOD`; ``max_gap`` None = no limit).

    A video is tracked accepting markers seen rarely or never
    (``min_fraction_visible=0``), then refused by
    :func:`vision_motion.symmetry.check_recoverable` unless every marker is
    seen in half of the frames or, for a left/right marker, its partner is
    (the tracker's messages). With ``fill``, a hip hidden for long stretches
    (behind the swinging hand) is regressed on the head, shoulders and knees
    (:func:`vision_motion.symmetry.fill_hip`), markers hidden for long stretches
    (the far side in a side view) are reconstructed from their partner half a
    gait cycle away (:func:`vision_motion.symmetry.fill_from_partner`), then the
    remaining gaps interpolated (:func:`vision_motion.gaps.fill_gaps`).
    """
    from . import containers

    kind = input_kind(path, param)
    if kind == "pattern":
        raise fail(param, "a video or a .tracks.npz", f"a pattern file ({path})", "Patterns have no frames; pass the clip or its tracks.")
    from . import symmetry

    if kind == "video":
        from .tracking import track_video

        traj = track_video(path, progress=progress, min_fraction_visible=0)
        with _naming_cause(traj):
            symmetry.check_recoverable(traj, source=traj.meta.get("source", path))
    else:
        traj = containers.load(path, "trajectories")
    if fill and np.isnan(traj.points).any():
        traj = fill_trajectories(traj, max_gap=max_gap, method=method)
    return traj


def rebuild_hidden(traj: Trajectories, *, hip_rule: str = "validate") -> Trajectories:
    """The symmetry stage of the filling chain: a hip hidden for long stretches, then long far-side gaps.

    :func:`vision_motion.symmetry.fill_hip` (``rule=hip_rule``, see
    :data:`vision_motion.symmetry.HIP_RULES`), then
    :func:`vision_motion.symmetry.fill_from_partner` (both only when the head and
    the hip can be recovered); gaps they leave are for
    :func:`vision_motion.gaps.fill_gaps`. Pure: a new container (or ``traj``).
    """
    from . import symmetry

    if symmetry.recoverable(traj)[[symmetry.HIP, symmetry.HEAD]].all():
        traj = symmetry.fill_from_partner(symmetry.fill_hip(traj, rule=hip_rule))
    return traj


def fill_trajectories(traj: Trajectories, *, max_gap: int | None = None, method: str | None = None) -> Trajectories:
    """The whole filling chain of :func:`load_trajectories`: :func:`rebuild_hidden`, then
    :func:`vision_motion.gaps.fill_gaps` (``method`` None = :data:`FILL_METHOD`, ``max_gap`` None = no limit)."""
    from .gaps import fill_gaps

    return fill_gaps(rebuild_hidden(traj), max_gap=max_gap, method=FILL_METHOD if method is None else method)


def load_pattern(path: str | os.PathLike, *, reference: Pattern | None = None, progress: bool = False, param: str = "input") -> Pattern:
    """Turn any supported input into the normalised pattern.

    Parameters
    ----------
    path : path-like
        A video, a ``.tracks.npz`` or a ``.pattern.npz``.
    reference : Pattern, optional
        Reference cycle for the phase alignment (a model's reference); the
        preprocessing default when omitted.
    progress : bool
        Show a progress bar while tracking a video.
    """
    from . import containers

    kind = input_kind(path, param)
    if kind == "pattern":
        return containers.load(path, "pattern")
    from .preprocess import make_pattern

    traj = load_trajectories(path, progress=progress, param=param)
    report = clip_quality(traj)
    with _naming_cause(traj, report):
        pattern = make_pattern(traj, reference=reference)
    return pattern.replace(meta={**pattern.meta, "source": str(path), "quality": report.to_dict()})


def clip_quality(traj: Trajectories) -> Any:
    """The :class:`vision_motion.quality.QualityReport` of tracks (after the filling chain)."""
    from .quality import assess

    return assess(traj)


@contextlib.contextmanager
def _naming_cause(traj: Trajectories, report: Any = None) -> Any:
    """Re-raise an InputError of the block with the likely footage problem appended.

    When the tracks are poor (``report``), a failure downstream (e.g. no
    gait cycle found) is a failure of the tracking: the message says so and
    names the cause instead of blaming the clip's length.
    """
    from .errors import InputError
    from .quality import describe_cause

    try:
        yield
    except InputError as exc:
        cause = describe_cause(traj.meta)
        if report is not None and report.poor:
            lead = (f"{traj.meta.get('source', 'the clip')}: the tracking broke down "
                    f"({'; '.join(report.warnings)}), so no gait cycle could be measured")
            raise InputError(f"{lead}. {cause or 'Check the tracks (vision-motion track --json).'} (Details: {exc})",
                             param=exc.param) from exc
        if report is not None:
            seen = float(np.mean(list(report.visible.values()))) if report.visible else 0.0
            note = (f" The tracks may be at fault rather than the clip (markers seen in {seen:.0%} of the frames on "
                    "average): check them with 'vision-motion track --json'.")
            raise InputError(f"{exc}{(' ' + cause) if cause else ''}{note}", param=exc.param) from exc
        if cause:
            raise InputError(f"{exc} {cause}", param=exc.param) from exc
        raise


def alignment_reference(model: Any) -> np.ndarray | None:
    """The cycles a clip is phase-aligned to before ``model`` sees it: its prototypes.

    Aligning to the whole family of prototypes (not only the centroid
    reference) keeps time-warped styles such as limp at their true phase 0
    (see :func:`vision_motion.preprocess.align_phase`).
    """
    return None if model is None else getattr(model, "prototype_points_", None)


def recognise(pattern: Pattern, model: Any) -> dict[str, Any]:
    """Classify a pattern and estimate its continuous parameters with ``model``.

    Returns
    -------
    dict
        ``label``, ``scores`` (class -> D_k), ``weights`` (prototype -> c),
        ``direction_deg``, ``azimuth_deg``, ``elevation_deg``, ``march_degree``
        (None where the model has no network for it).
    """
    return dict(model.analyse(pattern))


def analyse(path: str | os.PathLike, *, model: Any = None, progress: bool = False) -> dict[str, Any]:
    """Run the whole chain on one file: pattern, classification, estimation, timing.

    Parameters
    ----------
    path : path-like
        A video, ``.tracks.npz`` or ``.pattern.npz``.
    model : MorphableModel, optional
        Defaults to :func:`vision_motion.default_model`.

    Returns
    -------
    dict
        The fields of :func:`recognise` plus ``file``, ``period_s``,
        ``quality`` (:meth:`vision_motion.quality.QualityReport.to_dict` of the
        clip's tracks; None for a pattern file) and ``seconds`` (wall time of
        the whole chain).
    """
    t0 = time.perf_counter()
    if model is None:
        from .model import default_model

        model = default_model()
    pattern = load_pattern(path, reference=alignment_reference(model), progress=progress)
    out = {"file": str(path), **recognise(pattern, model)}
    out["period_s"] = pattern.period_s
    out["quality"] = pattern.meta.get("quality")
    out["seconds"] = time.perf_counter() - t0
    log.info("%s: %s in %.2f s", Path(path).name, out["label"], out["seconds"])
    return out
