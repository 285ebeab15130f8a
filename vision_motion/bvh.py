"""Motion capture (BVH) import: parse, forward kinematics, the 12 marker points.

A BVH file has a ``HIERARCHY`` (joints with an ``OFFSET`` from their parent and
a list of ``CHANNELS``) and a ``MOTION`` block (one line of channel values per
frame). This module reads both (:func:`parse_bvh`), computes world joint
positions (:func:`forward_kinematics`) and picks the joints that play the 12
marker points of :mod:`vision_motion.markers` (:func:`read_bvh`).

Conventions (those of the common BVH readers, checked on the Bandai-Namco and
CMU files against ``bvhio``):

- Rotation channels are applied in the order written in the file, as
  *intrinsic* rotations: ``CHANNELS 6 ... Zrotation Xrotation Yrotation`` gives
  the local rotation ``R = Rz(a) @ Rx(b) @ Ry(c)`` (scipy's
  ``Rotation.from_euler("ZXY", [a, b, c], degrees=True)``). Each joint has its
  own order.
- A joint's local translation is its ``OFFSET``, except on the axes that have a
  position channel, where the channel value replaces it (so the root's
  position channels are its world position, and the Bandai-Namco joints whose
  position channels repeat their OFFSET come out unchanged).
- World position of a joint = parent position + parent world rotation @ local
  translation; world rotation = parent world rotation @ local rotation.

Output frame: the project's world frame, metres, y up, right-handed (x, y, z);
for a walker heading +x its left side is -z. BVH files are Y-up and
right-handed like this frame, so import only rescales them (``up="z"``
converts a Z-up file). The recorded heading is kept: the walk is NOT rotated
to +x on import. :func:`estimate_heading` gives the travel direction and the
facing over time, :func:`rotate_yaw` turns a clip about the vertical.

Yaw angles in this module are rotations about +y in degrees, counter-clockwise
seen from above, 0 = +x: positive = toward the performer's LEFT (a left turn).
The camera's ``direction_deg`` (toward the camera at +z) is ``-yaw``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._io import load_npz, save_npz, to_jsonable
from ._log import get_logger
from ._validation import check_array, check_choice, check_input_file, check_number, fail
from .markers import HIP, MARKER_INDEX, MARKER_NAMES, N_MARKERS

log = get_logger("bvh")

_AXES = {"X": 0, "Y": 1, "Z": 2}
_CHANNEL_NAMES = tuple(f"{a}{kind}" for kind in ("position", "rotation") for a in "XYZ")

BN = "BN"
CMU_MAX = "CMU-MAX"

SKELETONS: dict[str, dict[str, str]] = {
    BN: {
        "head": "Head",
        "left_shoulder": "UpperArm_L",
        "right_shoulder": "UpperArm_R",
        "left_elbow": "LowerArm_L",
        "right_elbow": "LowerArm_R",
        "left_wrist": "Hand_L",
        "right_wrist": "Hand_R",
        "hip": "Hips",
        "left_knee": "LowerLeg_L",
        "right_knee": "LowerLeg_R",
        "left_ankle": "Foot_L",
        "right_ankle": "Foot_R",
    },
    CMU_MAX: {
        "head": "Head",
        "left_shoulder": "LeftShoulder",
        "right_shoulder": "RightShoulder",
        "left_elbow": "LeftElbow",
        "right_elbow": "RightElbow",
        "left_wrist": "LeftWrist",
        "right_wrist": "RightWrist",
        "hip": "Hips",
        "left_knee": "LeftKnee",
        "right_knee": "RightKnee",
        "left_ankle": "LeftAnkle",
        "right_ankle": "RightAnkle",
    },
}
"""BVH joint name of each marker point, per known skeleton (see ../shared/mocap/README.md)."""

CMU_UNIT_M: float = 0.0254 / 0.45
"""One CMU unit in metres (1/0.45 inch, about 0.0564 m)."""

SKELETON_UNITS: dict[str, tuple[str, float]] = {BN: ("cm", 0.01), CMU_MAX: ("CMU units (1/0.45 inch)", CMU_UNIT_M)}
"""Unit name and metres per file unit of each known skeleton."""

SKELETON_CREDITS: dict[str, dict[str, str]] = {
    BN: {
        "source": "Bandai-Namco Research Motion Dataset (github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset)",
        "licence": "CC BY-NC 4.0 (attribution, non-commercial use)",
        "credit": (
            "Bandai-Namco Research Motion Dataset, CC BY-NC 4.0. Kobayashi et al., \"Motion Capture Dataset for "
            "Practical Use of AI-based Motion Editing and Stylization\", arXiv:2306.08861 (2023)."
        ),
    },
    CMU_MAX: {
        "source": "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu), 3dsMax-friendly BVH conversion",
        "licence": "CMU terms: free for research and commercial use; the data may not be resold",
        "credit": (
            "The data used in this project was obtained from mocap.cs.cmu.edu. "
            "The database was created with funding from NSF EIA-0196217."
        ),
    },
}
"""Source, licence and credit line of each known skeleton's database (keep them wherever the files are used)."""


