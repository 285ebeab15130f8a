"""The confidence of a result as pure functions: fit quality, calibrated class probability, parameter intervals.

Beyond the paper, whose ``D_k`` (eq. 10) are near 1 for most inputs, right or
wrong. Three figures, each fitted on data the model was not built from:

- *fit quality*: the relative residual of the eq. 8 fit (the pattern's
  correspondence field against the affine span of the prototypes' fields,
  divided by the prototypes' RMS field norm, :func:`span_residuals`) and the
  correspondence cost against the reference; each divided by its
  :data:`SPAN_QUANTILE` quantile over the training patterns
  (:func:`span_thresholds`), the larger of the two ratios is ``fit_quality``
  (above 1: outside the model's span, :func:`fit_quality`).
- *class probability*: top-label Platt scaling on held-out patterns
  (:func:`fit_platt`): the probability that the top class is right is
  ``sigmoid(theta . x)`` of the features of :func:`platt_features` (the
  log-odds of the top ``D_k``, ``log fit_quality``, how much the cadence
  alone prefers another class, and a flag for a hidden side rebuilt by
  symmetry on an asymmetric gait); the other classes share the rest in
  proportion to ``D_k ** (1 / OTHERS_TEMPERATURE)`` (:func:`class_probabilities`).
- *parameter intervals*: :data:`INTERVAL_LEVEL` intervals
  ``estimate -+ s_p h_kp max(1, fit_quality) ** g`` with ``h_kp`` the
  quantile of the leave-one-subject-out residuals of style ``k``'s network for
  parameter ``p`` over the training population (:func:`loso_halfwidths`) and
  ``s_p``, ``g`` fitted on held-out patterns so that the intervals cover the
  truth at the nominal level (:func:`fit_interval_scale`).

Two decisions on a result use them: the walk/limp decision of the limp
detector (:func:`limp_adjust`) and the march/walk decision of the march
degree (:func:`march_adjust`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._numeric import logsumexp
from .._validation import fail

SPAN_QUANTILE: float = 0.99
"""Quantile of the training patterns' residual and correspondence cost that bounds the model's span."""

INTERVAL_LEVEL: float = 0.9
"""Nominal coverage of the parameter intervals."""

OTHERS_TEMPERATURE: float = 10.0
"""Temperature of the ``D_k`` that share the probability left by the top class."""

FEATURES: tuple[str, ...] = ("log_odds", "log_fit_quality", "cadence_disagreement", "symmetry_assumed")
"""Names of the Platt features (:func:`platt_features`), in order, after the intercept."""

PLATT_RIDGE: float = 1e-2
"""Ridge on the Platt coefficients (not the intercept): keeps an unused feature at 0."""

FEATURE_SIGNS: tuple[int, ...] = (1, -1, -1, -1)
"""Sign each Platt coefficient may take (0 = either), in the order of :data:`FEATURES`.

A larger shape margin never makes the top class less likely right; a worse
fit, a cadence against the label and a symmetry assumed on an asymmetric gait
never make it more likely right. Without the constraints a calibration set
with few examples of a feature fits its coefficient to noise: a label the
cadence argues against came out *more* confident (``scripts/eval_generalisation.py``).
"""

INTERVAL_EXPONENTS: tuple[float, ...] = (0.0, 0.5, 1.0)
"""Candidate exponents ``g`` of the fit-quality widening of the intervals."""

_LOG_TINY = np.log(1e-300)


def span_residuals(f: np.ndarray, F: np.ndarray, M: np.ndarray, v: np.ndarray, scale: float) -> np.ndarray:
    """Relative residual (B,) of the affine least-squares fit (eq. 8, ``sum c = 1``) of feature rows by the prototypes.

    Parameters
    ----------
    f : ndarray, shape (B, n_features)
    F : ndarray, shape (n_features, P)
        The prototypes' features.
    M, v : ndarray
        :func:`~vision_motion.model.style_ls_operator` of ``F``.
    scale : float
        RMS norm of the prototypes' features (the residual's unit).
    """
    c = f @ M.T + v
    return np.linalg.norm(f - c @ F.T, axis=1) / scale


def span_thresholds(residual: np.ndarray, cost: np.ndarray, quantile: float = SPAN_QUANTILE) -> dict[str, float]:
    """``{"fit_residual": q_r, "correspondence_cost": q_c}``: the ``quantile`` of each over the training patterns (floored)."""
    def q(x: np.ndarray) -> float:
        x = np.asarray(x, float)
        x = x[np.isfinite(x)]
        return max(float(np.quantile(x, quantile)) if x.size else 1.0, 1e-9)

    return {"fit_residual": q(residual), "correspondence_cost": q(cost)}


def fit_quality(residual: np.ndarray, cost: np.ndarray, thresholds: Mapping[str, float]) -> np.ndarray:
    """The larger of ``residual / threshold`` and ``cost / threshold`` (B,): above 1 = outside the model's span."""
    return np.maximum(np.asarray(residual, float) / thresholds["fit_residual"], np.asarray(cost, float) / thresholds["correspondence_cost"])


