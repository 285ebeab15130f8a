"""The cadence prior as pure functions: a per-class Gaussian on ``log(period_s)`` combined with ``D_k``.

Beyond the paper, which normalises every cycle to one period and so discards
cadence. Per class ``k``, a Gaussian on ``log(period_s)`` of the training
patterns that carry a period: mean ``mu_k``, standard deviation
``s_k = max(std, sd_floor)`` (:func:`fit_cadence`). For an input with period
``T``::

    L_k = exp(-(log T - mu_k)^2 / (2 s_k^2)) / s_k
    D'_k = D_k L_k^w / sum_j D_j L_j^w        (w = the cadence weight)

computed in log space, so no overflow or NaN for any finite ``T > 0``
(:func:`combine_cadence`). The weighted log-likelihoods are capped: no class
falls more than ``cap`` nats below the best one, so the prior can change the
odds of any two classes by at most ``exp(cap)``: it never turns a clear shape
decision (``D_k`` odds above ``exp(cap)``) into another label, and a label it
does overturn has odds at most ``exp(cap)`` divided by the shape's odds against
it (:data:`DEFAULT_CADENCE_CAP`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import fail
from ..containers import Pattern

log = get_logger(__name__)

CadencePrior = Mapping[str, tuple[float, float]]
"""``{class: (mu_k, s_k)}`` of ``log(period_s)``."""

DEFAULT_CADENCE_SD_FLOOR: float = 0.146
"""Smallest standard deviation of a class's cadence prior, on ``log(period_s)``: the spread of real people's walking
cadence (the shipped real walks of CMU 07 and biomechZoo, :func:`vision_motion.model.real_calibration_patterns`;
printed by ``scripts/sweep_cadence.py``). A style seen on too few real people to measure its spread (the run: one
CMU subject; the march: none) takes the walk's, not the synthetic population's, whose spread (about 0.08) is narrower
than real people's and made real runs and walks at the edges of their ranges look impossible. It also keeps a class
trained on one period, or on identical periods, from vetoing every other one."""


DEFAULT_CADENCE_WEIGHT: float = 3.0
"""Exponent ``w`` of the cadence likelihood in the combined discrimination
functions (1 = Bayes' rule with D_k as the shape posterior; 0 = no prior).

Chosen on real motion capture, not on the synthetic training set: there shape
and cadence each separate the styles perfectly, so the held-out likelihood of
synthetic examples only grows with ``w`` and cannot choose it, while on real
people the synthetic shape evidence is overconfident and the class cadences
transfer. Selected by nested leave-one-clip-out over the real straight walks
and runs, maximising the mean log-probability of the true class on the other
clips (measured by ``scripts/eval_real_motion.py`` section a3, whose held-out
accuracy is the figure to quote)."""


DEFAULT_CADENCE_CAP: float = 8.0
"""Largest log-likelihood ratio (nats) the weighted cadence prior may put between two classes.

A shape decision with log-odds ``m`` against every other class keeps its label
whenever ``m > cap``, and a label the prior does overturn has log-odds at most
``cap - m`` (``D_k`` below 0.9 when ``m > cap - log 9``): the prior decides
between shapes the model finds close and cannot make a confident label out of a
clear shape decision. The synthetic walker's shapes are separated by more than
this (8.5 nats and more between a march of degree 0.5 and a walk at +-45 deg;
about 20 and more between walk, run and limp), so its cadence sweep changes no
label, while a real run whose shape reads 3.5-7 nats walk-like (CMU 09) follows
its cadence (the smallest cap to read every CMU 09 rendering as run, chosen by
``scripts/sweep_cadence.py`` on the walker and the shipped real clips)."""


def check_periods(periods: Any, n: int | None) -> np.ndarray:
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


def pattern_periods(pats: list | None, n: int) -> np.ndarray:
    """``period_s`` of each Pattern (NaN where missing, for arrays, or when ``pats`` is None)."""
    if pats is None:
        return np.full(n, np.nan)
    vals = [p.period_s if isinstance(p, Pattern) else None for p in pats]
    return check_periods(vals, n)


def fit_cadence(labels: Sequence[str], periods: np.ndarray, classes: Sequence[str], sd_floor: float) -> dict[str, tuple[float, float]] | None:
    """Per-class ``(mu_k, s_k)`` of ``log(period_s)``, or None when some class has no training period.

    Parameters
    ----------
    labels : sequence of str, length n
        Style of each training pattern.
    periods : ndarray, shape (n,)
        Their periods in seconds (NaN = unknown).
    classes : sequence of str
    sd_floor : float
        Floor of ``s_k`` (log units).
    """
    labels_a = np.asarray(labels)
    out = {}
    for k in classes:
        lp = np.log(periods[(labels_a == k) & np.isfinite(periods)])
        if not lp.size:
            log.info("cadence prior off: no training pattern of style %s has a period_s", k)
            return None
        sd = float(lp.std(ddof=1)) if lp.size > 1 else 0.0
        out[k] = (float(lp.mean()), max(sd, sd_floor))
    return out


def cadence_log_likelihood(cadence: CadencePrior | None, periods: np.ndarray, classes: Sequence[str], weight: float,
                           cap: float | None = None) -> np.ndarray | None:
    """``w log L_k`` (B, K) for inputs with a period; rows of zeros (no change) where the period is unknown.

    With ``cap``, each row is shifted so that its best class is at 0 and
    clipped below at ``-cap`` (see the module doc). None when there is no
    prior or no input has a period.
    """
    if not cadence or not np.isfinite(periods).any():
        return None
    mu = np.array([cadence[k][0] for k in classes])
    sd = np.array([cadence[k][1] for k in classes])
    with np.errstate(invalid="ignore"):
        lt = np.log(periods)[:, None]
    ll = -((lt - mu) ** 2) / (2.0 * sd**2) - np.log(sd)
    ll = weight * ll
    if cap is not None:
        ll = np.maximum(ll - ll.max(axis=1, keepdims=True), -float(cap))
    return np.where(np.isfinite(periods)[:, None], ll, 0.0)


def combine_cadence(D: np.ndarray, periods: np.ndarray, cadence: CadencePrior | None, classes: Sequence[str], weight: float,
                    cap: float | None = None) -> np.ndarray:
    """``D_k L_k^w / sum_j D_j L_j^w`` per row with a known period; the row of ``D`` unchanged otherwise.

    Parameters
    ----------
    D : ndarray, shape (B, K)
        ``D_k`` of eq. 10 (rows sum to 1), classes in the order ``classes``.
    periods : ndarray, shape (B,)
        Checked periods in seconds (:func:`check_periods`); NaN = unknown.
    cadence : mapping or None
        The prior of :func:`fit_cadence`.
    classes : sequence of str
    weight : float
        The exponent ``w``.
    cap : float, optional
        Largest log-likelihood ratio between classes (nats); None = uncapped.

    Returns
    -------
    ndarray, shape (B, K)
    """
    ll = cadence_log_likelihood(cadence, periods, classes, weight, cap)
    if ll is None:
        return D
    with np.errstate(divide="ignore"):
        logp = np.log(D) + ll
    logp -= logp.max(axis=1, keepdims=True)
    p = np.exp(logp)
    out = p / p.sum(axis=1, keepdims=True)
    known = np.isfinite(periods)
    return np.where(known[:, None], out, D)
