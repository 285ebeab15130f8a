"""Reconstructing markers hidden for long stretches from gait symmetry.

Seen from the side, the markers on the far side of the body hide behind the
trunk and the near limbs for long stretches: at an eye-level side view the far
shoulder projects onto the near one in every frame, and on real motion capture
the far elbow, wrist or knee is hidden for more than half of the frames at some
views. Interpolation (:mod:`vision_motion.gaps`) cannot bridge gaps that long,
and a marker never seen cannot be interpolated at all.

A symmetric gait repeats each limb's motion on the other side half a cycle
later, so a hidden left marker ``m`` is predicted from its right partner ``p``
(:data:`~vision_motion.markers.MIRROR_INDEX`) half a period ``T`` away, in
hip-relative coordinates divided by the (smoothed) hip-head distance ``s`` so
that translation and the perspective change of size cancel::

    (m(t) - hip(t)) / s(t) = (p(t -+ T/2) - hip(t -+ T/2)) / s(t -+ T/2) + offset

Both ``t - T/2`` and ``t + T/2`` are used where they lie inside the clip (the
partner interpolated linearly between frames) and averaged. ``offset`` is the
projected lateral distance between the two sides (constant for a rigid
lateral offset under a fixed view): the median residual over the frames where
``m`` is seen; for a marker never seen (enough), the projected lateral
direction is fitted to the measured offsets of the other pairs and scaled by
each marker's lateral distance from the midline in the walker's body
(:func:`lateral_half_widths`); with no measured pair at all the offset is 0
(exact for a parallel eye-level side view).

:func:`check_recoverable` is the visibility check of the tracker
(``tracking.tracker._check_found``) with the same messages, except that a
left/right marker whose partner is seen in enough frames counts as
recoverable; :func:`fill_from_partner` does the reconstruction. The hip
has no partner: :func:`fill_hip` regresses it on the head, shoulders and
knees where the swinging hand covers it. The chain used by
:func:`vision_motion.pipeline.load_trajectories` is::

    traj = track_video(path, min_fraction_visible=0)
    check_recoverable(traj, source=path)
    traj = fill_gaps(fill_from_partner(fill_hip(traj)), method=pipeline.FILL_METHOD)

(:func:`vision_motion.pipeline.fill_trajectories`; gaps of up to
:data:`INTERPOLATE_MAX_FRAMES` frames are always left to ``fill_gaps``).

The relation assumes a symmetric gait; a limp (one leg slower) breaks it, so
the reconstruction is only as good as the gait is symmetric.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from ._log import get_logger
from ._validation import check_choice, check_number, fail
from .containers import Trajectories
from .markers import HEAD, HIP, MARKER_INDEX, MARKER_NAMES, MIRROR_INDEX, N_MARKERS

log = get_logger(__name__)

LATERAL: tuple[int, ...] = tuple(m for m in range(N_MARKERS) if MIRROR_INDEX[m] != m)
"""Indices of the left/right markers (those with a partner)."""

MIN_FRACTION: float = 0.5
"""Default share of the frames a marker (or, for a left/right marker, its partner) must be seen in."""

MAX_GAP_CYCLES: float = 0.25
"""Gaps longer than this share of the gait cycle are filled from the partner (shorter ones are left to
:func:`vision_motion.gaps.fill_gaps`)."""

INTERPOLATE_MAX_FRAMES: int = 10
"""Gaps of up to this many frames are always left to :func:`vision_motion.gaps.fill_gaps`, whatever the
period: on the gaps of <= 10 frames of ``synthetic_videos/`` interpolation is 0.2-1.7 px RMS, the
partner and the hip regression were up to 6-7 px (a limp's sides differ): worst clip of the whole chain
5.30 px with this set to 0, 2.15 px with 10 (``scripts/bench_tracking.py``, column pipe10)."""


def _is_long(length: int, period: float, max_gap_cycles: float) -> bool:
    """Whether a gap of ``length`` frames is filled here rather than interpolated."""
    return length > max(max_gap_cycles * period, INTERPOLATE_MAX_FRAMES)


MIN_OFFSET_FRAMES: int = 3
"""Fewest frames with both the marker and its shifted partner known for a measured offset."""

OWN_OFFSET_CYCLES: float = 0.5
"""A marker seen (with its shifted partner) in at least this share of a cycle keeps its own measured
offset; fewer samples, taken beside its occlusions where partly covered blobs bias the centre, give
the offset of the body geometry instead."""

PARALLAX_RIDGE: float = 1e-3
"""Small ridge on the parallax parameter (it is 0 for a parallel projection and poorly determined
when the subject stays near the image centre)."""

DELAY_ORDER: int = 3
"""Harmonics of the phase-dependent left/right delay (:func:`fit_delay`)."""

DELAY_GAIN: float = 0.3
"""The varying delay is used only when it removes at least this share of the squared residual."""

PARALLAX_MIN_TRAVEL: float = 1.0
"""The parallax is fitted only when the hip travels at least this far (hip-head units) across the image:
its signature is an offset that changes with the position in the frame; without travel it would be
confused with an asymmetric gait."""

PARALLAX_MAX: float = 0.5
"""Largest parallax (1 / camera distance in metres, i.e. the camera at least 2 m away)."""

PERIOD_MIN_VISIBLE: float = 0.9
"""Markers seen in fewer than this share of the frames are left out of the period estimate."""

HIP_PREDICTORS: tuple[int, ...] = (HEAD,) + tuple(MARKER_INDEX[n] for n in ("left_shoulder", "right_shoulder", "left_knee", "right_knee"))
"""Markers the hip is regressed on where it is hidden (:func:`fill_hip`): the head and shoulders above it, the
knees below it (their mean does not swing with the legs)."""

HIP_PRIOR: tuple[float, ...] = (0.0, 0.25, 0.25, 0.25, 0.25)
"""Weights of :data:`HIP_PREDICTORS` the hip regression is shrunk toward: halfway between the shoulders' and the
knees' midpoints."""

HIP_RIDGE: float = 1e-3
"""Strength of that shrinkage, relative to the mean diagonal of the regression's normal matrix."""

HIP_WINDOW_CYCLES: float = 2.0
"""Standard deviation (gait cycles) of the time window of each gap's hip regression (:func:`fill_hip`)."""

MIN_HIP_FRAMES: int = 8
"""Fewest frames with the hip (and its predictors) seen to fit :func:`fill_hip`; a hip seen less is refused."""

SCALE_DEGREE: int = 2
"""Degree of the polynomial in time fitted to the hip-head distance (the perspective change of size)."""


def _counts(traj: Trajectories) -> np.ndarray:
    return np.asarray(traj.visible, bool).sum(axis=0)


def recoverable(traj: Trajectories, *, min_fraction: float = MIN_FRACTION) -> np.ndarray:
    """Which markers are seen well enough, or can be reconstructed from their partner.

    Parameters
    ----------
    traj : Trajectories
    min_fraction : float in [0, 1]
        Share of the frames a marker, or for a left/right marker its partner,
        must be visible in.

    Returns
    -------
    ndarray, shape (N_MARKERS,), bool
        The hip (which has no partner) counts as recoverable when it is seen
        in at least :data:`MIN_HIP_FRAMES` frames and the head, shoulders and
        knees are recoverable (:func:`fill_hip` regresses it on them).
    """
    n = traj.n_frames
    count = _counts(traj)
    own = (count >= min_fraction * n) & (count > 0)
    partner = np.array([MIRROR_INDEX[m] != m and count[MIRROR_INDEX[m]] >= min_fraction * n and count[MIRROR_INDEX[m]] > 0
                        for m in range(N_MARKERS)])
    out = own | partner
    # the hip: regressed on the head, shoulders and knees (fill_hip) when those are recoverable and it is seen a little
    out[HIP] = bool(own[HIP] or (count[HIP] >= MIN_HIP_FRAMES and out[list(HIP_PREDICTORS)].all()))
    return out


def check_recoverable(traj: Trajectories, *, min_fraction: float = MIN_FRACTION, source: Any = None,
                      param: str = "video") -> None:
    """Refuse a clip whose markers cannot all be tracked or reconstructed from their partners.

    The messages are those of the tracker's own check: a marker never seen
    (``"expected all 12 coloured markers of the protocol, got K in SOURCE;
    missing in all N frames: ..."``) or seen in too few frames (``"expected
    every marker visible in at least 50% of the frames, got ... missing in A of
    N frames"``), except that a left/right marker whose partner is visible in
    at least ``min_fraction`` of the frames is accepted (it is reconstructed
    by :func:`fill_from_partner`), and so is a hip seen in at least
    :data:`MIN_HIP_FRAMES` frames whose predictors are recoverable (it is
    reconstructed by :func:`fill_hip`). The head, a hip seen less, and pairs
    missing on both sides still fail.

    Parameters
    ----------
    traj : Trajectories
        Tracks, e.g. from ``track_video(path, min_fraction_visible=0)``.
    min_fraction : float in [0, 1]
        As the tracker's ``min_fraction_visible``; 0 disables the check.
    source : str or path, optional
        The clip named in the message (default ``traj.meta["source"]``).
    param : str
        Parameter named in the message.

    Raises
    ------
    InputError
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__)
    min_fraction = check_number(min_fraction, "min_fraction", low=0.0, high=1.0)
    if min_fraction <= 0:
        return
    if source is None:
        source = traj.meta.get("source", "the clip")
    n = traj.n_frames
    count = _counts(traj)
    ok = recoverable(traj, min_fraction=min_fraction)
    never = [m for m in range(N_MARKERS) if count[m] == 0]
    lost = [m for m in never if not ok[m]]
    if lost:
        saved = [m for m in never if ok[m]]
        note = "" if not saved else " (never seen but reconstructed from the partner: " + ", ".join(MARKER_NAMES[m] for m in saved) + ")"
        raise fail(param, f"all {N_MARKERS} coloured markers of the protocol",
                   f"{N_MARKERS - len(never)} in {source}; missing in all {n} frames: {', '.join(MARKER_NAMES[m] for m in lost)}{note}",
                   "Check that the subject wears every marker and that the colours match vision_motion.markers.")
    rare = [m for m in range(N_MARKERS) if count[m] < min_fraction * n and not ok[m]]
    if rare:
        listed = ", ".join(f"{MARKER_NAMES[m]} missing in {n - count[m]} of {n} frames" for m in rare)
        raise fail(param, f"every marker visible in at least {min_fraction:.0%} of the frames", listed,
                   "Film the subject with every marker in view for most of the clip.")


@lru_cache(maxsize=1)
def lateral_half_widths() -> tuple[float, ...]:
    """Distance of every marker from the body's midline (metres), from the canonical walker.

    Used to scale the projected lateral offset measured on one pair to
    another pair. Midline markers have 0.
    """
    from .walker import body_joints

    z = body_joints("walk", np.linspace(0.0, 1.0, 40, endpoint=False))[..., 2]
    return tuple(float(abs(v)) for v in z.mean(axis=0))


def _targets(traj: Trajectories, period: float | None, min_fraction: float, max_gap_cycles: float) -> dict[int, np.ndarray]:
    """Frames (bool mask) of every left/right marker to fill from its partner."""
    from .gaps import runs

    n = traj.n_frames
    known = np.isfinite(traj.points).all(axis=2)
    count = _counts(traj)
    out: dict[int, np.ndarray] = {}
    for m in LATERAL:
        p = MIRROR_INDEX[m]
        if count[p] < min_fraction * n or count[p] == 0:
            continue
        if count[m] < min_fraction * n:
            mask = ~known[:, m]
        else:
            mask = np.zeros(n, bool)
            if period is not None:
                for a, b in runs(~known[:, m]):
                    if _is_long(b - a, period, max_gap_cycles):
                        mask[a:b] = True
        if mask.any():
            out[m] = mask
    return out


def needs_partner(traj: Trajectories, *, min_fraction: float = MIN_FRACTION) -> list[str]:
    """Names of the markers :func:`fill_from_partner` would reconstruct because they are seen too rarely.

    (Long gaps of markers seen often enough need the period and are not listed.)
    """
    return [MARKER_NAMES[m] for m in _targets(traj, None, min_fraction, MAX_GAP_CYCLES)]


def estimate_period(traj: Trajectories, *, min_fraction: float = MIN_FRACTION) -> float:
    """Gait period (frames) of a clip with markers missing for long stretches.

    :func:`vision_motion.preprocess.estimate_period` needs gap-free tracks: the
    markers seen in fewer than :data:`PERIOD_MIN_VISIBLE` (or ``min_fraction``)
    of the frames are put on the hip (a channel without motion, which does not
    disturb the autocorrelation), the other gaps filled by
    :func:`vision_motion.gaps.fill_gaps`. Long badly interpolated gaps would
    break the half-cycle antisymmetry of the two sides and double the period.
    """
    from .gaps import fill_gaps
    from .preprocess import estimate_period as _estimate

    pts = np.array(traj.points, copy=True)
    rare = _counts(traj) < max(min_fraction, PERIOD_MIN_VISIBLE) * traj.n_frames
    rare[[HIP, HEAD]] = False
    pts[:, rare] = np.nan
    filled = fill_gaps(traj.replace(points=pts)).points
    hip = filled[:, HIP]
    filled = np.where(np.isfinite(filled), filled, hip[:, None, :])
    return _estimate(filled, traj.fps)


def _smooth_scale(head: np.ndarray, hip: np.ndarray) -> np.ndarray:
    """Hip-head distance (px) per frame, a low-degree polynomial in time."""
    d = np.hypot(*(head - hip).T)
    t = np.arange(d.size, dtype=float)
    ok = np.isfinite(d)
    deg = min(SCALE_DEGREE, max(0, int(ok.sum()) - 1))
    centre, span = t.mean(), max(1.0, float(np.ptp(t)) / 2)
    coef = np.polyfit((t[ok] - centre) / span, d[ok], deg)
    return np.polyval(coef, (t - centre) / span)


def _shifted(track: np.ndarray, shift: float | np.ndarray) -> np.ndarray:
    """``track`` (n, 2) linearly interpolated at frames ``t + shift``; NaN outside or next to unknown samples."""
    n = track.shape[0]
    q = np.arange(n, dtype=float) + shift
    i0 = np.floor(q).astype(int)
    w = (q - i0)[:, None]
    ok = ((i0 >= 0) & (i0 + 1 <= n - 1)) | ((i0 == n - 1) & (w[:, 0] == 0))
    i0c = np.clip(i0, 0, n - 1)
    i1c = np.clip(i0 + 1, 0, n - 1)
    out = (1 - w) * track[i0c] + w * track[i1c]
    out[~ok] = np.nan
    return out


def partner_prediction(rel: np.ndarray, partner: int, period: float, delay: np.ndarray | None = None) -> np.ndarray:
    """Mean of the partner's normalised track half a cycle before and after each frame.

    Parameters
    ----------
    rel : ndarray, shape (n, N_MARKERS, 2)
        Hip-relative points divided by the hip-head distance (NaN unknown).
    partner : int
        Marker index of the partner.
    period : float
        Gait period in frames.
    delay : ndarray, shape (n,), optional
        Frames from each frame to the partner's matching posture ahead
        (default ``period / 2``, a symmetric gait); the one behind is
        ``delay - period``.

    Returns
    -------
    ndarray, shape (n, 2)
        NaN where neither shifted sample is known.
    """
    d = np.full(rel.shape[0], period / 2) if delay is None else delay
    a = _shifted(rel[:, partner], d - period)
    b = _shifted(rel[:, partner], d)
    with np.errstate(invalid="ignore"):
        both = np.stack([a, b])
        cnt = np.isfinite(both).all(axis=2).sum(axis=0)
        total = np.nansum(np.where(np.isfinite(both), both, 0.0), axis=0)
    out = total / np.maximum(cnt, 1)[:, None]
    out[cnt == 0] = np.nan
    return out


def _delay(coef: np.ndarray, period: float, n: int) -> np.ndarray:
    """Delay (frames) at every frame: ``period/2`` plus a Fourier series in the gait phase ``t / period``."""
    ph = 2 * np.pi * np.arange(n) / period
    out = np.full(n, period / 2)
    for k in range(coef.size // 2):
        out += coef[2 * k] * np.cos((k + 1) * ph) + coef[2 * k + 1] * np.sin((k + 1) * ph)
    return out


def fit_delay(rel: np.ndarray, period: float, side: str) -> tuple[np.ndarray, float]:
    """Phase-dependent delay from the ``side`` markers to their partners, fitted on the frames where both are seen.

    A symmetric gait has a constant delay of half a cycle; a time-warped one
    (a limp) does not. The delay is ``period/2`` plus a Fourier series of
    order :data:`DELAY_ORDER` in the phase, fitted by least squares to the
    markers of ``side`` that are seen together with their partner (each
    marker's constant offset removed); it is kept only when it explains the
    measured samples clearly better (:data:`DELAY_GAIN`) than a constant.

    Parameters
    ----------
    rel : ndarray, shape (n, N_MARKERS, 2)
        Hip-relative points divided by the hip-head distance, NaN unknown.
    period : float
        Frames per cycle.
    side : {"left", "right"}

    Returns
    -------
    delay : ndarray, shape (n,)
        Frames ahead to the partner's matching posture.
    gain : float
        Share of the squared residual removed by the fit (0 when kept constant).
    """
    from scipy.optimize import least_squares

    n = rel.shape[0]
    ms = [m for m in LATERAL if MARKER_NAMES[m].startswith(side)]
    own = np.isfinite(rel[:, ms]).all(axis=-1)

    def resid(coef: np.ndarray) -> np.ndarray:
        d = _delay(coef, period, n)
        out = []
        for j, m in enumerate(ms):
            r = rel[:, m] - partner_prediction(rel, MIRROR_INDEX[m], period, d)
            ok = own[:, j] & np.isfinite(r).all(axis=1)
            if ok.sum() < MIN_OFFSET_FRAMES:
                out.append(np.zeros((own.shape[0], 2)))
                continue
            r = np.where(ok[:, None], r - r[ok].mean(axis=0), 0.0)
            out.append(r)
        return np.concatenate(out).ravel()

    x0 = np.zeros(2 * DELAY_ORDER)
    c0 = float(np.sum(resid(x0) ** 2))
    if c0 <= 0 or own.sum() < period:
        return _delay(x0, period, n), 0.0
    sol = least_squares(resid, x0, bounds=(-period / 4, period / 4), diff_step=0.5 / period)
    c1 = float(np.sum(resid(sol.x) ** 2))
    gain = 1.0 - c1 / c0
    if gain < DELAY_GAIN:
        return _delay(x0, period, n), 0.0
    return _delay(sol.x, period, n), gain


def _parallax(rel_p: np.ndarray, partner: int, period: float, hc: np.ndarray, pred: np.ndarray,
              delay: np.ndarray | None = None) -> np.ndarray:
    """Regressor of the perspective parallax between the two sides, shape (n, 2).

    Under a pinhole camera a point ``eps`` (relative depth) farther than its
    partner appears shrunk toward the principal point ``c``: to first order
    ``rel_m(t) = pred(t) + eps * D(t)`` with
    ``D(t) = -(hc(t) + hc(t')) - 2 pred(t)``, ``hc = (hip - c) / s`` and ``t'``
    the partner's frames (averaged like :func:`partner_prediction`).
    """
    shifts = []
    d = np.full(rel_p.shape[0], period / 2) if delay is None else delay
    for sh in (d - period, d):
        ok = np.isfinite(_shifted(rel_p[:, partner], sh)).all(axis=1)
        v = _shifted(hc, sh)
        v[~ok] = np.nan
        shifts.append(v)
    both = np.stack(shifts)
    cnt = np.isfinite(both).all(axis=2).sum(axis=0)
    mean = np.where(np.isfinite(both), both, 0.0).sum(axis=0) / np.maximum(cnt, 1)[:, None]
    mean[cnt == 0] = np.nan
    return -(hc + mean) - 2 * pred


def fill_from_partner(traj: Trajectories, period_frames: float | None = None, *, min_fraction: float = MIN_FRACTION,
                      max_gap_cycles: float = MAX_GAP_CYCLES, time_warp: bool = True) -> Trajectories:
    """Fill the long gaps of left/right markers from their partner half a gait cycle away.

    Parameters
    ----------
    traj : Trajectories
        Tracks in pixels (y down), NaN where unknown; head and hip seen.
    period_frames : float, optional
        Gait period in frames; None = :func:`estimate_period`.
    min_fraction : float in [0, 1]
        A marker seen in fewer than this share of the frames has all its
        missing frames filled; the partner must be seen in at least this share.
    max_gap_cycles : float
        Otherwise only its gaps longer than this share of the period (and than
        :data:`INTERPOLATE_MAX_FRAMES`) are filled.
    time_warp : bool
        Fit a phase-dependent delay between the sides (:func:`fit_delay`,
        for asymmetric gaits such as a limp) instead of half a cycle.

    Returns
    -------
    Trajectories
        ``points`` filled there (other gaps still NaN, for
        :func:`vision_motion.gaps.fill_gaps`), ``filled`` set for the new
        samples, ``visible`` unchanged; ``meta["symmetry"]`` holds the period
        and, per reconstructed marker, the partner, the frames filled, the
        offset (hip-head units) and how it was found (``"measured"``,
        ``"geometry"`` or ``"zero"``). Unchanged (apart from meta) when no
        marker needs it.
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__, "Track a video with vision_motion.track_video first.")
    min_fraction = check_number(min_fraction, "min_fraction", low=0.0, high=1.0)
    max_gap_cycles = check_number(max_gap_cycles, "max_gap_cycles", low=0.0, low_inclusive=False)
    if not (_counts(traj)[[HIP, HEAD]] > 0).all():
        raise fail("traj", "tracks where the head and hip markers are seen", "a clip without them",
                   "The partner relation is hip-relative and scaled by the hip-head distance.")
    if not _targets(traj, None, min_fraction, max_gap_cycles) and period_frames is None:
        # only long gaps could need the partner: estimate the period only if there is any gap at all
        if np.isfinite(traj.points).all():
            return traj
    if period_frames is not None:
        period = check_number(period_frames, "period_frames", low=2.0)
    elif _targets(traj, None, min_fraction, max_gap_cycles):
        period = estimate_period(traj, min_fraction=min_fraction)
    else:
        from .errors import InputError

        try:  # only long gaps could need the partner; a clip without a period is refused later by make_pattern
            period = estimate_period(traj, min_fraction=min_fraction)
        except InputError:
            return traj
    targets = _targets(traj, period, min_fraction, max_gap_cycles)
    meta = dict(traj.meta)
    info: dict[str, Any] = {"period_frames": float(period), "min_fraction": min_fraction,
                            "max_gap_cycles": max_gap_cycles, "markers": {}}
    if not targets:
        meta["symmetry"] = info
        return traj.replace(meta=meta)
    from .gaps import fill_gaps

    short = max(1, int(math.floor(max_gap_cycles * period)))
    base = fill_gaps(traj).points                  # the hip behind a swinging arm: kinematic filling from the head
    hip, head = base[:, HIP], base[:, HEAD]
    scale = _smooth_scale(head, hip)
    rel = (np.asarray(traj.points) - hip[:, None, :]) / scale[:, None, None]
    # partners: their own short gaps interpolated, long ones and the clip ends left unknown
    rel_p = (fill_gaps(traj, method="spline", edges="leave", max_gap=short).points - hip[:, None, :]) / scale[:, None, None]
    delays, gains = {}, {}
    for side in ("left", "right"):
        delays[side], gains[side] = fit_delay(rel, period, side) if time_warp else (np.full(traj.n_frames, period / 2), 0.0)
    dl = {m: delays["left" if MARKER_NAMES[m].startswith("left") else "right"] for m in LATERAL}
    info["delay_gain"] = gains
    pred = {m: partner_prediction(rel_p, MIRROR_INDEX[m], period, dl[m]) for m in LATERAL}
    hc = (hip - _centre(traj, hip)) / scale[:, None]
    parallax = {m: _parallax(rel_p, MIRROR_INDEX[m], period, hc, pred[m], dl[m]) for m in LATERAL}
    # the view is fitted on measured samples only (no interpolated partner samples)
    pred_seen = {m: partner_prediction(rel, MIRROR_INDEX[m], period, dl[m]) for m in LATERAL}
    travel = float(np.max(np.ptp(hc, axis=0)))
    lam, measured = _fit_view(rel, pred_seen, {m: _parallax(rel, MIRROR_INDEX[m], period, hc, pred_seen[m], dl[m])
                                               for m in LATERAL}, fit_parallax=travel >= PARALLAX_MIN_TRAVEL)
    offsets, sources = _offsets(measured, OWN_OFFSET_CYCLES * period)
    widths = lateral_half_widths()
    info["parallax"] = lam
    pts = np.array(traj.points, copy=True)
    filled = np.array(traj.filled, copy=True)
    for m, mask in targets.items():
        sgn = 1.0 if MARKER_NAMES[m].startswith("right") else -1.0
        new = hip + scale[:, None] * (pred[m] + sgn * widths[m] * lam * parallax[m] + offsets[m])
        use = mask & np.isfinite(new).all(axis=1)
        pts[use, m] = new[use]
        filled[use, m] = True
        info["markers"][MARKER_NAMES[m]] = {"partner": MARKER_NAMES[MIRROR_INDEX[m]], "frames": int(use.sum()),
                                            "offset": [float(v) for v in offsets[m]], "offset_source": sources[m],
                                            "parallax": float(sgn * widths[m] * lam)}
        log.info("symmetry: %s filled in %d frames from %s (offset %s)", MARKER_NAMES[m], int(use.sum()),
                 MARKER_NAMES[MIRROR_INDEX[m]], sources[m])
    meta["symmetry"] = info
    return traj.replace(points=pts, filled=filled, meta=meta)


def _hip_targets(traj: Trajectories, min_fraction: float, max_gap_cycles: float) -> tuple[np.ndarray, float | None]:
    """Frames where :func:`fill_hip` replaces the hip, and the period used (None when not needed)."""
    from .errors import InputError
    from .gaps import runs

    n = traj.n_frames
    known = np.isfinite(traj.points[:, HIP]).all(axis=1)
    if known.all():
        return np.zeros(n, bool), None
    if known.sum() < min_fraction * n:
        return ~known, None
    try:
        period = estimate_period(traj, min_fraction=min_fraction)
    except InputError:            # no period: the short-gap interpolation is left to fill_gaps
        return np.zeros(n, bool), None
    mask = np.zeros(n, bool)
    for a, b in runs(~known):
        if _is_long(b - a, period, max_gap_cycles):
            mask[a:b] = True
    return mask, period


def _affine_fit(X: np.ndarray, y: np.ndarray, prior: np.ndarray, weight: np.ndarray | None) -> np.ndarray:
    """Weights ``w`` (J,), ``sum(w) = 1``, of ``y (k, 2) ~ sum_j w_j X[:, j] (k, J, 2)``, ridge toward ``prior``."""
    A = (X[:, 1:] - X[:, :1]).transpose(0, 2, 1).reshape(-1, X.shape[1] - 1)      # (2k, J-1)
    b = (y - X[:, 0]).reshape(-1)
    sw = np.ones(len(b)) if weight is None else np.repeat(weight, 2)
    G = A.T @ (A * sw[:, None])
    lam = HIP_RIDGE * max(float(np.trace(G)) / G.shape[0], 1e-12)
    v = np.linalg.solve(G + lam * np.eye(G.shape[0]), A.T @ (b * sw) + lam * prior[1:])
    return np.concatenate([[1.0 - v.sum()], v])


def _hip_regression(X: np.ndarray, hip: np.ndarray, prior: np.ndarray, mask: np.ndarray | None,
                    width: float | None) -> tuple[np.ndarray, np.ndarray, float]:
    """Hip predicted from ``X (n, J, 2)``: one fit on every seen frame (returned weights and RMS residual, px) and,
    with ``mask`` and ``width``, a fit per gap of ``mask`` weighted by a Gaussian in time (sd ``width`` frames)
    around the gap (a turning subject changes the view, and with it the weights)."""
    seen = np.isfinite(hip).all(axis=1) & np.isfinite(X).all(axis=(1, 2))
    w = _affine_fit(X[seen], hip[seen], prior, None)
    pred = np.einsum("j,njc->nc", w, X)
    resid = float(np.sqrt(np.mean(np.sum((pred[seen] - hip[seen]) ** 2, axis=1))))
    if mask is None or width is None:
        return pred, w, resid
    from .gaps import runs

    t = np.flatnonzero(seen).astype(float)
    for a, b in runs(mask):
        centre = 0.5 * (a + b - 1)
        dist = np.maximum(np.abs(t - centre) - 0.5 * (b - a), 0.0)
        wl = _affine_fit(X[seen], hip[seen], prior, np.exp(-0.5 * (dist / width) ** 2))
        pred[a:b] = np.einsum("j,njc->nc", wl, X[a:b])
    return pred, w, resid


HIP_MAX_GAP_CYCLES: float = MAX_GAP_CYCLES
"""A hip seen in most frames is regressed across its gaps longer than this share of the gait cycle (and
than :data:`INTERPOLATE_MAX_FRAMES`), and only where :func:`_regression_validates` says the regression
predicts this clip's hip better than the kinematic interpolation of :mod:`vision_motion.gaps`."""

HIP_PROBES: int = 4
"""Stretches of the seen hip hidden by :func:`_regression_validates`."""

HIP_RULES: tuple[str, ...] = ("validate", "regress", "interpolate")
"""What :func:`fill_hip` does with a hip seen in most frames: ``validate`` (default) regresses its long gaps
only where :func:`_regression_validates`; ``regress`` always; ``interpolate`` never (they are left to
:func:`vision_motion.gaps.fill_gaps`). A hip seen in few frames is always regressed. The two others are
there to repeat the comparison behind the default: ``scripts/bench_symmetry.py --hip-rule``."""


def _probe_mask(seen: np.ndarray, length: int, count: int) -> np.ndarray:
    """Up to ``count`` stretches of ``length`` seen frames, each with seen frames on both sides, spread over the clip."""
    from .gaps import runs

    starts = [a + 1 + k for a, b in runs(seen) for k in range(0, (b - a) - length - 1)]
    out = np.zeros(seen.size, bool)
    for i in np.linspace(0, len(starts) - 1, min(count, len(starts))).astype(int) if starts else []:
        if not out[max(starts[i] - 1, 0) : starts[i] + length + 1].any():
            out[starts[i] : starts[i] + length] = True
    return out


def _regression_validates(traj: Trajectories, X: np.ndarray, mask: np.ndarray, width: float) -> bool:
    """Whether the regression beats the kinematic trunk interpolation on stretches of the seen hip.

    Stretches as long as the median gap of ``mask`` are hidden (:func:`_probe_mask`) and predicted
    both ways. On synthetic side views the trunk interpolation wins, on rendered real motion capture
    the regression. Measured with ``scripts/bench_symmetry.py --hip-rule validate|regress|interpolate``
    (the final chain's hip on every frame where the tracker lost it, against the renderer's truth,
    pooled RMS): synthetic side views 1.88 px with this check, 3.31 px always regressing, 0.98 px never
    (597 samples); real motion capture 2.51 / 2.50 / 3.82 px (8049 samples).
    """
    from .gaps import fill_gaps, runs

    hip = np.asarray(traj.points[:, HIP], float)
    seen = np.isfinite(hip).all(axis=1) & np.isfinite(X).all(axis=(1, 2))
    length = int(np.median([b - a for a, b in runs(mask)]))
    probe = _probe_mask(seen, length, HIP_PROBES)
    if not probe.any():
        return True
    hidden = hip.copy()
    hidden[probe] = np.nan
    pred, _, _ = _hip_regression(X, hidden, np.asarray(HIP_PRIOR), probe, width)
    pts = np.array(traj.points, copy=True)
    pts[probe, HIP] = np.nan
    kin = fill_gaps(traj.replace(points=pts), method="kinematic").points[probe, HIP]
    err = lambda p: float(np.mean(np.sum((p - hip[probe]) ** 2, axis=1)))  # noqa: E731
    return err(pred[probe]) <= err(kin)


def fill_hip(traj: Trajectories, *, min_fraction: float = MIN_FRACTION, max_gap_cycles: float = HIP_MAX_GAP_CYCLES,
             rule: str = "validate") -> Trajectories:
    """Reconstruct a hip hidden for long stretches from the head, shoulders and knees.

    The hip has no left/right partner, so :func:`fill_from_partner` cannot
    rebuild it; seen from the side it is covered by the swinging hand for most
    of the cycle. Its image position is close to a fixed affine combination of
    the markers around it::

        hip(t) = sum_j w_j x_j(t),   sum_j w_j = 1,   j in HIP_PREDICTORS

    (invariant to the translation and the perspective change of size), with
    ``w`` fitted by least squares on the frames where the hip is seen, for
    each gap weighted by a Gaussian window in time around it (sd
    :data:`HIP_WINDOW_CYCLES` gait cycles: the weights follow a turning
    subject's view), shrunk slightly (:data:`HIP_RIDGE`) toward
    :data:`HIP_PRIOR` (halfway between the shoulders' and the knees'
    midpoints). The predictors are first completed as in
    :func:`vision_motion.pipeline.load_trajectories` (far side from the
    partner, short gaps interpolated), with a first hip regressed on the
    predictors seen in nearly every frame.

    Parameters
    ----------
    traj : Trajectories
        Tracks in pixels, NaN where unknown.
    min_fraction : float in [0, 1]
        A hip seen in fewer than this share of the frames is replaced in every
        frame it is missing; otherwise only in its gaps longer than
        ``max_gap_cycles`` of the gait period and than
        :data:`INTERPOLATE_MAX_FRAMES` (shorter ones are left to
        :func:`vision_motion.gaps.fill_gaps`).
    max_gap_cycles : float, default HIP_MAX_GAP_CYCLES
        (What happens to a hip seen in most frames is set by ``rule``.)
    rule : {"validate", "regress", "interpolate"}, default "validate"
        For a hip seen in most frames: regress where the per-clip check says
        so, always, or never (see :data:`HIP_RULES`).

    Returns
    -------
    Trajectories
        The hip filled there (``filled`` set, ``visible`` unchanged);
        ``meta["hip_fill"]``: the weights, the frames filled and the fit's RMS
        residual (px) on the frames where the hip is seen. Unchanged when the
        hip needs no filling.

    Raises
    ------
    InputError
        If the hip is seen in fewer than :data:`MIN_HIP_FRAMES` frames (with
        its predictors), or the head is never seen.
    """
    from .gaps import fill_gaps

    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__, "Track a video with vision_motion.track_video first.")
    min_fraction = check_number(min_fraction, "min_fraction", low=0.0, high=1.0)
    max_gap_cycles = check_number(max_gap_cycles, "max_gap_cycles", low=0.0, low_inclusive=False)
    rule = check_choice(rule, "rule", HIP_RULES)
    count = _counts(traj)
    if count[HIP] < MIN_HIP_FRAMES or count[HEAD] == 0:
        raise fail("traj", f"tracks where the head is seen and the hip in at least {MIN_HIP_FRAMES} frames",
                   f"hip seen in {int(count[HIP])}, head in {int(count[HEAD])} of {traj.n_frames} frames",
                   "The hip is regressed on the other markers over the frames where it is seen.")
    mask, gap_period = _hip_targets(traj, min_fraction, max_gap_cycles)
    if not mask.any() or (gap_period is not None and rule == "interpolate"):
        return traj
    hip = np.asarray(traj.points[:, HIP], float)
    n = traj.n_frames
    # 1. a first hip from the predictors seen in nearly every frame (the near side), so that the period and the
    #    partner reconstruction below do not depend on interpolating a hip seen in a few frames only
    well = [m for m in HIP_PREDICTORS if count[m] >= max(min_fraction, PERIOD_MIN_VISIBLE) * n]
    first = traj
    if len(well) >= 2 and sum(HIP_PRIOR[HIP_PREDICTORS.index(m)] for m in well) > 0:
        Xw = fill_gaps(traj, method="spline").points[:, well]
        pw = np.array([HIP_PRIOR[HIP_PREDICTORS.index(m)] for m in well])
        pred1, _, _ = _hip_regression(Xw, hip, pw / pw.sum(), None, None)
        pts1 = np.array(traj.points, copy=True)
        miss = ~np.isfinite(hip).all(axis=1) & np.isfinite(pred1).all(axis=1)
        pts1[miss, HIP] = pred1[miss]
        first = traj.replace(points=pts1)
    # 2. every predictor completed (far side from the partner), the regression local in time around each gap
    sym = fill_from_partner(first, min_fraction=min_fraction)
    period = sym.meta.get("symmetry", {}).get("period_frames")
    X = fill_gaps(sym).points[:, list(HIP_PREDICTORS)]                 # (n, J, 2)
    seen = np.isfinite(hip).all(axis=1) & np.isfinite(X).all(axis=(1, 2))
    if seen.sum() < MIN_HIP_FRAMES:
        raise fail("traj", f"the hip and its predictors seen together in at least {MIN_HIP_FRAMES} frames",
                   f"{int(seen.sum())} frames", "The hip is regressed on the head, shoulders and knees.")
    width = HIP_WINDOW_CYCLES * (period if period else n)
    if gap_period is not None and rule == "validate" and not _regression_validates(traj, X, mask, width):  # seen in most frames
        log.info("hip gaps left to interpolation: the trunk interpolation predicts this clip's hip better")
        return traj
    pred, w, resid = _hip_regression(X, hip, np.asarray(HIP_PRIOR), mask, width)
    use = mask & np.isfinite(pred).all(axis=1)
    pts = np.array(traj.points, copy=True)
    filled = np.array(traj.filled, copy=True)
    pts[use, HIP] = pred[use]
    filled[use, HIP] = True
    meta = dict(traj.meta)
    meta["hip_fill"] = {"predictors": [MARKER_NAMES[m] for m in HIP_PREDICTORS], "weights": [float(x) for x in w],
                        "frames": int(use.sum()), "fit_frames": int(seen.sum()), "fit_rms_px": resid,
                        "window_frames": float(width)}
    log.info("hip filled in %d frames from %s (fit on %d frames, RMS %.2f px)", int(use.sum()),
             ", ".join(MARKER_NAMES[m] for m in HIP_PREDICTORS), int(seen.sum()), resid)
    return traj.replace(points=pts, filled=filled, meta=meta)


def _centre(traj: Trajectories, hip: np.ndarray) -> np.ndarray:
    """Assumed principal point (px): the frame centre, else the mean hip position."""
    if traj.frame_size is not None:
        w, h = traj.frame_size
        return np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    return np.nanmean(hip, axis=0)


def _fit_view(rel: np.ndarray, pred: dict[int, np.ndarray], parallax: dict[int, np.ndarray], *,
              fit_parallax: bool = True) -> tuple[float, dict[int, tuple[np.ndarray, int]]]:
    """Least-squares depth parallax ``lam`` (shared) and offset per measured marker.

    Model of the residual of marker ``k`` from its shifted partner (hip-head units):
    ``rel_k(t) - pred_k(t) = sign_k w_k lam D_k(t) + o_k``, where ``w_k`` is its
    lateral half-width, ``sign_k`` +1 on the right, and ``D_k`` the parallax
    regressor of :func:`_parallax`. Returns ``lam`` and ``{marker: (offset, frames used)}``.
    """
    widths = lateral_half_widths()
    rows, rhs, cols = [], [], []
    for m in LATERAL:
        res = rel[:, m] - pred[m]
        ok = np.isfinite(res).all(axis=1) & np.isfinite(parallax[m]).all(axis=1)
        if ok.sum() >= MIN_OFFSET_FRAMES:
            cols.append((m, ok))
    if not cols:
        return 0.0, {}
    n_unk = 1 + 2 * len(cols)
    for j, (m, ok) in enumerate(cols):
        sgn = 1.0 if MARKER_NAMES[m].startswith("right") else -1.0
        k = int(ok.sum())
        for c in range(2):
            a = np.zeros((k, n_unk))
            a[:, 0] = sgn * widths[m] * parallax[m][ok, c] if fit_parallax else 0.0
            a[:, 1 + 2 * j + c] = 1.0
            rows.append(a)
            rhs.append((rel[:, m] - pred[m])[ok, c])
    ridge = np.zeros((1, n_unk))
    ridge[0, 0] = PARALLAX_RIDGE
    A = np.concatenate(rows + [ridge])
    b = np.concatenate(rhs + [np.zeros(1)])
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    lam = float(np.clip(sol[0], -PARALLAX_MAX, PARALLAX_MAX))
    if lam != sol[0]:  # implausibly near camera: refit the offsets with the bound
        b = b - A[:, 0] * lam
        A[:, 0] = 0.0
        sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    return lam, {m: (sol[1 + 2 * j: 3 + 2 * j], int(ok.sum())) for j, (m, ok) in enumerate(cols)}


def _offsets(measured: dict[int, tuple[np.ndarray, int]], min_own: float) -> tuple[dict[int, np.ndarray], dict[int, str]]:
    """Offset (hip-head units) of every left/right marker from its shifted partner, and its source.

    A marker measured in at least ``min_own`` frames keeps its own offset; the
    others get ``sign * 2 w * u``, the projected lateral direction ``u``
    fitted to all measured offsets (weighted by their frames).
    """
    widths = lateral_half_widths()
    # measured offset of marker k = sign_k * 2 w_k * u (u: projected lateral unit vector, +z = the right side)
    sign = {m: (1.0 if MARKER_NAMES[m].startswith("right") else -1.0) for m in LATERAL}
    num = sum((k_n * sign[k] * 2 * widths[k] * o for k, (o, k_n) in measured.items()), np.zeros(2))
    den = sum(k_n * 4 * widths[k] ** 2 for k, (_, k_n) in measured.items())
    offsets: dict[int, np.ndarray] = {}
    sources: dict[int, str] = {}
    for m in LATERAL:
        if m in measured and measured[m][1] >= min_own:
            offsets[m], sources[m] = np.asarray(measured[m][0]), "measured"
        elif den > 0:
            offsets[m], sources[m] = sign[m] * 2 * widths[m] * num / den, "geometry"
        else:
            offsets[m], sources[m] = np.zeros(2), "zero"
    return offsets, sources


__all__ = ["LATERAL", "MIN_FRACTION", "MAX_GAP_CYCLES", "HIP_PREDICTORS", "MIN_HIP_FRAMES", "recoverable", "check_recoverable",
           "needs_partner", "estimate_period", "partner_prediction", "fill_from_partner", "fill_hip", "lateral_half_widths"]
