"""CMU/Acclaim ASF (skeleton) + AMC (motion) import: a small parser, forward kinematics, the 12 points.

No ASF/AMC reader on PyPI is maintained (the two there are single early
releases), so this module parses the format itself, following the Acclaim
specification as the CMU player implements it:

- an ``axis ax ay az XYZ`` gives the bone's frame ``C`` as rotations applied in
  the order written (``XYZ``: ``C = Rz @ Ry @ Rx``); the AMC values of the
  bone's ``dof`` (``rx ry rz``, in that order) give ``M`` the same way;
- world rotation of a bone ``W = W_parent @ C @ M @ C^T``; its end
  ``= start + length * W @ direction``; its start is the end of its parent
  (the root position for the root's children);
- ``:units length L`` means one file unit is 1/L inch (CMU: ``0.45``); angles
  are in degrees unless ``:units angle rad`` (or AMC ``:RADIANS``).

Each marker point is the START of a bone (``root``: the root position). AMC
files do not store a frame rate: CMU records at 120 fps.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_input_file, check_number, fail
from ..markers import MARKER_INDEX, MARKER_NAMES
from ._bvh import axis_rotation
from ._container import Motion3D, to_world
from ._skeletons import ASF_SKELETONS, SKELETON_CREDITS, resolve_mapping

log = get_logger("asf")

CMU_AMC_FPS: float = 120.0
"""Frame rate of the CMU database (AMC files do not store one)."""

INCH_M: float = 0.0254
_ROT = ("rx", "ry", "rz")
_TRANS = ("tx", "ty", "tz")


@dataclass(frozen=True, eq=False)
class AsfBone:
    """One bone of an ASF skeleton.

    Parameters
    ----------
    name : str
    parent : int
        Index of the parent bone, -1 for a child of the root.
    direction : ndarray, shape (3,)
        Unit direction of the bone in the world frame at rest.
    length : float
        Length in file units.
    axis_deg : ndarray, shape (3,)
        Euler angles of the bone's frame, in degrees, about x, y, z.
    axis_order : str
        Order in which the axis rotations are applied (``"XYZ"``).
    dof : tuple of str
        Degrees of freedom in AMC order (``"rx"``, ``"ry"``, ``"rz"``).
    """

    name: str
    parent: int
    direction: np.ndarray
    length: float
    axis_deg: np.ndarray
    axis_order: str
    dof: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class AsfSkeleton:
    """A parsed ASF file.

    Parameters
    ----------
    bones : tuple of AsfBone
        Bones with every parent before its children.
    root_order : tuple of str
        AMC order of the root's values (``TX TY TZ RX RY RZ``).
    root_axis : str
        Order of the root's rotations (``"XYZ"``).
    root_position, root_orientation : ndarray, shape (3,)
        Root offset (file units) and frame (degrees).
    length_unit : float
        The ``:units length`` value (one file unit = 1/length_unit inch).
    angle_unit : str
        ``"deg"`` or ``"rad"``.
    """

    bones: tuple[AsfBone, ...]
    root_order: tuple[str, ...]
    root_axis: str
    root_position: np.ndarray
    root_orientation: np.ndarray
    length_unit: float
    angle_unit: str

    @property
    def names(self) -> tuple[str, ...]:
        """``"root"`` followed by the bone names."""
        return ("root", *(b.name for b in self.bones))

    @property
    def metres_per_unit(self) -> float:
        """Metres per file unit (1/length_unit inch)."""
        return INCH_M / self.length_unit


def _sections(text: str) -> dict[str, list[list[str]]]:
    """Keyword sections (``:units``, ``:root`` ...) of an ASF file as lists of token lines."""
    out: dict[str, list[list[str]]] = {}
    current: list[list[str]] | None = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(":"):
            key, _, rest = line.partition(" ")
            current = out.setdefault(key[1:].lower(), [])
            if rest.strip():
                current.append(rest.split())
        elif current is not None:
            current.append(line.split())
    return out


def _floats(tokens: list[str], n: int, what: str, source: str) -> np.ndarray:
    try:
        vals = np.array([float(t) for t in tokens[:n]])
    except ValueError:
        raise fail(source, what, " ".join(tokens), "The ASF file is malformed.") from None
    if vals.size != n or not np.isfinite(vals).all():
        raise fail(source, what, " ".join(tokens) or "nothing", "The ASF file is malformed.")
    return vals


def _euler(order: str, angles_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices of angles ``(n, 3)`` about x, y, z applied in ``order`` (first letter first), shape (n, 3, 3)."""
    r = np.broadcast_to(np.eye(3), (angles_deg.shape[0], 3, 3)).copy()
    for a in order:
        r = axis_rotation(a, angles_deg[:, "XYZ".index(a)]) @ r
    return r