# --------------------------------------------------------------------------- containers


@dataclass(frozen=True, eq=False)
class BvhJoint:
    """One joint of a BVH hierarchy.

    Parameters
    ----------
    name : str
        Joint name as written in the file.
    parent : int
        Index of the parent joint, -1 for a root.
    offset : tuple of 3 float
        OFFSET from the parent, in file units.
    channels : tuple of str
        Channel names in file order (``"Xposition"``, ``"Zrotation"`` ...).
    end_site : tuple of 3 float or None
        OFFSET of the joint's ``End Site``, if it has one.
    """

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    end_site: tuple[float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class BvhData:
    """A parsed BVH file: the hierarchy and the motion.

    Parameters
    ----------
    joints : tuple of BvhJoint
        Joints in file order (a parent always comes before its children).
    frame_time : float
        Seconds per frame (``Frame Time:``).
    motion : ndarray, shape (n_frames, n_channels), float64
        Channel values per frame, channels in file order (joint by joint).
    """

    joints: tuple[BvhJoint, ...]
    frame_time: float
    motion: np.ndarray

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.motion.shape[0])

    @property
    def fps(self) -> float:
        """Frames per second: 1 / frame_time, rounded to a whole number when within 0.01 % of one.

        Files store the frame time with a few digits (``0.0333333``, ``.0083333``),
        which would otherwise give 30.00003 or 120.0005 fps.
        """
        f = 1.0 / self.frame_time
        return float(round(f)) if abs(f - round(f)) <= 1e-4 * f else f

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in file order."""
        return tuple(j.name for j in self.joints)

    def channel_start(self) -> np.ndarray:
        """Index of each joint's first column in :attr:`motion`, shape (n_joints,)."""
        counts = [len(j.channels) for j in self.joints]
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)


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
        ``"BN"``, ``"CMU-MAX"`` or ``"custom"``.
    source : str
        Path of the BVH file (or ``""``).
    units : str
        Length unit of the file (e.g. ``"cm"``); :attr:`scale` converts it to metres.
    scale : float
        Metres per file unit that was applied.
    joint_names : tuple of str
        BVH joint used for each marker point, in marker order.
    meta : dict
        JSON-serialisable provenance: ``credit``, ``licence``, ``source_db``, ``n_joints`` ...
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


# --------------------------------------------------------------------------- parsing


class _Tokens:
    """Whitespace tokens of the HIERARCHY block with a cursor."""

    def __init__(self, text: str, source: str) -> None:
        self.tok = text.split()
        self.i = 0
        self.source = source

    def next(self, what: str) -> str:
        if self.i >= len(self.tok):
            raise fail(self.source, what, "the end of the HIERARCHY block", "The file is truncated or not a BVH file.")
        t = self.tok[self.i]
        self.i += 1
        return t

    def expect(self, word: str) -> None:
        t = self.next(repr(word))
        if t != word:
            raise fail(self.source, repr(word), repr(t), "The HIERARCHY block is malformed.")

    def floats(self, n: int, what: str) -> tuple[float, ...]:
        vals = []
        for _ in range(n):
            t = self.next(what)
            try:
                vals.append(float(t))
            except ValueError:
                raise fail(self.source, what, repr(t), "The HIERARCHY block is malformed.") from None
        return tuple(vals)


