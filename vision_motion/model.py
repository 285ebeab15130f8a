"""The morphable model: prototypes, their correspondence fields, weights, classification and estimation.

A :class:`MorphableModel` holds (paper section 5.4)

- the *reference* pattern, the centroid of the prototypes (footnote 4);
- the *prototypes* (patterns, labels, known parameters, names) and their
  correspondence fields ``tau``/``xi`` against the reference;
- the MSRM penalty ``W`` (:func:`vision_motion.weights.msrm_penalty`) and the
  weights ``c^r`` of every prototype as input (for eq. 10);
- hyper-parameters (``lam``, ``lambda_a``, ``sigma``, threshold, ...);
- one RBF network per style and parameter, trained on examples of that style
  with known values; its inputs are the least-squares weights (eq. 8, with
  ``sum(c) = 1``) over *that style's* prototypes -- MSRM decides the style, the
  dense least-squares weights carry the fine view information (a thin-plate
  network on them reaches a fraction of a degree where sparse MSRM weights give
  several degrees).

``classify(pattern)`` returns ``{"label", "scores", "weights"}``; ``estimate``
returns ``{"label", "direction_deg", "azimuth_deg", "elevation_deg",
"march_degree"}`` (None where the model has no network for it). The networks'
outputs are mixed with the thresholded discrimination functions
(:func:`vision_motion.recognition.mix_estimates`); for left/right symmetric
styles (``mirror_styles``) each network output is averaged with the one of the
mirror-image body (:func:`mirror_body`), which cancels much of a real
subject's gait read as a view offset.

Models are saved as a folder with ``model.json`` (schema version,
hyper-parameters, names, labels, parameters) and ``model.npz`` (arrays); never
pickle. :func:`default_model` builds the built-in model from the synthetic
walker on first use (deterministic, about a second) and caches it in the
process.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import shutil
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from ._io import load_json, load_npz, save_json, save_npz, to_jsonable
from ._log import get_logger
from ._validation import check_array, check_number, fail
from .containers import N_STEPS, Pattern
from .errors import InputError
from .markers import N_MARKERS
from .recognition import DEFAULT_THRESHOLD, UNKNOWN, RBFNetwork, decide, discrimination, mix_estimates
from .weights import DEFAULT_LAMBDA_A

log = get_logger(__name__)

MODEL_SCHEMA_VERSION: int = 1
"""Version of the model folder layout written by :meth:`MorphableModel.save`.
The cadence prior was added compatibly: ``"cadence"`` in model.json (per class
``mu_log_period_s``, ``sd_log_period_s``, or null) and its hyper-parameters; a
folder written before it loads with no prior (``D_k`` exactly as in eq. 10)."""

MODEL_FORMAT = "vision_motion.model"
JSON_NAME = "model.json"
NPZ_NAME = "model.npz"

ESTIMATED_PARAMS: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree")
"""Parameters :meth:`MorphableModel.estimate` reports (keys of its result, with ``label``)."""

VIEW_PARAMS: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg")
"""Parameters (degrees) that place prototypes in view space for the MSRM incompatibility penalty."""

DEFAULT_SIGMA: float = 0.1
"""Default width of the discrimination functions (eq. 10), in weight units. The
MSRM weights lie on the simplex, ``|c - c^r| <= sqrt(2)``; since
``|c - e_r|^2 = |c|^2 - 2 c_r + 1``, ``D_k`` grows like ``exp(c_r / sigma^2)``
with the weight on class-``k`` prototypes. At 0.1 test patterns between the
prototypes' views keep true-class ``D_k`` near 1; at 0.5 the scores drift toward
the class shares of the prototypes (``scripts/fig9_classification.py``)."""

DEFAULT_CADENCE_SD_FLOOR: float = 0.08
"""Smallest standard deviation of a class's cadence prior, on ``log(period_s)``
(0.08 = about 8 % of the period: the spread of the synthetic walker's
population cadence, +-7 % uniform times its body-size scaling). It keeps a class
trained on one period, or on identical periods, from vetoing every other one."""

DEFAULT_CADENCE_WEIGHT: float = 3.0
"""Exponent ``w`` of the cadence likelihood in the combined discrimination
functions (1 = Bayes' rule with D_k as the shape posterior; 0 = no prior).

Chosen on real motion capture, not on the synthetic training set: there shape
and cadence each separate the styles perfectly, so the held-out likelihood of
synthetic examples only grows with ``w`` and cannot choose it. On real people
the synthetic shape evidence is overconfident (a brisk walk or a shuffling jog
gets a confidently wrong D_k) while the class cadences transfer. Selected by
leave-one-clip-out over the 19 straight real walks and runs
(``scripts/eval_real_motion.py`` section a3: w from 0..8 maximising the mean
log-probability of the true class on the other clips): 3 in 18 of 19 folds.
The held-out (nested) walk-vs-run accuracy of the built-in model with that
procedure is the figure to quote, not its accuracy on the clips that chose
it."""

MIRROR_SIGNS: dict[str, float] = {"direction_deg": -1.0, "azimuth_deg": -1.0, "elevation_deg": -1.0, "march_degree": 1.0}
"""How each estimated parameter maps under :func:`mirror_body` (see ``mirror_styles`` of :class:`MorphableModel`)."""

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
    from .markers import MIRROR_INDEX

    pts = np.asarray(points, float)
    if pts.ndim < 3 or pts.shape[-3:] != (N_STEPS, N_MARKERS, 2):
        raise fail("points", f"patterns of shape (..., {N_STEPS}, {N_MARKERS}, 2)", f"shape {pts.shape}")
    core = np.roll(pts[..., : N_STEPS - 1, list(MIRROR_INDEX), :], -((N_STEPS - 1) // 2), axis=-3)
    return np.concatenate([core, core[..., :1, :, :]], axis=-3)


def _check_periods(periods: Any, n: int | None) -> np.ndarray:
    """Periods (n,) in seconds as floats, None -> NaN (unknown); finite values must be > 0."""
    vals = [np.nan if v is None else v for v in (periods if isinstance(periods, (list, tuple)) else np.atleast_1d(np.asarray(periods, dtype=object)))]
    try:
        arr = np.asarray(vals, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise fail("periods", "gait periods in seconds (float or None)", repr(periods)[:80]) from None
    if n is not None and len(arr) != n:
        raise fail("periods", f"{n} periods (one per pattern)", len(arr))
    bad = ~np.isnan(arr) & ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        raise fail("periods", "positive finite gait periods in seconds (or None = unknown)", f"{arr[bad][0]!r}",
                   "Pass the cycle duration, e.g. pattern.period_s.")
    return arr


def _pattern_periods(pats: list | None, n: int) -> np.ndarray:
    """``period_s`` of each Pattern (NaN where missing, for arrays, or when ``pats`` is None)."""
    if pats is None:
        return np.full(n, np.nan)
    vals = [p.period_s if isinstance(p, Pattern) else None for p in pats]
    return _check_periods(vals, n)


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


class MorphableModel:
    """Linear combinations of prototype motion patterns for recognition and synthesis.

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
        cvxpy solver of the MSRM programme.
    cadence_prior : bool
        Combine ``D_k`` with the gait period (beyond the paper, which
        normalises every cycle to one period and so discards cadence). At
        :meth:`fit`, per class ``k``, a Gaussian on ``log(period_s)`` of the
        training patterns (prototypes and examples) that carry
        ``period_s``: mean ``mu_k``, standard deviation
        ``s_k = max(std, cadence_sd_floor)``. At analysis, for an input with
        period ``T``::

            L_k = exp(-(log T - mu_k)^2 / (2 s_k^2)) / s_k
            D'_k = D_k L_k^w / sum_j D_j L_j^w        (w = cadence_weight)

        computed in log space (no overflow or NaN for any finite ``T > 0``).
        Off (``D_k`` exactly as in eq. 10) when the input has no period, or
        when some class has no training period (then the prior is not fitted).
    cadence_sd_floor : float
        Floor of ``s_k`` (:data:`DEFAULT_CADENCE_SD_FLOOR`, log units).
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
    """

    def __init__(self, *, lam: float | None = None, upsample: int | None = None, lambda_a: float = DEFAULT_LAMBDA_A,
                 sigma: float = DEFAULT_SIGMA, threshold: float = DEFAULT_THRESHOLD, incompat: float = 0.1,
                 same_view: float = 0.25, view_scale_deg: float = 25.0, rbf_kernel: str = "thin_plate_spline",
                 rbf_smoothing: float = 1e-3, rbf_epsilon: float = 1.0, solver: str = "CLARABEL", cadence_prior: bool = True,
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
        self._cache: tuple[bytes, dict[str, Any]] | None = None

    # ------------------------------------------------------------------ hyper-parameters

    def get_params(self) -> dict[str, Any]:
        """The hyper-parameters (constructor arguments)."""
        return {k: getattr(self, k) for k in ("lam", "upsample", "lambda_a", "sigma", "threshold", "incompat", "same_view",
                                               "view_scale_deg", "rbf_kernel", "rbf_smoothing", "rbf_epsilon", "solver",
                                               "cadence_prior", "cadence_sd_floor", "cadence_weight", "mirror_styles")}

    def _resolved(self) -> dict[str, Any]:
        from .correspondence import DEFAULT_LAMBDA, DEFAULT_UPSAMPLE

        hp = self.get_params()
        hp["lam"] = DEFAULT_LAMBDA if hp["lam"] is None else check_number(hp["lam"], "lam", low=0.0)
        hp["upsample"] = DEFAULT_UPSAMPLE if hp["upsample"] is None else check_number(hp["upsample"], "upsample", low=1, integer=True)
        hp["lambda_a"] = check_number(hp["lambda_a"], "lambda_a", low=0.0)
        hp["sigma"] = check_number(hp["sigma"], "sigma", low=0.0, low_inclusive=False)
        hp["threshold"] = check_number(hp["threshold"], "threshold", low=0.5, high=1.0, high_inclusive=False)
        hp["incompat"] = check_number(hp["incompat"], "incompat", low=0.0)
        if not isinstance(hp["cadence_prior"], (bool, np.bool_)):
            raise fail("cadence_prior", "True or False", repr(hp["cadence_prior"]))
        hp["cadence_prior"] = bool(hp["cadence_prior"])
        hp["cadence_sd_floor"] = check_number(hp["cadence_sd_floor"], "cadence_sd_floor", low=0.0, low_inclusive=False)
        hp["cadence_weight"] = check_number(hp["cadence_weight"], "cadence_weight", low=0.0)
        ms = hp["mirror_styles"]
        if isinstance(ms, str) or not isinstance(ms, (list, tuple)) or not all(isinstance(k, str) for k in ms):
            raise fail("mirror_styles", "a list of style names", repr(ms), "E.g. mirror_styles=('walk', 'run').")
        hp["mirror_styles"] = sorted(set(ms))
        return hp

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
        from .correspondence import centroid_reference, correspond_batch
        from .weights import MSRMSolver, convexify, msrm_penalty

        hp = self._resolved()
        pats = list(patterns) if isinstance(patterns, (list, tuple)) else None
        X = _as_points(patterns)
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

        self.reference_ = reference
        self.prototype_points_ = X[proto_idx]
        self.names_ = pnames
        self.labels_ = plabels
        self.proto_params_ = pparams
        self.classes_ = sorted(set(plabels))
        self.proto_tau_ = np.array(pb.tau)
        self.proto_xi_ = np.array(pb.xi)
        self.hyper_ = hp
        F = self._design()
        gram = F.T @ F
        views = np.array([[p.get(k, 0.0) for k in VIEW_PARAMS] for p in pparams], float)
        W = msrm_penalty(plabels, views, incompat=hp["incompat"] * float(np.trace(gram)) / P, same_view=hp["same_view"],
                         view_scale_deg=hp["view_scale_deg"])
        self.W_ = convexify(gram, W, margin=1e-6 * float(np.trace(gram)) / P)
        self._solver = MSRMSolver(self.proto_tau_, self.proto_xi_, self.W_, hp["lambda_a"], solver=hp["solver"])
        self.proto_weights_ = self._solver.solve(self.proto_tau_, self.proto_xi_)
        self._build_ls()
        self.networks_ = self._train_networks(tau, xi, labels, params)
        self.cadence_ = self._fit_cadence(labels, _pattern_periods(pats, n)) if hp["cadence_prior"] else None
        self._cache = None
        return self

    def _fit_cadence(self, labels: list[str], periods: np.ndarray) -> dict[str, tuple[float, float]] | None:
        """Per-class ``(mu_k, s_k)`` of ``log(period_s)``, or None when some class has no training period."""
        labels_a = np.asarray(labels)
        out = {}
        for k in self.classes_:
            lp = np.log(periods[(labels_a == k) & np.isfinite(periods)])
            if not lp.size:
                log.info("cadence prior off: no training pattern of style %s has a period_s", k)
                return None
            sd = float(lp.std(ddof=1)) if lp.size > 1 else 0.0
            out[k] = (float(lp.mean()), max(sd, self.hyper_["cadence_sd_floor"]))
        return out

    def _cadence_log_likelihood(self, periods: np.ndarray, classes: Sequence[str]) -> np.ndarray | None:
        """``w log L_k`` (B, K) for inputs with a period; rows of zeros (no change) where the period is unknown."""
        cad = getattr(self, "cadence_", None)
        if not cad or not np.isfinite(periods).any():
            return None
        mu = np.array([cad[k][0] for k in classes])
        sd = np.array([cad[k][1] for k in classes])
        with np.errstate(invalid="ignore"):
            lt = np.log(periods)[:, None]
        ll = -((lt - mu) ** 2) / (2.0 * sd**2) - np.log(sd)
        ll = self.hyper_["cadence_weight"] * ll
        return np.where(np.isfinite(periods)[:, None], ll, 0.0)

    def combine_cadence(self, D: np.ndarray, periods: Any, classes: Sequence[str] | None = None) -> np.ndarray:
        """Discrimination functions combined with the cadence prior (see the class doc).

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
        periods = _check_periods(periods, len(D))
        ll = self._cadence_log_likelihood(periods, classes)
        if ll is None:
            return D
        with np.errstate(divide="ignore"):
            logp = np.log(D) + ll
        logp -= logp.max(axis=1, keepdims=True)
        p = np.exp(logp)
        out = p / p.sum(axis=1, keepdims=True)
        known = np.isfinite(periods)
        return np.where(known[:, None], out, D)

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
        from .weights import prototype_matrix

        return prototype_matrix(self.proto_tau_, self.proto_xi_, self.hyper_["lambda_a"])

    def _build_ls(self) -> None:
        """Per-style affine least-squares operators: c_k = M_k f + v_k (eq. 8 with sum(c) = 1)."""
        F = self._design()
        labels = np.asarray(self.labels_)
        self._ls = {}
        for k in self.classes_:
            idx = np.flatnonzero(labels == k)
            Fk = F[:, idx]
            p = len(idx)
            K = np.zeros((p + 1, p + 1))
            K[:p, :p] = Fk.T @ Fk
            K[:p, p] = K[p, :p] = 1.0
            Kinv = np.linalg.pinv(K)[:p]
            self._ls[k] = (idx, Kinv[:, :p] @ Fk.T, Kinv[:, p])

    def _style_weights(self, style: str, f: np.ndarray) -> np.ndarray:
        _, M, v = self._ls[style]
        return f @ M.T + v

    def _features(self, tau: np.ndarray, xi: np.ndarray) -> np.ndarray:
        from .weights import field_features

        return np.atleast_2d(field_features(tau, xi, self.hyper_["lambda_a"]))

    def _train_networks(self, tau: np.ndarray, xi: np.ndarray, labels: list[str], params: list[dict[str, float]]) -> dict[str, dict[str, RBFNetwork]]:
        f = self._features(tau, xi)
        labels_a = np.asarray(labels)
        nets: dict[str, dict[str, RBFNetwork]] = {}
        for k in self.classes_:
            rows = np.flatnonzero(labels_a == k)
            if len(self._ls[k][0]) < 2:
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
                nets.setdefault(k, {})[name] = self._fit_network(Xk[have], y, k, name)
        return nets

    def _fit_network(self, X: np.ndarray, y: np.ndarray, style: str, name: str) -> RBFNetwork:
        hp = self.hyper_
        net = RBFNetwork(kernel=hp["rbf_kernel"], smoothing=hp["rbf_smoothing"], epsilon=hp["rbf_epsilon"])
        try:
            return net.fit(X, y)
        except InputError as exc:
            log.info("network %s/%s: %s; using a gaussian network", style, name, exc)
            d = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
            eps = 1.0 / max(float(np.median(d[d > 0])) if (d > 0).any() else 1.0, 1e-12)
            return RBFNetwork(kernel="gaussian", smoothing=hp["rbf_smoothing"], epsilon=eps, degree=-1).fit(X, y)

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
        from .correspondence import correspond_batch

        self._check_fitted()
        return correspond_batch(self.reference_, _as_points(patterns), self.hyper_["lam"], upsample=self.hyper_["upsample"])

    def analyse_batch(self, patterns: Any, periods: Any = None) -> list[dict[str, Any]]:
        """Classification and estimation of many patterns in one go (see :meth:`classify`, :meth:`estimate`).

        Parameters
        ----------
        patterns : list of Pattern or ndarray, shape (B, N_STEPS, N_MARKERS, 2)
        periods : array_like of float or None, shape (B,), optional
            Gait period (s) of each pattern for the cadence prior (NaN / None
            = unknown). Default: ``period_s`` of Pattern inputs,
            unknown for arrays.
        """
        self._check_fitted()
        per = _check_periods(periods, None) if periods is not None else None
        from .correspondence import correspond_batch

        pats = [patterns] if isinstance(patterns, Pattern) else list(patterns) if isinstance(patterns, (list, tuple)) else None
        cb_points = _as_points(patterns)
        cb = correspond_batch(self.reference_, cb_points, self.hyper_["lam"], upsample=self.hyper_["upsample"])
        per = _pattern_periods(pats, len(cb)) if per is None else _check_periods(per, len(cb))
        C = self._solver.solve(cb.tau, cb.xi)
        D, classes = discrimination(C, self.proto_weights_, self.labels_, self.hyper_["sigma"], self.classes_)
        D = self.combine_cadence(D, per, classes)
        labels = decide(D, classes, self.hyper_["threshold"])
        f = self._features(cb.tau, cb.xi)
        mirror = [k for k in self.hyper_.get("mirror_styles", ()) if k in self.networks_]
        fm = None
        if mirror:
            cm = correspond_batch(self.reference_, mirror_body(cb_points), self.hyper_["lam"], upsample=self.hyper_["upsample"])
            fm = self._features(cm.tau, cm.xi)
        out = []
        for i in range(len(C)):
            scores = {k: float(D[i, j]) for j, k in enumerate(classes)}
            res = {"label": labels[i], "scores": scores, "weights": {n: float(c) for n, c in zip(self.names_, C[i])}}
            res.update(self._estimate_params(f[i], scores, None if fm is None else fm[i]))
            out.append(res)
        return out

    def _estimate_params(self, f: np.ndarray, scores: Mapping[str, float], f_mirror: np.ndarray | None = None) -> dict[str, float | None]:
        """Network outputs mixed over styles; averaged with the mirror image's for ``mirror_styles`` when ``f_mirror`` is given."""
        res: dict[str, float | None] = {}
        style_w: dict[str, np.ndarray] = {}
        mirror = set(self.hyper_.get("mirror_styles", ())) if f_mirror is not None else set()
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
            res[name] = mix_estimates(est, scores, self.hyper_["threshold"])
        return res

    def analyse(self, pattern: Any) -> dict[str, Any]:
        """Everything about one pattern: ``label``, ``scores``, ``weights`` and the estimated parameters.

        A Pattern's ``period_s`` feeds the cadence prior (see the class doc).
        """
        pts = _one_pattern(pattern)
        period = _pattern_periods([pattern], 1)
        key = hashlib.sha1(pts.tobytes() + period.tobytes()).digest()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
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
        res = self.analyse(pattern)
        return {"label": res["label"], "scores": dict(res["scores"]), "weights": dict(res["weights"])}

    def estimate(self, pattern: Any) -> dict[str, Any]:
        """Continuous parameters of one pattern.

        Returns
        -------
        dict
            ``label`` and ``direction_deg``, ``azimuth_deg``, ``elevation_deg``,
            ``march_degree`` (float, or None where the model has no network for
            it or the recognised style has none).
        """
        res = self.analyse(pattern)
        return {"label": res["label"], **{k: res[k] for k in ESTIMATED_PARAMS}}

    def weights(self, patterns: Any, method: str = "msrm") -> np.ndarray:
        """Weights (n, P) of patterns over all prototypes: ``"msrm"`` (eq. 9) or ``"ls"`` (eq. 8)."""
        from .weights import fit_weights_ls

        cb = self.correspond(patterns)
        if method == "msrm":
            return self._solver.solve(cb.tau, cb.xi)
        if method == "ls":
            return fit_weights_ls(cb.tau, cb.xi, self.proto_tau_, self.proto_xi_, self.hyper_["lambda_a"])
        raise fail("method", "'msrm' or 'ls'", repr(method))

    # ------------------------------------------------------------------ synthesis

    def prototype_batch(self) -> Any:
        """The prototypes' fields as a :class:`~vision_motion.correspondence.CorrespondenceBatch`."""
        from .correspondence import CorrespondenceBatch

        self._check_fitted()
        P = len(self.names_)
        return CorrespondenceBatch(tau=self.proto_tau_, xi=self.proto_xi_, cost=np.zeros(P), path=np.tile(np.arange(N_STEPS), (P, 1)),
                                   lam=self.hyper_["lam"], upsample=self.hyper_["upsample"])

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
        from .correspondence import synthesize

        self._check_fitted()
        if isinstance(weights, Mapping):
            c = self.resolve_weights(weights)
        else:
            c = check_array(weights, "weights", (len(self.names_),), fix=f"Pass one weight per prototype ({len(self.names_)}).")
        pat = synthesize(self.reference_, self.prototype_batch(), c, upsample=self.hyper_["upsample"])
        return pat.replace(meta={**pat.meta, "prototypes": self.names_})

    # ------------------------------------------------------------------ persistence

    def save(self, path: str | os.PathLike) -> Path:
        """Write the model to a folder (``model.json`` + ``model.npz``), atomically.

        The folder is written beside the target under a temporary name and
        renamed into place, so an interrupted save never leaves a half model; an
        existing model folder is replaced.
        """
        self._check_fitted()
        target = Path(os.fspath(path))
        parent = target.parent if str(target.parent) else Path(".")
        if not parent.is_dir():
            raise fail("output", "a folder path in an existing folder", str(target), f"Create the folder first: mkdir -p {parent}")
        if target.exists() and not (target.is_dir() and (target / JSON_NAME).exists() or target.is_dir() and not any(target.iterdir())):
            raise fail("output", "a new folder, an empty folder or an existing model folder", str(target),
                       "Choose another path; vision-motion does not overwrite other files.")
        arrays: dict[str, Any] = {
            "reference": self.reference_.points, "prototype_points": self.prototype_points_, "proto_tau": self.proto_tau_,
            "proto_xi": self.proto_xi_, "W": self.W_, "proto_weights": self.proto_weights_,
        }
        nets: dict[str, dict[str, Any]] = {}
        for k, d in self.networks_.items():
            for name, net in d.items():
                a = net.to_arrays()
                key = f"net{len(arrays)}"
                arrays[f"{key}_X"], arrays[f"{key}_y"] = a.pop("X"), a.pop("y")
                nets.setdefault(k, {})[name] = {**a, "arrays": key}
        header = {
            "format": MODEL_FORMAT, "schema_version": MODEL_SCHEMA_VERSION, "vision_motion_version": __version__,
            "hyper_parameters": self.hyper_, "names": self.names_, "labels": self.labels_, "params": self.proto_params_,
            "classes": self.classes_, "networks": nets, "reference_meta": dict(self.reference_.meta),
            "n_steps": N_STEPS, "n_markers": N_MARKERS,
            "cadence": None if self.cadence_ is None else {k: {"mu_log_period_s": m, "sd_log_period_s": sd} for k, (m, sd) in self.cadence_.items()},
        }
        tmp = parent / f".{target.name}.partial-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
        try:
            save_npz(tmp / NPZ_NAME, arrays)
            save_json(tmp / JSON_NAME, header)
            if target.exists():
                old = parent / f".{target.name}.old-{uuid.uuid4().hex[:8]}"
                os.replace(target, old)
                os.replace(tmp, target)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, target)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
        log.info("saved model to %s", target)
        return target

    @classmethod
    def _from_saved(cls, header: Mapping[str, Any], arrays: Mapping[str, np.ndarray], where: str) -> MorphableModel:
        from .weights import MSRMSolver

        hp = {**cls().get_params(), **dict(header["hyper_parameters"])}  # files from before the cadence prior lack its keys
        model = cls(**{k: hp[k] for k in cls().get_params()})
        cad = header.get("cadence")
        model.cadence_ = None if cad is None else {str(k): (float(v["mu_log_period_s"]), float(v["sd_log_period_s"])) for k, v in cad.items()}
        model.hyper_ = hp
        names, labels = [str(s) for s in header["names"]], [str(s) for s in header["labels"]]
        P = len(names)
        if len(labels) != P or P < 2:
            raise ValueError(f"{len(labels)} labels for {P} prototypes")
        model.reference_ = Pattern(points=arrays["reference"], label="centroid", meta=header.get("reference_meta", {}))
        model.prototype_points_ = check_array(arrays["prototype_points"], "prototype_points", (P, N_STEPS, N_MARKERS, 2))
        model.proto_tau_ = check_array(arrays["proto_tau"], "proto_tau", (P, N_STEPS))
        model.proto_xi_ = check_array(arrays["proto_xi"], "proto_xi", (P, N_STEPS, N_MARKERS, 2))
        model.W_ = check_array(arrays["W"], "W", (P, P))
        model.proto_weights_ = check_array(arrays["proto_weights"], "proto_weights", (P, P))
        model.names_, model.labels_ = names, labels
        model.proto_params_ = [{str(k): float(v) for k, v in p.items()} for p in header["params"]]
        model.classes_ = [str(s) for s in header["classes"]]
        if sorted(set(labels)) != model.classes_:
            raise ValueError("classes do not match the labels")
        if model.cadence_ is not None and (sorted(model.cadence_) != model.classes_
                                           or not all(np.isfinite(m) and s > 0 for m, s in model.cadence_.values())):
            raise ValueError("cadence prior does not match the classes")
        model._solver = MSRMSolver(model.proto_tau_, model.proto_xi_, model.W_, hp["lambda_a"], solver=hp["solver"])
        model._build_ls()
        model.networks_ = {}
        for k, d in header["networks"].items():
            if k not in model.classes_:
                raise ValueError(f"network for unknown style {k!r}")
            for name, spec in d.items():
                key = spec["arrays"]
                model.networks_.setdefault(k, {})[name] = RBFNetwork.from_arrays({**spec, "X": arrays[f"{key}_X"], "y": arrays[f"{key}_y"]})
        return model