def parse_asf(text: str, *, source: str = "ASF text") -> AsfSkeleton:
    """Parse the text of an ASF skeleton file.

    Returns
    -------
    AsfSkeleton

    Raises
    ------
    InputError
        Not an ASF file, a bone without name/direction/length, an unknown
        ``dof``, a hierarchy naming an unknown bone or leaving bones unattached.
    """
    sec = _sections(text)
    if "bonedata" not in sec or "hierarchy" not in sec or "root" not in sec:
        raise fail(source, "an ASF file with :root, :bonedata and :hierarchy sections", f"sections {', '.join(sorted(sec)) or 'none'}", "Is this an Acclaim/CMU skeleton (.asf) file?")
    units = {ln[0].lower(): ln[1] for ln in sec.get("units", []) if len(ln) >= 2}
    try:
        length_unit = float(units.get("length", "1"))
    except ValueError:
        raise fail(source, "a number after ':units length'", units.get("length"), "The ASF file is malformed.") from None
    if not (math.isfinite(length_unit) and length_unit > 0):
        raise fail(source, "a positive ':units length'", units.get("length"), "The ASF file is malformed.")
    angle_unit = units.get("angle", "deg").lower()
    if angle_unit not in ("deg", "rad"):
        raise fail(source, "':units angle deg' or 'rad'", angle_unit, "The ASF file is malformed.")
    root = {ln[0].lower(): ln[1:] for ln in sec["root"] if ln}
    root_order = tuple(t.upper() for t in root.get("order", ["TX", "TY", "TZ", "RX", "RY", "RZ"]))
    if sorted(root_order) != sorted(set(root_order)) or not set(root_order) <= {"TX", "TY", "TZ", "RX", "RY", "RZ"}:
        raise fail(source, "a root order of distinct TX TY TZ RX RY RZ", " ".join(root_order), "The ASF file is malformed.")
    root_axis = (root.get("axis") or ["XYZ"])[0].upper()
    to_deg = 180.0 / math.pi if angle_unit == "rad" else 1.0
    root_position = _floats(root.get("position", ["0", "0", "0"]), 3, "3 numbers after root 'position'", source)
    root_orientation = _floats(root.get("orientation", ["0", "0", "0"]), 3, "3 numbers after root 'orientation'", source) * to_deg
    raw_bones: dict[str, dict[str, Any]] = {}
    current: dict[str, Any] | None = None
    for ln in sec["bonedata"]:
        key = ln[0].lower()
        if key == "begin":
            current = {}
        elif key == "end":
            if current is None or "name" not in current:
                raise fail(source, "'name' in every bone of :bonedata", "a bone without one", "The ASF file is malformed.")
            raw_bones[current["name"]] = current
            current = None
        elif current is not None:
            current[key] = ln[1:] if key != "name" else ln[1]
    parents: dict[str, str] = {}
    for ln in sec["hierarchy"]:
        if ln[0].lower() in ("begin", "end"):
            continue
        for child in ln[1:]:
            parents[child] = ln[0]
    for child, parent in parents.items():
        for b in (child, parent):
            if b != "root" and b not in raw_bones:
                raise fail(source, "a :hierarchy naming the bones of :bonedata", f"unknown bone {b!r}", "The ASF file is malformed.")
    bones: list[AsfBone] = []
    index = {"root": -1}
    pending = [b for b in raw_bones]
    while pending:  # parents before children, iteratively
        ready = [b for b in pending if parents.get(b) in index]
        if not ready:
            raise fail(source, "every bone attached to the root in :hierarchy", f"unattached bones {', '.join(pending[:5])}", "The ASF file is malformed.")
        for name in ready:
            rb = raw_bones[name]
            what = f"bone {name!r}"
            direction = _floats(rb.get("direction", []), 3, f"3 numbers after 'direction' of {what}", source)
            norm = float(np.linalg.norm(direction))
            length = _floats(rb.get("length", []), 1, f"a number after 'length' of {what}", source)[0]
            axis = rb.get("axis", ["0", "0", "0", "XYZ"])
            order = axis[3].upper() if len(axis) > 3 else "XYZ"
            if sorted(order) != ["X", "Y", "Z"]:
                raise fail(source, f"an axis order of X, Y and Z for {what}", order, "The ASF file is malformed.")
            dof = tuple(d.lower() for d in rb.get("dof", []))
            bad = [d for d in dof if d not in _ROT]
            if bad or len(set(dof)) != len(dof):
                raise fail(source, f"rotation dof (distinct rx ry rz) for {what}", " ".join(dof), "Translation and length dof are not supported.")
            bones.append(AsfBone(
                name=name, parent=index[parents[name]], length=float(length),
                direction=direction / norm if norm > 0 else direction,
                axis_deg=_floats(axis, 3, f"3 numbers after 'axis' of {what}", source) * to_deg,
                axis_order=order, dof=dof,
            ))
            index[name] = len(bones) - 1
        pending = [b for b in pending if b not in index]
    return AsfSkeleton(tuple(bones), root_order, root_axis, root_position, root_orientation, length_unit, angle_unit)


