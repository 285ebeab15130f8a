"""Classification and continuous parameters from linear-combination weights (paper section 5.4).

- :func:`discrimination` -- the discrimination functions of eq. 10,
  ``D_k(c) = sum_{r in I_k} exp(-|c - c^r|^2 / 2 sigma^2) / sum_q exp(-|c - c^q|^2 / 2 sigma^2)``,
  where ``c^r`` are the weights estimated when prototype ``r`` itself is the
  input. ``sigma`` (dimensionless, like the weights) sets how sharp the
  decision is: with weights on the simplex, ``|c - c^r|`` lies in ``[0, sqrt 2]``;
  small sigma (0.1-0.3) makes ``D_k`` follow the nearest prototype, large sigma
  makes every ``D_k`` tend to the share of class ``k`` among the prototypes.
- :func:`decide` -- positive classification needs ``D_k > threshold`` (0.5),
  else the label is ``"unknown"``.
- :class:`RBFNetwork` -- a radial basis function network from weights to one
  parameter (the interpolant of scipy's :class:`~scipy.interpolate.RBFInterpolator`,
  solved and evaluated in numpy; thin-plate spline with a linear polynomial tail
  and a smoothing term by default), stored as its training data, hyper-parameters
  and coefficients so that it loads without a refit.
- :func:`mix_estimates` -- one network per style, mixed with the thresholded
  ``D_k`` as in the paper.
"""
from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._validation import check_array, check_choice, check_number, fail

UNKNOWN: str = "unknown"
"""Label returned when no class reaches the threshold."""

DEFAULT_THRESHOLD: float = 0.5
"""A positive classification needs ``D_k`` above this value (paper: 0.5)."""

RBF_KERNELS = ("thin_plate_spline", "gaussian", "multiquadric", "inverse_multiquadric", "cubic", "linear", "quintic")


def discrimination(weights: Any, proto_weights: Any, proto_labels: Sequence[str], sigma: float,
                   classes: Sequence[str] | None = None) -> tuple[np.ndarray, list[str]]:
    """Discrimination functions D_k of eq. 10.

    Parameters
    ----------
    weights : array_like, shape (P,) or (B, P)
        Weights ``c`` of the pattern(s).
    proto_weights : array_like, shape (P, P)
        Row ``r`` is ``c^r``, the weights estimated for prototype ``r`` as input.
    proto_labels : sequence of str, length P
        Class of each prototype (defines the index sets ``I_k``).
    sigma : float
        Width of the Gaussian, > 0, in weight units.
    classes : sequence of str, optional
        Order of the classes in the output (default: sorted unique labels).

    Returns
    -------
    D : ndarray, shape (K,) or (B, K)
        ``D_k`` per class; each row sums to 1.
    classes : list of str
    """
    C = np.asarray(weights, dtype=float)
    single = C.ndim == 1
    Cr = check_array(proto_weights, "proto_weights", (None, None))
    P = Cr.shape[1]
    C = check_array(C[None] if single else C, "weights", (None, P), fix=f"Pass one weight per prototype ({P}).")
    labels = np.asarray([str(s) for s in proto_labels])
    if len(labels) != len(Cr):
        raise fail("proto_labels", f"{len(Cr)} labels (one per row of proto_weights)", len(labels))
    sigma = check_number(sigma, "sigma", low=0.0, low_inclusive=False)
    classes = sorted(set(labels.tolist())) if classes is None else [str(k) for k in classes]
    logk = -((C[:, None, :] - Cr[None, :, :]) ** 2).sum(-1) / (2.0 * sigma**2)  # (B, R)
    logk -= logk.max(axis=1, keepdims=True)
    k = np.exp(logk)
    D = np.stack([k[:, labels == cls].sum(1) for cls in classes], axis=1) / k.sum(1, keepdims=True)
    return (D[0] if single else D), classes


def decide(scores: Any, classes: Sequence[str], threshold: float = DEFAULT_THRESHOLD) -> list[str] | str:
    """Labels from D_k: the class whose ``D_k > threshold``, else :data:`UNKNOWN`.

    Parameters
    ----------
    scores : array_like, shape (K,) or (B, K)
    classes : sequence of str, length K
    threshold : float in [0.5, 1)
        With ``threshold >= 0.5`` at most one class can pass.
    """
    threshold = check_number(threshold, "threshold", low=0.5, high=1.0, high_inclusive=False)
    D = np.asarray(scores, float)
    single = D.ndim == 1
    D = np.atleast_2d(D)
    best = D.argmax(1)
    out = [str(classes[b]) if D[i, b] > threshold else UNKNOWN for i, b in enumerate(best)]
    return out[0] if single else out


