"""Compiled residual of the left/right delay fit and its Jacobian (numba), for one set of delay coefficients.

:func:`delay_residual` does for one coefficient vector what the vectorised
numpy residual of :func:`vision_motion.symmetry._partner._delay_residuals`
does for a batch, element by element with the same operations in the same
order (the tests check the values to the last digit and the Jacobian against
central differences); the fit calls it a few dozen times per side, where the
numpy version spends most of its time in the overhead of small arrays
(``scripts/bench_scaling.py --part hidden`` measures the fill). This module
imports numba at import time; :mod:`vision_motion.symmetry._partner` loads it
through :func:`vision_motion._compiled.compiled` on the first fit. Compiled
code is cached on disk (``cache=True``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def delay_residual(target, track, own, basis, delay, period, min_frames, want_jac):  # pragma: no cover - compiled
    """Residual (M, n, 2) of the ``M`` markers ``target`` against their partners ``track`` shifted by ``delay``.

    ``own`` (M, n) marks the frames where each marker is seen, ``basis``
    (n, P) is the derivative of ``delay`` (n,) by the coefficients; returns
    ``(r, J)``, ``J`` (M, n, 2, P) (zeros unless ``want_jac``).
    """
    m_count, n = target.shape[0], target.shape[1]
    p_count = basis.shape[1]
    r = np.zeros((m_count, n, 2))
    jac = np.zeros((m_count, n, 2, p_count)) if want_jac else np.zeros((m_count, n, 2, 0))
    g = np.zeros((n, 2))
    ok = np.zeros(n, dtype=np.bool_)
    for m in range(m_count):
        k = 0
        total_r = np.zeros(2)
        for t in range(n):
            tot0 = 0.0
            tot1 = 0.0
            sl0 = 0.0
            sl1 = 0.0
            cnt = 0
            for s in range(2):
                shift = delay[t] - period if s == 0 else delay[t]
                q = t + shift
                i0 = int(math.floor(q))
                w = q - i0
                inside = (i0 >= 0 and i0 + 1 <= n - 1) or (i0 == n - 1 and w == 0)
                if not inside:
                    continue
                a = min(max(i0, 0), n - 1)
                b = min(max(i0 + 1, 0), n - 1)
                v0 = (1 - w) * track[m, a, 0] + w * track[m, b, 0]
                v1 = (1 - w) * track[m, a, 1] + w * track[m, b, 1]
                f0 = not math.isnan(v0)
                f1 = not math.isnan(v1)
                if f0:
                    tot0 = tot0 + v0
                    sl0 = sl0 + (track[m, b, 0] - track[m, a, 0])
                if f1:
                    tot1 = tot1 + v1
                    sl1 = sl1 + (track[m, b, 1] - track[m, a, 1])
                if f0 and f1:
                    cnt += 1
            den = max(cnt, 1)
            if cnt == 0:
                r0 = math.nan
                r1 = math.nan
            else:
                r0 = target[m, t, 0] - tot0 / den
                r1 = target[m, t, 1] - tot1 / den
            ok[t] = own[m, t] and not math.isnan(r0) and not math.isnan(r1)
            r[m, t, 0] = r0
            r[m, t, 1] = r1
            if ok[t]:
                k += 1
                total_r[0] += r0
                total_r[1] += r1
                g[t, 0] = -sl0 / den
                g[t, 1] = -sl1 / den
            else:
                total_r[0] += 0.0
                total_r[1] += 0.0
                g[t, 0] = 0.0
                g[t, 1] = 0.0
        keep = k >= min_frames
        mean0 = total_r[0] / max(k, 1)
        mean1 = total_r[1] / max(k, 1)
        for t in range(n):
            if keep and ok[t]:
                r[m, t, 0] = r[m, t, 0] - mean0
                r[m, t, 1] = r[m, t, 1] - mean1
            else:
                r[m, t, 0] = 0.0
                r[m, t, 1] = 0.0
        if want_jac and keep:
            for c in range(2):
                for p in range(p_count):
                    acc = 0.0
                    for t in range(n):
                        acc += g[t, c] * basis[t, p]
                    dmean = acc / max(k, 1)
                    for t in range(n):
                        if ok[t]:
                            jac[m, t, c, p] = g[t, c] * basis[t, p] - dmean
    return r, jac