def parse_amc(text: str, skeleton: AsfSkeleton, *, source: str = "AMC text") -> dict[str, np.ndarray]:
    """Parse the text of an AMC motion file of ``skeleton``.

    Returns
    -------
    dict
        ``{"root": (n_frames, 6), bone name: (n_frames, len(dof))}``, values in
        the order of the ASF (``root_order``, each bone's ``dof``), angles in
        degrees (converted from radians when the files say so).

    Raises
    ------
    InputError
        No frames, frame numbers out of sequence, an unknown bone, a bone line
        with the wrong number of values, a bone missing from a frame other
        than the last (an incomplete last frame, a file cut off, is dropped
        with a warning), non-finite values.
    """
    dof = {"root": len(skeleton.root_order), **{b.name: len(b.dof) for b in skeleton.bones if b.dof}}
    radians = skeleton.angle_unit == "rad"
    frames: list[dict[str, list[float]]] = []
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(":"):
            radians = {":RADIANS": True, ":DEGREES": False}.get(line.split()[0].upper(), radians)
            continue
        tok = line.split()
        if len(tok) == 1 and tok[0].isdigit():
            if int(tok[0]) != len(frames) + 1:
                raise fail(source, f"frame {len(frames) + 1} next", f"frame {tok[0]} on line {k}", "The AMC file is corrupt.")
            frames.append({})
            continue
        if not frames:
            raise fail(source, "an AMC file: a frame number before the bone lines", repr(line[:40]), "Is this an Acclaim/CMU motion (.amc) file?")
        name = tok[0]
        if name not in dof:
            raise fail(source, "bones of the ASF skeleton", f"unknown bone {name!r} on line {k}", "Is this AMC file of another skeleton? Pass the right asf=.")
        if len(tok) - 1 != dof[name]:
            raise fail(source, f"{dof[name]} values for bone {name!r}", f"{len(tok) - 1} on line {k}", "The AMC file is corrupt.")
        try:
            frames[-1][name] = [float(t) for t in tok[1:]]
        except ValueError:
            raise fail(source, "numbers in the AMC file", f"{line[:40]!r} on line {k}", "The AMC file is corrupt.") from None
    if not frames:
        raise fail(source, "at least one frame of motion", "no frames", "The file is empty or not an AMC file.")
    if len(frames) > 1 and len(frames[-1]) < len(dof):
        log.warning("%s: the last frame (%d) lacks %d of its %d bone lines (the file is cut off): dropped", source, len(frames), len(dof) - len(frames[-1]), len(dof))
        frames.pop()
    for f, fr in enumerate(frames, start=1):
        miss = [b for b in dof if b not in fr]
        if miss:
            raise fail(source, f"every bone of the skeleton in each frame ({len(dof)} lines)", f"frame {f} without {', '.join(miss[:4])}", "The file is truncated; copy or export it again.")
    out = {b: np.array([fr[b] for fr in frames], dtype=np.float64).reshape(len(frames), n) for b, n in dof.items()}
    for b, v in out.items():
        if not np.isfinite(v).all():
            raise fail(source, "finite numbers in the AMC file", f"NaN or infinite values for bone {b!r}", "The AMC file is corrupt.")
    if radians:
        rot_cols = {"root": [i for i, t in enumerate(skeleton.root_order) if t.startswith("R")]}
        for b, cols in {**rot_cols, **{n: list(range(v.shape[1])) for n, v in out.items() if n != "root"}}.items():
            out[b][:, cols] = np.degrees(out[b][:, cols])
    return out


