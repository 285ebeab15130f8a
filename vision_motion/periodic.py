"""The gait period and Fourier series of a clip: the low-level stage shared by filling and normalisation.

Gap filling (:mod:`vision_motion.gaps`, :mod:`vision_motion.symmetry`) and
normalisation (:mod:`vision_motion.preprocess`) both need the period of the
gait and a least-squares Fourier series in it; they import them from here, so
neither stage imports the other for them.

- :func:`estimate_period`: normalised autocorrelation (NSDF) of the whole
  hip-centred body divided by a line fitted to the hip-head distance; every
  marker is its own channel, left and right kept apart, so half a cycle -- one
  step, after which the legs have swapped -- is *anti*-correlated and the full
  cycle (left + right step) is found although the ankle-to-ankle distance
  repeats every step; parabolic sub-frame peak, then the period minimising a
  Fourier fit's residual (:func:`refine_period`);
- the body frame the period is measured in: y up (:func:`to_y_up`), the hip at
  the origin (:func:`hip_centre`), divided by a scale linear in time fitted to
  the hip-head distance (:func:`fit_scale`);
- :func:`fourier_basis`, :func:`fit_fourier` (:class:`FourierFit`) and
  :func:`fit_residual`, the series of ``order`` harmonics with a linear drift.

Why the default Fourier order is not the paper's 2: the positions of a walking
body contain higher harmonics (knee flexion, the limp's time warp with its kink
at phase 0, the goose-step); order 2 misses the limp and the goose-step, 6 keeps
every style within the error budget (measured by ``scripts/bench_patterns.py
--source direct-parallel --quick --orders``). A clip whose cycle has fewer than
``2 order + 1`` frames gets the highest order it can carry (:func:`cap_order`).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._log import get_logger
from ._numeric import minimize_bounded
from ._validation import check_array, check_number, fail
from .containers import Trajectories
from .markers import HEAD, HIP, MARKER_NAMES, N_MARKERS

__all__ = [
    "DEFAULT_ORDER",
    "MIN_CYCLES",
    "PERIOD_RANGE_S",
    "FourierFit",
    "gap_free_points",
    "fourier_basis",
    "cap_order",
    "to_y_up",
    "hip_centre",
    "fit_scale",
    "normalised_body",
    "estimate_period",
    "fit_residual",
    "refine_period",
    "fit_fourier",
]

log = get_logger(__name__)

DEFAULT_ORDER: int = 6
"""Default number of harmonics of the Fourier fit (measured by ``scripts/bench_patterns.py --orders``)."""

MIN_CYCLES: float = 1.5
"""Shortest clip, in gait cycles, from which a period can be estimated. Below this the
autocorrelation at the period rests on a fraction of a cycle and smooth motion
correlates by chance."""

MIN_CORRELATION: float = 0.3
"""Least normalised autocorrelation of the body at the period for a clip to count as a repeating gait."""

MIN_WINDOW_CORRELATION: float = 0.6
"""Least correlation of a period found in a part of a clip only (see :func:`estimate_period`)."""

PERIOD_RANGE_S: tuple[float, float] = (0.4, 3.0)
"""Gait periods searched, in seconds: a sprinter's stride (left + right step) lasts about
0.4-0.45 s, very slow walking about 3 s."""

_FILL_FIX = ("Fill the gaps first with vision_motion.gaps.fill_gaps(traj), or run 'vision-motion track' "
             "without --no-fill.")


# ----------------------------------------------------------------------------- helpers


def gap_free_points(points: Any, param: str = "points") -> np.ndarray:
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


def fourier_basis(phase: np.ndarray, order: int) -> np.ndarray:
    """Real Fourier basis ``[1, cos 2pi k p, sin 2pi k p]_{k=1..order}``, shape (len(phase), 2 order + 1)."""
    phase = np.asarray(phase, float)
    k = np.arange(1, order + 1)
    ang = 2.0 * np.pi * phase[:, None] * k[None, :]
    return np.concatenate([np.ones((phase.size, 1)), np.cos(ang), np.sin(ang)], axis=1)


def cap_order(order: int, period: float, n_samples: int | None = None, extra: int = 2) -> int:
    """Highest usable order: what a cycle of ``period`` frames carries, and what ``n_samples`` can determine."""
    cap = max(1, int((period - 1) // 2))
    if n_samples is not None:
        cap = min(cap, max(1, (n_samples - extra - 1) // 2))
    return min(order, cap)


# ----------------------------------------------------------------------------- the body frame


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
        cols.extend(fourier_basis(t / period, cap_order(order, period, t.size))[:, 1:].T)
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), d, rcond=None)
    a, b = float(coef[0]), float(coef[1])
    scale = a + b * (t - tc)
    if a <= 0 or np.any(scale <= 0.05 * a):
        raise fail("traj", "a hip-head distance that stays positive over the clip", f"a fitted scale from {scale.min():.3g} to {scale.max():.3g} px",
                   "Check that the head and hip markers are tracked (head and hip must not coincide).")
    return scale, a, b


def normalised_body(points_px: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """y-up, hip-centred points divided by the (line-only) scale; also the hip and the scale."""
    up = to_y_up(points_px)
    centred, hip = hip_centre(up)
    scale, _, _ = fit_scale(centred, None)
    return centred / scale[:, None, None], hip, scale


# ----------------------------------------------------------------------------- the period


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
    body, _, _ = normalised_body(points_px)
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
    pts = gap_free_points(points)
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
        body, _, _ = normalised_body(pts)
        sel = slice(window[0], window[1] + 1)
        period = refine_period(body[sel], period, np.arange(n, dtype=float)[sel])
    if n < MIN_CYCLES * period:
        raise _too_short(n, fps, f"the estimated period is {period:.1f} frames ({period / fps:.2f} s)")
    return float(period)


def fit_residual(body: np.ndarray, frames: np.ndarray, period: float, order: int,
                 weights: np.ndarray | None = None) -> float:
    """Mean squared residual of a Fourier (+ drift) fit; with ``weights`` (n, N_MARKERS) weighted fit and mean."""
    design = np.concatenate([fourier_basis(frames / period, order), (frames - frames.mean())[:, None]], axis=1)
    if weights is None:
        y = body.reshape(body.shape[0], -1)
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        return float(np.mean((y - design @ coef) ** 2))
    gram = np.einsum("tk,tj,tl->jkl", design, weights, design)
    rhs = np.einsum("tk,tj,tjd->jkd", design, weights, body)
    coef = np.linalg.solve(gram + 1e-9 * np.eye(design.shape[1]), rhs)  # (P, K, 2)
    resid = body - np.einsum("tk,jkd->tjd", design, coef)
    return float((weights[:, :, None] * resid**2).sum() / (2.0 * weights.sum()))


def refine_period(body: np.ndarray, period: float, frames: np.ndarray, order: int = DEFAULT_ORDER) -> float:
    """Period (frames) minimising the Fourier-fit residual within +-1.5 % (or +-1 frame) of ``period``."""
    span = frames[-1] - frames[0]
    if span < 1.5 * period:  # one cycle cannot tell its own length from its shape
        return period
    order = cap_order(order, period, frames.size)
    half = max(1.0, 0.015 * period)
    best, _, _ = minimize_bounded(lambda p: fit_residual(body, frames, p, order), period - half, period + half, xatol=1e-3)
    return best


# ----------------------------------------------------------------------------- the Fourier fit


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
        return np.tensordot(fourier_basis(phase.ravel(), self.order), self.coef, axes=(1, 0)).reshape(*phase.shape, N_MARKERS, 2)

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
        seen and :data:`vision_motion.preprocess.FILLED_WEIGHT` where its gap was interpolated, so the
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
    design = fourier_basis(t / period, order)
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