def _parse_joint(tk: _Tokens, name: str, parent: int, out: list[BvhJoint]) -> None:
    tk.expect("{")
    tk.expect("OFFSET")
    offset = tk.floats(3, f"3 numbers after OFFSET of joint {name!r}")
    tk.expect("CHANNELS")
    count_tok = tk.next(f"a channel count after CHANNELS of joint {name!r}")
    if not count_tok.isdigit():
        raise fail(tk.source, f"a channel count after CHANNELS of joint {name!r}", repr(count_tok), "The HIERARCHY block is malformed.")
    channels = tuple(tk.next(f"{count_tok} channel names for joint {name!r}") for _ in range(int(count_tok)))
    bad = [c for c in channels if c not in _CHANNEL_NAMES]
    if bad:
        raise fail(
            tk.source,
            f"{count_tok} channel names of {', '.join(_CHANNEL_NAMES)} for joint {name!r}",
            f"{bad[0]!r}",
            "The CHANNELS count does not match the names that follow, or a channel name is misspelt.",
        )
    if len(set(channels)) != len(channels):
        raise fail(tk.source, f"distinct channels for joint {name!r}", " ".join(channels), "Each channel may appear once.")
    index = len(out)
    out.append(BvhJoint(name, parent, offset, channels))  # type: ignore[arg-type]
    while True:
        t = tk.next(f"JOINT, End Site or '}}' in joint {name!r}")
        if t == "}":
            return
        if t == "JOINT":
            _parse_joint(tk, tk.next("a joint name after JOINT"), index, out)
        elif t == "End":
            tk.expect("Site")
            tk.expect("{")
            tk.expect("OFFSET")
            end = tk.floats(3, f"3 numbers after OFFSET of the End Site of {name!r}")
            tk.expect("}")
            out[index] = dataclasses.replace(out[index], end_site=end)
        else:
            raise fail(tk.source, f"JOINT, End Site or '}}' in joint {name!r}", repr(t), "The HIERARCHY block is malformed.")


def _parse_header_value(line: str, key: str, source: str) -> str:
    if not line.startswith(key):
        raise fail(source, f"a {key!r} line in the MOTION block", repr(line[:40]), "The MOTION block is malformed.")
    return line[len(key):].strip()


def parse_bvh(text: str, *, source: str = "BVH text") -> BvhData:
    """Parse the text of a BVH file.

    Parameters
    ----------
    text : str
        The whole file.
    source : str
        Name used in error messages (the file path).

    Returns
    -------
    BvhData
        Joints (file order), frame time in seconds, motion ``(n_frames, n_channels)``.

    Raises
    ------
    InputError
        If the text is not a BVH file, the hierarchy is malformed, the motion
        has zero frames, fewer frames than ``Frames:`` says, or a frame line
        with the wrong number of values.
    """
    head, sep, motion_text = text.partition("MOTION")
    stripped = head.lstrip()
    if not stripped.startswith("HIERARCHY"):
        raise fail(source, "a BVH file starting with 'HIERARCHY'", repr(stripped[:20]), "Is this a BVH motion-capture file?")
    if not sep:
        raise fail(source, "a MOTION block after the HIERARCHY", "no 'MOTION' line", "The file is truncated or not a BVH file.")
    tk = _Tokens(stripped[len("HIERARCHY"):], source)
    joints: list[BvhJoint] = []
    while tk.i < len(tk.tok):
        tk.expect("ROOT")
        _parse_joint(tk, tk.next("a joint name after ROOT"), -1, joints)
    if not joints:
        raise fail(source, "at least one ROOT joint", "an empty HIERARCHY", "The file is truncated or not a BVH file.")
    n_channels = sum(len(j.channels) for j in joints)
    motion = _parse_motion(motion_text, n_channels, source)
    return BvhData(tuple(joints), motion[0], motion[1])


