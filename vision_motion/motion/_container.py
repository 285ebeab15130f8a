"""The 3-D motion container (:class:`Motion3D`), its NPZ file and the axis conversion every reader shares.

Frame of every :class:`Motion3D`: the project's world frame, metres, y up,
right-handed (x, y, z); for a walker heading +x its left side is -z. Readers
keep the recorded heading (the walk is not rotated to +x on import).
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

from .._io import header_object, load_npz, save_npz, to_jsonable
from .._validation import check_array, check_choice, check_number, fail
from ..markers import MARKER_NAMES, N_MARKERS

MOTION3D_KIND = "motion3d"
MOTION3D_SCHEMA_VERSION = 1


@dataclass(frozen=True, eq=False)
class Motion3D:
    """The 12 marker points of a motion-capture clip in the project's world frame.

    Parameters
    ----------
    joints3d : ndarray, shape (n_frames, N_MARKERS, 3), float64
        Point positions in metres; x, y, z with y up (the recorded heading is kept).
    fps : float
        Frames per second.
    skeleton : str
        Layout the points were taken from: ``"BN"``, ``"CMU-MAX"``, ``"CMU-MB"``
        (BVH), ``"CMU-ASF"`` (ASF/AMC), ``"PiG"`` (Plug-in Gait C3D),
        ``"kinect_v2"`` (joint table) or ``"custom"``.
    source : str
        Path of the file read (or ``""``).
    units : str
        Length unit of the file (e.g. ``"cm"``); :attr:`scale` converts it to metres.
    scale : float
        Metres per file unit that was applied.
    joint_names : tuple of str
        Joint (bone, marker or column) used for each marker point, in marker order;
        a point averaged from several markers names them joined by ``"+"``.
    meta : dict
        JSON-serialisable provenance: ``format``, ``credit``, ``licence``,
        ``source_db``, ``n_joints``, gait ``events`` (C3D) ...
    """

    joints3d: np.ndarray
    fps: float
    skeleton: str
    source: str = ""
    units: str = ""
    scale: float = 1.0
    joint_names: tuple[str, ...] = ()
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = check_array(self.joints3d, "joints3d", (None, N_MARKERS, 3))
        pts.setflags(write=False)
        object.__setattr__(self, "joints3d", pts)
        object.__setattr__(self, "fps", check_number(self.fps, "fps", low=0, low_inclusive=False))
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        object.__setattr__(self, "meta", dict(self.meta))

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.joints3d.shape[0])

    @property
    def duration(self) -> float:
        """Length of the clip in seconds, ``(n_frames - 1) / fps``."""
        return (self.n_frames - 1) / self.fps

    def replace(self, **changes: Any) -> Motion3D:
        """Return a copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


def to_world(points: np.ndarray, up: str = "y") -> np.ndarray:
    """Turn file axes into the project's frame (y up, right-handed).

    ``up="y"`` keeps the axes; ``up="z"`` maps a right-handed Z-up file's
    (x, y, z) to (x, z, -y).
    """
    check_choice(up, "up", ("y", "z"))
    pts = np.asarray(points, dtype=np.float64)
    if up == "y":
        return pts.copy()
    return np.stack([pts[..., 0], pts[..., 2], -pts[..., 1]], axis=-1)


def save_motion3d(path: str | os.PathLike, motion: Motion3D, *, summary: Mapping[str, Any] | None = None) -> Path:
    """Write a :class:`Motion3D` as NPZ (atomic, no pickle).

    Arrays: ``joints3d (n_frames, N_MARKERS, 3)`` metres, ``fps`` (scalar),
    ``names (N_MARKERS,)`` marker names, ``joint_names (N_MARKERS,)`` source
    joints, and ``header_json``: a JSON string with ``kind="motion3d"``,
    ``schema_version``, the scalar fields, ``meta`` and an optional ``summary``.
    """
    header = {
        "kind": MOTION3D_KIND,
        "schema_version": MOTION3D_SCHEMA_VERSION,
        "fields": {"skeleton": motion.skeleton, "source": motion.source, "units": motion.units, "scale": motion.scale, "meta": dict(motion.meta)},
        "summary": dict(summary or {}),
    }
    arrays = {
        "joints3d": motion.joints3d,
        "fps": np.float64(motion.fps),
        "names": np.array(MARKER_NAMES),
        "joint_names": np.array(motion.joint_names),
        "header_json": np.array(json.dumps(to_jsonable(header), allow_nan=False)),
    }
    return save_npz(path, arrays)


def load_motion3d(path: str | os.PathLike) -> Motion3D:
    """Read a file written by :func:`save_motion3d` (``vision-motion import-bvh``)."""
    data = load_npz(path, "input", required=("joints3d", "fps", "names", "header_json"))
    try:
        header = header_object(data["header_json"], "input", str(path))
        kind, fields = header["kind"], dict(header["fields"])
    except (ValueError, KeyError, TypeError) as exc:
        raise fail("input", "a motion3d NPZ with a valid header", str(path), "Recreate it with 'vision-motion import-bvh'.") from exc
    if kind != MOTION3D_KIND:
        raise fail("input", "a motion3d file (from 'vision-motion import-bvh')", f"a {kind} file ({path})")
    if tuple(str(n) for n in data["names"]) != MARKER_NAMES:
        raise fail("input", f"points in the order {', '.join(MARKER_NAMES)}", ", ".join(str(n) for n in data["names"]), "Recreate it with 'vision-motion import-bvh'.")
    joint_names = tuple(str(n) for n in data.get("joint_names", np.array([], dtype=str)))
    unknown = sorted(set(fields) - {f.name for f in dataclasses.fields(Motion3D)} | {"joints3d", "fps", "joint_names"} & set(fields))
    if unknown:
        raise fail("input", "a motion3d header with the fields of Motion3D", f"{path} (fields {', '.join(unknown)})",
                   "Recreate it with 'vision-motion import-motion'.")
    try:
        return Motion3D(joints3d=data["joints3d"], fps=float(data["fps"]), joint_names=joint_names, **fields)
    except (TypeError, ValueError) as exc:
        raise fail("input", "a motion3d file with valid fields", f"{path} ({exc})", "Recreate it with 'vision-motion import-motion'.") from exc