def platt_features(D: np.ndarray, quality: np.ndarray, cadence_ll: np.ndarray | None, flags: np.ndarray) -> np.ndarray:
    """Features (B, len(FEATURES)) of the top class's probability of being right.

    Parameters
    ----------
    D : ndarray, shape (B, K)
        Discrimination functions with the (capped) cadence prior; rows sum to 1.
    quality : ndarray, shape (B,)
        :func:`fit_quality`.
    cadence_ll : ndarray, shape (B, K) or None
        Weighted, uncapped cadence log-likelihoods (None = no prior or no periods).
    flags : ndarray of bool, shape (B,)
        A hidden side rebuilt by symmetry on a gait found asymmetric (or not checkable).
    """
    logD = np.log(np.clip(D, 1e-300, 1.0))
    top = D.argmax(axis=1)
    rows = np.arange(len(D))
    others = np.where(np.arange(D.shape[1])[None] == top[:, None], -np.inf, logD)
    lse = logsumexp(others, axis=1) if D.shape[1] > 1 else np.full(len(D), _LOG_TINY)
    log_odds = np.clip(logD[rows, top] - np.maximum(lse, _LOG_TINY), -40.0, 40.0) / 10.0
    lq = np.clip(np.log(np.maximum(np.asarray(quality, float), 1e-3)), -3.0, 3.0)
    if cadence_ll is None:
        dis = np.zeros(len(D))
    else:
        dis = np.clip(cadence_ll.max(axis=1) - cadence_ll[rows, top], 0.0, 20.0) / 10.0
    return np.column_stack([log_odds, lq, dis, np.asarray(flags, float)])


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def fit_platt(X: np.ndarray, correct: np.ndarray, ridge: float = PLATT_RIDGE,
              signs: Sequence[int] | None = FEATURE_SIGNS) -> np.ndarray:
    """Coefficients ``theta`` (1 + n_features,) of ``P(top class right) = sigmoid(theta_0 + theta . x)`` by penalised maximum likelihood.

    ``signs`` (one per feature, +1 / -1 / 0, default :data:`FEATURE_SIGNS`)
    bounds each coefficient to that sign (a monotone calibration); None
    leaves them free.
    """
    from scipy.optimize import minimize

    # one pseudo-observation right and one wrong at the mean features (Laplace's rule): a calibration set
    # without a wrong answer cannot give probability 1
    X = np.asarray(X, float)
    xm = X.mean(axis=0) if len(X) else np.zeros(X.shape[1])
    X1 = np.column_stack([np.ones(len(X) + 2), np.vstack([X, xm, xm])])
    y = np.r_[np.asarray(correct, float), 1.0, 0.0]
    pen = np.r_[0.0, np.full(X.shape[1], ridge)]

    def nll(th: np.ndarray) -> tuple[float, np.ndarray]:
        z = X1 @ th
        ll = y * -np.logaddexp(0.0, -z) + (1 - y) * -np.logaddexp(0.0, z)
        g = X1.T @ (_sigmoid(z) - y)
        return float(-ll.sum() + (pen * th**2).sum()), g + 2 * pen * th

    th0 = np.zeros(X1.shape[1])
    th0[0] = np.log(y.sum() / (len(y) - y.sum()))
    bounds = [(None, None)] + [((0.0, None) if sg > 0 else (None, 0.0) if sg < 0 else (None, None))
                               for sg in (signs if signs is not None else [0] * X.shape[1])]
    if len(bounds) != X1.shape[1]:
        raise fail("signs", f"{X.shape[1]} entries (one per feature)", len(bounds) - 1, "Give one sign per column of X.")
    res = minimize(nll, th0, jac=True, method="L-BFGS-B", bounds=bounds)
    return np.asarray(res.x, float)