def load_model(path: str | os.PathLike) -> MorphableModel:
    """Load a model folder written by :meth:`MorphableModel.save`.

    Raises
    ------
    InputError
        If the folder is missing, is from another schema version, or its files
        are corrupt or inconsistent.
    """
    p = Path(os.fspath(path))
    fix = "Train it again with 'vision-motion train' or omit --model to use the built-in model."
    if not p.exists():
        raise fail("model", "an existing model folder", str(p), fix)
    if not p.is_dir():
        raise fail("model", "a model folder (with model.json and model.npz)", f"{p} (not a folder)", fix)
    for name in (JSON_NAME, NPZ_NAME):
        if not (p / name).is_file():
            raise fail("model", f"a model folder with {name}", f"{p} without {name}", fix)
    header = load_json(p / JSON_NAME, "model")
    if not isinstance(header, dict) or header.get("format") != MODEL_FORMAT:
        raise fail("model", "a vision_motion model.json", f"{p / JSON_NAME} (format {header.get('format') if isinstance(header, dict) else None!r})", fix)
    version = header.get("schema_version")
    if version != MODEL_SCHEMA_VERSION:
        raise fail("model", f"model schema version {MODEL_SCHEMA_VERSION}", f"version {version!r} ({p})",
                   "The model was written by another version of vision-motion; train it again with this version.")
    if header.get("n_steps") != N_STEPS or header.get("n_markers") != N_MARKERS:
        raise fail("model", f"a model of {N_STEPS}-step patterns of {N_MARKERS} markers",
                   f"{header.get('n_steps')} steps, {header.get('n_markers')} markers ({p})", fix)
    arrays = load_npz(p / NPZ_NAME, "model", required=("reference", "prototype_points", "proto_tau", "proto_xi", "W", "proto_weights"))
    try:
        return MorphableModel._from_saved(header, arrays, str(p))
    except (KeyError, ValueError, TypeError, AttributeError, IndexError, InputError, np.linalg.LinAlgError) as exc:
        raise fail("model", "a consistent model folder", f"{p} ({exc.__class__.__name__}: {exc})",
                   "The model files are corrupt; " + fix[0].lower() + fix[1:]) from exc


