"""The morphable model: prototypes, their correspondence fields, weights, classification and estimation.

A :class:`MorphableModel` holds (paper section 5.4)

- the *reference* pattern, the centroid of the prototypes (footnote 4);
- the *prototypes* (patterns, labels, known parameters, names) and their
  correspondence fields ``tau``/``xi`` against the reference;
- the MSRM penalty ``W`` (:func:`vision_motion.weights.msrm_penalty`) and the
  weights ``c^r`` of every prototype as input (for eq. 10);
- one RBF network per style and parameter, trained on examples of that style
  with known values; its inputs are the least-squares weights (eq. 8, with
  ``sum(c) = 1``) over *that style's* prototypes -- MSRM decides the style, the
  dense least-squares weights carry the fine view information that sparse MSRM
  weights lose.

:meth:`MorphableModel.analyse` returns an :class:`AnalysisResult`
(``label``, ``scores``, ``weights`` and the estimated parameters);
``classify`` and ``estimate`` return parts of it as dicts. The networks'
outputs are mixed with the thresholded discrimination functions
(:func:`vision_motion.recognition.mix_estimates`); for left/right symmetric
styles (``mirror_styles``) each network output is averaged with the one of the
mirror-image body (:func:`mirror_body`), which cancels much of a real
subject's gait read as a view offset.

The pure pieces the scikit-learn wrappers (:mod:`vision_motion.estimators`)
share with the model: :func:`style_ls_operator`, :func:`msrm_prototype_penalty`,
:func:`field_rows` and :func:`resolve_correspondence`.
"""
from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._checks_pattern import check_moving_cycles
from .._log import get_logger
from .._validation import check_array, check_number, fail
from ..containers import N_STEPS, Pattern
from ..errors import InputError
from ..markers import MIRROR_INDEX, N_MARKERS
from ..recognition import DEFAULT_THRESHOLD, UNKNOWN, RBFNetwork, decide, discrimination, mix_estimates
from ..weights import DEFAULT_LAMBDA_A, MSRMSolver, convexify, field_features, fit_weights_ls, msrm_penalty, prototype_matrix
from ._cadence import DEFAULT_CADENCE_SD_FLOOR, DEFAULT_CADENCE_WEIGHT, check_periods, combine_cadence, fit_cadence, pattern_periods
from ._params import ParamsMixin
from ._result import ESTIMATED_PARAMS, AnalysisResult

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
                                "cadence_weight", "mirror_styles")
"""The hyper-parameters of :class:`MorphableModel`, in the order model.json stores them."""

ANALYSIS_PARAMS: tuple[str, ...] = ("sigma", "threshold", "cadence_weight", "mirror_styles")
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


