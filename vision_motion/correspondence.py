"""Spatio-temporal correspondence between gait cycles and motion morphing.

Giese & Poggio (2000), sections 3-4 and the Appendix (eq. 11-17). A *pattern*
``x2`` is expressed against a *reference* ``x1`` by temporal shifts ``tau`` and
spatial shifts ``xi`` (eq. 2-3)::

    pattern(t) = reference(t + tau(t)) + xi(t)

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

The local error is ``E_d(m, r) = |ref[r] - pat[m]|^2 + lam (r - m)^2``
(eq. 11, ``T = 1`` step) and the path cost is its sum over ``m`` (eq. 12).
The continuous step (eq. 15-17) then finds, for every ``m``, the optimal
sub-step reference time ``s[m] = m + tau[m]`` on the two interpolation intervals
``[r-1, r]`` and ``[r, r+1]`` in closed form and keeps the better one;
``xi[m] = pat[m] - ref(s[m])``. ``tau[0] = tau[N-1] = 0`` and ``t + tau(t)`` is
non-decreasing (eq. 6-7) in every result.

Units
-----
Time in steps of the closed 21-step grid (row ``k`` = phase ``k / 20``), space in
hip-head units (the units of :class:`~vision_motion.containers.Pattern`).
``lam`` therefore has units of (hip-head units / step)^2: a temporal shift of
one step costs as much as a spatial displacement of ``sqrt(lam)`` hip-head
units summed in quadrature over the 12 points x 2 coordinates.

Accuracy option ``upsample``
----------------------------
With ``upsample=1`` the algorithm is exactly the paper's: dynamic programming on
the 21 samples, continuous step on their linear interpolation (eq. 15-16), and
:func:`warp` evaluates the reference by the same linear interpolation. With
``upsample=U > 1`` both cycles are first resampled ``U`` times denser by
periodic trigonometric (band-limited Fourier) interpolation of the closed
cycle (rows ``0 .. N-2``; the last row repeats the first), the same algorithm
runs on the dense grid with ``lam / U**2`` (so ``lam`` keeps its units), and
the fields are read back on the 21-step grid. :func:`warp` and
:func:`synthesize` then evaluate the reference with the trigonometric
interpolant, so ``warp(reference, correspond(reference, p))`` reproduces ``p``
exactly on the grid for every ``upsample``; pass the same ``upsample`` to
both (the defaults agree).

Examples
--------
>>> import numpy as np
>>> from vision_motion import correspond, warp
>>> from vision_motion.correspondence import _demo_patterns
>>> ref, pat = _demo_patterns()
>>> c = correspond(ref, pat)
>>> bool(np.allclose(warp(ref, c).points, pat))
True
>>> c.tau[0], c.tau[-1]
(0.0, 0.0)
"""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._log import get_logger
from ._validation import check_array, check_number, fail
from .containers import N_STEPS, Correspondence, Pattern
from .markers import N_MARKERS

log = get_logger(__name__)

DEFAULT_LAMBDA: float = 0.01
"""Default space-time trade-off ``lam`` of eq. 11, in (hip-head units / step)^2.

Calibrated on the synthetic walker (``scripts/fig4_correspondence.py``,
``scripts/fig5_limp_warp.py``): substantial temporal *and* spatial shifts for
different styles, accurate re-warping of every prototype pair, and a pure time
warp (walk vs. limp) recovered almost entirely as temporal shift."""

DEFAULT_UPSAMPLE: int = 4
"""Default densification factor of the cycle for the correspondence (see the
module docstring); 1 = the paper's algorithm on the 21 samples."""

MAX_UPSAMPLE: int = 16
"""Largest accepted ``upsample``."""

_DIM = N_MARKERS * 2  # flattened spatial dimension of one posture


# ---------------------------------------------------------------------------
# container
# ---------------------------------------------------------------------------


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, copy=True)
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
    return check_array(obj, name, (N_STEPS, N_MARKERS, 2))


def _points_batch(obj: Any, name: str) -> np.ndarray:
    """(B, N_STEPS, N_MARKERS, 2) float array of a list of Patterns or an array."""
    if isinstance(obj, Pattern):
        return np.asarray(obj.points, dtype=np.float64)[None]
    if isinstance(obj, (list, tuple)) and obj and all(isinstance(p, Pattern) for p in obj):
        return np.stack([p.points for p in obj]).astype(np.float64)
    arr = check_array(obj, name, (None, N_STEPS, N_MARKERS, 2))
    if arr.shape[0] == 0:
        raise fail(name, "at least one pattern", "an empty batch")
    return arr