# ---------------------------------------------------------------------- the built-in model

DEFAULT_PROTOTYPE_VIEWS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (-45.0, 0.0), (45.0, 0.0), (0.0, -25.0), (0.0, 25.0))
"""(direction_deg, elevation_deg) of the built-in model's prototypes: a cross
spanning the directions -45..45 (+ = toward the camera) and elevations -25..25."""

DEFAULT_EXAMPLE_DIRECTION_DEG: float = 45.0
"""Directions of the network examples span -this..this degrees."""

DEFAULT_GRID: tuple[int, int] = (5, 5)
"""Directions x elevations of the regular grid of examples that train the built-in networks."""

DEFAULT_MARCH_PROTOTYPES: tuple[float, ...] = (0.5, 1.0)
"""Degrees of marching of the built-in "march" prototypes (below about 0.3 a
march is hard to tell from a walk)."""

DEFAULT_MARCH_EXAMPLES: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
"""Degrees of marching of the examples that train the built-in march networks."""

DEFAULT_POPULATION: int = 40
"""Seeded members of the walker population per style, at random views, added to
the network examples so that the networks see body and cadence variation
(it lowers the direction error on new population members by about a third;
``scripts/bench_recognition.py`` prints the built-in model's accuracy)."""

DEFAULT_MIRROR_STYLES: tuple[str, ...] = ("walk", "run", "march")
"""Styles of the built-in model whose estimates average the input with its
:func:`mirror_body` (``mirror_styles`` of :class:`MorphableModel`): the
walker's walk, run and march are left/right symmetric, its limp is not.
Measured: direction RMS of the real straight walks from video 6.6 -> 5.6 deg
(``scripts/eval_real_motion.py`` section b: a real subject's gait reads as a
view offset that is largely the same in its mirror image and cancels), and
lower synthetic direction and elevation errors (``scripts/bench_recognition.py``)."""

