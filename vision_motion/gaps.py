"""Filling the gaps of marker trajectories (occluded markers) by interpolation.

A marker hidden behind the body for some frames has NaN coordinates there
(:class:`~vision_motion.containers.Trajectories`). The paper fills such gaps by
interpolation; :func:`fill_gaps` does so per marker and coordinate with a
smooth interpolant through every known sample of the clip, or from the other
markers:

- ``"spline"``: :class:`scipy.interpolate.CubicSpline` (not-a-knot),
  smooth (C2) across the gap, exact on polynomials up to degree 3;
- ``"pchip"``: :class:`scipy.interpolate.PchipInterpolator`, shape-preserving
  (never overshoots the neighbouring samples);
- ``"linear"``: straight lines across each gap;
- ``"lowrank"`` (default): low-rank matrix completion across all markers. The
  ``(n_frames, 2 N_MARKERS)`` matrix of a gait is close to low rank (periodic
  motion of a linked body: a few temporal patterns shared by all markers),
  so a hidden marker is predicted from the markers seen in the same frames
  (iterative truncated SVD, the rank chosen by hiding known samples and
  predicting them), then shifted to meet its own samples at both ends of the
  gap. Much better than per-marker interpolation for gaps that are long
  against the gait cycle (fast limbs, running); also fills leading/trailing
  gaps from the other markers.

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

from ._validation import check_choice, check_number, fail
from .containers import Trajectories
from .markers import MARKER_NAMES, N_MARKERS

METHODS: tuple[str, ...] = ("lowrank", "spline", "pchip", "linear")
"""Interpolation methods of :func:`fill_gaps`."""

EDGES: tuple[str, ...] = ("hold", "linear", "leave")
"""Treatments of leading/trailing gaps in :func:`fill_gaps`."""

EDGE_FIT_SAMPLES: int = 5
"""Known samples used to estimate the velocity for ``edges="linear"``."""

LOWRANK_RANKS: tuple[int, ...] = (2, 3, 4, 5, 6, 7, 8, 10)
"""Ranks tried by ``method="lowrank"``."""

LOWRANK_ITERATIONS: int = 300
"""Largest number of SVD iterations of the low-rank completion."""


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


def _choose_rank(X: np.ndarray, known: np.ndarray, rng: np.random.Generator) -> int:
    """Rank whose completion best predicts known samples hidden in runs like real gaps."""
    n, d = X.shape
    gaps = [b - a for c in range(d) for a, b in runs(~known[:, c])] or [5]
    hide = np.zeros_like(known)
    for c in range(d):
        target = 0.15 * known[:, c].sum()
        while hide[:, c].sum() < target:
            length = int(min(rng.choice(gaps), max(1, n // 4)))
            a = int(rng.integers(1, max(2, n - length - 1)))
            hide[a:a + length, c] = True
    hide &= known
    trial = known & ~hide
    ok = trial.any(axis=0)
    hide &= ok[None, :]
    best, best_err, worse = LOWRANK_RANKS[0], np.inf, 0
    for r in LOWRANK_RANKS:
        if r >= min(n, d):
            break
        Z = _complete(np.where(trial, X, np.nan), trial | ~ok[None, :] & known, r, LOWRANK_ITERATIONS // 3)
        err = float(np.mean((Z[hide] - X[hide]) ** 2)) if hide.any() else 0.0
        if err < best_err:
            best, best_err, worse = r, err, 0
        else:
            worse += 1
            if worse == 2:                              # past the best rank: stop early
                break
    return best


def _fill_lowrank(pts: np.ndarray, max_gap: int | None, rank: int | None) -> tuple[np.ndarray, int]:
    """Low-rank completion of all markers at once; returns the points and the rank used."""
    n = pts.shape[0]
    X = pts.reshape(n, -1)
    known = np.isfinite(X)
    cols = known.any(axis=0)
    if cols.sum() < 4 or n < 8 or known[:, cols].all():
        return pts.copy(), 0
    Xc, kc = X[:, cols], known[:, cols]
    if rank is None:
        rank = _choose_rank(Xc, kc, np.random.default_rng(0))
    Z = _complete(Xc, kc, int(min(rank, Xc.shape[1] - 1, n - 1)))
    out = X.copy()
    out[:, cols] = Z
    if max_gap is not None:
        for c in np.flatnonzero(cols):
            for a, b in runs(~known[:, c]):
                if b - a > max_gap:
                    out[a:b, c] = np.nan
    out = out.reshape(pts.shape)
    # a marker is filled as a whole point (x and y together)
    out[np.isnan(out).any(axis=-1)] = np.nan
    return out, int(rank)


def fill_gaps(traj: Trajectories, *, max_gap: int | None = None, method: str = "lowrank", edges: str = "hold",
              rank: int | None = None) -> Trajectories:
    """Interpolate the unknown (NaN) samples of every marker track.

    Parameters
    ----------
    traj : Trajectories
        Tracks with NaN where a marker was not seen.
    max_gap : int, optional
        Longest gap (frames) to fill; longer gaps stay NaN. None = no limit.
    method : {"lowrank", "spline", "pchip", "linear"}
        Low-rank completion across markers (default; ``"spline"`` when fewer
        than 2 markers or 8 frames have samples), or an interpolant through
        all known samples of each marker (see module docs). With fewer than 4
        known samples ``"spline"`` and ``"pchip"`` use ``"linear"``.
    edges : {"hold", "linear", "leave"}
        Leading/trailing gaps: repeat the nearest sample, extrapolate
        linearly, or leave NaN. ``"lowrank"`` predicts them from the other
        markers unless ``edges="leave"``.
    rank : int, optional
        Rank of ``"lowrank"``; None = chosen by cross-validation on the
        clip's known samples.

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
    pts = np.array(traj.points, copy=True)
    used_rank = None
    if method == "lowrank":
        pts, used_rank = _fill_lowrank(pts, max_gap, rank)
        if used_rank == 0:                              # too few markers or frames: per marker instead
            method, used_rank = "spline", None
    if method == "lowrank":
        if edges == "leave":
            for m in range(N_MARKERS):
                known = np.isfinite(traj.points[:, m]).all(axis=1)
                if known.any():
                    t = np.flatnonzero(known)
                    pts[: t[0], m] = np.nan
                    pts[t[-1] + 1:, m] = np.nan
    else:
        for m in range(N_MARKERS):
            pts[:, m] = _fill_marker(pts[:, m], max_gap, method, edges)
    was_nan = np.isnan(traj.points).any(axis=2)
    now_ok = np.isfinite(pts).all(axis=2)
    filled = np.asarray(traj.filled) | (was_nan & now_ok)
    meta = dict(traj.meta)
    meta["gap_filling"] = {"method": method, "max_gap": max_gap, "edges": edges, "filled_samples": int((was_nan & now_ok).sum())}
    if used_rank is not None:
        meta["gap_filling"]["rank"] = used_rank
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