def _parse_motion(text: str, n_channels: int, source: str) -> tuple[float, np.ndarray]:
    lines = [ln.strip() for ln in text.splitlines()]
    lines = [ln for ln in lines if ln]
    if len(lines) < 2:
        raise fail(source, "'Frames:' and 'Frame Time:' lines after MOTION", "the end of the file", "The file is truncated.")
    frames_s = _parse_header_value(lines[0], "Frames:", source)
    time_s = _parse_header_value(lines[1], "Frame Time:", source)
    try:
        n_frames = int(frames_s)
        frame_time = float(time_s)
    except ValueError:
        raise fail(source, "a whole number after 'Frames:' and a number after 'Frame Time:'", f"{frames_s!r} and {time_s!r}", "The MOTION block is malformed.") from None
    if n_frames <= 0:
        raise fail(source, "at least one frame of motion", f"Frames: {n_frames}", "The clip is empty; export it again with its frames.")
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise fail(source, "a positive 'Frame Time:' in seconds", time_s, "The MOTION block is malformed.")
    rows = [ln.split() for ln in lines[2:]]
    for k, row in enumerate(rows[:n_frames]):
        if len(row) != n_channels:
            if k == len(rows) - 1 and len(row) < n_channels and len(rows) <= n_frames:
                break  # a cut-off last line: reported as truncation below
            raise fail(
                source,
                f"{n_channels} values per frame (the sum of the CHANNELS counts)",
                f"{len(row)} values in frame {k + 1}",
                "The HIERARCHY and MOTION blocks do not match; the file is corrupt.",
            )
    complete = sum(1 for row in rows[:n_frames] if len(row) == n_channels)
    if complete < n_frames:
        raise fail(
            source,
            f"{n_frames} frames of motion (as 'Frames:' says)",
            f"only {complete} complete frames",
            "The file is truncated; copy or export it again.",
        )
    if len(rows) > n_frames:
        log.warning("%s: %d lines after the %d frames that 'Frames:' announces are ignored", source, len(rows) - n_frames, n_frames)
    try:
        motion = np.array(rows[:n_frames], dtype=np.float64)
    except ValueError:
        raise fail(source, "numbers in the MOTION block", "a non-numeric value", "The file is corrupt.") from None
    if not np.isfinite(motion).all():
        raise fail(source, "finite numbers in the MOTION block", "NaN or infinite values", "The file is corrupt.")
    return frame_time, motion


# --------------------------------------------------------------------------- kinematics


