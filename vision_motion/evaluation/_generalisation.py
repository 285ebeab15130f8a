"""Evaluation helpers for real multi-subject data: subject ids, leave-one-subject-out splits, scores, statistics.

Used by ``scripts/eval_generalisation.py`` (which renders every real source
to video and runs it through :func:`vision_motion.pipeline.analyse`) and by
model work that must choose by leave-one-subject-out (LOSO), never on the
subjects it reports. Nothing here reads the evaluation-only data sets; it only
knows their file-name conventions (``../shared/gait/README.md``,
``../shared/mocap/README.md``):

- Bandai-Namco BVH ``dataset-N_{content}_{style}_{take}.bvh``: the three actors
  are not identified per file, so a subject is a data set and style
  (``bn:d2:normal``): the walk and the run of one style share a subject.
- CMU ``SS_TT.amc`` / ``SS_TT.bvh``: subject ``cmuSS``.
- biomechZoo ``HC002D_Straight_HC002D06.c3d``: subject ``HC002D``.
- UCalgary ``subjectN_Seq_K_Gen_{M|F}_GeometricPositions_{N|AR|AL}.csv``:
  subject ``ucalgaryN``; ``N`` is normal gait (walk), ``AR``/``AL`` a limp of
  the right/left leg.

Statistics: accuracy with a cluster (subject or clip) bootstrap interval,
expected calibration error of the top-class probability, the share of
confident wrong answers, interval coverage, the estimate-vs-truth gain, RMS,
Spearman correlation; and the body and gait measures of 3-D motion in
hip-head units (:func:`body_gait_stats`), which compare real subjects with the
synthetic walker.
"""
from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_number, fail
from ..markers import MARKER_INDEX

__all__ = [
    "SOURCES",
    "UCALGARY_LABELS",
    "ClipId",
    "identify",
    "ucalgary_trial",
    "loso_splits",
    "loso_predict",
    "result_probability",
    "result_interval",
    "accuracy",
    "cluster_bootstrap_ci",
    "expected_calibration_error",
    "confident_wrong_rate",
    "interval_coverage",
    "gain_fit",
    "end_gain",
    "rms",
    "spearman",
    "frame_step",
    "middle_window",
    "body_gait_stats",
    "summarise_stats",
]

SOURCES: tuple[str, ...] = ("bandai_namco", "cmu", "biomechzoo", "ucalgary")
"""Real sources :func:`identify` recognises from file names."""

_BN = re.compile(r"^dataset-(\d+)_(.+?)_([A-Za-z]+)_(\d+)$")
_CMU = re.compile(r"^(\d+)_(\d+)$")
_BZ = re.compile(r"^(HC\d+[A-Z]?)_(Straight|Turn|Static)_", re.IGNORECASE)
_UCAL = re.compile(r"^subject(\d+)_Seq_(\d+)_Gen_([MF])_GeometricPositions_(N|AR|AL)$", re.IGNORECASE)

UCALGARY_LABELS: dict[str, str] = {"N": "walk", "AR": "limp", "AL": "limp"}
"""UCalgary trial type -> style (the abnormal runs are limps of the right or left leg)."""


@dataclass(frozen=True)
class ClipId:
    """Who and what a real clip is.

    Attributes
    ----------
    source : str
        One of :data:`SOURCES`.
    subject : str
        Subject id, unique over all sources (e.g. ``"ucalgary10"``).
    clip : str
        The file's stem (unique within a source).
    content : str
        What the file shows as named by its source (``walk``, ``run``,
        ``Straight``, ``N``, ``AR`` ...).
    """

    source: str
    subject: str
    clip: str
    content: str


