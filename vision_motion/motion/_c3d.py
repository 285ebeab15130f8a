"""C3D import (gait-lab marker files) through the maintained ``ezc3d`` library: the 12 points and the gait events.

Each point is a weighted mean of markers (:data:`~vision_motion.motion.C3D_SKELETONS`,
Plug-in Gait by default: the head is the mean of the four head markers, the
hip centre the pelvis centre ...). Marker gaps (NaN in ezc3d) of up to
``max_gap_s`` are filled by linear interpolation (held at the ends) before the
means; longer gaps are refused. The gait events (foot strike / foot off) are
kept in ``meta["events"]``, each with its frame index in the returned clip.

ezc3d crashes the interpreter on some truncated files, so :func:`check_c3d_file`
checks the header, parameter section and data size against the file length
before ezc3d opens it.
"""
from __future__ import annotations

import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._log import get_logger
from .._validation import check_choice, check_input_file, check_number, fail
from ..markers import MARKER_NAMES
from ._container import Motion3D, to_world
from ._skeletons import C3D_SKELETONS, CUSTOM, PIG, check_mapping

log = get_logger("c3d")

_UNITS_M = {"mm": 0.001, "cm": 0.01, "m": 1.0, "dm": 0.1, "in": 0.0254, "inch": 0.0254}
_BLOCK = 512
_PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC (little-endian words), MIPS


def check_c3d_file(path: Path) -> None:
    """Refuse a file that is not a complete C3D file (header, parameter section, data size), without opening it in ezc3d.

    Raises
    ------
    InputError
        Not a C3D file, or truncated.
    """
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(_BLOCK)
        if len(head) < _BLOCK or head[1] != 0x50 or head[0] < 2:
            raise fail(str(path), "a C3D file (a 512-byte header whose second byte is 0x50)", f"{size} bytes that are not one", "Is this a C3D motion-capture file?")
        param_at = (head[0] - 1) * _BLOCK
        fh.seek(param_at)
        phead = fh.read(4)
    if len(phead) < 4 or phead[3] not in _PROCESSORS:
        raise fail(str(path), "a C3D parameter section with a processor type of 84, 85 or 86", "none" if len(phead) < 4 else f"type {phead[3]}", "The file is truncated or not a C3D file.")
    end = _PROCESSORS[phead[3]]
    _, n_points, n_analog, first, last = struct.unpack(end + "5H", head[:10])
    data_block = struct.unpack(end + "H", head[16:18])[0]
    scale_bytes = head[12:16]  # literal: byte offsets of the C3D header
    is_float = (scale_bytes[1] if phead[3] == 85 else struct.unpack(end + "I", scale_bytes)[0] >> 24) & 0x80
    param_end = param_at + phead[2] * _BLOCK
    n_frames = max(0, last - first + 1)
    data_size = n_frames * (4 * n_points + n_analog) * (4 if is_float else 2)
    need = max(param_end, (data_block - 1) * _BLOCK + data_size)
    if data_block < 1 or size < need:
        raise fail(str(path), f"a complete C3D file of at least {need} bytes ({n_frames} frames of {n_points} points, as its header says)", f"{size} bytes", "The file is truncated; copy or export it again.")


def _fill_gaps(x: np.ndarray, max_gap: int) -> tuple[np.ndarray, int]:
    """Fill NaN runs of at most ``max_gap`` frames of ``x (n, 3)`` linearly (held at the ends); return it and the longest run."""
    bad = np.isnan(x).any(axis=1)
    if not bad.any():
        return x, 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(int), [0]])))
    longest = int((edges[1::2] - edges[::2]).max())
    if longest > max_gap or bad.all():
        return x, longest if not bad.all() else x.shape[0]
    t = np.arange(x.shape[0])
    good = ~bad
    return np.stack([np.interp(t, t[good], x[good, k]) for k in range(3)], axis=1), longest


