"""Periodic trigonometric (band-limited) interpolation of a closed cycle.

One interpolant for the whole package: :func:`vision_motion.containers.cycle_at`
and the correspondence stage (:mod:`vision_motion.correspondence`) both
evaluate a cycle between its samples through this module. It depends on numpy
only, so the low-level containers module can import it without a cycle.

A closed cycle of ``n + 1`` rows repeats its first row as the last one; the
``n`` distinct rows (``n`` even for the 21-step grid) are the samples of one
period, and the interpolant is the trigonometric polynomial of degree ``n / 2``
through them, the Nyquist term as a cosine.
"""
from __future__ import annotations

import functools

import numpy as np


def trig_coefficients(samples: np.ndarray) -> np.ndarray:
    """Complex trigonometric coefficients of one period of samples.

    Parameters
    ----------
    samples : ndarray, shape (n, D)
        The ``n`` distinct rows of a closed cycle (its repeated last row dropped).

    Returns
    -------
    ndarray, shape (n // 2 + 1, D), complex
        ``c_k`` such that ``x(s) = Re sum_k c_k exp(2 pi i k s / n)`` (``s`` in samples).
    """
    n = samples.shape[0]
    coef = np.fft.rfft(samples, axis=0) / n
    coef[1 : (n + 1) // 2] *= 2.0
    return coef


def trig_eval(coef: np.ndarray, s: np.ndarray, n: int) -> np.ndarray:
    """The interpolant of :func:`trig_coefficients` (``n`` samples per period) at times ``s`` (samples, any shape).

    Returns
    -------
    ndarray, shape s.shape + (D,)
    """
    h = coef.shape[0] - 1
    s = np.asarray(s, dtype=np.float64)
    z = np.empty(s.shape + (h + 1,), complex)
    z[..., 0] = 1.0
    z[..., 1:] = np.exp((2j * np.pi / n) * s)[..., None]
    np.cumprod(z[..., 1:], axis=-1, out=z[..., 1:])
    return (z.reshape(-1, h + 1) @ coef).real.reshape(s.shape + (coef.shape[1],))  # one GEMM


@functools.lru_cache(maxsize=None)
def trig_matrix(n_rows: int, upsample: int) -> np.ndarray:
    """The interpolant as a matrix: a closed cycle of ``n_rows`` rows -> its ``(n_rows - 1) upsample + 1`` dense rows.

    Row ``j`` evaluates the cycle at time ``j / upsample`` (samples); the last
    input row is ignored as a repeat of the first, and the result is exact at
    the original rows. Read-only, shape ``((n_rows - 1) upsample + 1, n_rows)``.
    """
    n = n_rows - 1
    s = np.arange(n * upsample + 1) / upsample
    out = np.zeros((s.size, n_rows))
    out[:, :n] = _dirichlet(s[:, None] - np.arange(n)[None, :], n)
    out.setflags(write=False)
    return out


def _dirichlet(delta: np.ndarray, n: int) -> np.ndarray:
    """Weight of sample ``j`` at time ``j + delta`` for ``n`` (even) samples per period: ``sum_j x_j K(s - j)``."""
    k = np.arange(1, n // 2)
    theta = 2.0 * np.pi * delta / n
    val = 1.0 + 2.0 * np.cos(theta[..., None] * k).sum(-1) + np.cos(np.pi * delta)
    return val / n
