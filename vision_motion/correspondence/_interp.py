"""The reference and the fields between the grid steps: linear (eq. 15) or trigonometric.

``upsample = 1`` is the paper's linear interpolation; otherwise the closed
cycle is interpolated by the package's one trigonometric interpolant
(:mod:`vision_motion._trig`, also behind :func:`vision_motion.containers.cycle_at`).
"""
from __future__ import annotations

import numpy as np

from .._numeric import pchip
from .._trig import trig_coefficients, trig_eval
from ..containers import N_STEPS


def coefficients(x: np.ndarray) -> np.ndarray:
    """Trigonometric coefficients (h + 1, D) of a closed cycle ``x (N_STEPS, D)`` (its last row repeats the first)."""
    return trig_coefficients(x[: N_STEPS - 1])


def linear_at(x: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Linear interpolation (eq. 15) of a closed cycle ``x (N_STEPS, D)`` at times ``s`` (steps), periodic outside [0, N-1]."""
    n = N_STEPS - 1
    s = np.asarray(s, dtype=np.float64)
    s = np.where((s < 0) | (s > n), np.mod(s, n), s)
    i0 = np.minimum(np.floor(s).astype(np.int64), n - 1)
    f = (s - i0)[..., None]
    return x[i0] * (1.0 - f) + x[i0 + 1] * f


def reference_at(ref: np.ndarray, s: np.ndarray, upsample: int, coef: np.ndarray | None = None) -> np.ndarray:
    """The reference ``ref (N_STEPS, D)`` at continuous times ``s`` (steps): linear for upsample 1, trigonometric otherwise.

    ``coef`` are the reference's :func:`coefficients`, if at hand; returns ``s.shape + (D,)``.
    """
    if upsample == 1:
        return linear_at(ref, s)
    return trig_eval(coefficients(ref) if coef is None else coef, s, N_STEPS - 1)


def time_map_at(tau: np.ndarray, t: np.ndarray, upsample: int) -> np.ndarray:
    """``t + tau(t)`` for ``t`` in [0, N-1] steps: linear for upsample 1, else monotone cubic (PCHIP)."""
    grid = np.arange(N_STEPS, dtype=np.float64)
    if upsample == 1:
        return np.interp(t, grid, grid + tau)
    return pchip(grid, np.maximum.accumulate(grid + tau))(t)
