"""Filling the gaps of marker trajectories (occluded markers) by interpolation.

A marker hidden behind the body for some frames has NaN coordinates there
(:class:`~vision_motion.containers.Trajectories`). The paper fills such gaps by
interpolation; :func:`fill_gaps` does so per marker and coordinate with a
smooth interpolant through every known sample of the clip, or from the other
markers:

- ``"kinematic"`` (default): each marker relative to its parent in the body
  tree (:data:`KINEMATIC_PARENT`: head -> hip -> knee -> ankle, head ->
  shoulder -> elbow -> wrist), interpolating the segment's angle and length
  with cubic splines and adding the (filled) parent position. A limb segment
  keeps its length and turns smoothly, so this follows a swinging foot or
  hand through a gap much better than interpolating its image position
  (on the renderer's clip set: mean RMS of gaps up to 10 frames 1.3 px
  against 1.7 px, worst clip 3.8 against 4.6 px). Markers whose parent is
  unknown in the gap, and the head (the root), use ``"spline"``;
- ``"periodic"``: ``"kinematic"``, then for every marker whose motion
  relative to its parent is periodic and smooth, the gaps are filled from the
  whole gait cycle instead of their neighbourhood: the segment's angle and
  length over all visible samples of the clip are fitted by a Fourier series
  of order :data:`PERIODIC_ORDER` in the gait period (plus a linear drift, e.g.
  a subject approaching the camera), and each gap gets the series plus the
  straight line that meets the samples at both ends of the gap. A swinging
  wrist hidden for a third of a cycle behind the body is then drawn along the
  arc it followed in the visible part of every other cycle, which the local
  spline cannot know. The period is estimated from the kinematically filled
  clip (:func:`vision_motion.preprocess.estimate_period`) unless given. A
  marker keeps its ``"kinematic"`` fill where the series does not describe its
  visible samples (RMS residual above :data:`PERIODIC_MAX_RESIDUAL_PX`, e.g.
  the sharp hitch of a limp) or where its samples leave more than
  :data:`PERIODIC_MAX_HOLE` of the cycle unseen; the whole clip does where no
  period is found. On the renderer's clips (``scripts/bench_tracking.py``, 25
  clips) the RMS of gaps up to 10 frames: worst clip 2.28 -> 1.39 px against
  ``"kinematic"`` (columns kin10, gap10), pooled 0.63 px;
- ``"spline"``: :class:`scipy.interpolate.CubicSpline` (not-a-knot),
  smooth (C2) across the gap, exact on polynomials up to degree 3;
- ``"pchip"``: :class:`scipy.interpolate.PchipInterpolator`, shape-preserving
  (never overshoots the neighbouring samples);
- ``"linear"``: straight lines across each gap;
- ``"lowrank"``: low-rank matrix completion across all markers. The
  ``(n_frames, 2 N_MARKERS)`` matrix of a gait is close to low rank (periodic
  motion of a linked body: a few temporal patterns shared by all markers),
  so a hidden marker is predicted from the markers seen in the same frames
  (iterative truncated SVD, the rank chosen by hiding known samples and
  predicting them), then shifted to meet its own samples at both ends of the
  gap. Much better than per-marker interpolation for gaps that are long
  against the gait cycle (fast limbs, running); also fills leading/trailing
  gaps from the other markers.
- ``"auto"``: for each marker, whichever of ``"spline"`` and
  ``"lowrank"`` (of each rank) best predicts the known samples just beside its
  gaps, hidden for the test. Occlusions recur at the same phase of every
  cycle, so these flanking samples are the honest test of a filling method;
  random hidden samples would favour ranks that overfit.

On the renderer's clips (``scripts/bench_tracking.py``) the low-rank fills
are much better than the spline on some clips (limp, perspective: 0.6 vs 3.4
px RMS) and much worse on others (a rank that fits the flanks extrapolates
badly into a phase never seen), and the flank test does not tell them apart
reliably, so they are not the default.

Leading and trailing gaps (before the first or after the last sample of a
marker) cannot be interpolated; ``edges`` chooses what happens to them:
``"hold"`` (default) repeats the nearest known position, ``"linear"``
extrapolates with the mean velocity of the nearest ``EDGE_FIT_SAMPLES``
samples, ``"leave"`` keeps them NaN. Gaps longer than ``max_gap`` frames are
left NaN. Filled samples are flagged in ``filled``; ``visible`` is unchanged.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ._log import get_logger
from ._validation import check_choice, check_number, fail
from .containers import Trajectories
from .markers import MARKER_INDEX, MARKER_NAMES, N_MARKERS

METHODS: tuple[str, ...] = ("kinematic", "periodic", "spline", "auto", "lowrank", "pchip", "linear")
"""Interpolation methods of :func:`fill_gaps`."""

EDGES: tuple[str, ...] = ("hold", "linear", "leave")
"""Treatments of leading/trailing gaps in :func:`fill_gaps`."""

EDGE_FIT_SAMPLES: int = 5
"""Known samples used to estimate the velocity for ``edges="linear"``."""

_PARENT_NAMES: dict[str, str] = {
    "hip": "head", "left_shoulder": "head", "right_shoulder": "head", "left_knee": "hip", "right_knee": "hip",
    "left_elbow": "left_shoulder", "right_elbow": "right_shoulder", "left_ankle": "left_knee",
    "right_ankle": "right_knee", "left_wrist": "left_elbow", "right_wrist": "right_elbow",
}
KINEMATIC_PARENT: dict[int, int] = {MARKER_INDEX[c]: MARKER_INDEX[p] for c, p in _PARENT_NAMES.items()}
"""Body tree of ``method="kinematic"``: marker index -> parent marker index. The head is the root: it is
the marker seen most (it is never behind the body in a side view), and the trunk vector head -> hip
changes little, so a hidden hip (behind a swinging arm) is placed well."""

_ROOT = MARKER_INDEX["head"]

KINEMATIC_ORDER: tuple[int, ...] = tuple(MARKER_INDEX[n] for n in (
    "head", "hip", "left_shoulder", "right_shoulder", "left_knee", "right_knee",
    "left_elbow", "right_elbow", "left_ankle", "right_ankle", "left_wrist", "right_wrist"))
"""Parents before children."""

log = get_logger(__name__)

LOWRANK_RANKS: tuple[int, ...] = (2, 3, 4, 5, 6, 8)
"""Ranks tried by ``method="lowrank"``."""

AUTO_MARGIN: float = 0.5
"""``method="auto"`` takes a low-rank fill only when it predicts the test samples
with less than this share of the spline's squared error."""