def _recipe(skeleton: str | Mapping[str, Any]) -> tuple[str, dict[str, tuple[dict[str, float], ...]]]:
    if isinstance(skeleton, Mapping):
        out = {}
        for m, v in check_mapping(skeleton).items():
            labels = [v] if isinstance(v, str) else list(v)  # type: ignore[arg-type]
            if not labels or not all(isinstance(s, str) for s in labels):
                raise fail("skeleton", f"a marker label or a list of labels for point {m!r}", repr(v), "Map each point to a C3D label or a list whose mean plays it.")
            out[m] = ({s: 1.0 / len(labels) for s in labels},)
        return CUSTOM, out
    check_choice(skeleton, "skeleton", ("auto", *C3D_SKELETONS), f"Use 'auto', {', '.join(repr(k) for k in C3D_SKELETONS)} or a dict {{marker point: label or list of labels}}.")
    name = PIG if skeleton == "auto" else skeleton
    return name, C3D_SKELETONS[name]


def _events(params: Mapping[str, Any], rate: float, first_frame: int) -> list[dict[str, Any]]:
    """Gait events of the EVENT group, sorted by time; ``frame`` counts from the first frame of the data."""
    ev = params.get("EVENT")
    if not ev or "TIMES" not in ev:
        return []
    times = np.asarray(ev["TIMES"]["value"], dtype=float).reshape(2, -1) if np.size(ev["TIMES"]["value"]) else np.zeros((2, 0))
    used = int(np.ravel(ev.get("USED", {}).get("value", [times.shape[1]]))[0])
    labels = list(ev.get("LABELS", {}).get("value", []))
    contexts = list(ev.get("CONTEXTS", {}).get("value", []))
    out = []
    for k in range(min(used, times.shape[1])):
        t = float(times[0, k] * 60.0 + times[1, k])  # (minutes, seconds)
        out.append({
            "label": str(labels[k]).strip() if k < len(labels) else "",
            "context": str(contexts[k]).strip() if k < len(contexts) else "",
            "time_s": t,
            "frame": int(round(t * rate)) - first_frame,
        })
    return sorted(out, key=lambda e: (e["time_s"], e["context"], e["label"]))


