"""The built-in phase-alignment references: part of the built-in recipe, built from the walker.

:func:`vision_motion.preprocess.make_pattern` aligns every clip's cycle to
reference cycles that start at the walker's phase 0. A model passes its
prototypes; without them (``reference=None``) the normalisation stage takes
:func:`builtin_references` from here. This module and the built-in model's
recipe are the places allowed to import the simulator
(:mod:`vision_motion.walker`, :mod:`vision_motion.camera`); the analysis
stages only receive the cycles.
"""
from __future__ import annotations

import functools

import numpy as np

from .containers import step_phases
from .markers import HEAD, HIP

__all__ = ["DEFAULT_REFERENCE_MARCH", "DEFAULT_REFERENCE_AZIMUTHS", "DEFAULT_REFERENCE_ELEVATIONS", "builtin_references"]

DEFAULT_REFERENCE_MARCH: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
"""March degrees of the built-in reference family (besides walk, run and limp)."""

DEFAULT_REFERENCE_AZIMUTHS: tuple[float, ...] = (-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0)
"""Camera azimuths (degrees) of the built-in reference family."""

DEFAULT_REFERENCE_ELEVATIONS: tuple[float, ...] = (-25.0, -12.5, 0.0, 12.5, 25.0)
"""Camera elevations (degrees) of the built-in reference family."""


@functools.lru_cache(maxsize=1)
def builtin_references() -> np.ndarray:
    """The built-in reference family of the phase alignment, shape (R, N_STEPS, N_MARKERS, 2).

    ``walker_pattern(style, march_degree=m, azimuth=a, elevation=e)`` of the
    canonical walker for ``"walk"``, ``"run"``, ``"limp"`` and ``"march"`` at
    every degree of :data:`DEFAULT_REFERENCE_MARCH`, each seen from every
    azimuth of :data:`DEFAULT_REFERENCE_AZIMUTHS` and elevation of
    :data:`DEFAULT_REFERENCE_ELEVATIONS`. Every member starts at the walker's
    phase 0 (left heel strike), so a clip of any of these styles (march
    degrees and views in between included) is aligned to the phase
    ``walker_pattern`` uses. Computed once (body joints projected like
    ``walker_pattern`` does; a test checks the equality). Read-only.
    """
    from .camera import parallel_project
    from .walker import body_joints

    styles = [("walk", 0.0), ("run", 0.0), ("limp", 0.0)] + [("march", m) for m in DEFAULT_REFERENCE_MARCH]
    out = []
    for style, m in styles:
        joints = body_joints(style, step_phases(), march_degree=m)
        for el in DEFAULT_REFERENCE_ELEVATIONS:
            for az in DEFAULT_REFERENCE_AZIMUTHS:
                pts = parallel_project(joints, azimuth=az, elevation=el)
                pts = pts - pts[:, HIP : HIP + 1]
                out.append(pts / np.linalg.norm(pts[:, HEAD], axis=-1).mean())
    arr = np.stack(out)
    arr.setflags(write=False)
    return arr
