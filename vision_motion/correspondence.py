"""Spatio-temporal correspondence between gait cycles, and motion morphing.

Giese & Poggio (2000), sections 3-4, 5.2-5.3 and the Appendix (eq. 11-17). A
*pattern* ``x2`` is expressed against a *reference* ``x1`` by temporal shifts
``tau`` and spatial shifts ``xi`` (eq. 2-3)::

    pattern(t) = reference(t + tau(t)) + xi(t)

and prototypes expressed against one reference combine linearly (eq. 4):
:func:`synthesize` warps the reference by ``sum_p c_p tau_p`` and adds
``sum_p c_p xi_p``.

Orientation of the fields
-------------------------
The paper is loose about which sequence steps by one along the dynamic
programming path. Here the fields live on the **pattern's** time axis: the
path steps through the pattern index ``m = 0 .. N-1`` by one and chooses the
matched reference index ``r[m]`` with

- ``r[m-1] <= r[m] <= r[m-1] + 2``   (eq. 13, monotonic, slope at most 2),
- ``r[0] = 0`` and ``r[N-1] = N-1``  (eq. 7, start and end frames matched),
- ``2m - (N-1) <= r[m] <= 2m``       (eq. 14 -- exactly the cells from which
  the end point can be reached; implied by the two rules above).

This is dtw-python's ``asymmetric`` step pattern with the pattern as the query.
The local error is ``E_d(m, r) = |ref[r] - pat[m]|^2 + lam (r - m)^2`` (eq. 11,
``T = 1`` step) and the path cost is its sum over ``m`` (eq. 12). The
continuous step (eq. 15-17) then finds, for every ``m``, the optimal sub-step
reference time ``s[m] = m + tau[m]`` on the two interpolation intervals
``[r-1, r]`` and ``[r, r+1]`` in closed form and keeps the better one;
``xi[m] = pat[m] - ref(s[m])``. ``tau[0] = tau[N-1] = 0`` and ``t + tau(t)`` is
non-decreasing (eq. 6-7) in every result, and ``warp(reference,
correspond(reference, p))`` reproduces ``p`` exactly on the grid.

Units and lambda
----------------
Time in steps of the closed 21-step grid (row ``k`` = phase ``k / 20``), space in
hip-head units (the units of :class:`~vision_motion.containers.Pattern`).
``lam`` therefore has units of (hip-head units / step)^2: a temporal shift of
one step costs as much as a spatial displacement of ``sqrt(lam)`` hip-head
units summed in quadrature over the 12 points x 2 coordinates. For walker
cycles one step of time moves the posture by about 0.2 hip-head units, so
``lam << 0.04`` explains differences by time where possible and ``lam >> 0.04``
by space (``scripts/fig5_limp_warp.py``): ``lam = 1e-4`` recovers the
footnote-3 limp warp to 0.02 steps; the default 0.01 gives substantial temporal
(walk vs. limp: 75 % of the true warp) and spatial shifts. The paper's values
(1e-4, 0.5e-5) are in unstated units and not comparable. The weight estimation
of the recognition stage weighs temporal against spatial field errors the same
way; ``lambda_a = lam`` keeps its units consistent.

Accuracy options (beyond the Appendix)
--------------------------------------
``upsample=U`` (default 4): the reference is evaluated by periodic
trigonometric (band-limited) interpolation of the closed cycle (rows
``0 .. N-2``; the last repeats the first) instead of the linear interpolation
of eq. 15, and the continuous step searches the paper's two intervals
``[r-1, r+1]`` on the ``U`` times denser resampling (the best dense sample,
then eq. 17 on its two dense intervals). :func:`warp`, :func:`warp_at` and
:func:`synthesize` use the same interpolant -- pass the same ``upsample`` (the
defaults agree). ``upsample=1`` is exactly the paper's algorithm.

``tau_modes=K`` (default 3): the temporal shifts are replaced by their
least-squares projection on ``sin(pi j t / 20)``, ``j = 1..K`` (a smooth time
map with fixed ends) before ``xi`` is computed as the residual; the grid
identity still holds exactly, and the 21-step fields then describe the motion
*between* the steps to <= 1 % RMS / <= 3 % max for every walk- and
centroid-reference pair of the walker prototypes (``scripts/fig4_correspondence.py``;
raw shifts: up to 3 % / 9 %). ``tau_modes=0`` keeps the raw eq. 17 result.

Speed
-----
The default path (``upsample=1`` or the default ``"local"`` use of the dense
reference) runs in one compiled loop over the batch
(:mod:`vision_motion._correspondence_kernel`, numba, loaded on the first call
and cached on disk): only the dot products the path can use are formed. The
vectorised numpy implementation below (blocks of up to 128 pairs; the DP loops
over the 21 pattern steps only) is the readable reference it is tested against
and the fallback without numba. ``scripts/bench_correspondence.py`` times both.

Examples
--------
>>> import numpy as np
>>> from vision_motion import correspond, warp
>>> from vision_motion.correspondence import _demo_patterns
>>> ref, pat = _demo_patterns()
>>> c = correspond(ref, pat)
>>> bool(np.allclose(warp(ref, c).points, pat))
True
>>> float(c.tau[0]), float(c.tau[-1])
(0.0, 0.0)
"""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._compiled import compiled
from ._log import get_logger
from ._validation import check_array, check_number, fail
from .containers import N_STEPS, Correspondence, Pattern
from .markers import N_MARKERS

log = get_logger(__name__)

DEFAULT_LAMBDA: float = 0.01
"""Default space-time trade-off ``lam`` of eq. 11, in (hip-head units / step)^2.

Calibrated on the synthetic walker: substantial temporal *and* spatial shifts
between styles (walk vs. run: mean |tau| about 1 step; walk vs. limp: 75 % of
the footnote-3 warp recovered as temporal shift, ``scripts/fig5_limp_warp.py``)
and accurate re-warping of the prototypes between the grid steps
(``scripts/fig4_correspondence.py``). Use about 1e-4 to explain a pure time
warp entirely by temporal shifts."""

DEFAULT_UPSAMPLE: int = 4
"""Default densification of the reference for the continuous step (trigonometric
interpolation; see the module docstring); 1 = the paper's linear interpolation."""

DEFAULT_TAU_MODES: int = 3
"""Default number of sine modes of the smooth time map (0 = the paper's raw
temporal shifts). Chosen with ``scripts/fig4_correspondence.py``: with 3 modes
every walk-reference and centroid-reference pair reproduces the prototype to
<= 1 % RMS / <= 3 % max between the grid steps (raw shifts: up to 3 % / 9 %)."""

MAX_UPSAMPLE: int = 16
"""Largest accepted ``upsample``."""

_DIM = N_MARKERS * 2  # flattened spatial dimension of one posture


# ---------------------------------------------------------------------------
# container
# ---------------------------------------------------------------------------


