"""Spatio-temporal correspondence between gait cycles, and motion morphing.

Giese & Poggio (2000), sections 3-4, 5.2-5.3 and the Appendix (eq. 11-17). A
*pattern* ``x2`` is expressed against a *reference* ``x1`` by temporal shifts
``tau`` and spatial shifts ``xi`` (eq. 2-3)::

    pattern(t) = reference(t + tau(t)) + xi(t)

and prototypes expressed against one reference combine linearly (eq. 4):
:func:`synthesize` warps the reference by ``sum_p c_p tau_p`` and adds
``sum_p c_p xi_p``.

Orientation of the fields
-------------------------
The fields live on the **pattern's** time axis: the dynamic programming path
steps through the pattern index ``m = 0 .. N-1`` by one and chooses the matched
reference index ``r[m]`` with ``r[m-1] <= r[m] <= r[m-1] + 2`` (eq. 13),
``r[0] = 0``, ``r[N-1] = N-1`` (eq. 7) and ``2m - (N-1) <= r[m] <= 2m`` (eq. 14,
implied by the other two) -- dtw-python's ``asymmetric`` step pattern with the
pattern as the query, written once as data in ``_steps.py``. The local error is
``E_d(m, r) = |ref[r] - pat[m]|^2 + lam (r - m)^2`` (eq. 11, ``T = 1`` step) and
the path cost its sum over ``m`` (eq. 12). The continuous step (eq. 15-17) then
finds, for every ``m``, the optimal sub-step reference time ``s[m] = m + tau[m]``
on the two interpolation intervals around ``r[m]`` in closed form and keeps the
better one; ``xi[m] = pat[m] - ref(s[m])``. ``tau[0] = tau[N-1] = 0`` and
``t + tau(t)`` is non-decreasing (eq. 6-7) in every result, and
``warp(reference, correspond(reference, p))`` reproduces ``p`` exactly on the grid.

Units and lambda
----------------
Time in steps of the closed 21-step grid (row ``k`` = phase ``k / 20``), space in
hip-head units (the units of :class:`~vision_motion.containers.Pattern`).
``lam`` therefore has units of (hip-head units / step)^2: a temporal shift of
one step costs as much as a spatial displacement of ``sqrt(lam)`` hip-head
units summed in quadrature over the 12 points x 2 coordinates. Small ``lam``
explains differences by time where possible, large ``lam`` by space
(``scripts/paper/fig5_limp_warp.py`` sweeps it). The paper's values are in unstated
units and not comparable. The weight estimation of the recognition stage weighs
temporal against spatial field errors the same way; ``lambda_a = lam`` keeps its
units consistent.

Accuracy options (beyond the Appendix)
--------------------------------------
``upsample=U`` (default 4): the reference is evaluated by periodic
trigonometric (band-limited) interpolation of the closed cycle instead of the
linear interpolation of eq. 15, and the continuous step searches the paper's
two intervals ``[r-1, r+1]`` on the ``U`` times denser resampling (the best
dense sample, then eq. 17 on its two dense intervals). :func:`warp`,
:func:`warp_at` and :func:`synthesize` use the same interpolant -- pass the same
``upsample`` (the defaults agree). ``upsample=1`` is exactly the paper's algorithm.

``tau_modes=K`` (default 3): the temporal shifts are replaced by their
least-squares projection on ``sin(pi j t / 20)``, ``j = 1..K`` (a smooth time
map with fixed ends) before ``xi`` is computed as the residual; the grid
identity still holds exactly, and the 21-step fields then describe the motion
*between* the steps far better (``scripts/paper/fig4_correspondence.py`` measures it).
``tau_modes=0`` keeps the raw eq. 17 result.

Engine
------
One compiled per-pattern routine (``_kernel.py``, numba, loaded on the first
call and cached on disk) computes every correspondence; only the dot products
the path can use are formed. Batches run it in one compiled loop; a single
:func:`correspond` makes one compiled call that also checks the pattern, on
the inputs prepared for the last reference (recognised by its bytes, so an
in-place change is seen), so that its overhead stays small next to the
computation. The tests check the engine against a deliberately naive
implementation of the same equations and the single call against the batch;
``scripts/bench_correspondence.py`` times both.

Examples
--------
>>> import numpy as np
>>> from vision_motion import correspond, walker_pattern, warp
>>> ref, pat = walker_pattern("walk"), walker_pattern("limp")
>>> c = correspond(ref, pat)
>>> bool(np.allclose(warp(ref, c).points, pat.points))
True
>>> float(c.tau[0]), float(c.tau[-1])
(0.0, 0.0)
"""
from __future__ import annotations

from ._api import centroid_reference, combine, correspond, correspond_batch, synthesize, warp, warp_at
from ._batch import CorrespondenceBatch
from ._checks import DEFAULT_LAMBDA, DEFAULT_TAU_MODES, DEFAULT_UPSAMPLE, MAX_UPSAMPLE
from ._naturalness import NATURALNESS_THRESHOLD, Naturalness, naturalness

__all__ = [
    "DEFAULT_LAMBDA",
    "DEFAULT_TAU_MODES",
    "DEFAULT_UPSAMPLE",
    "MAX_UPSAMPLE",
    "NATURALNESS_THRESHOLD",
    "CorrespondenceBatch",
    "Naturalness",
    "centroid_reference",
    "combine",
    "correspond",
    "correspond_batch",
    "naturalness",
    "synthesize",
    "warp",
    "warp_at",
]
