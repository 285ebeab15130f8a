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
  parameter (scipy's :class:`~scipy.interpolate.RBFInterpolator`; thin-plate
  spline with a linear polynomial tail and a smoothing term by default), stored
  as its training data and hyper-parameters so that it rebuilds identically.
- :func:`mix_estimates` -- one network per style, mixed with the thresholded
  ``D_k`` as in the paper.
"""
from __future__ import annotations

import math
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

    A wrapper of :class:`scipy.interpolate.RBFInterpolator` that keeps its
    training data and hyper-parameters, so it can be saved as plain arrays and
    rebuilt deterministically (:meth:`to_arrays`, :meth:`from_arrays`).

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
        self._interp: Any = None

    def fit(self, X: Any, y: Any) -> RBFNetwork:
        """Train on inputs ``X (n, d)`` (weights) and targets ``y (n,)``; returns self."""
        from scipy.interpolate import RBFInterpolator

        X = check_array(X, "X", (None, None))
        y = check_array(y, "y", (len(X),))
        if len(X) < 2:
            raise fail("X", "at least 2 training examples", len(X), "Give the network more examples with known values.")
        self.X_, self.y_ = X, y
        # Work in the affine span of the training inputs: weights constrained to
        # sum(c) = 1 (or prototypes that never vary) would make the polynomial
        # tail singular. The projection follows from the data, so it rebuilds identically.
        self.mean_ = X.mean(0)
        _, s, vt = np.linalg.svd(X - self.mean_, full_matrices=False)
        keep = s > 1e-9 * max(s[0], 1e-300) if len(s) else np.zeros(0, bool)
        self.basis_ = vt[keep].T
        Z = (X - self.mean_) @ self.basis_
        # The polynomial tail needs more examples than monomials (C(d + degree, degree)).
        degree = self.degree if self.degree < 0 or len(X) > math.comb(Z.shape[1] + self.degree, self.degree) else -1
        if degree < 1 and self.kernel in ("thin_plate_spline", "cubic", "linear", "quintic") and Z.shape[1] > 0:
            raise fail("X", f"more than {Z.shape[1] + 1} training examples for a {self.kernel} network",
                       f"{len(X)} examples", "Add examples or use kernel='gaussian'.")
        try:
            self._interp = RBFInterpolator(Z, y, kernel=self.kernel, smoothing=self.smoothing, epsilon=self.epsilon, degree=degree)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise fail("X", "training inputs that determine the RBF network", f"a singular system ({exc})",
                       "Add distinct examples or raise the smoothing.") from exc
        self.degree_used_ = degree
        return self

    def predict(self, X: Any) -> np.ndarray:
        """Parameter values for inputs ``X (n, d)`` or one input ``(d,)``."""
        if self._interp is None:
            raise fail("RBFNetwork", "a fitted network", "an unfitted one", "Call fit() first.")
        X = np.asarray(X, float)
        single = X.ndim == 1
        X = check_array(X[None] if single else X, "X", (None, self.X_.shape[1]))
        out = self._interp((X - self.mean_) @ self.basis_)
        if np.isfinite(self.extrapolate):
            lo, hi = float(self.y_.min()), float(self.y_.max())
            pad = self.extrapolate * (hi - lo)
            out = np.clip(out, lo - pad, hi + pad)
        return out[0] if single else out

    def to_arrays(self) -> dict[str, Any]:
        """Training data and hyper-parameters as arrays / scalars (for JSON + NPZ)."""
        return {"X": self.X_, "y": self.y_, "kernel": self.kernel, "smoothing": self.smoothing,
                "epsilon": self.epsilon, "degree": self.degree, "extrapolate": None if not np.isfinite(self.extrapolate) else self.extrapolate}

    @classmethod
    def from_arrays(cls, data: Mapping[str, Any]) -> RBFNetwork:
        """Rebuild a network written by :meth:`to_arrays` (identical predictions)."""
        net = cls(kernel=str(data["kernel"]), smoothing=float(data["smoothing"]), epsilon=float(data["epsilon"]),
                  degree=int(data["degree"]),
                  extrapolate=float("inf") if data.get("extrapolate", 0.25) is None else float(data.get("extrapolate", 0.25)))
        return net.fit(data["X"], data["y"])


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
