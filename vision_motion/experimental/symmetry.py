"""Rules for a hip seen in most frames kept out of the product (:func:`vision_motion.symmetry.fill_hip`).

The product regresses such a hip's long gaps only where the per-clip check
(:func:`vision_motion.symmetry.regression_validates`) says the regression
predicts this clip's hip better than the kinematic interpolation. The other two
rules repeat the comparison behind that default (``scripts/bench_symmetry.py
--hip-rule``): ``"regress"`` always, ``"interpolate"`` never (the gaps are left
to :func:`vision_motion.gaps.fill_gaps`). A hip seen in few frames is always
regressed.
"""
from __future__ import annotations

import functools

from .._validation import check_choice
from ..containers import Trajectories
from .. import symmetry

__all__ = ["HIP_RULES", "fill_hip_and_period", "fill_hip", "rebuild_hidden"]

HIP_RULES: tuple[str, ...] = ("validate", "regress", "interpolate")
"""What :func:`fill_hip` does with a hip seen in most frames; ``"validate"`` is the product's."""


def fill_hip_and_period(traj: Trajectories, *, min_fraction: float = symmetry.MIN_FRACTION,
                        max_gap_cycles: float = symmetry.HIP_MAX_GAP_CYCLES, rule: str = "validate",
                        period_frames: float | None = None) -> tuple[Trajectories, float | None]:
    """:func:`vision_motion.symmetry.fill_hip_and_period` with the hip rule ``rule`` (see :data:`HIP_RULES`)."""
    rule = check_choice(rule, "rule", HIP_RULES)
    if rule == "validate":
        return symmetry.fill_hip_and_period(traj, min_fraction=min_fraction, max_gap_cycles=max_gap_cycles,
                                            period_frames=period_frames)
    mask, gap_period = symmetry.hip_gaps(traj, min_fraction=min_fraction, max_gap_cycles=max_gap_cycles,
                                         period_frames=period_frames)
    period = period_frames if period_frames is not None else gap_period
    if not mask.any() or (gap_period is not None and rule == "interpolate"):
        return traj, period
    X, width = symmetry.hip_predictors(traj, min_fraction=min_fraction, period_frames=period_frames,
                                       traj_period=gap_period)
    return symmetry.regress_hip(traj, X, mask, width), period


def fill_hip(traj: Trajectories, *, min_fraction: float = symmetry.MIN_FRACTION,
             max_gap_cycles: float = symmetry.HIP_MAX_GAP_CYCLES, rule: str = "validate",
             period_frames: float | None = None) -> Trajectories:
    """:func:`vision_motion.symmetry.fill_hip` with the hip rule ``rule``: ``"validate"`` (the product's),
    ``"regress"`` or ``"interpolate"`` (see :data:`HIP_RULES`)."""
    return fill_hip_and_period(traj, min_fraction=min_fraction, max_gap_cycles=max_gap_cycles, rule=rule,
                               period_frames=period_frames)[0]


def rebuild_hidden(traj: Trajectories, *, hip_rule: str = "validate", period_frames: float | None = None) -> Trajectories:
    """:func:`vision_motion.pipeline.rebuild_hidden` with the hip rule ``hip_rule``."""
    from ..pipeline import rebuild_hidden as product

    return product(traj, period_frames=period_frames, hip_filler=functools.partial(fill_hip_and_period, rule=hip_rule))
