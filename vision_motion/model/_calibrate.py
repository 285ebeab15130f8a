"""The confidence stage of :class:`MorphableModel`: fit-time span and held-out residuals, calibration, per-result confidence.

The pure formulas are in :mod:`._confidence`; this module applies them to a
model's fitted attributes (``span_thresholds_``, ``interval_halfwidths_``,
``calibration_``), see :meth:`MorphableModel.calibrate`.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._log import get_logger
from ..symmetry import ASYMMETRY_THRESHOLD, SYMMETRY_CHECK_KEY
from ._confidence import (FEATURES, MARCH_PARAM, MARCH_STYLE, cap_probability, class_probabilities, fit_interval_scale, fit_platt,
                          fit_quality, interval_halfwidth, march_adjust, platt_features, span_thresholds)
from ._result import ESTIMATED_PARAMS

log = get_logger(__name__)

SYMMETRY_KEY: str = SYMMETRY_CHECK_KEY
"""Key of ``Pattern.meta`` where :func:`vision_motion.preprocess.make_pattern` records the clip's symmetry
(:func:`vision_motion.symmetry.symmetry_check`): ``rebuilt`` (markers), ``checked``, ``asymmetric``, ``asymmetry``."""

SPAN_WARNING = ("outside the model's span: the prototypes explain this pattern worse than 99 % of the patterns the model "
                "was built and calibrated on (fit quality {q:.2f} > 1); the label and estimates may be wrong")
MIN_STYLE_INTERVAL: int = 15
"""Calibration patterns of a style (with the parameter) needed for that style's own interval scale; fewer use the
scale fitted over every style."""

CADENCE_WARNING = ("the gait period suits a {best} better than a {top} by {nats:.1f} nats, more than the capped cadence "
                   "prior may change (cadence_cap {cap:g}): the label may be wrong; confidence lowered")

CADENCE_DOUBT_PROBABILITY: float = 0.5
"""Largest probability of a label held against its gait period by more than the cadence cap (:data:`CADENCE_WARNING`):
the shape and the period cannot both be right. The cap keeps a clear shape label, and without this bound the
calibrated probability of such a label would rest on the few calibration patterns in that case (cadence sweep:
``scripts/sweep_cadence.py``)."""

SYMMETRY_DOUBT_PROBABILITY: float = 0.5
"""Largest probability of a symmetric style (walk, run, march) when the visible partners move asymmetrically:
the shape and the partners' timing cannot both be right."""


def symmetry_flags(pats: list | None, n: int) -> list[dict[str, Any] | None]:
    """The :data:`SYMMETRY_KEY` record of each Pattern input (None for arrays or patterns without one)."""
    if pats is None:
        return [None] * n
    out = []
    for p in pats:
        meta = getattr(p, "meta", None)
        rec = meta.get(SYMMETRY_KEY) if isinstance(meta, Mapping) else None
        out.append(rec if isinstance(rec, Mapping) else None)
    return out


def symmetry_doubt(rec: Mapping[str, Any] | None, top: str, symmetric: Sequence[str]) -> tuple[str | None, bool]:
    """``(warning or None, lower)`` of a record: why the symmetric rebuild or a symmetric label is doubtful, and
    whether the probability is capped (a symmetric top class on asymmetric partners)."""
    if not rec:
        return None, False
    asym = rec.get("asymmetry")
    how = "" if asym is None else f" (asymmetry {float(asym):.2f} > {ASYMMETRY_THRESHOLD:g})"
    lower = bool(rec.get("asymmetric")) and top in symmetric
    if rec.get("rebuilt") and not rec.get("time_warped"):
        markers = ", ".join(rec["rebuilt"])
        if rec.get("asymmetric"):
            return (f"the hidden side ({markers}) was rebuilt assuming a symmetric gait, but the visible partners move "
                    f"asymmetrically{how}: a limp may read as a walk; confidence lowered"), lower
        if not rec.get("checked", True):
            return (f"the hidden side ({markers}) was rebuilt assuming a symmetric gait, which too few frames showing "
                    "both partners could check: a limp may read as a walk"), lower
    if lower:
        return f"the visible partners move asymmetrically{how}, unlike a {top}: it may be a limp; confidence lowered", True
    return None, False