def _frozen(arr: np.ndarray) -> np.ndarray:
    """Make a fresh array (from check_array, which always copies) read-only and return it."""
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CorrespondenceBatch:
    """Correspondences of ``B`` patterns against one reference.

    Parameters
    ----------
    tau : ndarray, shape (B, N_STEPS)
        Temporal shifts in steps.
    xi : ndarray, shape (B, N_STEPS, N_MARKERS, 2)
        Spatial shifts in hip-head units.
    cost : ndarray, shape (B,)
        Discrete path cost (eq. 12) of every pattern.
    path : ndarray, shape (B, N_STEPS), int
        Discrete matching ``r[m]`` (reference step of pattern step ``m``).
    lam : float
        Space-time trade-off used.
    upsample : int
        Densification factor used (see :func:`correspond`).

    ``len(batch)`` is ``B``; ``batch[i]`` is the :class:`Correspondence` of
    pattern ``i``; ``batch[a:b]`` or ``batch[index_array]`` a sub-batch.
    """

    tau: np.ndarray
    xi: np.ndarray
    cost: np.ndarray
    path: np.ndarray
    lam: float = float("nan")
    upsample: int = 1

    def __post_init__(self) -> None:
        tau = check_array(self.tau, "tau", (None, N_STEPS))
        b = tau.shape[0]
        object.__setattr__(self, "tau", _frozen(tau))
        object.__setattr__(self, "xi", _frozen(check_array(self.xi, "xi", (b, N_STEPS, N_MARKERS, 2))))
        object.__setattr__(self, "cost", _frozen(check_array(self.cost, "cost", (b,), allow_nan=True)))
        object.__setattr__(self, "path", _frozen(check_array(self.path, "path", (b, N_STEPS), dtype=np.int64)))
        object.__setattr__(self, "lam", float(self.lam))
        object.__setattr__(self, "upsample", int(self.upsample))

    def __len__(self) -> int:
        return int(self.tau.shape[0])

    def __getitem__(self, index: Any) -> Correspondence | CorrespondenceBatch:
        if isinstance(index, (int, np.integer)):
            i = int(index)
            if not -len(self) <= i < len(self):
                raise IndexError(f"correspondence index {i} out of range for a batch of {len(self)}")
            return Correspondence(tau=self.tau[i], xi=self.xi[i], cost=float(self.cost[i]), path=self.path[i], lam=self.lam)
        return dataclasses.replace(self, tau=self.tau[index], xi=self.xi[index], cost=self.cost[index], path=self.path[index])

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @classmethod
    def from_list(cls, correspondences: Sequence[Correspondence], upsample: int | None = None) -> CorrespondenceBatch:
        """Stack single :class:`Correspondence` objects into a batch."""
        corrs = list(correspondences)
        if not corrs or not all(isinstance(c, Correspondence) for c in corrs):
            raise fail("correspondences", "a non-empty sequence of Correspondence", type(correspondences).__name__)
        return cls(
            tau=np.stack([c.tau for c in corrs]),
            xi=np.stack([c.xi for c in corrs]),
            cost=np.array([c.cost for c in corrs]),
            path=np.stack([c.path for c in corrs]),
            lam=corrs[0].lam,
            upsample=DEFAULT_UPSAMPLE if upsample is None else upsample,
        )


# ---------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------


def _points(obj: Any, name: str) -> np.ndarray:
    """(N_STEPS, N_MARKERS, 2) float array of a Pattern or array."""
    if isinstance(obj, Pattern):
        return np.asarray(obj.points, dtype=np.float64)
    if _clean(obj, (N_STEPS, N_MARKERS, 2)):
        return obj  # read only, never modified
    return check_array(obj, name, (N_STEPS, N_MARKERS, 2))


def _clean(obj: Any, shape: tuple[int, ...]) -> bool:
    """Fast path of the input check: a finite float64 array of exactly this shape."""
    return isinstance(obj, np.ndarray) and obj.dtype == np.float64 and obj.shape == shape and bool(np.isfinite(obj).all())


def _points_batch(obj: Any, name: str) -> np.ndarray:
    """(B, N_STEPS, N_MARKERS, 2) float array of a list of Patterns or an array."""
    if isinstance(obj, Pattern):
        return np.asarray(obj.points, dtype=np.float64)[None]
    if isinstance(obj, (list, tuple)) and obj and all(isinstance(p, Pattern) for p in obj):
        return np.stack([p.points for p in obj]).astype(np.float64)
    if isinstance(obj, np.ndarray) and obj.ndim == 4 and obj.shape[0] > 0 and _clean(obj, (obj.shape[0], N_STEPS, N_MARKERS, 2)):
        return obj  # read only, never modified
    arr = check_array(obj, name, (None, N_STEPS, N_MARKERS, 2))
    if arr.shape[0] == 0:
        raise fail(name, "at least one pattern", "an empty batch")
    return arr


def _check_lam(lam: Any) -> float:
    return check_number(lam, "lam", low=0.0, fix="lam is the space-time trade-off in (hip-head units / step)^2; use e.g. 0.01.")


def _check_tau_modes(tau_modes: Any) -> int:
    return check_number(tau_modes, "tau_modes", low=0, high=N_STEPS - 2, integer=True,
                        fix=f"Use a whole number from 0 (no smoothing) to {N_STEPS - 2}.")


def _check_upsample(upsample: Any) -> int:
    return check_number(upsample, "upsample", low=1, high=MAX_UPSAMPLE, integer=True, fix=f"Use a whole number from 1 to {MAX_UPSAMPLE}.")


# ---------------------------------------------------------------------------
# periodic (trigonometric) interpolation of the closed cycle
# ---------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def _trig_matrix(upsample: int) -> np.ndarray:
    """Matrix (M, N_STEPS) mapping the closed cycle to ``M = (N-1) U + 1`` dense rows.

    Band-limited interpolation of the ``N - 1`` distinct rows (the last row is
    ignored as a repeat of the first); exact at the original rows.
    """
    n = N_STEPS - 1
    s = np.arange(n * upsample + 1) / upsample
    out = np.zeros((s.size, N_STEPS))
    out[:, :n] = _trig_kernel(s[:, None] - np.arange(n)[None, :], n)
    out.setflags(write=False)
    return out