DEFAULT_SEED: int = 20000
"""Seed of the built-in model's population examples."""


def _view_pattern(style: str, direction: float, elevation: float, march_degree: float, random_state: Any = None) -> Pattern:
    """:func:`vision_motion.walker.walker_pattern` at any direction in [-90, 90] (it accepts -45..45).

    Same construction (parallel projection of the body joints at the step
    phases, hip at the origin, mean hip-head distance 1); identical to
    ``walker_pattern`` inside its range.
    """
    from .camera import MAX_VIEW_ANGLE
    from .walker import projected_pattern as _projected_pattern

    direction = check_number(direction, "direction", low=-MAX_VIEW_ANGLE, high=MAX_VIEW_ANGLE)
    return _projected_pattern(style, direction, elevation, march_degree, random_state)


def default_training_set(example_direction_deg: float | None = None, population: int | None = None) -> tuple[list[Pattern], np.ndarray]:
    """The synthetic training set of :func:`default_model` and its prototype mask.

    Prototypes: every style at the views of :data:`DEFAULT_PROTOTYPE_VIEWS`
    (canonical walker; marching at :data:`DEFAULT_MARCH_PROTOTYPES`), 25 in all.
    Network examples: every style on a regular grid of directions -45..45 and
    elevations -25..25 (:data:`DEFAULT_GRID`; marching at
    :data:`DEFAULT_MARCH_EXAMPLES`) and :data:`DEFAULT_POPULATION` seeded
    population members per style at random views. Under parallel projection a walk heading
    ``d`` degrees toward the camera is the same pattern as a camera at azimuth
    ``d``, so every pattern carries both ``direction_deg = azimuth_deg = d``.
    Chosen by measurement (``scripts/bench_recognition.py``): denser prototype
    sets (3 x 3 or 5 x 3 views per style) classify no better, estimate worse
    and cost 2-3 times more per pattern.

    Parameters
    ----------
    example_direction_deg : float, optional
        The network examples (not the prototypes) span directions
        -this..this degrees (default :data:`DEFAULT_EXAMPLE_DIRECTION_DEG`).
    population : int, optional
        Population members per style (default :data:`DEFAULT_POPULATION`).

    Returns
    -------
    patterns : list of Pattern
        Prototypes first, then the network examples.
    prototypes : ndarray of bool, shape (len(patterns),)
    """
    from .walker import STYLES

    dmax = DEFAULT_EXAMPLE_DIRECTION_DEG if example_direction_deg is None else float(example_direction_deg)
    n_pop = DEFAULT_POPULATION if population is None else check_number(population, "population", low=0, integer=True)
    pats, proto = [], []

    def add(style: str, d: float, e: float, m: float, is_proto: bool) -> None:
        p = _view_pattern(style, d, e, m)
        params = {"direction_deg": d, "azimuth_deg": d, "elevation_deg": e}
        if style == "march":
            params["march_degree"] = m
        pats.append(p.replace(params=params))
        proto.append(is_proto)

    for style in STYLES:
        for m in (DEFAULT_MARCH_PROTOTYPES if style == "march" else (0.0,)):
            for d, e in DEFAULT_PROTOTYPE_VIEWS:
                add(style, d, e, m, True)
    rng = np.random.default_rng(DEFAULT_SEED)
    for style in STYLES:
        for k in range(n_pop):
            d, e = (float(v) for v in rng.uniform([-dmax, -25.0], [dmax, 25.0]))
            m = float(rng.uniform(0.25, 1.0)) if style == "march" else 0.0
            p = _view_pattern(style, d, e, m, DEFAULT_SEED + k)
            params = {"direction_deg": d, "azimuth_deg": d, "elevation_deg": e, **({"march_degree": m} if style == "march" else {})}
            pats.append(p.replace(params=params))
            proto.append(False)
    dirs = np.linspace(-dmax, dmax, DEFAULT_GRID[0])
    elevs = np.linspace(-25.0, 25.0, DEFAULT_GRID[1])
    for style in STYLES:
        for m in (DEFAULT_MARCH_EXAMPLES if style == "march" else (0.0,)):
            for d in dirs:
                for e in elevs:
                    add(style, float(d), float(e), m, False)
    return pats, np.array(proto)


