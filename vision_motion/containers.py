"""Frozen data containers passed between the pipeline stages.

This module names the number of time steps per normalised gait cycle
(:data:`N_STEPS`); every other module refers to it instead of a literal.

Shapes (``P = N_MARKERS = 12`` body points, ``S = N_STEPS = 21`` steps):

- :class:`Trajectories` -- 2-D marker tracks from video: ``points (n_frames, P, 2)``
  in pixels (NaN where unknown), ``visible (n_frames, P)`` bool, ``fps``.
- :class:`Pattern` -- one normalised gait cycle: ``points (S, P, 2)`` in hip-head
  units, hip at the origin. The cycle is *closed*: row ``k`` is at phase
  ``k / (S - 1)``, so row 0 and row ``S - 1`` are the same posture (phase 0 and
  phase 1). This is the paper's grid: footnote 3's warp of ``t' = 1..21`` keeps
  both ends fixed, and the end-point constraints (eq. 7, 14) match first with
  first and last with last frame.
- :class:`Correspondence` -- spatio-temporal shifts against a reference (paper
  eq. 2-3): ``tau (S,)`` in steps, ``xi (S, P, 2)`` in hip-head units.

All arrays are copied and made read-only on construction, so a container can
be shared safely.
"""
from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._io import header_object, load_npz, save_npz, to_jsonable
from ._trig import trig_coefficients, trig_eval
from ._validation import check_array, check_number, fail
from .errors import InputError
from .markers import N_MARKERS

N_STEPS: int = 21
"""Number of time steps per normalised cycle (the paper's 21-step grid, closed:
the last step is phase 1, the same posture as the first)."""


def step_phases() -> np.ndarray:
    """Phase in [0, 1] of each of the ``N_STEPS`` rows of a pattern, shape (N_STEPS,)."""
    return np.linspace(0.0, 1.0, N_STEPS)


def cycle_at(points: Any, phases: Any) -> np.ndarray:
    """Evaluate a closed cycle at any phases by trigonometric interpolation.

    Parameters
    ----------
    points : array_like, shape (N_STEPS, ...)
        A closed cycle (row ``N_STEPS - 1`` repeats row 0), e.g. ``Pattern.points``.
    phases : array_like, shape (n,)
        Phases in cycles; values outside [0, 1) wrap around.

    Returns
    -------
    ndarray, shape (n, ...)
        The band-limited periodic interpolant through the ``N_STEPS - 1``
        distinct rows; exact at ``step_phases()``.
    """
    x = np.asarray(points, float)[: N_STEPS - 1]
    n = x.shape[0]
    ph = np.asarray(phases, float).reshape(-1)
    flat = trig_eval(trig_coefficients(x.reshape(n, -1)), ph * n, n)
    return flat.reshape(ph.shape + x.shape[1:])

SCHEMA_VERSION: int = 1
"""Version of the NPZ layout written by :func:`save` (bumped on change)."""


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, copy=True)
    arr.setflags(write=False)
    return arr


def _checked_frozen(arr: Any, param: str, shape: tuple[int, ...], dtype: Any = np.float64) -> np.ndarray:
    """A frozen private copy of ``arr`` checked as :func:`check_array` checks it; one copy for an array already right."""
    if isinstance(arr, np.ndarray) and arr.dtype == dtype and arr.shape == shape and (arr.dtype.kind != "f" or np.isfinite(arr).all()):
        return _frozen(arr)
    return _frozen(check_array(arr, param, shape, dtype=dtype))


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _mapping(m: Any, param: str) -> dict[Any, Any]:
    """A copy of a mapping (``None`` -> empty), or a clear error for anything else."""
    if m is None:
        return {}
    if not isinstance(m, Mapping):
        raise fail(param, "a mapping (dict)", type(m).__name__)
    return dict(m)