def _check_lam(lam: Any) -> float:
    return check_number(lam, "lam", low=0.0, fix="lam is the space-time trade-off in (hip-head units / step)^2; use e.g. 0.01.")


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
    """Real trigonometric coefficients of closed cycles.

    Parameters
    ----------
    x : ndarray, shape (..., N_STEPS, D)

    Returns
    -------
    ndarray, shape (..., N_STEPS - 1, D)
        ``[a0, a1..a_{h}, b1..b_{h-1}]`` with ``h = (N-1)/2`` such that
        ``x(s) = a0 + sum_k a_k cos(2 pi k s / n) + sum_k b_k sin(2 pi k s / n)``.
    """
    n = N_STEPS - 1
    h = n // 2
    spec = np.fft.rfft(x[..., :n, :], axis=-2) / n  # (..., h+1, D)
    a = spec.real.copy()
    a[..., 1:h, :] *= 2.0
    b = -2.0 * spec.imag[..., 1:h, :]
    return np.concatenate([a, b], axis=-2)


def _trig_basis(s: np.ndarray) -> np.ndarray:
    """Basis ``[1, cos(k w s) (k=1..h), sin(k w s) (k=1..h-1)]`` at times ``s`` (steps), shape s.shape + (N-1,)."""
    n = N_STEPS - 1
    h = n // 2
    theta = (2.0 * np.pi / n) * np.asarray(s, dtype=np.float64)[..., None] * np.arange(1, h + 1)
    return np.concatenate([np.ones(theta.shape[:-1] + (1,)), np.cos(theta), np.sin(theta[..., : h - 1])], axis=-1)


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
    if coef is None:
        coef = _trig_coefficients(ref)
    return _trig_basis(s) @ coef


def _fields_at(field: np.ndarray, s: np.ndarray, upsample: int) -> np.ndarray:
    """A field on the grid ``field (N_STEPS, D)`` at continuous times ``s``, same interpolation as the reference."""
    return _reference_at(field, s, upsample)


# ---------------------------------------------------------------------------
# core: dynamic programming (eq. 11-14) and continuous step (eq. 15-17)
# ---------------------------------------------------------------------------


