"""scikit-learn estimators on flattened motion patterns.

``X`` has one row per pattern. Two input modes (``input=``):

- ``"pattern"`` -- rows are flattened patterns, ``N_STEPS * N_MARKERS * 2``
  values (``pattern.points.reshape(-1)``). Prototypes are corresponded to their
  centroid reference (spatio-temporal correspondence, eq. 2-3) and the weights
  are fitted to the correspondence fields, exactly as in
  :class:`vision_motion.MorphableModel`.
- ``"features"`` -- rows are generic feature vectors of any length: the
  "reference" is the mean of the prototypes and the "fields" are the
  differences to it (a linear combination of prototypes without temporal
  shifts). This mode lets the estimators work on any numeric table and is what
  scikit-learn's generic estimator checks exercise.
- ``"auto"`` (default) -- ``"pattern"`` when a row has exactly
  ``N_STEPS * N_MARKERS * 2`` values, else ``"features"``.

:class:`MorphableClassifier` estimates MSRM weights (eq. 9) over prototypes
chosen from the training set (up to ``max_prototypes`` per class, farthest-point
sampling from the sample nearest to the class mean) and predicts with the
discrimination functions of eq. 10: ``predict_proba`` returns ``D_k``,
``predict`` the class with the largest ``D_k`` (use
:meth:`vision_motion.MorphableModel.classify` for the paper's rejection at
``D_k <= 0.5``). :class:`MorphableRegressor` fits least-squares weights (eq. 8,
``sum(c) = 1``) over up to ``max_prototypes`` prototypes spread over the target
range and maps them to the target with an RBF network, as the paper's parameter
networks.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, RegressorMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from .containers import N_STEPS
from .markers import N_MARKERS
from .model import DEFAULT_SIGMA, field_rows, msrm_prototype_penalty, resolve_correspondence, style_ls_operator
from .recognition import RBFNetwork, discrimination
from .weights import DEFAULT_LAMBDA_A, MSRMSolver

PATTERN_FEATURES: int = N_STEPS * N_MARKERS * 2
"""Length of a flattened pattern (a row of ``X`` in ``"pattern"`` mode)."""

INPUT_MODES = ("auto", "pattern", "features")


def _farthest_points(X: np.ndarray, k: int) -> np.ndarray:
    """Deterministic farthest-point sample of ``k`` rows of X, starting nearest to the mean."""
    if len(X) <= k:
        return np.arange(len(X))
    d_mean = ((X - X.mean(0)) ** 2).sum(1)
    chosen = [int(np.argmin(d_mean))]
    d = ((X - X[chosen[0]]) ** 2).sum(1)
    while len(chosen) < k:
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, ((X - X[i]) ** 2).sum(1))
    return np.sort(np.array(chosen))


def _even_ranks(y: np.ndarray, k: int) -> np.ndarray:
    """Indices of up to ``k`` samples evenly spread over the sorted targets."""
    order = np.argsort(y, kind="stable")
    if len(y) <= k:
        return np.sort(order)
    pick = np.unique(np.round(np.linspace(0, len(y) - 1, k)).astype(int))
    return np.sort(order[pick])


class _MorphableBase(BaseEstimator):
    """Feature extraction shared by the estimators (correspondence fields or differences)."""

    def _mode(self, n_features: int) -> str:
        if self.input not in INPUT_MODES:
            raise ValueError(f"input: expected one of {INPUT_MODES}, got {self.input!r}.")
        if self.input == "auto":
            return "pattern" if n_features == PATTERN_FEATURES else "features"
        if self.input == "pattern" and n_features != PATTERN_FEATURES:
            raise ValueError(f"X: expected {PATTERN_FEATURES} columns (flattened ({N_STEPS}, {N_MARKERS}, 2) patterns) "
                             f"in input='pattern' mode, got {n_features}. Use input='features' for other data.")
        return self.input

    def _fit_reference(self, X: np.ndarray, proto: np.ndarray) -> None:
        self.mode_ = self._mode(X.shape[1])
        if self.mode_ == "pattern":
            from .correspondence import centroid_reference

            self.lam_, self.upsample_ = resolve_correspondence(self.lam, None)
            ref, _ = centroid_reference(X[proto].reshape(-1, N_STEPS, N_MARKERS, 2), self.lam_, upsample=self.upsample_)
            self.reference_ = np.array(ref.points)
        else:
            self.reference_ = X[proto].mean(0)

    def _feat(self, X: np.ndarray) -> np.ndarray:
        if self.mode_ == "pattern":
            from .correspondence import correspond_batch

            cb = correspond_batch(self.reference_, X.reshape(-1, N_STEPS, N_MARKERS, 2), self.lam_, upsample=self.upsample_)
            return field_rows(cb.tau, cb.xi, self.lambda_a)
        return X - self.reference_


class MorphableClassifier(ClassifierMixin, _MorphableBase):
    """Locomotion style from MSRM weights and discrimination functions (paper eq. 9-10).

    Parameters
    ----------
    input : {"auto", "pattern", "features"}
        How rows of X are read (see the module docstring).
    max_prototypes : int
        Prototypes per class taken from the training set.
    sigma : float
        Width of the discrimination functions (eq. 10).
    incompat : float
        MSRM penalty on mixing classes, relative to the mean diagonal of the
        prototypes' Gram matrix.
    lam, lambda_a : float
        Correspondence and weight trade-offs (pattern mode).

    Attributes
    ----------
    classes_ : ndarray
    prototype_index_ : ndarray of int
        Rows of the training X used as prototypes.
    mode_ : str
    n_features_in_ : int
    """

    def __init__(self, *, input: str = "auto", max_prototypes: int = 10, sigma: float = DEFAULT_SIGMA, incompat: float = 0.1,
                 lam: float | None = None, lambda_a: float = DEFAULT_LAMBDA_A) -> None:
        self.input = input
        self.max_prototypes = max_prototypes
        self.sigma = sigma
        self.incompat = incompat
        self.lam = lam
        self.lambda_a = lambda_a

    def fit(self, X: Any, y: Any) -> MorphableClassifier:
        """Choose prototypes, compute their fields and weights; returns self."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        self.classes_, y_enc = np.unique(y, return_inverse=True)
        if int(self.max_prototypes) < 1:
            raise ValueError(f"max_prototypes: expected a positive integer, got {self.max_prototypes!r}.")
        proto = np.concatenate([np.flatnonzero(y_enc == k)[_farthest_points(X[y_enc == k], int(self.max_prototypes))]
                                for k in range(len(self.classes_))])
        self.prototype_index_ = proto
        self.prototype_labels_ = y_enc[proto]
        self._fit_reference(X, proto)
        F = self._feat(X[proto]).T
        P = len(proto)
        self.W_ = msrm_prototype_penalty(F.T @ F, [str(k) for k in self.prototype_labels_], np.zeros((P, 1)), float(self.incompat),
                                         floor=1e-12)
        self.solver_ = MSRMSolver.from_design(F, self.W_)
        self.prototype_weights_ = self.solver_.solve_features(F.T)
        return self

    def predict_proba(self, X: Any) -> np.ndarray:
        """Discrimination functions D_k, shape (n, n_classes); rows sum to 1."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        if len(self.classes_) == 1:
            return np.ones((len(X), 1))
        C = self.solver_.solve_features(self._feat(X))
        classes = [str(k) for k in range(len(self.classes_))]
        D, _ = discrimination(C, self.prototype_weights_, [str(k) for k in self.prototype_labels_], self.sigma, classes)
        return np.atleast_2d(D)

    def predict(self, X: Any) -> np.ndarray:
        """Class with the largest D_k."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]


