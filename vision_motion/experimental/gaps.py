"""Gap-filling methods kept out of the product (:mod:`vision_motion.gaps`), to repeat the comparison.

The product fills with ``"periodic"`` (falling back to ``"kinematic"``); this
module's :func:`fill_gaps` accepts those and the research variants:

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
  gaps from the other markers;
- ``"auto"``: for each marker, whichever of ``"spline"`` and
  ``"lowrank"`` (of each rank) best predicts the known samples just beside its
  gaps, hidden for the test. Occlusions recur at the same phase of every
  cycle, so these flanking samples are the honest test of a filling method;
  random hidden samples would favour ranks that overfit.

The low-rank fills are much better than the spline on some clips and much
worse on others (a rank that fits the flanks extrapolates badly into a phase
never seen), and the flank test does not tell them apart reliably, so they are
not the product's (measured by ``scripts/bench_tracking.py``).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .. import gaps
from .._validation import check_choice, check_number, fail
from ..containers import Trajectories
from ..gaps import fill_track, linear_interpolant, runs
from ..markers import MARKER_NAMES, N_MARKERS

__all__ = ["METHODS", "fill_gaps", "pchip_interpolant"]

METHODS: tuple[str, ...] = ("kinematic", "periodic", "spline", "auto", "lowrank", "pchip", "linear")
"""Methods of :func:`fill_gaps`: the product's (:data:`vision_motion.gaps.METHODS`) and the variants."""

LOWRANK_RANKS: tuple[int, ...] = (2, 3, 4, 5, 6, 8)
"""Ranks tried by ``method="lowrank"``."""

AUTO_MARGIN: float = 0.5
"""``method="auto"`` takes a low-rank fill only when it predicts the test samples
with less than this share of the spline's squared error."""

LOWRANK_ITERATIONS: int = 300
"""Largest number of SVD iterations of the low-rank completion."""


def pchip_interpolant(t: np.ndarray, y: np.ndarray) -> Any:
    """Shape-preserving cubic through samples ``(t, y)``, y of shape (k, 2); lines with fewer than 4 samples."""
    from scipy.interpolate import PchipInterpolator

    if t.size < 4:
        return linear_interpolant(t, y)
    return PchipInterpolator(t, y, axis=0, extrapolate=False)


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
    out = {"spline": np.stack([fill_track(pts[:, m], None, "hold") for m in range(N_MARKERS)], axis=1)}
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
    """:func:`vision_motion.gaps.fill_gaps` with the research variants too.

    Parameters
    ----------
    traj, max_gap, edges, period
        As :func:`vision_motion.gaps.fill_gaps`. ``"lowrank"`` predicts the
        leading/trailing gaps from the other markers unless ``edges="leave"``.
    method : {"kinematic", "periodic", "spline", "auto", "lowrank", "pchip", "linear"}
        The product's methods (passed to :func:`vision_motion.gaps.fill_gaps`),
        low-rank completion across markers (``"spline"`` when fewer than 4
        markers or 8 frames have samples), a per-marker choice between spline
        and low-rank by predicting the samples beside the gaps, a
        shape-preserving or a linear interpolant of each marker (see the
        module docs). With fewer than 4 known samples ``"pchip"`` uses lines.
    rank : int, optional
        Rank of ``"lowrank"``/``"auto"``; None = chosen by predicting the
        known samples beside the gaps.

    Returns
    -------
    Trajectories
        As :func:`vision_motion.gaps.fill_gaps`; ``meta["gap_filling"]["per_marker"]``
        for ``"auto"`` and ``"lowrank"``.
    """
    if not isinstance(traj, Trajectories):
        raise fail("traj", "a vision_motion Trajectories", type(traj).__name__, "Track a video with vision_motion.track_video first.")
    if max_gap is not None:
        max_gap = check_number(max_gap, "max_gap", low=1, integer=True)
    check_choice(method, "method", METHODS)
    check_choice(edges, "edges", gaps.EDGES)
    if rank is not None:
        rank = check_number(rank, "rank", low=1, high=2 * N_MARKERS - 1, integer=True)
    if method in gaps.METHODS:
        return gaps.fill_gaps(traj, max_gap=max_gap, method=method, edges=edges, period=period)
    pts = np.array(traj.points, copy=True)
    info: dict[str, Any] = {"method": method, "max_gap": max_gap, "edges": edges}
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
                    pts[:, m] = fill_track(pts[:, m], max_gap, "linear")
        info["per_marker"] = used
    else:
        interpolant = pchip_interpolant if method == "pchip" else linear_interpolant
        for m in range(N_MARKERS):
            pts[:, m] = fill_track(pts[:, m], max_gap, edges, interpolant)
    return gaps.with_filled_points(traj, pts, info)