LOWRANK_ITERATIONS: int = 300
"""Largest number of SVD iterations of the low-rank completion."""

PERIODIC_ORDER: int = 3
"""Harmonics of the Fourier series of ``method="periodic"`` (orders 2-4 measured on the renderer's
clips: 3 best; higher orders oscillate in the phases no cycle shows)."""

PERIODIC_MAX_RESIDUAL_PX: float = 0.4
"""A marker is filled from its Fourier series only if the series fits its visible samples to this RMS
(pixels; tracking noise is about 0.1-0.2 px): above it the motion has features the series does not
follow, and it would err in the gaps too."""

PERIODIC_TRUNK_KINEMATIC: bool = True
"""The trunk markers (the head's children: hip and shoulders) keep their kinematic fill under
``method="periodic"``: the trunk vector barely moves, so the local spline is exact enough, while a
hip hidden behind the swinging hand at the same phase of every cycle leaves the series a hole it
extrapolates across (measured when this was chosen: the hip gap of ``synthetic_videos/`` clip 16,
0.71 px kinematic against 2.38 px from the series, and on a perspective limp side view of
``scripts/bench_symmetry.py`` 2.2 against 6.0 px, its pattern 0.004 against 0.037 hip-head units off;
set this to False and rerun those scripts to repeat it)."""

PERIODIC_MAX_HOLE: float = 0.5
"""... nor if its visible samples leave a stretch of more than this share of the gait cycle unseen in
every cycle (the series would extrapolate there rather than fit)."""


def runs(mask: np.ndarray) -> np.ndarray:
    """Runs of True in a 1-D boolean array.

    Parameters
    ----------
    mask : ndarray, shape (n,), bool

    Returns
    -------
    ndarray, shape (k, 2), int
        ``[start, stop)`` of every run, in order.
    """
    m = np.asarray(mask, bool).astype(np.int8)
    d = np.diff(np.concatenate([[0], m, [0]]))
    return np.stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)], axis=1)


def _interpolant(t: np.ndarray, y: np.ndarray, method: str) -> Any:
    """Interpolant through samples ``(t, y)``, y of shape (k, 2); callable on frame indices."""
    from scipy.interpolate import CubicSpline, PchipInterpolator

    if method == "linear" or t.size < 4:
        return lambda q: np.stack([np.interp(q, t, y[:, 0]), np.interp(q, t, y[:, 1])], axis=-1)
    if method == "pchip":
        return PchipInterpolator(t, y, axis=0, extrapolate=False)
    return CubicSpline(t, y, axis=0, bc_type="not-a-knot", extrapolate=False)


