"""Atomic file output and safe loading of open formats (JSON and NPZ).

Every output is written to a temporary file in the destination folder and
renamed over the target only when it is complete, so an interrupted run never
leaves a half-written file and never replaces a good file with a broken one.
NPZ files are always read with ``allow_pickle=False``.
"""
from __future__ import annotations

import contextlib
import json
import os
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import check_input_file, check_output_path, fail

VIDEO_EXTENSIONS: tuple[str, ...] = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".mpg", ".mpeg", ".webm", ".wmv")
"""File endings treated as video (lower case)."""


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, param: str = "output") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The temporary name keeps the suffix of ``path`` (``.npz``, ``.mp4`` ...)
    so that writers that choose a format by extension behave the same. On an
    exception the temporary file is removed and ``path`` is left untouched.
    """
    target = check_output_path(path, param)
    tmp = target.with_name(f".{target.stem}.partial-{uuid.uuid4().hex[:8]}{target.suffix}")
    try:
        yield tmp
        if not tmp.exists():
            raise fail(param, "a written file", "nothing written", "This is a bug in vision_motion; please report it.")
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and paths into JSON-friendly types."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def save_json(path: str | os.PathLike, obj: Any, param: str = "output") -> Path:
    """Write ``obj`` as indented JSON atomically; return the final path."""
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n"
    with atomic_path(path, param) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def load_json(path: str | os.PathLike, param: str = "input") -> Any:
    """Read a JSON file, with a clear error when it is missing or corrupt."""
    p = check_input_file(path, param, what="JSON file")
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise fail(param, "a valid JSON file", f"{p} ({exc.__class__.__name__}: {exc})", "The file is corrupt; write it again.") from exc


def save_npz(path: str | os.PathLike, arrays: Mapping[str, Any], param: str = "output", *, compress: bool = True) -> Path:
    """Write arrays to an NPZ atomically (no object arrays, so no pickle)."""
    clean = {}
    for key, value in arrays.items():
        arr = np.asarray(value)
        if arr.dtype == object:
            raise fail(f"{param}[{key!r}]", "a numeric or string array", "an object array", "Convert it to a plain array or JSON.")
        clean[key] = arr
    with atomic_path(path, param) as tmp:
        (np.savez_compressed if compress else np.savez)(tmp, **clean)
    return Path(path)


def load_npz(path: str | os.PathLike, param: str = "input", *, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read every array of an NPZ with ``allow_pickle=False``.

    Raises
    ------
    InputError
        If the file is missing, not an NPZ, needs pickle, or lacks a ``required`` key.
    """
    p = check_input_file(path, param, what="NPZ file")
    try:
        with np.load(p, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
    except (ValueError, OSError, EOFError) as exc:
        raise fail(param, "a valid NPZ file without pickled objects", f"{p} ({exc})", "The file is corrupt or not an NPZ; write it again.") from exc
    missing = [k for k in required if k not in out]
    if missing:
        raise fail(param, f"an NPZ with arrays {', '.join(required)}", f"{p} without {', '.join(missing)}", "Was it written by another program or an older version? Recreate it.")
    return out
