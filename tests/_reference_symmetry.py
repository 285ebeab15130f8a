"""The finite-difference fit of the left/right delay (:func:`vision_motion.symmetry.fit_delay` before its analytic Jacobian).

``scipy.optimize.least_squares`` differentiating a per-marker loop of
:func:`vision_motion.symmetry.partner_prediction` numerically; the tests check that the shipped fit (analytic
Jacobian, vectorised residual) reaches the same optimum where this one finds it, and never a higher cost on
noise-free time warps.
"""
from __future__ import annotations

import numpy as np

from vision_motion.markers import MARKER_NAMES, MIRROR_INDEX
from vision_motion.symmetry import DELAY_GAIN, DELAY_ORDER, LATERAL, MIN_OFFSET_FRAMES, delay_series, partner_prediction


def fit_delay_fd(rel: np.ndarray, period: float, side: str) -> tuple[np.ndarray, float]:
    """Phase-dependent delay from the ``side`` markers to their partners, fitted on the frames where both are seen.

    A symmetric gait has a constant delay of half a cycle; a time-warped one
    (a limp) does not. The delay is ``period/2`` plus a Fourier series of
    order :data:`DELAY_ORDER` in the phase, fitted by least squares to the
    markers of ``side`` that are seen together with their partner (each
    marker's constant offset removed); it is kept only when it explains the
    measured samples clearly better (:data:`DELAY_GAIN`) than a constant.

    Parameters
    ----------
    rel : ndarray, shape (n, N_MARKERS, 2)
        Hip-relative points divided by the hip-head distance, NaN unknown.
    period : float
        Frames per cycle.
    side : {"left", "right"}

    Returns
    -------
    delay : ndarray, shape (n,)
        Frames ahead to the partner's matching posture.
    gain : float
        Share of the squared residual removed by the fit (0 when kept constant).
    """
    n = rel.shape[0]
    coef, c0, c1 = fit_delay_coef_fd(rel, period, side)
    gain = 1.0 - c1 / c0 if c0 > 0 else 0.0
    if coef is None or gain < DELAY_GAIN:
        return delay_series(np.zeros(2 * DELAY_ORDER), period, n), 0.0
    return delay_series(coef, period, n), gain


def loop_residual(rel: np.ndarray, period: float, side: str):
    """The residual of the fit as a function of the delay coefficients, one marker at a time."""
    n = rel.shape[0]
    ms = [m for m in LATERAL if MARKER_NAMES[m].startswith(side)]
    own = np.isfinite(rel[:, ms]).all(axis=-1)

    def resid(coef: np.ndarray) -> np.ndarray:
        d = delay_series(coef, period, n)
        out = []
        for j, m in enumerate(ms):
            r = rel[:, m] - partner_prediction(rel, MIRROR_INDEX[m], period, d)
            ok = own[:, j] & np.isfinite(r).all(axis=1)
            if ok.sum() < MIN_OFFSET_FRAMES:
                out.append(np.zeros((own.shape[0], 2)))
                continue
            r = np.where(ok[:, None], r - r[ok].mean(axis=0), 0.0)
            out.append(r)
        return np.concatenate(out).ravel()

    return resid, own


def fit_delay_coef_fd(rel: np.ndarray, period: float, side: str):
    """``(coef or None, c0, c1)`` as :func:`vision_motion.symmetry._partner._fit_delay_coef`, by finite differences."""
    from scipy.optimize import least_squares

    resid, own = loop_residual(rel, period, side)
    x0 = np.zeros(2 * DELAY_ORDER)
    c0 = float(np.sum(resid(x0) ** 2))
    if c0 <= 0 or own.sum() < period:
        return None, c0, c0
    sol = least_squares(resid, x0, bounds=(-period / 4, period / 4), diff_step=0.5 / period)
    return sol.x, c0, float(np.sum(resid(sol.x) ** 2))