def axis_rotation(axis: str, angle_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices about one coordinate axis.

    Parameters
    ----------
    axis : {"X", "Y", "Z"}
    angle_deg : ndarray, shape (n,)
        Angles in degrees (right-hand rule).

    Returns
    -------
    ndarray, shape (n, 3, 3)
    """
    a = np.deg2rad(np.asarray(angle_deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    i = _AXES[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    r = np.zeros(a.shape + (3, 3))
    r[..., i, i] = 1.0
    r[..., j, j] = c
    r[..., k, k] = c
    r[..., j, k] = -s
    r[..., k, j] = s
    return r


def local_transforms(bvh: BvhData) -> tuple[np.ndarray, np.ndarray]:
    """Local rotation and translation of every joint in every frame.

    Returns
    -------
    rotations : ndarray, shape (n_frames, n_joints, 3, 3)
        Product of the joint's rotation channels in file order (intrinsic).
    translations : ndarray, shape (n_frames, n_joints, 3)
        OFFSET, replaced by the position channels where the joint has them (file units).
    """
    n, nj = bvh.n_frames, len(bvh.joints)
    rot = np.broadcast_to(np.eye(3), (n, nj, 3, 3)).copy()
    trans = np.empty((n, nj, 3))
    for j, (joint, start) in enumerate(zip(bvh.joints, bvh.channel_start())):
        trans[:, j] = joint.offset
        for c, ch in enumerate(joint.channels):
            values = bvh.motion[:, start + c]
            axis = _AXES[ch[0]]
            if ch.endswith("position"):
                trans[:, j, axis] = values
            else:
                rot[:, j] = rot[:, j] @ axis_rotation(ch[0], values)
    return rot, trans


def forward_kinematics(bvh: BvhData, *, end_sites: bool = False) -> np.ndarray:
    """World positions of all joints in all frames (file units and axes).

    Parameters
    ----------
    bvh : BvhData
        A parsed file (:func:`parse_bvh`).
    end_sites : bool, default False
        Also return the End Site positions, appended after the joints in the
        order of the joints that have one.

    Returns
    -------
    ndarray, shape (n_frames, n_joints [+ n_end_sites], 3)
    """
    rot, trans = local_transforms(bvh)
    n, nj = bvh.n_frames, len(bvh.joints)
    wrot = np.empty_like(rot)
    wpos = np.empty((n, nj, 3))
    for j, joint in enumerate(bvh.joints):
        p = joint.parent
        if p < 0:
            wrot[:, j] = rot[:, j]
            wpos[:, j] = trans[:, j]
        else:
            wrot[:, j] = wrot[:, p] @ rot[:, j]
            wpos[:, j] = wpos[:, p] + np.einsum("nab,nb->na", wrot[:, p], trans[:, j])
    if not end_sites:
        return wpos
    ends = [wpos[:, j] + wrot[:, j] @ np.asarray(jt.end_site) for j, jt in enumerate(bvh.joints) if jt.end_site is not None]
    return np.concatenate([wpos, np.stack(ends, axis=1)], axis=1) if ends else wpos


# --------------------------------------------------------------------------- skeletons


def detect_skeleton(names: tuple[str, ...] | list[str], *, source: str = "BVH file") -> str:
    """Name of the known skeleton whose 12 joints are all present (``"BN"`` before ``"CMU-MAX"``).

    Raises
    ------
    InputError
        If no known skeleton matches; the message names each skeleton's missing joints.
    """
    have = set(names)
    missing = {}
    for sk, mapping in SKELETONS.items():
        miss = [j for j in mapping.values() if j not in have]
        if not miss:
            return sk
        missing[sk] = miss
    got = "; ".join(f"{sk} lacks {', '.join(m)}" for sk, m in missing.items())
    raise fail(
        f"{source} skeleton",
        f"the joints of a known skeleton ({', '.join(SKELETONS)})",
        f"a skeleton of which {got}",
        "Pass skeleton={marker point: joint name} (and scale=metres per unit) for other skeletons.",
    )


def _resolve_mapping(skeleton: str | Mapping[str, str], names: tuple[str, ...], source: str) -> tuple[str, dict[str, str]]:
    if isinstance(skeleton, Mapping):
        mapping = {str(k): str(v) for k, v in skeleton.items()}
        bad_keys = sorted(set(mapping) ^ set(MARKER_NAMES))
        if bad_keys:
            raise fail("skeleton", f"a mapping with exactly the keys {', '.join(MARKER_NAMES)}", f"a mapping with extra or missing keys {', '.join(bad_keys)}", "Map every marker point to one joint name.")
        name = "custom"
    else:
        check_choice(skeleton, "skeleton", ("auto", *SKELETONS), "Use 'auto', 'BN', 'CMU-MAX' or a dict {marker point: joint name}.")
        name = detect_skeleton(names, source=source) if skeleton == "auto" else skeleton
        mapping = SKELETONS[name]
    missing = [v for v in mapping.values() if v not in names]
    if missing:
        raise fail(f"{source} skeleton", f"the joints of the {name} skeleton", f"a file without {', '.join(missing)}", "Check the skeleton option or pass a joint mapping.")
    return name, mapping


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


def motion_from_bvh(
    bvh: BvhData,
    *,
    skeleton: str | Mapping[str, str] = "auto",
    scale: float | None = None,
    up: str = "y",
    head_offset_m: float = 0.0,
    source: str = "",
) -> Motion3D:
    """Build the 12-point :class:`Motion3D` of a parsed BVH (pure; see :func:`read_bvh`)."""
    label = source or "BVH data"
    head_offset_m = check_number(head_offset_m, "head_offset_m", low=-0.5, high=0.5)
    name, mapping = _resolve_mapping(skeleton, bvh.names, label)
    if scale is None:
        if name not in SKELETON_UNITS:
            raise fail("scale", "metres per file unit for a custom skeleton", None, "Pass scale=0.01 for centimetres, 0.0254 for inches ...")
        units, scale = SKELETON_UNITS[name]
    else:
        scale = check_number(scale, "scale", low=0, low_inclusive=False)
        units = f"{scale:g} m"
    index = {n: i for i, n in enumerate(bvh.names)}
    cols = [index[mapping[m]] for m in MARKER_NAMES]
    fk = forward_kinematics(bvh) * scale
    world = fk[:, cols]
    if head_offset_m:
        head_j = index[mapping["head"]]
        parent = bvh.joints[head_j].parent
        bone = fk[:, head_j] - fk[:, parent] if parent >= 0 else np.zeros_like(world[:, 0])
        length = np.linalg.norm(bone, axis=1, keepdims=True)
        if parent < 0 or float(length.min()) < 1e-6:
            raise fail("head_offset_m", "a head joint with a parent bone of non-zero length", f"joint {mapping['head']!r}", "Use head_offset_m=0 or map the head to another joint.")
        world[:, MARKER_INDEX["head"]] += head_offset_m * bone / length
    meta: dict[str, Any] = {"n_joints": len(bvh.joints), "up_axis_in_file": up, "frame_time_s": bvh.frame_time, "head_offset_m": head_offset_m}
    meta.update(SKELETON_CREDITS.get(name, {}))
    return Motion3D(
        joints3d=to_world(world, up),
        fps=bvh.fps,
        skeleton=name,
        source=source,
        units=units,
        scale=float(scale),
        joint_names=tuple(mapping[m] for m in MARKER_NAMES),
        meta=meta,
    )


def read_bvh(
    path: str | os.PathLike,
    *,
    skeleton: str | Mapping[str, str] = "auto",
    scale: float | None = None,
    up: str = "y",
    head_offset_m: float = 0.0,
) -> Motion3D:
    """Read a BVH file as the 12 marker points in metres, project frame, recorded heading kept.

    Parameters
    ----------
    path : path-like
        The ``.bvh`` file.
    skeleton : {"auto", "BN", "CMU-MAX"} or dict
        Which joints play the 12 points. ``"auto"`` detects the skeleton from the
        joint names; a dict ``{marker point name: BVH joint name}`` (all of
        :data:`~vision_motion.markers.MARKER_NAMES`) handles other skeletons.
    scale : float, optional
        Metres per file unit. Default: 0.01 for BN (centimetres),
        :data:`CMU_UNIT_M` for CMU-MAX; required for a custom mapping.
    up : {"y", "z"}
        Up axis of the file (both known skeletons are Y-up).
    head_offset_m : float, default 0
        Move the head point this far (metres) beyond the head joint along the
        bone from its parent (neck) to it. The ``Head`` joint of both known
        skeletons sits at the base of the skull, 0.47 m (BN) or 0.40 m (CMU-MAX)
        above ``Hips``; the synthetic walker's head marker is the head centre,
        0.70 m above its hip. About 0.1 m reaches the head centre.

    Returns
    -------
    Motion3D
        ``joints3d (n_frames, N_MARKERS, 3)`` in metres; ``meta["credit"]`` holds
        the credit line of the source database for the known skeletons.

    Raises
    ------
    InputError
        Missing or empty file, not a BVH file, truncated or malformed motion,
        zero frames, unknown skeleton.
    """
    p = check_input_file(path, "path", what="BVH file")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise fail(str(p), "a BVH text file", "binary data", "Is this a BVH motion-capture file?") from None
    bvh = parse_bvh(text, source=str(p))
    motion = motion_from_bvh(bvh, skeleton=skeleton, scale=scale, up=up, head_offset_m=head_offset_m, source=str(p))
    log.info("%s: %s skeleton, %d frames at %.4g fps", p, motion.skeleton, motion.n_frames, motion.fps)
    return motion


# --------------------------------------------------------------------------- NPZ files

MOTION3D_KIND = "motion3d"
MOTION3D_SCHEMA_VERSION = 1


def save_motion3d(path: str | os.PathLike, motion: Motion3D, *, summary: Mapping[str, Any] | None = None) -> Path:
    """Write a :class:`Motion3D` as NPZ (atomic, no pickle).

    Arrays: ``joints3d (n_frames, N_MARKERS, 3)`` metres, ``fps`` (scalar),
    ``names (N_MARKERS,)`` marker names, ``joint_names (N_MARKERS,)`` BVH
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
        header = json.loads(str(data["header_json"]))
        kind, fields = header["kind"], dict(header["fields"])
    except (ValueError, KeyError, TypeError) as exc:
        raise fail("input", "a motion3d NPZ with a valid header", str(path), "Recreate it with 'vision-motion import-bvh'.") from exc
    if kind != MOTION3D_KIND:
        raise fail("input", "a motion3d file (from 'vision-motion import-bvh')", f"a {kind} file ({path})")
    if tuple(str(n) for n in data["names"]) != MARKER_NAMES:
        raise fail("input", f"points in the order {', '.join(MARKER_NAMES)}", ", ".join(str(n) for n in data["names"]), "Recreate it with 'vision-motion import-bvh'.")
    joint_names = tuple(str(n) for n in data.get("joint_names", np.array([], dtype=str)))
    return Motion3D(joints3d=data["joints3d"], fps=float(data["fps"]), joint_names=joint_names, **fields)


# --------------------------------------------------------------------------- heading and gait summary


def _smooth(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average along axis 0 over ``width`` (odd) frames; shrinks to the available frames at the ends."""
    x = np.asarray(x, dtype=np.float64)
    n, half = x.shape[0], max(0, width // 2)
    csum = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    count = (hi - lo).reshape((n,) + (1,) * (x.ndim - 1))
    return (csum[hi] - csum[lo]) / count


def _yaw_of(vec_x: np.ndarray, vec_z: np.ndarray) -> np.ndarray:
    """Yaw in degrees (about +y, 0 = +x, + = counter-clockwise from above) of horizontal vectors."""
    return np.degrees(np.arctan2(-vec_z, vec_x))


@dataclass(frozen=True, eq=False)
class HeadingEstimate:
    """Travel direction and body facing over time (yaw in degrees, + = left turn, 0 = +x).

    Parameters
    ----------
    travel_deg : ndarray, shape (n_frames,)
        Direction of the smoothed hip velocity; NaN where the horizontal speed
        is below ``min_speed``. Unwrapped (continuous) where defined.
    facing_deg : ndarray, shape (n_frames,)
        Direction the trunk faces, ``up x (right - left shoulder)``, unwrapped,
        then smoothed over ``window`` frames.
    speed : ndarray, shape (n_frames,)
        Horizontal speed of the smoothed hip path, m/s.
    facing_raw_deg : ndarray, shape (n_frames,)
        The facing before smoothing (unwrapped), with the sway of the trunk.
    window : int
        Width of the moving average in frames. Near the ends of the clip the
        average shrinks to the available frames, so the first and last
        ``window // 2`` frames are less smooth.
    """

    travel_deg: np.ndarray
    facing_deg: np.ndarray
    speed: np.ndarray
    facing_raw_deg: np.ndarray
    window: int = 1

    @property
    def heading_change_deg(self) -> float:
        """Mean facing over the last ``window`` frames minus over the first (+ = turned left).

        Averaging over about one stride removes the trunk's sway within the
        cycle, which otherwise adds up to +-20 degrees in runs.
        """
        k = max(1, min(self.window, self.facing_raw_deg.shape[0]))
        return float(self.facing_raw_deg[-k:].mean() - self.facing_raw_deg[:k].mean())

    def travel_vs_facing_deg(self, part: tuple[float, float] = (0.25, 0.75)) -> float:
        """Circular mean of travel minus facing over a part of the clip (0 forward, +90 to the left, 180 backward)."""
        n = self.facing_deg.shape[0]
        sl = slice(int(part[0] * n), max(int(part[1] * n), int(part[0] * n) + 1))
        d = np.radians(self.travel_deg[sl] - self.facing_deg[sl])
        d = d[np.isfinite(d)]
        if d.size == 0:
            return float("nan")
        return float(np.degrees(np.arctan2(np.sin(d).mean(), np.cos(d).mean())))

    def mean_travel_deg(self) -> float:
        """Circular mean of the travel direction over the frames where it is defined."""
        t = np.radians(self.travel_deg[np.isfinite(self.travel_deg)])
        if t.size == 0:
            return float("nan")
        return float(np.degrees(np.arctan2(np.sin(t).mean(), np.cos(t).mean())))


def _unwrap_deg(a: np.ndarray) -> np.ndarray:
    out = np.full_like(a, np.nan)
    ok = np.isfinite(a)
    if ok.any():
        out[ok] = np.degrees(np.unwrap(np.radians(a[ok])))
    return out


def estimate_heading(
    joints3d: np.ndarray | Motion3D,
    fps: float | None = None,
    *,
    smooth_s: float = 1.0,
    min_speed: float = 0.1,
) -> HeadingEstimate:
    """Estimate the heading of travel and the facing of the body over time.

    Parameters
    ----------
    joints3d : ndarray, shape (n_frames, N_MARKERS, 3), or Motion3D
        Marker points in metres, project frame (y up).
    fps : float, optional
        Frames per second (taken from the Motion3D when given one).
    smooth_s : float, default 1.0
        Width of the moving average in seconds (about one stride), which
        removes the sway within the gait cycle.
    min_speed : float, default 0.1
        Below this horizontal speed (m/s) the travel direction is NaN.

    Returns
    -------
    HeadingEstimate
    """
    if isinstance(joints3d, Motion3D):
        fps = joints3d.fps if fps is None else fps
        joints3d = joints3d.joints3d
    pts = check_array(joints3d, "joints3d", (None, N_MARKERS, 3))
    fps = check_number(fps, "fps", low=0, low_inclusive=False, fix="Pass the frame rate of the clip.")
    smooth_s = check_number(smooth_s, "smooth_s", low=0)
    width = 2 * int(round(smooth_s * fps / 2)) + 1  # odd, so the average is centred
    hip = _smooth(pts[:, HIP, :], width)
    vel = np.gradient(hip, axis=0) * fps if pts.shape[0] > 1 else np.zeros_like(hip)
    speed = np.hypot(vel[:, 0], vel[:, 2])
    travel = np.where(speed >= min_speed, _yaw_of(vel[:, 0], vel[:, 2]), np.nan)
    lr = pts[:, MARKER_INDEX["right_shoulder"]] - pts[:, MARKER_INDEX["left_shoulder"]]
    # forward = up x (right - left) = (lr_z, 0, -lr_x)
    f = np.stack([lr[:, 2], -lr[:, 0]], axis=1)
    raw = _unwrap_deg(_yaw_of(f[:, 0], f[:, 1]))
    facing = _smooth(raw, width)  # unwrapped angles average without wrap-around trouble
    travel = _unwrap_deg(travel)
    return HeadingEstimate(travel_deg=travel, facing_deg=facing, speed=speed, facing_raw_deg=raw, window=width)


def rotate_yaw(joints3d: np.ndarray, yaw_deg: float, *, about: np.ndarray | None = None) -> np.ndarray:
    """Rotate points about the vertical axis (+y) by ``yaw_deg`` (+ = counter-clockwise from above).

    Parameters
    ----------
    joints3d : ndarray, shape (..., 3)
    yaw_deg : float
    about : ndarray, shape (3,), optional
        A point on the rotation axis (default the origin).

    Returns
    -------
    ndarray, shape (..., 3)
    """
    r = axis_rotation("Y", np.array([check_number(yaw_deg, "yaw_deg")]))[0]
    pts = np.asarray(joints3d, dtype=np.float64)
    c = np.zeros(3) if about is None else np.asarray(about, dtype=np.float64)
    return (pts - c) @ r.T + c


def _cadence_steps_per_min(pts: np.ndarray, fps: float) -> float:
    from scipy.signal import find_peaks

    d = pts[:, MARKER_INDEX["left_ankle"]] - pts[:, MARKER_INDEX["right_ankle"]]
    dist = np.hypot(d[:, 0], d[:, 2])
    if dist.size < 3:
        return float("nan")
    prominence = 0.3 * (np.percentile(dist, 95) - np.percentile(dist, 5))
    peaks, _ = find_peaks(dist, distance=max(1, int(0.2 * fps)), prominence=max(prominence, 1e-6))
    if peaks.size < 2:
        return float("nan")
    return float(60.0 * fps / np.median(np.diff(peaks)))


def motion_summary(motion: Motion3D) -> dict[str, Any]:
    """Figures of a clip: frames, fps, duration, speed, heading change, travel vs facing, cadence.

    ``speed_mps`` is the hip path length (horizontal) over the duration;
    ``heading_change_deg`` the change of the shoulder-line facing (+ = left);
    ``travel_vs_facing_deg`` over the middle half (0 forward, +90 to the left,
    180 backward); ``cadence_steps_per_min`` from the peaks of the horizontal
    ankle-to-ankle distance (rough). Also the mean hip height and hip-head distance.
    """
    pts = motion.joints3d
    hip = pts[:, HIP]
    step = np.diff(hip[:, [0, 2]], axis=0)
    path = float(np.linalg.norm(step, axis=1).sum())
    dur = motion.duration
    h = estimate_heading(motion)
    return {
        "frames": motion.n_frames,
        "fps": motion.fps,
        "duration_s": dur,
        "skeleton": motion.skeleton,
        "speed_mps": path / dur if dur > 0 else float("nan"),
        "net_displacement_m": float(np.hypot(*(hip[-1, [0, 2]] - hip[0, [0, 2]]))),
        "heading_change_deg": h.heading_change_deg,
        "mean_travel_deg": h.mean_travel_deg(),
        "start_facing_deg": float(h.facing_deg[0]),
        "travel_vs_facing_deg": h.travel_vs_facing_deg(),
        "cadence_steps_per_min": _cadence_steps_per_min(pts, motion.fps),
        "hip_height_m": float(np.median(hip[:, 1])),
        "hip_head_m": float(np.median(np.linalg.norm(pts[:, MARKER_INDEX["head"]] - hip, axis=1))),
    }


__all__ = [
    "BN",
    "CMU_MAX",
    "CMU_UNIT_M",
    "SKELETONS",
    "SKELETON_CREDITS",
    "SKELETON_UNITS",
    "BvhData",
    "BvhJoint",
    "HeadingEstimate",
    "Motion3D",
    "axis_rotation",
    "detect_skeleton",
    "estimate_heading",
    "forward_kinematics",
    "load_motion3d",
    "local_transforms",
    "motion_from_bvh",
    "motion_summary",
    "parse_bvh",
    "read_bvh",
    "rotate_yaw",
    "save_motion3d",
    "to_world",
]
