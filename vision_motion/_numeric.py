"""Small numpy versions of the scipy routines on the classification path.

Importing scipy's interpolate, optimize and special costs a whole process
start-up several times the work of a classification
(``scripts/bench_startup.py --breakdown``), so the path from a clip, tracks or
a pattern to its label and parameters uses these instead (and the cadence of
an imported motion, :func:`find_peaks`, saves scipy.signal); each follows scipy's algorithm
step by step (the same formulas, the same order of operations, the same
special cases), so its results agree with scipy's to rounding, which
``tests/test_numeric.py`` checks against scipy itself on random and edge-case
inputs. Fitting and evaluation code keeps using scipy.

- :func:`cubic_spline`: :class:`scipy.interpolate.CubicSpline` with its
  default not-a-knot ends (lines through 2 samples, a parabola through 3);
- :func:`pchip`: :class:`scipy.interpolate.PchipInterpolator`;
- :class:`PiecewiseCubic`: their result, evaluated as :class:`scipy.interpolate.PPoly`;
- :func:`logsumexp`: :func:`scipy.special.logsumexp` of real input (no ``b``);
- :func:`minimize_bounded`: :func:`scipy.optimize.minimize_scalar` with
  ``method="bounded"`` (Brent's method on an interval, as ``fminbound``);
- :func:`find_peaks`: :func:`scipy.signal.find_peaks` with ``distance`` and
  ``prominence`` (no other criteria).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import fail


# ----------------------------------------------------------------------------- piecewise cubics


@dataclass(frozen=True, eq=False)
class PiecewiseCubic:
    """A piecewise cubic polynomial in the form of :class:`scipy.interpolate.PPoly`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        Breakpoints, strictly increasing.
    c : ndarray, shape (4, n - 1, ...)
        ``c[k, i]`` multiplies ``(q - x[i]) ** (3 - k)`` on ``[x[i], x[i + 1]]``.
    extrapolate : bool
        Beyond the breakpoints: the first or last piece continued (True) or NaN (False).
    """

    x: np.ndarray
    c: np.ndarray
    extrapolate: bool

    def __call__(self, q: Any) -> np.ndarray:
        """The polynomial at ``q`` (any shape), shape ``q.shape + c.shape[2:]``; NaN at NaN ``q``.

        The piece of ``q`` is the one with ``x[i] <= q < x[i + 1]`` (the last one at
        ``q == x[-1]``), and the powers are summed from the constant term up, as PPoly does.
        """
        q = np.asarray(q, dtype=np.float64)
        flat = q.ravel()
        x, c = self.x, self.c
        i = np.clip(np.searchsorted(x, flat, side="right") - 1, 0, x.size - 2)
        s = (flat - x[i]).reshape((-1,) + (1,) * (c.ndim - 2))
        res = c[3, i] + c[2, i] * s
        z = s * s
        res = res + c[1, i] * z
        z = z * s
        res = res + c[0, i] * z
        outside = np.isnan(flat) if self.extrapolate else ~((flat >= x[0]) & (flat <= x[-1]))
        if outside.any():
            res[outside] = np.nan
        return res.reshape(q.shape + c.shape[2:])


def _prepare(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Breakpoints ``x`` (n,), values ``y`` (n, ...) as float64 and ``dx`` (n - 1,); finite, x strictly increasing."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise fail("x", "a 1-D array of at least 2 breakpoints", f"shape {x.shape}")
    if y.ndim < 1 or y.shape[0] != x.size:
        raise fail("y", f"an array of {x.size} rows (one per breakpoint)", f"shape {y.shape}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise fail("y", "finite breakpoints and values", "NaN or infinite entries", "Interpolate only known samples.")
    dx = np.diff(x)
    if np.any(dx <= 0):
        raise fail("x", "strictly increasing breakpoints", "repeated or decreasing ones", "Sort the samples and drop duplicates.")
    return x, y, dx


def _hermite(x: np.ndarray, dx: np.ndarray, y: np.ndarray, dydx: np.ndarray, extrapolate: bool) -> PiecewiseCubic:
    """The cubic Hermite interpolant of values ``y`` and slopes ``dydx`` (as :class:`scipy.interpolate.CubicHermiteSpline`)."""
    dxr = dx.reshape((dx.shape[0],) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / dxr
    t = (dydx[:-1] + dydx[1:] - 2 * slope) / dxr
    c = np.stack((t / dxr, (slope - dydx[:-1]) / dxr - t, dydx[:-1], y[:-1]))
    return PiecewiseCubic(x, c, bool(extrapolate))


def solve_tridiagonal(dl: np.ndarray, d: np.ndarray, du: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve a tridiagonal system by Gaussian elimination with partial pivoting (LAPACK's ``gtsv``).

    The slopes of :func:`cubic_spline`; the row interchanges of ``gtsv``
    (behind scipy's ``solve_banded``), so a spline's slopes are scipy's to rounding.

    Parameters
    ----------
    dl, du : ndarray, shape (n - 1,)
        Sub- and super-diagonal.
    d : ndarray, shape (n,)
        Diagonal.
    b : ndarray, shape (n,) or (n, m)
        Right-hand sides.

    Returns
    -------
    ndarray, shape of ``b``
    """
    n = len(d)
    d, dl, du = [float(v) for v in d], [float(v) for v in dl] + [0.0], [float(v) for v in du] + [0.0]
    fact, swap = [0.0] * n, [False] * n
    for i in range(n - 1):  # the factorisation (the matrix only); row operations recorded for the right-hand sides
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0.0:
                raise fail("a", "a non-singular tridiagonal matrix", f"a zero pivot in row {i}")
            f = fact[i] = dl[i] / d[i]
            d[i + 1] -= f * du[i]
            dl[i] = 0.0
        else:
            f = fact[i] = d[i] / dl[i]
            swap[i] = True
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - f * temp
            if i < n - 2:
                dl[i] = du[i + 1]
                du[i + 1] = -f * dl[i]
            du[i] = temp
    if d[n - 1] == 0.0:
        raise fail("a", "a non-singular tridiagonal matrix", f"a zero pivot in row {n - 1}")
    cols = np.asarray(b, dtype=np.float64).reshape(n, -1).T.tolist()
    for bj in cols:
        prev = bj[0]
        for i in range(n - 1):  # forward: the recorded row operations
            nxt = bj[i + 1]
            if swap[i]:
                bj[i] = nxt
                prev = bj[i + 1] = prev - fact[i] * nxt
            else:
                prev = bj[i + 1] = nxt - fact[i] * prev
        x1 = bj[n - 1] = bj[n - 1] / d[n - 1]
        if n > 1:
            x0 = bj[n - 2] = (bj[n - 2] - du[n - 2] * x1) / d[n - 2]
            for i in range(n - 3, -1, -1):  # back substitution with U (two super-diagonals)
                x0, x1 = (bj[i] - du[i] * x0 - dl[i] * x1) / d[i], x0
                bj[i] = x0
    return np.array(cols, dtype=np.float64).T.reshape(np.shape(b))