def class_probabilities(D: np.ndarray, X: np.ndarray, theta: Sequence[float] | None) -> np.ndarray:
    """Calibrated class probabilities (B, K): the top class gets ``sigmoid(theta . [1, x])``, the others share the rest.

    The top class's probability is at least ``1 / K`` and stays the largest:
    the others' shares (``D_k ** (1 / OTHERS_TEMPERATURE)``) are blended with
    equal shares as far as needed. With ``theta`` None (an uncalibrated
    model) the rows of ``D``.
    """
    if theta is None:
        return np.array(D, float)
    th = np.asarray(theta, float)
    K = D.shape[1]
    rows = np.arange(len(D))
    top = D.argmax(axis=1)
    p_top = np.maximum(_sigmoid(th[0] + X @ th[1:]), 1.0 / K)
    P = np.zeros_like(D, dtype=float)
    P[rows, top] = p_top
    if K == 1:
        return P
    w = np.clip(D, 1e-300, 1.0) ** (1.0 / OTHERS_TEMPERATURE)
    w[rows, top] = 0.0
    share = w / w.sum(axis=1, keepdims=True)
    smax = share.max(axis=1)
    rest = 1.0 - p_top
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.clip((smax * rest - p_top) / (rest * (smax - 1.0 / (K - 1))), 0.0, 1.0)
    alpha = np.where(np.isfinite(alpha), alpha, 0.0)
    even = np.where(np.arange(K)[None] == top[:, None], 0.0, 1.0 / (K - 1))
    others = (1.0 - alpha)[:, None] * share + alpha[:, None] * even
    P += rest[:, None] * others
    return P


def loso_halfwidths(residuals: Mapping[str, Mapping[str, Sequence[float]]], level: float = INTERVAL_LEVEL) -> dict[str, dict[str, float]]:
    """``{style: {param: h}}``: the ``level`` quantile of the absolute held-out residuals (styles/params with any)."""
    out: dict[str, dict[str, float]] = {}
    for k, d in residuals.items():
        for name, r in d.items():
            r = np.abs(np.asarray(r, float))
            r = r[np.isfinite(r)]
            if r.size:
                out.setdefault(k, {})[name] = float(np.quantile(r, level))
    return out


def interval_halfwidth(h: float | None, quality: float, scale: float, exponent: float) -> float | None:
    """``scale * h * max(1, quality) ** exponent`` (None when ``h`` is None)."""
    if h is None or not np.isfinite(quality):
        return None if h is None else float(scale * h)
    return float(scale * h * max(1.0, float(quality)) ** exponent)


def fit_interval_scale(errors: np.ndarray, h: np.ndarray, quality: np.ndarray, level: float = INTERVAL_LEVEL,
                       exponents: Sequence[float] = INTERVAL_EXPONENTS) -> tuple[float, float]:
    """``(scale, exponent)`` for which the intervals cover ``level`` of the held-out ``errors`` with the smallest median width.

    Parameters
    ----------
    errors : ndarray, shape (n,)
        Estimate minus truth on held-out patterns.
    h : ndarray, shape (n,)
        The unscaled half-widths ``h_kp`` of each pattern's style and parameter.
    quality : ndarray, shape (n,)
        Their :func:`fit_quality`.
    """
    e = np.abs(np.asarray(errors, float))
    h = np.asarray(h, float)
    qf = np.maximum(1.0, np.asarray(quality, float))
    ok = np.isfinite(e) & np.isfinite(h) & (h > 0) & np.isfinite(qf)
    if not ok.any():
        return 1.0, 0.0
    best = None
    for g in exponents:
        base = h[ok] * qf[ok] ** g
        s = float(np.quantile(e[ok] / base, level))
        width = float(np.median(s * base))
        if best is None or width < best[0] - 1e-12:
            best = (width, s, float(g))
    return max(best[1], 1e-6), best[2]


