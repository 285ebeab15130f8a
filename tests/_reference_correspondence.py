"""A deliberately naive correspondence, straight from the paper's Appendix (eq. 11-17), for the tests.

Plain loops, no caching, no expanded squares: what the compiled kernel of
vision_motion.correspondence must compute, written the slow and obvious way.
Beyond the Appendix it adds exactly what the product adds: the reference
resampled ``upsample`` times denser by trigonometric interpolation, the best
dense sample within one step of the path, the continuous step on its two dense
intervals, and the smooth time map of ``tau_modes`` sine modes. The DP's
transitions and band come from the one written rule,
``vision_motion.correspondence._steps``.
"""
from __future__ import annotations

import math

import numpy as np

from vision_motion.correspondence._steps import ADVANCES, band


def dp(cost: np.ndarray, advances: tuple[int, ...] = ADVANCES) -> tuple[float, np.ndarray]:
    """Minimum-cost path (eq. 12-14) through ``cost (M, R)`` from (0, 0) to (M-1, R-1).

    The reference index advances by one of ``advances`` per pattern step; ties
    go to the first of ``advances``. Returns the total and the path ``r (M,)``.
    """
    m_len, r_len = cost.shape
    lo, hi = band(m_len, r_len, advances)
    if np.any(lo > hi):
        raise ValueError(f"no admissible path through a {m_len} x {r_len} cost matrix")
    acc = np.full((m_len, r_len), np.inf)
    acc[0, 0] = cost[0, 0]
    for m in range(1, m_len):
        for r in range(lo[m], hi[m] + 1):
            acc[m, r] = min(acc[m - 1, r - k] for k in advances if r - k >= 0) + cost[m, r]
    path = np.empty(m_len, np.int64)
    r = r_len - 1
    path[-1] = r
    for m in range(m_len - 1, 0, -1):
        best_k, best = advances[0], np.inf
        for k in advances:
            if r - k >= 0 and acc[m - 1, r - k] < best:
                best_k, best = k, acc[m - 1, r - k]
        r -= best_k
        path[m - 1] = r
    return float(acc[-1, -1]), path


