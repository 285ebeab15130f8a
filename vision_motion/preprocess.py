"""From 2-D marker trajectories to the normalised 21-step gait cycle (paper section 5.1).

The paper's "real video sequences" were normalised by a second-order Fourier
fit, hip-centring, a scale factor linear in time fitted to the hip-head
distance, and resampling to 21 steps per cycle. This module makes each step a
pure function and adds what video clips also need: the gait period, the
walking sense, a reproducible start phase and the choice of the steadiest
cycles.

Order of operations in :func:`make_pattern` (each a public function):

1. image y-down pixels -> y-up (:func:`to_y_up`);
2. hip-centring in every frame (:func:`hip_centre`) -- translation is removed
   exactly, frame by frame, so it never enters a periodic fit;
3. gait period over the whole clip (:func:`estimate_period`): normalised
   autocorrelation (NSDF) of the whole hip-centred body divided by a line
   fitted to the hip-head distance; every marker is its own channel, left and
   right kept apart, so half a cycle -- one step, after which the legs have
   swapped -- is *anti*-correlated and the full cycle (left + right step) is
   found although the ankle-to-ankle distance repeats every step; parabolic
   sub-frame peak, then the period minimising a Fourier fit's residual;
4. scale normalisation (:func:`fit_scale`): ``a + b t`` fitted to the hip-head
   distance *jointly with* a Fourier series of that period, so the within-cycle
   bob and lean of the projected trunk cannot bias the linear trend; the points
   are divided by ``a + b t`` (mean hip-head distance 1 over a cycle, like
   :func:`vision_motion.walker.walker_pattern`, also when the subject
   approaches the camera);
5. choice of the steadiest whole cycles (:func:`select_cycles`), then the
   period, the scale line and (6) the Fourier series are refitted on them;
6. Fourier series of order ``order`` (:func:`fit_fourier`) fitted by
   (weighted) least squares to every normalised coordinate over the chosen
   frames, with a linear drift term that absorbs the slow change of viewpoint
   of a perspective camera (the pattern is the periodic part); interpolated
   samples weigh :data:`FILLED_WEIGHT`;
7. walking sense (:func:`walking_sense`, :func:`mirror`): a subject crossing
   the image right to left is mirrored (x -> -x, left and right markers
   swapped) so that every pattern walks toward +x;
8. phase alignment (:func:`align_phase`): the cycle starts at the phase whose
   21-step resampling is nearest to a family of reference cycles that start
   at the walker's phase 0 (:func:`default_references`; a model passes its
   prototypes);
9. resampling to the closed 21-step grid (:func:`resample`).

Translation and scale are thus removed before any periodic fit (per frame,
and by a line in time), and never forced into the Fourier series.

Why the default Fourier order is not the paper's 2: the positions of a
walking body contain higher harmonics (knee flexion, the limp's time warp
with its kink at phase 0, the goose-step). ``scripts/bench_patterns.py
--source direct-parallel --quick --orders`` measures the worst pattern error
against the generator (0.3 px tracking noise, views up to 45/25 degrees):

=====  =====  =====  =====  ==========  ========
order  walk   run    limp   march 0.5   march 1
=====  =====  =====  =====  ==========  ========
2      0.010  0.011  0.025  0.012       0.031
3      0.002  0.004  0.013  0.003       0.009
4      0.001  0.002  0.008  0.002       0.003
6      0.001  0.002  0.004  0.001       0.001
8      0.001  0.002  0.002  0.002       0.001
=====  =====  =====  =====  ==========  ========

(RMS, hip-head units; the noise residual is the same for every order from
4 on). Order 2 misses the 0.02 target for the limp and the goose-step; the
default :data:`DEFAULT_ORDER` = 6 keeps the worst style below 0.004, leaving
the error budget to the perspective camera (about 0.018 at 25 degrees
elevation), and needs only 14 samples per coordinate. A clip whose cycle has
fewer than ``2 order + 1`` frames gets the highest order it can carry.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._log import get_logger
from ._validation import check_array, check_number, fail
from .containers import N_STEPS, Pattern, Trajectories, step_phases
from .markers import HEAD, HIP, MARKER_INDEX, MARKER_NAMES, MIRROR_INDEX, N_MARKERS

__all__ = [
    "DEFAULT_ORDER",
    "MIN_CYCLES",
    "FourierFit",
    "PhaseAlignment",
    "default_references",
    "to_y_up",
    "hip_centre",
    "fit_scale",
    "estimate_period",
    "select_cycles",
    "fit_fourier",
    "walking_sense",
    "mirror",
    "align_phase",
    "resample",
    "make_pattern",
]

log = get_logger(__name__)

DEFAULT_ORDER: int = 6
"""Default number of harmonics of the Fourier fit (measured, see the module docstring)."""

MIN_CYCLES: float = 1.5
"""Shortest clip, in gait cycles, from which a period can be estimated. Below this the
autocorrelation at the period rests on a fraction of a cycle and smooth motion
correlates by chance (a half-cycle clip "found" a 0.43 s period at 1.2)."""

MIN_CORRELATION: float = 0.3
"""Least normalised autocorrelation of the body at the period for a clip to count as a repeating gait."""

MIN_WINDOW_CORRELATION: float = 0.6
"""Least correlation of a period found in a part of a clip only (see :func:`estimate_period`)."""

RESIDUAL_WARNING: float = 0.05
"""Fourier residual (hip-head units) above which :func:`make_pattern` warns that the clip is not a steady gait."""

PERIOD_RANGE_S: tuple[float, float] = (0.4, 3.0)
"""Gait periods searched, in seconds: a sprinter's stride (left + right step) lasts about
0.4-0.45 s, very slow walking about 3 s."""

N_PHASE_CANDIDATES: int = 120
"""Start phases tried by :func:`align_phase` before the sub-step refinement."""

FILLED_WEIGHT: float = 0.2
"""Least-squares weight of an interpolated (not observed) sample in :func:`make_pattern`'s Fourier fit."""