def expected_calibration_error(p: Any, correct: Any, bins: int = 10) -> float:
    """Top-label expected calibration error: the |accuracy - mean probability| of equal-width bins, weighted by their share."""
    p = np.asarray(p, float)
    y = np.asarray(correct, float)
    if not p.size:
        return float("nan")
    idx = np.minimum((p * bins).astype(int), bins - 1)
    return float(sum(abs(y[idx == b].mean() - p[idx == b].mean()) * (idx == b).mean() for b in range(bins) if (idx == b).any()))


LIMP_CHANGE_WARNING = ("asymmetric gait: limp probability {p:.2f} (at least {t:.2f}); the model read a walk, but the hidden "
                       "side may have been rebuilt as if the gait were symmetric: label changed to limp")
LIMP_DOUBT_WARNING = ("asymmetric gait: limp probability {p:.2f}; the hidden side may be rebuilt wrongly and a limp read as a "
                      "walk: probability of walk at most {cap:.2f}")
SYMMETRIC_LIMP_WARNING = ("symmetric gait: limp probability {p:.2f} (below {t:.2f}), unlike a limp: probability of limp at most {cap:.2f}")


def cap_probability(P: np.ndarray, j: int, cap: float, favour: int | None = None) -> np.ndarray:
    """A copy of the distribution ``P`` (K,) with ``P[j]`` at most ``cap``: the excess goes to ``favour`` first (up to ``cap``), the rest
    to the other classes in proportion to their probabilities (evenly where they are 0), none above ``cap`` (``cap >= 1 / K``)."""
    P = np.array(P, float)
    K = len(P)
    cap = max(float(cap), 1.0 / K)
    extra = P[j] - cap
    if extra <= 0:
        return P
    P[j] = cap
    if favour is not None and favour != j:
        give = min(extra, max(cap - P[favour], 0.0))
        P[favour] += give
        extra -= give
    free = np.ones(K, bool)
    free[j] = False
    while extra > 1e-15 and free.any():  # water-filling below the cap
        w = P[free] + 1e-12
        room = cap - P[free]
        add = np.minimum(extra * w / w.sum(), room)
        P[free] += add
        extra -= add.sum()
        free &= P < cap - 1e-15
    return P / P.sum()


def limp_adjust(label: str, P: np.ndarray | None, classes: Sequence[str], p: float,
                bands: Mapping[str, float]) -> tuple[str, np.ndarray | None, str | None]:
    """The walk/limp decision of a limp probability ``p`` on a result: ``(label, probabilities, warning or None)``.

    A ``walk`` with ``p >= bands["change"]`` becomes ``limp`` (the walk and limp
    probabilities, summed, shared as ``1 - p`` and ``p``); a ``walk`` with
    ``p >= bands["doubt"]`` keeps its label at probability at most ``1 - p``; a
    ``limp`` with ``p < bands["symmetric"]`` keeps its label at probability at
    most ``p`` (caps never below ``1 / K``; :func:`cap_probability`). Other
    labels, and models without both classes, are left alone. The bands are
    chosen on shippable data (:func:`vision_motion.symmetry.choose_limp_bands`);
    how they do on real limps: ``scripts/eval_limp.py``.

    Parameters
    ----------
    label : str
    P : ndarray, shape (K,) or None
        Calibrated probabilities over ``classes`` (None: uncalibrated, only the label changes).
    classes : sequence of str
    p : float
        The detector's probability of a limp.
    bands : mapping
        ``change``, ``doubt``, ``symmetric``.
    """
    if "walk" not in classes or "limp" not in classes or not np.isfinite(p) or label not in ("walk", "limp"):
        return label, P, None
    w, lm = list(classes).index("walk"), list(classes).index("limp")
    if label == "walk" and p >= bands["change"]:
        if P is not None:
            P = np.array(P, float)
            m = P[w] + P[lm]
            P[w], P[lm] = m * (1.0 - p), m * p
        return "limp", P, LIMP_CHANGE_WARNING.format(p=p, t=bands["change"])
    if label == "walk" and p >= bands["doubt"]:
        cap = max(1.0 - p, 1.0 / len(classes))
        return label, None if P is None else cap_probability(P, w, cap, favour=lm), LIMP_DOUBT_WARNING.format(p=p, cap=cap)
    if label == "limp" and p < bands["symmetric"]:
        cap = max(p, 1.0 / len(classes))
        return label, None if P is None else cap_probability(P, lm, cap, favour=w), SYMMETRIC_LIMP_WARNING.format(
            p=p, t=bands["symmetric"], cap=cap)
    return label, P, None


