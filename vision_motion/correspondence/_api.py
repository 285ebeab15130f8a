"""Public functions of the correspondence stage: correspondence, warping, synthesis, centroid reference."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_array, check_number, fail
from ..containers import N_STEPS, Correspondence, Pattern
from ..markers import N_MARKERS
from ._batch import CorrespondenceBatch, as_batch
from ._checks import (
    DEFAULT_LAMBDA,
    DEFAULT_TAU_MODES,
    DEFAULT_UPSAMPLE,
    DIM,
    MAX_UPSAMPLE,
    check_lam,
    check_tau_modes,
    check_upsample,
    check_weights,
    points,
    points_batch,
)
from ._interp import reference_at, time_map_at
from ._solve import LAST, prepare, solve

log = get_logger(__name__)


def correspond(reference: Pattern | np.ndarray, pattern: Pattern | np.ndarray, lam: float = DEFAULT_LAMBDA, *,
               upsample: int = DEFAULT_UPSAMPLE, tau_modes: int = DEFAULT_TAU_MODES) -> Correspondence:
    """Spatio-temporal correspondence of ``pattern`` to ``reference`` (eq. 2-3, 11-17).

    Parameters
    ----------
    reference, pattern : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
        Closed cycles in hip-head units.
    lam : float, default DEFAULT_LAMBDA
        Space-time trade-off of eq. 11 in (hip-head units / step)^2 (>= 0).
        Small: differences are explained by temporal shifts where possible;
        large: by spatial shifts.
    upsample : int, default DEFAULT_UPSAMPLE
        Run the correspondence on the cycle resampled this many times denser
        (periodic trigonometric interpolation); 1 = the paper's algorithm on the
        21 samples. Pass the same value to :func:`warp`.
    tau_modes : int, default DEFAULT_TAU_MODES
        Smooth time map: the temporal shifts are projected onto this many sine
        modes ``sin(pi j t / 20)`` (fixed ends) before the spatial shifts are
        computed; 0 = the raw result of eq. 17 (the paper). Smooth maps make
        the 21-step fields describe the movement between the steps far better
        (``scripts/paper/fig4_correspondence.py``).

    Returns
    -------
    Correspondence
        ``tau (N_STEPS,)`` in steps (``tau[0] = tau[-1] = 0``, ``t + tau``
        non-decreasing), ``xi (N_STEPS, N_MARKERS, 2)`` in hip-head units, the
        path cost of eq. 12 (the DP on the 21 steps), the discrete path ``r[m]``
        and ``lam``.

    Examples
    --------
    >>> from vision_motion import walker_pattern
    >>> c = correspond(walker_pattern("walk"), walker_pattern("limp"), lam=0.01)
    >>> c.tau.shape, c.xi.shape
    ((21,), (21, 12, 2))
    """
    if not (type(lam) is float and 0.0 <= lam < math.inf):  # the checks only for what is not plainly valid
        lam = check_lam(lam)
    if not (type(upsample) is int and 1 <= upsample <= MAX_UPSAMPLE):
        upsample = check_upsample(upsample)
    if not (type(tau_modes) is int and 0 <= tau_modes <= N_STEPS - 2):
        tau_modes = check_tau_modes(tau_modes)
    # the reference: its bytes equal to the last prepared reference's (checked then) -> the prepared kernel inputs
    ref = reference.points if isinstance(reference, Pattern) else reference
    last = LAST[0]  # one read of an immutable tuple: consistent across threads
    if not (type(ref) is np.ndarray and ref.dtype is _F64 and ref.shape == _SHAPE and ref.tobytes() == last[0]
            and lam == last[1] and upsample == last[2] and tau_modes == last[3]):
        last = prepare(points(reference, "reference").tobytes(), lam, upsample, tau_modes, DIM)
    # the pattern: the compiled call checks that it is finite (the full check below gives the message)
    pat = pattern.points if isinstance(pattern, Pattern) else pattern
    if not (type(pat) is np.ndarray and pat.dtype is _F64 and pat.shape == _SHAPE):
        pat = points(pattern, "pattern")
    if not pat.flags.c_contiguous:
        pat = np.ascontiguousarray(pat)
    if pat.flags.writeable:  # a read-only view: one compiled signature, the caller's array keeps its flags
        pat = pat.view()
        pat.setflags(write=False)
    tau, xi, path = np.empty(N_STEPS), np.empty(_SHAPE), np.empty(N_STEPS, np.int64)
    finite, cost = last[7](pat, tau, xi, path)
    if not finite:
        points(pattern, "pattern")  # raises the full check's message
        raise AssertionError("a pattern that is not finite passed the checks")  # pragma: no cover - unreachable
    # the fresh output, frozen in place: Correspondence(...) would check and copy it again
    tau.setflags(write=False)
    xi.setflags(write=False)
    path.setflags(write=False)
    out = object.__new__(Correspondence)
    fields = out.__dict__  # the fields as __init__ sets them
    fields["tau"] = tau
    fields["xi"] = xi
    fields["cost"] = cost
    fields["path"] = path
    fields["lam"] = lam
    return out


_SHAPE = (N_STEPS, N_MARKERS, 2)
_F64 = np.dtype(np.float64)


def correspond_batch(reference: Pattern | np.ndarray, patterns: Sequence[Pattern] | np.ndarray,
                     lam: float = DEFAULT_LAMBDA, *, upsample: int = DEFAULT_UPSAMPLE,
                     tau_modes: int = DEFAULT_TAU_MODES) -> CorrespondenceBatch:
    """Correspondences of ``B`` patterns to one reference at once (vectorised over the batch).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    patterns : list of Pattern or ndarray, shape (B, N_STEPS, N_MARKERS, 2)
    lam, upsample, tau_modes : see :func:`correspond`.

    Returns
    -------
    CorrespondenceBatch
        ``batch[i]`` equals ``correspond(reference, patterns[i], lam)``.
    """
    lam = check_lam(lam)
    upsample = check_upsample(upsample)
    tau_modes = check_tau_modes(tau_modes)
    ref = points(reference, "reference").reshape(N_STEPS, DIM)
    pats = points_batch(patterns, "patterns")
    b = pats.shape[0]
    tau, xi, cost, path = solve(ref, pats.reshape(b, N_STEPS, DIM), lam, upsample, tau_modes=tau_modes)
    return CorrespondenceBatch(tau=tau, xi=xi.reshape(b, N_STEPS, N_MARKERS, 2), cost=cost, path=path, lam=lam, upsample=upsample)


def warp_arrays(ref: np.ndarray, tau: np.ndarray, xi: np.ndarray, upsample: int) -> np.ndarray:
    """``ref(t + tau(t)) + xi(t)`` on the grid; ref (N, D), tau (..., N), xi (..., N, D)."""
    s = np.arange(N_STEPS) + tau
    return reference_at(ref, s, upsample) + xi


def warp(reference: Pattern | np.ndarray, correspondence: Correspondence, *,
         upsample: int = DEFAULT_UPSAMPLE) -> Pattern:
    """Evaluate ``reference(t + tau(t)) + xi(t)`` on the 21-step grid (eq. 2-3).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    correspondence : Correspondence
    upsample : int, default DEFAULT_UPSAMPLE
        As used in :func:`correspond`: 1 = linear interpolation of the reference
        (eq. 15), > 1 = periodic trigonometric interpolation.

    Returns
    -------
    Pattern
        The warped reference; equals the corresponded pattern on the grid.
    """
    upsample = check_upsample(upsample)
    if not isinstance(correspondence, Correspondence):
        raise fail("correspondence", "a Correspondence (from correspond)", type(correspondence).__name__)
    ref = points(reference, "reference").reshape(N_STEPS, DIM)
    out = warp_arrays(ref, correspondence.tau, correspondence.xi.reshape(N_STEPS, DIM), upsample)
    label = reference.label if isinstance(reference, Pattern) else None
    return Pattern(points=out.reshape(N_STEPS, N_MARKERS, 2), meta={"warped_reference": label, "upsample": upsample})


def warp_at(reference: Pattern | np.ndarray, correspondence: Correspondence, phases: np.ndarray, *,
            upsample: int = DEFAULT_UPSAMPLE) -> np.ndarray:
    """The warped reference at arbitrary phases of the cycle (for fine time grids and smooth video).

    Between the grid steps the fields are interpolated: for ``upsample=1``
    everything linearly (eq. 15); otherwise the time map ``t + tau(t)`` by a
    monotone cubic (PCHIP, so the warped time never runs backwards) and ``xi``
    and the reference trigonometrically (periodic). On the grid phases
    ``k / (N_STEPS - 1)`` this equals :func:`warp`. Phases outside [0, 1] wrap
    to the periodic continuation of the cycle.

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
    correspondence : Correspondence
    phases : array_like, shape (n,)
        Phases in cycles (0 = first row, 1 = last row).
    upsample : int
        As used in :func:`correspond`.

    Returns
    -------
    ndarray, shape (n, N_MARKERS, 2)
        Hip-head units.
    """
    upsample = check_upsample(upsample)
    if not isinstance(correspondence, Correspondence):
        raise fail("correspondence", "a Correspondence (from correspond)", type(correspondence).__name__)
    phases = check_array(phases, "phases", (None,))
    ref = points(reference, "reference").reshape(N_STEPS, DIM)
    n = N_STEPS - 1
    cycles = np.floor(phases)
    t = (phases - cycles) * n
    end = (t == 0) & (phases > 0)  # whole positive phases map to the last row of the previous cycle
    t[end] = n
    cycles[end] -= 1
    s = time_map_at(correspondence.tau, t, upsample)
    xi = reference_at(correspondence.xi.reshape(N_STEPS, DIM), t, upsample)
    return (reference_at(ref, s + cycles * n, upsample) + xi).reshape(-1, N_MARKERS, 2)


def combine(correspondences: CorrespondenceBatch | Sequence[Correspondence], weights: Any, *,
            upsample: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Linear combination of the fields (eq. 4) with the same weights for ``tau`` and ``xi``.

    Returns
    -------
    tau : ndarray, shape (N_STEPS,); xi : ndarray, shape (N_STEPS, N_MARKERS, 2)
        Where extrapolating weights (outside [0, 1]) would fold time back or
        run past the cycle, ``t + tau`` is kept in [0, N-1] and made
        non-decreasing (running maximum), so eq. 6-7 still hold; convex
        weights of valid fields never need this.
    """
    batch = as_batch(correspondences, upsample)
    w = check_weights(weights, len(batch))
    tau = w @ batch.tau
    xi = np.tensordot(w, batch.xi, axes=1)
    m = np.arange(N_STEPS)
    s = np.maximum.accumulate(np.minimum(np.maximum(m + tau, 0.0), N_STEPS - 1.0))
    tau = s - m
    tau[0] = tau[-1] = 0.0
    return tau, xi


