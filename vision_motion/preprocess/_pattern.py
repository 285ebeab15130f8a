"""Normalising a clip into the 21-step cycle: the steadiest cycles, the walking sense, resampling, make_pattern."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_number, fail
from ..containers import N_STEPS, Pattern, Trajectories, step_phases
from ..markers import HIP, MARKER_INDEX, MIRROR_INDEX
from .. import periodic
from ..periodic import (DEFAULT_ORDER, FourierFit, cap_order, fit_fourier, fit_residual, fit_scale, fourier_basis, hip_centre,
                        refine_period, to_y_up)
from ._align import PhaseAlignment, align_phase

log = get_logger("vision_motion.preprocess")

RESIDUAL_WARNING: float = 0.05
"""Fourier residual (hip-head units) above which :func:`make_pattern` warns that the clip is not a steady gait."""

FILLED_WEIGHT: float = 0.2
"""Least-squares weight of an interpolated (not observed) sample in :func:`make_pattern`'s Fourier fit."""

CYCLE_SLACK: float = 0.005
"""Absolute slack (hip-head units, RMS residual) of the cycle choice, see :func:`select_cycles`."""

TRAVEL_MIN: float = 0.3
"""Least hip travel along the image x axis (hip-head units per cycle) for the
walking sense to be taken from the travel; below it the body cue decides."""


# ----------------------------------------------------------------------------- step 5: cycles


MAX_CYCLES: int = 8
"""Most whole cycles :func:`select_cycles` analyses (``"auto"``): beyond a few cycles a longer window averages
little more noise but is likelier to include a turn or a change of speed, and the choice costs time in
proportion to it (measured by ``scripts/bench_scaling.py``)."""

_SCREEN_REL: float = 1e-6
"""Relative error bound of the fast window scores of :func:`window_scores` (far above the measured ~1e-10)."""

_SCREEN_BATCH: int = 32
"""Windows whose sums are formed and solved together in :func:`window_scores` (bounds its memory)."""

_SCREEN_ABS: float = 1e-9
"""Absolute error bound of the fast window scores, relative to the window's mean square after the global fit."""