def identify(path: str | Path) -> ClipId:
    """Source, subject and content of a real clip from its file name (see the module doc).

    Raises
    ------
    InputError
        A name of no known source.
    """
    p = Path(path)
    stem = p.stem
    m = _BN.match(stem)
    if m:
        return ClipId("bandai_namco", f"bn:d{m.group(1)}:{m.group(3).lower()}", stem, m.group(2))
    m = _UCAL.match(stem)
    if m:
        return ClipId("ucalgary", f"ucalgary{int(m.group(1))}", stem, m.group(4).upper())
    m = _BZ.match(stem)
    if m:
        return ClipId("biomechzoo", m.group(1).upper(), stem, m.group(2).capitalize())
    m = _CMU.match(stem)
    if m:
        return ClipId("cmu", f"cmu{int(m.group(1)):02d}", stem, p.suffix.lstrip(".").lower())
    raise fail("path", "a file named as one of the real sources (Bandai-Namco, CMU, biomechZoo, UCalgary)", p.name,
               "See the module doc for the naming conventions.")


def ucalgary_trial(path: str | Path) -> dict[str, Any]:
    """Fields of a UCalgary trial name: ``subject`` (int), ``seq``, ``sex``, ``type`` (N/AR/AL), ``label``, ``side``."""
    m = _UCAL.match(Path(path).stem)
    if not m:
        raise fail("path", "a UCalgary trial (subjectN_Seq_K_Gen_X_GeometricPositions_TYPE.csv)", Path(path).name)
    kind = m.group(4).upper()
    return {"subject": int(m.group(1)), "seq": int(m.group(2)), "sex": m.group(3).upper(), "type": kind,
            "label": UCALGARY_LABELS[kind], "side": {"AR": "right", "AL": "left"}.get(kind)}


# --------------------------------------------------------------------------- leave-one-subject-out


