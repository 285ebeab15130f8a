"""How natural a linear combination of prototypes is expected to look (Table I as a number, beyond the paper)."""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import check_number, fail
from ..containers import N_STEPS, Correspondence, Pattern
from ..markers import MARKER_NAMES, N_MARKERS, SKELETON_SEGMENTS
from ._api import combine, warp_arrays
from ._batch import CorrespondenceBatch, as_batch
from ._checks import DIM, check_upsample, check_weights, points

NATURALNESS_THRESHOLD: float = 0.035
"""Score (hip-head units) above which :func:`naturalness` flags a combination: it
separates the blends that Table I calls natural from those at very different
styles and views, calibrated on walker prototypes by ``scripts/paper/table1_naturalness.py``."""

_TRUNK_NAMES = (("head", "hip"), ("left_shoulder", "right_shoulder"))


def _segment_groups() -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Index pairs (S, 2) of the skeleton, a bool mask of the trunk segments, and their names."""
    segs = np.array(SKELETON_SEGMENTS, dtype=np.int64)
    names = [f"{MARKER_NAMES[a]}-{MARKER_NAMES[b]}" for a, b in SKELETON_SEGMENTS]
    trunk = np.array([(MARKER_NAMES[a], MARKER_NAMES[b]) in _TRUNK_NAMES for a, b in SKELETON_SEGMENTS])
    return segs, trunk, names


@dataclass(frozen=True)
class Naturalness(Mapping):
    """How natural a linear combination of prototypes is expected to look (see :func:`naturalness`).

    Also a read-only mapping of its fields (``dict(result)`` is JSON-serialisable).

    Attributes
    ----------
    score : float
        ``sqrt(limb * trunk)`` in hip-head units; larger = less natural.
    natural : bool
        ``score <= threshold``.
    limb, trunk : float
        Largest RMS deviation over time (hip-head units) of a limb (arm and
        leg segments) / trunk (head-hip, shoulder line) segment's projected
        length in the morph from the weighted, time-aligned lengths of the
        prototypes.
    threshold : float
    segments : dict of str to float
        The deviation of every skeleton segment (hip-head units).
    reason : str
        One line for people: the numbers behind the verdict and the involved prototypes.
    """

    score: float
    natural: bool
    limb: float
    trunk: float
    threshold: float
    segments: dict
    reason: str = ""

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    @staticmethod
    def _keys() -> tuple[str, ...]:
        return ("score", "natural", "limb", "trunk", "threshold", "segments", "reason")


def naturalness(reference: Pattern | np.ndarray, correspondences: CorrespondenceBatch | Sequence[Correspondence],
                weights: Any, *, labels: Sequence[str] | None = None, upsample: int | None = None,
                threshold: float = NATURALNESS_THRESHOLD) -> Naturalness:
    """Expected naturalness of ``synthesize(reference, correspondences, weights)`` (Table I, beyond the paper).

    The paper finds that blends of one style across views, and of different
    styles at one view, look natural, while different styles at very different
    views give "geometrical distortions, like periodic contractions of
    individual limbs" and a strange rotation of the upper body (section 5.3,
    Table I). This indicator measures exactly those distortions on the 21-step
    morph: every skeleton segment's projected length is compared with the
    weighted lengths of the involved prototypes at the corresponding times
    (each prototype's time aligned to the morph's through the temporal
    shifts). A style blend changes limb lengths (knee and elbow bends differ)
    but keeps the trunk; a view blend changes the trunk's projection (an
    intermediate view) but keeps the limbs; only when both change does the
    morph stop being the view of one body. The score is the geometric mean
    of the worst limb and the worst trunk deviation.

    Parameters
    ----------
    reference, correspondences, weights, upsample
        As for :func:`synthesize`.
    labels : sequence of str, optional
        Names of the prototypes, for the ``reason`` text.
    threshold : float, default NATURALNESS_THRESHOLD

    Returns
    -------
    Naturalness

    Examples
    --------
    >>> import numpy as np
    >>> from vision_motion import walker_pattern
    >>> from vision_motion.correspondence import centroid_reference, naturalness
    >>> protos = [walker_pattern("walk"), walker_pattern("run", azimuth=25.0, elevation=0.0),
    ...           walker_pattern("limp", azimuth=0.0, elevation=25.0)]
    >>> ref, batch = centroid_reference(protos)
    >>> naturalness(ref, batch, [0.0, 0.5, 0.5]).natural
    False
    """
    batch = as_batch(correspondences, upsample)
    ups = check_upsample(batch.upsample if upsample is None else upsample)
    threshold = check_number(threshold, "threshold", low=0.0)
    w = check_weights(weights, len(batch))
    names = [f"prototype {i}" for i in range(len(batch))] if labels is None else [str(v) for v in labels]
    if len(names) != len(batch):
        raise fail("labels", f"{len(batch)} names (one per prototype)", f"{len(names)} names")
    involved = " + ".join(f"{w[i]:g} {names[i]}" for i in np.flatnonzero(w != 0))
    ref = points(reference, "reference").reshape(N_STEPS, DIM)
    tau_c, xi_c = combine(batch, w)
    morph = warp_arrays(ref, tau_c, xi_c.reshape(N_STEPS, DIM), ups).reshape(N_STEPS, N_MARKERS, 2)
    protos = warp_arrays(ref, batch.tau, batch.xi.reshape(len(batch), N_STEPS, DIM), ups).reshape(-1, N_STEPS, N_MARKERS, 2)
    segs, trunk, seg_names = _segment_groups()

    def lengths(x: np.ndarray) -> np.ndarray:  # (..., N, P, 2) -> (..., N, S)
        return np.linalg.norm(x[..., segs[:, 1], :] - x[..., segs[:, 0], :], axis=-1)

    m = np.arange(N_STEPS, dtype=np.float64)
    u = m + tau_c  # reference time of each morph step
    used = np.flatnonzero(w != 0)
    expected = np.zeros((N_STEPS, segs.shape[0]))
    lp_all = lengths(protos)
    for p in used:  # loop over the few weighted prototypes, not over cells
        t_p = np.interp(u, m + batch.tau[p], m)  # prototype time at the same reference time
        lp = lp_all[p]
        expected += w[p] * np.stack([np.interp(t_p, m, lp[:, k]) for k in range(segs.shape[0])], axis=1)
    dev = np.sqrt(((lengths(morph) - expected) ** 2).mean(axis=0))  # hip-head units
    limb = float(dev[~trunk].max()) if (~trunk).any() else 0.0
    trunk_dev = float(dev[trunk].max()) if trunk.any() else 0.0
    score = float(np.sqrt(limb * trunk_dev))
    natural = bool(score <= threshold)
    verdict = "natural" if natural else "flagged: limbs and trunk both distorted (styles and views far apart)"
    reason = (f"{verdict}; score {score:.3f} (limb {limb:.3f} x trunk {trunk_dev:.3f} hip-head units) "
              f"{'<=' if natural else '>'} {threshold:g}: {involved}")
    return Naturalness(score=score, natural=natural, limb=limb, trunk=trunk_dev, threshold=threshold,
                       segments={n: float(d) for n, d in zip(seg_names, dev)}, reason=reason)