def read_c3d(
    path: str | os.PathLike,
    *,
    skeleton: str | Mapping[str, str | Sequence[str]] = "auto",
    up: str = "z",
    max_gap_s: float = 0.25,
    scale: float | None = None,
) -> Motion3D:
    """Read a C3D marker file as the 12 marker points in metres (project frame, heading kept), with its gait events.

    Parameters
    ----------
    path : path-like
        The ``.c3d`` file.
    skeleton : {"auto", "PiG"} or dict
        Which markers play the 12 points: the Plug-in Gait recipe, or
        ``{marker point: label or list of labels}`` (a list plays its mean).
    up : {"z", "y"}, default "z"
        Up axis of the lab frame (gait labs are Z-up).
    max_gap_s : float, default 0.25
        Longest marker gap (seconds) filled by interpolation; longer gaps are refused.
    scale : float, optional
        Metres per file unit; default from ``POINT:UNITS`` (``mm`` ...).

    Returns
    -------
    Motion3D
        ``fps`` = ``POINT:RATE``; ``meta["events"]``: list of ``{"label",
        "context", "time_s", "frame"}`` (``frame`` indexes the clip and may fall
        outside it); ``meta["gaps_filled"]``: ``{label: frames filled}``.

    Raises
    ------
    InputError
        Not a C3D file, truncated, markers of the recipe missing, gaps longer
        than ``max_gap_s``, unknown units.
    """
    p = check_input_file(path, "path", what="C3D file")
    check_choice(up, "up", ("y", "z"))
    max_gap_s = check_number(max_gap_s, "max_gap_s", low=0)
    check_c3d_file(p)
    import ezc3d  # a hard dependency, imported here to keep `import vision_motion` fast

    try:
        c3d = ezc3d.c3d(str(p))
    except (OSError, RuntimeError, ValueError) as exc:
        raise fail(str(p), "a C3D file ezc3d can read", str(exc)[:120], "The file is corrupt or not a C3D file.") from exc
    params = c3d["parameters"]
    point = params.get("POINT", {})
    labels = [str(s).strip() for s in point.get("LABELS", {}).get("value", [])]
    for extra in ("LABELS2", "LABELS3"):
        labels += [str(s).strip() for s in point.get(extra, {}).get("value", [])]
    pts = np.asarray(c3d["data"]["points"][:3], dtype=np.float64)  # (3, n_points, n_frames)
    labels = labels[: pts.shape[1]]
    rate = float(c3d["header"]["points"]["frame_rate"])
    if not rate > 0 or pts.shape[2] == 0:
        raise fail(str(p), "a C3D file with 3-D points at a positive rate", f"{pts.shape[2]} frames at {rate:g} Hz", "Export the trial with its marker trajectories.")
    unit_value = np.ravel(point.get("UNITS", {}).get("value", []))
    unit = str(unit_value[0]).strip().lower() if unit_value.size else "mm"  # C3D's conventional default
    if scale is None:
        if unit not in _UNITS_M:
            raise fail(str(p), f"POINT:UNITS of {', '.join(_UNITS_M)}", repr(unit), "Pass scale=metres per file unit.")
        scale, units = _UNITS_M[unit], unit
    else:
        scale = check_number(scale, "scale", low=0, low_inclusive=False)
        units = f"{scale:g} m"
    name, recipe = _recipe(skeleton)
    index = {lab: i for i, lab in enumerate(labels)}
    max_gap = int(round(max_gap_s * rate))
    cache: dict[str, np.ndarray] = {}
    filled: dict[str, int] = {}
    world = np.empty((pts.shape[2], len(MARKER_NAMES), 3))
    used_names = []
    for m_i, m in enumerate(MARKER_NAMES):
        alt = next((a for a in recipe[m] if all(lab in index for lab in a)), None)
        if alt is None:
            need = " or ".join("+".join(a) for a in recipe[m])
            raise fail(f"{p} skeleton", f"the markers of point {m!r} ({need}) of the {name} recipe", f"a file without {', '.join(lab for lab in recipe[m][0] if lab not in index)}", "Pass skeleton={marker point: label or labels} for other marker sets.")
        acc = np.zeros((pts.shape[2], 3))
        for lab, w in alt.items():
            if lab not in cache:
                x, longest = _fill_gaps(pts[:, index[lab]].T.copy(), max_gap)
                if np.isnan(x).any():
                    raise fail(str(p), f"marker {lab!r} with gaps of at most {max_gap_s:g} s ({max_gap} frames)", f"a gap of {longest} frames", "Fill the gaps in the lab software, or pass a larger max_gap_s.")
                if longest:
                    filled[lab] = int(np.isnan(pts[:, index[lab]]).any(axis=0).sum())
                cache[lab] = x
            acc += w * cache[lab]
        world[:, m_i] = acc
        used_names.append("+".join(alt))
    first_frame = int(c3d["header"]["points"]["first_frame"])
    events = _events(params, rate, first_frame)
    meta: dict[str, Any] = {
        "format": "c3d", "up_axis_in_file": up, "n_markers_in_file": len(labels), "first_frame": first_frame,
        "events": events, "gaps_filled": filled,
    }
    if filled:
        log.info("%s: filled marker gaps %s", p, filled)
    out = Motion3D(joints3d=to_world(world * scale, up), fps=rate, skeleton=name, source=str(p), units=units, scale=float(scale),
                   joint_names=tuple(used_names), meta=meta)
    log.info("%s: %s markers, %d frames at %.4g fps, %d events", p, name, out.n_frames, out.fps, len(events))
    return out


def gait_events(motion: Motion3D, label: str | None = None, context: str | None = None) -> list[dict[str, Any]]:
    """The gait events of a clip read by :func:`read_c3d` that lie inside it, optionally only one label/context.

    Parameters
    ----------
    motion : Motion3D
    label : str, optional
        e.g. ``"Foot Strike"`` or ``"Foot Off"`` (case-insensitive).
    context : str, optional
        ``"Left"`` or ``"Right"`` (case-insensitive).
    """
    out = []
    for e in motion.meta.get("events", []):
        if not 0 <= e["frame"] < motion.n_frames:
            continue
        if label is not None and e["label"].lower() != label.lower():
            continue
        if context is not None and e["context"].lower() != context.lower():
            continue
        out.append(dict(e))
    return out