class RBFNetwork:
    """Radial basis function network from weight vectors to one continuous parameter.

    The interpolant of :class:`scipy.interpolate.RBFInterpolator` (same kernels,
    ``epsilon``, smoothing and polynomial tail, the same linear system), solved
    and evaluated in numpy: a fitted network is its training data, the
    projection onto their affine span, the polynomial domain's shift and scale
    and the kernel and polynomial coefficients, so that loading a saved one
    needs neither a refit nor scipy (``scripts/bench_startup.py``); scipy is
    the reference of ``tests/test_recognition.py``.

    Parameters
    ----------
    kernel : str, default "thin_plate_spline"
        One of :data:`RBF_KERNELS`.
    smoothing : float, default 1e-6
        Regularisation (0 interpolates exactly).
    epsilon : float, default 1.0
        Shape parameter (used by the scale-dependent kernels, e.g. gaussian).
    degree : int, default 1
        Degree of the polynomial tail (-1 for none).
    extrapolate : float, default 0.25
        Outputs are clipped to the training targets' range widened by this
        share of it on each side (an RBF network far outside its training
        inputs extrapolates wildly); ``inf`` disables the clipping.

    Attributes
    ----------
    X_, y_ : ndarray, shape (n, d) and (n,)
        The training data.
    mean_ : ndarray, shape (d,)
    basis_ : ndarray, shape (d, m)
        The network works on ``Z = (X - mean_) @ basis_``, the coordinates in the training inputs' affine span.
    shift_, scale_ : ndarray, shape (m,)
        The polynomial tail is evaluated at ``(Z - shift_) / scale_`` (the training ``Z`` mapped to [-1, 1]).
    coefficients_ : ndarray, shape (n + r,)
        The kernel coefficients (one per training example) then the ``r`` monomial coefficients.
    degree_used_ : int
        The tail's degree (-1 when there are too few examples for the configured one).
    """

    def __init__(self, *, kernel: str = "thin_plate_spline", smoothing: float = 1e-6, epsilon: float = 1.0, degree: int = 1,
                 extrapolate: float = 0.25) -> None:
        self.kernel = check_choice(kernel, "kernel", RBF_KERNELS)
        self.smoothing = check_number(smoothing, "smoothing", low=0.0)
        self.epsilon = check_number(epsilon, "epsilon", low=0.0, low_inclusive=False)
        self.degree = check_number(degree, "degree", low=-1, integer=True)
        self.extrapolate = float(extrapolate) if extrapolate == float("inf") else check_number(extrapolate, "extrapolate", low=0.0)
        self.X_: np.ndarray | None = None
        self.y_: np.ndarray | None = None
        self.coefficients_: np.ndarray | None = None

    def fit(self, X: Any, y: Any) -> RBFNetwork:
        """Train on inputs ``X (n, d)`` (weights) and targets ``y (n,)``; returns self."""
        X = check_array(X, "X", (None, None))
        y = check_array(y, "y", (len(X),))
        if len(X) < 2:
            raise fail("X", "at least 2 training examples", len(X), "Give the network more examples with known values.")
        # Work in the affine span of the training inputs: weights constrained to
        # sum(c) = 1 (or prototypes that never vary) would make the polynomial
        # tail singular. The projection follows from the data, so it rebuilds identically.
        mean = X.mean(0)
        _, s, vt = np.linalg.svd(X - mean, full_matrices=False)
        keep = s > 1e-9 * max(s[0], 1e-300) if len(s) else np.zeros(0, bool)
        basis = vt[keep].T
        Z = (X - mean) @ basis
        # The polynomial tail needs more examples than monomials (C(d + degree, degree)).
        degree = self.degree if self.degree < 0 or len(X) > math.comb(Z.shape[1] + self.degree, self.degree) else -1
        if degree < 1 and self.kernel in ("thin_plate_spline", "cubic", "linear", "quintic") and Z.shape[1] > 0:
            raise fail("X", f"more than {Z.shape[1] + 1} training examples for a {self.kernel} network",
                       f"{len(X)} examples", "Add examples or use kernel='gaussian'.")
        if -1 < degree < _MIN_DEGREE.get(self.kernel, -1):
            warnings.warn(f"degree {degree} is below the minimum {_MIN_DEGREE[self.kernel]} of the {self.kernel} kernel: "
                          "the network may not be uniquely solvable", UserWarning, stacklevel=2)
        # scipy.interpolate.RBFInterpolator's system: the polynomial domain mapped to [-1, 1], kernels on epsilon * Z.
        lo, hi = Z.min(0), Z.max(0)
        shift, scale = (hi + lo) / 2, (hi - lo) / 2
        scale = np.where(scale == 0.0, 1.0, scale)
        powers = _monomial_powers(Z.shape[1], degree)
        n, r = len(Z), len(powers)
        Zeps = Z * self.epsilon
        P = _polynomial_matrix((Z - shift) / scale, powers)
        lhs = np.zeros((n + r, n + r))
        lhs[:n, :n] = _kernel(self.kernel, _distances(Zeps, Zeps))
        lhs[:n, n:], lhs[n:, :n] = P, P.T
        lhs[np.arange(n), np.arange(n)] += self.smoothing
        try:
            coef = np.linalg.solve(lhs, np.concatenate([y, np.zeros(r)]))
        except np.linalg.LinAlgError as exc:
            raise fail("X", "training inputs that determine the RBF network", f"a singular system ({exc})",
                       "Add distinct examples or raise the smoothing.") from exc
        self._set_state(X, y, mean, basis, shift, scale, coef, degree)
        return self

    def _set_state(self, X: np.ndarray, y: np.ndarray, mean: np.ndarray, basis: np.ndarray, shift: np.ndarray,
                   scale: np.ndarray, coef: np.ndarray, degree: int) -> None:
        # C-contiguous like the arrays check_array returns on loading, so a loaded network computes exactly as the fitted one
        X, y, mean, basis, shift, scale, coef = (np.ascontiguousarray(a, dtype=float) for a in (X, y, mean, basis, shift, scale, coef))
        self.X_, self.y_, self.mean_, self.basis_ = X, y, mean, basis
        self.shift_, self.scale_, self.coefficients_, self.degree_used_ = shift, scale, coef, int(degree)
        self._centres = (X - mean) @ basis * self.epsilon
        self._powers = _monomial_powers(basis.shape[1], degree)

    def predict(self, X: Any) -> np.ndarray:
        """Parameter values for inputs ``X (n, d)`` or one input ``(d,)``."""
        if self.coefficients_ is None:
            raise fail("RBFNetwork", "a fitted network", "an unfitted one", "Call fit() first.")
        X = np.asarray(X, float)
        single = X.ndim == 1
        X = check_array(X[None] if single else X, "X", (None, self.X_.shape[1]))
        Z = (X - self.mean_) @ self.basis_
        K = _kernel(self.kernel, _distances(Z * self.epsilon, self._centres))
        out = np.hstack([K, _polynomial_matrix((Z - self.shift_) / self.scale_, self._powers)]) @ self.coefficients_
        if np.isfinite(self.extrapolate):
            lo, hi = float(self.y_.min()), float(self.y_.max())
            pad = self.extrapolate * (hi - lo)
            out = np.clip(out, lo - pad, hi + pad)
        return out[0] if single else out

    def to_arrays(self) -> dict[str, Any]:
        """Training data, hyper-parameters and the fitted coefficients as arrays / scalars (for JSON + NPZ)."""
        return {"X": self.X_, "y": self.y_, "kernel": self.kernel, "smoothing": self.smoothing,
                "epsilon": self.epsilon, "degree": self.degree, "extrapolate": None if not np.isfinite(self.extrapolate) else self.extrapolate,
                "degree_used": self.degree_used_, **{name: getattr(self, f"{name}_") for name in FITTED_ARRAYS}}

    @classmethod
    def from_arrays(cls, data: Mapping[str, Any]) -> RBFNetwork:
        """Rebuild a network written by :meth:`to_arrays` (identical predictions).

        With the fitted arrays (:data:`FITTED_ARRAYS` and ``degree_used``) the
        network is restored as it was, without solving anything; without them
        (written before they were saved) it is fitted again on ``X`` and ``y``.

        Raises
        ------
        InputError
            If the fitted arrays do not match each other or the training data.
        """
        net = cls(kernel=str(data["kernel"]), smoothing=float(data["smoothing"]), epsilon=float(data["epsilon"]),
                  degree=int(data["degree"]),
                  extrapolate=float("inf") if data.get("extrapolate", 0.25) is None else float(data.get("extrapolate", 0.25)))
        if any(data.get(name) is None for name in (*FITTED_ARRAYS, "degree_used")):
            return net.fit(data["X"], data["y"])
        X = check_array(data["X"], "X", (None, None))
        y = check_array(data["y"], "y", (len(X),))
        basis = check_array(data["basis"], "basis", (X.shape[1], None))
        m = basis.shape[1]
        degree = check_number(data["degree_used"], "degree_used", low=-1, high=net.degree, integer=True)
        n_coef = len(X) + len(_monomial_powers(m, degree))
        net._set_state(X, y, check_array(data["mean"], "mean", (X.shape[1],)), basis, check_array(data["shift"], "shift", (m,)),
                       check_array(data["scale"], "scale", (m,)), check_array(data["coefficients"], "coefficients", (n_coef,)), degree)
        return net


