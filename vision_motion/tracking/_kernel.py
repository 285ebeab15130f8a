"""Compiled hot loops of the tracking stage (numba): window measurement, region search, per-frame update.

:func:`measure_windows` gives every window the colour weight of each pixel it
reads (chroma along the marker's hue minus the noise floor, where the hue is
within the band; see :mod:`vision_motion.tracking.detect`), their sum and
first moments, with pixels outside the frame weighing nothing. It reads the
frame in place (no gather of the windows into a new array) and skips the hue
test of pixels whose chroma is below the floor, which keeps the per-frame cost
small (measured by ``scripts/bench_tracking.py``). ``tests/_reference_tracking.py``
holds plain reference loops of the three kernels that the tests compare them
with. ``nogil``: the decoding thread runs meanwhile. Compiled code is cached on
disk (``cache=True``); the stage modules load this module lazily through
:func:`vision_motion._compiled.compiled`.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def measure_windows(frame, centers, markers, half, step, folded, floor, denom, out_centers, area, clipped):  # pragma: no cover - compiled
    """Weighted centroids and areas of square windows.

    Parameters
    ----------
    frame : ndarray, shape (h, w, 3), uint8
    centers : ndarray, shape (M, 2), float64
        Window centres (x, y); rounded to the nearest pixel (``np.rint``).
        Non-finite centres give zero moments (and count as clipped).
    markers : ndarray, shape (M,), int64
    half, step : int
        Window half-size; every ``step``-th row and column is read, at offsets
        ``-(half // step) * step .. half``.
    folded : ndarray, shape (N_MARKERS, 3, 3), float32
        BGR -> (p, t p - q, t p + q) per marker (``detect._folded``).
    floor : float
        Chroma noise floor.
    denom : ndarray, shape (N_MARKERS,), float64
        Weight of a fully covered pixel of each marker (``FULL_CHROMA - floor``).
    out_centers : ndarray, shape (M, 2), float64, output
        Weighted centroids (x, y); NaN where the weight is zero.
    area : ndarray, shape (M,), float64, output
        Sum of weights * step**2 / denom (0 where empty).
    clipped : ndarray, shape (M,), bool, output
        The window reached outside the frame.
    """
    h, w = frame.shape[0], frame.shape[1]
    reach = (half // step) * step
    fl = np.float32(floor)
    for i in range(markers.shape[0]):
        out_centers[i, 0] = np.nan
        out_centers[i, 1] = np.nan
        area[i] = 0.0
        clipped[i] = False
        cxf, cyf = centers[i, 0], centers[i, 1]
        if not (np.isfinite(cxf) and np.isfinite(cyf)):
            clipped[i] = reach > 0          # such a window stands at (0, 0)
            continue
        x0 = int(np.rint(cxf))
        y0 = int(np.rint(cyf))
        if x0 - reach < 0 or y0 - reach < 0 or x0 + reach >= w or y0 + reach >= h:
            clipped[i] = True
        m = markers[i]
        a0, a1, a2 = folded[m, 0, 0], folded[m, 1, 0], folded[m, 2, 0]
        b0, b1, b2 = folded[m, 0, 1], folded[m, 1, 1], folded[m, 2, 1]
        c0, c1, c2 = folded[m, 0, 2], folded[m, 1, 2], folded[m, 2, 2]
        tot = 0.0
        sx = 0.0
        sy = 0.0
        for dy in range(-reach, reach + 1, step):
            y = y0 + dy
            if y < 0 or y >= h:
                continue
            for dx in range(-reach, reach + 1, step):
                x = x0 + dx
                if x < 0 or x >= w:
                    continue
                bb = np.float32(frame[y, x, 0])
                gg = np.float32(frame[y, x, 1])
                rr = np.float32(frame[y, x, 2])
                p = bb * a0 + gg * a1 + rr * a2
                if p <= fl:
                    continue
                if bb * b0 + gg * b1 + rr * b2 < 0 or bb * c0 + gg * c1 + rr * c2 < 0:
                    continue
                wt = np.float64(p - fl)
                tot += wt
                sx += wt * dx
                sy += wt * dy
        if tot > 0:
            out_centers[i, 0] = x0 + sx / tot
            out_centers[i, 1] = y0 + sy / tot
            area[i] = tot * (step * step) / denom[m]


@njit(cache=True, nogil=True)
def coarse_peaks(frame, markers, xs, ys, folded, floor, centers, best):  # pragma: no cover - compiled
    """Strongest 3 x 3 neighbourhood of colour weights on a coarse grid, per marker.

    The loop of :func:`vision_motion.tracking.detect.coarse_peaks`: the weight of each marker at the grid points ``(xs[i], ys[j])``, summed over
    3 x 3 grid neighbourhoods; ``centers[k]`` gets the grid point (x, y) at the
    centre of the strongest one (the first in row-major order on ties), NaN when
    every sum is 0, and ``best[k]`` that sum.
    """
    ny, nx = ys.shape[0], xs.shape[0]
    fl = np.float32(floor)
    wt = np.empty((ny, nx), np.float32)
    for k in range(markers.shape[0]):
        m = markers[k]
        a0, a1, a2 = folded[m, 0, 0], folded[m, 1, 0], folded[m, 2, 0]
        b0, b1, b2 = folded[m, 0, 1], folded[m, 1, 1], folded[m, 2, 1]
        c0, c1, c2 = folded[m, 0, 2], folded[m, 1, 2], folded[m, 2, 2]
        for j in range(ny):
            y = ys[j]
            for i in range(nx):
                x = xs[i]
                bb = np.float32(frame[y, x, 0])
                gg = np.float32(frame[y, x, 1])
                rr = np.float32(frame[y, x, 2])
                p = bb * a0 + gg * a1 + rr * a2
                v = np.float32(0.0)
                if p > fl and bb * b0 + gg * b1 + rr * b2 >= 0 and bb * c0 + gg * c1 + rr * c2 >= 0:
                    v = p - fl
                wt[j, i] = v
        top = np.float32(0.0)
        bj = -1
        bi = -1
        for j in range(1, ny - 1):
            for i in range(1, nx - 1):
                acc = np.float32(0.0)
                for dj in range(-1, 2):
                    for di in range(-1, 2):
                        acc += wt[j + dj, i + di]
                if acc > top:
                    top = acc
                    bj = j
                    bi = i
        best[k] = top
        if bj < 0:
            centers[k, 0] = np.nan
            centers[k, 1] = np.nan
        else:
            centers[k, 0] = xs[bi]
            centers[k, 1] = ys[bj]


@njit(cache=True, nogil=True)
def judge_and_update(state, idx, cen, area, typical, lo, hi, smoothing, reacquired, out, vis):  # pragma: no cover - compiled
    """The judging and state update of :meth:`vision_motion.tracking.tracker._Tracker.step` for measured markers.

    Parameters
    ----------
    state : vision_motion.tracking.tracker._State
        Per-marker tracking state (arrays of length N_MARKERS), updated in place.
    idx : ndarray, shape (M,), int64
        Markers measured in this frame.
    cen : ndarray, shape (M, 2), float64
        Their measured centres (x, y).
    area, typical : ndarray, shape (M,), float64
        Their measured and expected blob areas.
    lo, hi : float
        Range of the (relative) area ratio of a visible marker.
    smoothing : float
        Weight of the newest area in the running expected area.
    reacquired : ndarray, shape (N_MARKERS,), int64
        Count of re-acquisitions per marker, updated in place.
    out : ndarray, shape (N_MARKERS, 2), float64; vis : ndarray, shape (N_MARKERS,), bool
        This frame's points and visibility, set for the good markers.

    Returns
    -------
    ratio : ndarray, shape (M,), float64
        area / typical, divided by the mean ratio of the plausible markers
        (0.6-1.6) when there are at least three.
    good : ndarray, shape (M,), bool
        Ratios within [lo, hi].
    back : int
        Number of markers back from lost.

    Every good marker ``m = idx[j]`` takes the measurement ``cen[j]``:
    velocity over the frames since its last measurement, acceleration from two
    measured steps, streak, expected area (running mean with weight
    ``smoothing``), miss and LK counters reset, and a lost marker is back
    (velocity and acceleration 0, ``reacquired[m] += 1``); ``out`` and ``vis``
    get the point.
    """
    pos, vel, acc, seen, streak = state.pos, state.vel, state.acc, state.seen, state.streak
    s_area, miss, lk_run, lost = state.area, state.miss, state.lk_run, state.lost
    n = idx.shape[0]
    ratio = np.empty(n)
    good = np.empty(n, np.bool_)
    total = 0.0
    count = 0
    for j in range(n):
        ratio[j] = area[j] / typical[j]
        if ratio[j] > 0.6 and ratio[j] < 1.6:
            total += ratio[j]
            count += 1
    if count >= 3:
        mean = total / count
        for j in range(n):
            ratio[j] = ratio[j] / mean
    back = 0
    for j in range(n):
        good[j] = ratio[j] >= lo and ratio[j] <= hi
        if not good[j]:
            continue
        m = idx[j]
        before = miss[m] == 0
        use_acc = before and streak[m] >= 2
        for d in range(2):
            nv = (cen[j, d] - seen[m, d]) / (miss[m] + 1)
            acc[m, d] = (nv - vel[m, d]) if use_acc else 0.0
            vel[m, d] = nv
        streak[m] = streak[m] + 1 if before else 1
        if lost[m]:
            reacquired[m] += 1
            lost[m] = False
            vel[m, 0] = 0.0
            vel[m, 1] = 0.0
            acc[m, 0] = 0.0
            acc[m, 1] = 0.0
            back += 1
        for d in range(2):
            pos[m, d] = cen[j, d]
            seen[m, d] = cen[j, d]
            out[m, d] = cen[j, d]
        s_area[m] += smoothing * (area[j] - s_area[m])
        miss[m] = 0
        lk_run[m] = 0
        vis[m] = True
    return ratio, good, back