def synthesize(reference: Pattern | np.ndarray, correspondences: CorrespondenceBatch | Sequence[Correspondence],
               weights: Any, *, upsample: int | None = None, label: str | None = None) -> Pattern:
    """Morph: warp the reference by the weighted sum of the prototypes' fields (eq. 4, 2-3).

    Parameters
    ----------
    reference : Pattern or ndarray, shape (N_STEPS, N_MARKERS, 2)
        The common reference the prototypes were corresponded to.
    correspondences : CorrespondenceBatch or list of P Correspondence
        Fields of the prototypes against ``reference``.
    weights : array_like, shape (P,)
        Any real weights: convex blends (non-negative, sum 1) interpolate,
        weights > 1 exaggerate a style. One-hot weights return the prototype.
    upsample : int, optional
        Interpolation of the reference (see :func:`warp`); defaults to the
        batch's ``upsample`` (or DEFAULT_UPSAMPLE for a list).
    label : str, optional
        Label of the returned pattern.

    Returns
    -------
    Pattern
        The synthesised cycle; ``meta["weights"]`` records the weights.
    """
    batch = as_batch(correspondences, upsample)
    ups = check_upsample(batch.upsample if upsample is None else upsample)
    ref = points(reference, "reference").reshape(N_STEPS, DIM)
    tau, xi = combine(batch, weights)
    out = warp_arrays(ref, tau, xi.reshape(N_STEPS, DIM), ups)
    w = np.asarray(weights, dtype=np.float64)
    return Pattern(points=out.reshape(N_STEPS, N_MARKERS, 2), label=label, meta={"weights": w.tolist(), "upsample": ups})


