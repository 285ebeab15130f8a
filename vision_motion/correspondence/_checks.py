"""Defaults and input checks of the correspondence stage."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._validation import check_array, check_number, fail
from ..containers import N_STEPS, Pattern
from ..markers import N_MARKERS

DEFAULT_LAMBDA: float = 0.01
"""Default space-time trade-off ``lam`` of eq. 11, in (hip-head units / step)^2.

Calibrated on the synthetic walker so that differences between styles give
substantial temporal *and* spatial shifts (``scripts/paper/fig5_limp_warp.py``) and
the prototypes re-warp accurately between the grid steps
(``scripts/paper/fig4_correspondence.py``). Use about 1e-4 to explain a pure time
warp entirely by temporal shifts."""

DEFAULT_UPSAMPLE: int = 4
"""Default densification of the reference for the continuous step (trigonometric
interpolation; see :mod:`vision_motion.correspondence`); 1 = the paper's linear interpolation."""

DEFAULT_TAU_MODES: int = 3
"""Default number of sine modes of the smooth time map (0 = the paper's raw
temporal shifts): the fewest with which the walker prototypes re-warp to the
accuracy goal between the grid steps, measured by ``scripts/paper/fig4_correspondence.py``."""

MAX_UPSAMPLE: int = 16
"""Largest accepted ``upsample``."""

DIM = N_MARKERS * 2
"""Flattened spatial dimension of one posture."""


def points(obj: Any, name: str) -> np.ndarray:
    """(N_STEPS, N_MARKERS, 2) float array of a Pattern or array."""
    if isinstance(obj, Pattern):
        return np.asarray(obj.points, dtype=np.float64)
    if _clean(obj, (N_STEPS, N_MARKERS, 2)):
        return obj  # read only, never modified
    return check_array(obj, name, (N_STEPS, N_MARKERS, 2))


def _clean(obj: Any, shape: tuple[int, ...]) -> bool:
    """Fast path of the input check: a finite float64 array of exactly this shape (no copy; exact, and silent for
    infinities of both signs and huge values, where a sum would warn)."""
    return isinstance(obj, np.ndarray) and obj.dtype == np.float64 and obj.shape == shape and bool(np.isfinite(obj).all())


def points_batch(obj: Any, name: str) -> np.ndarray:
    """(B, N_STEPS, N_MARKERS, 2) float array of a list of Patterns or an array."""
    if isinstance(obj, Pattern):
        return np.asarray(obj.points, dtype=np.float64)[None]
    if isinstance(obj, (list, tuple)) and obj and all(isinstance(p, Pattern) for p in obj):
        return np.stack([p.points for p in obj]).astype(np.float64)
    if isinstance(obj, np.ndarray) and obj.ndim == 4 and obj.shape[0] > 0 and _clean(obj, (obj.shape[0], N_STEPS, N_MARKERS, 2)):
        return obj  # read only, never modified
    arr = check_array(obj, name, (None, N_STEPS, N_MARKERS, 2))
    if arr.shape[0] == 0:
        raise fail(name, "at least one pattern", "an empty batch")
    return arr


def check_lam(lam: Any) -> float:
    return check_number(lam, "lam", low=0.0, fix="lam is the space-time trade-off in (hip-head units / step)^2; use e.g. 0.01.")


def check_tau_modes(tau_modes: Any) -> int:
    return check_number(tau_modes, "tau_modes", low=0, high=N_STEPS - 2, integer=True,
                        fix=f"Use a whole number from 0 (no smoothing) to {N_STEPS - 2}.")


def check_upsample(upsample: Any) -> int:
    return check_number(upsample, "upsample", low=1, high=MAX_UPSAMPLE, integer=True, fix=f"Use a whole number from 1 to {MAX_UPSAMPLE}.")


def check_weights(weights: Any, n: int) -> np.ndarray:
    if isinstance(weights, Mapping):
        raise fail("weights", f"a sequence of {n} numbers (one per prototype)", "a mapping", "Order the weights like the correspondences.")
    try:
        w = np.asarray(weights, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise fail("weights", f"{n} numbers (one per prototype)", type(weights).__name__) from exc
    if w.ndim != 1 or w.shape[0] != n:
        raise fail("weights", f"{n} weights (one per prototype)", f"shape {w.shape}", "Give one weight per correspondence.")
    if not np.isfinite(w).all():
        raise fail("weights", "finite numbers", f"{int((~np.isfinite(w)).sum())} non-finite entries")
    return w
