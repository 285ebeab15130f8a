"""The batch container: correspondences of several patterns against one reference."""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import check_array, fail
from ..containers import N_STEPS, Correspondence
from ..markers import N_MARKERS
from ._checks import DEFAULT_UPSAMPLE


def _frozen(arr: np.ndarray) -> np.ndarray:
    """Make a fresh array (from check_array, which always copies) read-only and return it."""
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CorrespondenceBatch:
    """Correspondences of ``B`` patterns against one reference.

    Parameters
    ----------
    tau : ndarray, shape (B, N_STEPS)
        Temporal shifts in steps.
    xi : ndarray, shape (B, N_STEPS, N_MARKERS, 2)
        Spatial shifts in hip-head units.
    cost : ndarray, shape (B,)
        Discrete path cost (eq. 12) of every pattern.
    path : ndarray, shape (B, N_STEPS), int
        Discrete matching ``r[m]`` (reference step of pattern step ``m``).
    lam : float
        Space-time trade-off used.
    upsample : int
        Densification factor used (see :func:`~vision_motion.correspondence.correspond`).

    ``len(batch)`` is ``B``; ``batch[i]`` is the :class:`Correspondence` of
    pattern ``i``; ``batch[a:b]`` or ``batch[index_array]`` a sub-batch.
    """

    tau: np.ndarray
    xi: np.ndarray
    cost: np.ndarray
    path: np.ndarray
    lam: float = float("nan")
    upsample: int = 1

    def __post_init__(self) -> None:
        tau = check_array(self.tau, "tau", (None, N_STEPS))
        b = tau.shape[0]
        object.__setattr__(self, "tau", _frozen(tau))
        object.__setattr__(self, "xi", _frozen(check_array(self.xi, "xi", (b, N_STEPS, N_MARKERS, 2))))
        object.__setattr__(self, "cost", _frozen(check_array(self.cost, "cost", (b,), allow_nan=True)))
        object.__setattr__(self, "path", _frozen(check_array(self.path, "path", (b, N_STEPS), dtype=np.int64)))
        object.__setattr__(self, "lam", float(self.lam))
        object.__setattr__(self, "upsample", int(self.upsample))

    def __len__(self) -> int:
        return int(self.tau.shape[0])

    def __getitem__(self, index: Any) -> Correspondence | CorrespondenceBatch:
        if isinstance(index, (int, np.integer)):
            i = int(index)
            if not -len(self) <= i < len(self):
                raise IndexError(f"correspondence index {i} out of range for a batch of {len(self)}")
            return Correspondence(tau=self.tau[i], xi=self.xi[i], cost=float(self.cost[i]), path=self.path[i], lam=self.lam)
        return dataclasses.replace(self, tau=self.tau[index], xi=self.xi[index], cost=self.cost[index], path=self.path[index])

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @classmethod
    def from_list(cls, correspondences: Sequence[Correspondence], upsample: int | None = None) -> CorrespondenceBatch:
        """Stack single :class:`Correspondence` objects into a batch."""
        corrs = list(correspondences)
        if not corrs or not all(isinstance(c, Correspondence) for c in corrs):
            raise fail("correspondences", "a non-empty sequence of Correspondence", type(correspondences).__name__)
        return cls(
            tau=np.stack([c.tau for c in corrs]),
            xi=np.stack([c.xi for c in corrs]),
            cost=np.array([c.cost for c in corrs]),
            path=np.stack([c.path for c in corrs]),
            lam=corrs[0].lam,
            upsample=DEFAULT_UPSAMPLE if upsample is None else upsample,
        )


def as_batch(correspondences: Any, upsample: int | None) -> CorrespondenceBatch:
    """A CorrespondenceBatch of a batch, one Correspondence or a list of them."""
    if isinstance(correspondences, CorrespondenceBatch):
        return correspondences
    if isinstance(correspondences, Correspondence):
        correspondences = [correspondences]
    if isinstance(correspondences, (list, tuple)) and correspondences and all(isinstance(c, Correspondence) for c in correspondences):
        return CorrespondenceBatch.from_list(correspondences, upsample=upsample)
    raise fail("correspondences", "a CorrespondenceBatch or a non-empty list of Correspondence", type(correspondences).__name__)