def trig_at(x: np.ndarray, s: float) -> np.ndarray:
    """The closed cycle ``x (N, D)`` at time ``s`` (steps): the trigonometric polynomial through its N-1 distinct rows."""
    n = x.shape[0] - 1
    out = np.zeros(x.shape[1])
    for i in range(n):
        w = 1.0 + math.cos(math.pi * (s - i))  # the constant and the Nyquist (cosine) term
        for k in range(1, n // 2):
            w += 2.0 * math.cos(2.0 * math.pi * k * (s - i) / n)
        out += x[i] * w / n
    return out


def linear_at(x: np.ndarray, s: float) -> np.ndarray:
    """Eq. 15: the cycle ``x (N, D)`` at time ``s`` in [0, N-1], linearly between the samples."""
    i0 = min(int(math.floor(s)), x.shape[0] - 2)
    f = s - i0
    return x[i0] * (1.0 - f) + x[i0 + 1] * f


def continuous_step(p: np.ndarray, rows: np.ndarray, j: int, lam: float, mpos: float) -> float:
    """Eq. 15-17: the time in ``[j-1, j+1]`` (grid units) minimising ``|p - rows(s)|^2 + lam (s - mpos)^2``.

    ``rows(s)`` is linear between the grid rows; each of the two intervals is
    solved in closed form (the minimum clipped to the interval, eq. 17) and the
    better one is kept (the left one on a tie).
    """
    best_s, best_err = float(j), np.inf
    for side in (-1, 1):
        q = min(max(j + side, 0), rows.shape[0] - 1)
        a, b = min(j, q), max(j, q)
        if a == b:  # the interval runs past the end of the grid: only s = j
            s = float(j)
        else:
            d = rows[b] - rows[a]
            den = float(d @ d) + lam
            s = (a * float(d @ d) + float(d @ (p - rows[a])) + lam * mpos) / den if den > 0 else float(j)
            s = min(max(s, float(a)), float(b))
        e = p - linear_at(rows, s) if a != b else p - rows[j]
        err = float(e @ e) + lam * (s - mpos) ** 2
        if err < best_err:
            best_s, best_err = s, err
    return best_s


def correspond(ref: np.ndarray, pat: np.ndarray, lam: float, upsample: int = 1,
               tau_modes: int = 0) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """Correspondence of the flattened cycle ``pat (N, D)`` to ``ref (N, D)``: tau (N,), xi (N, D), cost, path (N,)."""
    n_steps = ref.shape[0]
    u = upsample
    # eq. 11: local error, and the DP of eq. 12-14 on the N samples
    cost = np.empty((n_steps, n_steps))
    for m in range(n_steps):
        for r in range(n_steps):
            cost[m, r] = float(((pat[m] - ref[r]) ** 2).sum()) + lam * (r - m) ** 2
    total, path = dp(cost)
    # the reference on the grid of the continuous step (u times denser, trigonometric)
    r_len = (n_steps - 1) * u + 1
    rows = ref.copy() if u == 1 else np.stack([trig_at(ref, j / u) for j in range(r_len)])
    lam_g = lam / u**2  # lam per grid unit^2
    s = np.empty(n_steps)
    for m in range(n_steps):
        j = int(path[m])
        if u > 1:  # the best dense sample within one step of the path
            start, best = j * u, np.inf
            for jj in range(max(0, start - u), min(r_len - 1, start + u) + 1):
                f = float(((pat[m] - rows[jj]) ** 2).sum()) + lam_g * (jj - m * u) ** 2
                if f < best:
                    j, best = jj, f
        s[m] = continuous_step(pat[m], rows, j, lam_g, float(m * u)) / u
    # eq. 6-7: fixed ends and a non-decreasing time map
    s[0], s[-1] = 0.0, n_steps - 1.0
    for m in range(1, n_steps):
        s[m] = max(s[m], s[m - 1])
    t = np.arange(n_steps, dtype=np.float64)
    tau = s - t
    if tau_modes:  # the smooth time map: least squares on sin(pi k t / (N-1)), k = 1..K
        basis = np.sin(np.pi * np.outer(t, np.arange(1, tau_modes + 1)) / (n_steps - 1))
        coef, *_ = np.linalg.lstsq(basis, tau, rcond=None)
        smooth = basis @ coef
        for m in range(n_steps):
            s[m] = min(max(m + smooth[m], 0.0), n_steps - 1.0)
            if m > 0:
                s[m] = max(s[m], s[m - 1])
        tau = s - t
    tau[0] = tau[-1] = 0.0
    # eq. 15: the spatial shifts are the residual
    xi = np.stack([pat[m] - (linear_at(ref, s[m]) if u == 1 else trig_at(ref, s[m])) for m in range(n_steps)])
    return tau, xi, total, path


def assert_batch_matches(got, ref: np.ndarray, pats: np.ndarray, lam: float, upsample: int, tau_modes: int) -> None:
    """``got`` (a batch correspondence of ``pats`` to ``ref``) equals :func:`correspond` pattern by pattern:
    the same DP path, tau, xi and cost to 1e-12."""
    import pytest

    n = ref.shape[0]
    for i, pat in enumerate(pats):
        tau, xi, cost, path = correspond(ref.reshape(n, -1), pat.reshape(n, -1), lam, upsample, tau_modes)
        np.testing.assert_array_equal(got.path[i], path)
        np.testing.assert_allclose(got.tau[i], tau, atol=1e-12)
        np.testing.assert_allclose(got.xi[i].reshape(n, -1), xi, atol=1e-12)
        assert got.cost[i] == pytest.approx(cost, rel=1e-12, abs=1e-12)