def _trig_kernel(delta: np.ndarray, n: int) -> np.ndarray:
    """Periodic interpolation kernel for ``n`` (even) samples per period.

    ``sum_j x_j K(s - j)`` is the trigonometric polynomial of degree ``n/2``
    through the samples (the Nyquist term as a cosine).
    """
    k = np.arange(1, n // 2)
    theta = 2.0 * np.pi * delta / n
    val = 1.0 + 2.0 * np.cos(theta[..., None] * k).sum(-1) + np.cos(np.pi * delta)
    return val / n


def _trig_coefficients(x: np.ndarray) -> np.ndarray:
    """Complex trigonometric coefficients of a closed cycle.

    Parameters
    ----------
    x : ndarray, shape (N_STEPS, D)

    Returns
    -------
    ndarray, shape (h + 1, D), complex, ``h = (N_STEPS - 1) / 2``
        ``c_k`` such that ``x(s) = Re sum_k c_k exp(2 pi i k s / (N_STEPS - 1))``
        (rows ``0 .. N-2`` are the distinct samples; the Nyquist term is a cosine).
    """
    n = N_STEPS - 1
    coef = np.fft.rfft(x[:n], axis=0) / n
    coef[1 : n // 2] *= 2.0
    return coef


def _trig_eval(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate :func:`_trig_coefficients` at times ``s`` (steps, any shape) -> s.shape + (D,)."""
    n = N_STEPS - 1
    h = coef.shape[0] - 1
    s = np.asarray(s, dtype=np.float64)
    z = np.empty(s.shape + (h + 1,), complex)
    z[..., 0] = 1.0
    z[..., 1:] = np.exp((2j * np.pi / n) * s)[..., None]
    np.cumprod(z[..., 1:], axis=-1, out=z[..., 1:])
    return (z.reshape(-1, h + 1) @ coef).real.reshape(s.shape + (coef.shape[1],))  # one GEMM


def _linear_at(x: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Linear interpolation (eq. 15) of a closed cycle ``x (N_STEPS, D)`` at times ``s`` (steps), periodic outside [0, N-1]."""
    n = N_STEPS - 1
    s = np.asarray(s, dtype=np.float64)
    s = np.where((s < 0) | (s > n), np.mod(s, n), s)
    i0 = np.minimum(np.floor(s).astype(np.int64), n - 1)
    f = (s - i0)[..., None]
    return x[i0] * (1.0 - f) + x[i0 + 1] * f


def _reference_at(ref: np.ndarray, s: np.ndarray, upsample: int, coef: np.ndarray | None = None) -> np.ndarray:
    """The reference ``ref (N_STEPS, D)`` at continuous times ``s`` (steps): linear for upsample 1, trigonometric otherwise."""
    if upsample == 1:
        return _linear_at(ref, s)
    return _trig_eval(_trig_coefficients(ref) if coef is None else coef, s)


def _fields_at(field: np.ndarray, s: np.ndarray, upsample: int) -> np.ndarray:
    """A field on the grid ``field (N_STEPS, D)`` at continuous times ``s``, same interpolation as the reference."""
    return _reference_at(field, s, upsample)


# ---------------------------------------------------------------------------
# core: dynamic programming (eq. 11-14) and continuous step (eq. 15-17)
# ---------------------------------------------------------------------------


def _tie_order(max_step: int) -> np.ndarray:
    """Back-pointer preference on ties: the diagonal (advance ``max_step / 2``) first, then by distance from it."""
    return np.array(sorted(range(max_step + 1), key=lambda k: (abs(2 * k - max_step), k)))


def _window_buffers(b: int, length: int, width: int) -> list[np.ndarray]:
    """Scratch arrays for :func:`_window_min`."""
    bufs, w = [], 1
    while 2 * w <= width:
        length -= w
        bufs.append(np.empty((b, length)))
        w *= 2
    return bufs


def _window_min(prev: np.ndarray, width: int, bufs: list[np.ndarray]) -> np.ndarray:
    """``out[:, j] = min(prev[:, j : j + width])`` for ``prev (B, R + width - 1)``, by doubling windows.

    ``bufs`` from :func:`_window_buffers` (for at least ``prev``'s length) hold the intermediate minima.
    """
    cur, w = prev, 1
    for buf in bufs:
        n = cur.shape[1] - w
        out = buf[:, :n]
        np.minimum(cur[:, :n], cur[:, w:], out=out)
        cur = out
        w *= 2
    r_len = prev.shape[1] - width + 1
    if w == width:
        return cur[:, :r_len]
    return np.minimum(cur[:, :r_len], cur[:, width - w : width - w + r_len])


def _dp(cost: np.ndarray, max_step: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-cost monotonic path through cost matrices (eq. 12-14).

    Parameters
    ----------
    cost : ndarray, shape (B, M, R) or (M, R)
        ``cost[b, m, r]`` = local error of pattern step ``m`` matched to
        reference index ``r``. Requires ``R - 1 <= max_step (M - 1)``.
    max_step : int, default 2
        Largest advance of the reference index per pattern step: 2 is eq. 13
        (``r[m-1] <= r[m] <= r[m-1] + 2``); ``2 U`` is the same slope bound when
        the reference is sampled ``U`` times denser.

    Returns
    -------
    total : ndarray, shape (B,) (or a float for 2-D input)
        Sum of ``cost`` along the optimal path from ``(0, 0)`` to ``(M-1, R-1)``
        whose reference index advances by 0 .. max_step per pattern step; the
        end-point window of eq. 14 is implied.
    path : ndarray, shape (B, M) (or (M,)), int64
        The optimal ``r[m]``. Ties prefer the diagonal step (for eq. 13: then
        staying, then skipping).
    """
    cost = np.asarray(cost, dtype=np.float64)
    single = cost.ndim == 2
    c = cost[None] if single else cost
    b, m_len, r_len = c.shape
    if r_len - 1 > max_step * (m_len - 1):
        raise fail("cost", f"a cost matrix with R - 1 <= {max_step} (M - 1)", f"shape {cost.shape}")
    total, path = _dp_mbr(c.transpose(1, 0, 2), max_step)
    return (float(total[0]), path[0]) if single else (total, path)


_SMALL_BATCH = 2  # a single pair: the DP with the fewest numpy calls, backtrack in plain Python


def _dp_mbr(c: np.ndarray, max_step: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_dp` on costs laid out ``(M, B, R)`` (one block per pattern step); returns (B,), (B, M)."""
    m_len, b, r_len = c.shape
    pad = max_step
    width = max_step + 1
    if max_step == 2 and b < _SMALL_BATCH:  # eq. 13 for a few pairs: fewest numpy calls per step
        acc = np.full((m_len, b, r_len + 2), np.inf)
        acc[0, :, 2] = c[0, :, 0]
        tmp = np.empty((b, r_len))
        for m in range(1, m_len):
            prev = acc[m - 1]
            np.minimum(prev[:, 2:], prev[:, 1:-1], out=tmp)
            np.minimum(tmp, prev[:, :-2], out=tmp)
            np.add(tmp, c[m], out=acc[m, :, 2:])
        return acc[-1, :, -1].copy(), _backtrack_small(acc, _tie_order(max_step), r_len)
    acc = np.empty((m_len, b, r_len + 2 * pad))  # left pad: r < 0; right pad: strip of inf past the band
    acc[:, :, :pad] = np.inf
    acc[0, :, pad:] = np.inf
    acc[0, :, pad] = c[0, :, 0]
    bufs = _window_buffers(b, r_len + pad, width)
    for m in range(1, m_len):
        lo = max(0, r_len - 1 - max_step * (m_len - 1 - m))  # eq. 14: cells from which the end is reachable
        hi = min(r_len - 1, max_step * m)  # cells reachable from the start
        best = _window_min(acc[m - 1, :, lo : hi + pad + 1], width, bufs)
        np.add(best, c[m, :, lo : hi + 1], out=acc[m, :, pad + lo : pad + hi + 1])
        acc[m, :, pad + hi + 1 : 2 * pad + hi + 1] = np.inf
    back = _backtrack_small if b < _SMALL_BATCH else _backtrack
    return acc[-1, :, pad + r_len - 1].copy(), back(acc, _tie_order(max_step), r_len)


def _backtrack(acc: np.ndarray, order: np.ndarray, r_len: int) -> np.ndarray:
    """Optimal paths from the accumulated costs ``acc (M, B, R + 2 pad)``, vectorised over B."""
    m_len, b, _ = acc.shape
    pad = order.size - 1
    path = np.empty((b, m_len), np.int64)
    r = np.full(b, r_len - 1, np.int64)
    path[:, -1] = r
    rows = np.arange(b)[:, None]
    for m in range(m_len - 1, 0, -1):
        cand = acc[m - 1][rows, (r[:, None] + pad) - order]
        r = r - order[np.argmin(cand, axis=1)]
        path[:, m - 1] = r
    return path


def _backtrack_small(acc: np.ndarray, order: np.ndarray, r_len: int) -> np.ndarray:
    """Same as :func:`_backtrack` in plain Python on the few candidate cells (faster for a few pairs)."""
    m_len, b, _ = acc.shape
    pad = order.size - 1
    ks = order.tolist()
    path = np.empty((b, m_len), np.int64)
    for i in range(b):
        r = r_len - 1
        out = [r] * m_len
        for m in range(m_len - 1, 0, -1):
            row = acc[m - 1, i, r : r + pad + 1].tolist()  # padded column r + pad - k holds r - k
            best_k, best = ks[0], row[pad - ks[0]]
            for k in ks[1:]:
                v = row[pad - k]
                if v < best:
                    best_k, best = k, v
            r -= best_k
            out[m - 1] = r
        path[i] = out
    return path


@dataclass(frozen=True)
class _Grid:
    """The reference on the grid searched by the continuous step, with the products it needs.

    ``rows (R, D)``: reference samples at grid times ``j / factor`` (steps);
    ``norm (R,)``: ``|rows|^2``; ``cross (R-1,)``: ``rows[j+1] . rows[j]``;
    ``diff2 (R-1,)``: ``|rows[j+1] - rows[j]|^2``.
    """

    rows: np.ndarray
    norm: np.ndarray
    cross: np.ndarray
    diff2: np.ndarray
    factor: int

    @classmethod
    def of(cls, rows: np.ndarray, factor: int) -> _Grid:
        norm = np.einsum("rd,rd->r", rows, rows)
        cross = np.einsum("rd,rd->r", rows[1:], rows[:-1])
        return cls(rows, norm, cross, norm[1:] - 2.0 * cross + norm[:-1], factor)


_SIDES = np.array([-1, 1])[:, None, None]  # interval [j-1, j] (d = d[j-1]) and [j, j+1] (d = d[j]), eq. 15-16


def _continuous_step(grid: _Grid, gram: np.ndarray, pnorm: np.ndarray, center: np.ndarray,
                     mpos: np.ndarray, lam: float) -> np.ndarray:
    """Closed-form optimal sub-sample reference time on both intervals around ``center`` (eq. 15-17).

    Parameters
    ----------
    grid : _Grid
        The reference samples (spacing ``1 / grid.factor`` steps) and their products.
    gram : ndarray, shape (B, M, R)
        ``pattern[m] . grid.rows[j]``.
    pnorm : ndarray, shape (B, M)
        ``|pattern[m]|^2`` (not needed by the comparison; kept for the signature).
    center : ndarray, shape (B, M), int
        Grid index ``j`` around which the two intervals ``[j-1, j]`` and ``[j, j+1]`` are searched.
    mpos : ndarray, shape (M,)
        Time of pattern row ``m`` in grid units.
    lam : float
        Trade-off per grid unit^2.

    Returns
    -------
    ndarray, shape (B, M)
        Optimal times in grid units (the better of the two intervals, eq. 17).
    """
    b, m_len, r_len = gram.shape
    flat = gram.reshape(-1)
    base = np.arange(0, b * m_len * r_len, r_len).reshape(b, m_len)
    j = center
    q = np.minimum(np.maximum(j + _SIDES, 0), r_len - 1)  # (2, B, M); an interval past either end degenerates to [j, j]
    lo = np.minimum(np.minimum(j, q), r_len - 2)  # left end of each interval
    gj = flat[base + j]
    # e = pattern[m] - rows[j]; d = side (rows[q] - rows[j]);
    # d.e = side (p.rows[q] - p.rows[j] - rows[q].rows[j] + |rows[j]|^2)
    de = _SIDES * (flat[base + q] - gj - grid.cross[lo] + grid.norm[j])
    dd = grid.diff2[lo]
    num = j * dd + lam * mpos + de
    if lam > 0:  # then lam + |d|^2 > 0
        s_opt = num / (lam + dd)  # eq. 17
    else:  # lam = 0 and a flat interval: any time in it is optimal, keep j
        denom = lam + dd
        s_opt = np.divide(num, denom, out=np.broadcast_to(j, num.shape).astype(np.float64), where=denom > 0)
    s_opt = np.minimum(np.maximum(s_opt, np.minimum(j, q)), np.maximum(j, q))
    u = s_opt - j
    err = u * (u * dd - 2.0 * de) + lam * (s_opt - mpos) ** 2  # minus the common |e|^2
    return np.where(err[1] < err[0], s_opt[1], s_opt[0])


def _best_sample(grid: _Grid, gram: np.ndarray, start: np.ndarray, mpos: np.ndarray, lam: float, width: int,
                 table: np.ndarray | None = None) -> np.ndarray:
    """Index of the grid sample minimising ``|p[m] - rows[j]|^2 + lam (j - mpos)^2`` for ``|j - start| <= width``.

    ``gram (B, M, R)``, ``start (B, M)`` int; ``table`` the precomputed
    ``|rows[j]|^2 + lam (j - mpos[m])^2`` (M, R), if at hand; returns (B, M) int64.
    """
    b, m_len, r_len = gram.shape
    if table is None:
        table = grid.norm[None, :] + lam * (np.arange(r_len)[None, :] - mpos[:, None]) ** 2  # (M, R), |p|^2 dropped
    cand = np.minimum(np.maximum(start[..., None] + np.arange(-width, width + 1), 0), r_len - 1)  # clipped duplicates are harmless
    f = table.reshape(-1)[(np.arange(0, m_len * r_len, r_len)[:, None] + cand)]
    f -= 2.0 * gram.reshape(-1)[np.arange(0, b * m_len * r_len, r_len).reshape(b, m_len, 1) + cand]
    return np.minimum(np.maximum(start - width + np.argmin(f, axis=-1), 0), r_len - 1)


def _local_cost_matrix(gram: np.ndarray, pnorm: np.ndarray, rnorm: np.ndarray, lam: float,
                       mpos: np.ndarray | None = None) -> np.ndarray:
    """``E_d(m, r) = |ref[r] - pat[m]|^2 + lam (r - mpos[m])^2`` (eq. 11), shape (B, M, R).

    ``mpos`` (default ``arange(M)``) is the time of pattern row ``m`` in reference grid units.
    """
    m_len, r_len = gram.shape[1:]
    mpos = np.arange(m_len) if mpos is None else mpos
    table = rnorm[None, :] + lam * (np.arange(r_len)[None, :] - mpos[:, None]) ** 2  # (M, R)
    cost = gram * -2.0
    cost += pnorm[:, :, None]
    cost += table  # the expanded square may round a few ulp below zero; harmless for the DP
    return cost


_BLOCK_BYTES = 6_000_000
"""Working-set target per block of pairs: large batches are processed in blocks whose
cost matrices stay cache-sized (faster than one huge array; no loop over single pairs)."""
_MAX_BLOCK = 128
"""Largest block of pairs (larger blocks make OpenBLAS split the products over threads, which
was slower than single-threaded blocks in scripts/bench_correspondence.py)."""


def _kernel() -> Any:
    """The compiled :func:`vision_motion._correspondence_kernel.solve_local`, or None (numba missing or disabled)."""
    return compiled("_correspondence_kernel", "solve_local") if _ENGINE == "numba" else None


_ENGINE = "numba"
"""Implementation of the default path: "numba" (compiled, :mod:`vision_motion._correspondence_kernel`)
or "numpy" (vectorised over the batch; the readable reference, and the fallback without numba)."""


def _solve(ref: np.ndarray, pats: np.ndarray, lam: float, upsample: int, method: str = "local",
           tau_modes: int = 0) -> tuple[np.ndarray, ...]:
    """:func:`_solve_block` over blocks of the batch; same arguments and results."""
    if (upsample == 1 or method == "local") and _kernel():
        return _solve_compiled(ref, pats, lam, upsample, tau_modes)
    b = pats.shape[0]
    cells = N_STEPS * ((N_STEPS - 1) * upsample + 1 + 4 * upsample) * 8
    if method == "dense":
        cells *= upsample
    block = int(min(_MAX_BLOCK, max(16, _BLOCK_BYTES // cells)))
    if b <= block:
        return _solve_block(ref, pats, lam, upsample, method, tau_modes)
    parts = [_solve_block(ref, pats[i : i + block], lam, upsample, method, tau_modes) for i in range(0, b, block)]
    return tuple(np.concatenate(arrs, axis=0) for arrs in zip(*parts))


def _solve_block(ref: np.ndarray, pats: np.ndarray, lam: float, upsample: int, method: str = "local",
                 tau_modes: int = 0) -> tuple[np.ndarray, ...]:
    """Correspondence of flattened cycles.

    Parameters
    ----------
    ref : ndarray, shape (N_STEPS, D); pats : ndarray, shape (B, N_STEPS, D)
    lam : float, per step^2; upsample : int
    method : {"local", "reference", "dense"}
        How the ``upsample`` times denser cycle is used (ignored for upsample 1):
        "local" (default) -- the DP of eq. 11-14 on the 21 samples, then the
        continuous step on the dense reference within the paper's two intervals
        [r - 1, r + 1]: the best dense sample, then eq. 17 on its two dense
        intervals; "reference" -- the DP steps through the 21 pattern rows and
        matches them to the dense reference samples (slope bound of eq. 13 at
        1/U-step resolution), then eq. 17 on the dense intervals; "dense" -- DP
        and continuous step with both cycles dense (slowest). With the smooth
        time map all three are equally accurate (scripts/fig4_correspondence.py);
        "local" is the fastest and recovers the footnote-3 warp best.
    tau_modes : int
        Smooth the time map (see :func:`_finish`); 0 = off.

    Returns
    -------
    tau (B, N), xi (B, N, D), cost (B,), path (B, N) int64
    """
    u = upsample
    if method == "dense" and u > 1:
        return _solve_dense(ref, pats, lam, u, tau_modes)
    pnorm = np.einsum("bmd,bmd->bm", pats, pats)
    mpos = np.arange(N_STEPS) * float(u)
    key = np.ascontiguousarray(ref, dtype=np.float64).tobytes()
    grid, coef = _reference_grid(key, u)
    gram = _rows_dot(pats, grid.rows)  # (B, N, (N-1) u + 1)
    if u == 1 or method == "local":
        cost = gram[:, :, ::u] * -2.0
        cost += pnorm[:, :, None]
        cost += _tables(key, u, lam)[0]  # eq. 11; the expanded square may round a few ulp below zero
        total, path = _dp(cost)
        center = path if u == 1 else _best_sample(grid, gram, path * u, mpos, lam / u**2, u, _tables(key, u, lam)[1])
    else:
        cost = _local_cost_matrix(gram, pnorm, grid.norm, lam / u**2, mpos)
        total, center = _dp(cost, max_step=2 * u)
        path = np.rint(center / u).astype(np.int64)
    s = _continuous_step(grid, gram, pnorm, center, mpos, lam / u**2) / u
    return _finish(ref, pats, s, total, path, u, tau_modes, coef)


def _solve_compiled(ref: np.ndarray, pats: np.ndarray, lam: float, u: int, tau_modes: int) -> tuple[np.ndarray, ...]:
    """:func:`_solve_block` (``method="local"``) by the compiled kernel; same arguments and results."""
    ref = np.ascontiguousarray(ref, dtype=np.float64)
    key = ref.tobytes()
    grid, coef = _reference_grid(key, u)
    coarse, dense = _tables(key, u, lam)
    if coef is None:
        coef_re = coef_im = np.zeros((1, ref.shape[1]))
    else:
        coef_re, coef_im = np.ascontiguousarray(coef.real), np.ascontiguousarray(coef.imag)
    proj = _sine_projector(tau_modes) if tau_modes else np.zeros((N_STEPS, N_STEPS))
    arrays = (pats, ref, grid.rows, grid.norm, grid.cross, grid.diff2, coarse, dense, coef_re, coef_im, proj)
    return _kernel()(*map(_read_only, arrays), float(lam), int(u), bool(tau_modes))


def _read_only(x: np.ndarray) -> np.ndarray:
    """A C-contiguous float64 read-only view (one compiled signature for every call; inputs never modified)."""
    out = np.ascontiguousarray(x, dtype=np.float64).view()
    out.flags.writeable = False
    return out


def _rows_dot(x: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``x (B, M, D) . rows (R, D)`` -> (B, M, R) as one matrix product (not B small ones)."""
    b, m_len, d = x.shape
    return (x.reshape(b * m_len, d) @ rows.T).reshape(b, m_len, rows.shape[0])


@functools.lru_cache(maxsize=64)
def _tables(key: bytes, u: int, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Pattern-independent parts of the errors (cached with the reference grid):
    ``|ref[r]|^2 + lam (r - m)^2`` on the 21 samples (N, N), and the same on the
    dense grid with ``lam / u^2`` (N, (N-1) u + 1) for the dense-sample search."""
    grid, _ = _reference_grid(key, u)
    m = np.arange(N_STEPS)
    coarse = grid.norm[::u][None, :] + lam * (m[None, :] - m[:, None]) ** 2.0
    r = np.arange(grid.rows.shape[0])
    dense = grid.norm[None, :] + (lam / u**2) * (r[None, :] - u * m[:, None]) ** 2.0
    coarse.setflags(write=False)
    dense.setflags(write=False)
    return coarse, dense


@functools.lru_cache(maxsize=32)
def _reference_grid(key: bytes, u: int) -> tuple[_Grid, np.ndarray | None]:
    """The reference's dense grid and trigonometric coefficients (cached: a model corresponds many
    patterns to one reference). ``key`` is the reference's (N_STEPS, D) float64 bytes."""
    ref = np.frombuffer(key, dtype=np.float64).reshape(N_STEPS, -1)
    grid = _Grid.of(ref.copy() if u == 1 else _trig_matrix(u) @ ref, u)
    for arr in (grid.rows, grid.norm, grid.cross, grid.diff2):
        arr.setflags(write=False)
    coef = None if u == 1 else _trig_coefficients(ref)
    if coef is not None:
        coef.setflags(write=False)
    return grid, coef


def _finish(ref: np.ndarray, pats: np.ndarray, s: np.ndarray, total: np.ndarray, path: np.ndarray, u: int,
            tau_modes: int = 0, coef: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """Fix the ends (eq. 7), enforce monotonicity (eq. 6) and compute the spatial shifts (eq. 15).

    With ``tau_modes = K > 0`` the temporal shifts are first replaced by their
    least-squares projection onto ``sin(pi j t / (N-1))``, ``j = 1..K`` (a smooth
    time map with fixed ends); ``xi`` is then the residual against that map, so
    the grid identity ``pattern = reference(t + tau) + xi`` still holds exactly.
    """
    s[:, 0] = 0.0
    s[:, -1] = N_STEPS - 1.0
    s = np.maximum.accumulate(s, axis=1)
    tau = s - np.arange(N_STEPS)[None, :]
    if tau_modes:
        tau = tau @ _sine_projector(tau_modes)
        s = np.maximum.accumulate(np.minimum(np.maximum(np.arange(N_STEPS) + tau, 0.0), N_STEPS - 1.0), axis=1)
        tau = s - np.arange(N_STEPS)[None, :]
    tau[:, 0] = 0.0
    tau[:, -1] = 0.0
    xi = pats - _reference_at(ref, s, u, coef)
    return tau, xi, total, path



@functools.lru_cache(maxsize=None)
def _sine_projector(k: int) -> np.ndarray:
    """Least-squares projection (N, N) onto sin(pi j m / (N-1)), j = 1..k (zero at both ends)."""
    m = np.arange(N_STEPS)
    basis = np.sin(np.pi * np.outer(m, np.arange(1, k + 1)) / (N_STEPS - 1))
    proj = basis @ np.linalg.pinv(basis)
    proj.setflags(write=False)
    return proj


def _solve_dense(ref: np.ndarray, pats: np.ndarray, lam: float, u: int, tau_modes: int = 0) -> tuple[np.ndarray, ...]:
    """Everything (DP and continuous step) on the ``u`` times denser trigonometric resampling."""
    mat = _trig_matrix(u)
    grid = _Grid.of(mat @ ref, u)
    pat_g = np.matmul(mat, pats)
    pnorm = np.einsum("bmd,bmd->bm", pat_g, pat_g)
    gram = _rows_dot(pat_g, grid.rows)
    lam_g = lam / u**2
    total, path_g = _dp(_local_cost_matrix(gram, pnorm, grid.norm, lam_g))
    s_g = _continuous_step(grid, gram, pnorm, path_g, np.arange(grid.rows.shape[0], dtype=np.float64), lam_g)
    s_g = np.maximum.accumulate(s_g, axis=1)
    path = np.rint(path_g[:, ::u] / u).astype(np.int64)
    return _finish(ref, pats, s_g[:, ::u] / u, total / u, path, u, tau_modes)


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------


def correspond(reference: Pattern | np.ndarray, pattern: Pattern | np.ndarray, lam: float = DEFAULT_LAMBDA, *,
               upsample: int = DEFAULT_UPSAMPLE, tau_modes: int = DEFAULT_TAU_MODES) -> Correspondence:
    """Spatio-temporal correspondence of ``pattern`` to ``reference`` (eq. 2-3, 11-17).

    Parameters
    ----------
    reference, pattern : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
        Closed cycles in hip-head units.
    lam : float, default DEFAULT_LAMBDA
        Space-time trade-off of eq. 11 in (hip-head units / step)^2 (>= 0).
        Small: differences are explained by temporal shifts where possible;
        large: by spatial shifts.
    upsample : int, default DEFAULT_UPSAMPLE
        Run the correspondence on the cycle resampled this many times denser
        (periodic trigonometric interpolation); 1 = the paper's algorithm on the
        21 samples. Pass the same value to :func:`warp`.
    tau_modes : int, default DEFAULT_TAU_MODES
        Smooth time map: the temporal shifts are projected onto this many sine
        modes ``sin(pi j t / 20)`` (fixed ends) before the spatial shifts are
        computed; 0 = the raw result of eq. 17 (the paper). Smooth maps make
        the 21-step fields describe the movement between the steps far better
        (``scripts/fig4_correspondence.py``).

    Returns
    -------
    Correspondence
        ``tau (N_STEPS,)`` in steps (``tau[0] = tau[-1] = 0``, ``t + tau``
        non-decreasing), ``xi (N_STEPS, N_MARKERS, 2)`` in hip-head units, the
        path cost of eq. 12 (on the dense grid divided by ``upsample``, i.e. per
        step), the discrete path ``r[m]`` (rounded to the 21-step grid) and ``lam``.

    Examples
    --------
    >>> from vision_motion.correspondence import _demo_patterns
    >>> ref, pat = _demo_patterns()
    >>> c = correspond(ref, pat, lam=0.01)
    >>> c.tau.shape, c.xi.shape
    ((21,), (21, 12, 2))
    """
    lam = _check_lam(lam)
    upsample = _check_upsample(upsample)
    tau_modes = _check_tau_modes(tau_modes)
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    pat = _points(pattern, "pattern").reshape(1, N_STEPS, _DIM)
    tau, xi, cost, path = _solve(ref, pat, lam, upsample, tau_modes=tau_modes)
    return Correspondence(tau=tau[0], xi=xi[0].reshape(N_STEPS, N_MARKERS, 2), cost=float(cost[0]), path=path[0], lam=lam)


def correspond_batch(reference: Pattern | np.ndarray, patterns: Sequence[Pattern] | np.ndarray,
                     lam: float = DEFAULT_LAMBDA, *, upsample: int = DEFAULT_UPSAMPLE,
                     tau_modes: int = DEFAULT_TAU_MODES) -> CorrespondenceBatch:
    """Correspondences of ``B`` patterns to one reference at once (vectorised over the batch).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    patterns : list of Pattern or ndarray, shape (B, N_STEPS, N_MARKERS, 2)
    lam, upsample, tau_modes : see :func:`correspond`.

    Returns
    -------
    CorrespondenceBatch
        ``batch[i]`` equals ``correspond(reference, patterns[i], lam)``.
    """
    lam = _check_lam(lam)
    upsample = _check_upsample(upsample)
    tau_modes = _check_tau_modes(tau_modes)
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    pats = _points_batch(patterns, "patterns")
    b = pats.shape[0]
    tau, xi, cost, path = _solve(ref, pats.reshape(b, N_STEPS, _DIM), lam, upsample, tau_modes=tau_modes)
    return CorrespondenceBatch(tau=tau, xi=xi.reshape(b, N_STEPS, N_MARKERS, 2), cost=cost, path=path, lam=lam, upsample=upsample)


def _warp_arrays(ref: np.ndarray, tau: np.ndarray, xi: np.ndarray, upsample: int) -> np.ndarray:
    """``ref(t + tau(t)) + xi(t)`` on the grid; ref (N, D), tau (..., N), xi (..., N, D)."""
    s = np.arange(N_STEPS) + tau
    return _reference_at(ref, s, upsample) + xi


def warp(reference: Pattern | np.ndarray, correspondence: Correspondence, *,
         upsample: int = DEFAULT_UPSAMPLE) -> Pattern:
    """Evaluate ``reference(t + tau(t)) + xi(t)`` on the 21-step grid (eq. 2-3).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    correspondence : Correspondence
    upsample : int, default DEFAULT_UPSAMPLE
        As used in :func:`correspond`: 1 = linear interpolation of the reference
        (eq. 15), > 1 = periodic trigonometric interpolation.

    Returns
    -------
    Pattern
        The warped reference; equals the corresponded pattern on the grid.
    """
    upsample = _check_upsample(upsample)
    if not isinstance(correspondence, Correspondence):
        raise fail("correspondence", "a Correspondence (from correspond)", type(correspondence).__name__)
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    out = _warp_arrays(ref, correspondence.tau, correspondence.xi.reshape(N_STEPS, _DIM), upsample)
    label = reference.label if isinstance(reference, Pattern) else None
    return Pattern(points=out.reshape(N_STEPS, N_MARKERS, 2), meta={"warped_reference": label, "upsample": upsample})


def warp_at(reference: Pattern | np.ndarray, correspondence: Correspondence, phases: np.ndarray, *,
            upsample: int = DEFAULT_UPSAMPLE) -> np.ndarray:
    """The warped reference at arbitrary phases of the cycle (for fine time grids and smooth video).

    Between the grid steps the fields are interpolated: for ``upsample=1``
    everything linearly (eq. 15); otherwise the time map ``t + tau(t)`` by a
    monotone cubic (PCHIP, so the warped time never runs backwards) and ``xi``
    and the reference trigonometrically (periodic). On the grid phases
    ``k / (N_STEPS - 1)`` this equals :func:`warp`. Phases outside [0, 1] wrap
    to the periodic continuation of the cycle.

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    correspondence : Correspondence
    phases : array_like, shape (n,)
        Phases in cycles (0 = first row, 1 = last row).
    upsample : int
        As used in :func:`correspond`.

    Returns
    -------
    ndarray, shape (n, N_MARKERS, 2)
        Hip-head units.
    """
    upsample = _check_upsample(upsample)
    if not isinstance(correspondence, Correspondence):
        raise fail("correspondence", "a Correspondence (from correspond)", type(correspondence).__name__)
    phases = check_array(phases, "phases", (None,))
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    n = N_STEPS - 1
    cycles = np.floor(phases)
    t = (phases - cycles) * n
    end = (t == 0) & (phases > 0)  # whole positive phases map to the last row of the previous cycle
    t[end] = n
    cycles[end] -= 1
    s = _time_map_at(correspondence.tau, t, upsample)
    xi = _fields_at(correspondence.xi.reshape(N_STEPS, _DIM), t, upsample)
    return (_reference_at(ref, s + cycles * n, upsample) + xi).reshape(-1, N_MARKERS, 2)


def _time_map_at(tau: np.ndarray, t: np.ndarray, upsample: int) -> np.ndarray:
    """``t + tau(t)`` for ``t`` in [0, N-1] steps: linear for upsample 1, else monotone cubic (PCHIP)."""
    grid = np.arange(N_STEPS, dtype=np.float64)
    if upsample == 1:
        return np.interp(t, grid, grid + tau)
    from scipy.interpolate import PchipInterpolator

    return PchipInterpolator(grid, np.maximum.accumulate(grid + tau))(t)


def _as_batch(correspondences: Any, upsample: int | None) -> CorrespondenceBatch:
    if isinstance(correspondences, CorrespondenceBatch):
        return correspondences
    if isinstance(correspondences, Correspondence):
        correspondences = [correspondences]
    if isinstance(correspondences, (list, tuple)) and correspondences and all(isinstance(c, Correspondence) for c in correspondences):
        return CorrespondenceBatch.from_list(correspondences, upsample=upsample)
    raise fail("correspondences", "a CorrespondenceBatch or a non-empty list of Correspondence", type(correspondences).__name__)


def _check_weights(weights: Any, n: int) -> np.ndarray:
    if isinstance(weights, Mapping):
        raise fail("weights", f"a sequence of {n} numbers (one per prototype)", "a mapping", "Order the weights like the correspondences.")
    try:
        w = np.asarray(weights, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise fail("weights", f"{n} numbers (one per prototype)", type(weights).__name__) from exc
    if w.ndim != 1 or w.shape[0] != n:
        raise fail("weights", f"{n} weights (one per prototype)", f"shape {w.shape}", "Give one weight per correspondence.")
    if not np.isfinite(w).all():
        raise fail("weights", "finite numbers", f"{int((~np.isfinite(w)).sum())} non-finite entries")
    return w


def combine(correspondences: CorrespondenceBatch | Sequence[Correspondence], weights: Any, *,
            upsample: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Linear combination of the fields (eq. 4) with the same weights for ``tau`` and ``xi``.

    Returns
    -------
    tau : ndarray, shape (N_STEPS,); xi : ndarray, shape (N_STEPS, N_MARKERS, 2)
        Where extrapolating weights (outside [0, 1]) would fold time back or
        run past the cycle, ``t + tau`` is kept in [0, N-1] and made
        non-decreasing (running maximum), so eq. 6-7 still hold; convex
        weights of valid fields never need this.
    """
    batch = _as_batch(correspondences, upsample)
    w = _check_weights(weights, len(batch))
    tau = w @ batch.tau
    xi = np.tensordot(w, batch.xi, axes=1)
    m = np.arange(N_STEPS)
    s = np.maximum.accumulate(np.minimum(np.maximum(m + tau, 0.0), N_STEPS - 1.0))
    tau = s - m
    tau[0] = tau[-1] = 0.0
    return tau, xi


def synthesize(reference: Pattern | np.ndarray, correspondences: CorrespondenceBatch | Sequence[Correspondence],
               weights: Any, *, upsample: int | None = None, label: str | None = None) -> Pattern:
    """Morph: warp the reference by the weighted sum of the prototypes' fields (eq. 4, 2-3).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
        The common reference the prototypes were corresponded to.
    correspondences : CorrespondenceBatch or list of P Correspondence
        Fields of the prototypes against ``reference``.
    weights : array_like, shape (P,)
        Any real weights: convex blends (non-negative, sum 1) interpolate,
        weights > 1 exaggerate a style. One-hot weights return the prototype.
    upsample : int, optional
        Interpolation of the reference (see :func:`warp`); defaults to the
        batch's ``upsample`` (or DEFAULT_UPSAMPLE for a list).
    label : str, optional
        Label of the returned pattern.

    Returns
    -------
    Pattern
        The synthesised cycle; ``meta["weights"]`` records the weights.
    """
    batch = _as_batch(correspondences, upsample)
    ups = _check_upsample(batch.upsample if upsample is None else upsample)
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    tau, xi = combine(batch, weights)
    out = _warp_arrays(ref, tau, xi.reshape(N_STEPS, _DIM), ups)
    w = np.asarray(weights, dtype=np.float64)
    return Pattern(points=out.reshape(N_STEPS, N_MARKERS, 2), label=label, meta={"weights": w.tolist(), "upsample": ups})


def centroid_reference(patterns: Sequence[Pattern] | np.ndarray, lam: float = DEFAULT_LAMBDA, *,
                       upsample: int = DEFAULT_UPSAMPLE, iterations: int = 1,
                       tau_modes: int = DEFAULT_TAU_MODES) -> tuple[Pattern, CorrespondenceBatch]:
    """The "centroid" reference of a set of prototypes (footnote 4) and their fields against it.

    Correspond all prototypes to the first one, move the reference to the
    average of the fields (``reference' = warp(p0, mean field)``), and express
    every prototype against the new reference; ``iterations > 1`` repeats the
    move from the new reference. One move suffices: for walk/run/limp x 5
    views the mean field against the reference drops from 0.90 steps / 0.033
    hip-head units (against the first prototype) to 0.057 / 0.0029, and a
    second move does not improve it (0.068 / 0.0022).

    Parameters
    ----------
    patterns : list of P Pattern or ndarray, shape (P, N_STEPS, N_MARKERS, 2)
    lam, upsample, tau_modes : see :func:`correspond`.
    iterations : int, default 1

    Returns
    -------
    reference : Pattern
        Label ``"centroid"``; ``meta`` records lam, upsample, iterations and the
        mean |tau| / |xi| of the fields after each move.
    batch : CorrespondenceBatch
        The P prototypes against the reference.
    """
    lam = _check_lam(lam)
    upsample = _check_upsample(upsample)
    tau_modes = _check_tau_modes(tau_modes)
    iterations = check_number(iterations, "iterations", low=1, high=10, integer=True)
    pats = _points_batch(patterns, "patterns")
    b = pats.shape[0]
    flat = pats.reshape(b, N_STEPS, _DIM)
    ref = flat[0]
    tau, xi, cost, path = _solve(ref, flat, lam, upsample, tau_modes=tau_modes)
    history = []
    for _ in range(iterations):
        ref = _warp_arrays(ref, tau.mean(0), xi.mean(0), upsample)
        tau, xi, cost, path = _solve(ref, flat, lam, upsample, tau_modes=tau_modes)
        history.append({"mean_abs_tau": float(np.abs(tau.mean(0)).mean()), "mean_abs_xi": float(np.abs(xi.mean(0)).mean())})
    log.debug("centroid reference: %s", history)
    reference = Pattern(points=ref.reshape(N_STEPS, N_MARKERS, 2), label="centroid",
                        meta={"lam": lam, "upsample": upsample, "iterations": iterations, "centring": history})
    batch = CorrespondenceBatch(tau=tau, xi=xi.reshape(b, N_STEPS, N_MARKERS, 2), cost=cost, path=path, lam=lam, upsample=upsample)
    return reference, batch


# ---------------------------------------------------------------------------
# naturalness of a combination (beyond the paper: Table I as a number)
# ---------------------------------------------------------------------------

NATURALNESS_THRESHOLD: float = 0.035
"""Score (hip-head units) above which :func:`naturalness` flags a combination.
Calibrated with ``scripts/table1_naturalness.py`` on walker prototypes (walk,
run, limp x 5 views, 50/50 blends): every same-style blend across views and
every different-style blend at one view scores <= 0.023, every different-style
blend at views >= 35 degrees apart >= 0.042."""

_TRUNK_NAMES = (("head", "hip"), ("left_shoulder", "right_shoulder"))


def _segment_groups() -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Index pairs (S, 2) of the skeleton, a bool mask of the trunk segments, and their names."""
    from .markers import MARKER_NAMES, SKELETON_SEGMENTS

    segs = np.array(SKELETON_SEGMENTS, dtype=np.int64)
    names = [f"{MARKER_NAMES[a]}-{MARKER_NAMES[b]}" for a, b in SKELETON_SEGMENTS]
    trunk = np.array([(MARKER_NAMES[a], MARKER_NAMES[b]) in _TRUNK_NAMES for a, b in SKELETON_SEGMENTS])
    return segs, trunk, names


@dataclass(frozen=True)
class Naturalness(Mapping):
    """How natural a linear combination of prototypes is expected to look (see :func:`naturalness`).

    Also a read-only mapping of its fields (``dict(result)`` is JSON-serialisable).

    Attributes
    ----------
    score : float
        ``sqrt(limb * trunk)`` in hip-head units; larger = less natural.
    natural : bool
        ``score <= threshold``.
    limb, trunk : float
        Largest RMS deviation over time (hip-head units) of a limb (arm and
        leg segments) / trunk (head-hip, shoulder line) segment's projected
        length in the morph from the weighted, time-aligned lengths of the
        prototypes.
    threshold : float
    segments : dict of str to float
        The deviation of every skeleton segment (hip-head units).
    reason : str
        One line for people: the numbers behind the verdict and the involved prototypes.
    """

    score: float
    natural: bool
    limb: float
    trunk: float
    threshold: float
    segments: dict
    reason: str = ""

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    @staticmethod
    def _keys() -> tuple[str, ...]:
        return ("score", "natural", "limb", "trunk", "threshold", "segments", "reason")


def naturalness(reference: Pattern | np.ndarray, correspondences: CorrespondenceBatch | Sequence[Correspondence],
                weights: Any, *, labels: Sequence[str] | None = None, upsample: int | None = None,
                threshold: float = NATURALNESS_THRESHOLD) -> Naturalness:
    """Expected naturalness of ``synthesize(reference, correspondences, weights)`` (Table I, beyond the paper).

    The paper finds that blends of one style across views, and of different
    styles at one view, look natural, while different styles at very different
    views give "geometrical distortions, like periodic contractions of
    individual limbs" and a strange rotation of the upper body (section 5.3,
    Table I). This indicator measures exactly those distortions on the 21-step
    morph: every skeleton segment's projected length is compared with the
    weighted lengths of the involved prototypes at the corresponding times
    (each prototype's time aligned to the morph's through the temporal
    shifts). A style blend changes limb lengths (knee and elbow bends differ)
    but keeps the trunk; a view blend changes the trunk's projection (an
    intermediate view) but keeps the limbs; only when both change does the
    morph stop being the view of one body. The score is the geometric mean
    of the worst limb and the worst trunk deviation.

    Parameters
    ----------
    reference, correspondences, weights, upsample
        As for :func:`synthesize`.
    labels : sequence of str, optional
        Names of the prototypes, for the ``reason`` text.
    threshold : float, default NATURALNESS_THRESHOLD

    Returns
    -------
    Naturalness

    Examples
    --------
    >>> import numpy as np
    >>> from vision_motion import walker_pattern
    >>> from vision_motion.correspondence import centroid_reference, naturalness
    >>> protos = [walker_pattern("walk"), walker_pattern("run", azimuth=25.0, elevation=0.0),
    ...           walker_pattern("limp", azimuth=0.0, elevation=25.0)]
    >>> ref, batch = centroid_reference(protos)
    >>> naturalness(ref, batch, [0.0, 0.5, 0.5]).natural
    False
    """
    batch = _as_batch(correspondences, upsample)
    ups = _check_upsample(batch.upsample if upsample is None else upsample)
    threshold = check_number(threshold, "threshold", low=0.0)
    w = _check_weights(weights, len(batch))
    names = [f"prototype {i}" for i in range(len(batch))] if labels is None else [str(v) for v in labels]
    if len(names) != len(batch):
        raise fail("labels", f"{len(batch)} names (one per prototype)", f"{len(names)} names")
    involved = " + ".join(f"{w[i]:g} {names[i]}" for i in np.flatnonzero(w != 0))
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    tau_c, xi_c = combine(batch, w)
    morph = _warp_arrays(ref, tau_c, xi_c.reshape(N_STEPS, _DIM), ups).reshape(N_STEPS, N_MARKERS, 2)
    protos = _warp_arrays(ref, batch.tau, batch.xi.reshape(len(batch), N_STEPS, _DIM), ups).reshape(-1, N_STEPS, N_MARKERS, 2)
    segs, trunk, seg_names = _segment_groups()

    def lengths(x: np.ndarray) -> np.ndarray:  # (..., N, P, 2) -> (..., N, S)
        return np.linalg.norm(x[..., segs[:, 1], :] - x[..., segs[:, 0], :], axis=-1)

    m = np.arange(N_STEPS, dtype=np.float64)
    u = m + tau_c  # reference time of each morph step
    used = np.flatnonzero(w != 0)
    expected = np.zeros((N_STEPS, segs.shape[0]))
    lp_all = lengths(protos)
    for p in used:  # loop over the few weighted prototypes, not over cells
        t_p = np.interp(u, m + batch.tau[p], m)  # prototype time at the same reference time
        lp = lp_all[p]
        expected += w[p] * np.stack([np.interp(t_p, m, lp[:, k]) for k in range(segs.shape[0])], axis=1)
    dev = np.sqrt(((lengths(morph) - expected) ** 2).mean(axis=0))  # hip-head units
    limb = float(dev[~trunk].max()) if (~trunk).any() else 0.0
    trunk_dev = float(dev[trunk].max()) if trunk.any() else 0.0
    score = float(np.sqrt(limb * trunk_dev))
    natural = bool(score <= threshold)
    verdict = "natural" if natural else "flagged: limbs and trunk both distorted (styles and views far apart)"
    reason = (f"{verdict}; score {score:.3f} (limb {limb:.3f} x trunk {trunk_dev:.3f} hip-head units) "
              f"{'<=' if natural else '>'} {threshold:g}: {involved}")
    return Naturalness(score=score, natural=natural, limb=limb, trunk=trunk_dev, threshold=threshold,
                       segments={n: float(d) for n, d in zip(seg_names, dev)}, reason=reason)


def _demo_patterns() -> tuple[np.ndarray, np.ndarray]:
    """Two smooth synthetic cycles (a time warp plus a small spatial change) for examples."""
    t = np.linspace(0.0, 1.0, N_STEPS)
    warped = t + 0.05 * np.sin(2 * np.pi * t)
    ph = np.arange(N_MARKERS)[:, None] * 0.3 + np.array([0.0, 1.3])[None, :]
    amp = 0.2 + 0.02 * np.arange(N_MARKERS)[:, None]

    def cyc(u: np.ndarray, k: float) -> np.ndarray:
        return amp * np.sin(2 * np.pi * u[:, None, None] + ph) + k * 0.05 * np.cos(4 * np.pi * u[:, None, None] + ph)

    return cyc(t, 1.0), cyc(warped, 1.2)
