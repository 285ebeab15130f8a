"""3-D joint tables (CSV or NPZ) with a named joint mapping; the Kinect v2 layout as the ``kinect_v2`` preset.

A CSV table has one header row and one row per frame. Its joints are column
triples: a column named ``<joint> X`` (or ``<joint>_x``, ``<joint>.x`` ...)
followed by its ``Y`` and ``Z`` (named bare, or with the same joint). Columns
outside such triples (the Kinect set's 8 derived distances ...) are ignored.
Joint names are matched ignoring case, spaces, ``_``, ``-`` and ``.``.

An NPZ table holds ``joints (n_frames, n_joints, 3)`` with ``joint_names
(n_joints,)``, or one ``(n_frames, 3)`` array per joint, and optionally ``fps``.
"""
from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._io import load_npz
from .._log import get_logger
from .._validation import check_choice, check_input_file, check_number, fail
from ..markers import MARKER_NAMES
from ._c3d import _fill_gaps
from ._container import Motion3D, to_world
from ._skeletons import CUSTOM, TABLE_DEFAULT_FPS, TABLE_LAYOUTS, check_mapping

log = get_logger("table")

MARKERS_LAYOUT = "markers"
"""Layout name of a table whose joints are the marker points themselves (``head``, ``left_shoulder`` ...)."""

_AXIS = re.compile(r"^(.*?)[\s_.:\-]*([xyzXYZ])$")


def norm_joint(name: str) -> str:
    """Joint name for matching: lower case without spaces, ``_``, ``-``, ``.``."""
    return re.sub(r"[\s_.\-]+", "", str(name)).lower()


def header_triples(header: list[str]) -> dict[str, tuple[str, tuple[int, int, int]]]:
    """Joint triples of a table header: ``{normalised name: (name as written, (ix, iy, iz))}``."""
    cols = [c.strip() for c in header]
    parsed = [_AXIS.match(c) for c in cols]
    out: dict[str, tuple[str, tuple[int, int, int]]] = {}
    for i, m in enumerate(parsed[:-2]):
        if not m or m.group(2).lower() != "x" or not m.group(1).strip():
            continue
        prefix = m.group(1).strip()
        nxt = parsed[i + 1 : i + 3]
        if all(n and n.group(2).lower() == a and n.group(1).strip() in ("", prefix) for n, a in zip(nxt, "yz")):
            out.setdefault(norm_joint(prefix), (prefix, (i, i + 1, i + 2)))
    return out


def _layout(skeleton: str | Mapping[str, str], have: set[str], source: str) -> tuple[str, dict[str, str]]:
    if isinstance(skeleton, Mapping):
        return CUSTOM, {k: str(v) for k, v in check_mapping(skeleton).items()}
    check_choice(skeleton, "skeleton", ("auto", MARKERS_LAYOUT, *TABLE_LAYOUTS), f"Use 'auto', {', '.join(repr(k) for k in (MARKERS_LAYOUT, *TABLE_LAYOUTS))} or a dict {{marker point: joint name}}.")
    layouts = {MARKERS_LAYOUT: {m: m for m in MARKER_NAMES}, **TABLE_LAYOUTS}
    if skeleton != "auto":
        return skeleton, dict(layouts[skeleton])
    for name, mp in layouts.items():
        if all(norm_joint(v) in have for v in mp.values()):
            return name, dict(mp)
    raise fail(f"{source} skeleton", f"the joints of a known table layout ({', '.join(layouts)})", f"joints {', '.join(sorted(have)[:8]) or 'none'}", "Pass skeleton={marker point: joint name} naming its columns.")


