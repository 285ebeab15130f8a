"""The whole chain for one input file: video or tracks or pattern -> Pattern -> recognition.

Every command that accepts "a clip" (``pattern``, ``classify``, ``estimate``,
``batch``, ``demo``) goes through :func:`load_pattern`, so a video, a
``.tracks.npz`` (from ``vision-motion track``) and a ``.pattern.npz`` (from
``vision-motion pattern``) are accepted everywhere in the same way.
"""
from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ._io import VIDEO_EXTENSIONS, load_npz_header
from ._log import get_logger
from .errors import InputError
from ._validation import check_input_file, check_number, fail
from .containers import Pattern, Trajectories
from .preprocess import MAX_CYCLES

log = get_logger(__name__)

INPUT_KINDS = ("video", "trajectories", "pattern")

HUE_TOL_RANGE_DEG: tuple[float, float] = (1.0, 15.0)
"""Accepted hue band half-widths (degrees): the tracker's own bounds (the marker hues are 30 degrees apart)."""

WINDOW_RANGE_PX: tuple[int, int] = (2, 512)
"""Accepted search-window half-sizes (pixels): the tracker's own bounds."""


@dataclass(frozen=True)
class TrackingOptions:
    """The tracker settings a user may need, for every command that tracks a clip (validated on construction).

    None everywhere means the library's default, which needs no tuning on
    ordinary footage: the per-clip calibration adapts the hue bands, the
    exposure and the white balance itself (``scripts/bench_footage.py``).

    Attributes
    ----------
    hue_tol_deg : float or None
        Largest half-width of a marker's hue band (degrees, within
        :data:`HUE_TOL_RANGE_DEG`); None = the tracker's
        ``vision_motion.tracking.detect.HUE_TOL_DEG``. A wider band tolerates a
        stronger colour cast, a narrower one rejects clutter in neighbouring hues.
    min_fraction_visible : float or None
        Share of the frames (0..1) every marker, or for a left/right marker
        its partner, must be seen in before its gaps are filled; None =
        :data:`vision_motion.symmetry.MIN_FRACTION`; 0 accepts any visibility
        (the quality report then says how much was filled).
    window : int or None
        Half-size in pixels of the search window around each marker's
        predicted position (within :data:`WINDOW_RANGE_PX`); None = from the
        marker size of the first frame. Larger follows faster motion (low
        frame rates), smaller rejects nearby clutter.
    """

    hue_tol_deg: float | None = None
    min_fraction_visible: float | None = None
    window: int | None = None

    def __post_init__(self) -> None:
        if self.hue_tol_deg is not None:
            lo, hi = HUE_TOL_RANGE_DEG
            object.__setattr__(self, "hue_tol_deg", check_number(
                self.hue_tol_deg, "hue_tol_deg", low=lo, high=hi,
                fix=f"Choose hue_tol_deg within [{lo:g}, {hi:g}] degrees (the marker hues are 30 degrees apart)."))
        if self.min_fraction_visible is not None:
            object.__setattr__(self, "min_fraction_visible", check_number(
                self.min_fraction_visible, "min_fraction_visible", low=0.0, high=1.0,
                fix="Choose min_fraction_visible within [0, 1]: a share of the frames (0 accepts any visibility)."))
        if self.window is not None:
            lo, hi = WINDOW_RANGE_PX
            object.__setattr__(self, "window", check_number(self.window, "window", low=lo, high=hi, integer=True))

    def tracker_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`vision_motion.tracking.track_video` these options set."""
        return {k: getattr(self, k) for k in ("hue_tol_deg", "window") if getattr(self, k) is not None}

    def visible_fraction(self) -> float:
        """The visibility every marker (or its partner) needs: ``min_fraction_visible`` or the library's default."""
        from .symmetry import MIN_FRACTION

        return MIN_FRACTION if self.min_fraction_visible is None else float(self.min_fraction_visible)


def tracking_options(options: TrackingOptions | Mapping[str, Any] | None, param: str = "tracker_options") -> TrackingOptions:
    """``options`` as :class:`TrackingOptions` (None = the defaults; a mapping of its fields is checked)."""
    if options is None:
        return TrackingOptions()
    if isinstance(options, TrackingOptions):
        return options
    if isinstance(options, Mapping):
        names = [f.name for f in fields(TrackingOptions)]
        unknown = [k for k in options if k not in names]
        if unknown:
            raise fail(param, f"settings among {', '.join(names)}", ", ".join(repr(k) for k in unknown),
                       "See help(vision_motion.pipeline.TrackingOptions).")
        return TrackingOptions(**options)
    raise fail(param, "a TrackingOptions, a mapping of its fields or None", type(options).__name__)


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
        kind = load_npz_header(p, param).get("kind")
        if kind in ("trajectories", "pattern"):
            return kind
        raise fail(param, "a trajectories or pattern file", f"a {kind} file ({p})")
    exts = ", ".join(VIDEO_EXTENSIONS)
    raise fail(param, f"a video ({exts}), a .tracks.npz or a .pattern.npz", str(p), "Convert the input or pass another file.")


