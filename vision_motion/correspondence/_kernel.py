"""Compiled correspondence of a batch of patterns to one reference (numba): the shipped engine.

One routine, ``_one``, runs for one pattern the dynamic programming of
eq. 11-14 on the 21 steps (transitions and band from
:mod:`vision_motion.correspondence._steps`, passed in as arrays), the best
sample of the denser reference around the path, the closed-form continuous
step of eq. 15-17 on both intervals, the fixed ends and monotonicity (eq. 6-7),
the optional smooth time map, and the spatial shifts (eq. 15). Two entry
points call it: :func:`solve_local` for every pattern of a batch (new output
arrays), :func:`solve_one` for a single pattern (finiteness check, the
caller's output arrays: the single call of
:func:`vision_motion.correspondence.correspond`). The tests check it against
a deliberately naive implementation of the same equations
(``tests/_reference_correspondence.py``) and the two entry points against
each other bit for bit.

Only dot products that the path can use are formed (the DP band of eq. 14 and
the few dense samples around the path), and the loop over the batch is plain
compiled code (no BLAS threads, ``nogil``); ``scripts/bench_correspondence.py``
measures the speed. This module imports numba at import time;
:mod:`vision_motion.correspondence` loads it through
:func:`vision_motion._compiled.compiled` on the first correspondence, so that
importing the package and ``vision-motion --help`` stay fast. Compiled code is
cached on disk (``cache=True``; numba's own cache directory rules,
``NUMBA_CACHE_DIR``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always", fastmath={"reassoc", "contract"})
def _dot(a, i, b, j):  # pragma: no cover - compiled
    """``a[i] . b[j]`` for 2-D float arrays."""
    acc = 0.0
    for d in range(a.shape[1]):
        acc += a[i, d] * b[j, d]
    return acc


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _dp_path(p, pn, rows, u, coarse, advances, lo, hi, acc, path):  # pragma: no cover - compiled
    """Eq. 11-14 on the 21 steps for one pattern; fills ``path`` and returns the path cost.

    ``advances`` are the permitted advances of the reference index in the order
    of preference on ties, ``lo, hi (N,)`` the band of cells a path can visit
    (both from :mod:`vision_motion.correspondence._steps`); ``acc (N, N)`` is scratch.
    """
    n = p.shape[0]
    inf = np.inf
    for m in range(n):
        for r in range(n):
            acc[m, r] = inf
    acc[0, 0] = (_dot(p, 0, rows, 0) * -2.0 + pn[0]) + coarse[0, 0]
    for m in range(1, n):
        for r in range(lo[m], hi[m] + 1):
            best = inf
            for k in advances:
                if r >= k and acc[m - 1, r - k] < best:
                    best = acc[m - 1, r - k]
            acc[m, r] = best + ((_dot(p, m, rows, r * u) * -2.0 + pn[m]) + coarse[m, r])
    r = n - 1
    path[n - 1] = r
    for m in range(n - 1, 0, -1):
        best_k = advances[0]
        best = inf
        for k in advances:
            if r >= k and acc[m - 1, r - k] < best:
                best_k = k
                best = acc[m - 1, r - k]
        r -= best_k
        path[m - 1] = r
    return acc[n - 1, n - 1]


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _best_dense(p, m, start, rows, u, dense):  # pragma: no cover - compiled
    """Dense sample ``j``, ``|j - start| <= u``, minimising ``|p[m] - rows[j]|^2 + lam_g (j - u m)^2``."""
    r_len = rows.shape[0]
    best_j = max(0, start - u)
    best = dense[m, best_j] - 2.0 * _dot(p, m, rows, best_j)
    for j in range(best_j + 1, min(r_len - 1, start + u) + 1):
        f = dense[m, j] - 2.0 * _dot(p, m, rows, j)
        if f < best:
            best_j = j
            best = f
    return best_j


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _continuous(p, m, j, rows, norm, cross, diff2, lam_g, mpos):  # pragma: no cover - compiled
    """Eq. 15-17 on the two intervals around grid index ``j``; the better time, in grid units."""
    r_len = rows.shape[0]
    gj = _dot(p, m, rows, j)
    best_s = 0.0
    best_err = 0.0
    for side in (-1, 1):
        q = min(max(j + side, 0), r_len - 1)
        lo = min(min(j, q), r_len - 2)
        de = side * (((_dot(p, m, rows, q) - gj) - cross[lo]) + norm[j])
        dd = diff2[lo]
        num = (j * dd + lam_g * mpos) + de
        den = lam_g + dd
        if lam_g > 0.0 or den > 0.0:
            s_opt = num / den
        else:
            s_opt = float(j)
        s_opt = min(max(s_opt, float(min(j, q))), float(max(j, q)))
        v = s_opt - j
        err = v * (v * dd - 2.0 * de) + lam_g * (s_opt - mpos) ** 2
        if side == -1 or err < best_err:
            best_s = s_opt
            best_err = err
    return best_s


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _reference_at(ref, coef_re, coef_im, s, u, out):  # pragma: no cover - compiled
    """Reference at time ``s`` (steps) into ``out (D,)``: linear (u = 1) or trigonometric."""
    n = ref.shape[0]
    dim = ref.shape[1]
    if u == 1:
        i0 = min(int(math.floor(s)), n - 2)
        f = s - i0
        for d in range(dim):
            out[d] = ref[i0, d] * (1.0 - f) + ref[i0 + 1, d] * f
        return
    theta = 2.0 * math.pi * s / (n - 1)
    zr = math.cos(theta)
    zi = math.sin(theta)
    for d in range(dim):
        out[d] = coef_re[0, d]
    pr, pi = 1.0, 0.0
    for k in range(1, coef_re.shape[0]):
        pr, pi = pr * zr - pi * zi, pr * zi + pi * zr
        for d in range(dim):
            out[d] += coef_re[k, d] * pr - coef_im[k, d] * pi


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def solve_local(pats, ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi,
                lam, u, smooth):  # pragma: no cover - compiled
    """Correspondence of every pattern of a batch to one reference.

    Parameters
    ----------
    pats : ndarray, shape (B, N, D)
        Flattened patterns.
    ref : ndarray, shape (N, D)
        Flattened reference (its 21 samples).
    rows : ndarray, shape (R, D)
        The reference on the grid of the continuous step, ``R = (N - 1) u + 1``
        (``rows[r u] = ref[r]``); ``norm (R,)``, ``cross (R-1,)``, ``diff2 (R-1,)``
        as :class:`vision_motion.correspondence._solve.Grid`.
    coarse : ndarray, shape (N, N)
        ``|ref[r]|^2 + lam (r - m)^2``.
    dense : ndarray, shape (N, R)
        ``norm[j] + lam / u^2 (j - u m)^2`` (unused for ``u = 1``).
    coef_re, coef_im : ndarray, shape (h + 1, D)
        Trigonometric coefficients of the reference (unused for ``u = 1``).
    proj : ndarray, shape (N, N)
        Projection of the time map onto its sine modes (used if ``smooth``).
    advances : tuple of int
        Permitted advances of the DP path per step, preferred first on ties (eq. 13).
    lo, hi : ndarray, shape (N,), int64
        Band of the DP (eq. 14): ``lo[m] <= r[m] <= hi[m]``.
    lam : float
        Space-time trade-off per step^2.
    u : int
        Upsampling factor (1 = the paper's algorithm).
    smooth : bool
        Replace the temporal shifts by their projection ``tau @ proj``.

    Returns
    -------
    tau (B, N), xi (B, N, D), total (B,), path (B, N) int64
    """
    b_len, n, dim = pats.shape
    tau = np.empty((b_len, n))
    xi = np.empty((b_len, n, dim))
    total = np.empty(b_len)
    path = np.empty((b_len, n), np.int64)
    acc = np.empty((n, n))
    pn = np.empty(n)
    s = np.empty(n)
    t = np.empty(n)
    at = np.empty(dim)
    for b in range(b_len):
        total[b] = _one(pats[b], ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi,
                        lam, u, smooth, tau[b], xi[b], path[b], acc, pn, s, t, at)
    return tau, xi, total, path


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def solve_one(pat, ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi,
              lam, u, smooth, tau, xi, path):  # pragma: no cover - compiled
    """Correspondence of one pattern into the caller's arrays, after checking that the pattern is finite.

    :func:`solve_local` for a batch of one, with the finiteness check of the
    input and without new output arrays (a single call then costs little more
    than the computation; ``scripts/bench_correspondence.py`` measures it).

    Parameters
    ----------
    pat : ndarray, shape (N, M, 2), C-contiguous
        The pattern (``M * 2 = D``).
    ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi, lam, u, smooth
        As :func:`solve_local`.
    tau : ndarray, shape (N,)
    xi : ndarray, shape (N, M, 2), C-contiguous
    path : ndarray, shape (N,), int64
        Filled with the results (untouched when the pattern is not finite).

    Returns
    -------
    finite : bool
        Whether every entry of ``pat`` is finite (otherwise nothing is computed).
    cost : float
        The path cost (0 when not finite).
    """
    n, dim = ref.shape
    p = pat.reshape(n, dim)
    for m in range(n):
        for d in range(dim):
            if not math.isfinite(p[m, d]):
                return False, 0.0
    acc = np.empty((n, n))
    pn = np.empty(n)
    s = np.empty(n)
    t = np.empty(n)
    at = np.empty(dim)
    cost = _one(p, ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi,
                lam, u, smooth, tau, xi.reshape(n, dim), path, acc, pn, s, t, at)
    return True, cost


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _one(p, ref, rows, norm, cross, diff2, coarse, dense, coef_re, coef_im, proj, advances, lo, hi,
         lam, u, smooth, tau, xi, path, acc, pn, s, t, at):  # pragma: no cover - compiled
    """The correspondence of one pattern ``p (N, D)`` into ``tau (N,)``, ``xi (N, D)``, ``path (N,)``; returns the
    path cost. ``acc (N, N)``, ``pn, s, t (N,)`` and ``at (D,)`` are scratch."""
    n, dim = p.shape
    lam_g = lam / (u * u)
    for m in range(n):
        pn[m] = _dot(p, m, p, m)
    total = _dp_path(p, pn, rows, u, coarse, advances, lo, hi, acc, path)
    for m in range(n):
        j = path[m] if u == 1 else _best_dense(p, m, path[m] * u, rows, u, dense)
        s[m] = _continuous(p, m, j, rows, norm, cross, diff2, lam_g, float(m * u)) / u
    # eq. 6-7: fixed ends, non-decreasing t + tau
    s[0] = 0.0
    s[n - 1] = n - 1.0
    for m in range(1, n):
        s[m] = max(s[m], s[m - 1])
    for m in range(n):
        t[m] = s[m] - m
    if smooth:
        for k in range(n):
            acc_k = 0.0
            for m in range(n):
                acc_k += t[m] * proj[m, k]
            s[k] = min(max(k + acc_k, 0.0), n - 1.0)
            if k > 0:
                s[k] = max(s[k], s[k - 1])
        for m in range(n):
            t[m] = s[m] - m
    t[0] = 0.0
    t[n - 1] = 0.0
    for m in range(n):
        tau[m] = t[m]
        _reference_at(ref, coef_re, coef_im, s[m], u, at)
        for d in range(dim):
            xi[m, d] = p[m, d] - at[d]
    return total
