"""The check that a pattern read from the user is a normalised, moving gait cycle.

A :class:`~vision_motion.containers.Pattern` only fixes the array shape; zeros,
one posture repeated, random numbers or an upside-down cycle have that shape
too and would be classified with confidence. Every pattern the pipeline makes
(from video, tracks or motion capture) and every pattern of the walker
population lies far inside the limits below; each limit leaves a wide margin on
both sides (the distribution and the margins are printed by
``scripts/pattern_check_margins.py``).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ._validation import fail
from .containers import N_STEPS, Pattern
from .markers import MARKER_INDEX, N_MARKERS

HIP_TOLERANCE: float = 0.01
"""Largest distance of the hip from the origin (hip-head units): the pipeline sets it to exactly 0."""

SCALE_RANGE: tuple[float, float] = (0.9, 1.1)
"""Range of the mean hip-head distance: the normalisation makes it 1 (exactly, or within the Fourier fit)."""

HEAD_ABOVE_HIP: float = 0.5
"""Least height of the head above the hip in every row (hip-head units, y up): upright gaits stay near 1."""

CLOSURE_TOLERANCE: float = 1e-3
"""Largest difference between the first and the last row (hip-head units): the closed cycle repeats row 0."""

MOTION_FLOOR: float = 0.01
"""Least RMS distance of the points from their mean posture (hip-head units): even a walk toward the camera moves more."""

ROUGH_HARMONIC: int = 5
"""First harmonic of the cycle counted as roughness (a gait's motion lies in the first few)."""

ROUGHNESS_MAX: float = 0.25
"""Largest share of the motion power at :data:`ROUGH_HARMONIC` and above: white noise has about half of it there."""

_HIP, _HEAD = MARKER_INDEX["hip"], MARKER_INDEX["head"]


def cycle_measures(points: Any) -> dict[str, np.ndarray]:
    """The quantities the check limits, for one pattern or a batch.

    Parameters
    ----------
    points : array_like, shape (..., N_STEPS, N_MARKERS, 2)

    Returns
    -------
    dict of str to ndarray, each of shape ``points.shape[:-3]``
        ``hip_offset``, ``scale`` (mean hip-head distance), ``head_above_hip``
        (least over the rows), ``closure``, ``motion`` (RMS around the mean
        posture), ``roughness`` (share of the motion power at
        :data:`ROUGH_HARMONIC` and above).
    """
    x = np.asarray(points, float)
    hip, head = x[..., _HIP, :], x[..., _HEAD, :]
    distinct = x[..., : N_STEPS - 1, :, :]
    dev = distinct - distinct.mean(axis=-3, keepdims=True)
    power = (np.abs(np.fft.rfft(distinct, axis=-3)) ** 2).sum(axis=(-2, -1))
    moving = power[..., 1:].sum(axis=-1)
    rough = power[..., ROUGH_HARMONIC:].sum(axis=-1)
    return {
        "hip_offset": np.abs(hip).max(axis=(-2, -1)),
        "scale": np.linalg.norm(head - hip, axis=-1).mean(axis=-1),
        "head_above_hip": (head[..., 1] - hip[..., 1]).min(axis=-1),
        "closure": np.abs(x[..., 0, :, :] - x[..., -1, :, :]).max(axis=(-2, -1)),
        "motion": np.sqrt((dev ** 2).sum(axis=-1).mean(axis=(-2, -1))),
        "roughness": np.divide(rough, moving, out=np.zeros_like(rough), where=moving > 0),
    }


def _problem(m: dict[str, float]) -> str | None:
    """The first rule one pattern's measures break, as text, or None."""
    lo, hi = SCALE_RANGE
    if not m["hip_offset"] <= HIP_TOLERANCE:
        return f"the hip {m['hip_offset']:.3g} hip-head units away from the origin (at most {HIP_TOLERANCE:g})"
    if not lo <= m["scale"] <= hi:
        return f"a mean hip-head distance of {m['scale']:.3g} (expected {lo:g}..{hi:g})"
    if not m["head_above_hip"] >= HEAD_ABOVE_HIP:
        return (f"the head {m['head_above_hip']:.3g} hip-head units above the hip in some row (at least {HEAD_ABOVE_HIP:g}, "
                "y up; upside down?)")
    if not m["closure"] <= CLOSURE_TOLERANCE:
        return f"a last row {m['closure']:.3g} hip-head units away from the first (a closed cycle repeats it)"
    if not m["motion"] >= MOTION_FLOOR:
        return f"no motion (RMS {m['motion']:.3g} hip-head units around the mean posture, at least {MOTION_FLOOR:g})"
    if not m["roughness"] <= ROUGHNESS_MAX:
        return (f"{100 * m['roughness']:.0f} % of the motion at harmonics {ROUGH_HARMONIC} and above "
                f"(at most {100 * ROUGHNESS_MAX:.0f} %; noise, not a gait)")
    return None


def _fail(param: str, what: str) -> Exception:
    return fail(param, "a normalised moving gait cycle (hip at the origin, mean hip-head distance 1, head above the hip, "
                       "moving, smooth, closed)", what,
                "Make patterns with 'vision-motion pattern' from a video or its tracks.")


def check_moving_cycle(pattern: Any, param: str = "input", *, source: Any = None) -> Any:
    """Refuse a pattern that is not a normalised, moving, closed gait cycle; return it unchanged.

    Parameters
    ----------
    pattern : Pattern or array_like, shape (N_STEPS, N_MARKERS, 2)
    param : str
        Parameter named in the message.
    source : str or path, optional
        The file named in the message.

    Raises
    ------
    InputError
    """
    points = pattern.points if isinstance(pattern, Pattern) else np.asarray(pattern, float)
    if points.shape != (N_STEPS, N_MARKERS, 2):
        raise fail(param, f"a pattern of shape ({N_STEPS}, {N_MARKERS}, 2)", f"shape {points.shape}")
    problem = _problem({k: float(v) for k, v in cycle_measures(points).items()})
    if problem is not None:
        raise _fail(param, problem if source is None else f"{problem} in {source}")
    return pattern


def check_moving_cycles(points: Any, param: str = "patterns") -> None:
    """:func:`check_moving_cycle` for a batch ``(n, N_STEPS, N_MARKERS, 2)``; the message names the first bad one."""
    arr = np.asarray(points, float).reshape(-1, N_STEPS, N_MARKERS, 2)
    measures = cycle_measures(arr)
    for i in range(len(arr)):
        problem = _problem({k: float(v[i]) for k, v in measures.items()})
        if problem is not None:
            raise _fail(f"{param}[{i}]", problem)