CACHE_ENV: str = "VISION_MOTION_CACHE_DIR"
"""Environment variable naming the cache folder; ``off`` (or empty) disables the disk cache."""

_MODEL_SOURCES: tuple[str, ...] = ("walker", "camera", "containers", "markers", "correspondence", "weights", "recognition", "model")
"""Modules whose code shapes the built-in model: their source is part of the cache key."""


def default_model_cache_dir() -> Path | None:
    """Folder of the built-in model's disk cache, or None when disabled.

    ``$VISION_MOTION_CACHE_DIR`` if set (``off`` disables), else
    ``$XDG_CACHE_HOME/vision_motion`` or ``~/.cache/vision_motion``. The entry
    is named by the package version and a hash of the source of every module
    that shapes the model, so a code change never loads a stale model.
    """
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "vision_motion"


def _default_model_key() -> str:
    import importlib

    h = hashlib.sha1(__version__.encode())
    for name in _MODEL_SOURCES:
        mod = importlib.import_module(f"vision_motion.{name}")
        h.update(Path(mod.__file__).read_bytes())
    return f"default-model-{__version__}-{h.hexdigest()[:16]}"


def _cached_default_model(folder: Path) -> MorphableModel | None:
    if not (folder / JSON_NAME).is_file():
        return None
    try:
        return load_model(folder)
    except InputError as exc:
        log.warning("ignoring a damaged cached model in %s (%s); rebuilding it", folder, exc)
        return None