def span_of_training(model: Any, f: np.ndarray, cost: np.ndarray, proto_mask: np.ndarray) -> dict[str, float]:
    """``span_thresholds_`` from the training patterns' residuals and costs (the network examples; all when there are none)."""
    use = ~proto_mask if (~proto_mask).any() else np.ones(len(f), bool)
    res = model.span_residuals(f[use])
    return span_thresholds(res, np.asarray(cost, float)[use])


def loso_residuals(model: Any, X: np.ndarray, tau: np.ndarray, xi: np.ndarray, labels: Sequence[str],
                   params: Sequence[Mapping[str, float]], groups: Sequence[Any], proto_mask: np.ndarray,
                   hp: Mapping[str, Any]) -> dict[str, dict[str, list[float]]]:
    """Held-out residuals of every style's networks: each group without a prototype left out, the network refitted, its patterns predicted.

    The prediction is the model's own (the mirror-image average for ``mirror_styles``).
    """
    from ..correspondence import correspond_batch
    from ._pieces import MIRROR_SIGNS, _fit_network, field_rows, mirror_body

    f = field_rows(tau, xi, model.lambda_a_)
    labels_a = np.asarray(labels)
    groups_a = np.asarray([str(g) for g in groups])
    proto_groups = set(groups_a[proto_mask])
    held = np.array([g not in proto_groups for g in groups_a])
    mirror = set(hp["mirror_styles"])
    out: dict[str, dict[str, list[float]]] = {}
    for k, nets in model.networks_.items():
        rows = np.flatnonzero(labels_a == k)
        test_rows = rows[held[rows]]
        if not len(test_rows):
            continue
        Xk = model._style_weights(k, f[rows])
        pos = {r: i for i, r in enumerate(rows)}
        Xm = None
        if k in mirror:
            cm = correspond_batch(model.reference_, mirror_body(X[test_rows]), model.lam_, upsample=model.upsample_)
            Xm = dict(zip(test_rows, model._style_weights(k, field_rows(cm.tau, cm.xi, model.lambda_a_))))
        for name in nets:
            have = np.array([name in params[r] for r in rows])
            y = np.array([params[r].get(name, np.nan) for r in rows])
            res = []
            for g in sorted(set(groups_a[test_rows])):
                out_g = np.array([groups_a[r] == g for r in rows])
                train = have & ~out_g
                if train.sum() < 3 or np.ptp(y[train]) <= 0:
                    continue
                net = _fit_network(Xk[train], y[train], k, name, hp)
                for r in rows[out_g & have]:
                    e = float(net.predict(Xk[pos[r]]))
                    if Xm is not None:
                        e = 0.5 * (e + MIRROR_SIGNS[name] * float(net.predict(Xm[r])))
                    res.append(e - float(params[r][name]))
            if res:
                out.setdefault(k, {})[name] = res
    return out


def confidence_rows(model: Any, D: np.ndarray, f: np.ndarray, cost: np.ndarray, cad_ll: np.ndarray | None,
                    classes: Sequence[str], records: Sequence[Mapping[str, Any] | None]) -> dict[str, Any]:
    """Per-row arrays of the confidence: residual, quality, Platt features, probabilities, flags, warnings."""
    cal = getattr(model, "calibration_", None)
    thr = (cal or {}).get("span_thresholds") or getattr(model, "span_thresholds_", None)
    res = model.span_residuals(f)
    quality = fit_quality(res, cost, thr) if thr else np.full(len(D), np.nan)
    top = [classes[j] for j in D.argmax(axis=1)]
    symmetric = model._analysis_params()[3]
    cap = model._cadence_cap()
    doubts = [symmetry_doubt(r, t, symmetric) for r, t in zip(records, top)]
    flags = np.array([lower for _, lower in doubts])
    X = platt_features(D, np.where(np.isfinite(quality), quality, 1.0), cad_ll, flags)
    P = class_probabilities(D, X, cal["platt"]) if cal else None
    against = cadence_against(D, cad_ll, cap)
    if P is not None:  # the partners contradict a symmetric label, or the period its label: at most the doubt's probability
        for i in np.flatnonzero(flags):
            P[i] = cap_probability(P[i], int(D[i].argmax()), SYMMETRY_DOUBT_PROBABILITY)
        for i in np.flatnonzero(against > 0):
            P[i] = cap_probability(P[i], int(D[i].argmax()), CADENCE_DOUBT_PROBABILITY)
    warnings = []
    for i in range(len(D)):
        w = []
        if np.isfinite(quality[i]) and quality[i] > 1.0:
            w.append(SPAN_WARNING.format(q=float(quality[i])))
        if against[i] > 0:
            w.append(CADENCE_WARNING.format(best=classes[int(cad_ll[i].argmax())], top=top[i],
                                            nats=float(cad_ll[i].max() - cad_ll[i, D[i].argmax()]), cap=cap))
        if doubts[i][0] is not None:
            w.append(doubts[i][0])
        warnings.append(tuple(w))
    return {"residual": res, "quality": quality, "X": X, "P": P, "flags": flags, "warnings": warnings}