def _real(value: Any, param: str) -> float:
    """``float(value)`` for a real number (NaN and infinity allowed), a clear error for text or other objects."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise fail(param, "a number", repr(value))
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise fail(param, "a number", type(value).__name__) from exc


def _frame_size(size: Any) -> tuple[int, int]:
    """``(width, height)`` as ints from a pair of numbers of at least 1."""
    if isinstance(size, (str, bytes, Mapping)) or not hasattr(size, "__len__") or len(size) != 2:
        raise fail("frame_size", "a pair (width, height) of pixel counts, or None", repr(size) if isinstance(size, str) else type(size).__name__)
    w, h = (int(check_number(v, "frame_size", low=1)) for v in size)
    return w, h


def _meta(m: Mapping[str, Any] | None, param: str) -> dict[str, Any]:
    m = _mapping(m, param)
    try:
        json.dumps(m)  # plain JSON already (the common case: every replace() re-checks): no conversion needed
    except (TypeError, ValueError):
        try:
            json.dumps(to_jsonable(m))
        except (TypeError, ValueError) as exc:
            raise fail(param, "a JSON-serialisable mapping", type(m).__name__) from exc
    return m


@dataclass(frozen=True, eq=False)
class Trajectories:
    """2-D marker trajectories of one clip.

    Parameters
    ----------
    points : ndarray, shape (n_frames, N_MARKERS, 2), float64
        Image coordinates in pixels (x right, y down); NaN where unknown.
    visible : ndarray, shape (n_frames, N_MARKERS), bool
        True where the marker was observed in that frame.
    fps : float
        Frames per second of the source.
    frame_size : tuple of int (width, height) or None
        Size of the source frames, if known.
    filled : ndarray, shape (n_frames, N_MARKERS), bool, optional
        True where a missing sample was filled in by interpolation.
        Defaults to all False.
    meta : dict
        JSON-serialisable provenance (source file, tracker settings ...).
    """

    points: np.ndarray
    visible: np.ndarray
    fps: float
    frame_size: tuple[int, int] | None = None
    filled: np.ndarray | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = check_array(self.points, "points", (None, N_MARKERS, 2), allow_nan=True)
        n = pts.shape[0]
        vis = check_array(self.visible, "visible", (n, N_MARKERS), dtype=bool)
        filled = np.zeros((n, N_MARKERS), bool) if self.filled is None else check_array(self.filled, "filled", (n, N_MARKERS), dtype=bool)
        _set(self, "points", _frozen(pts))
        _set(self, "visible", _frozen(vis))
        _set(self, "filled", _frozen(filled))
        _set(self, "fps", check_number(self.fps, "fps", low=0, low_inclusive=False))
        if self.frame_size is not None:
            _set(self, "frame_size", _frame_size(self.frame_size))
        _set(self, "meta", _meta(self.meta, "meta"))

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.points.shape[0])

    def replace(self, **changes: Any) -> Trajectories:
        """Return a copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class Pattern:
    """One normalised gait cycle of the 12 points.

    Parameters
    ----------
    points : ndarray, shape (N_STEPS, N_MARKERS, 2), float64
        Hip-centred coordinates in hip-head units (x in the walking sense,
        y up); row ``k`` is at phase ``k / (N_STEPS - 1)`` of the closed cycle,
        so the last row repeats the first posture. No NaN.
    label : str or None
        Locomotion style (``"walk"``, ``"run"``, ``"limp"``, ``"march"`` ...).
    params : dict of str to float
        Known continuous parameters, e.g. ``direction_deg``, ``azimuth_deg``,
        ``elevation_deg``, ``march_degree``.
    meta : dict
        JSON-serialisable provenance (mirrored, Fourier residual ...).
    period_s : float or None
        Duration of the gait cycle in seconds (it feeds the model's cadence
        prior), or None when unknown. A ``meta["period_s"]`` (files saved
        before this field existed) is moved here when the field is not given.
    """

    points: np.ndarray
    label: str | None = None
    params: Mapping[str, float] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)
    period_s: float | None = None

    def __post_init__(self) -> None:
        _set(self, "points", _frozen(check_array(self.points, "points", (N_STEPS, N_MARKERS, 2))))
        if self.label is not None and not isinstance(self.label, str):
            raise fail("label", "a string or None", type(self.label).__name__)
        params = {str(k): check_number(v, f"params[{k!r}]") for k, v in _mapping(self.params, "params").items()}
        _set(self, "params", params)
        meta = _meta(self.meta, "meta")
        legacy = meta.pop("period_s", None)
        period = self.period_s if self.period_s is not None else legacy
        if period is not None:
            period = check_number(period, "period_s", low=0.0, low_inclusive=False,
                                  fix="Pass the cycle duration in seconds, or None when it is unknown.")
        _set(self, "period_s", period)
        _set(self, "meta", meta)

    def replace(self, **changes: Any) -> Pattern:
        """Return a copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class Correspondence:
    """Spatio-temporal correspondence of a pattern to a reference (paper eq. 2-3).

    ``pattern(t) = reference(t + tau(t)) + xi(t)`` on the ``N_STEPS`` grid.

    Parameters
    ----------
    tau : ndarray, shape (N_STEPS,), float64
        Temporal shifts in steps of the grid; ``t + tau(t)`` is non-decreasing
        and ``tau[0] = tau[-1] = 0`` (eq. 6-7).
    xi : ndarray, shape (N_STEPS, N_MARKERS, 2), float64
        Spatial shifts in hip-head units.
    cost : float
        Value of the discrete error functional (eq. 12) of the optimal path.
    path : ndarray, shape (N_STEPS,), int
        The discrete matching ``n'[n]``: reference step matched to pattern step ``n``.
    lam : float
        The space-time trade-off used (see :func:`vision_motion.correspond`).
    """

    tau: np.ndarray
    xi: np.ndarray
    cost: float = 0.0
    path: np.ndarray | None = None
    lam: float = float("nan")

    def __post_init__(self) -> None:
        _set(self, "tau", _checked_frozen(self.tau, "tau", (N_STEPS,)))
        _set(self, "xi", _checked_frozen(self.xi, "xi", (N_STEPS, N_MARKERS, 2)))
        path = np.arange(N_STEPS) if self.path is None else self.path
        _set(self, "path", _checked_frozen(path, "path", (N_STEPS,), dtype=np.int64))
        _set(self, "cost", _real(self.cost, "cost"))
        _set(self, "lam", _real(self.lam, "lam"))


_KINDS = {"trajectories": Trajectories, "pattern": Pattern, "correspondence": Correspondence}


def save(path: str | os.PathLike, obj: Trajectories | Pattern | Correspondence) -> Path:
    """Save a container as NPZ (arrays) with its scalar fields as an embedded JSON string.

    The file is written atomically and never uses pickle.
    """
    kind = next((k for k, cls in _KINDS.items() if isinstance(obj, cls)), None)
    if kind is None:
        raise fail("obj", "a Trajectories, Pattern or Correspondence", type(obj).__name__)
    arrays: dict[str, Any] = {}
    scalars: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            arrays[f.name] = value
        else:
            scalars[f.name] = value
    header = {"kind": kind, "schema_version": SCHEMA_VERSION, "fields": to_jsonable(scalars)}
    arrays["header_json"] = np.array(json.dumps(header, allow_nan=True))
    return save_npz(path, arrays)


_ARRAYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "trajectories": (("points", "visible"), ("filled",)),
    "pattern": (("points",), ()),
    "correspondence": (("tau", "xi"), ("path",)),
}
"""Per kind: the arrays a saved file must hold, and those it may hold."""

_SCALARS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "trajectories": (("fps",), ("frame_size", "meta")),
    "pattern": ((), ("label", "params", "meta", "period_s")),
    "correspondence": ((), ("cost", "lam")),
}
"""Per kind: the header fields a saved file must hold, and those it may hold."""


def _check_layout(what: str, found: set[str], spec: tuple[tuple[str, ...], tuple[str, ...]], path: Any, kind: str) -> None:
    required, optional = spec
    missing = [k for k in required if k not in found]
    extra = sorted(found - set(required) - set(optional))
    fix = "Recreate the file with vision-motion."
    if missing:
        raise fail("input", f"a {kind} file with the {what} {', '.join(required)}", f"{path} without {', '.join(missing)}", fix)
    if extra:
        raise fail("input", f"a {kind} file with only the {what} {', '.join(required + optional)}",
                   f"{path} with {', '.join(repr(k) for k in extra)}", fix)


def load(path: str | os.PathLike, kind: str | None = None) -> Trajectories | Pattern | Correspondence:
    """Load a container written by :func:`save`.

    Parameters
    ----------
    path : path-like
        The NPZ file.
    kind : {"trajectories", "pattern", "correspondence"}, optional
        Expected kind; a file of another kind raises a clear error.

    Raises
    ------
    InputError
        If the file is damaged, of another kind or version, or its header or
        arrays do not make a valid container; the message names the file and the field.
    """
    data = load_npz(path, "input", required=("header_json",))
    header = header_object(data.pop("header_json"), "input", str(path))
    file_kind, version, fields = header.get("kind"), header.get("schema_version"), header.get("fields")
    if not isinstance(file_kind, str) or isinstance(version, bool) or not isinstance(version, int) or not isinstance(fields, dict):
        raise fail("input", "a vision_motion NPZ with a valid header (kind, schema_version, fields)", str(path),
                   "Recreate the file with vision-motion.")
    if file_kind not in _KINDS:
        raise fail("input", "a vision_motion trajectories, pattern or correspondence file", f"kind {file_kind!r}")
    if kind is not None and file_kind != kind:
        raise fail("input", f"a {kind} file", f"a {file_kind} file ({path})", f"Pass a {kind} file (see 'vision-motion --help').")
    if version != SCHEMA_VERSION:
        raise fail("input", f"schema version {SCHEMA_VERSION}", f"version {version} ({path})", "Recreate the file with this version of vision-motion.")
    _check_layout("arrays", set(data), _ARRAYS[file_kind], path, file_kind)
    _check_layout("header fields", set(fields), _SCALARS[file_kind], path, file_kind)
    cls = _KINDS[file_kind]
    if isinstance(fields.get("frame_size"), list):
        fields["frame_size"] = tuple(fields["frame_size"])
    if "lam" in fields and fields["lam"] is None:
        fields["lam"] = float("nan")
    try:
        return cls(**data, **fields)
    except InputError as exc:
        raise fail("input", f"a valid {file_kind} file", f"{path}, whose {str(exc).rstrip('.')}",
                   "Recreate the file with vision-motion.") from exc
