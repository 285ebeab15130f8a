"""The typed result of :meth:`MorphableModel.analyse <vision_motion.model.MorphableModel.analyse>`."""
from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

ESTIMATED_PARAMS: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree")
"""Parameters :meth:`MorphableModel.estimate` reports (keys of its result, with ``label``)."""

INTERVAL_KEYS: tuple[str, ...] = tuple(f"{k}_interval" for k in ESTIMATED_PARAMS)
"""Keys of the parameters' intervals (``[lo, hi]`` or None), one per :data:`ESTIMATED_PARAMS`."""

STABLE_KEYS: tuple[str, ...] = ("label", "scores", "weights", *ESTIMATED_PARAMS)
"""The keys the JSON of ``analyse`` has always had, first in :data:`RESULT_KEYS`."""

CONFIDENCE_KEYS: tuple[str, ...] = ("probability", "probabilities", "fit_residual", "correspondence_cost", "fit_quality",
                                    "warnings", *INTERVAL_KEYS, "limp_probability", "asymmetry")
"""The keys of the confidence of a result, after the stable ones (see :class:`AnalysisResult`)."""

RESULT_KEYS: tuple[str, ...] = (*STABLE_KEYS, *CONFIDENCE_KEYS)
"""Keys of :meth:`AnalysisResult.to_dict` (the documented JSON of ``analyse``), in order."""


@dataclass(frozen=True, eq=False)
class AnalysisResult(Mapping):
    """Classification and estimation of one pattern, with its confidence.

    Also a read-only mapping over :data:`RESULT_KEYS` (``dict(result)`` and
    ``result["label"]`` work as on the dict this replaces); equal to any
    mapping with the same items.

    Attributes
    ----------
    label : str
        A style, or ``"unknown"`` when no ``D_k`` exceeds the threshold; a
        march whose ``march_degree_interval`` lies below the degrees the march
        class was trained on is a walk (:func:`~vision_motion.model.march_adjust`).
    scores : dict of str to float
        ``{class: D_k}``, summing to 1 (eq. 10, with the cadence prior).
    weights : dict of str to float
        ``{prototype name: MSRM weight c}`` (eq. 9).
    direction_deg, azimuth_deg, elevation_deg, march_degree : float or None
        The networks' estimates mixed over styles; None where the model has no
        network for it or the recognised style has none.
    probability : float or None
        Calibrated probability that the top class (``label``, or the top class
        of an ``"unknown"``) is right: the model's calibration on held-out
        patterns (:meth:`MorphableModel.calibrate`); None for an uncalibrated model.
    probabilities : dict of str to float or None
        ``{class: calibrated probability}`` (summing to 1); None when uncalibrated.
    fit_residual : float or None
        Relative residual of the eq. 8 fit of the pattern's correspondence
        field by the prototypes' fields (in units of their RMS field norm).
    correspondence_cost : float or None
        Cost of the correspondence of the pattern to the model's reference.
    fit_quality : float or None
        The larger of ``fit_residual`` and ``correspondence_cost`` divided by
        its 99th percentile over the training patterns: above 1 the pattern is
        outside the model's span (then ``warnings`` says so).
    warnings : tuple of str
        Why the result may be unreliable (outside the model's span, a hidden
        side rebuilt by symmetry on an asymmetric gait, ...); empty if none.
    direction_deg_interval, azimuth_deg_interval, elevation_deg_interval, march_degree_interval : list of float or None
        ``[lo, hi]``: nominal 90 % interval of the estimate (None where the
        estimate is None or the model has no held-out residuals for it).
    limp_probability : float or None
        Probability of a limp by the model's ``limp_detector_`` on the
        pattern's left/right asymmetry (None: the model has no detector). A
        walk with a high one is relabelled limp, an intermediate one lowers
        the probability of walk, a low one that of limp, each with a warning
        (:func:`~vision_motion.model.limp_adjust`).
    asymmetry : dict of str to float or None, or None
        The cues the detector read (:func:`vision_motion.symmetry.pattern_asymmetry`;
        None for a cue whose markers were rebuilt); None without a detector.
    """

    label: str
    scores: dict[str, float]
    weights: dict[str, float]
    direction_deg: float | None = None
    azimuth_deg: float | None = None
    elevation_deg: float | None = None
    march_degree: float | None = None
    probability: float | None = None
    probabilities: dict[str, float] | None = None
    fit_residual: float | None = None
    correspondence_cost: float | None = None
    fit_quality: float | None = None
    warnings: tuple[str, ...] = ()
    direction_deg_interval: list[float] | None = None
    azimuth_deg_interval: list[float] | None = None
    elevation_deg_interval: list[float] | None = None
    march_degree_interval: list[float] | None = None
    limp_probability: float | None = None
    asymmetry: dict[str, float | None] | None = None

    def __getitem__(self, key: str) -> Any:
        if key not in RESULT_KEYS:
            raise KeyError(key)
        return self._value(key)

    def __iter__(self) -> Iterator[str]:
        return iter(RESULT_KEYS)

    def __len__(self) -> int:
        return len(RESULT_KEYS)

    def _value(self, key: str) -> Any:
        v = getattr(self, key)
        if isinstance(v, dict):
            return dict(v)
        if isinstance(v, (list, tuple)):
            return list(v)
        return v

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON form: every key of :data:`RESULT_KEYS` (fresh dicts and lists)."""
        return {k: self._value(k) for k in RESULT_KEYS}

    def classification(self) -> dict[str, Any]:
        """``label``, ``scores``, ``weights`` and the confidence of the label, with ``limp_probability`` and ``asymmetry`` (what :meth:`MorphableModel.classify` returns)."""
        return {k: self._value(k) for k in ("label", "scores", "weights", "probability", "probabilities", "fit_residual",
                                            "correspondence_cost", "fit_quality", "warnings", "limp_probability", "asymmetry")}

    def estimates(self) -> dict[str, Any]:
        """``label``, the estimated parameters, their intervals, ``probability``, ``warnings`` and ``limp_probability`` (what :meth:`MorphableModel.estimate` returns)."""
        return {"label": self.label, **{k: getattr(self, k) for k in ESTIMATED_PARAMS},
                **{k: self._value(k) for k in (*INTERVAL_KEYS, "probability", "warnings", "limp_probability")}}