def _fill_marker(p: np.ndarray, max_gap: int | None, method: str, edges: str) -> np.ndarray:
    """Fill one marker's (n, 2) track; return the new track (NaN where not filled)."""
    known = np.isfinite(p).all(axis=1)
    out = p.copy()
    if known.all() or not known.any():
        return out
    t = np.flatnonzero(known)
    f = _interpolant(t.astype(float), p[known], method)
    n = p.shape[0]
    for a, b in runs(~known):
        if max_gap is not None and b - a > max_gap:
            continue
        q = np.arange(a, b)
        if a > 0 and b < n:
            out[a:b] = f(q.astype(float))
        elif edges == "hold":
            out[a:b] = p[t[0]] if a == 0 else p[t[-1]]
        elif edges == "linear":
            side = t[:EDGE_FIT_SAMPLES] if a == 0 else t[-EDGE_FIT_SAMPLES:]
            if side.size >= 2:
                vel = (p[side[-1]] - p[side[0]]) / (side[-1] - side[0])
            else:
                vel = np.zeros(2)
            anchor = t[0] if a == 0 else t[-1]
            out[a:b] = p[anchor] + (q - anchor)[:, None] * vel
    return out


def _fill_kinematic(pts: np.ndarray, max_gap: int | None, edges: str) -> np.ndarray:
    """Fill each marker relative to its parent in the body tree (angle and length splines)."""
    from scipy.interpolate import CubicSpline

    out = pts.copy()
    for m in KINEMATIC_ORDER:
        known = np.isfinite(pts[:, m]).all(axis=1)
        parent = KINEMATIC_PARENT.get(m)
        if parent is None or known.all() or not known.any():
            out[:, m] = _fill_marker(pts[:, m], max_gap, "spline", edges)
            continue
        base = out[:, parent]                         # the parent, already filled
        ok = known & np.isfinite(base).all(axis=1)
        if ok.sum() < 4:
            out[:, m] = _fill_marker(pts[:, m], max_gap, "spline", edges)
            continue
        rel = pts[:, m] - base
        t = np.flatnonzero(ok)
        angle = np.unwrap(np.arctan2(rel[t, 1], rel[t, 0]))
        length = np.hypot(rel[t, 0], rel[t, 1])
        f = CubicSpline(t.astype(float), np.stack([angle, length], axis=1), axis=0, extrapolate=False)
        col = _fill_marker(pts[:, m], max_gap, "spline", edges)      # edges and gaps the parent cannot serve
        for a, b in runs(~known):
            if a == 0 or b == pts.shape[0] or (max_gap is not None and b - a > max_gap):
                continue
            q = np.arange(a, b)
            good = np.isfinite(base[q]).all(axis=1) & (q > t[0]) & (q < t[-1])
            if good.all():
                ang, ln = f(q.astype(float)).T
                col[a:b] = base[q] + np.stack([ln * np.cos(ang), ln * np.sin(ang)], axis=1)
        out[:, m] = col
    return out


def _fourier_design(t: np.ndarray, period: float, order: int, t_mid: float, t_span: float) -> np.ndarray:
    """The Fourier basis of :func:`vision_motion.preprocess.fit_fourier` at frame times ``t`` (period in
    frames) and a drift column ``(t - t_mid) / t_span``; shape (len(t), 2 order + 2)."""
    from .preprocess import _basis

    return np.concatenate([_basis(t / period, order), ((t - t_mid) / t_span)[:, None]], axis=1)


def _clip_period(kin: np.ndarray, fps: float) -> float | None:
    """Gait period (frames) of kinematically filled tracks, or None when none is found.

    Markers never seen (NaN) are put on the hip, where they carry no motion.
    """
    from . import preprocess
    from .errors import InputError
    from .markers import HIP

    pts = kin.copy()
    if not np.isfinite(pts[:, HIP]).all():
        return None
    bad = ~np.isfinite(pts).all(axis=(0, 2))
    pts[:, bad] = pts[:, HIP][:, None, :]
    try:
        return preprocess.estimate_period(pts, fps)
    except InputError as exc:
        log.info("periodic gap filling: no gait period (%s); kinematic filling", str(exc).split(";")[0])
        return None