class MorphableRegressor(RegressorMixin, _MorphableBase):
    """A continuous parameter from least-squares weights and an RBF network (paper section 5.4).

    Parameters
    ----------
    input : {"auto", "pattern", "features"}
    max_prototypes : int
        Prototypes taken from the training set, spread evenly over the target's range.
    kernel, smoothing, epsilon : str, float, float
        The RBF network (:class:`vision_motion.recognition.RBFNetwork`).
    lam, lambda_a : float
        Correspondence and weight trade-offs (pattern mode).
    """

    def __init__(self, *, input: str = "auto", max_prototypes: int = 15, kernel: str = "thin_plate_spline",
                 smoothing: float = 1e-3, epsilon: float = 1.0, lam: float | None = None,
                 lambda_a: float = DEFAULT_LAMBDA_A) -> None:
        self.input = input
        self.max_prototypes = max_prototypes
        self.kernel = kernel
        self.smoothing = smoothing
        self.epsilon = epsilon
        self.lam = lam
        self.lambda_a = lambda_a

    def fit(self, X: Any, y: Any) -> MorphableRegressor:
        """Choose prototypes, fit the weight operator and the RBF network; returns self."""
        X, y = validate_data(self, X, y, dtype=np.float64, y_numeric=True)
        if len(X) < 2:
            raise ValueError(f"MorphableRegressor needs at least 2 samples, got n_samples={len(X)}.")
        if int(self.max_prototypes) < 2:
            raise ValueError(f"max_prototypes: expected an integer >= 2, got {self.max_prototypes!r}.")
        proto = _even_ranks(y, int(self.max_prototypes))
        self.prototype_index_ = proto
        self._fit_reference(X, proto)
        self.ls_matrix_, self.ls_offset_ = style_ls_operator(self._feat(X[proto]).T)
        Cw = self._weights(X)
        try:
            self.network_ = RBFNetwork(kernel=self.kernel, smoothing=self.smoothing, epsilon=self.epsilon).fit(Cw, y)
        except ValueError:
            self.network_ = RBFNetwork(kernel="gaussian", smoothing=max(self.smoothing, 1e-9), epsilon=self.epsilon, degree=-1).fit(Cw, y)
        return self

    def _weights(self, X: np.ndarray) -> np.ndarray:
        return self._feat(X) @ self.ls_matrix_.T + self.ls_offset_

    def predict(self, X: Any) -> np.ndarray:
        """Estimated parameter, shape (n,)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return np.atleast_1d(self.network_.predict(self._weights(X)))