def asf_forward_kinematics(skeleton: AsfSkeleton, motion: Mapping[str, np.ndarray]) -> np.ndarray:
    """Start positions of the root and every bone in every frame (file units and axes).

    Returns
    -------
    ndarray, shape (n_frames, 1 + n_bones, 3)
        Index 0 is the root position; index ``1 + i`` the start of bone ``i``.
    """
    root = motion["root"]
    n = root.shape[0]
    order = skeleton.root_order
    trans = np.stack([root[:, order.index(t)] if t in order else np.zeros(n) for t in ("TX", "TY", "TZ")], axis=1)
    root_rot_order = "".join(t[1] for t in order if t.startswith("R"))
    angles = np.zeros((n, 3))
    for t in order:
        if t.startswith("R"):
            angles[:, "XYZ".index(t[1])] = root[:, order.index(t)]
    c = _euler(skeleton.root_axis, skeleton.root_orientation[None])[0]
    root_w = c @ _euler(root_rot_order or "XYZ", angles) @ c.T
    root_pos = skeleton.root_position + trans
    nb = len(skeleton.bones)
    starts = np.empty((n, 1 + nb, 3))
    starts[:, 0] = root_pos
    ends = np.empty((n, nb, 3))
    world = np.empty((n, nb, 3, 3))
    for i, b in enumerate(skeleton.bones):
        c = _euler(b.axis_order, b.axis_deg[None])[0]
        m_angles = np.zeros((n, 3))
        for k, d in enumerate(b.dof):
            m_angles[:, _ROT.index(d)] = motion[b.name][:, k]
        order_b = "".join(d[1].upper() for d in b.dof) + "".join(a for a in "XYZ" if a.lower() not in "".join(d[1] for d in b.dof))
        local = c @ _euler(order_b, m_angles) @ c.T
        parent_w = root_w if b.parent < 0 else world[:, b.parent]
        start = root_pos if b.parent < 0 else ends[:, b.parent]
        world[:, i] = parent_w @ local
        starts[:, 1 + i] = start
        ends[:, i] = start + b.length * (world[:, i] @ b.direction)
    return starts


def find_asf(amc_path: Path) -> Path:
    """The ASF beside an AMC: ``NN.asf`` for ``NN_TT.amc``, else the only ``.asf`` in the folder."""
    stem = amc_path.stem.split("_")[0]
    exact = amc_path.with_name(f"{stem}.asf")
    if exact.is_file():
        return exact
    found = sorted(amc_path.parent.glob("*.asf")) + sorted(amc_path.parent.glob("*.ASF"))
    found = sorted(set(found))
    if len(found) == 1:
        return found[0]
    got = f"{len(found)} .asf files ({', '.join(p.name for p in found[:4])})" if found else "no .asf file"
    raise fail("asf", f"the skeleton file of {amc_path.name} beside it ({stem}.asf or a single .asf)", f"{got} in {amc_path.parent}", "Pass asf=PATH of its ASF skeleton.")


