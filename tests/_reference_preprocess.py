"""Deliberately naive reference of :func:`vision_motion.preprocess.select_cycles`: every window refitted.

The implementation before the running-sum screen (:func:`vision_motion.preprocess.window_scores`): every
window of ``k`` whole cycles is scored by its own least-squares Fourier fit, which costs about the cube of
the number of cycles. The tests check that the shipped function chooses the same frames.
"""
from __future__ import annotations

import math

import numpy as np

from vision_motion.periodic import DEFAULT_ORDER, fit_residual
from vision_motion.preprocess import CYCLE_SLACK


def select_cycles_naive(body, period, cycles="auto", *, order=DEFAULT_ORDER, tolerance=1.25, slack=CYCLE_SLACK,
                        weights=None, max_cycles=None):
    n = body.shape[0]
    n_whole = int(math.floor(n / period + 0.02))
    if cycles == "all":
        return 0, n - 1, n_whole
    n_whole = max(n_whole, 1)
    if cycles == "auto":
        ks = list(range(n_whole if max_cycles is None else min(n_whole, max_cycles), 0, -1))
    else:
        ks = [int(cycles)]
    step = max(1, int(round(period / 8)))
    scores = {}
    for k in ks:
        length = min(int(round(k * period)), n - 1)
        best = (np.inf, 0)
        for s in range(0, n - length, step):
            w = None if weights is None else weights[s : s + length + 1]
            best = min(best, (fit_residual(body[s : s + length + 1], np.arange(s, s + length + 1, dtype=float), period, order, w), s))
        s = n - 1 - length
        score = fit_residual(body[s:], np.arange(s, n, dtype=float), period, order, None if weights is None else weights[s:])
        scores[k] = min(best, (score, s))
    floor_k = min(2, max(ks))
    best_rms = math.sqrt(min(v[0] for k, v in scores.items() if k >= floor_k))
    for k in ks:
        if math.sqrt(scores[k][0]) <= tolerance * best_rms + slack:
            s = scores[k][1]
            return s, s + min(int(round(k * period)), n - 1), k
    k = min(scores, key=lambda kk: scores[kk][0])
    s = scores[k][1]
    return s, s + int(round(k * period)), k