MARCH_STYLE: str = "march"
"""The style whose networks estimate :data:`MARCH_PARAM` (the walker's march, :mod:`vision_motion.walker`)."""

WALK_STYLE: str = "walk"
"""The style at degree 0 of the march continuum (the walker's walk anchor)."""

MARCH_PARAM: str = "march_degree"
"""The parameter of the march continuum."""

MARCH_BELOW_SPAN_WARNING = ("march degree {m:.2f} (90 % interval {lo:.2f}..{hi:.2f}) below {low:.2f}, the lowest degree the march "
                            "class was trained on; marching continues to walking at degree 0: label changed to walk")
MARCH_LOW_WARNING = ("march degree {m:.2f} below {low:.2f}, the lowest degree the march class was trained on (its 90 % interval "
                     "reaches {hi:.2f}): a slight march, or a walk")


def trained_ranges(networks: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, list[float]]]:
    """``{style: {param: [lo, hi]}}``: the range of the training targets of each parameter network (its ``y_``).

    The networks learn from every training pattern of the style with the
    parameter, so these are the values the model was trained on.
    """
    return {k: {name: [float(np.min(net.y_)), float(np.max(net.y_))] for name, net in nets.items()} for k, nets in networks.items()}


def march_span_share(degree: float, interval: Sequence[float], lowest: float, level: float = INTERVAL_LEVEL) -> float:
    """Probability that the true degree is at least ``lowest``: the ``level`` interval read as a Gaussian's central interval."""
    from statistics import NormalDist

    unit = NormalDist()
    sd = (float(interval[1]) - float(interval[0])) / (2.0 * unit.inv_cdf(0.5 + level / 2.0))
    if not sd > 0:
        return float(degree >= lowest)
    return float(unit.cdf((float(degree) - lowest) / sd))


def march_adjust(label: str, P: np.ndarray | None, classes: Sequence[str], degree: float | None, interval: Sequence[float] | None,
                 lowest: float | None) -> tuple[str, np.ndarray | None, str | None]:
    """The march/walk decision of a march's estimated degree: ``(label, probabilities, warning or None)``.

    The model treats marching as a continuum that ends in walking at degree 0
    and learns the march class from degrees of at least ``lowest``, so a march
    whose own :data:`INTERVAL_LEVEL` interval lies entirely below ``lowest``
    contradicts itself: it becomes a walk, and the march's probability is
    split between the two as the interval's Gaussian puts the degree above or
    below ``lowest`` (:func:`march_span_share`). A march whose estimate, but
    not its whole interval, lies below ``lowest`` keeps its label and
    probability with a warning (on synthetic marches of degree ``lowest`` and
    above the point estimate alone turns true marches into walks). Other
    labels, models without a walk class or without the range, and results
    without an interval are left alone. Measured by
    ``scripts/eval_generalisation.py`` (real walks read as march, the march
    degree series).

    Parameters
    ----------
    label : str
    P : ndarray, shape (K,) or None
        Calibrated probabilities over ``classes`` (None: uncalibrated, only the label changes).
    classes : sequence of str
    degree : float or None
        The estimated :data:`MARCH_PARAM`.
    interval : sequence of 2 float or None
        Its ``[lo, hi]`` interval.
    lowest : float or None
        The lowest degree the march class was trained on (:func:`trained_ranges`).
    """
    if (label != MARCH_STYLE or WALK_STYLE not in classes or MARCH_STYLE not in classes or degree is None or interval is None
            or lowest is None or not np.isfinite(degree)):
        return label, P, None
    lo, hi = float(interval[0]), float(interval[1])
    if degree >= lowest:
        return label, P, None
    if hi >= lowest:
        return label, P, MARCH_LOW_WARNING.format(m=degree, low=lowest, hi=hi)
    if P is not None:
        s = march_span_share(degree, interval, lowest)
        w, m = list(classes).index(WALK_STYLE), list(classes).index(MARCH_STYLE)
        P = np.array(P, float)
        P[w], P[m] = P[w] + (1.0 - s) * P[m], s * P[m]
    return WALK_STYLE, P, MARCH_BELOW_SPAN_WARNING.format(m=degree, lo=lo, hi=hi, low=lowest)