def cadence_against(D: np.ndarray, cad_ll: np.ndarray | None, cap: float | None) -> np.ndarray:
    """Nats (B,) by which the weighted, uncapped cadence log-likelihoods prefer another class to the top one beyond ``cap``
    (0 where they do not, with no prior, no period or no cap): what the capped prior left out."""
    if cad_ll is None or cap is None:
        return np.zeros(len(D))
    top = D.argmax(axis=1)
    return np.maximum(cad_ll.max(axis=1) - cad_ll[np.arange(len(D)), top] - float(cap), 0.0)


def unscaled_halfwidth(model: Any, label: str, name: str) -> float | None:
    """``h_kp`` of a label (the widest style's for ``"unknown"`` or a style without one)."""
    hw = getattr(model, "interval_halfwidths_", None) or {}
    if name in hw.get(label, {}):
        return hw[label][name]
    hs = [d[name] for d in hw.values() if name in d]
    return max(hs) if hs else None


def intervals(model: Any, est: Mapping[str, float | None], label: str, quality: float) -> dict[str, list[float] | None]:
    """``{param_interval: [lo, hi] or None}`` of one result (see :mod:`._confidence`)."""
    cal = getattr(model, "calibration_", None) or {}
    scale, expo = cal.get("interval_scale", {}), cal.get("interval_exponent", {})
    mine = (cal.get("interval_by_style") or {}).get(label, {})
    out: dict[str, list[float] | None] = {}
    for name in ESTIMATED_PARAMS:
        v = est.get(name)
        s_, g_ = mine.get(name, (scale.get(name, 1.0), expo.get(name, 1.0)))
        half = None if v is None else interval_halfwidth(unscaled_halfwidth(model, label, name), quality, float(s_), float(g_))
        out[f"{name}_interval"] = None if half is None else [float(v - half), float(v + half)]
    return out


def lowest_march_degree(model: Any) -> float | None:
    """The lowest :data:`~vision_motion.model._confidence.MARCH_PARAM` the march class was trained on (``trained_ranges_``; None without it)."""
    rng = (getattr(model, "trained_ranges_", None) or {}).get(MARCH_STYLE, {}).get(MARCH_PARAM)
    return None if rng is None else float(rng[0])


def march_decisions(model: Any, labels: list[str], conf: dict[str, Any], classes: Sequence[str],
                    estimates: Sequence[Mapping[str, float | None]]) -> set[int]:
    """Apply :func:`~vision_motion.model._confidence.march_adjust` to every march: changes ``labels``, ``conf["P"]`` and
    ``conf["warnings"]`` in place; returns the rows relabelled (their estimates and intervals stay the march networks')."""
    lowest = lowest_march_degree(model)
    changed: set[int] = set()
    if lowest is None:
        return changed
    for i, lab in enumerate(labels):
        if lab != MARCH_STYLE:
            continue
        degree = estimates[i].get(MARCH_PARAM)
        iv = intervals(model, estimates[i], lab, float(conf["quality"][i])).get(f"{MARCH_PARAM}_interval")
        P = None if conf["P"] is None else conf["P"][i]
        labels[i], P, why = march_adjust(lab, P, classes, degree, iv, lowest)
        if P is not None:
            conf["P"][i] = P
        if why is not None:
            conf["warnings"][i] = (*conf["warnings"][i], why)
        if labels[i] != lab:
            changed.add(i)
    return changed


