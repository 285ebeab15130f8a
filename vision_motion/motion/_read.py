"""One entry point for every 3-D motion format: :func:`read_motion` detects the format and the layout."""
from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._log import get_logger
from .._validation import check_choice, check_input_file, check_number, fail
from ._asf import read_amc
from ._bvh import read_bvh
from ._c3d import read_c3d
from ._container import MOTION3D_KIND, Motion3D, load_motion3d
from ._table import read_table

log = get_logger("motion")

FORMATS: tuple[str, ...] = ("bvh", "amc", "c3d", "table", "motion3d")
"""Formats :func:`read_motion` reads (``amc``: an AMC motion with its ASF skeleton; ``motion3d``: :func:`save_motion3d` files)."""

_EXTENSIONS = {".bvh": "bvh", ".amc": "amc", ".c3d": "c3d", ".csv": "table", ".tsv": "table", ".txt": "table"}


def _is_motion3d_npz(p: Path) -> bool:
    try:
        with zipfile.ZipFile(p) as z:
            if "header_json.npy" not in z.namelist():
                return False
    except (zipfile.BadZipFile, OSError):
        return False
    import numpy as np

    try:
        with np.load(p, allow_pickle=False) as data:
            return json.loads(str(data["header_json"])).get("kind") == MOTION3D_KIND
    except (ValueError, KeyError, OSError, AttributeError):
        return False


def detect_format(path: str | os.PathLike) -> str:
    """The format of a motion file (one of :data:`FORMATS`), from its extension, else its first bytes.

    Raises
    ------
    InputError
        An ``.asf`` (the skeleton, not the motion), or content of no known format.
    """
    p = check_input_file(path, "path", what="motion file")
    ext = p.suffix.lower()
    if ext == ".asf":
        raise fail("path", "a motion file (the .amc of this ASF skeleton)", str(p), "Pass the .amc file; its .asf is found beside it (or pass asf=).")
    if ext == ".npz":
        return "motion3d" if _is_motion3d_npz(p) else "table"
    if ext in _EXTENSIONS:
        return _EXTENSIONS[ext]
    with open(p, "rb") as fh:
        head = fh.read(4096)
    if head.lstrip().startswith(b"HIERARCHY"):
        return "bvh"
    if head[:4] == b"PK\x03\x04":
        return "motion3d" if _is_motion3d_npz(p) else "table"
    if len(head) >= 512 and head[1] == 0x50:
        return "c3d"
    text = head.decode("utf-8", errors="replace").upper()
    if ":FULLY-SPECIFIED" in text or ":DEGREES" in text or "\nROOT " in text:
        return "amc"
    if ":BONEDATA" in text or ":HIERARCHY" in text:
        raise fail("path", "a motion file (the .amc of this ASF skeleton)", str(p), "Pass the .amc file and asf=this file.")
    if "," in text or "\t" in text or ";" in text:
        return "table"
    raise fail("path", f"a motion file of a known format ({', '.join(FORMATS)})", str(p), "Pass format= if the extension is unusual.")


def read_motion(
    path: str | os.PathLike,
    *,
    format: str | None = None,  # noqa: A002 - the user's word for it
    skeleton: str | Mapping[str, Any] | None = None,
    fps: float | None = None,
    **options: Any,
) -> Motion3D:
    """Read any supported 3-D motion file as the 12 marker points in metres (project frame, heading kept).

    Parameters
    ----------
    path : path-like
        ``.bvh``; ``.amc`` (its ``.asf`` found beside it, or ``asf=``); ``.c3d``;
        ``.csv``/``.tsv``/``.txt``/``.npz`` joint tables; ``.npz`` files of
        :func:`~vision_motion.motion.save_motion3d`.
    format : {"bvh", "amc", "c3d", "table", "motion3d"}, optional
        Overrides the detection (:func:`detect_format`).
    skeleton : str or dict, optional
        Layout of the points (default detected): a name the format knows
        (``"BN"``, ``"CMU-MAX"``, ``"CMU-MB"``, ``"CMU-ASF"``, ``"PiG"``,
        ``"kinect_v2"``, ``"markers"``) or ``{marker point: joint/bone/marker name}``.
    fps : float, optional
        Frame rate: required by tables without one (Kinect v2 defaults to 30),
        optional for AMC (default 120); for BVH, C3D and motion3d files it
        overrides the stored rate.
    **options
        Passed to the format's reader: ``scale``, ``up``, ``head_offset_m``,
        ``drop_tpose`` (BVH), ``asf`` (AMC), ``max_gap_s`` (C3D, tables).

    Returns
    -------
    Motion3D
        ``meta["format"]`` names the format read.
    """
    fmt = detect_format(path) if format is None else check_choice(format, "format", FORMATS)
    sk = "auto" if skeleton is None else skeleton
    if fmt == "motion3d":
        if skeleton is not None or options:
            raise fail("skeleton", "no layout options for a motion3d file (its points are already chosen)", skeleton if skeleton is not None else ", ".join(options))
        motion = load_motion3d(path)
    elif fmt == "bvh":
        motion = read_bvh(path, skeleton=sk, **options)  # type: ignore[arg-type]
    elif fmt == "amc":
        motion = read_amc(path, skeleton=sk, fps=fps, **options)  # type: ignore[arg-type]
    elif fmt == "c3d":
        motion = read_c3d(path, skeleton=sk, **options)  # type: ignore[arg-type]
    else:
        motion = read_table(path, skeleton=sk, fps=fps, **options)  # type: ignore[arg-type]
    if fps is not None and fmt in ("bvh", "c3d", "motion3d"):
        fps = check_number(fps, "fps", low=0, low_inclusive=False)
        log.info("%s: frame rate %.4g fps replaces the stored %.4g", path, fps, motion.fps)
        motion = motion.replace(fps=fps, meta={**motion.meta, "fps_in_file": motion.fps})
    return motion.replace(meta={**motion.meta, "format": fmt})