def _dp(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-cost monotonic path through cost matrices (eq. 12-14).

    Parameters
    ----------
    cost : ndarray, shape (B, M, R) or (M, R)
        ``cost[b, m, r]`` = local error of pattern step ``m`` matched to
        reference step ``r``. Requires ``R - 1 <= 2 (M - 1)``.

    Returns
    -------
    total : ndarray, shape (B,) (or scalar for 2-D input)
        Sum of ``cost`` along the optimal path from ``(0, 0)`` to ``(M-1, R-1)``
        whose reference index advances by 0, 1 or 2 per pattern step.
    path : ndarray, shape (B, M) (or (M,)), int64
        The optimal ``r[m]``. Ties prefer the diagonal step, then staying, then
        skipping.
    """
    cost = np.asarray(cost, dtype=np.float64)
    single = cost.ndim == 2
    c = cost[None] if single else cost
    b, m_len, r_len = c.shape
    if r_len - 1 > 2 * (m_len - 1):
        raise fail("cost", f"a cost matrix with R - 1 <= 2 (M - 1)", f"shape {cost.shape}")
    acc = np.full((b, m_len, r_len + 2), np.inf)
    acc[:, 0, 2] = c[:, 0, 0]
    tmp = np.empty((b, r_len))
    for m in range(1, m_len):
        prev = acc[:, m - 1]
        np.minimum(prev[:, 2:], prev[:, 1:-1], out=tmp)
        np.minimum(tmp, prev[:, :-2], out=tmp)
        np.add(tmp, c[:, m], out=acc[:, m, 2:])
    path = np.empty((b, m_len), np.int64)
    r = np.full(b, r_len - 1, np.int64)
    path[:, -1] = r
    rows = np.arange(b)
    order = np.array([1, 0, 2])  # tie preference: diagonal, stay, skip
    for m in range(m_len - 1, 0, -1):
        prev = acc[:, m - 1]
        cand = prev[rows[:, None], (r[:, None] + 2) - order[None, :]]
        r = r - order[np.argmin(cand, axis=1)]
        path[:, m - 1] = r
    total = acc[:, -1, -1]
    return (total[0], path[0]) if single else (total, path)


def _refine(ref_g: np.ndarray, pat_g: np.ndarray, gram: np.ndarray, rgram: np.ndarray, spatial: np.ndarray,
            path: np.ndarray, lam: float) -> np.ndarray:
    """Continuous step (eq. 15-17): optimal sub-step reference times along the path.

    Parameters
    ----------
    ref_g : (M, D) reference rows; pat_g : (B, M, D) pattern rows (unused directly, kept for clarity).
    gram : (B, M, M) ``pat_g[m] . ref_g[r]``; rgram : (M, M) ``ref_g[r] . ref_g[q]``.
    spatial : (B, M, M) ``|pat_g[m] - ref_g[r]|^2``.
    path : (B, M) discrete path; lam : trade-off per grid step^2.

    Returns
    -------
    s : ndarray, shape (B, M)
        Non-decreasing reference times with ``s[:, 0] = 0`` and ``s[:, -1] = M - 1``.
    """
    b, m_len = path.shape
    rows = np.arange(b)[:, None]
    mm = np.arange(m_len)[None, :]
    r = path
    e2 = spatial[rows, mm, r]  # |e|^2, e = pat[m] - ref[r]
    best_s = r.astype(np.float64)
    best_err = e2 + lam * (best_s - mm) ** 2
    for step in (-1, 1):  # interval [r-1, r] (d = d[r-1]) and [r, r+1] (d = d[r])
        q = r + step
        valid = (q >= 0) & (q <= m_len - 1)
        qc = np.clip(q, 0, m_len - 1)
        # d = step * (ref[q] - ref[r]) is the forward difference of the interval
        # d.e = step * (pat.ref[q] - pat.ref[r] - ref[q].ref[r] + |ref[r]|^2)
        de = step * (gram[rows, mm, qc] - gram[rows, mm, r] - rgram[qc, r] + rgram[r, r])
        dd = rgram[qc, qc] - 2.0 * rgram[qc, r] + rgram[r, r]
        denom = lam + dd
        with np.errstate(invalid="ignore", divide="ignore"):
            s_opt = np.where(denom > 0, (r * dd + lam * mm + de) / np.where(denom > 0, denom, 1.0), r)
        lo, hi = (r - 1.0, r * 1.0) if step < 0 else (r * 1.0, r + 1.0)
        s_opt = np.clip(s_opt, lo, hi)
        u = s_opt - r  # offset along d
        err = e2 - 2.0 * u * de + u * u * dd + lam * (s_opt - mm) ** 2
        better = valid & (err < best_err)
        best_s = np.where(better, s_opt, best_s)
        best_err = np.where(better, err, best_err)
    best_s[:, 0] = 0.0
    best_s[:, -1] = m_len - 1.0
    return np.maximum.accumulate(best_s, axis=1)


def _solve(ref: np.ndarray, pats: np.ndarray, lam: float, upsample: int) -> tuple[np.ndarray, ...]:
    """Correspondence of flattened cycles.

    Parameters
    ----------
    ref : ndarray, shape (N_STEPS, D); pats : ndarray, shape (B, N_STEPS, D)
    lam : float, per step^2; upsample : int

    Returns
    -------
    tau (B, N), xi (B, N, D), cost (B,), path (B, N) int64
    """
    if upsample == 1:
        ref_g, pat_g, lam_g = ref, pats, lam
    else:
        mat = _trig_matrix(upsample)
        ref_g = mat @ ref
        pat_g = np.matmul(mat, pats)
        lam_g = lam / upsample**2
    m_len = ref_g.shape[0]
    gram = np.matmul(pat_g, ref_g.T)  # (B, M, M)
    rgram = ref_g @ ref_g.T
    pn = np.einsum("bmd,bmd->bm", pat_g, pat_g)
    spatial = pn[:, :, None] + np.diag(rgram)[None, None, :] - 2.0 * gram
    np.maximum(spatial, 0.0, out=spatial)
    idx = np.arange(m_len)
    cost_mat = spatial + lam_g * (idx[None, :] - idx[:, None]) ** 2
    total, path_g = _dp(cost_mat)
    s_g = _refine(ref_g, pat_g, gram, rgram, spatial, path_g, lam_g)
    step = upsample
    s = s_g[:, ::step] / step
    s[:, 0] = 0.0
    s[:, -1] = N_STEPS - 1.0
    tau = s - np.arange(N_STEPS)[None, :]
    tau[:, 0] = 0.0
    tau[:, -1] = 0.0
    xi = pats - _reference_at(ref, s, upsample)
    path = np.rint(path_g[:, ::step] / step).astype(np.int64)
    return tau, xi, total / step, path


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------


def correspond(reference: Pattern | np.ndarray, pattern: Pattern | np.ndarray, lam: float = DEFAULT_LAMBDA, *,
               upsample: int = DEFAULT_UPSAMPLE) -> Correspondence:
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
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    pat = _points(pattern, "pattern").reshape(1, N_STEPS, _DIM)
    tau, xi, cost, path = _solve(ref, pat, lam, upsample)
    return Correspondence(tau=tau[0], xi=xi[0].reshape(N_STEPS, N_MARKERS, 2), cost=float(cost[0]), path=path[0], lam=lam)


def correspond_batch(reference: Pattern | np.ndarray, patterns: Sequence[Pattern] | np.ndarray,
                     lam: float = DEFAULT_LAMBDA, *, upsample: int = DEFAULT_UPSAMPLE) -> CorrespondenceBatch:
    """Correspondences of ``B`` patterns to one reference at once (vectorised over the batch).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    patterns : list of Pattern or ndarray, shape (B, N_STEPS, N_MARKERS, 2)
    lam, upsample : see :func:`correspond`.

    Returns
    -------
    CorrespondenceBatch
        ``batch[i]`` equals ``correspond(reference, patterns[i], lam)``.
    """
    lam = _check_lam(lam)
    upsample = _check_upsample(upsample)
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    pats = _points_batch(patterns, "patterns")
    b = pats.shape[0]
    tau, xi, cost, path = _solve(ref, pats.reshape(b, N_STEPS, _DIM), lam, upsample)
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

    The fields ``tau`` and ``xi`` and the reference are interpolated with the
    same periodic interpolation (linear for ``upsample=1``, trigonometric
    otherwise); on the grid phases ``k / (N_STEPS - 1)`` this equals :func:`warp`.

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    correspondence : Correspondence
    phases : array_like, shape (n,)
        Phases in cycles (0 = first row, 1 = last row).
    upsample : int

    Returns
    -------
    ndarray, shape (n, N_MARKERS, 2)
    """
    upsample = _check_upsample(upsample)
    if not isinstance(correspondence, Correspondence):
        raise fail("correspondence", "a Correspondence (from correspond)", type(correspondence).__name__)
    phases = check_array(phases, "phases", (None,))
    ref = _points(reference, "reference").reshape(N_STEPS, _DIM)
    t = phases * (N_STEPS - 1)
    tau = _fields_at(correspondence.tau[:, None], t, upsample)[:, 0]
    xi = _fields_at(correspondence.xi.reshape(N_STEPS, _DIM), t, upsample)
    return (_reference_at(ref, t + tau, upsample) + xi).reshape(-1, N_MARKERS, 2)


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
        ``t + tau`` is made non-decreasing (running maximum) where extrapolating
        weights would fold time back (eq. 6).
    """
    batch = _as_batch(correspondences, upsample)
    w = _check_weights(weights, len(batch))
    tau = w @ batch.tau
    xi = np.tensordot(w, batch.xi, axes=1)
    s = np.maximum.accumulate(np.arange(N_STEPS) + tau)
    return s - np.arange(N_STEPS), xi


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
                       upsample: int = DEFAULT_UPSAMPLE, iterations: int = 1) -> tuple[Pattern, CorrespondenceBatch]:
    """The "centroid" reference of a set of prototypes (footnote 4) and their fields against it.

    Correspond all prototypes to the first one, move the reference to the
    average of the fields (``reference' = warp(p0, mean field)``), and express
    every prototype against the new reference; ``iterations > 1`` repeats the
    move from the new reference.

    Parameters
    ----------
    patterns : list of P Pattern or ndarray, shape (P, N_STEPS, N_MARKERS, 2)
    lam, upsample : see :func:`correspond`.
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
    iterations = check_number(iterations, "iterations", low=1, high=10, integer=True)
    pats = _points_batch(patterns, "patterns")
    b = pats.shape[0]
    flat = pats.reshape(b, N_STEPS, _DIM)
    ref = flat[0]
    tau, xi, cost, path = _solve(ref, flat, lam, upsample)
    history = []
    for _ in range(iterations):
        ref = _warp_arrays(ref, tau.mean(0), xi.mean(0), upsample)
        tau, xi, cost, path = _solve(ref, flat, lam, upsample)
        history.append({"mean_abs_tau": float(np.abs(tau.mean(0)).mean()), "mean_abs_xi": float(np.abs(xi.mean(0)).mean())})
    log.debug("centroid reference: %s", history)
    reference = Pattern(points=ref.reshape(N_STEPS, N_MARKERS, 2), label="centroid",
                        meta={"lam": lam, "upsample": upsample, "iterations": iterations, "centring": history})
    batch = CorrespondenceBatch(tau=tau, xi=xi.reshape(b, N_STEPS, N_MARKERS, 2), cost=cost, path=path, lam=lam, upsample=upsample)
    return reference, batch


def _demo_patterns() -> tuple[np.ndarray, np.ndarray]:
    """Two smooth synthetic cycles (a time warp plus a small spatial change) for examples."""
    t = np.linspace(0.0, 1.0, N_STEPS)
    warped = t + 0.05 * np.sin(2 * np.pi * t)
    ph = np.arange(N_MARKERS)[:, None] * 0.3 + np.array([0.0, 1.3])[None, :]
    amp = 0.2 + 0.02 * np.arange(N_MARKERS)[:, None]

    def cyc(u: np.ndarray, k: float) -> np.ndarray:
        return amp * np.sin(2 * np.pi * u[:, None, None] + ph) + k * 0.05 * np.cos(4 * np.pi * u[:, None, None] + ph)

    return cyc(t, 1.0), cyc(warped, 1.2)