FILL_METHOD: str = "periodic"
"""Gap filling of the product chain (:func:`load_trajectories`, the CLI, batch, demo): the kinematic
splines, replaced by the gait-periodic series where that describes the marker (measured by
``scripts/bench_tracking.py``, columns pipe10, gap10 and kin10)."""

HipFiller = Callable[..., "tuple[Trajectories, float | None]"]
"""``(traj, period_frames=...) -> (traj, period)``: the hip stage of :func:`rebuild_hidden`
(:func:`vision_motion.symmetry.fill_hip_and_period`)."""


def load_trajectories(path: str | os.PathLike, *, fill: bool = True, progress: bool = False, param: str = "input",
                      max_gap: int | None = None, method: str | None = None,
                      period_frames: float | None = None,
                      tracker_options: TrackingOptions | Mapping[str, Any] | None = None) -> Trajectories:
    """Track a video, or load a ``.tracks.npz``; fill gaps unless ``fill=False``.

    ``max_gap``, ``method`` and ``period_frames`` are passed to
    :func:`fill_trajectories` (``method`` None = :data:`FILL_METHOD`;
    ``max_gap`` None = no limit; ``period_frames`` None = :func:`clip_period`
    of the raw tracks, estimated once). Filled tracks carry the period in
    ``meta["period_frames"]``, so a saved ``.tracks.npz`` gives the pattern
    the video gives.

    A video is tracked with ``tracker_options`` (:class:`TrackingOptions`,
    None = the defaults) accepting markers seen rarely or never
    (the tracker's ``min_fraction_visible=0``), then refused by
    :func:`vision_motion.symmetry.check_recoverable` unless every marker is
    seen in ``tracker_options.min_fraction_visible`` of the frames (default
    half) or, for a left/right marker, its partner is (the tracker's
    messages, with the lower setting that would accept the clip). The options
    do not apply to a ``.tracks.npz``. With ``fill``, a hip hidden for long stretches
    (behind the swinging hand) is regressed on the head, shoulders and knees
    (:func:`vision_motion.symmetry.fill_hip`), markers hidden for long stretches
    (the far side in a side view) are reconstructed from their partner half a
    gait cycle away (:func:`vision_motion.symmetry.fill_from_partner`), then the
    remaining gaps interpolated (:func:`vision_motion.gaps.fill_gaps`).
    """
    from . import containers

    opts = tracking_options(tracker_options)
    kind = input_kind(path, param)
    if kind == "pattern":
        raise fail(param, "a video or a .tracks.npz", f"a pattern file ({path})", "Patterns have no frames; pass the clip or its tracks.")
    if kind == "video":
        from .tracking import track_video

        traj = track_video(path, progress=progress, **{**opts.tracker_kwargs(), "min_fraction_visible": 0})
        with _naming_cause(traj):
            _check_visible(traj, opts.visible_fraction(), traj.meta.get("source", path))
    else:
        traj = containers.load(path, "trajectories")
    if fill and np.isnan(traj.points).any():
        period = _clip_period_or_none(traj) if period_frames is None else period_frames
        traj = fill_trajectories(traj, max_gap=max_gap, method=method, period_frames=period)
        if period is not None:
            traj = traj.replace(meta={**traj.meta, "period_frames": float(period)})
    return traj


ADVICE_STEP: float = 0.05
"""Step of the lower ``min_fraction_visible`` a visibility error suggests."""


def _check_visible(traj: Trajectories, min_fraction: float, source: Any) -> None:
    """:func:`vision_motion.symmetry.check_recoverable`; a refusal names the lower setting that accepts the clip, if one does."""
    from .symmetry import check_recoverable

    try:
        check_recoverable(traj, min_fraction=min_fraction, source=source)
    except InputError as exc:
        k = int(np.ceil(min_fraction / ADVICE_STEP - 1e-9)) - 1
        for v in (round(i * ADVICE_STEP, 6) for i in range(k, 0, -1)):
            try:
                check_recoverable(traj, min_fraction=v, source=source)
            except InputError:
                continue
            raise InputError(f"{exc} Or accept markers seen this rarely with min_fraction_visible={v:g} (their gaps are "
                             "then filled, and the quality report says how much).", param=exc.param) from exc
        raise


def rebuild_hidden(traj: Trajectories, *, period_frames: float | None = None,
                   hip_filler: HipFiller | None = None) -> Trajectories:
    """The symmetry stage of the filling chain: a hip hidden for long stretches, then long far-side gaps.

    :func:`vision_motion.symmetry.fill_hip`, then
    :func:`vision_motion.symmetry.fill_from_partner` (both only when the head and
    the hip can be recovered); gaps they leave are for
    :func:`vision_motion.gaps.fill_gaps`. Pure: a new container (or ``traj``).

    Parameters
    ----------
    traj : Trajectories
    period_frames : float, optional
        Gait period (frames) used by both stages. None: the period of the
        tracks is estimated once, by the hip stage where it needs it, and passed
        on to the partner stage while the hip stage leaves the tracks
        unchanged (tracks the hip stage changed are a new version, whose period
        the partner stage estimates).
    hip_filler : HipFiller, optional
        The hip stage (default :func:`vision_motion.symmetry.fill_hip_and_period`;
        :func:`vision_motion.experimental.symmetry.rebuild_hidden` passes its rules).
    """
    from . import symmetry

    if not symmetry.recoverable(traj)[[symmetry.HIP, symmetry.HEAD]].all():
        return traj
    hip_filler = symmetry.fill_hip_and_period if hip_filler is None else hip_filler
    with_hip, period = hip_filler(traj, period_frames=period_frames)
    if period_frames is None and with_hip is not traj:
        period = None
    return symmetry.fill_from_partner(with_hip, period)


