"""Phase alignment by the spatio-temporal correspondence cost (eq. 12), beside the product's L2 distance.

:func:`vision_motion.preprocess.align_phase` minimises the squared distance to
the nearest reference; this variant minimises ``correspond_batch(reference,
candidates, lam).cost``. On the synthetic walker the correspondence cost is
flatter in the start phase (it absorbs part of any shift as a time warp) and
errs more than the L2 distance (measured by ``scripts/bench_patterns.py``),
hence the product's choice.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import check_choice, check_number
from ..containers import Pattern, Trajectories, step_phases
from ..periodic import DEFAULT_ORDER, FourierFit
from ..preprocess import (N_PHASE_CANDIDATES, CostFunction, PhaseAlignment, align_phase, fit_cycle, pattern_from_cycle,
                          reference_cycles, search_phase, with_symmetry_check)

__all__ = ["ALIGN_METHODS", "MAX_CORRESPONDENCE_REFERENCES", "correspondence_cost", "align_phase_by", "make_pattern"]

ALIGN_METHODS: tuple[str, ...] = ("l2", "correspondence")
"""Costs :func:`align_phase_by` can minimise."""

MAX_CORRESPONDENCE_REFERENCES: int = 3
"""With ``method="correspondence"`` only this many references (the nearest by L2) are costed."""


def correspondence_cost(refs: np.ndarray, lam: float | None = None) -> CostFunction:
    """Least correspondence cost (eq. 12) over ``refs`` (R, N_STEPS, N_MARKERS, 2); ``lam`` None = its default."""
    from ..correspondence import DEFAULT_LAMBDA, correspond_batch

    lam_ = DEFAULT_LAMBDA if lam is None else lam

    def dtw(cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.stack([np.asarray(correspond_batch(r, cands, lam_).cost, float) for r in refs], axis=1)
        return d.min(axis=1), d.argmin(axis=1)

    return dtw


def align_phase_by(fit: FourierFit, reference: Any = None, *, method: str = "l2", lam: float | None = None,
                   n_candidates: int = N_PHASE_CANDIDATES) -> PhaseAlignment:
    """:func:`vision_motion.preprocess.align_phase` with a choice of cost.

    Parameters
    ----------
    fit : FourierFit
    reference : as :func:`vision_motion.preprocess.align_phase`
    method : {"l2", "correspondence"}
        ``"l2"`` is the product's :func:`~vision_motion.preprocess.align_phase`;
        ``"correspondence"`` costs the :data:`MAX_CORRESPONDENCE_REFERENCES`
        references nearest by L2 with the correspondence cost.
    lam : float, optional
        Space-time trade-off of the correspondence (its default when None).
    n_candidates : int

    Returns
    -------
    PhaseAlignment
        ``method`` records the cost.
    """
    method = check_choice(method, "method", ALIGN_METHODS)
    if method == "l2":
        return align_phase(fit, reference, n_candidates=n_candidates)
    refs = reference_cycles(reference)
    n_candidates = check_number(n_candidates, "n_candidates", low=4, integer=True)
    keep = np.arange(refs.shape[0])
    if refs.shape[0] > MAX_CORRESPONDENCE_REFERENCES:
        # the correspondence costs only the references nearest by L2 (a large family would be slow)
        coarse = np.arange(n_candidates) / n_candidates
        cands = fit.at_phase(coarse[:, None] + step_phases()[None, :])
        flat = refs.reshape(refs.shape[0], -1)
        c2 = cands.reshape(n_candidates, -1)
        d2 = (c2**2).sum(1)[:, None] - 2.0 * c2 @ flat.T + (flat**2).sum(1)[None, :]
        keep = np.argsort(d2.min(axis=0), kind="stable")[:MAX_CORRESPONDENCE_REFERENCES]
    cost_sub = correspondence_cost(refs[keep], lam)

    def cost(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        value, which = cost_sub(c)
        return value, keep[which]

    return search_phase(fit, cost, method, n_candidates)


def make_pattern(traj: Trajectories, *, reference: Any = None, order: int = DEFAULT_ORDER, lam: float | None = None,
                 cycles: int | str = "auto", align: str = "l2", period_frames: float | None = None) -> Pattern:
    """:func:`vision_motion.preprocess.make_pattern` with the alignment cost ``align`` (see :func:`align_phase_by`)."""
    cf = fit_cycle(traj, order=order, cycles=cycles, period_frames=period_frames)
    return with_symmetry_check(pattern_from_cycle(cf, align_phase_by(cf.fit, reference, method=align, lam=lam)), traj)