def read_amc(
    path: str | os.PathLike,
    *,
    asf: str | os.PathLike | None = None,
    skeleton: str | Mapping[str, str] = "auto",
    fps: float | None = None,
    scale: float | None = None,
    head_offset_m: float = 0.0,
) -> Motion3D:
    """Read an AMC motion with its ASF skeleton as the 12 marker points in metres (project frame, heading kept).

    Parameters
    ----------
    path : path-like
        The ``.amc`` file.
    asf : path-like, optional
        Its ``.asf`` skeleton; default :func:`find_asf` (beside it).
    skeleton : {"auto", "CMU-ASF"} or dict
        Which bones play the 12 points (each point is the start of its bone;
        ``"root"`` is the root position).
    fps : float, optional
        Frame rate; default 120 (CMU).
    scale : float, optional
        Metres per file unit; default from the ASF ``:units length``.
    head_offset_m : float, default 0
        Move the head point this far (metres) along the bone before it (the neck),
        as :func:`~vision_motion.motion.read_bvh` does.

    Returns
    -------
    Motion3D
        ``meta["credit"]`` holds the CMU credit line for the CMU skeleton.
    """
    p = check_input_file(path, "path", what="AMC file")
    asf_path = check_input_file(find_asf(p) if asf is None else asf, "asf", what="ASF file")
    fps = CMU_AMC_FPS if fps is None else check_number(fps, "fps", low=0, low_inclusive=False)
    head_offset_m = check_number(head_offset_m, "head_offset_m", low=-0.5, high=0.5)
    texts = []
    for q in (asf_path, p):
        try:
            texts.append(q.read_bytes().decode("utf-8"))
        except UnicodeDecodeError:
            raise fail(str(q), "an ASF/AMC text file", "binary data", "Is this an Acclaim/CMU motion-capture file?") from None
    sk = parse_asf(texts[0], source=str(asf_path))
    motion = parse_amc(texts[1], sk, source=str(p))
    name, mapping = resolve_mapping(skeleton, sk.names, str(asf_path), known=ASF_SKELETONS)
    if scale is None:
        scale, units = sk.metres_per_unit, f"1/{sk.length_unit:g} inch"
    else:
        scale = check_number(scale, "scale", low=0, low_inclusive=False)
        units = f"{scale:g} m"
    starts = asf_forward_kinematics(sk, motion) * scale
    index = {b: i for i, b in enumerate(sk.names)}
    world = starts[:, [index[mapping[m]] for m in MARKER_NAMES]]
    if head_offset_m:
        hb = index[mapping["head"]]
        parent = sk.bones[hb - 1].parent if hb > 0 else -2
        bone = world[:, MARKER_INDEX["head"]] - starts[:, parent + 1] if parent >= 0 else np.zeros_like(world[:, 0])
        length = np.linalg.norm(bone, axis=1, keepdims=True)
        if parent < 0 or float(length.min()) < 1e-6:
            raise fail("head_offset_m", "a head bone after a bone of non-zero length", f"bone {mapping['head']!r}", "Use head_offset_m=0 or map the head to another bone.")
        world[:, MARKER_INDEX["head"]] += head_offset_m * bone / length
    meta: dict[str, Any] = {"format": "asf/amc", "asf": str(asf_path), "n_joints": len(sk.bones) + 1, "head_offset_m": head_offset_m}
    meta.update(SKELETON_CREDITS.get(name, {}))
    out = Motion3D(joints3d=to_world(world, "y"), fps=fps, skeleton=name, source=str(p), units=units, scale=float(scale),
                   joint_names=tuple(mapping[m] for m in MARKER_NAMES), meta=meta)
    log.info("%s: %s skeleton, %d frames at %.4g fps", p, out.skeleton, out.n_frames, out.fps)
    return out