def _fill_periodic(pts: np.ndarray, fps: float, period: float | None, max_gap: int | None,
                   edges: str) -> tuple[np.ndarray, dict[str, str], float | None]:
    """``method="periodic"``: the kinematic fill, with the gaps of periodic markers from their Fourier series.

    Returns the filled points, the method used per marker name and the period (None if not found).
    """
    out = _fill_kinematic(pts, max_gap, edges)
    used = {name: "kinematic" for name in MARKER_NAMES}
    if period is None:
        period = _clip_period(out, fps)
    if period is None:
        return out, used, None
    n = pts.shape[0]
    order = PERIODIC_ORDER
    for m in KINEMATIC_ORDER:
        parent = KINEMATIC_PARENT.get(m)
        known = np.isfinite(pts[:, m]).all(axis=1)
        if parent is None or known.all() or (PERIODIC_TRUNK_KINEMATIC and parent == _ROOT):
            continue
        base = out[:, parent]                       # the parent, already filled
        ok = known & np.isfinite(base).all(axis=1)
        if ok.sum() < 2 * (2 * order + 2):
            continue
        t = np.flatnonzero(ok).astype(float)
        phase = np.sort(np.mod(t, period)) / period
        if max(np.diff(phase).max(initial=0.0), 1.0 - phase[-1] + phase[0]) > PERIODIC_MAX_HOLE:
            continue
        rel = pts[:, m] - base
        angle = np.unwrap(np.arctan2(rel[ok, 1], rel[ok, 0]))
        length = np.hypot(rel[ok, 0], rel[ok, 1])
        y = np.stack([angle, length], axis=1)
        t_mid, t_span = float(t.mean()), float(n)
        design = _fourier_design(t, period, order, t_mid, t_span)
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        r = y - design @ coef
        if np.sqrt(np.mean((r[:, 0] * length) ** 2 + r[:, 1] ** 2)) > PERIODIC_MAX_RESIDUAL_PX:
            continue
        col = out[:, m].copy()
        for a, b in runs(~known):
            if a == 0 or b == n or (max_gap is not None and b - a > max_gap) or not (ok[a - 1] and ok[b]):
                continue
            q = np.arange(a - 1, b + 1, dtype=float)
            fit = _fourier_design(q, period, order, t_mid, t_span) @ coef
            ends = np.array([[np.arctan2(rel[a - 1, 1], rel[a - 1, 0]), np.hypot(*rel[a - 1])],
                             [np.arctan2(rel[b, 1], rel[b, 0]), np.hypot(*rel[b])]])
            ends[:, 0] = fit[[0, -1], 0] + np.mod(ends[:, 0] - fit[[0, -1], 0] + np.pi, 2 * np.pi) - np.pi
            lo, hi = ends - fit[[0, -1]]                   # residuals at the two ends, joined by a line
            w = ((q[1:-1] - (a - 1)) / (b - a + 1))[:, None]
            ang, ln = (fit[1:-1] + lo + w * (hi - lo)).T
            col[a:b] = base[a:b] + np.stack([ln * np.cos(ang), ln * np.sin(ang)], axis=1)
        out[:, m] = col
        used[MARKER_NAMES[m]] = "periodic"
    return out, used, float(period)