def loso_splits(subjects: Sequence[str]) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Leave-one-subject-out folds: ``(held-out subject, train indices, test indices)``, subjects sorted.

    A fold whose training part would be empty is left out (a single subject has no fold).
    """
    subj = np.asarray([str(s) for s in subjects])
    out = []
    for s in sorted(set(subj.tolist())):
        test = np.flatnonzero(subj == s)
        train = np.flatnonzero(subj != s)
        if train.size:
            out.append((s, train, test))
    return out


def loso_predict(items: Sequence[Any], subjects: Sequence[str],
                 fit_predict: Callable[[list[Any], list[Any]], Sequence[Any]]) -> list[Any]:
    """Predictions of every item by a model fitted without its subject.

    ``fit_predict(train_items, test_items)`` returns one prediction per test
    item; the result is in the order of ``items`` (None for items of a
    subject that had no fold).
    """
    if len(items) != len(subjects):
        raise fail("subjects", f"one subject per item ({len(items)})", len(subjects))
    out: list[Any] = [None] * len(items)
    for _, train, test in loso_splits(subjects):
        preds = list(fit_predict([items[i] for i in train], [items[i] for i in test]))
        if len(preds) != len(test):
            raise fail("fit_predict", f"{len(test)} predictions", len(preds))
        for i, p in zip(test, preds):
            out[int(i)] = p
    return out


# --------------------------------------------------------------------------- reading results

_PROB_KEYS = ("probabilities", "probability", "class_probabilities")
_INTERVAL_SUFFIXES = ("_interval", "_interval_deg", "_ci90", "_ci")


def result_probability(res: Mapping[str, Any]) -> float | None:
    """The probability a result gives its own label, or None when it gives none.

    Read from ``res["probabilities"][label]`` (a class -> probability dict),
    ``res["probability"]`` (a float, or such a dict) or
    ``res["class_probabilities"]``. ``scores`` (D_k) are not read: they are
    not calibrated probabilities.
    """
    label = res.get("label")
    for key in _PROB_KEYS:
        v = res.get(key)
        if v is None:
            continue
        if isinstance(v, Mapping):
            if label in v:
                return float(v[label])
            return float(max(v.values())) if v else None
        return float(v)
    return None


def result_interval(res: Mapping[str, Any], name: str) -> tuple[float, float] | None:
    """The interval a result gives for parameter ``name`` (e.g. ``direction_deg``), or None.

    Read from ``res[name + suffix]`` for a suffix in ``_interval``,
    ``_interval_deg``, ``_ci90``, ``_ci`` (a ``(low, high)`` pair), else from
    ``res["intervals"][name]`` or ``res["uncertainty"][name]`` (a pair, or a
    half-width / standard deviation around ``res[name]``: a number is taken as
    the half-width).
    """
    for suf in _INTERVAL_SUFFIXES:
        v = res.get(name + suf)
        if v is not None:
            lo, hi = v
            return float(lo), float(hi)
    centre = res.get(name)
    for key in ("intervals", "uncertainty"):
        d = res.get(key)
        if isinstance(d, Mapping) and d.get(name) is not None:
            v = d[name]
            if isinstance(v, (int, float)):
                if centre is None:
                    return None
                return float(centre) - float(v), float(centre) + float(v)
            lo, hi = v
            return float(lo), float(hi)
    return None


# --------------------------------------------------------------------------- statistics


def accuracy(pred: Sequence[Any], true: Sequence[Any]) -> float:
    """Share of ``pred == true`` (NaN for no items)."""
    if len(pred) != len(true):
        raise fail("pred", f"one prediction per truth ({len(true)})", len(pred))
    if not len(pred):
        return float("nan")
    return float(np.mean([p == t for p, t in zip(pred, true)]))


def cluster_bootstrap_ci(values: Sequence[float], clusters: Sequence[Any], *, n_boot: int = 2000, level: float = 0.95,
                         seed: int = 0) -> tuple[float, float]:
    """Interval of a mean with whole clusters (subjects, clips) resampled with replacement.

    The renderings of one clip (or subject) are not independent, so the
    clusters, not the renderings, are resampled.
    """
    v = np.asarray(values, float)
    c = np.asarray([str(k) for k in clusters])
    if v.size != c.size:
        raise fail("clusters", f"one cluster per value ({v.size})", c.size)
    if not v.size:
        return float("nan"), float("nan")
    keys = sorted(set(c.tolist()))
    sums = np.array([v[c == k].sum() for k in keys])
    counts = np.array([(c == k).sum() for k in keys], float)
    pick = np.random.default_rng(seed).integers(0, len(keys), size=(int(n_boot), len(keys)))
    means = sums[pick].sum(1) / counts[pick].sum(1)
    a = (1.0 - level) / 2.0
    return float(np.quantile(means, a)), float(np.quantile(means, 1.0 - a))


def expected_calibration_error(confidence: Sequence[float], correct: Sequence[bool], n_bins: int = 10) -> float:
    """Expected calibration error of the top-class probability: ``sum_b n_b / n * |accuracy_b - confidence_b|``.

    Equal-width bins over [0, 1] (a confidence of exactly 1 falls in the last bin).
    """
    p = np.asarray(confidence, float)
    ok = np.asarray(correct, bool)
    if p.size != ok.size:
        raise fail("correct", f"one outcome per confidence ({p.size})", ok.size)
    if not p.size:
        return float("nan")
    if np.any((p < 0) | (p > 1)) or not np.all(np.isfinite(p)):
        raise fail("confidence", "probabilities in [0, 1]", f"values {p.min():.3g}..{p.max():.3g}")
    n_bins = check_number(n_bins, "n_bins", low=1, integer=True)
    b = np.minimum((p * n_bins).astype(int), n_bins - 1)
    ece = 0.0
    for k in range(n_bins):
        m = b == k
        if m.any():
            ece += m.mean() * abs(ok[m].mean() - p[m].mean())
    return float(ece)


def confident_wrong_rate(confidence: Sequence[float], correct: Sequence[bool], threshold: float = 0.9) -> float:
    """Share of all answers that are wrong and given with probability >= ``threshold``."""
    p = np.asarray(confidence, float)
    ok = np.asarray(correct, bool)
    if not p.size:
        return float("nan")
    return float(np.mean((p >= threshold) & ~ok))


def interval_coverage(intervals: Iterable[tuple[float, float] | None], truth: Sequence[float]) -> float:
    """Share of intervals ``(low, high)`` containing the truth (None intervals count as not covering)."""
    iv = list(intervals)
    t = np.asarray(truth, float)
    if len(iv) != t.size:
        raise fail("truth", f"one truth per interval ({len(iv)})", t.size)
    if not iv:
        return float("nan")
    return float(np.mean([i is not None and min(i) <= x <= max(i) for i, x in zip(iv, t)]))


def gain_fit(true: Sequence[float], est: Sequence[float]) -> dict[str, float]:
    """Least-squares line ``est = gain * true + offset`` (gain 1, offset 0: unbiased); NaN without spread."""
    t = np.asarray(true, float)
    e = np.asarray(est, float)
    ok = np.isfinite(t) & np.isfinite(e)
    t, e = t[ok], e[ok]
    if t.size < 2 or np.ptp(t) == 0:
        return {"gain": float("nan"), "offset": float("nan"), "n": int(t.size)}
    g, off = np.polyfit(t, e, 1)
    return {"gain": float(g), "offset": float(off), "n": int(t.size)}


def end_gain(true: Sequence[float], est: Sequence[float], end: float = 45.0) -> float:
    """The gain at the ends of the range: ``(mean est at +end - mean est at -end) / (2 end)`` (NaN if a side is missing).

    A model that reads +-45 deg as +-30 has an end gain of 0.67.
    """
    t = np.asarray(true, float)
    e = np.asarray(est, float)
    ok = np.isfinite(e)
    hi, lo = ok & np.isclose(t, end), ok & np.isclose(t, -end)
    if not hi.any() or not lo.any():
        return float("nan")
    return float((e[hi].mean() - e[lo].mean()) / (2.0 * end))


def rms(errors: Sequence[float]) -> float:
    """Root mean square of the finite values (NaN if none)."""
    e = np.asarray(errors, float)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e ** 2))) if e.size else float("nan")


def spearman(x: Sequence[float], y: Sequence[float]) -> float:
    """Spearman rank correlation (average ranks for ties; NaN when a side is constant or < 2 values)."""
    from scipy.stats import rankdata

    a = np.asarray(x, float)
    b = np.asarray(y, float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if a.size < 2 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    ra, rb = rankdata(a), rankdata(b)
    return float(np.corrcoef(ra, rb)[0, 1])


# --------------------------------------------------------------------------- clips


def frame_step(fps: float, target_fps: float) -> int:
    """Keep every k-th frame so a recording at ``fps`` plays at about ``target_fps`` (k >= 1)."""
    fps = check_number(fps, "fps", low=0, low_inclusive=False)
    target_fps = check_number(target_fps, "target_fps", low=0, low_inclusive=False)
    return max(1, int(round(fps / target_fps)))


def middle_window(n_frames: int, fps: float, max_seconds: float | None) -> slice:
    """The middle ``max_seconds`` of a clip of ``n_frames`` (all of it when shorter or ``max_seconds`` is None)."""
    if max_seconds is None:
        return slice(0, n_frames)
    keep = int(math.floor(max_seconds * fps)) + 1
    if keep >= n_frames:
        return slice(0, n_frames)
    start = (n_frames - keep) // 2
    return slice(start, start + keep)


# --------------------------------------------------------------------------- body and gait


def _horizontal_unit(v: np.ndarray) -> np.ndarray:
    h = np.array([v[0], 0.0, v[2]], float)
    n = np.linalg.norm(h)
    return h / n if n > 0 else np.array([1.0, 0.0, 0.0])


def body_gait_stats(joints3d: Any, fps: float) -> dict[str, float]:
    """Body proportions and gait measures of 3-D marker motion, lengths in hip-head units.

    ``hh`` is the mean 3-D hip-to-head distance. Segments: shoulder width
    (shoulder to shoulder), trunk (hip to the shoulder-line centre), neck-head
    (shoulder-line centre to head), upper arm, forearm, thigh (hip centre to
    knee), shank (knee to ankle), left and right averaged. Gait, along the
    mean horizontal travel direction ``u`` and the horizontal lateral ``l``:
    ``arm_swing`` = 5-95 % range of ``(wrist - hip) . u``, ``step_width`` =
    mean ``|(left ankle - right ankle) . l|``, ``speed`` in hh/s and m/s,
    ``hip_head_m`` the unit itself.

    Parameters
    ----------
    joints3d : array_like, shape (n_frames, N_MARKERS, 3)
        Metres, y up, marker order.
    fps : float
    """
    from .._validation import check_array
    from ..markers import N_MARKERS

    j = check_array(joints3d, "joints3d", (None, N_MARKERS, 3))
    if j.shape[0] < 2:
        raise fail("joints3d", "at least 2 frames", f"{j.shape[0]} frames")
    fps = check_number(fps, "fps", low=0, low_inclusive=False)
    I = MARKER_INDEX  # noqa: E741 - the markers module's own short name

    def dist(a: str, b: str) -> np.ndarray:
        return np.linalg.norm(j[:, I[a]] - j[:, I[b]], axis=1)

    hh = float(dist("head", "hip").mean())
    sc = 0.5 * (j[:, I["left_shoulder"]] + j[:, I["right_shoulder"]])
    both = lambda f: 0.5 * (f("left") + f("right"))  # noqa: E731
    hip = j[:, I["hip"]]
    u = _horizontal_unit(hip[-1] - hip[0])
    lat = np.cross(np.array([0.0, 1.0, 0.0]), u)
    swing = both(lambda s: float(np.subtract(*np.percentile((j[:, I[f"{s}_wrist"]] - hip) @ u, [95, 5]))))
    path = float(np.linalg.norm(np.diff(hip[:, [0, 2]], axis=0), axis=1).sum())
    duration = (j.shape[0] - 1) / fps
    return {
        "hip_head_m": hh,
        "shoulder_width_hh": float(dist("left_shoulder", "right_shoulder").mean()) / hh,
        "trunk_hh": float(np.linalg.norm(sc - hip, axis=1).mean()) / hh,
        "neck_head_hh": float(np.linalg.norm(j[:, I["head"]] - sc, axis=1).mean()) / hh,
        "upper_arm_hh": both(lambda s: float(dist(f"{s}_shoulder", f"{s}_elbow").mean())) / hh,
        "forearm_hh": both(lambda s: float(dist(f"{s}_elbow", f"{s}_wrist").mean())) / hh,
        "thigh_hh": both(lambda s: float(dist("hip", f"{s}_knee").mean())) / hh,
        "shank_hh": both(lambda s: float(dist(f"{s}_knee", f"{s}_ankle").mean())) / hh,
        "arm_swing_hh": swing / hh,
        "step_width_hh": float(np.abs((j[:, I["left_ankle"]] - j[:, I["right_ankle"]]) @ lat).mean()) / hh,
        "speed_hh_per_s": path / duration / hh,
        "speed_mps": path / duration,
    }


def summarise_stats(rows: Sequence[Mapping[str, float]]) -> dict[str, dict[str, float]]:
    """Per measure: ``mean``, ``sd``, ``min``, ``max``, ``n`` over rows (finite values only)."""
    keys = sorted({k for r in rows for k in r})
    out: dict[str, dict[str, float]] = {}
    for k in keys:
        v = np.array([r[k] for r in rows if k in r and r[k] is not None], float)
        v = v[np.isfinite(v)]
        if v.size:
            out[k] = {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                      "min": float(v.min()), "max": float(v.max()), "n": int(v.size)}
    return out