class MorphableModel(ParamsMixin):
    """Linear combinations of prototype motion patterns for recognition and synthesis.

    A scikit-learn estimator: the constructor only stores its keyword
    arguments, :meth:`fit` sets the ``*_`` attributes and returns the model,
    ``get_params`` / ``set_params`` as :class:`sklearn.base.BaseEstimator`'s (:class:`ParamsMixin`, without importing scikit-learn).
    The analysis parameters (:data:`ANALYSIS_PARAMS`: ``sigma``,
    ``threshold``, ``cadence_weight``, ``mirror_styles``) are read at every
    analysis, so ``set_params(cadence_weight=...)`` changes a fitted model's
    results without refitting; the others take effect at the next :meth:`fit`.

    Parameters (keyword-only; stored as given, used by :meth:`fit`)
    ----------
    lam : float, optional
        Space-time trade-off of the correspondence (default
        :data:`vision_motion.correspondence.DEFAULT_LAMBDA`).
    upsample : int, optional
        Densification of the correspondence (default the correspondence module's).
    lambda_a : float
        Temporal/spatial trade-off of the weight estimation (eq. 8).
    sigma : float
        Width of the discrimination functions (eq. 10), see :data:`DEFAULT_SIGMA`.
    threshold : float
        ``D_k`` needed for a positive classification (0.5).
    incompat : float
        Strength of the MSRM incompatibility penalty relative to the mean
        diagonal of the prototypes' Gram matrix (``trace(F^T F) / P``).
    same_view, view_scale_deg : float
        Shape of the incompatibility penalty (:func:`vision_motion.weights.msrm_penalty`).
    rbf_kernel, rbf_smoothing, rbf_epsilon : str, float, float
        The parameter networks (:class:`vision_motion.recognition.RBFNetwork`).
    solver : str
        Solver of the MSRM programme (eq. 9): "exact" (the active-set solver of
        :class:`vision_motion.weights.MSRMSolver`, default) or a cvxpy solver name.
    cadence_prior : bool
        Combine ``D_k`` with the gait period (beyond the paper, see
        :mod:`vision_motion.model._cadence`): at :meth:`fit`, per class, a
        Gaussian on ``log(period_s)`` of the training patterns (prototypes and
        examples) that carry ``period_s``; at analysis
        ``D'_k = D_k L_k^w / sum_j D_j L_j^w`` (:meth:`combine_cadence`). Off
        (``D_k`` exactly as in eq. 10) when the input has no period, or when
        some class has no training period (then the prior is not fitted).
    cadence_sd_floor : float
        Floor of the classes' standard deviations (:data:`DEFAULT_CADENCE_SD_FLOOR`, log units).
    cadence_weight : float
        The exponent ``w`` (:data:`DEFAULT_CADENCE_WEIGHT`; 1 is plain Bayes).
    mirror_styles : sequence of str
        Styles whose gait is left/right symmetric (default none). For an input
        recognised as one of them, every parameter network is also applied
        to :func:`mirror_body` of the input (the same gait at ``-d``, ``-e``)
        and the two estimates are averaged: ``(e(x) + s e(mirror(x))) / 2``
        with ``s`` from :data:`MIRROR_SIGNS` (-1 for the view angles). A
        subject-specific deviation that the network reads as a view offset
        and that is the same in the mirror image cancels. The built-in model
        uses :data:`DEFAULT_MIRROR_STYLES`. It doubles the correspondence cost
        of :meth:`analyse_batch`.

    Attributes
    ----------
    reference_ : Pattern
        Centroid of the prototypes.
    prototype_points_ : ndarray, shape (P, N_STEPS, N_MARKERS, 2)
    names_, labels_ : list of str, length P
    proto_params_ : list of dict
    classes_ : list of str
        Sorted styles of the prototypes.
    proto_tau_ : ndarray, shape (P, N_STEPS)
    proto_xi_ : ndarray, shape (P, N_STEPS, N_MARKERS, 2)
    W_ : ndarray, shape (P, P)
        The convexified MSRM penalty.
    proto_weights_ : ndarray, shape (P, P)
        MSRM weights of every prototype as input (``c^r`` of eq. 10).
    solver_ : MSRMSolver
        The MSRM programme (eq. 9) over the prototypes.
    style_ls_ : dict of str to (ndarray, ndarray, ndarray)
        Per style: prototype indices, ``M`` and ``v`` of :func:`style_ls_operator`.
    networks_ : dict of str to dict of str to RBFNetwork
        ``{style: {parameter: network}}``.
    cadence_ : dict of str to (float, float) or None
        ``{class: (mu, sd)}`` of ``log(period_s)``.
    lam_, upsample_, lambda_a_ : float, int, float
        The trade-offs the fields and weights were computed with (``lam`` and
        ``upsample`` resolved from None).
    hyper_ : dict
        Read-only: every hyper-parameter, checked and resolved (a fresh dict; what model.json stores).
    """

    def __init__(self, *, lam: float | None = None, upsample: int | None = None, lambda_a: float = DEFAULT_LAMBDA_A,
                 sigma: float = DEFAULT_SIGMA, threshold: float = DEFAULT_THRESHOLD, incompat: float = 0.1,
                 same_view: float = 0.25, view_scale_deg: float = 25.0, rbf_kernel: str = "thin_plate_spline",
                 rbf_smoothing: float = 1e-3, rbf_epsilon: float = 1.0, solver: str = "exact", cadence_prior: bool = True,
                 cadence_sd_floor: float = DEFAULT_CADENCE_SD_FLOOR, cadence_weight: float = DEFAULT_CADENCE_WEIGHT,
                 mirror_styles: Sequence[str] = ()) -> None:
        self.lam = lam
        self.upsample = upsample
        self.lambda_a = lambda_a
        self.sigma = sigma
        self.threshold = threshold
        self.incompat = incompat
        self.same_view = same_view
        self.view_scale_deg = view_scale_deg
        self.rbf_kernel = rbf_kernel
        self.rbf_smoothing = rbf_smoothing
        self.rbf_epsilon = rbf_epsilon
        self.solver = solver
        self.cadence_prior = cadence_prior
        self.cadence_sd_floor = cadence_sd_floor
        self.cadence_weight = cadence_weight
        self.mirror_styles = mirror_styles

    # ------------------------------------------------------------------ hyper-parameters

    @property
    def hyper_(self) -> dict[str, Any]:
        """Every hyper-parameter, checked and resolved, with the fitted ``lam_``, ``upsample_``, ``lambda_a_`` (a fresh dict)."""
        self._check_fitted()
        return resolve_params({**self.get_params(deep=False), "lam": self.lam_, "upsample": self.upsample_, "lambda_a": self.lambda_a_})

    def _analysis_params(self) -> tuple[float, float, float, list[str]]:
        """Checked ``(sigma, threshold, cadence_weight, mirror_styles)`` as they are now."""
        return check_analysis_params(self.sigma, self.threshold, self.cadence_weight, self.mirror_styles)

    # ------------------------------------------------------------------ fitting

    def fit(self, patterns: Any, labels: Sequence[str] | None = None, params: Sequence[Mapping[str, float]] | None = None, *,
            prototypes: Any = None, names: Sequence[str] | None = None, progress: bool = False) -> MorphableModel:
        """Build the model from labelled patterns.

        Parameters
        ----------
        patterns : list of Pattern or ndarray, shape (n, N_STEPS, N_MARKERS, 2)
            Examples with known style (and optionally known parameters).
        labels : sequence of str, optional
            Style of each pattern (default: ``pattern.label``).
        params : sequence of dict, optional
            Known parameters of each pattern (default: ``pattern.params``);
            keys among :data:`ESTIMATED_PARAMS` train the RBF networks.
        prototypes : array_like of int or bool, optional
            Which patterns are prototypes (default: all). The others only train
            the parameter networks.
        names : sequence of str, optional
            Prototype names (default from label and parameters, e.g. ``walk_az-25_el0``).

        Returns
        -------
        self
        """
        from ..correspondence import centroid_reference, correspond_batch

        hp = resolve_params(self.get_params(deep=False))
        pats = list(patterns) if isinstance(patterns, (list, tuple)) else None
        X = _as_points(patterns)
        check_moving_cycles(X)
        n = len(X)
        labels = self._labels(pats, labels, n)
        params = self._params(pats, params, n)
        mask = np.ones(n, bool) if prototypes is None else self._mask(prototypes, n)
        proto_idx = np.flatnonzero(mask)
        P = len(proto_idx)
        plabels = [labels[i] for i in proto_idx]
        if len(set(plabels)) < 2:
            raise fail("labels", "prototypes of at least 2 styles", f"only {sorted(set(plabels))}",
                       "Add prototypes of other styles (a classifier needs two classes).")
        unknown = [k for k in hp["mirror_styles"] if k not in plabels]
        if unknown:
            raise fail("mirror_styles", f"styles of the prototypes ({', '.join(sorted(set(plabels)))})", repr(unknown[0]))
        pparams = [params[i] for i in proto_idx]
        pnames = _default_names(plabels, pparams) if names is None else [str(s) for s in names]
        if len(pnames) != P or len(set(pnames)) != P:
            raise fail("names", f"{P} distinct prototype names", f"{len(pnames)} names ({len(set(pnames))} distinct)")
        bad = [s for s in pnames if "=" in s or "," in s]
        if bad:
            raise fail("names", "prototype names without '=' or ','", repr(bad[0]), "They are used in --weights name=value lists.")

        log.info("fitting a morphable model: %d prototypes, %d examples", P, n)
        reference, pb = centroid_reference(X[proto_idx], hp["lam"], upsample=hp["upsample"])
        others = np.flatnonzero(~mask)
        tau = np.zeros((n, N_STEPS))
        xi = np.zeros((n, N_STEPS, N_MARKERS, 2))
        tau[proto_idx], xi[proto_idx] = pb.tau, pb.xi
        if len(others):
            ob = correspond_batch(reference, X[others], hp["lam"], upsample=hp["upsample"])
            tau[others], xi[others] = ob.tau, ob.xi

        self.lam_, self.upsample_, self.lambda_a_ = hp["lam"], hp["upsample"], hp["lambda_a"]
        self.reference_ = reference
        self.prototype_points_ = X[proto_idx]
        self.names_ = pnames
        self.labels_ = plabels
        self.proto_params_ = pparams
        self.classes_ = sorted(set(plabels))
        self.proto_tau_ = np.array(pb.tau)
        self.proto_xi_ = np.array(pb.xi)
        F = self._design()
        gram = F.T @ F
        views = np.array([[p.get(k, 0.0) for k in VIEW_PARAMS] for p in pparams], float)
        self.W_ = msrm_prototype_penalty(gram, plabels, views, hp["incompat"], same_view=hp["same_view"],
                                         view_scale_deg=hp["view_scale_deg"])
        self._build_operators(hp["solver"])
        self.proto_weights_ = self.solver_.solve(self.proto_tau_, self.proto_xi_)
        self.networks_ = self._train_networks(tau, xi, labels, params, hp)
        self.cadence_ = fit_cadence(labels, pattern_periods(pats, n), self.classes_, hp["cadence_sd_floor"]) if hp["cadence_prior"] else None
        self._cache = None
        return self

    def combine_cadence(self, D: np.ndarray, periods: Any, classes: Sequence[str] | None = None) -> np.ndarray:
        """Discrimination functions combined with the cadence prior (:func:`vision_motion.model._cadence.combine_cadence`).

        Parameters
        ----------
        D : ndarray, shape (B, K)
            ``D_k`` of eq. 10 (rows sum to 1), classes in the order ``classes``
            (default :attr:`classes_`).
        periods : array_like, shape (B,)
            Gait period in seconds of each input; NaN (or None) = unknown.

        Returns
        -------
        ndarray, shape (B, K)
            ``D_k L_k^w / sum_j D_j L_j^w`` per row with a known period (and a
            fitted prior); the row of ``D`` unchanged otherwise.
        """
        self._check_fitted()
        classes = self.classes_ if classes is None else list(classes)
        D = np.asarray(D, float)
        periods = check_periods(periods, len(D))
        return combine_cadence(D, periods, getattr(self, "cadence_", None), classes, self._analysis_params()[2])

    @staticmethod
    def _labels(pats: list | None, labels: Sequence[str] | None, n: int) -> list[str]:
        if labels is None:
            if pats is None or not all(isinstance(p, Pattern) and p.label for p in pats):
                raise fail("labels", "a style for every pattern", "patterns without labels",
                           "Pass labels=... or Patterns with a label.")
            labels = [p.label for p in pats]
        labels = [str(s) for s in labels]
        if len(labels) != n:
            raise fail("labels", f"{n} labels (one per pattern)", len(labels))
        if UNKNOWN in labels:
            raise fail("labels", f"style names other than {UNKNOWN!r}", repr(UNKNOWN), "That name is reserved for rejections.")
        return labels

    @staticmethod
    def _params(pats: list | None, params: Sequence[Mapping[str, float]] | None, n: int) -> list[dict[str, float]]:
        if params is None:
            params = [dict(p.params) if isinstance(p, Pattern) else {} for p in pats] if pats is not None else [{}] * n
        params = [dict(p) for p in params]
        if len(params) != n:
            raise fail("params", f"{n} parameter dicts (one per pattern)", len(params))
        return [{k: check_number(v, f"params[{i}][{k!r}]") for k, v in p.items()} for i, p in enumerate(params)]

    @staticmethod
    def _mask(prototypes: Any, n: int) -> np.ndarray:
        arr = np.asarray(prototypes)
        if arr.dtype == bool:
            mask = check_array(arr, "prototypes", (n,), dtype=bool)
        else:
            idx = check_array(arr, "prototypes", (None,), dtype=np.int64)
            if len(idx) and (idx.min() < 0 or idx.max() >= n):
                raise fail("prototypes", f"indices in [0, {n - 1}]", f"{idx.min()}..{idx.max()}")
            mask = np.zeros(n, bool)
            mask[idx] = True
        if mask.sum() < 2:
            raise fail("prototypes", "at least 2 prototypes", int(mask.sum()))
        return mask

    def _design(self) -> np.ndarray:
        return prototype_matrix(self.proto_tau_, self.proto_xi_, self.lambda_a_)

    def _build_operators(self, solver: str) -> None:
        """``solver_`` (the MSRM programme over the prototypes) and ``style_ls_`` from the fitted fields and ``W_``."""
        self.solver_ = MSRMSolver(self.proto_tau_, self.proto_xi_, self.W_, self.lambda_a_, solver=solver)
        F = self._design()
        labels = np.asarray(self.labels_)
        self.style_ls_ = {}
        for k in self.classes_:
            idx = np.flatnonzero(labels == k)
            self.style_ls_[k] = (idx, *style_ls_operator(F[:, idx]))

    def _style_weights(self, style: str, f: np.ndarray) -> np.ndarray:
        _, M, v = self.style_ls_[style]
        return f @ M.T + v

    def _train_networks(self, tau: np.ndarray, xi: np.ndarray, labels: list[str], params: list[dict[str, float]],
                        hp: Mapping[str, Any]) -> dict[str, dict[str, RBFNetwork]]:
        f = field_rows(tau, xi, self.lambda_a_)
        labels_a = np.asarray(labels)
        nets: dict[str, dict[str, RBFNetwork]] = {}
        for k in self.classes_:
            rows = np.flatnonzero(labels_a == k)
            if len(self.style_ls_[k][0]) < 2:
                log.info("style %s has one prototype: no parameter networks", k)
                continue
            Xk = self._style_weights(k, f[rows])
            for name in ESTIMATED_PARAMS:
                have = [i for i, r in enumerate(rows) if name in params[r]]
                if len(have) < 2:
                    continue
                y = np.array([params[rows[i]][name] for i in have])
                if np.ptp(y) <= 1e-9 * max(1.0, np.abs(y).max()):
                    continue
                nets.setdefault(k, {})[name] = _fit_network(Xk[have], y, k, name, hp)
        return nets

    # ------------------------------------------------------------------ inference

    def _check_fitted(self) -> None:
        if not hasattr(self, "proto_weights_"):
            raise fail("model", "a fitted MorphableModel", "an unfitted one", "Call fit(...) or use load_model / default_model.")

    @property
    def reference(self) -> Pattern:
        """The reference pattern (centroid of the prototypes)."""
        self._check_fitted()
        return self.reference_

    def correspond(self, patterns: Any) -> Any:
        """Correspondence fields of patterns (n, N_STEPS, N_MARKERS, 2) against the reference (a CorrespondenceBatch)."""
        from ..correspondence import correspond_batch

        self._check_fitted()
        return correspond_batch(self.reference_, _as_points(patterns), self.lam_, upsample=self.upsample_)

    def analyse_batch(self, patterns: Any, periods: Any = None) -> list[AnalysisResult]:
        """Classification and estimation of many patterns in one go (see :meth:`classify`, :meth:`estimate`).

        Parameters
        ----------
        patterns : list of Pattern or ndarray, shape (B, N_STEPS, N_MARKERS, 2)
        periods : array_like of float or None, shape (B,), optional
            Gait period (s) of each pattern for the cadence prior (NaN / None
            = unknown). Default: ``period_s`` of Pattern inputs,
            unknown for arrays.

        Returns
        -------
        list of AnalysisResult, length B
        """
        self._check_fitted()
        per = check_periods(periods, None) if periods is not None else None
        from ..correspondence import correspond_batch

        sigma, threshold, weight, mirror_styles = self._analysis_params()
        pats = [patterns] if isinstance(patterns, Pattern) else list(patterns) if isinstance(patterns, (list, tuple)) else None
        cb_points = _as_points(patterns)
        cb = correspond_batch(self.reference_, cb_points, self.lam_, upsample=self.upsample_)
        per = pattern_periods(pats, len(cb)) if per is None else check_periods(per, len(cb))
        C = self.solver_.solve(cb.tau, cb.xi)
        D, classes = discrimination(C, self.proto_weights_, self.labels_, sigma, self.classes_)
        D = combine_cadence(np.asarray(D, float), per, getattr(self, "cadence_", None), classes, weight)
        labels = decide(D, classes, threshold)
        f = field_rows(cb.tau, cb.xi, self.lambda_a_)
        mirror = [k for k in mirror_styles if k in self.networks_]
        fm = None
        if mirror:
            cm = correspond_batch(self.reference_, mirror_body(cb_points), self.lam_, upsample=self.upsample_)
            fm = field_rows(cm.tau, cm.xi, self.lambda_a_)
        out = []
        for i in range(len(C)):
            scores = {k: float(D[i, j]) for j, k in enumerate(classes)}
            est = self._estimate(f[i], scores, None if fm is None else fm[i], threshold, mirror_styles)
            out.append(AnalysisResult(label=labels[i], scores=scores, weights={n: float(c) for n, c in zip(self.names_, C[i])}, **est))
        return out

    def estimate_from_features(self, f: Any, scores: Mapping[str, float], f_mirror: Any = None) -> dict[str, float | None]:
        """The estimated parameters of one input from its feature row and its class scores.

        Parameters
        ----------
        f : array_like, shape (n_features,)
            :func:`field_rows` of the input's fields against :attr:`reference_` (with :attr:`lambda_a_`).
        scores : mapping of str to float
            ``{class: D_k}``.
        f_mirror : array_like, shape (n_features,), optional
            The same of :func:`mirror_body` of the input: averages the
            ``mirror_styles`` networks with the mirror image's (see the class doc).

        Returns
        -------
        dict
            Every name of :data:`ESTIMATED_PARAMS`: the networks' outputs mixed over styles, or None.
        """
        self._check_fitted()
        _, threshold, _, mirror_styles = self._analysis_params()
        f = np.asarray(f, float)
        return self._estimate(f, scores, None if f_mirror is None else np.asarray(f_mirror, float), threshold, mirror_styles)

    def _estimate(self, f: np.ndarray, scores: Mapping[str, float], f_mirror: np.ndarray | None, threshold: float,
                  mirror_styles: Sequence[str]) -> dict[str, float | None]:
        res: dict[str, float | None] = {}
        style_w: dict[str, np.ndarray] = {}
        mirror = set(mirror_styles) if f_mirror is not None else set()
        mirror_w: dict[str, np.ndarray] = {}
        for name in ESTIMATED_PARAMS:
            est = {}
            for k, nets in self.networks_.items():
                if name in nets:
                    if k not in style_w:
                        style_w[k] = self._style_weights(k, f[None])[0]
                    est[k] = float(nets[name].predict(style_w[k]))
                    if k in mirror:
                        if k not in mirror_w:
                            mirror_w[k] = self._style_weights(k, f_mirror[None])[0]
                        est[k] = 0.5 * (est[k] + MIRROR_SIGNS[name] * float(nets[name].predict(mirror_w[k])))
            res[name] = mix_estimates(est, scores, threshold)
        return res

    def analyse(self, pattern: Any) -> AnalysisResult:
        """Everything about one pattern: ``label``, ``scores``, ``weights`` and the estimated parameters.

        A Pattern's ``period_s`` feeds the cadence prior (see the class doc).
        The last result is kept, so :meth:`classify` and :meth:`estimate` of
        the same pattern analyse it once.
        """
        pts = _one_pattern(pattern)
        period = pattern_periods([pattern], 1)
        key = hashlib.sha1(pts.tobytes() + period.tobytes() + repr((self._analysis_params(), getattr(self, "cadence_", None))).encode()).digest()
        cache = getattr(self, "_cache", None)
        if cache is not None and cache[0] == key:
            return cache[1]
        res = self.analyse_batch(pts[None], periods=period)[0]
        self._cache = (key, res)
        return res

    def classify(self, pattern: Any) -> dict[str, Any]:
        """Locomotion style of one pattern.

        Returns
        -------
        dict
            ``label`` (a style, or ``"unknown"`` when no ``D_k`` exceeds the
            threshold), ``scores`` ({class: D_k}, summing to 1) and ``weights``
            ({prototype name: MSRM weight c}).
        """
        return self.analyse(pattern).classification()

    def estimate(self, pattern: Any) -> dict[str, Any]:
        """Continuous parameters of one pattern.

        Returns
        -------
        dict
            ``label`` and ``direction_deg``, ``azimuth_deg``, ``elevation_deg``,
            ``march_degree`` (float, or None where the model has no network for
            it or the recognised style has none).
        """
        return self.analyse(pattern).estimates()

    def weights(self, patterns: Any, method: str = "msrm") -> np.ndarray:
        """Weights (n, P) of patterns over all prototypes: ``"msrm"`` (eq. 9) or ``"ls"`` (eq. 8)."""
        cb = self.correspond(patterns)
        if method == "msrm":
            return self.solver_.solve(cb.tau, cb.xi)
        if method == "ls":
            return fit_weights_ls(cb.tau, cb.xi, self.proto_tau_, self.proto_xi_, self.lambda_a_)
        raise fail("method", "'msrm' or 'ls'", repr(method))

    # ------------------------------------------------------------------ synthesis

    def prototype_batch(self) -> Any:
        """The prototypes' fields as a :class:`~vision_motion.correspondence.CorrespondenceBatch`."""
        from ..correspondence import CorrespondenceBatch

        self._check_fitted()
        P = len(self.names_)
        return CorrespondenceBatch(tau=self.proto_tau_, xi=self.proto_xi_, cost=np.zeros(P), path=np.tile(np.arange(N_STEPS), (P, 1)),
                                   lam=self.lam_, upsample=self.upsample_)

    def resolve_weights(self, weights: Mapping[str, float]) -> np.ndarray:
        """Turn ``{prototype name or style: weight}`` into a weight vector (P,).

        A style name spreads its weight over the style's prototypes at the
        reference-most view (the prototypes whose view parameters are closest
        to zero; several of them share it equally).
        """
        self._check_fitted()
        if not weights:
            raise fail("weights", "at least one name=value pair", "none", f"Use prototype names or styles: {', '.join(self.classes_)}.")
        c = np.zeros(len(self.names_))
        for key, val in weights.items():
            v = check_number(val, f"weights[{key!r}]")
            if key in self.names_:
                c[self.names_.index(key)] += v
            elif key in self.classes_:
                idx = [i for i, lab in enumerate(self.labels_) if lab == key]
                dist = np.array([np.linalg.norm([self.proto_params_[i].get(k, 0.0) for k in VIEW_PARAMS]) for i in idx])
                sel = [i for i, d in zip(idx, dist) if d <= dist.min() + 1e-9]
                c[sel] += v / len(sel)
            else:
                raise fail("weights", "prototype names or styles of the model", repr(key),
                           f"Styles: {', '.join(self.classes_)}; prototypes: {', '.join(self.names_[:8])}"
                           + (" ..." if len(self.names_) > 8 else "") + ".")
        return c

    def synthesize(self, weights: Mapping[str, float] | Any) -> Pattern:
        """Morph: the pattern of a linear combination of the prototypes (eq. 4).

        Parameters
        ----------
        weights : dict or array_like, shape (P,)
            ``{prototype name or style: weight}`` (see :meth:`resolve_weights`)
            or one weight per prototype.
        """
        from ..correspondence import synthesize

        self._check_fitted()
        if isinstance(weights, Mapping):
            c = self.resolve_weights(weights)
        else:
            c = check_array(weights, "weights", (len(self.names_),), fix=f"Pass one weight per prototype ({len(self.names_)}).")
        pat = synthesize(self.reference_, self.prototype_batch(), c, upsample=self.upsample_)
        return pat.replace(meta={**pat.meta, "prototypes": self.names_})

    # ------------------------------------------------------------------ persistence

    def save(self, path: str | os.PathLike) -> Path:
        """Write the model to a folder (``model.json`` + ``model.npz``), atomically (:func:`vision_motion.model.save_model`)."""
        from ._persist import save_model

        return save_model(self, path)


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