CYCLE_SLACK: float = 0.005
"""Absolute slack (hip-head units, RMS residual) of the cycle choice, see :func:`select_cycles`."""

TRAVEL_MIN: float = 0.3
"""Least hip travel along the image x axis (hip-head units per cycle) for the
walking sense to be taken from the travel; below it the body cue decides."""

_FILL_FIX = ("Fill the gaps first with vision_motion.gaps.fill_gaps(traj), or run 'vision-motion track' "
             "without --no-fill.")


# ----------------------------------------------------------------------------- small helpers


def _points(points: Any, param: str = "points") -> np.ndarray:
    """Points of a Trajectories or an (n, N_MARKERS, 2) array, checked, no NaN."""
    if isinstance(points, Trajectories):
        points = points.points
        param = f"{param}.points" if param != "points" else "traj.points"
    arr = check_array(points, param, (None, N_MARKERS, 2), allow_nan=True)
    if np.isnan(arr).any():
        bad = np.isnan(arr).any(axis=2)
        names = [f"{MARKER_NAMES[j]} ({int(bad[:, j].sum())} frames)" for j in range(N_MARKERS) if bad[:, j].any()]
        raise fail(param, "no NaN values (unfilled gaps)", f"NaN in {', '.join(names)}", _FILL_FIX)
    return arr


def _basis(phase: np.ndarray, order: int) -> np.ndarray:
    """Real Fourier basis ``[1, cos 2pi k p, sin 2pi k p]_{k=1..order}``, shape (len(phase), 2 order + 1)."""
    phase = np.asarray(phase, float)
    k = np.arange(1, order + 1)
    ang = 2.0 * np.pi * phase[:, None] * k[None, :]
    return np.concatenate([np.ones((phase.size, 1)), np.cos(ang), np.sin(ang)], axis=1)


