"""Filling the gaps of marker trajectories (occluded markers) by interpolation.

A marker hidden behind the body for some frames has NaN coordinates there
(:class:`~vision_motion.containers.Trajectories`). The paper fills such gaps by
interpolation; :func:`fill_gaps` does so per marker and coordinate with a
smooth interpolant through every known sample of the clip:

- ``"spline"`` (default): :class:`scipy.interpolate.CubicSpline` (not-a-knot),
  smooth (C2) across the gap, exact on polynomials up to degree 3;
- ``"pchip"``: :class:`scipy.interpolate.PchipInterpolator`, shape-preserving
  (never overshoots the neighbouring samples);
- ``"linear"``: straight lines across each gap.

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

METHODS: tuple[str, ...] = ("spline", "pchip", "linear")
"""Interpolation methods of :func:`fill_gaps`."""

EDGES: tuple[str, ...] = ("hold", "linear", "leave")
"""Treatments of leading/trailing gaps in :func:`fill_gaps`."""

EDGE_FIT_SAMPLES: int = 5
"""Known samples used to estimate the velocity for ``edges="linear"``."""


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


def fill_gaps(traj: Trajectories, *, max_gap: int | None = None, method: str = "spline", edges: str = "hold") -> Trajectories:
    """Interpolate the unknown (NaN) samples of every marker track.

    Parameters
    ----------
    traj : Trajectories
        Tracks with NaN where a marker was not seen.
    max_gap : int, optional
        Longest gap (frames) to fill; longer gaps stay NaN. None = no limit.
    method : {"spline", "pchip", "linear"}
        Interpolant through all known samples of a marker (see module docs).
        With fewer than 4 known samples ``"linear"`` is used.
    edges : {"hold", "linear", "leave"}
        Leading/trailing gaps: repeat the nearest sample, extrapolate
        linearly, or leave NaN.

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
    pts = np.array(traj.points, copy=True)
    for m in range(N_MARKERS):
        pts[:, m] = _fill_marker(pts[:, m], max_gap, method, edges)
    was_nan = np.isnan(traj.points).any(axis=2)
    now_ok = np.isfinite(pts).all(axis=2)
    filled = np.asarray(traj.filled) | (was_nan & now_ok)
    meta = dict(traj.meta)
    meta["gap_filling"] = {"method": method, "max_gap": max_gap, "edges": edges, "filled_samples": int((was_nan & now_ok).sum())}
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