def cubic_spline(x: Any, y: Any, extrapolate: bool = True) -> PiecewiseCubic:
    """The not-a-knot cubic spline through ``(x, y)``, as :class:`scipy.interpolate.CubicSpline` (``axis=0``).

    Through 2 samples it is the line, through 3 the parabola, as scipy's.

    Parameters
    ----------
    x : array_like, shape (n,)
        Strictly increasing, finite, n >= 2.
    y : array_like, shape (n, ...)
        Finite.
    extrapolate : bool
        Beyond ``x``: the end pieces continued (True) or NaN (False).

    Returns
    -------
    PiecewiseCubic
    """
    x, y, dx = _prepare(x, y)
    n = x.size
    dxr = dx.reshape((dx.shape[0],) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / dxr
    if n == 2:
        s = np.stack([slope[0], slope[0]])
    elif n == 3:
        a = np.array([[1.0, 1.0, 0.0], [dx[1], 2 * (dx[0] + dx[1]), dx[0]], [0.0, 1.0, 1.0]])
        b = np.stack([2 * slope[0], 3 * (dxr[0] * slope[1] + dxr[1] * slope[0]), 2 * slope[1]])
        s = np.linalg.solve(a, b.reshape(3, -1)).reshape(b.shape)
    else:
        d = np.empty(n)
        d[1:-1] = 2 * (dx[:-1] + dx[1:])
        du = np.empty(n - 1)
        du[1:] = dx[:-1]
        dl = np.empty(n - 1)
        dl[:-1] = dx[1:]
        b = np.empty((n,) + y.shape[1:])
        b[1:-1] = 3 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
        d[0] = dx[1]
        du[0] = x[2] - x[0]
        w = x[2] - x[0]
        b[0] = ((dxr[0] + 2 * w) * dxr[1] * slope[0] + dxr[0] ** 2 * slope[1]) / w
        d[-1] = dx[-2]
        dl[-1] = x[-1] - x[-3]
        w = x[-1] - x[-3]
        b[-1] = (dxr[-1] ** 2 * slope[-2] + (2 * w + dxr[-1]) * dxr[-2] * slope[-1]) / w
        s = solve_tridiagonal(dl, d, du, b.reshape(n, -1)).reshape(b.shape)
    return _hermite(x, dx, y, s, extrapolate)


def _pchip_edge(h0: np.ndarray, h1: np.ndarray, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """PCHIP's one-sided end slope (scipy's ``PchipInterpolator._edge_case``)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    mask = np.sign(d) != np.sign(m0)
    mask2 = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    mmm = (~mask) & mask2
    d[mask] = 0.0
    d[mmm] = 3.0 * m0[mmm]
    return d


def pchip(x: Any, y: Any, extrapolate: bool = True) -> PiecewiseCubic:
    """The monotone piecewise cubic (PCHIP) through ``(x, y)``, as :class:`scipy.interpolate.PchipInterpolator` (``axis=0``).

    Parameters
    ----------
    x : array_like, shape (n,)
        Strictly increasing, finite, n >= 2.
    y : array_like, shape (n, ...)
        Finite.
    extrapolate : bool
        Beyond ``x``: the end pieces continued (True, scipy's default) or NaN (False).

    Returns
    -------
    PiecewiseCubic
    """
    x, y, dx = _prepare(x, y)
    y2 = y.reshape(y.shape[0], -1)
    hk = dx[:, None]
    mk = (y2[1:] - y2[:-1]) / hk
    if x.size == 2:
        dk = np.stack([mk[0], mk[0]])
    else:
        smk = np.sign(mk)
        condition = (smk[1:] != smk[:-1]) | (mk[1:] == 0) | (mk[:-1] == 0)
        w1 = 2 * hk[1:] + hk[:-1]
        w2 = hk[1:] + 2 * hk[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            whmean = (w1 / mk[:-1] + w2 / mk[1:]) / (w1 + w2)
        dk = np.zeros_like(y2)
        dk[1:-1][~condition] = 1.0 / whmean[~condition]
        dk[0] = _pchip_edge(hk[0], hk[1], mk[0], mk[1])
        dk[-1] = _pchip_edge(hk[-1], hk[-2], mk[-1], mk[-2])
    return _hermite(x, dx, y, dk.reshape(y.shape), extrapolate)


# ----------------------------------------------------------------------------- logsumexp


def logsumexp(a: Any, axis: int | None = None) -> Any:
    """``log(sum(exp(a)))`` along ``axis`` without overflow, as :func:`scipy.special.logsumexp` of real ``a``.

    The largest term is taken out (``log1p`` of the others over it, divided by
    how often the maximum occurs); where that is not finite (all terms -inf,
    an inf or a NaN) the direct ``log(sum(exp(a)))``, as scipy.

    Parameters
    ----------
    a : array_like of float
    axis : int, optional
        None = over all entries.

    Returns
    -------
    float or ndarray
        ``a``'s shape without ``axis``.
    """
    a = np.atleast_1d(np.asarray(a, dtype=np.float64))
    ax = tuple(range(a.ndim)) if axis is None else axis
    if a.size == 0:
        shape = np.asarray(a.shape)
        shape[ax] = 1
        out = np.full(tuple(shape), -np.inf)
    else:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out_inf = np.log(np.sum(np.exp(a), axis=ax, keepdims=True))
            a_max = np.max(a, axis=ax, keepdims=True)
            i_max = a == a_max
            m = np.sum(i_max.astype(np.float64), axis=ax, keepdims=True, dtype=np.float64)
            s = np.sum(np.exp(np.where(i_max, -np.inf, a) - a_max), axis=ax, keepdims=True, dtype=np.float64)
            s = np.where(s == 0, s, s / m)
            sgn = np.sign(s + 1) * np.sign(m)
            s = np.where(s < -1, -s - 2, s)
            out = np.log1p(s) + np.log(np.abs(m)) + a_max
        out[sgn < 0] = np.nan
        out = np.where(np.isfinite(out), out, out_inf)
    out = np.squeeze(out, axis=ax)
    return out[()] if out.ndim == 0 else out


# ----------------------------------------------------------------------------- bounded scalar minimisation


def minimize_bounded(func: Callable[[float], float], lo: float, hi: float, xatol: float = 1e-5,
                     maxiter: int = 500) -> tuple[float, float, int]:
    """Minimum of ``func`` on ``[lo, hi]`` by Brent's method, as ``scipy.optimize.minimize_scalar(method="bounded")``.

    The same steps as scipy's (golden sections and parabolic fits, its
    tolerances ``sqrt(2.2e-16) |x| + xatol / 3``), so the same points are
    evaluated and the same minimum returned.

    Parameters
    ----------
    func : callable
        ``func(x) -> float``.
    lo, hi : float
        Finite bounds, ``lo <= hi``.
    xatol : float
        Absolute tolerance in x.
    maxiter : int
        Most evaluations of ``func``.

    Returns
    -------
    x : float
        The minimum found (scipy's ``res.x``).
    fx : float
        ``func(x)``.
    nfev : int
        Evaluations of ``func``.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise fail("bounds", "finite bounds lo <= hi", (lo, hi))
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = lo, hi
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = func(x)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:  # a parabola through the three best points
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    rat = tol1 * (float(np.sign(xm - xf)) + ((xm - xf) == 0))
            else:
                golden = True
        if golden:
            e = a - xf if xf >= xm else b - xf
            rat = golden_mean * e
        si = float(np.sign(rat)) + (rat == 0)
        x = xf + si * max(abs(rat), tol1)
        fu = func(x)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            break
    return float(xf), float(fx), num


# ----------------------------------------------------------------------------- peaks


def find_peaks(x: Any, distance: float | None = None, prominence: float | None = None) -> np.ndarray:
    """Indices of the peaks of a 1-D signal, as :func:`scipy.signal.find_peaks` with ``distance`` and ``prominence``.

    Local maxima (a flat top gives its middle sample, rounded down), then
    those closer than ``distance`` samples to a higher one dropped (the
    higher peaks kept first), then those with a prominence below
    ``prominence`` (the minimum only; the whole signal as the window).

    Parameters
    ----------
    x : array_like, shape (n,)
    distance : float, optional
        At least 1.
    prominence : float, optional
        Smallest prominence kept.

    Returns
    -------
    ndarray, shape (k,), int
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise fail("x", "a 1-D signal", f"shape {x.shape}")
    if distance is not None and distance < 1:
        raise fail("distance", "at least 1", distance)
    v = x.tolist()
    peaks = []
    i, i_max = 1, len(v) - 1
    while i < i_max:
        if v[i - 1] < v[i]:
            ahead = i + 1
            while ahead < i_max and v[ahead] == v[i]:
                ahead += 1
            if v[ahead] < v[i]:
                peaks.append((i + ahead - 1) // 2)
                i = ahead
        i += 1
    peaks_arr = np.array(peaks, dtype=np.intp)
    if distance is not None and len(peaks) > 1:
        dist = math.ceil(distance)
        keep = [True] * len(peaks)
        for j in np.argsort(x[peaks_arr])[::-1].tolist():  # the highest first
            if not keep[j]:
                continue
            k = j - 1
            while k >= 0 and peaks[j] - peaks[k] < dist:
                keep[k] = False
                k -= 1
            k = j + 1
            while k < len(peaks) and peaks[k] - peaks[j] < dist:
                keep[k] = False
                k += 1
        peaks_arr = peaks_arr[np.array(keep, bool)]
    if prominence is not None:
        prom = np.array([_prominence(v, p) for p in peaks_arr.tolist()], dtype=np.float64)
        peaks_arr = peaks_arr[prominence <= prom]
    return peaks_arr


def _prominence(v: list[float], peak: int) -> float:
    """Prominence of the peak at index ``peak`` of ``v`` over the whole signal (scipy's ``_peak_prominences``)."""
    top = v[peak]
    left_min = top
    i = peak
    while i >= 0 and v[i] <= top:
        left_min = min(left_min, v[i])
        i -= 1
    right_min = top
    i = peak
    while i < len(v) and v[i] <= top:
        right_min = min(right_min, v[i])
        i += 1
    return top - max(left_min, right_min)
