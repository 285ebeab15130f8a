"""The step rule of the dynamic programming (eq. 13-14), written once, as data.

Like dtw-python's ``stepPattern``: the compiled kernel
(:mod:`vision_motion.correspondence._kernel`) receives :data:`ADVANCES` and the
band of :func:`band` as arrays and contains no rule of its own, and the naive
reference of the tests derives its recursion from the same two objects.

The path steps through the pattern index ``m = 0 .. M-1`` by one and chooses
the matched reference index ``r[m]``; ``r[0] = 0`` and ``r[M-1] = R-1`` (eq. 7).
"""
from __future__ import annotations

import numpy as np

ADVANCES: tuple[int, ...] = (1, 0, 2)
"""Permitted advances ``r[m] - r[m-1]`` of the reference index per pattern step
(eq. 13: ``r[m-1] <= r[m] <= r[m-1] + 2``), in the order of preference on
ties: the diagonal first, then staying, then skipping (dtw-python's
``asymmetric`` pattern with the pattern as the query)."""


def band(n_pattern: int, n_reference: int, advances: tuple[int, ...] = ADVANCES) -> tuple[np.ndarray, np.ndarray]:
    """The cells a path can visit (eq. 14): reachable from the start and able to reach the end.

    Parameters
    ----------
    n_pattern, n_reference : int
        Lengths ``M`` and ``R`` of the two sequences.
    advances : tuple of int, default ADVANCES

    Returns
    -------
    lo, hi : ndarray, shape (n_pattern,), int64
        ``lo[m] <= r[m] <= hi[m]``; for eq. 13 on the 21-step grid this is
        ``2m - (N-1) <= r[m] <= 2m`` (clipped to ``[0, N-1]``), implied by the
        advances and the fixed end points.
    """
    a_min, a_max = min(advances), max(advances)
    m = np.arange(n_pattern)
    last = n_reference - 1
    lo = np.maximum(a_min * m, last - a_max * (n_pattern - 1 - m))
    hi = np.minimum(a_max * m, last - a_min * (n_pattern - 1 - m))
    return np.maximum(lo, 0).astype(np.int64), np.minimum(hi, last).astype(np.int64)