def calibrate(model: Any, pats: list, points: np.ndarray, labels: Sequence[str], params: Sequence[Mapping[str, float]],
              periods: np.ndarray, refit_cadence: bool) -> dict[str, Any]:
    """Fit ``calibration_`` (and, with ``refit_cadence``, ``cadence_``) on held-out patterns; returns the calibration record."""
    from ._cadence import fit_cadence

    hp = model.hyper_
    if refit_cadence and hp["cadence_prior"] and np.isfinite(periods).any():
        old = dict(model.cadence_ or {})
        new = fit_cadence_partial(labels, periods, model.classes_, hp["cadence_sd_floor"], fit_cadence)
        model.cadence_ = {k: new.get(k, old.get(k)) for k in model.classes_} if all(k in new or k in old for k in model.classes_) else None
    model.calibration_ = None
    inner = model._analyse_arrays(points, periods, symmetry_flags(pats, len(points)))
    D, classes, conf = inner["D"], inner["classes"], inner["confidence"]
    span = getattr(model, "span_thresholds_", None)
    if span:
        # the declared span also holds the held-out people the model is calibrated on (real patterns lie
        # outside the synthetic training span; measured by scripts/eval_confidence.py)
        held = span_thresholds(conf["residual"], inner["cost"])
        span = {k: max(v, held[k]) for k, v in model.span_thresholds_.items()}
        conf["quality"] = fit_quality(conf["residual"], inner["cost"], span)
        conf["X"][:, FEATURES.index("log_fit_quality")] = platt_features(D, conf["quality"], None, conf["flags"])[:, FEATURES.index("log_fit_quality")]
    truth = np.array([classes.index(s) if s in classes else -1 for s in labels])
    correct = D.argmax(axis=1) == truth
    theta = fit_platt(conf["X"], correct)
    scale, expo, by_style = {}, {}, {}
    for name in ESTIMATED_PARAMS:
        err, h, q, st = [], [], [], []
        for i, est in enumerate(inner["estimates"]):
            if est.get(name) is None or name not in params[i]:
                continue
            hh = unscaled_halfwidth(model, inner["labels"][i], name)
            if hh is None:
                continue
            err.append(est[name] - params[i][name])
            h.append(hh)
            q.append(conf["quality"][i])
            st.append(inner["labels"][i])
        if not err:
            continue
        err, h, q, st = np.array(err), np.array(h), np.array(q), np.array(st)
        scale[name], expo[name] = fit_interval_scale(err, h, q)
        for k in sorted(set(st)):
            if (st == k).sum() >= MIN_STYLE_INTERVAL:
                by_style.setdefault(k, {})[name] = list(fit_interval_scale(err[st == k], h[st == k], q[st == k]))
    rec = {"platt": [float(t) for t in theta], "features": list(FEATURES), "span_thresholds": span, "interval_scale": scale, "interval_exponent": expo,
           "interval_by_style": by_style,
           "n_patterns": int(len(points)), "accuracy": float(correct.mean()) if len(correct) else None}
    log.info("calibrated on %d patterns (top-class accuracy %.3f): platt %s", len(points), rec["accuracy"] or 0.0, rec["platt"])
    return rec


def fit_cadence_partial(labels: Sequence[str], periods: np.ndarray, classes: Sequence[str], sd_floor: float, fit_cadence: Any) -> dict[str, tuple[float, float]]:
    """The cadence prior of every class that has a period in ``labels`` / ``periods`` (the others left out)."""
    labels_a = np.asarray(labels)
    out = {}
    for k in classes:
        sel = (labels_a == k) & np.isfinite(periods)
        if sel.any():
            out.update(fit_cadence(list(labels_a[sel]), periods[sel], [k], sd_floor) or {})
    return out