def window_scores(body: np.ndarray, period: float, order: int, starts: np.ndarray, lengths: np.ndarray,
                  weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Fourier-fit residuals of many windows at once, from running sums of the normal equations.

    Window ``i`` holds rows ``starts[i] .. starts[i] + lengths[i]`` (inclusive);
    its score approximates :func:`vision_motion.periodic.fit_residual` of those
    rows (the same design: the Fourier basis of the absolute frame and a drift
    column centred on the window). The sums of ``x x^T``, ``x y`` and ``y^2``
    over the design rows ``x`` are accumulated over chunks of the clip (a
    chunk holds the windows that start in it, so memory does not grow with the
    clip and the sums stay local); ``y`` is first reduced by one Fourier fit of
    the whole clip, which leaves every window's residual unchanged (that fit
    lies in each window's design space) and keeps the difference of sums
    accurate.

    Parameters
    ----------
    body : ndarray, shape (n, N_MARKERS, 2)
    period : float
    order : int
    starts, lengths : ndarray of int, shape (W,)
    weights : ndarray, shape (n, N_MARKERS), optional
        As :func:`vision_motion.periodic.fit_residual`.

    Returns
    -------
    score : ndarray, shape (W,)
        Approximate mean squared residual of every window.
    bound : ndarray, shape (W,)
        Bound of its error (:data:`_SCREEN_REL`, :data:`_SCREEN_ABS`).
    """
    n = body.shape[0]
    starts = np.asarray(starts, np.int64)
    lengths = np.asarray(lengths, np.int64)
    frames = np.arange(n, dtype=float)
    base = fit_fourier(body, period, order, frames=frames) if n >= 2 * order + 2 else None
    y = body - base.at_frames(frames) if base is not None else np.asarray(body, float)
    score = np.empty(starts.size)
    bound = np.empty(starts.size)
    if starts.size == 0:
        return score, bound
    l_max = int(lengths.max())
    chunk = max(64, l_max // 2)  # the windows starting in a chunk: the chunk and one longest window of rows
    p = 2 * order + 2
    iu, ju = np.triu_indices(p)
    for c0 in range(0, n, chunk):
        sel = np.nonzero((starts >= c0) & (starts < c0 + chunk))[0]
        if sel.size == 0:
            continue
        c1 = min(n, c0 + chunk + l_max + 1)  # rows c0 .. c1 - 1 cover every window starting in the chunk
        t = frames[c0:c1]
        origin = 0.5 * (t[0] + t[-1])
        x = np.concatenate([fourier_basis(t / period, order), (t - origin)[:, None]], axis=1)  # (R, p)
        yc = y[c0:c1]
        xx = x[:, iu] * x[:, ju]  # upper triangle of x x^T
        if weights is None:
            yf = yc.reshape(yc.shape[0], -1)
            feats = [xx, x[:, :, None] * yf[:, None, :], (yf * yf).sum(axis=1)]
        else:
            w = weights[c0:c1]
            feats = [w[:, :, None] * xx[:, None], (w[:, :, None] * x[:, None, :])[..., None] * yc[:, :, None, :],
                     (w * (yc * yc).sum(axis=2)).sum(axis=1), w.sum(axis=1)]
        cums = [np.cumsum(f, axis=0, out=f) for f in feats]  # in place: cums[i][t] sums rows 0..t
        for part in np.array_split(sel, -(-sel.size // _SCREEN_BATCH)):  # windows in batches: bounded memory
            a = starts[part] - c0 - 1  # sums over rows a + 1 .. b
            b = a + lengths[part] + 1
            at_start = a < 0  # the window starts at the chunk's first row: nothing to subtract

            def window_sum(c: np.ndarray) -> np.ndarray:
                before = c[np.maximum(a, 0)]
                before[at_start] = 0.0
                return c[b] - before

            upper, r, yy = (window_sum(cums[i]) for i in range(3))
            G = np.empty((*upper.shape[:-1], p, p))
            G[..., iu, ju] = upper
            G[..., ju, iu] = upper
            # the window's drift column is t - centre = (t - origin) - m * 1: move the sums to it
            m = 0.5 * (starts[part] + (starts[part] + lengths[part])) - origin
            m = m.reshape(-1, *([1] * (G.ndim - 3)))  # broadcast over the markers of a weighted fit
            corner = G[..., p - 1, p - 1] - 2.0 * m * G[..., 0, p - 1] + m * m * G[..., 0, 0]
            G[..., :, p - 1] -= m[..., None] * G[..., :, 0]
            G[..., p - 1, p - 1] = corner
            G[..., p - 1, : p - 1] = G[..., : p - 1, p - 1]
            r[..., p - 1, :] -= m[..., None] * r[..., 0, :]
            rows = (lengths[part] + 1).astype(float)
            if weights is None:
                coef = _spd_solve(G, r)
                ssr = yy - (r * coef).sum(axis=(1, 2))
                count = rows * y[0].size
            else:
                coef = _spd_solve(G + 1e-9 * np.eye(p), r)
                ssr = yy + ((np.matmul(G, coef) - 2.0 * r) * coef).sum(axis=(1, 2, 3))
                count = 2.0 * window_sum(cums[3])
            score[part] = ssr / count
            bound[part] = _SCREEN_REL * np.abs(score[part]) + _SCREEN_ABS * yy / count
    return score, bound


def _spd_solve(G: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Solve ``G X = R`` for a stack of small symmetric positive definite ``G`` (..., p, p), ``R`` (..., p, q).

    Gaussian elimination without pivoting (stable for such matrices),
    vectorised over the stack (held last, so every step works on long rows):
    one loop over the ``p`` columns instead of one LAPACK call per matrix,
    whose overhead dominates at this size.
    """
    lead, p, q = G.shape[:-2], G.shape[-1], R.shape[-1]
    A = np.moveaxis(G.reshape(-1, p, p), 0, -1).copy()  # (p, p, N)
    B = np.moveaxis(R.reshape(-1, p, q), 0, -1).copy()  # (p, q, N)
    for i in range(p - 1):
        f = A[i + 1 :, i] / A[i, i]  # (p - i - 1, N)
        A[i + 1 :, i + 1 :] -= f[:, None] * A[i, i + 1 :][None]
        B[i + 1 :] -= f[:, None] * B[i][None]
    X = np.empty_like(B)
    for i in range(p - 1, -1, -1):
        acc = B[i] - (A[i, i + 1 :][:, None] * X[i + 1 :]).sum(axis=0) if i < p - 1 else B[i]
        X[i] = acc / A[i, i]
    return np.moveaxis(X, -1, 0).reshape(*lead, p, q)


def _best_window(body: np.ndarray, period: float, order: int, weights: np.ndarray | None, starts: np.ndarray,
                 length: int, approx: np.ndarray, bound: np.ndarray) -> tuple[float, int]:
    """The exact ``min((score, start))`` over windows of ``length + 1`` rows, refitting only those that the screen cannot rule out."""
    ceiling = float(np.min(approx + bound))
    best = (np.inf, 0)
    for i in np.nonzero(approx - bound <= ceiling)[0]:
        s = int(starts[i])
        w = None if weights is None else weights[s : s + length + 1]
        score = fit_residual(body[s : s + length + 1], np.arange(s, s + length + 1, dtype=float), period, order, w)
        best = min(best, (score, s))
    return best


def select_cycles(body: np.ndarray, period: float, cycles: int | str = "auto", *, order: int = DEFAULT_ORDER,
                  tolerance: float = 1.25, slack: float = CYCLE_SLACK,
                  weights: np.ndarray | None = None, max_cycles: int | None = MAX_CYCLES) -> tuple[int, int, int]:
    """Choose the steadiest run of whole gait cycles.

    Every window of ``k`` whole cycles (start frames every ~1/8 cycle) is
    scored by the RMS residual of a Fourier fit with the clip's period: start-up
    steps, turns and uneven cycles fit badly. ``cycles="auto"`` takes the
    largest ``k`` (at most ``max_cycles``) whose best window scores at most
    ``tolerance * r + slack``,
    ``r`` being the best score of any window of at least ``min(2, K)`` cycles
    (``K`` whole cycles fit in the clip): more cycles average more noise, and
    the slack (hip-head units) keeps a slow drift -- a perspective camera's
    changing view -- from costing cycles, while start-up steps (residuals
    several times larger) are left out. An int takes exactly that many
    cycles; ``"all"`` takes every frame.

    The windows are scored together from running sums (:func:`window_scores`,
    time linear in the clip's length for a bounded ``max_cycles``); the
    windows that could be the best of their ``k`` within the error bound of
    those sums are refitted exactly, so the choice is that of scoring every
    window by :func:`vision_motion.periodic.fit_residual`.

    Parameters
    ----------
    body : ndarray, shape (n, N_MARKERS, 2)
        Hip-centred, scale-normalised points.
    period : float
        Period in frames.
    cycles : "auto", "all" or int
    order : int
        Harmonics of the scoring fit.
    tolerance, slack : float
        Acceptance of more cycles (relative, and absolute in hip-head units RMS).
    weights : ndarray, shape (n, N_MARKERS), optional
        Sample weights of the scoring fits (interpolated samples count less,
        so a badly filled gap at the clip's edge does not cost a cycle).
    max_cycles : int or None
        Most cycles ``"auto"`` considers (default :data:`MAX_CYCLES`; None = no
        bound). An int ``cycles`` is taken as asked.

    Returns
    -------
    first, last : int
        First and last frame used (inclusive).
    k : int
        Number of whole cycles in the window (``0`` for ``"all"`` when the
        clip is not a whole number of cycles; the window then spans the clip).
    """
    n = body.shape[0]
    n_whole = int(math.floor(n / period + 0.02))  # a clip of exactly k cycles has k * period frames
    if cycles == "all":
        return 0, n - 1, n_whole
    if max_cycles is not None:
        max_cycles = check_number(max_cycles, "max_cycles", low=1, integer=True, fix="Use a positive whole number of cycles or None.")
    if n_whole < 1:
        n_whole = 1
    if cycles == "auto":
        ks = list(range(n_whole if max_cycles is None else min(n_whole, max_cycles), 0, -1))
    else:
        k = check_number(cycles, "cycles", low=1, integer=True, fix="Use 'auto', 'all' or a positive whole number of cycles.")
        if k > n_whole:
            raise fail("cycles", f"at most {n_whole} whole cycles in this clip ({n} frames, period {period:.1f} frames)", k,
                       "Use cycles='auto' or fewer cycles.")
        ks = [k]
    step = max(1, int(round(period / 8)))
    lengths = {k: min(int(round(k * period)), n - 1) for k in ks}
    # every window: starts on the grid, and the window flush with the end of the clip
    starts = {k: np.append(np.arange(0, n - lengths[k], step), n - 1 - lengths[k]) for k in ks}
    all_starts = np.concatenate([starts[k] for k in ks])
    all_lengths = np.concatenate([np.full(starts[k].size, lengths[k]) for k in ks])
    approx, bound = window_scores(body, period, order, all_starts, all_lengths, weights)
    # per k: the best window's score as an interval [lo, hi] and its start, made exact only where a decision needs it
    lo: dict[int, float] = {}
    hi: dict[int, float] = {}
    best_start: dict[int, int] = {}
    exact: dict[int, bool] = {}
    screen: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    at = 0
    for k in ks:
        m = starts[k].size
        screen[k] = (approx[at : at + m], bound[at : at + m])
        at += m
        a, b = screen[k]
        maybe = np.nonzero(a - b <= float(np.min(a + b)))[0]
        if maybe.size == 1:
            i = int(maybe[0])
            lo[k], hi[k], best_start[k], exact[k] = max(0.0, float(a[i] - b[i])), float(a[i] + b[i]), int(starts[k][i]), False
        else:
            exact[k] = False
            lo[k] = -1.0  # refitted below

    def make_exact(k: int) -> None:
        if not exact[k]:
            score, s = _best_window(body, period, order, weights, starts[k], lengths[k], *screen[k])
            lo[k] = hi[k] = score
            best_start[k], exact[k] = s, True

    for k in ks:
        if lo[k] < 0:
            make_exact(k)
    floor_k = min(2, max(ks))
    floor_ks = [k for k in ks if k >= floor_k]

    def best_exact() -> float:
        ceiling = min(hi[k] for k in floor_ks)
        for k in floor_ks:
            if lo[k] <= ceiling:
                make_exact(k)
        return math.sqrt(min(lo[k] for k in floor_ks))

    margin = 1e-9
    for k in ks:  # descending
        lo_rms = math.sqrt(min(lo[kk] for kk in floor_ks))
        hi_rms = math.sqrt(min(hi[kk] for kk in floor_ks))
        if math.sqrt(hi[k]) < (tolerance * lo_rms + slack) * (1.0 - margin):
            accept = True
        elif math.sqrt(lo[k]) > (tolerance * hi_rms + slack) * (1.0 + margin):
            accept = False
        else:  # too close to call from the screen: decide on the exact scores
            best_rms = best_exact()
            make_exact(k)
            accept = math.sqrt(lo[k]) <= tolerance * best_rms + slack
        if accept:
            s = best_start[k]
            return s, s + min(int(round(k * period)), n - 1), k
    for k in ks:
        make_exact(k)
    k = min(ks, key=lambda kk: lo[kk])
    s = best_start[k]
    return s, s + int(round(k * period)), k


# ----------------------------------------------------------------------------- step 7: walking sense


def mirror(points: np.ndarray) -> np.ndarray:
    """Mirror point sets left-right: ``x -> -x`` and left/right markers swapped (:data:`MIRROR_INDEX`).

    Parameters
    ----------
    points : ndarray, shape (..., N_MARKERS, 2)

    Returns
    -------
    ndarray, same shape
    """
    out = np.array(points, float, copy=True)[..., list(MIRROR_INDEX), :]
    out[..., 0] *= -1.0
    return out


def _body_facing(cycle: np.ndarray) -> float:
    """Signed body cue over one cycle (> 0: facing +x): knees ahead of, elbows behind their limb line."""
    score = 0.0
    for side in ("left", "right"):
        for upper, mid, lower, sign in (("", "knee", "ankle", 1.0), ("shoulder", "elbow", "wrist", -1.0)):
            a = cycle[:, HIP] if not upper else cycle[:, MARKER_INDEX[f"{side}_{upper}"]]
            m = cycle[:, MARKER_INDEX[f"{side}_{mid}"]]
            b = cycle[:, MARKER_INDEX[f"{side}_{lower}"]]
            v, k = b - a, m - a
            cross = v[:, 0] * k[:, 1] - v[:, 1] * k[:, 0]  # > 0: m lies toward +x of the downward line a -> b
            score += sign * float(np.mean(cross))
    return score


def walking_sense(fit: FourierFit, hip_px: np.ndarray, scale_px: float, frames: np.ndarray) -> tuple[bool, str, float, float]:
    """Decide whether the subject walks toward -x in the image (to be mirrored).

    The hip's travel along the image x axis decides when it exceeds
    :data:`TRAVEL_MIN` hip-head units per cycle; otherwise (walking on the
    spot, or straight toward the camera) the body decides: knees bend forward
    (the knee lies ahead of the hip-ankle line), elbows backward.

    Parameters
    ----------
    fit : FourierFit
        Fit of the y-up, hip-centred, scale-normalised points.
    hip_px : ndarray, shape (n, 2)
        Hip track in y-up pixels for the fitted frames.
    scale_px : float
        Hip-head distance in pixels.
    frames : ndarray, shape (n,)
        Frame indices of ``hip_px``.

    Returns
    -------
    mirrored : bool
    source : {"travel", "body"}
    travel : float
        Hip travel along x in hip-head units per cycle (signed).
    body : float
        The body cue (signed, > 0 means facing +x).
    """
    slope = np.polyfit(np.asarray(frames, float), hip_px[:, 0], 1)[0]
    travel = float(slope * fit.period / scale_px)
    body = _body_facing(fit.at_phase(np.linspace(0.0, 1.0, 4 * N_STEPS, endpoint=False)))
    if abs(travel) >= TRAVEL_MIN:
        if np.sign(travel) != np.sign(body) and body != 0:
            log.warning("the subject travels toward %s x but the body faces the other way (walking backward?); "
                        "using the travel", "+" if travel > 0 else "-")
        return bool(travel < 0), "travel", travel, body
    return bool(body < 0), "body", travel, body


# ----------------------------------------------------------------------------- step 9: resampling


def resample(fit: FourierFit, start_phase: float) -> np.ndarray:
    """The periodic fit on the closed 21-step grid starting at ``start_phase``.

    Returns
    -------
    ndarray, shape (N_STEPS, N_MARKERS, 2)
        Row ``k`` at phase ``start_phase + k / (N_STEPS - 1)``; the last row
        equals the first. The hip row is zero.
    """
    out = fit.at_phase(float(start_phase) + step_phases())
    out[:, HIP, :] = 0.0
    out[-1] = out[0]
    return out

# ----------------------------------------------------------------------------- everything


@dataclass(frozen=True, eq=False)
class CycleFit:
    """A clip normalised up to the phase alignment (:func:`fit_cycle`, steps 1-7 of :func:`make_pattern`).

    Attributes
    ----------
    fit : FourierFit
        Periodic fit of the y-up, hip-centred, scale-normalised points over the
        chosen cycles, mirrored when the subject walks toward -x.
    fps : float
    n_frames : int
        Frames of the clip.
    first, last : int
        First and last frame used (inclusive).
    cycles_used : int
        Whole cycles in that window.
    scale_px : float
        Hip-head distance (px) at the window centre.
    scale_change : float
        Relative change of the hip-head distance over the window.
    mirrored : bool
    facing_source : {"travel", "body"}
    travel_per_cycle : float
        Hip travel along x (hip-head units per cycle, signed).
    body_facing : float
        The body cue of :func:`walking_sense`.
    """

    fit: FourierFit
    fps: float
    n_frames: int
    first: int
    last: int
    cycles_used: int
    scale_px: float
    scale_change: float
    mirrored: bool
    facing_source: str
    travel_per_cycle: float
    body_facing: float


def fit_cycle(traj: Trajectories, *, order: int = DEFAULT_ORDER, cycles: int | str = "auto",
              period_frames: float | None = None, max_cycles: int | None = MAX_CYCLES) -> CycleFit:
    """Steps 1-7 of :func:`make_pattern`: the clip's periodic fit, normalised and sense-corrected.

    Parameters
    ----------
    traj, order, cycles, max_cycles
        As :func:`make_pattern`.
    period_frames : float, optional
        Gait period (frames) of the whole clip, e.g. estimated once by the
        pipeline; None = :func:`vision_motion.periodic.estimate_period`. It is
        refined on the chosen cycles either way.

    Returns
    -------
    CycleFit
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__,
                   "Load tracks with vision_motion.load(path, 'trajectories') or track a video first.")
    order = check_number(order, "order", low=1, high=32, integer=True)
    if not (cycles in ("auto", "all") or isinstance(cycles, (int, np.integer)) and not isinstance(cycles, bool)):
        raise fail("cycles", "'auto', 'all' or a positive whole number", repr(cycles))
    pts = periodic.gap_free_points(traj)
    n, fps = pts.shape[0], traj.fps
    if period_frames is None:
        period0 = periodic.estimate_period(pts, fps)
    else:
        period0 = float(check_number(period_frames, "period_frames", low=2.0))
    if cap_order(order, period0) < order:
        log.warning("Fourier order %d lowered to %d: a cycle has only %.1f frames", order, cap_order(order, period0), period0)
        order = cap_order(order, period0)

    up = to_y_up(pts)
    centred, hip = hip_centre(up)
    frames_all = np.arange(n, dtype=float)
    scale, _, _ = fit_scale(centred, period0, order=order)
    body = centred / scale[:, None, None]
    seen = np.where(np.asarray(traj.visible), 1.0, FILLED_WEIGHT)
    weights_all = np.minimum(seen, seen[:, HIP : HIP + 1])  # a hidden hip spoils the whole hip-centred frame
    uniform = bool(np.all(weights_all == weights_all.flat[0]))
    first, last, k = select_cycles(body, period0, cycles, order=order, weights=None if uniform else weights_all,
                                   max_cycles=max_cycles)
    sel = slice(first, last + 1)
    frames = frames_all[sel]
    # refit on the chosen cycles: period, then scale and Fourier series
    period = refine_period(body[sel], period0, frames, order)
    scale_w, a, b = fit_scale(centred[sel], period, order=order, frames=frames)
    body_w = centred[sel] / scale_w[:, None, None]
    weights = weights_all[sel]
    order = cap_order(order, period, frames.size)
    fit = fit_fourier(body_w, period, order, frames=frames, weights=weights)
    mirrored, source, travel, body_cue = walking_sense(fit, hip[sel], a, frames)
    if mirrored:
        fit = fit.map_points(mirror)
    return CycleFit(fit, fps, n, int(first), int(last), int(k), a, float(b * (frames[-1] - frames[0]) / a),
                    mirrored, source, travel, body_cue)


def pattern_from_cycle(cf: CycleFit, alignment: PhaseAlignment) -> Pattern:
    """Step 9 of :func:`make_pattern`: the 21-step pattern of ``cf`` from the start phase of ``alignment``, with its meta."""
    fit = cf.fit
    period, first = fit.period, cf.first
    points = resample(fit, alignment.start_phase)
    start_frame = first + ((alignment.start_phase * period - first) % period)
    meta: dict[str, Any] = {
        "period_frames": period,
        "fps": cf.fps,
        "fourier_order": fit.order,
        "fourier_residual": fit.residual,
        "mirrored": cf.mirrored,
        "facing_source": cf.facing_source,
        "travel_per_cycle": cf.travel_per_cycle,
        "body_facing": cf.body_facing,
        "start_phase": alignment.start_phase,
        "start_frame": float(start_frame),
        "frames_used": [cf.first, cf.last],
        "cycles_used": cf.cycles_used,
        "n_frames": cf.n_frames,
        "scale_px": cf.scale_px,
        "scale_change": cf.scale_change,
        "alignment_cost": alignment.cost,
        "alignment_reference": alignment.reference_index,
        "alignment": alignment.method,
    }
    if fit.residual > RESIDUAL_WARNING:
        log.warning("the clip fits a periodic gait poorly (Fourier residual %.3f hip-head units > %.2f): the pattern "
                    "may be unreliable", fit.residual, RESIDUAL_WARNING)
    log.info("pattern: period %.2f frames (%.3f s), cycles %d (frames %d-%d), residual %.4f, mirrored %s (%s)",
             period, period / cf.fps, cf.cycles_used, cf.first, cf.last, fit.residual, cf.mirrored, cf.facing_source)
    return Pattern(points, label=None, params={}, meta=meta, period_s=period / cf.fps)


def make_pattern(traj: Trajectories, *, reference: Any = None, order: int = DEFAULT_ORDER, cycles: int | str = "auto",
                 period_frames: float | None = None, max_cycles: int | None = MAX_CYCLES) -> Pattern:
    """Normalise a clip's marker tracks into one 21-step gait cycle.

    :func:`fit_cycle` (y up, hip-centred, period, scale, steadiest cycles,
    Fourier fit, walking sense), :func:`align_phase`, then
    :func:`pattern_from_cycle` (resampling and meta).

    Parameters
    ----------
    traj : Trajectories
        Gap-free tracks in pixels (image y down), e.g. from
        ``vision-motion track`` or ``gaps.fill_gaps``.
    reference : Pattern, ndarray or list of Pattern, optional
        Cycle(s) that define phase 0; None = the built-in references
        (:func:`vision_motion.references.builtin_references`, the walker's
        styles); a model passes its prototypes. See :func:`align_phase`.
    order : int
        Harmonics of the Fourier fit (default :data:`DEFAULT_ORDER`).
    cycles : "auto", "all" or int
        Which frames are used, see :func:`select_cycles`.
    period_frames : float, optional
        Gait period of the clip in frames (e.g. estimated once by the
        pipeline); None = estimated here. Refined on the chosen cycles.
    max_cycles : int or None
        Most cycles ``cycles="auto"`` takes (default :data:`MAX_CYCLES`; None
        = no bound), see :func:`select_cycles`.

    Returns
    -------
    Pattern
        ``label=None``, ``params={}``, ``period_s``; ``meta`` holds ``period_frames``,
        ``fps``, ``fourier_order``, ``fourier_residual`` (RMS,
        hip-head units), ``mirrored``, ``facing_source``, ``travel_per_cycle``,
        ``start_phase`` (cycles from clip frame 0), ``start_frame`` (the first
        frame inside ``frames_used`` where the cycle starts), ``frames_used``
        ``[first, last]``, ``cycles_used``, ``scale_px``, ``scale_change``
        (relative change of the hip-head distance over the used frames),
        ``alignment_cost``, ``alignment_reference`` (index of the nearest
        reference), ``alignment`` (the method), ``symmetry_check`` (the
        record of :func:`vision_motion.symmetry.symmetry_check`: markers
        rebuilt by symmetry, asymmetry of the measured partners).

    Raises
    ------
    InputError
        Not a Trajectories, NaN left in the tracks, a clip too short for a
        period (< ``MIN_CYCLES`` cycles), bad ``order``/``cycles``.
    """
    cf = fit_cycle(traj, order=order, cycles=cycles, period_frames=period_frames, max_cycles=max_cycles)
    return with_symmetry_check(pattern_from_cycle(cf, align_phase(cf.fit, reference)), traj)


def with_symmetry_check(pattern: Pattern, traj: Trajectories) -> Pattern:
    """``pattern`` with ``meta["symmetry_check"]``: :func:`vision_motion.symmetry.symmetry_check` of the clip's tracks at
    the pattern's period (markers rebuilt by symmetry, asymmetry of the measured partners), for the model's confidence."""
    from ..symmetry import SYMMETRY_CHECK_KEY, symmetry_check

    return pattern.replace(meta={**pattern.meta, SYMMETRY_CHECK_KEY: symmetry_check(traj, pattern.meta["period_frames"])})