def _linear_init(X: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Columns of X with the unknown entries interpolated linearly (held at the ends)."""
    out = X.copy()
    t = np.arange(X.shape[0])
    for c in range(X.shape[1]):
        k = known[:, c]
        if k.any() and not k.all():
            out[~k, c] = np.interp(t[~k], t[k], X[k, c])
    return out


def _complete(X: np.ndarray, known: np.ndarray, rank: int, iterations: int = LOWRANK_ITERATIONS) -> np.ndarray:
    """Rank-``rank`` completion of X (n, D) at the entries not ``known`` (all columns have samples)."""
    Y = _linear_init(X, known)
    miss = ~known
    prev = None
    for _ in range(iterations):
        mu = Y.mean(axis=0)
        C = Y - mu
        _, vecs = np.linalg.eigh(C.T @ C)              # principal axes, ascending
        V = vecs[:, -rank:]
        L = mu + (C @ V) @ V.T
        Y[miss] = L[miss]
        cur = Y[miss]
        if prev is not None and np.max(np.abs(cur - prev), initial=0.0) < 1e-3:
            break
        prev = cur
    # meet the known samples at both ends of every gap: add the interpolated residual
    resid = np.where(known, X - L, np.nan)
    Z = np.where(known, X, L + _linear_init(np.nan_to_num(resid), known))
    return Z


def _flank_mask(known: np.ndarray) -> np.ndarray:
    """Known samples flanking every gap (as many as the gap is long, on each side), shape (n, P)."""
    hide = np.zeros_like(known)
    for m in range(known.shape[1]):
        for a, b in runs(~known[:, m]):
            e = b - a
            hide[max(0, a - e):a, m] = True
            hide[b:b + e, m] = True
    hide &= known
    # keep at least four known samples of every marker
    for m in range(known.shape[1]):
        if (known[:, m] & ~hide[:, m]).sum() < 4:
            hide[:, m] = False
    return hide


def _candidates(pts: np.ndarray, ranks: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Every marker filled by each candidate: ``"spline"`` and ``"rank<r>"`` (NaN where not filled)."""
    n = pts.shape[0]
    out = {"spline": np.stack([_fill_marker(pts[:, m], None, "spline", "hold") for m in range(N_MARKERS)], axis=1)}
    X = pts.reshape(n, -1)
    known = np.isfinite(X)
    cols = known.any(axis=0)
    for r in ranks:
        if r >= min(n - 1, int(cols.sum()) - 1):
            break
        Y = X.copy()
        Y[:, cols] = _complete(X[:, cols], known[:, cols], r)
        Y = Y.reshape(pts.shape)
        Y[np.isnan(Y).any(axis=-1)] = np.nan
        out[f"rank{r}"] = Y
    return out


def _fill_auto(pts: np.ndarray, rank: int | None, per_marker: bool) -> tuple[np.ndarray, dict[str, str]]:
    """Low-rank (or spline) filling chosen by predicting the known samples beside every gap.

    The samples flanking each real gap are hidden too (so the test gaps sit at
    the same phases as the real occlusions, which recur every cycle) and each
    candidate fills them; the best candidate is used for the clip, or for
    each marker (``per_marker``). A fixed ``rank`` skips the choice.
    """
    known = np.isfinite(pts).all(axis=-1)
    if rank is not None:
        ranks = (int(rank),)
    else:
        ranks = LOWRANK_RANKS
    if known.any(axis=0).sum() < 4 or pts.shape[0] < 8:
        ranks = ()
    if rank is not None and ranks:
        filled = _candidates(pts, ranks)
        name = f"rank{rank}" if f"rank{rank}" in filled else "spline"
        return filled[name], {MARKER_NAMES[m]: name for m in range(N_MARKERS)}
    hide = _flank_mask(known)
    trial = np.where(hide[..., None], np.nan, pts)
    tests = _candidates(trial, ranks)
    err = {k: np.array([np.sum((v[hide[:, m], m] - pts[hide[:, m], m]) ** 2) for m in range(N_MARKERS)]) for k, v in tests.items()}
    names = list(err)
    table = np.stack([err[k] for k in names])                   # (candidates, P)
    table = np.where(np.isfinite(table), table, np.inf)
    if per_marker:
        # the spline unless a rank predicts clearly better (a low-rank model can also fail badly)
        spline = names.index("spline")
        scaled = table.copy()
        scaled[[i for i in range(len(names)) if i != spline]] /= AUTO_MARGIN
        pick = [names[int(np.argmin(scaled[:, m]))] if hide[:, m].any() else "spline" for m in range(N_MARKERS)]
    else:                                       # one rank for the whole clip
        ranked = [i for i, k in enumerate(names) if k.startswith("rank")] or [0]
        pick = [names[ranked[int(np.argmin(table[ranked].sum(axis=1)))]]] * N_MARKERS
    final = _candidates(pts, tuple(int(k[4:]) for k in sorted(set(pick)) if k.startswith("rank")) if any(
        k.startswith("rank") for k in pick) else ())
    final.setdefault("spline", _candidates(pts, ())["spline"])
    out = np.stack([final[pick[m]][:, m] for m in range(N_MARKERS)], axis=1)
    return out, {MARKER_NAMES[m]: pick[m] for m in range(N_MARKERS)}


def fill_gaps(traj: Trajectories, *, max_gap: int | None = None, method: str = "kinematic", edges: str = "hold",
              rank: int | None = None, period: float | None = None) -> Trajectories:
    """Interpolate the unknown (NaN) samples of every marker track.

    Parameters
    ----------
    traj : Trajectories
        Tracks with NaN where a marker was not seen.
    max_gap : int, optional
        Longest gap (frames) to fill; longer gaps stay NaN. None = no limit.
    method : {"kinematic", "periodic", "spline", "auto", "lowrank", "pchip", "linear"}
        Splines of each limb segment's angle and length (default), those
        replaced by a Fourier series over the gait cycle for periodic
        markers (see module docs), an
        interpolant through all known samples of each marker, low-rank
        completion across markers (``"spline"`` when fewer than 4 markers or
        8 frames have samples), or a per-marker choice between spline and
        low-rank by predicting the samples beside the gaps (see module docs). With fewer than 4 known samples ``"spline"`` and
        ``"pchip"`` use ``"linear"``.
    edges : {"hold", "linear", "leave"}
        Leading/trailing gaps: repeat the nearest sample, extrapolate
        linearly, or leave NaN. ``"lowrank"`` predicts them from the other
        markers unless ``edges="leave"``.
    rank : int, optional
        Rank of ``"lowrank"``/``"auto"``; None = chosen by predicting the
        known samples beside the gaps.
    period : float, optional
        Gait period in frames for ``"periodic"``; None = estimated from the
        clip (:func:`vision_motion.preprocess.estimate_period`).

    Returns
    -------
    Trajectories
        A new container: ``points`` filled, ``filled`` = previously-NaN samples
        that now have values (or'ed with the input's ``filled``), ``visible``
        and everything else unchanged. A marker never seen stays NaN.
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__, "Track a video with vision_motion.track_video first.")
    if max_gap is not None:
        max_gap = check_number(max_gap, "max_gap", low=1, integer=True)
    check_choice(method, "method", METHODS)
    check_choice(edges, "edges", EDGES)
    if rank is not None:
        rank = check_number(rank, "rank", low=1, high=2 * N_MARKERS - 1, integer=True)
    if period is not None:
        period = check_number(period, "period", low=2, low_inclusive=True)
    pts = np.array(traj.points, copy=True)
    used = None
    found_period = None
    if method in ("auto", "lowrank"):
        pts, used = _fill_auto(pts, rank, per_marker=method == "auto")
        if max_gap is not None or edges == "leave":
            for m in range(N_MARKERS):
                known = np.isfinite(traj.points[:, m]).all(axis=1)
                for a, b in runs(~known):
                    edge = a == 0 or b == traj.n_frames
                    if (max_gap is not None and b - a > max_gap) or (edge and edges == "leave"):
                        pts[a:b, m] = np.nan
        if edges == "linear":                            # the candidates hold the ends; extrapolate instead
            for m in range(N_MARKERS):
                if used[MARKER_NAMES[m]] == "spline":
                    pts[:, m] = np.where(np.isfinite(traj.points[:, m]), traj.points[:, m], np.nan)
                    pts[:, m] = _fill_marker(pts[:, m], max_gap, "spline", "linear")
    elif method == "kinematic":
        pts = _fill_kinematic(pts, max_gap, edges)
    elif method == "periodic":
        pts, used, found_period = _fill_periodic(pts, traj.fps, period, max_gap, edges)
    else:
        for m in range(N_MARKERS):
            pts[:, m] = _fill_marker(pts[:, m], max_gap, method, edges)
    was_nan = np.isnan(traj.points).any(axis=2)
    now_ok = np.isfinite(pts).all(axis=2)
    filled = np.asarray(traj.filled) | (was_nan & now_ok)
    meta = dict(traj.meta)
    meta["gap_filling"] = {"method": method, "max_gap": max_gap, "edges": edges, "filled_samples": int((was_nan & now_ok).sum())}
    if used is not None:
        meta["gap_filling"]["per_marker"] = used
    if method == "periodic":
        meta["gap_filling"]["period_frames"] = found_period
    return traj.replace(points=pts, filled=filled, meta=meta)


def gap_summary(traj: Trajectories) -> dict[str, dict[str, float | int]]:
    """Per-marker visibility statistics of a clip.

    Returns
    -------
    dict
        ``{marker name: {"fraction_visible": float in [0, 1], "longest_gap":
        frames (int), "gaps": number of runs of not-visible frames,
        "filled": number of filled samples}}`` in protocol order.
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__)
    out: dict[str, dict[str, float | int]] = {}
    for m, name in enumerate(MARKER_NAMES):
        hidden = runs(~traj.visible[:, m])
        lengths = hidden[:, 1] - hidden[:, 0]
        out[name] = {
            "fraction_visible": float(traj.visible[:, m].mean()) if traj.n_frames else 0.0,
            "longest_gap": int(lengths.max()) if lengths.size else 0,
            "gaps": int(lengths.size),
            "filled": int(traj.filled[:, m].sum()),
        }
    return out


__all__ = ["METHODS", "EDGES", "runs", "fill_gaps", "gap_summary"]