def fill_trajectories(traj: Trajectories, *, max_gap: int | None = None, method: str | None = None,
                      period_frames: float | None = None) -> Trajectories:
    """The whole filling chain of :func:`load_trajectories`: :func:`rebuild_hidden`, then
    :func:`vision_motion.gaps.fill_gaps` (``method`` None = :data:`FILL_METHOD`, ``max_gap`` None = no limit).

    ``period_frames`` (frames) is used by every stage; None = :func:`clip_period`
    of ``traj``, estimated once for the whole chain.
    """
    from .gaps import fill_gaps

    if period_frames is None:
        period_frames = _clip_period_or_none(traj)
    return fill_gaps(rebuild_hidden(traj, period_frames=period_frames), max_gap=max_gap,
                     method=FILL_METHOD if method is None else method, period=period_frames)


def clip_period(traj: Trajectories) -> float:
    """One gait period (frames) for the whole chain of a clip: :func:`vision_motion.symmetry.estimate_period` of
    the raw tracks (markers seen rarely left out, the other gaps interpolated); pass it as ``period_frames``."""
    from .symmetry import estimate_period

    return estimate_period(traj)


def _clip_period_or_none(traj: Trajectories) -> float | None:
    """:func:`clip_period`, or None for tracks too short for one (each stage then does without a period, as
    ``track`` must for a clip of under 1.5 cycles; the pattern stage refuses such a clip with its own message)."""
    try:
        return clip_period(traj)
    except InputError:
        return None


def load_pattern(path: str | os.PathLike, *, reference: Pattern | None = None, progress: bool = False, param: str = "input",
                 period_frames: float | None = None, max_cycles: int | None = MAX_CYCLES,
                 tracker_options: TrackingOptions | Mapping[str, Any] | None = None) -> Pattern:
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
    period_frames : float, optional
        Gait period (frames) for every stage of the filling and the
        normalisation. None = :func:`clip_period` of the raw tracks (or the
        period filled tracks carry), estimated once and passed down to every
        stage, so that the filling and the normalisation of one clip work with
        one period (make_pattern still refines it on the cycles it selects).
    max_cycles : int or None
        Most gait cycles the normalisation analyses (default
        :data:`vision_motion.preprocess.MAX_CYCLES`; None = no bound), see
        :func:`vision_motion.preprocess.select_cycles`. Not used for a pattern file.
    tracker_options : TrackingOptions or mapping, optional
        Tracker settings for a video (:class:`TrackingOptions`; None = the
        defaults), see :func:`load_trajectories`. Checked for every input.
    """
    from . import containers

    tracker_options = tracking_options(tracker_options)
    if max_cycles is not None:
        check_number(max_cycles, "max_cycles", low=1, integer=True, fix="Use a positive whole number of cycles (no bound: None, or 0 on the command line).")
    kind = input_kind(path, param)
    if kind == "pattern":
        return containers.load(path, "pattern")
    from .preprocess import make_pattern

    traj = load_trajectories(path, progress=progress, param=param, period_frames=period_frames, tracker_options=tracker_options)
    report = clip_quality(traj)
    with _naming_cause(traj, report):
        if period_frames is None:
            period_frames = traj.meta.get("period_frames") or clip_period(traj)
        pattern = make_pattern(traj, reference=reference, period_frames=period_frames, max_cycles=max_cycles)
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


def analyse(path: str | os.PathLike, *, model: Any = None, progress: bool = False,
            max_cycles: int | None = MAX_CYCLES,
            tracker_options: TrackingOptions | Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run the whole chain on one file: pattern, classification, estimation, timing.

    Parameters
    ----------
    path : path-like
        A video, ``.tracks.npz`` or ``.pattern.npz``.
    model : MorphableModel, optional
        Defaults to :func:`vision_motion.default_model`.
    max_cycles : int or None
        As :func:`load_pattern`.
    tracker_options : TrackingOptions or mapping, optional
        As :func:`load_pattern`.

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
    pattern = load_pattern(path, reference=alignment_reference(model), progress=progress, max_cycles=max_cycles,
                           tracker_options=tracker_options)
    out = {"file": str(path), **recognise(pattern, model)}
    out["period_s"] = pattern.period_s
    out["quality"] = pattern.meta.get("quality")
    out["seconds"] = time.perf_counter() - t0
    log.info("%s: %s in %.2f s", Path(path).name, out["label"], out["seconds"])
    return out
