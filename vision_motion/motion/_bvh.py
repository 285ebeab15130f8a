"""BVH import: parse (iteratively, so any nesting depth gives a clean error), forward kinematics, the 12 points.

A BVH file has a ``HIERARCHY`` (joints with an ``OFFSET`` from their parent and
a list of ``CHANNELS``) and a ``MOTION`` block (one line of channel values per
frame). This module reads both (:func:`parse_bvh`), computes world joint
positions (:func:`forward_kinematics`) and picks the joints that play the 12
marker points of :mod:`vision_motion.markers` (:func:`read_bvh`).

Conventions (those of the common BVH readers, checked on the Bandai-Namco and
CMU files against ``bvhio`` by scripts/inspect_mocap.py):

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

BVH files are Y-up and right-handed like the project's frame, so import only
rescales them (``up="z"`` converts a Z-up file). Converted CMU files often
start with a rest pose (a T-pose) before the motion: :func:`read_bvh` drops
such a first frame.
"""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_input_file, check_number, fail
from ..markers import MARKER_INDEX, MARKER_NAMES
from ._container import Motion3D, to_world
from ._skeletons import CMU_MB, CMU_MB_SIGNATURE, SKELETON_CREDITS, SKELETON_UNITS, infer_unit, resolve_mapping

log = get_logger("bvh")

_AXES = {"X": 0, "Y": 1, "Z": 2}
_CHANNEL_NAMES = tuple(f"{a}{kind}" for kind in ("position", "rotation") for a in "XYZ")

MAX_NESTING: int = 256
"""Deepest joint nesting :func:`parse_bvh` accepts (bodies have under 40 levels; deeper files are refused)."""

FRAME_TIME_RANGE_S: tuple[float, float] = (1e-4, 10.0)
"""Accepted ``Frame Time:`` in seconds (10 kHz down to 0.1 fps)."""

TPOSE_TOL_DEG: float = 1e-4
"""Rotation channels within this of zero count as the rest pose (:func:`rest_pose_first_frame`)."""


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



def _parse_joint_head(tk: _Tokens, name: str, parent: int) -> BvhJoint:
    """The ``{ OFFSET ... CHANNELS ...`` part of a joint (after its name)."""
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
    return BvhJoint(name, parent, offset, channels)  # type: ignore[arg-type]


def _parse_tree(tk: _Tokens, root_name: str, out: list[BvhJoint]) -> None:
    """Append the joints of one ROOT's tree to ``out`` in file order, with an explicit stack (no recursion)."""
    out.append(_parse_joint_head(tk, root_name, -1))
    stack = [len(out) - 1]  # the open joints, innermost last
    while stack:
        index = stack[-1]
        name = out[index].name
        t = tk.next(f"JOINT, End Site or '}}' in joint {name!r}")
        if t == "}":
            stack.pop()
        elif t == "JOINT":
            child = tk.next("a joint name after JOINT")
            if len(stack) >= MAX_NESTING:
                raise fail(tk.source, f"joints nested at most {MAX_NESTING} deep", f"deeper nesting at joint {child!r}", "This is not a body skeleton, or the file is corrupt.")
            out.append(_parse_joint_head(tk, child, index))
            stack.append(len(out) - 1)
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
        _parse_tree(tk, tk.next("a joint name after ROOT"), joints)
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
    lo, hi = FRAME_TIME_RANGE_S
    if not lo <= frame_time <= hi:
        raise fail(
            source,
            f"a 'Frame Time:' of {lo:g} to {hi:g} seconds per frame ({1 / hi:g} to {1 / lo:g} fps)",
            f"{time_s} seconds ({1 / frame_time:.4g} fps)",
            "The MOTION block is malformed; Frame Time is seconds per frame, e.g. 0.0333333 for 30 fps.",
        )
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





# --------------------------------------------------------------------------- the 12 points


def rest_pose_first_frame(bvh: BvhData) -> bool:
    """Whether frame 1 is the rest pose (every non-root rotation zero) and frame 2 is not.

    The CMU BVH conversions put such a T-pose before the motion; a clip that
    holds the rest pose throughout (frame 2 zero too) is left alone.
    """
    if bvh.n_frames < 2:
        return False
    starts = bvh.channel_start()
    cols = [starts[j] + c for j, jt in enumerate(bvh.joints) if jt.parent >= 0 for c, ch in enumerate(jt.channels) if ch.endswith("rotation")]
    if not cols:
        return False
    first, second = np.abs(bvh.motion[0, cols]), np.abs(bvh.motion[1, cols])
    return bool(first.max() <= TPOSE_TOL_DEG and second.max() > TPOSE_TOL_DEG)


