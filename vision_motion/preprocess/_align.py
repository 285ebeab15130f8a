"""Phase alignment: where the normalised cycle starts (step 8 of :func:`make_pattern`)."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import check_array, check_number
from ..containers import N_STEPS, Pattern, step_phases
from ..markers import N_MARKERS
from ..periodic import FourierFit

N_PHASE_CANDIDATES: int = 120
"""Start phases tried by :func:`align_phase` before the sub-step refinement."""

FINE_STEPS: int = 10
"""Sub-steps per coarse candidate spacing on each side in :func:`align_phase`'s refinement."""

CostFunction = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""Candidates (B, N_STEPS, N_MARKERS, 2) -> (least cost over the references (B,), index of that reference (B,))."""


@dataclass(frozen=True)
class PhaseAlignment:
    """Result of :func:`align_phase`.

    Attributes
    ----------
    start_phase : float
        Phase in [0, 1) (cycles from clip frame 0) where the pattern starts.
    cost : float
        Cost of the chosen start against the nearest reference (squared
        distance in hip-head units^2 for ``"l2"``).
    reference_index : int
        Which of the references was nearest.
    method : str
        Name of the cost (``"l2"`` for :func:`align_phase`).
    """

    start_phase: float
    cost: float
    reference_index: int
    method: str


def reference_cycles(reference: Any) -> np.ndarray:
    """Reference cycles as (R, N_STEPS, N_MARKERS, 2) from None, a Pattern, an array or a list of Patterns.

    None means the built-in references (:func:`vision_motion.references.builtin_references`, part of the
    built-in recipe: the only place that builds cycles from the walker).
    """
    if reference is None:
        from ..references import builtin_references

        return builtin_references()
    if isinstance(reference, Pattern):
        reference = reference.points[None]
    elif isinstance(reference, (list, tuple)):
        reference = [getattr(r, "points", r) for r in reference]
    arr = np.asarray(reference, float) if not isinstance(reference, np.ndarray) else reference
    if arr.ndim == 3:
        arr = arr[None]
    fix = "Pass a Pattern, an array (N_STEPS, N_MARKERS, 2), or a list/array of them."
    return check_array(arr, "reference", (None, N_STEPS, N_MARKERS, 2), fix=fix)


def l2_cost(refs: np.ndarray) -> CostFunction:
    """Squared distance (summed over steps, markers and coordinates) to the nearest of ``refs`` (R, N_STEPS, N_MARKERS, 2)."""
    flat = refs.reshape(refs.shape[0], -1)
    sq = (flat**2).sum(axis=1)

    def l2(cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = cands.reshape(cands.shape[0], -1)
        d = (c**2).sum(axis=1)[:, None] - 2.0 * c @ flat.T + sq[None, :]
        return d.min(axis=1), d.argmin(axis=1)

    return l2


def search_phase(fit: FourierFit, cost: CostFunction, method: str, n_candidates: int = N_PHASE_CANDIDATES) -> PhaseAlignment:
    """The start phase minimising ``cost``: a coarse grid, a grid ten times finer around the best, a parabola.

    Parameters
    ----------
    fit : FourierFit
        Fit of the normalised, sense-corrected points.
    cost : CostFunction
        Cost of candidate cycles (B, N_STEPS, N_MARKERS, 2) against the references.
    method : str
        Name of the cost, stored in the result.
    n_candidates : int
        Coarse start phases tried (the smaller phase wins ties).

    Returns
    -------
    PhaseAlignment
    """
    steps = step_phases()
    coarse = np.arange(n_candidates) / n_candidates
    c, _ = cost(fit.at_phase(coarse[:, None] + steps[None, :]))
    i = int(np.argmin(c))
    d = 1.0 / n_candidates
    fine = coarse[i] + np.linspace(-d, d, 2 * FINE_STEPS + 1)
    cf, which = cost(fit.at_phase(fine[:, None] + steps[None, :]))
    j = int(np.argmin(cf))
    best, best_cost, best_ref = fine[j], float(cf[j]), int(which[j])
    if 0 < j < fine.size - 1:
        y0, y1, y2 = cf[j - 1], cf[j], cf[j + 1]
        den = y0 - 2 * y1 + y2
        if den > 0:
            cand = fine[j] + 0.5 * (y0 - y2) / den * (fine[1] - fine[0])
            cc, wc = cost(fit.at_phase(cand + steps)[None])
            if cc[0] <= best_cost:
                best, best_cost, best_ref = cand, float(cc[0]), int(wc[0])
    return PhaseAlignment(float(best % 1.0), best_cost, best_ref, method)


def align_phase(fit: FourierFit, reference: Any = None, *, n_candidates: int = N_PHASE_CANDIDATES) -> PhaseAlignment:
    """Choose where the cycle starts: the start phase nearest to a reference cycle.

    Rule (deterministic): the periodic fit is resampled on the closed 21-step
    grid from each of ``n_candidates`` equally spaced start phases; the start
    whose pattern is nearest (squared distance summed over steps, markers and
    coordinates) to any of the reference cycles wins (the smaller phase on
    ties), then it is refined on a grid ten times finer around it and by a
    parabola through the three best neighbours (:func:`search_phase`). A
    family of references (walk, run, limp, march degrees, views) keeps
    time-warped styles such as the limp at their true phase 0, which a single
    walk reference would pull off it (measured by ``scripts/bench_patterns.py``).

    Parameters
    ----------
    fit : FourierFit
        Fit of the normalised, sense-corrected points.
    reference : Pattern, ndarray (N_STEPS, N_MARKERS, 2) or (R, N_STEPS, N_MARKERS, 2), or list of Pattern, optional
        Reference cycle(s) starting at phase 0; default the built-in references
        (:func:`vision_motion.references.builtin_references`). A model passes its prototypes.
    n_candidates : int
        Coarse start phases tried.

    Returns
    -------
    PhaseAlignment
    """
    refs = reference_cycles(reference)
    n_candidates = check_number(n_candidates, "n_candidates", low=4, integer=True)
    return search_phase(fit, l2_cost(refs), "l2", n_candidates)
