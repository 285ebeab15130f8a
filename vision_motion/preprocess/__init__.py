"""From 2-D marker trajectories to the normalised 21-step gait cycle (paper section 5.1).

The paper's "real video sequences" were normalised by a second-order Fourier
fit, hip-centring, a scale factor linear in time fitted to the hip-head
distance, and resampling to 21 steps per cycle. This stage makes each step a
pure function and adds what video clips also need: the gait period, the
walking sense, a reproducible start phase and the choice of the steadiest
cycles. The period, the body frame and the Fourier fit come from the
low-level :mod:`vision_motion.periodic` stage (re-exported here).

Order of operations in :func:`make_pattern` (each a public function):

1. image y-down pixels -> y-up (:func:`to_y_up`);
2. hip-centring in every frame (:func:`hip_centre`) -- translation is removed
   exactly, frame by frame, so it never enters a periodic fit;
3. gait period over the whole clip (:func:`estimate_period`), unless the
   caller passes it (``period_frames``, estimated once by the pipeline);
4. scale normalisation (:func:`fit_scale`): ``a + b t`` fitted to the hip-head
   distance *jointly with* a Fourier series of that period, so the within-cycle
   bob and lean of the projected trunk cannot bias the linear trend; the points
   are divided by ``a + b t`` (mean hip-head distance 1 over a cycle, like
   :func:`vision_motion.walker.walker_pattern`, also when the subject
   approaches the camera);
5. choice of the steadiest whole cycles (:func:`select_cycles`), then the
   period, the scale line and (6) the Fourier series are refitted on them;
6. Fourier series of order ``order`` (:func:`fit_fourier`) fitted by
   (weighted) least squares to every normalised coordinate over the chosen
   frames, with a linear drift term that absorbs the slow change of viewpoint
   of a perspective camera (the pattern is the periodic part); interpolated
   samples weigh :data:`FILLED_WEIGHT`;
7. walking sense (:func:`walking_sense`, :func:`mirror`): a subject crossing
   the image right to left is mirrored (x -> -x, left and right markers
   swapped) so that every pattern walks toward +x;
8. phase alignment (:func:`align_phase`): the cycle starts at the phase whose
   21-step resampling is nearest to a family of reference cycles that start
   at the walker's phase 0 (by default the built-in recipe's
   :func:`vision_motion.references.builtin_references`; a model passes its
   prototypes);
9. resampling to the closed 21-step grid (:func:`resample`).

Steps 1-7 are :func:`fit_cycle` (a :class:`CycleFit`), 9 with the meta
:func:`pattern_from_cycle`. Translation and scale are thus removed before any
periodic fit (per frame, and by a line in time), and never forced into the
Fourier series. The default Fourier order is 6, not the paper's 2 (see
:mod:`vision_motion.periodic`).
"""
from __future__ import annotations

from ..periodic import (DEFAULT_ORDER, MIN_CYCLES, PERIOD_RANGE_S, FourierFit, estimate_period, fit_fourier, fit_scale,
                        hip_centre, to_y_up)
from ._align import N_PHASE_CANDIDATES, CostFunction, PhaseAlignment, align_phase, l2_cost, reference_cycles, search_phase
from ._pattern import (CYCLE_SLACK, FILLED_WEIGHT, MAX_CYCLES, RESIDUAL_WARNING, TRAVEL_MIN, CycleFit, fit_cycle, make_pattern,
                       mirror, pattern_from_cycle, resample, select_cycles, walking_sense, window_scores, with_symmetry_check)

__all__ = [
    "DEFAULT_ORDER",
    "MIN_CYCLES",
    "PERIOD_RANGE_S",
    "N_PHASE_CANDIDATES",
    "FILLED_WEIGHT",
    "CYCLE_SLACK",
    "MAX_CYCLES",
    "RESIDUAL_WARNING",
    "TRAVEL_MIN",
    "FourierFit",
    "PhaseAlignment",
    "CostFunction",
    "CycleFit",
    "to_y_up",
    "hip_centre",
    "fit_scale",
    "estimate_period",
    "select_cycles",
    "window_scores",
    "fit_fourier",
    "walking_sense",
    "mirror",
    "reference_cycles",
    "l2_cost",
    "search_phase",
    "align_phase",
    "resample",
    "fit_cycle",
    "pattern_from_cycle",
    "with_symmetry_check",
    "make_pattern",
]