def _bone_length(fk: np.ndarray, index: dict[str, int], a: str, b: str) -> float:
    return float(np.linalg.norm(fk[0, index[a]] - fk[0, index[b]]))


def motion_from_bvh(
    bvh: BvhData,
    *,
    skeleton: str | Mapping[str, str] = "auto",
    scale: float | str | None = None,
    up: str = "y",
    head_offset_m: float = 0.0,
    source: str = "",
    drop_tpose: bool = True,
) -> Motion3D:
    """Build the 12-point :class:`Motion3D` of a parsed BVH (pure; see :func:`read_bvh`)."""
    label = source or "BVH data"
    head_offset_m = check_number(head_offset_m, "head_offset_m", low=-0.5, high=0.5)
    name, mapping = resolve_mapping(skeleton, bvh.names, label)
    dropped = bool(drop_tpose) and rest_pose_first_frame(bvh)
    if dropped:
        bvh = dataclasses.replace(bvh, motion=bvh.motion[1:])
        log.info("%s: frame 1 is the rest pose (T-pose): dropped", label)
    index = {n: i for i, n in enumerate(bvh.names)}
    fk_file = forward_kinematics(bvh)
    if scale is None and name == CMU_MB or isinstance(scale, str):
        if isinstance(scale, str) and scale != "auto":
            raise fail("scale", "metres per file unit or 'auto'", repr(scale), "Pass scale=0.01 for centimetres, or 'auto' to infer it from the shin length.")
        units, scale = infer_unit(_bone_length(fk_file, index, mapping["left_knee"], mapping["left_ankle"]), label)
        units = f"{units} (inferred from the shin length)"
    elif scale is None:
        if name not in SKELETON_UNITS:
            raise fail("scale", "metres per file unit for a custom skeleton", None, "Pass scale=0.01 for centimetres, 0.0254 for inches ...")
        units, scale = SKELETON_UNITS[name]
    else:
        scale = check_number(scale, "scale", low=0, low_inclusive=False)
        units = f"{scale:g} m"
    cols = [index[mapping[m]] for m in MARKER_NAMES]
    fk = fk_file * scale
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
    if dropped:
        meta["dropped_first_frame"] = "rest pose (T-pose)"
    if name != CMU_MB or all(j in index for j in CMU_MB_SIGNATURE):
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
    scale: float | str | None = None,
    up: str = "y",
    head_offset_m: float = 0.0,
    drop_tpose: bool = True,
) -> Motion3D:
    """Read a BVH file as the 12 marker points in metres, project frame, recorded heading kept.

    Parameters
    ----------
    path : path-like
        The ``.bvh`` file.
    skeleton : {"auto", "BN", "CMU-MAX", "CMU-MB"} or dict
        Which joints play the 12 points. ``"auto"`` detects the skeleton from the
        joint names; a dict ``{marker point name: BVH joint name}`` (all of
        :data:`~vision_motion.markers.MARKER_NAMES`) handles other skeletons.
    scale : float or "auto", optional
        Metres per file unit. Default: 0.01 for BN (centimetres),
        :data:`~vision_motion.motion.CMU_UNIT_M` for CMU-MAX, inferred from the
        shin length for CMU-MB (its files come in several units); required for
        a custom mapping (or ``"auto"`` to infer it the same way).
    up : {"y", "z"}
        Up axis of the file (the known skeletons are Y-up).
    head_offset_m : float, default 0
        Move the head point this far (metres) beyond the head joint along the
        bone from its parent (neck) to it. The ``Head`` joint of the known
        skeletons sits at the base of the skull, below the synthetic walker's
        head marker (the head centre); about 0.1 m reaches the head centre.
    drop_tpose : bool, default True
        Drop frame 1 when it is the rest pose and frame 2 is not
        (:func:`rest_pose_first_frame`); ``meta["dropped_first_frame"]`` says so.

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
    motion = motion_from_bvh(bvh, skeleton=skeleton, scale=scale, up=up, head_offset_m=head_offset_m, source=str(p), drop_tpose=drop_tpose)
    log.info("%s: %s skeleton, %d frames at %.4g fps", p, motion.skeleton, motion.n_frames, motion.fps)
    return motion
