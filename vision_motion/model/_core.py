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
(the stable keys ``label``, ``scores``, ``weights`` and the estimated
parameters; beside them its confidence: ``probability`` and
``probabilities`` calibrated on held-out patterns by :meth:`MorphableModel.calibrate`,
``fit_residual``, ``correspondence_cost`` and ``fit_quality`` (above 1:
outside the model's span), ``warnings``, a 90 % ``<parameter>_interval``
per estimate, and ``limp_probability`` and ``asymmetry`` of the model's optional
``limp_detector_``, which also decides walk or limp); ``classify`` and ``estimate`` return parts of it as dicts. The networks'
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
from ..markers import N_MARKERS
from ..recognition import DEFAULT_THRESHOLD, UNKNOWN, RBFNetwork, decide, discrimination, mix_estimates
from ..weights import DEFAULT_LAMBDA_A, MSRMSolver, fit_weights_ls, prototype_matrix
from ._cadence import (DEFAULT_CADENCE_CAP, DEFAULT_CADENCE_SD_FLOOR, DEFAULT_CADENCE_WEIGHT, cadence_log_likelihood, check_periods,
                       combine_cadence, fit_cadence, pattern_periods)
from ._confidence import MARCH_STYLE, limp_adjust, span_residuals, trained_ranges
from ._params import ParamsMixin
from ._pieces import (ANALYSIS_PARAMS, DEFAULT_SIGMA, MIRROR_SIGNS, PARAM_NAMES, VIEW_PARAMS, _as_points, _default_names,
                      _fit_network, _one_pattern, check_analysis_params, field_rows, mirror_body, msrm_prototype_penalty,
                      resolve_correspondence, resolve_params, style_ls_operator)
from ._result import ESTIMATED_PARAMS, AnalysisResult

__all__ = ["ANALYSIS_PARAMS", "DEFAULT_SIGMA", "MIRROR_SIGNS", "PARAM_NAMES", "VIEW_PARAMS", "MorphableModel", "check_analysis_params",
           "field_rows", "mirror_body", "msrm_prototype_penalty", "resolve_correspondence", "resolve_params", "style_ls_operator"]

log = get_logger(__name__)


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
    cadence_cap : float or None
        Largest log-likelihood ratio (nats) the weighted prior may put between
        two classes (:data:`DEFAULT_CADENCE_CAP`; None = uncapped), so a period
        never overturns a shape decision with log-odds above the cap, and a
        label it overturns has log-odds at most the cap minus the shape's.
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
    reference_mask_ : ndarray of bool, shape (P,)
        The prototypes of the centroid reference (``reference_prototypes`` of :meth:`fit`); the others widen
        their classes only (the parameter networks read the weights of these).
    style_ls_ : dict of str to (ndarray, ndarray, ndarray)
        Per style: indices of its prototypes in :attr:`reference_mask_`, ``M`` and ``v`` of :func:`style_ls_operator`.
    networks_ : dict of str to dict of str to RBFNetwork
        ``{style: {parameter: network}}``.
    cadence_ : dict of str to (float, float) or None
        ``{class: (mu, sd)}`` of ``log(period_s)`` (refitted by :meth:`calibrate`).
    span_thresholds_ : dict of str to float
        The 99th percentiles of the training patterns' ``fit_residual`` and
        ``correspondence_cost`` (``fit_quality`` 1, see :mod:`vision_motion.model._confidence`); the
        calibration (``calibration_["span_thresholds"]``) raises them to the calibration patterns' where those are larger.
    interval_halfwidths_ : dict of str to dict of str to float
        ``{style: {parameter: h}}``: the 90 % quantile of the networks'
        leave-one-subject-out residuals over the training examples (``groups`` of :meth:`fit`).
    trained_ranges_ : dict of str to dict of str to list of float
        ``{style: {parameter: [lo, hi]}}`` of the networks' training values; a
        march whose march-degree interval lies below the march's ``lo`` is a
        walk (:func:`~vision_motion.model.march_adjust`).
    limp_detector_ : LimpDetector or None
        Optional (set it after :meth:`fit`; absent = None): a fitted
        :class:`vision_motion.symmetry.LimpDetector` whose probability of a limp
        every result reports (``limp_probability``) and, with its ``bands_``,
        turns a walk into a limp or lowers the probability of a doubtful walk
        or limp (:func:`~vision_motion.model.limp_adjust`). The built-in model's
        is :func:`vision_motion.symmetry.default_limp_detector`.
    calibration_ : dict or None
        The Platt coefficients of the class probability and the interval
        scales fitted by :meth:`calibrate` (None: uncalibrated, ``probability`` None).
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
                 mirror_styles: Sequence[str] = (), cadence_cap: float | None = DEFAULT_CADENCE_CAP) -> None:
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
        self.cadence_cap = cadence_cap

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
            prototypes: Any = None, names: Sequence[str] | None = None, progress: bool = False, groups: Sequence[Any] | None = None,
            reference_prototypes: Any = None) -> MorphableModel:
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
        groups : sequence, optional
            The subject of each pattern (default: each its own): the networks'
            held-out residuals (``interval_halfwidths_``) leave out one group
            without a prototype at a time.
        reference_prototypes : array_like of int or bool, optional
            Which prototypes make the centroid reference (default: all): extra
            prototypes that widen a class can be added without moving the
            reference the others are expressed against; the parameter networks
            read the weights of these prototypes only.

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
        ref_mask = mask if reference_prototypes is None else self._mask(reference_prototypes, n, "reference_prototypes", 1)
        if (ref_mask & ~mask).any():
            raise fail("reference_prototypes", "a subset of the prototypes", f"{int((ref_mask & ~mask).sum())} patterns that are not prototypes",
                       "Pick the reference among the prototypes.")
        reference, pb = centroid_reference(X[ref_mask], hp["lam"], upsample=hp["upsample"])
        if not ref_mask[mask].all():
            pb = correspond_batch(reference, X[proto_idx], hp["lam"], upsample=hp["upsample"])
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
        self.reference_mask_ = ref_mask[proto_idx]
        F = self._design()
        gram = F.T @ F
        views = np.array([[p.get(k, 0.0) for k in VIEW_PARAMS] for p in pparams], float)
        self.W_ = msrm_prototype_penalty(gram, plabels, views, hp["incompat"], same_view=hp["same_view"],
                                         view_scale_deg=hp["view_scale_deg"])
        self._build_operators(hp["solver"])
        self.proto_weights_ = self.solver_.solve(self.proto_tau_, self.proto_xi_)
        self.networks_ = self._train_networks(tau, xi, labels, params, hp)
        self.trained_ranges_ = trained_ranges(self.networks_)
        self.cadence_ = fit_cadence(labels, pattern_periods(pats, n), self.classes_, hp["cadence_sd_floor"]) if hp["cadence_prior"] else None
        groups = list(range(n)) if groups is None else list(groups)
        if len(groups) != n:
            raise fail("groups", f"{n} groups (one per pattern)", len(groups))
        from ._calibrate import loso_residuals, span_of_training
        from ._confidence import loso_halfwidths

        cost = np.zeros(n)
        cost[proto_idx] = pb.cost
        if len(others):
            cost[others] = ob.cost
        self.span_thresholds_ = span_of_training(self, field_rows(tau, xi, self.lambda_a_), cost, mask)
        self.interval_halfwidths_ = loso_halfwidths(loso_residuals(self, X, tau, xi, labels, params, groups, mask, hp))
        self.calibration_ = None
        self._cache = None
        return self

    def calibrate(self, patterns: Any, labels: Sequence[str] | None = None, params: Sequence[Mapping[str, float]] | None = None, *,
                  periods: Any = None, refit_cadence: bool = True) -> MorphableModel:
        """Fit the confidence on held-out patterns: the class probability, the interval scales and (optionally) the cadence prior.

        Parameters
        ----------
        patterns : list of Pattern or ndarray, shape (n, N_STEPS, N_MARKERS, 2)
            Patterns the model was not fitted on, with their true style
            (``labels``, default ``pattern.label``) and, where known, true
            parameters (``params``, default ``pattern.params``).
        periods : array_like, shape (n,), optional
            Gait periods (s), default the patterns' ``period_s``.
        refit_cadence : bool
            Refit the cadence prior of every style with periods here on these
            patterns (the real variation of cadence), before the calibration.

        Returns
        -------
        self
        """
        from ._calibrate import calibrate

        self._check_fitted()
        pats = [patterns] if isinstance(patterns, Pattern) else list(patterns) if isinstance(patterns, (list, tuple)) else None
        X = _as_points(patterns)
        labels = self._labels(pats, labels, len(X))
        params = self._params(pats, params, len(X))
        per = pattern_periods(pats, len(X)) if periods is None else check_periods(periods, len(X))
        self.calibration_ = calibrate(self, pats, X, labels, params, per, bool(refit_cadence))
        self._cache = None
        return self

    def span_residuals(self, f: Any) -> np.ndarray:
        """``fit_residual`` (B,) of feature rows (:func:`field_rows`): the eq. 8 fit by all prototypes (:mod:`._confidence`)."""
        F, M, v, scale = self.span_ls_
        return span_residuals(np.atleast_2d(np.asarray(f, float)), F, M, v, scale)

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
        return combine_cadence(D, periods, getattr(self, "cadence_", None), classes, self._analysis_params()[2], self._cadence_cap())

    def _cadence_cap(self) -> float | None:
        cap = getattr(self, "cadence_cap", DEFAULT_CADENCE_CAP)
        return None if cap is None else check_number(cap, "cadence_cap", low=0.0)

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
    def _mask(prototypes: Any, n: int, param: str = "prototypes", least: int = 2) -> np.ndarray:
        arr = np.asarray(prototypes)
        if arr.dtype == bool:
            mask = check_array(arr, param, (n,), dtype=bool)
        else:
            idx = check_array(arr, param, (None,), dtype=np.int64)
            if len(idx) and (idx.min() < 0 or idx.max() >= n):
                raise fail(param, f"indices in [0, {n - 1}]", f"{idx.min()}..{idx.max()}")
            mask = np.zeros(n, bool)
            mask[idx] = True
        if mask.sum() < least:
            raise fail(param, f"at least {least} prototype{'s' if least > 1 else ''}", int(mask.sum()))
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
            idx = np.flatnonzero((labels == k) & self.reference_mask_)
            self.style_ls_[k] = (idx, *style_ls_operator(F[:, idx]))
        self.span_ls_ = (F, *style_ls_operator(F), max(float(np.sqrt(np.mean(np.sum(F**2, axis=0)))), 1e-12))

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
        from ._calibrate import symmetry_flags

        pats = [patterns] if isinstance(patterns, Pattern) else list(patterns) if isinstance(patterns, (list, tuple)) else None
        points = _as_points(patterns)
        per = pattern_periods(pats, len(points)) if per is None else check_periods(per, len(points))
        r = self._analyse_arrays(points, per, symmetry_flags(pats, len(points)))
        conf, out = r["confidence"], []
        for i in range(len(points)):
            P = conf["P"]
            q = float(conf["quality"][i])
            j = r["classes"].index(r["labels"][i]) if r["labels"][i] in r["classes"] else None
            extra = {"probability": None if P is None else float(P[i].max() if j is None else P[i, j]),
                     "limp_probability": r["limp"][i][0], "asymmetry": r["limp"][i][1],
                     "probabilities": None if P is None else {k: float(P[i, j]) for j, k in enumerate(r["classes"])},
                     "fit_residual": float(conf["residual"][i]), "correspondence_cost": float(r["cost"][i]),
                     "fit_quality": q if np.isfinite(q) else None, "warnings": conf["warnings"][i], **r["intervals"][i]}
            out.append(AnalysisResult(label=r["labels"][i], scores=r["scores"][i], weights={n: float(c) for n, c in zip(self.names_, r["C"][i])},
                                      **r["estimates"][i], **extra))
        return out

    def _analyse_arrays(self, points: np.ndarray, per: np.ndarray, records: list) -> dict[str, Any]:
        """Everything of :meth:`analyse_batch` as arrays and lists (also what :meth:`calibrate` fits on)."""
        from ..correspondence import correspond_batch
        from ._calibrate import confidence_rows, intervals, march_decisions

        sigma, threshold, weight, mirror_styles = self._analysis_params()
        cb = correspond_batch(self.reference_, points, self.lam_, upsample=self.upsample_)
        C = self.solver_.solve(cb.tau, cb.xi)
        D, classes = discrimination(C, self.proto_weights_, self.labels_, sigma, self.classes_)
        cadence = getattr(self, "cadence_", None)
        D = combine_cadence(np.asarray(D, float), per, cadence, classes, weight, self._cadence_cap())
        labels = decide(D, classes, threshold)
        f = field_rows(cb.tau, cb.xi, self.lambda_a_)
        mirror = [k for k in mirror_styles if k in self.networks_]
        fm = None
        if mirror:
            cm = correspond_batch(self.reference_, mirror_body(points), self.lam_, upsample=self.upsample_)
            fm = field_rows(cm.tau, cm.xi, self.lambda_a_)
        conf = confidence_rows(self, D, f, np.asarray(cb.cost, float), cadence_log_likelihood(cadence, per, classes, weight), classes, records)
        scores = [{k: float(D[i, j]) for j, k in enumerate(classes)} for i in range(len(C))]
        est = [self._estimate(f[i], scores[i], None if fm is None else fm[i], threshold, mirror_styles) for i in range(len(C))]
        walks = march_decisions(self, labels, conf, classes, est)  # a march below its trained degrees is a walk, before the limp decision
        limp = self._limp_decisions(points, records, labels, conf, classes)
        ivs = [intervals(self, est[i], MARCH_STYLE if i in walks else labels[i], float(conf["quality"][i])) for i in range(len(C))]
        return {"C": C, "D": D, "classes": classes, "labels": labels, "scores": scores, "estimates": est, "intervals": ivs,
                "confidence": conf, "cost": np.asarray(cb.cost, float), "limp": limp}

    def _limp_decisions(self, points: np.ndarray, records: list, labels: list[str], conf: dict[str, Any],
                        classes: list[str]) -> list[tuple[float | None, dict[str, float | None] | None]]:
        """``(limp_probability, asymmetry cues)`` per row from ``limp_detector_`` (None without one); changes ``labels``, ``conf["P"]``
        and ``conf["warnings"]`` in place by :func:`~vision_motion.model.limp_adjust` (when the detector has its bands)."""
        from ..symmetry import pattern_asymmetry

        det = getattr(self, "limp_detector_", None)
        if det is None:
            return [(None, None)] * len(points)
        cues = [pattern_asymmetry(points[i], rebuilt=(records[i] or {}).get("rebuilt") or ()) for i in range(len(points))]
        p = det.predict_proba(cues)
        bands = getattr(det, "bands_", None)
        for i in range(len(points)):
            if bands is None:
                continue
            P = None if conf["P"] is None else conf["P"][i]
            labels[i], P, why = limp_adjust(labels[i], P, classes, float(p[i]), bands)
            if P is not None:
                conf["P"][i] = P
            if why is not None:
                conf["warnings"][i] = (*conf["warnings"][i], why)
        return [(float(p[i]), {k: (float(v) if np.isfinite(v) else None) for k, v in c.items()}) for i, c in enumerate(cues)]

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
        from ._calibrate import symmetry_flags

        det = getattr(self, "limp_detector_", None)
        state = (self._analysis_params(), self._cadence_cap(), getattr(self, "cadence_", None), getattr(self, "calibration_", None),
                 symmetry_flags([pattern], 1), None if det is None else det.to_dict(), getattr(self, "trained_ranges_", None))
        key = hashlib.sha1(pts.tobytes() + period.tobytes() + repr(state).encode()).digest()
        cache = getattr(self, "_cache", None)
        if cache is not None and cache[0] == key:
            return cache[1]
        res = self.analyse_batch([pattern] if isinstance(pattern, Pattern) else pts[None], periods=period)[0]
        self._cache = (key, res)
        return res

    def classify(self, pattern: Any) -> dict[str, Any]:
        """Locomotion style of one pattern.

        Returns
        -------
        dict
            ``label`` (a style, or ``"unknown"`` when no ``D_k`` exceeds the
            threshold), ``scores`` ({class: D_k}, summing to 1), ``weights``
            ({prototype name: MSRM weight c}), and the label's confidence:
            ``probability``, ``probabilities``, ``fit_residual``,
            ``correspondence_cost``, ``fit_quality``, ``warnings``,
            ``limp_probability``, ``asymmetry`` (see :class:`AnalysisResult`).
        """
        return self.analyse(pattern).classification()

    def estimate(self, pattern: Any) -> dict[str, Any]:
        """Continuous parameters of one pattern.

        Returns
        -------
        dict
            ``label`` and ``direction_deg``, ``azimuth_deg``, ``elevation_deg``,
            ``march_degree`` (float, or None where the model has no network for
            it or the recognised style has none), each with its 90 %
            ``<name>_interval`` ``[lo, hi]``, and ``probability``, ``warnings``, ``limp_probability``.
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
        reference-most view (the prototypes of the reference, :attr:`reference_mask_`,
        whose view parameters are closest to zero; several of them share it equally).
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
                idx = [i for i, lab in enumerate(self.labels_) if lab == key and self.reference_mask_[i]]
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