def centroid_reference(patterns: Sequence[Pattern] | np.ndarray, lam: float = DEFAULT_LAMBDA, *,
                       upsample: int = DEFAULT_UPSAMPLE, iterations: int = 1,
                       tau_modes: int = DEFAULT_TAU_MODES) -> tuple[Pattern, CorrespondenceBatch]:
    """The "centroid" reference of a set of prototypes (footnote 4) and their fields against it.

    Correspond all prototypes to the first one, move the reference to the
    average of the fields (``reference' = warp(p0, mean field)``), and express
    every prototype against the new reference; ``iterations > 1`` repeats the
    move from the new reference. One move centres the fields (a second one does
    not improve the centring, which ``meta["centring"]`` records).

    Parameters
    ----------
    patterns : list of P Pattern or ndarray, shape (P, N_STEPS, N_MARKERS, 2)
    lam, upsample, tau_modes : see :func:`correspond`.
    iterations : int, default 1

    Returns
    -------
    reference : Pattern
        Label ``"centroid"``; ``meta`` records lam, upsample, iterations and the
        mean |tau| / |xi| of the fields after each move.
    batch : CorrespondenceBatch
        The P prototypes against the reference.
    """
    lam = check_lam(lam)
    upsample = check_upsample(upsample)
    tau_modes = check_tau_modes(tau_modes)
    iterations = check_number(iterations, "iterations", low=1, high=10, integer=True)
    pats = points_batch(patterns, "patterns")
    b = pats.shape[0]
    flat = pats.reshape(b, N_STEPS, DIM)
    ref = flat[0]
    tau, xi, cost, path = solve(ref, flat, lam, upsample, tau_modes=tau_modes)
    history = []
    for _ in range(iterations):
        ref = warp_arrays(ref, tau.mean(0), xi.mean(0), upsample)
        tau, xi, cost, path = solve(ref, flat, lam, upsample, tau_modes=tau_modes)
        history.append({"mean_abs_tau": float(np.abs(tau.mean(0)).mean()), "mean_abs_xi": float(np.abs(xi.mean(0)).mean())})
    log.debug("centroid reference: %s", history)
    reference = Pattern(points=ref.reshape(N_STEPS, N_MARKERS, 2), label="centroid",
                        meta={"lam": lam, "upsample": upsample, "iterations": iterations, "centring": history})
    batch = CorrespondenceBatch(tau=tau, xi=xi.reshape(b, N_STEPS, N_MARKERS, 2), cost=cost, path=path, lam=lam, upsample=upsample)
    return reference, batch

