"""The pure pieces of the morphable model: hyper-parameters, pattern checks, the mirror image, the LS and MSRM operators.

Shared by :class:`~vision_motion.model.MorphableModel` (``_core``) and the
scikit-learn wrappers (:mod:`vision_motion.estimators`); re-exported by ``_core``.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_array, check_number, fail
from ..containers import N_STEPS, Pattern
from ..errors import InputError
from ..markers import MIRROR_INDEX, N_MARKERS
from ..recognition import RBFNetwork
from ..weights import convexify, field_features, msrm_penalty
from ._result import ESTIMATED_PARAMS

log = get_logger(__name__)

VIEW_PARAMS: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg")
"""Parameters (degrees) that place prototypes in view space for the MSRM incompatibility penalty."""

DEFAULT_SIGMA: float = 0.1
"""Default width of the discrimination functions (eq. 10), in weight units. The
MSRM weights lie on the simplex, ``|c - c^r| <= sqrt(2)``; since
``|c - e_r|^2 = |c|^2 - 2 c_r + 1``, ``D_k`` grows like ``exp(c_r / sigma^2)``
with the weight on class-``k`` prototypes. Narrow enough that test patterns
between the prototypes' views keep the true class's ``D_k`` near 1, where wider
widths drift the scores toward the class shares of the prototypes (measured by
``scripts/paper/fig9_classification.py``)."""

MIRROR_SIGNS: dict[str, float] = {"direction_deg": -1.0, "azimuth_deg": -1.0, "elevation_deg": -1.0, "march_degree": 1.0}
"""How each estimated parameter maps under :func:`mirror_body` (see ``mirror_styles`` of :class:`MorphableModel`)."""

PARAM_NAMES: tuple[str, ...] = ("lam", "upsample", "lambda_a", "sigma", "threshold", "incompat", "same_view", "view_scale_deg",
                                "rbf_kernel", "rbf_smoothing", "rbf_epsilon", "solver", "cadence_prior", "cadence_sd_floor",
                                "cadence_weight", "mirror_styles", "cadence_cap")
"""The hyper-parameters of :class:`MorphableModel`, in the order model.json stores them."""

ANALYSIS_PARAMS: tuple[str, ...] = ("sigma", "threshold", "cadence_weight", "mirror_styles", "cadence_cap")
"""Hyper-parameters read at every analysis (``set_params`` changes a fitted model's results); the others shape the fit."""

_SHORT = {"direction_deg": "dir", "azimuth_deg": "az", "elevation_deg": "el", "march_degree": "m"}


def _as_points(patterns: Any, param: str = "patterns") -> np.ndarray:
    if isinstance(patterns, Pattern):
        patterns = [patterns]
    if isinstance(patterns, (list, tuple)):
        if not patterns:
            raise fail(param, "at least one pattern", "an empty list")
        arr = np.stack([p.points if isinstance(p, Pattern) else np.asarray(p, float) for p in patterns]) \
            if all(np.shape(p.points if isinstance(p, Pattern) else p) == (N_STEPS, N_MARKERS, 2) for p in patterns) else None
        if arr is None:
            bad = next(np.shape(p.points if isinstance(p, Pattern) else p) for p in patterns
                       if np.shape(p.points if isinstance(p, Pattern) else p) != (N_STEPS, N_MARKERS, 2))
            raise fail(param, f"patterns of shape ({N_STEPS}, {N_MARKERS}, 2)", f"shape {bad}",
                       "Make patterns with vision_motion.make_pattern or walker_pattern.")
        return check_array(arr, param, (None, N_STEPS, N_MARKERS, 2))
    return check_array(patterns, param, (None, N_STEPS, N_MARKERS, 2),
                       fix="Make patterns with vision_motion.make_pattern or walker_pattern.")


def mirror_body(points: Any) -> np.ndarray:
    """The pattern of the left/right mirror-image body: partners swapped, shifted by half a cycle.

    Under parallel projection a body at direction ``d`` and elevation ``e``
    projects exactly like its mirror image (reflected through its sagittal
    plane) at ``-d`` and ``-e``: the reflection only flips the depth
    axis, which the projection drops. For a left/right symmetric gait the
    mirror image is the same gait half a cycle later with left and right
    exchanged, so ``mirror_body(pattern(d, e)) = pattern(-d, -e)``; a limp
    (asymmetric in time) does not map to a limp.

    Parameters
    ----------
    points : array_like, shape (..., N_STEPS, N_MARKERS, 2)
        Closed cycles (the last step repeats the first posture).

    Returns
    -------
    ndarray, same shape
        Markers permuted by :data:`vision_motion.markers.MIRROR_INDEX`, steps
        rotated by ``(N_STEPS - 1) // 2``, the last step again equal to the first.
    """
    pts = np.asarray(points, float)
    if pts.ndim < 3 or pts.shape[-3:] != (N_STEPS, N_MARKERS, 2):
        raise fail("points", f"patterns of shape (..., {N_STEPS}, {N_MARKERS}, 2)", f"shape {pts.shape}")
    core = np.roll(pts[..., : N_STEPS - 1, list(MIRROR_INDEX), :], -((N_STEPS - 1) // 2), axis=-3)
    return np.concatenate([core, core[..., :1, :, :]], axis=-3)


def _one_pattern(pattern: Any) -> np.ndarray:
    pts = pattern.points if isinstance(pattern, Pattern) else pattern
    return check_array(pts, "pattern", (N_STEPS, N_MARKERS, 2), fix="Pass one normalised gait cycle (a Pattern).")


def _default_names(labels: Sequence[str], params: Sequence[Mapping[str, float]]) -> list[str]:
    names, seen = [], {}
    for lab, par in zip(labels, params):
        keys = [k for k in ESTIMATED_PARAMS if k in par and (k != "march_degree" or lab == "march")]
        if "azimuth_deg" in keys and par.get("direction_deg") == par["azimuth_deg"]:
            keys.remove("azimuth_deg")  # the built-in model's side rotation, named once
        parts = [lab] + [f"{_SHORT[k]}{par[k]:+g}" for k in keys]
        name = "_".join(parts).replace("+", "")
        seen[name] = seen.get(name, 0) + 1
        names.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return names


# ---------------------------------------------------------------------- pure pieces (shared with the sklearn wrappers)


def resolve_correspondence(lam: float | None, upsample: int | None) -> tuple[float, int]:
    """``lam`` and ``upsample`` of the correspondence, checked, with None -> the correspondence module's defaults."""
    from ..correspondence import DEFAULT_LAMBDA, DEFAULT_UPSAMPLE

    lam = DEFAULT_LAMBDA if lam is None else check_number(lam, "lam", low=0.0)
    upsample = DEFAULT_UPSAMPLE if upsample is None else check_number(upsample, "upsample", low=1, integer=True)
    return lam, upsample


def check_analysis_params(sigma: Any, threshold: Any, cadence_weight: Any, mirror_styles: Any) -> tuple[float, float, float, list[str]]:
    """The checked :data:`ANALYSIS_PARAMS` (``mirror_styles`` as a sorted list of distinct names)."""
    sigma = check_number(sigma, "sigma", low=0.0, low_inclusive=False)
    threshold = check_number(threshold, "threshold", low=0.5, high=1.0, high_inclusive=False)
    cadence_weight = check_number(cadence_weight, "cadence_weight", low=0.0)
    ms = mirror_styles
    if isinstance(ms, str) or not isinstance(ms, (list, tuple)) or not all(isinstance(k, str) for k in ms):
        raise fail("mirror_styles", "a list of style names", repr(ms), "E.g. mirror_styles=('walk', 'run').")
    return sigma, threshold, cadence_weight, sorted(set(ms))


def resolve_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """The hyper-parameters checked and with their defaults resolved, in :data:`PARAM_NAMES` order (what model.json stores).

    Parameters
    ----------
    params : mapping
        Every name of :data:`PARAM_NAMES` (e.g. ``MorphableModel.get_params()``).
    """
    hp = {k: params[k] for k in PARAM_NAMES}
    hp["lam"], hp["upsample"] = resolve_correspondence(hp["lam"], hp["upsample"])
    hp["lambda_a"] = check_number(hp["lambda_a"], "lambda_a", low=0.0)
    sigma, threshold, cadence_weight, mirror_styles = check_analysis_params(hp["sigma"], hp["threshold"], hp["cadence_weight"], hp["mirror_styles"])
    hp["sigma"], hp["threshold"] = sigma, threshold
    hp["incompat"] = check_number(hp["incompat"], "incompat", low=0.0)
    if not isinstance(hp["cadence_prior"], (bool, np.bool_)):
        raise fail("cadence_prior", "True or False", repr(hp["cadence_prior"]))
    hp["cadence_prior"] = bool(hp["cadence_prior"])
    hp["cadence_sd_floor"] = check_number(hp["cadence_sd_floor"], "cadence_sd_floor", low=0.0, low_inclusive=False)
    hp["cadence_weight"] = cadence_weight
    hp["mirror_styles"] = mirror_styles
    hp["cadence_cap"] = None if hp["cadence_cap"] is None else check_number(hp["cadence_cap"], "cadence_cap", low=0.0)
    return hp


def field_rows(tau: Any, xi: Any, lambda_a: float) -> np.ndarray:
    """Feature rows (n, F) of correspondence fields (:func:`vision_motion.weights.field_features`, always 2-D)."""
    return np.atleast_2d(field_features(tau, xi, lambda_a))


def style_ls_operator(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Affine least-squares weights over the columns of ``F``: ``c = M f + v`` (eq. 8 with ``sum(c) = 1``).

    Parameters
    ----------
    F : ndarray, shape (n_features, p)
        One column of features per prototype.

    Returns
    -------
    M : ndarray, shape (p, n_features)
    v : ndarray, shape (p,)
    """
    p = F.shape[1]
    K = np.zeros((p + 1, p + 1))
    K[:p, :p] = F.T @ F
    K[:p, p] = K[p, :p] = 1.0
    Kinv = np.linalg.pinv(K)[:p]
    return Kinv[:, :p] @ F.T, Kinv[:, p]


def msrm_prototype_penalty(gram: np.ndarray, labels: Sequence[str], views: Any, incompat: float, *, same_view: float = 0.25,
                           view_scale_deg: float = 25.0, floor: float = 0.0) -> np.ndarray:
    """The convexified MSRM penalty ``W`` (P, P) of prototypes with Gram matrix ``gram`` (eq. 9).

    The incompatibility penalty (:func:`vision_motion.weights.msrm_penalty`) is
    scaled by the mean diagonal of the Gram matrix, ``trace / P`` (raised to at
    least ``floor``), and convexified with a margin of ``1e-6`` of that scale.

    Parameters
    ----------
    gram : ndarray, shape (P, P)
        ``F^T F`` of the prototypes' features.
    labels : sequence of str, length P
    views : array_like, shape (P, V)
        View parameters of the prototypes (degrees).
    incompat : float
        Strength relative to the mean diagonal.
    """
    P = len(labels)
    tr = max(float(np.trace(gram)), floor * P)
    W = msrm_penalty(labels, views, incompat=incompat * tr / P, same_view=same_view, view_scale_deg=view_scale_deg)
    return convexify(gram, W, margin=1e-6 * tr / P)


def _fit_network(X: np.ndarray, y: np.ndarray, style: str, name: str, hp: Mapping[str, Any]) -> RBFNetwork:
    """An RBF network from style weights to one parameter; a gaussian network where the configured kernel cannot fit."""
    net = RBFNetwork(kernel=hp["rbf_kernel"], smoothing=hp["rbf_smoothing"], epsilon=hp["rbf_epsilon"])
    try:
        return net.fit(X, y)
    except InputError as exc:
        log.info("network %s/%s: %s; using a gaussian network", style, name, exc)
        d = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        eps = 1.0 / max(float(np.median(d[d > 0])) if (d > 0).any() else 1.0, 1e-12)
        return RBFNetwork(kernel="gaussian", smoothing=hp["rbf_smoothing"], epsilon=eps, degree=-1).fit(X, y)