FITTED_ARRAYS: tuple[str, ...] = ("mean", "basis", "shift", "scale", "coefficients")
"""The arrays of a fitted :class:`RBFNetwork` beside its training data (the keys of :meth:`RBFNetwork.to_arrays`)."""

_MIN_DEGREE = {"multiquadric": 0, "linear": 0, "thin_plate_spline": 1, "cubic": 1, "quintic": 2}
"""The lowest polynomial degree (other than -1) for which each kernel's system is well posed (as scipy's RBFInterpolator)."""


def _monomial_powers(ndim: int, degree: int) -> np.ndarray:
    """Exponents of the monomials of degree <= ``degree`` in ``ndim`` variables, shape (r, ndim), in scipy's order."""
    rows = []
    for deg in range(degree + 1):
        for mono in itertools.combinations_with_replacement(range(ndim), deg):
            row = [0] * ndim
            for var in mono:
                row[var] += 1
            rows.append(row)
    return np.array(rows, dtype=np.int64).reshape(len(rows), ndim)


def _polynomial_matrix(Zhat: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """The monomials at the points, shape (n, r)."""
    return np.prod(Zhat[:, None, :] ** powers[None], axis=-1)


def _distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Euclidean distances between the rows of ``A (n, m)`` and ``B (k, m)``, shape (n, k)."""
    return np.sqrt(((A[:, None, :] - B[None, :, :]) ** 2).sum(-1))


def _kernel(name: str, r: np.ndarray) -> np.ndarray:
    """The radial function ``name`` of :data:`RBF_KERNELS` at the distances ``r`` (as scipy's RBFInterpolator defines it)."""
    if name == "thin_plate_spline":
        out = np.zeros_like(r)
        nz = r > 0
        out[nz] = r[nz] ** 2 * np.log(r[nz])
        return out
    if name == "gaussian":
        return np.exp(-(r**2))
    if name == "multiquadric":
        return -np.sqrt(r**2 + 1)
    if name == "inverse_multiquadric":
        return 1.0 / np.sqrt(r**2 + 1)
    if name == "cubic":
        return r**3
    if name == "linear":
        return -r
    return -(r**5)  # quintic


def mix_estimates(estimates: Mapping[str, float], scores: Mapping[str, float], threshold: float = DEFAULT_THRESHOLD) -> float | None:
    """Mix per-style network outputs with the thresholded discrimination functions.

    ``value = sum_k g_k e_k / sum_k g_k`` over the styles ``k`` that have a
    network (``estimates``), with ``g_k = D_k`` if ``D_k > threshold`` else 0 --
    so the estimate is the one of the recognised style. When no style with a
    network passes the threshold but the winning style passes it, the
    parameter does not apply (None); when no style passes at all, the raw
    ``D_k`` mix the available networks.

    Returns
    -------
    float or None
    """
    if not estimates:
        return None
    keys = list(estimates)
    g = np.array([scores.get(k, 0.0) for k in keys], float)
    gated = np.where(g > threshold, g, 0.0)
    if gated.sum() > 0:
        w = gated
    elif max(scores.values(), default=0.0) > threshold or g.sum() <= 0:
        return None
    else:
        w = g
    return float(np.dot(w, [estimates[k] for k in keys]) / w.sum())