def _cap_order(order: int, period: float, n_samples: int | None = None, extra: int = 2) -> int:
    """Highest usable order: what a cycle of ``period`` frames carries, and what ``n_samples`` can determine."""
    cap = max(1, int((period - 1) // 2))
    if n_samples is not None:
        cap = min(cap, max(1, (n_samples - extra - 1) // 2))
    return min(order, cap)


# ----------------------------------------------------------------------------- steps 1-3: coordinates


def to_y_up(points: np.ndarray) -> np.ndarray:
    """Image coordinates (y down) -> y up: ``(x, y) -> (x, -y)``.

    Parameters
    ----------
    points : ndarray, shape (..., 2)

    Returns
    -------
    ndarray, shape (..., 2)
    """
    out = np.array(points, float, copy=True)
    out[..., 1] *= -1.0
    return out


def hip_centre(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Put the hip at the origin in every frame.

    Parameters
    ----------
    points : ndarray, shape (n, N_MARKERS, 2)

    Returns
    -------
    centred : ndarray, shape (n, N_MARKERS, 2)
        ``points - hip``; the hip row is exactly zero.
    hip : ndarray, shape (n, 2)
        The removed hip track (the subject's translation).
    """
    pts = np.asarray(points, float)
    hip = pts[:, HIP, :].copy()
    return pts - hip[:, None, :], hip


def fit_scale(centred: np.ndarray, period: float | None = None, *, order: int = DEFAULT_ORDER,
              frames: np.ndarray | None = None) -> tuple[np.ndarray, float, float]:
    """Linear-in-time scale from the hip-head distance (paper: "a linear function in time").

    ``d(t) = a + b (t - t_c) [+ Fourier series of period ``period``]`` is fitted
    by least squares to the hip-head distance ``d(t)`` of the hip-centred
    points; the periodic part (within-cycle bob and lean of the trunk) is
    fitted jointly so that it does not leak into the trend, and then dropped.

    Parameters
    ----------
    centred : ndarray, shape (n, N_MARKERS, 2)
        Hip-centred points (any unit).
    period : float, optional
        Gait period in frames; without it only the line is fitted.
    order : int
        Harmonics of the jointly fitted periodic part.
    frames : ndarray, shape (n,), optional
        Frame index of each row (default ``0..n-1``).

    Returns
    -------
    scale : ndarray, shape (n,)
        ``a + b (t - t_c)`` at every row, in the unit of ``centred``.
    a : float
        Scale at the centre frame ``t_c`` of the rows.
    b : float
        Change of scale per frame.
    """
    d = np.linalg.norm(np.asarray(centred, float)[:, HEAD, :], axis=1)
    t = np.arange(d.size, dtype=float) if frames is None else np.asarray(frames, float)
    tc = 0.5 * (t[0] + t[-1])
    cols = [np.ones_like(t), t - tc]
    if period is not None and order > 0 and t[-1] - t[0] >= period:
        cols.extend(_basis(t / period, _cap_order(order, period, t.size))[:, 1:].T)
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), d, rcond=None)
    a, b = float(coef[0]), float(coef[1])
    scale = a + b * (t - tc)
    if a <= 0 or np.any(scale <= 0.05 * a):
        raise fail("traj", "a hip-head distance that stays positive over the clip", f"a fitted scale from {scale.min():.3g} to {scale.max():.3g} px",
                   "Check that the head and hip markers are tracked (head and hip must not coincide).")
    return scale, a, b


def _normalised_body(points_px: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """y-up, hip-centred points divided by the (line-only) scale; also the hip and the scale."""
    up = to_y_up(points_px)
    centred, hip = hip_centre(up)
    scale, _, _ = fit_scale(centred, None)
    return centred / scale[:, None, None], hip, scale


# ----------------------------------------------------------------------------- step 4: period


def _nsdf(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Normalised square difference function r(L) = 2 sum x_t x_{t+L} / sum(|x_t|^2 + |x_{t+L}|^2), L = 0..max_lag."""
    n = x.shape[0]
    size = 1 << int(math.ceil(math.log2(2 * n)))
    f = np.fft.rfft(x, size, axis=0)
    acf = np.fft.irfft((f * f.conj()), size, axis=0)[: max_lag + 1].sum(axis=1)
    sq = (x * x).sum(axis=1)
    cs = np.concatenate([[0.0], np.cumsum(sq)])
    lags = np.arange(max_lag + 1)
    head = cs[n - lags]  # sum_{t < n-L} |x_t|^2
    tail = cs[n] - cs[lags]  # sum_{t >= L} |x_t|^2
    den = head + tail
    return np.where(den > 0, 2.0 * acf / np.where(den > 0, den, 1.0), 0.0)


def _detrend(x: np.ndarray) -> np.ndarray:
    t = np.arange(x.shape[0], dtype=float)
    design = np.stack([np.ones_like(t), t - t.mean()], axis=1)
    coef, *_ = np.linalg.lstsq(design, x, rcond=None)
    return x - design @ coef


def _period_signal(points_px: np.ndarray) -> np.ndarray:
    """The body signal whose autocorrelation gives the period, shape (n, 2 (N_MARKERS - 1)), not detrended."""
    body, _, _ = _normalised_body(points_px)
    keep = [j for j in range(N_MARKERS) if j != HIP]
    return body[:, keep, :].reshape(body.shape[0], -1)


def _nsdf_peak(x: np.ndarray, lo: int, hi: int) -> tuple[float | None, float]:
    """First high NSDF peak in lags lo..hi of the detrended signal: (sub-frame lag or None, its correlation)."""
    r = _nsdf(_detrend(x), hi + 1)
    lags = np.arange(lo, hi + 1)
    peaks = lags[(r[lags] >= r[lags - 1]) & (r[lags] > r[lags + 1])]
    if peaks.size == 0 or r[peaks].max() < MIN_CORRELATION:
        return None, float(r[peaks].max()) if peaks.size else float(r[lags].max())
    top = r[peaks].max()
    lag = int(peaks[r[peaks] >= 0.9 * top][0])
    y0, y1, y2 = r[lag - 1], r[lag], r[lag + 1]
    den = y0 - 2 * y1 + y2
    return lag + (0.5 * (y0 - y2) / den if den < 0 else 0.0), float(y1)


def _windowed_peak(x: np.ndarray, lo: int, hi_max: int) -> tuple[float | None, float, tuple[int, int]]:
    """Best NSDF peak over windows of 1/2, 1/3 and 1/4 of the clip (walking in part of a clip only).

    A window counts only if its peak correlation reaches :data:`MIN_WINDOW_CORRELATION`
    and the window holds at least two cycles of the period it found.
    """
    n = x.shape[0]
    best: tuple[float | None, float, tuple[int, int]] = (None, -np.inf, (0, n - 1))
    for parts in (2, 3, 4):
        w = n // parts
        hi = min(hi_max, int(math.floor(w / MIN_CYCLES)))
        if hi < lo + 2:
            break
        for s in range(0, n - w + 1, max(1, w // 4)):
            lag, r = _nsdf_peak(x[s : s + w], lo, hi)
            if lag is not None and r >= MIN_WINDOW_CORRELATION and w >= 2 * lag and r > best[1]:
                best = (lag, r, (s, s + w - 1))
    return best


def _too_short(n: int, fps: float, detail: str) -> Exception:
    shortest = MIN_CYCLES * PERIOD_RANGE_S[0]
    return fail("traj", f"a clip of at least {MIN_CYCLES:g} gait cycles", f"{n} frames ({n / fps:.2f} s at {fps:g} fps); {detail}",
                f"Record at least 2 full gait cycles (a walking cycle lasts about 1 s; the shortest clip accepted is "
                f"{shortest:.2f} s for the fastest gait).")


def estimate_period(points: Any, fps: float | None = None, *, refine: bool = True) -> float:
    """Gait period in frames (sub-frame) from the whole clip.

    The normalised autocorrelation (NSDF) of the whole hip-centred,
    scale-normalised body is computed for lags up to ``n / MIN_CYCLES``; left
    and right markers are separate channels, so a lag of one step (half a
    cycle, where the two legs have swapped) is anti-correlated and the first
    high peak is the full gait cycle (left + right step) even though the
    ankle-to-ankle distance repeats every step. The peak is refined by a
    parabola through its three samples, then (``refine=True``) by the period
    that minimises the residual of a least-squares Fourier fit over the clip.
    When a long clip shows no cycle as a whole (start, walk, stop), the best
    peak of windows of 1/2, 1/3 and 1/4 of the clip is used instead (it must
    reach :data:`MIN_WINDOW_CORRELATION`).

    Parameters
    ----------
    points : Trajectories or ndarray, shape (n, N_MARKERS, 2)
        Gap-free marker tracks in pixels (image y down).
    fps : float, optional
        Frames per second (taken from a Trajectories when omitted); sets the
        searched range :data:`PERIOD_RANGE_S`.
    refine : bool
        Polish the parabolic estimate with the Fourier-fit residual.

    Returns
    -------
    float
        Period in frames.

    Raises
    ------
    InputError
        Shape, NaN, a clip shorter than ``MIN_CYCLES`` cycles or without a
        repeating motion.
    """
    if fps is None:
        if not isinstance(points, Trajectories):
            raise fail("fps", "the frame rate of the clip", None, "Pass fps=... or a Trajectories.")
        fps = points.fps
    fps = check_number(fps, "fps", low=0, low_inclusive=False)
    pts = _points(points)
    n = pts.shape[0]
    lo = max(2, int(math.floor(PERIOD_RANGE_S[0] * fps)))
    hi = min(int(math.floor(n / MIN_CYCLES)), int(math.ceil(PERIOD_RANGE_S[1] * fps)))
    if hi < lo + 2:
        raise _too_short(n, fps, f"periods of {lo}..{int(PERIOD_RANGE_S[1] * fps)} frames cannot be measured")
    x = _period_signal(pts)
    if not np.any(_detrend(x).std(axis=0) > 1e-6):  # hip-head units
        raise fail("traj", "a moving subject", "markers that do not move relative to the hip", "Check the tracks.")
    period, r_best = _nsdf_peak(x, lo, hi)
    window = (0, n - 1)
    full_range = hi >= int(math.ceil(PERIOD_RANGE_S[1] * fps))
    if period is None and full_range:  # a long clip where the gait fills only a part (start, walk, stop)
        period, r_win, window = _windowed_peak(x, lo, int(math.ceil(PERIOD_RANGE_S[1] * fps)))
        if period is not None:
            log.info("period: no cycle over the whole clip; found one in frames %d-%d (r=%.2f)", *window, r_win)
    if period is None:
        if hi < int(math.ceil(PERIOD_RANGE_S[1] * fps)):  # the clip length limited the search
            raise _too_short(n, fps, f"no repeating cycle of up to {hi} frames ({hi / fps:.2f} s) found; the gait cycle "
                                     f"may be longer")
        raise fail("traj", f"a repeating gait cycle of {lo}..{hi} frames ({lo / fps:.2f}..{hi / fps:.2f} s)",
                   f"none in {n} frames ({n / fps:.2f} s at {fps:g} fps; best correlation {r_best:.2f} < {MIN_CORRELATION:g})",
                   "Check the tracks for lost or swapped markers (vision-motion track --json), or record at least "
                   "2 full gait cycles.")
    log.debug("period: NSDF peak %.3f frames", period)
    if refine:
        body, _, _ = _normalised_body(pts)
        sel = slice(window[0], window[1] + 1)
        period = _refine_period(body[sel], period, np.arange(n, dtype=float)[sel])
    if n < MIN_CYCLES * period:
        raise _too_short(n, fps, f"the estimated period is {period:.1f} frames ({period / fps:.2f} s)")
    return float(period)


def _fit_residual(body: np.ndarray, frames: np.ndarray, period: float, order: int,
                  weights: np.ndarray | None = None) -> float:
    """Mean squared residual of a Fourier (+ drift) fit; with ``weights`` (n, N_MARKERS) weighted fit and mean."""
    design = np.concatenate([_basis(frames / period, order), (frames - frames.mean())[:, None]], axis=1)
    if weights is None:
        y = body.reshape(body.shape[0], -1)
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        return float(np.mean((y - design @ coef) ** 2))
    gram = np.einsum("tk,tj,tl->jkl", design, weights, design)
    rhs = np.einsum("tk,tj,tjd->jkd", design, weights, body)
    coef = np.linalg.solve(gram + 1e-9 * np.eye(design.shape[1]), rhs)  # (P, K, 2)
    resid = body - np.einsum("tk,jkd->tjd", design, coef)
    return float((weights[:, :, None] * resid**2).sum() / (2.0 * weights.sum()))


def _refine_period(body: np.ndarray, period: float, frames: np.ndarray, order: int = DEFAULT_ORDER) -> float:
    """Period (frames) minimising the Fourier-fit residual within +-1.5 % (or +-1 frame) of ``period``."""
    from scipy.optimize import minimize_scalar

    span = frames[-1] - frames[0]
    if span < 1.5 * period:  # one cycle cannot tell its own length from its shape
        return period
    order = _cap_order(order, period, frames.size)
    half = max(1.0, 0.015 * period)
    res = minimize_scalar(lambda p: _fit_residual(body, frames, p, order), bounds=(period - half, period + half),
                          method="bounded", options={"xatol": 1e-3})
    return float(res.x)


# ----------------------------------------------------------------------------- step 5: cycles


def select_cycles(body: np.ndarray, period: float, cycles: int | str = "auto", *, order: int = DEFAULT_ORDER,
                  tolerance: float = 1.25, slack: float = CYCLE_SLACK,
                  weights: np.ndarray | None = None) -> tuple[int, int, int]:
    """Choose the steadiest run of whole gait cycles.

    Every window of ``k`` whole cycles (start frames every ~1/8 cycle) is
    scored by the RMS residual of a Fourier fit with the clip's period: start-up
    steps, turns and uneven cycles fit badly. ``cycles="auto"`` takes the
    largest ``k`` whose best window scores at most ``tolerance * r + slack``,
    ``r`` being the best score of any window of at least ``min(2, K)`` cycles
    (``K`` whole cycles fit in the clip): more cycles average more noise, and
    the slack (hip-head units) keeps a slow drift -- a perspective camera's
    changing view -- from costing cycles, while start-up steps (residuals
    several times larger) are left out. An int takes exactly that many
    cycles; ``"all"`` takes every frame.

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
    if n_whole < 1:
        n_whole = 1
    if cycles == "auto":
        ks = list(range(n_whole, 0, -1))
    else:
        k = check_number(cycles, "cycles", low=1, integer=True, fix="Use 'auto', 'all' or a positive whole number of cycles.")
        if k > n_whole:
            raise fail("cycles", f"at most {n_whole} whole cycles in this clip ({n} frames, period {period:.1f} frames)", k,
                       "Use cycles='auto' or fewer cycles.")
        ks = [k]
    step = max(1, int(round(period / 8)))
    scores: dict[int, tuple[float, int]] = {}
    for k in ks:
        length = int(round(k * period))
        length = min(length, n - 1)
        best = (np.inf, 0)
        for s in range(0, n - length, step) if n - length > 0 else [0]:
            frames = np.arange(s, s + length + 1, dtype=float)
            w = None if weights is None else weights[s : s + length + 1]
            score = _fit_residual(body[s : s + length + 1], frames, period, order, w)
            best = min(best, (score, s))
        # also try the window flush with the end of the clip
        s = n - 1 - length
        score = _fit_residual(body[s:], np.arange(s, n, dtype=float), period, order, None if weights is None else weights[s:])
        scores[k] = min(best, (score, s))
    floor_k = min(2, max(ks))
    best_rms = math.sqrt(min(v[0] for k, v in scores.items() if k >= floor_k))
    for k in ks:  # descending
        if math.sqrt(scores[k][0]) <= tolerance * best_rms + slack:
            s = scores[k][1]
            return s, s + min(int(round(k * period)), n - 1), k
    k = min(scores, key=lambda kk: scores[kk][0])
    s = scores[k][1]
    return s, s + int(round(k * period)), k


# ----------------------------------------------------------------------------- step 6: Fourier fit


@dataclass(frozen=True, eq=False)
class FourierFit:
    """A least-squares Fourier series fitted to every coordinate of a clip.

    ``x(t) = sum_k coef[k] * basis_k(t / period) + drift * (t - t_ref)``; the
    pattern is the periodic part (``drift`` dropped, i.e. the posture at the
    window centre ``t_ref``).

    Attributes
    ----------
    coef : ndarray, shape (2 order + 1, N_MARKERS, 2)
        Constant, cosine (k = 1..order) and sine (k = 1..order) coefficients.
    drift : ndarray, shape (N_MARKERS, 2)
        Linear drift per frame (zero when fitted with ``drift=False``).
    period : float
        Period in frames; phase ``t / period`` counts from frame 0 of the clip.
    order : int
    t_ref : float
        Frame at which the drift is zero (centre of the fitted frames).
    residual : float
        RMS difference between the data and the fit over the fitted frames and
        all coordinates except the hip's (units of the data).
    """

    coef: np.ndarray
    drift: np.ndarray
    period: float
    order: int
    t_ref: float
    residual: float

    def at_phase(self, phase: Any) -> np.ndarray:
        """Periodic part at phases (cycles, counted from clip frame 0), shape (len(phase), N_MARKERS, 2)."""
        phase = np.atleast_1d(np.asarray(phase, float))
        return np.tensordot(_basis(phase.ravel(), self.order), self.coef, axes=(1, 0)).reshape(*phase.shape, N_MARKERS, 2)

    def at_frames(self, frames: Any) -> np.ndarray:
        """Full fit (periodic part + drift) at frame times, shape (len(frames), N_MARKERS, 2)."""
        frames = np.atleast_1d(np.asarray(frames, float))
        return self.at_phase(frames / self.period) + (frames - self.t_ref)[:, None, None] * self.drift

    def map_points(self, func: Callable[[np.ndarray], np.ndarray]) -> FourierFit:
        """Apply a linear map of point sets (e.g. :func:`mirror`) to the coefficients."""
        return FourierFit(func(self.coef), func(self.drift[None])[0], self.period, self.order, self.t_ref, self.residual)


def fit_fourier(points: np.ndarray, period: float, order: int = DEFAULT_ORDER, *, frames: np.ndarray | None = None,
                drift: bool = True, weights: np.ndarray | None = None) -> FourierFit:
    """Fit a Fourier series of ``order`` harmonics and the given period to every coordinate.

    Parameters
    ----------
    points : ndarray, shape (n, N_MARKERS, 2)
        Hip-centred, scale-normalised points (no NaN).
    period : float
        Period in frames (> 0).
    order : int
        Number of harmonics (>= 1); ``2 order + 1`` (+1 drift) parameters per
        coordinate, so at least that many frames are needed.
    frames : ndarray, shape (n,), optional
        Frame index of each row (default ``0..n-1``); the phase is ``frames / period``.
    drift : bool
        Also fit a linear drift per coordinate (absorbs slow viewpoint change).
    weights : ndarray, shape (n, N_MARKERS), optional
        Least-squares weight of every sample (> 0), e.g. 1 where a marker was
        seen and :data:`FILLED_WEIGHT` where its gap was interpolated, so the
        fit follows the observations and the interpolation only bridges
        phases never observed. Default: all 1 (ordinary least squares).

    Returns
    -------
    FourierFit
        ``residual`` is the (weighted) RMS over all markers but the hip.
    """
    pts = check_array(points, "points", (None, N_MARKERS, 2))
    period = check_number(period, "period", low=0, low_inclusive=False)
    order = check_number(order, "order", low=1, high=32, integer=True)
    n = pts.shape[0]
    t = np.arange(n, dtype=float) if frames is None else check_array(frames, "frames", (n,))
    n_par = 2 * order + 1 + int(drift)
    if n < n_par:
        raise fail("order", f"at most {(n - 1 - int(drift)) // 2} harmonics for {n} frames", order, "Use a lower order or a longer clip.")
    t_ref = 0.5 * (t[0] + t[-1])
    design = _basis(t / period, order)
    if drift:
        design = np.concatenate([design, (t - t_ref)[:, None]], axis=1)
    if weights is None:
        w = np.ones((n, N_MARKERS))
        coef, *_ = np.linalg.lstsq(design, pts.reshape(n, -1), rcond=None)
        coef = coef.reshape(n_par, N_MARKERS, 2)
    else:
        w = check_array(weights, "weights", (n, N_MARKERS))
        if np.any(w <= 0):
            raise fail("weights", "positive weights", f"{int((w <= 0).sum())} weights <= 0", "Give hidden samples a small positive weight.")
        gram = np.einsum("tk,tj,tl->jkl", design, w, design)  # (P, K, K)
        rhs = np.einsum("tk,tj,tjd->jkd", design, w, pts)  # (P, K, 2)
        coef = np.linalg.solve(gram, rhs).transpose(1, 0, 2)  # (K, P, 2)
    resid = pts - np.tensordot(design, coef, axes=(1, 0))
    keep = [j for j in range(N_MARKERS) if j != HIP]
    wk = w[:, keep, None]
    rms = float(np.sqrt((wk * resid[:, keep, :] ** 2).sum() / (2.0 * wk.sum())))
    d = coef[2 * order + 1] if drift else np.zeros((N_MARKERS, 2))
    return FourierFit(coef[: 2 * order + 1], d, float(period), int(order), float(t_ref), rms)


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


# ----------------------------------------------------------------------------- step 8: phase alignment


@dataclass(frozen=True)
class PhaseAlignment:
    """Result of :func:`align_phase`.

    Attributes
    ----------
    start_phase : float
        Phase in [0, 1) (cycles from clip frame 0) where the pattern starts.
    cost : float
        Cost of the chosen start against the nearest reference (squared
        distance in hip-head units^2, or the correspondence cost of eq. 12).
    reference_index : int
        Which of the references was nearest.
    method : str
        ``"l2"`` or ``"correspondence"``.
    """

    start_phase: float
    cost: float
    reference_index: int
    method: str


DEFAULT_REFERENCE_MARCH: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
"""March degrees of the default reference family (besides walk, run and limp)."""

DEFAULT_REFERENCE_AZIMUTHS: tuple[float, ...] = (-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0)
"""Camera azimuths (degrees) of the default reference family."""

DEFAULT_REFERENCE_ELEVATIONS: tuple[float, ...] = (-25.0, -12.5, 0.0, 12.5, 25.0)
"""Camera elevations (degrees) of the default reference family."""


@functools.lru_cache(maxsize=1)
def default_references() -> np.ndarray:
    """The default reference family of the phase alignment, shape (R, N_STEPS, N_MARKERS, 2).

    ``walker_pattern(style, march_degree=m, azimuth=a, elevation=e)`` of the
    canonical walker for ``"walk"``, ``"run"``, ``"limp"`` and ``"march"`` at
    every degree of :data:`DEFAULT_REFERENCE_MARCH`, each seen from every
    azimuth of :data:`DEFAULT_REFERENCE_AZIMUTHS` and elevation of
    :data:`DEFAULT_REFERENCE_ELEVATIONS`. Every member starts at the walker's
    phase 0 (left heel strike), so a clip of any of these styles (march
    degrees and views in between included) is aligned to the phase
    ``walker_pattern`` uses. Computed once (body joints projected like
    ``walker_pattern`` does; a test checks the equality).
    """
    from .camera import parallel_project
    from .walker import body_joints

    styles = [("walk", 0.0), ("run", 0.0), ("limp", 0.0)] + [("march", m) for m in DEFAULT_REFERENCE_MARCH]
    out = []
    for style, m in styles:
        joints = body_joints(style, step_phases(), march_degree=m)
        for el in DEFAULT_REFERENCE_ELEVATIONS:
            for az in DEFAULT_REFERENCE_AZIMUTHS:
                pts = parallel_project(joints, azimuth=az, elevation=el)
                pts = pts - pts[:, HIP : HIP + 1]
                out.append(pts / np.linalg.norm(pts[:, HEAD], axis=-1).mean())
    arr = np.stack(out)
    arr.setflags(write=False)
    return arr


def _references(reference: Any) -> np.ndarray:
    """Reference cycles as (R, N_STEPS, N_MARKERS, 2) from None, a Pattern, an array or a list of Patterns."""
    if reference is None:
        return default_references()
    if isinstance(reference, Pattern):
        reference = reference.points[None]
    elif isinstance(reference, (list, tuple)):
        reference = [getattr(r, "points", r) for r in reference]
    arr = np.asarray(reference, float) if not isinstance(reference, np.ndarray) else reference
    if arr.ndim == 3:
        arr = arr[None]
    fix = "Pass a Pattern, an array (N_STEPS, N_MARKERS, 2), or a list/array of them."
    return check_array(arr, "reference", (None, N_STEPS, N_MARKERS, 2), fix=fix)


def _cost_function(refs: np.ndarray, method: str, lam: float | None) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Function candidates (B, N_STEPS, N_MARKERS, 2) -> (min cost over refs (B,), argmin ref (B,))."""
    if method == "l2":
        flat = refs.reshape(refs.shape[0], -1)
        sq = (flat**2).sum(axis=1)

        def l2(cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            c = cands.reshape(cands.shape[0], -1)
            d = (c**2).sum(axis=1)[:, None] - 2.0 * c @ flat.T + sq[None, :]
            return d.min(axis=1), d.argmin(axis=1)

        return l2
    from .correspondence import DEFAULT_LAMBDA, correspond_batch

    lam_ = DEFAULT_LAMBDA if lam is None else lam

    def dtw(cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.stack([np.asarray(correspond_batch(r, cands, lam_).cost, float) for r in refs], axis=1)
        return d.min(axis=1), d.argmin(axis=1)

    return dtw


ALIGN_METHODS: tuple[str, ...] = ("l2", "correspondence")

FINE_STEPS: int = 10
"""Sub-steps per coarse candidate spacing on each side in :func:`align_phase`'s refinement."""

MAX_CORRESPONDENCE_REFERENCES: int = 3
"""With ``method="correspondence"`` only this many references (the nearest by L2) are costed."""
"""Costs :func:`align_phase` can minimise."""


def align_phase(fit: FourierFit, reference: Any = None, *, method: str = "l2", lam: float | None = None,
                n_candidates: int = N_PHASE_CANDIDATES) -> PhaseAlignment:
    """Choose where the cycle starts: the start phase nearest to a reference cycle.

    Rule (deterministic): the periodic fit is resampled on the closed 21-step
    grid from each of ``n_candidates`` equally spaced start phases; the start
    whose pattern is nearest to any of the reference cycles wins (the smaller
    phase on ties), then it is refined on a grid ten times finer around it and
    by a parabola through the three best neighbours.

    ``method="l2"`` (default) measures the squared distance summed over steps,
    markers and coordinates; ``"correspondence"`` the spatio-temporal
    correspondence cost (``correspond_batch(reference, candidates, lam).cost``,
    eq. 12). Measured on the synthetic walker (walk, run, limp, march degrees
    between the references, views up to 45 degrees azimuth and 25 elevation,
    different body seeds), the L2 distance to the nearest of the default
    family recovers phase 0 within 0.01 cycle; the correspondence cost is
    flatter in the start phase (it absorbs part of any shift as a time warp)
    and errs by up to 0.03-0.04 cycle; against a single walk reference the
    limp's warp pulls either cost to about -0.1 cycle, hence the family
    (:func:`default_references`), which contains the limp and the run.

    Parameters
    ----------
    fit : FourierFit
        Fit of the normalised, sense-corrected points.
    reference : Pattern, ndarray (N_STEPS, N_MARKERS, 2) or (R, N_STEPS, N_MARKERS, 2), or list of Pattern, optional
        Reference cycle(s) starting at phase 0; default :func:`default_references`.
        A model passes its prototypes.
    method : {"l2", "correspondence"}
    lam : float, optional
        Space-time trade-off for ``method="correspondence"`` (its default when None).
    n_candidates : int
        Coarse start phases tried.

    Returns
    -------
    PhaseAlignment
    """
    from ._validation import check_choice

    method = check_choice(method, "method", ALIGN_METHODS)
    refs = _references(reference)
    n_candidates = check_number(n_candidates, "n_candidates", low=4, integer=True)
    steps = step_phases()
    coarse = np.arange(n_candidates) / n_candidates
    cands = fit.at_phase(coarse[:, None] + steps[None, :])
    keep = np.arange(refs.shape[0])
    if method == "correspondence" and refs.shape[0] > MAX_CORRESPONDENCE_REFERENCES:
        # the correspondence costs only the references nearest by L2 (a large family would be slow)
        flat = refs.reshape(refs.shape[0], -1)
        c2 = cands.reshape(n_candidates, -1)
        d2 = (c2**2).sum(1)[:, None] - 2.0 * c2 @ flat.T + (flat**2).sum(1)[None, :]
        keep = np.argsort(d2.min(axis=0), kind="stable")[:MAX_CORRESPONDENCE_REFERENCES]
    cost_sub = _cost_function(refs[keep], method, lam)

    def cost(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        value, which = cost_sub(c)
        return value, keep[which]

    c, _ = cost(cands)
    i = int(np.argmin(c))
    d = 1.0 / n_candidates
    fine = coarse[i] + np.linspace(-d, d, 2 * FINE_STEPS + 1)
    cf, which = cost(fit.at_phase(fine[:, None] + steps[None, :]))
    j = int(np.argmin(cf))
    best, best_cost, best_ref = fine[j], float(cf[j]), int(which[j])
    if 0 < j < fine.size - 1:
        y0, y1, y2 = cf[j - 1], cf[j], cf[j + 1]
        den = y0 - 2 * y1 + y2
        if den > 0:
            cand = fine[j] + 0.5 * (y0 - y2) / den * (fine[1] - fine[0])
            cc, wc = cost(fit.at_phase(cand + steps)[None])
            if cc[0] <= best_cost:
                best, best_cost, best_ref = cand, float(cc[0]), int(wc[0])
    return PhaseAlignment(float(best % 1.0), best_cost, best_ref, method)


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


def make_pattern(traj: Trajectories, *, reference: Any = None, order: int = DEFAULT_ORDER, lam: float | None = None,
                 cycles: int | str = "auto", align: str = "l2") -> Pattern:
    """Normalise a clip's marker tracks into one 21-step gait cycle.

    Parameters
    ----------
    traj : Trajectories
        Gap-free tracks in pixels (image y down), e.g. from
        ``vision-motion track`` or ``gaps.fill_gaps``.
    reference : Pattern, ndarray or list of Pattern, optional
        Cycle(s) that define phase 0 (default :func:`default_references`, the
        walker's styles); a model passes its prototypes. See :func:`align_phase`.
    order : int
        Harmonics of the Fourier fit (default :data:`DEFAULT_ORDER`).
    lam : float, optional
        Space-time trade-off when ``align="correspondence"``.
    cycles : "auto", "all" or int
        Which frames are used, see :func:`select_cycles`.
    align : {"l2", "correspondence"}
        Cost of the phase alignment, see :func:`align_phase`.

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
        reference), ``alignment`` (the method).

    Raises
    ------
    InputError
        Not a Trajectories, NaN left in the tracks, a clip too short for a
        period (< ``MIN_CYCLES`` cycles), bad ``order``/``cycles``.
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__,
                   "Load tracks with vision_motion.load(path, 'trajectories') or track a video first.")
    order = check_number(order, "order", low=1, high=32, integer=True)
    if not (cycles in ("auto", "all") or isinstance(cycles, (int, np.integer)) and not isinstance(cycles, bool)):
        raise fail("cycles", "'auto', 'all' or a positive whole number", repr(cycles))
    pts = _points(traj)
    n, fps = pts.shape[0], traj.fps
    period0 = estimate_period(pts, fps)
    if _cap_order(order, period0) < order:
        log.warning("Fourier order %d lowered to %d: a cycle has only %.1f frames", order, _cap_order(order, period0), period0)
        order = _cap_order(order, period0)

    up = to_y_up(pts)
    centred, hip = hip_centre(up)
    frames_all = np.arange(n, dtype=float)
    scale, _, _ = fit_scale(centred, period0, order=order)
    body = centred / scale[:, None, None]
    seen = np.where(np.asarray(traj.visible), 1.0, FILLED_WEIGHT)
    weights_all = np.minimum(seen, seen[:, HIP : HIP + 1])  # a hidden hip spoils the whole hip-centred frame
    uniform = bool(np.all(weights_all == weights_all.flat[0]))
    first, last, k = select_cycles(body, period0, cycles, order=order, weights=None if uniform else weights_all)
    sel = slice(first, last + 1)
    frames = frames_all[sel]
    # refit on the chosen cycles: period, then scale and Fourier series
    period = _refine_period(body[sel], period0, frames, order)
    scale_w, a, b = fit_scale(centred[sel], period, order=order, frames=frames)
    body_w = centred[sel] / scale_w[:, None, None]
    weights = weights_all[sel]
    order = _cap_order(order, period, frames.size)
    fit = fit_fourier(body_w, period, order, frames=frames, weights=weights)
    mirrored, source, travel, body_cue = walking_sense(fit, hip[sel], a, frames)
    if mirrored:
        fit = fit.map_points(mirror)
    alignment = align_phase(fit, reference, method=align, lam=lam)
    points = resample(fit, alignment.start_phase)
    start_frame = first + ((alignment.start_phase * period - first) % period)
    meta: dict[str, Any] = {
        "period_frames": period,
        "fps": fps,
        "fourier_order": order,
        "fourier_residual": fit.residual,
        "mirrored": mirrored,
        "facing_source": source,
        "travel_per_cycle": travel,
        "body_facing": body_cue,
        "start_phase": alignment.start_phase,
        "start_frame": float(start_frame),
        "frames_used": [int(first), int(last)],
        "cycles_used": int(k),
        "n_frames": n,
        "scale_px": a,
        "scale_change": float(b * (frames[-1] - frames[0]) / a),
        "alignment_cost": alignment.cost,
        "alignment_reference": alignment.reference_index,
        "alignment": alignment.method,
    }
    if fit.residual > RESIDUAL_WARNING:
        log.warning("the clip fits a periodic gait poorly (Fourier residual %.3f hip-head units > %.2f): the pattern "
                    "may be unreliable", fit.residual, RESIDUAL_WARNING)
    log.info("pattern: period %.2f frames (%.3f s), cycles %d (frames %d-%d), residual %.4f, mirrored %s (%s)",
             period, period / fps, k, first, last, fit.residual, mirrored, source)
    return Pattern(points, label=None, params={}, meta=meta, period_s=period / fps)
