"""The typed result of :meth:`MorphableModel.analyse <vision_motion.model.MorphableModel.analyse>`."""
from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

ESTIMATED_PARAMS: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree")
"""Parameters :meth:`MorphableModel.estimate` reports (keys of its result, with ``label``)."""

RESULT_KEYS: tuple[str, ...] = ("label", "scores", "weights", *ESTIMATED_PARAMS)
"""Keys of :meth:`AnalysisResult.to_dict` (the documented JSON of ``analyse``), in order."""


@dataclass(frozen=True, eq=False)
class AnalysisResult(Mapping):
    """Classification and estimation of one pattern.

    Also a read-only mapping over :data:`RESULT_KEYS` (``dict(result)`` and
    ``result["label"]`` work as on the dict this replaces); equal to any
    mapping with the same items.

    Attributes
    ----------
    label : str
        A style, or ``"unknown"`` when no ``D_k`` exceeds the threshold.
    scores : dict of str to float
        ``{class: D_k}``, summing to 1 (eq. 10, with the cadence prior).
    weights : dict of str to float
        ``{prototype name: MSRM weight c}`` (eq. 9).
    direction_deg, azimuth_deg, elevation_deg, march_degree : float or None
        The networks' estimates mixed over styles; None where the model has no
        network for it or the recognised style has none.
    """

    label: str
    scores: dict[str, float]
    weights: dict[str, float]
    direction_deg: float | None = None
    azimuth_deg: float | None = None
    elevation_deg: float | None = None
    march_degree: float | None = None

    def __getitem__(self, key: str) -> Any:
        if key not in RESULT_KEYS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(RESULT_KEYS)

    def __len__(self) -> int:
        return len(RESULT_KEYS)

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON form: ``label``, ``scores``, ``weights`` and every estimated parameter (fresh dicts)."""
        return {"label": self.label, "scores": dict(self.scores), "weights": dict(self.weights),
                **{k: getattr(self, k) for k in ESTIMATED_PARAMS}}

    def classification(self) -> dict[str, Any]:
        """``label``, ``scores`` and ``weights`` (what :meth:`MorphableModel.classify` returns)."""
        return {"label": self.label, "scores": dict(self.scores), "weights": dict(self.weights)}

    def estimates(self) -> dict[str, Any]:
        """``label`` and the estimated parameters (what :meth:`MorphableModel.estimate` returns)."""
        return {"label": self.label, **{k: getattr(self, k) for k in ESTIMATED_PARAMS}}