def _read_csv(p: Path) -> tuple[dict[str, tuple[str, np.ndarray]], float | None]:
    try:
        text = p.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise fail(str(p), "a CSV text table", "binary data", "Is this a CSV table of 3-D joints?") from None
    first = text.splitlines()[0] if text.strip() else ""
    delim = max((",", ";", "\t"), key=first.count)
    rows = [r for r in csv.reader(io.StringIO(text), delimiter=delim) if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise fail(str(p), "a header row and at least one row of values", f"{len(rows)} rows", "The table is empty or truncated.")
    header = rows[0]
    triples = header_triples(header)
    if not triples:
        raise fail(str(p), "a header with joint column triples ('<joint> X', 'Y', 'Z' or '<joint>_x' ...)", repr(delim.join(header)[:60]), "Name the columns of each joint.")
    width = len(header)
    data = np.full((len(rows) - 1, width), np.nan)
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != width:
            raise fail(str(p), f"{width} values per row (as the header has columns)", f"{len(row)} values on line {k}", "The table is truncated or its rows do not match the header.")
        for j, cell in enumerate(row):
            cell = cell.strip()
            if cell == "" or cell.lower() == "nan":
                continue
            try:
                data[k - 2, j] = float(cell)
            except ValueError:
                raise fail(str(p), "numbers in the table", f"{cell[:20]!r} on line {k}, column {j + 1}", "The table is corrupt.") from None
    return {key: (name, data[:, list(cols)]) for key, (name, cols) in triples.items()}, None


def _read_npz(p: Path) -> tuple[dict[str, tuple[str, np.ndarray]], float | None]:
    data = load_npz(p, "path")
    fps = float(data["fps"]) if "fps" in data and np.size(data["fps"]) == 1 else None
    out: dict[str, tuple[str, np.ndarray]] = {}
    arr_key = "joints" if "joints" in data else "joints3d" if "joints3d" in data else None
    if arr_key is not None:
        arr = np.asarray(data[arr_key], dtype=np.float64)
        names = [str(n) for n in data.get("joint_names", data.get("names", np.array([])))]
        if arr.ndim != 3 or arr.shape[2] != 3 or len(names) != arr.shape[1]:
            raise fail(str(p), f"'{arr_key}' of shape (n_frames, n_joints, 3) and 'joint_names' of n_joints names", f"shape {arr.shape} and {len(names)} names", "Store the joint names beside the array.")
        out = {norm_joint(n): (n, arr[:, i]) for i, n in enumerate(names)}
    else:
        for k, v in data.items():
            v = np.asarray(v)
            if v.ndim == 2 and v.shape[1] == 3 and v.dtype.kind in "fiu":
                out[norm_joint(k)] = (k, v.astype(np.float64))
    if not out:
        raise fail(str(p), "an NPZ table: 'joints' + 'joint_names', or one (n_frames, 3) array per joint", f"arrays {', '.join(sorted(data))}", "See vision_motion.motion.read_table.")
    return out, fps


def read_table(
    path: str | os.PathLike,
    *,
    skeleton: str | Mapping[str, str] = "auto",
    fps: float | None = None,
    scale: float = 1.0,
    up: str = "y",
    max_gap_s: float = 0.0,
) -> Motion3D:
    """Read a table of 3-D joints (CSV or NPZ) as the 12 marker points in metres (project frame, heading kept).

    Parameters
    ----------
    path : path-like
        ``.csv`` (or ``.tsv``/``.txt``, comma, semicolon or tab separated) or ``.npz``.
    skeleton : {"auto", "markers", "kinect_v2"} or dict
        Which joint plays each point: a preset, the marker names themselves, or
        ``{marker point: joint name}``. ``"auto"`` picks the first layout whose
        joints are all present.
    fps : float, optional
        Frame rate; default the file's (NPZ ``fps``), else the preset's
        (Kinect v2: 30); required otherwise.
    scale : float, default 1
        Metres per file unit.
    up : {"y", "z"}, default "y"
        Up axis of the file (Kinect camera space is Y-up and right-handed).
    max_gap_s : float, default 0
        Longest run of empty/NaN cells (seconds) filled by interpolation; by
        default a table with gaps is refused.

    Returns
    -------
    Motion3D

    Raises
    ------
    InputError
        No joint columns, rows of the wrong width, non-numeric cells, joints of
        the layout missing, gaps, no frame rate.
    """
    p = check_input_file(path, "path", what="joint table")
    scale = check_number(scale, "scale", low=0, low_inclusive=False)
    max_gap_s = check_number(max_gap_s, "max_gap_s", low=0)
    check_choice(up, "up", ("y", "z"))
    with open(p, "rb") as fh:
        is_npz = fh.read(4) == b"PK\x03\x04"
    joints, file_fps = _read_npz(p) if is_npz else _read_csv(p)
    name, mapping = _layout(skeleton, set(joints), str(p))
    missing = [v for v in mapping.values() if norm_joint(v) not in joints]
    if missing:
        raise fail(f"{p} skeleton", f"the joints of the {name} layout", f"a table without {', '.join(missing)}", "Check the skeleton option or pass a joint mapping.")
    fps_from = "argument"
    if fps is None:
        fps, fps_from = (file_fps, "file") if file_fps is not None else (TABLE_DEFAULT_FPS.get(name), f"{name} default")
        if fps is None:
            raise fail("fps", "the frame rate of the table", None, "The table does not store it: pass fps=.")
    fps = check_number(fps, "fps", low=0, low_inclusive=False)
    max_gap = int(round(max_gap_s * fps))
    world = np.empty((next(iter(joints.values()))[1].shape[0], len(MARKER_NAMES), 3))
    used = []
    for i, m in enumerate(MARKER_NAMES):
        col_name, x = joints[norm_joint(mapping[m])]
        if np.isnan(x).any():
            x, longest = _fill_gaps(x, max_gap)
            if np.isnan(x).any():
                raise fail(str(p), f"joint {col_name!r} without gaps longer than {max_gap_s:g} s", f"{longest} frames of empty or NaN values", "Fill the gaps, or pass max_gap_s= to interpolate them.")
        world[:, i] = x
        used.append(col_name)
    meta: dict[str, Any] = {"format": "table", "up_axis_in_file": up, "n_joints": len(joints), "fps_from": fps_from}
    out = Motion3D(joints3d=to_world(world * scale, up), fps=fps, skeleton=name, source=str(p), units="m" if scale == 1 else f"{scale:g} m",
                   scale=float(scale), joint_names=tuple(used), meta=meta)
    log.info("%s: %s layout, %d frames at %.4g fps", p, name, out.n_frames, out.fps)
    return out