@functools.lru_cache(maxsize=1)
def default_model() -> MorphableModel:
    """The built-in model, built deterministically from the synthetic walker on first use.

    It recognises ``walk``, ``run``, ``limp`` and ``march`` and estimates
    ``direction_deg`` (-45..45, + = toward the camera) and ``elevation_deg``
    (-25..25) for every style and ``march_degree`` (0..1) for marching. A
    hip-centred, scale-normalised pattern cannot tell the walker's heading from
    the camera's side rotation, so ``azimuth_deg`` reports the same side
    rotation: read ``direction_deg`` for a walker heading obliquely past a fixed
    camera, ``azimuth_deg`` for a walker crossing the view of a rotated camera.
    Its walk, run and march estimates average the input with its mirror image
    (:data:`DEFAULT_MIRROR_STYLES`).
    Cached per process and on disk (see :func:`default_model_cache_dir`), so
    a command after the first one loads it in well under a second instead of
    building it.
    """
    cache = default_model_cache_dir()
    folder = None if cache is None else cache / _default_model_key()
    if folder is not None:
        model = _cached_default_model(folder)
        if model is not None:
            return model
    pats, proto = default_training_set()
    model = MorphableModel(mirror_styles=DEFAULT_MIRROR_STYLES).fit(pats, prototypes=proto)
    if folder is not None:
        try:
            folder.parent.mkdir(parents=True, exist_ok=True)
            model.save(folder)
        except OSError as exc:  # a read-only home must not stop recognition
            log.warning("could not cache the built-in model in %s: %s", folder, exc)
    return model
