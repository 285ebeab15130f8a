"""Atomic file output and safe loading of open formats (JSON and NPZ).

Every output is written to a temporary file in the destination folder and
renamed over the target only when it is complete, so an interrupted run never
leaves a half-written file and never replaces a good file with a broken one.
Temporary files left by a killed run are removed by the next write of the same
target. NPZ files are always read with ``allow_pickle=False``, and their
declared sizes are checked before anything is inflated; JSON is read with a
nesting limit.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import stat
import time
import tokenize
import uuid
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import check_input_file, check_output_path, fail
from .errors import InputError

VIDEO_EXTENSIONS: tuple[str, ...] = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".mpg", ".mpeg", ".webm", ".wmv")
"""File endings treated as video (lower case)."""

NPZ_MAX_BYTES: int = 1 << 30
"""Largest total uncompressed size (bytes) of an NPZ that is read; the sizes a
file declares are checked against it before anything is inflated."""

JSON_MAX_DEPTH: int = 64
"""Deepest nesting of arrays and objects accepted in a JSON document (ours nest a few levels)."""

TEMP_PREFIX: str = ".vm-partial-"
"""Start of the name of every temporary output file (see :func:`atomic_path`)."""

_PROCESS_START = time.time()
_MAX_TEMP_SUFFIX = 16
_NPY_MAX_HEADER = 10000  # numpy's own default limit for np.load


# ------------------------------------------------------------------------------------------------ writing

def _temp_key(target: Path) -> str:
    """Name start shared by every temporary file of ``target`` (prefix + a digest of its name)."""
    return TEMP_PREFIX + hashlib.sha1(os.fsencode(target.name)).hexdigest()[:12] + "-"  # literal: 12 hex digits of the digest


def _legacy_temp(target: Path) -> re.Pattern[str]:
    """Temporary names of earlier versions (``.<stem>.partial-<8 hex><suffix>``, numpy's ``.npz`` appended)."""
    return re.compile(rf"\.{re.escape(target.stem)}\.partial-[0-9a-f]{{8}}{re.escape(target.suffix)}(\.npz)?")


@contextlib.contextmanager
def _folder_lock(folder: Path, exclusive: bool) -> Iterator[bool]:
    """flock ``folder``: shared while writing into it, exclusive (non-blocking) to clean up; yields whether it is held."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no locking, no clean-up
        yield False
        return
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        yield False
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB if exclusive else fcntl.LOCK_SH)
            held = True
        except OSError:
            held = False
        yield held
    finally:
        os.close(fd)  # releases the lock


def clean_stale_temps(target: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that killed runs left for ``target``; return them.

    Only regular files named like a temporary of ``target`` (this version's or
    an earlier one's) that are older than this process are removed, and only
    while no other writer holds the folder (writers hold it shared while they
    write, so a file found then is not being written).
    """
    t = Path(os.fspath(target))
    folder = t.parent if str(t.parent) else Path(".")
    key, legacy = _temp_key(t), _legacy_temp(t)
    removed: list[Path] = []
    with _folder_lock(folder, exclusive=True) as held:
        if not held:
            return removed
        try:
            entries = list(os.scandir(folder))
        except OSError:
            return removed
        for e in entries:
            if not (e.name.startswith(key) or legacy.fullmatch(e.name)):
                continue
            try:
                st = e.stat(follow_symlinks=False)
                if stat.S_ISREG(st.st_mode) and st.st_mtime < _PROCESS_START:
                    os.unlink(e.path)
                    removed.append(Path(e.path))
            except OSError:
                continue
    return removed


def temp_path(target: Path) -> Path:
    """A new temporary name beside ``target`` that :func:`clean_stale_temps` recognises (short, same suffix)."""
    suffix = target.suffix if len(target.suffix) <= _MAX_TEMP_SUFFIX else ""
    return target.with_name(f"{_temp_key(target)}{os.getpid()}-{uuid.uuid4().hex[:6]}{suffix}")


def writing_into(folder: Path) -> contextlib.AbstractContextManager[bool]:
    """Hold ``folder`` shared while writing temporaries into it, so :func:`clean_stale_temps` leaves them alone."""
    return _folder_lock(folder if str(folder) else Path("."), exclusive=False)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, param: str = "output") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The temporary name is short (so a target name up to the file system's limit
    still works), starts with :data:`TEMP_PREFIX` and a digest of the target's
    name, and keeps the suffix of ``path`` (``.npz``, ``.mp4`` ...) so that
    writers that choose a format by extension behave the same. On an exception
    the temporary file is removed and ``path`` is left untouched; temporary
    files a killed run left for the same target are removed first
    (:func:`clean_stale_temps`).
    """
    target = check_output_path(path, param)
    clean_stale_temps(target)
    tmp = temp_path(target)
    with writing_into(target.parent):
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


def save_npz(path: str | os.PathLike, arrays: Mapping[str, Any], param: str = "output", *, compress: bool = True) -> Path:
    """Write arrays to an NPZ atomically (no object arrays, so no pickle), under exactly the name given."""
    clean = {}
    for key, value in arrays.items():
        arr = np.asarray(value)
        if arr.dtype == object:
            raise fail(f"{param}[{key!r}]", "a numeric or string array", "an object array", "Convert it to a plain array or JSON.")
        clean[key] = arr
    with atomic_path(path, param) as tmp:
        with open(tmp, "wb") as fh:  # a file object: numpy would append .npz to a name without it
            (np.savez_compressed if compress else np.savez)(fh, **clean)
    return Path(path)


# ------------------------------------------------------------------------------------------------ reading

_JSON_MARK = re.compile(r'["\[\]{}]')
_JSON_STRING_REST = re.compile(r'[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)


def loads_json(text: str, param: str = "input", where: str | None = None) -> Any:
    """Parse JSON text, refusing nesting deeper than :data:`JSON_MAX_DEPTH` before parsing.

    Parameters
    ----------
    text : str
        The document.
    param : str
        Parameter name for the message.
    where : str, optional
        The file (or file and field) the text comes from, for the message.

    Raises
    ------
    InputError
        If the text is not JSON or nests too deeply.
    """
    depth, pos = 0, 0
    while (m := _JSON_MARK.search(text, pos)) is not None:
        c, pos = m.group(), m.end()
        if c == '"':
            end = _JSON_STRING_REST.match(text, pos)
            if end is None:
                break  # an unterminated string: the parser reports it
            pos = end.end()
        elif c in "[{":
            depth += 1
            if depth > JSON_MAX_DEPTH:
                raise fail(param, f"JSON nested at most {JSON_MAX_DEPTH} levels deep", f"{where} (deeper nesting)" if where else "deeper nesting",
                           "The file is corrupt or not from vision-motion; write it again.")
        else:
            depth -= 1
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        what = f"{exc.__class__.__name__}: {exc}"
        raise fail(param, "a valid JSON file", f"{where} ({what})" if where else what, "The file is corrupt; write it again.") from exc


def load_json(path: str | os.PathLike, param: str = "input") -> Any:
    """Read a JSON file, with a clear error when it is missing, corrupt or nested too deeply."""
    p = check_input_file(path, param, what="JSON file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise fail(param, "a valid JSON file", f"{p} ({exc.__class__.__name__}: {exc})", "The file is corrupt; write it again.") from exc
    return loads_json(text, param, str(p))


def _npz_error(param: str, p: Path, what: str) -> Exception:
    what = what if len(what) <= 200 else what[:200] + "..."
    return fail(param, "a valid NPZ file without pickled objects", f"{p} ({what})", "The file is corrupt or not an NPZ; write it again.")


def _check_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, param: str, p: Path) -> None:
    """Read the .npy header of one member and check its declared array against the member's size."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh, max_header_size=_NPY_MAX_HEADER)
        elif version in ((2, 0), (3, 0)):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh, max_header_size=_NPY_MAX_HEADER)
        else:
            raise _npz_error(param, p, f"array {info.filename!r} in .npy format version {version}")
    if dtype.hasobject:
        raise _npz_error(param, p, f"array {info.filename!r} holds pickled objects")
    nbytes = math.prod(int(n) for n in shape) * dtype.itemsize
    if nbytes > info.file_size:
        raise _npz_error(param, p, f"array {info.filename!r} declares {nbytes} bytes of data in a {info.file_size}-byte member")


def load_npz(path: str | os.PathLike, param: str = "input", *, required: tuple[str, ...] = (),
             keys: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Read the arrays of an NPZ with ``allow_pickle=False``, checking declared sizes first.

    The sizes the zip directory declares must add up to at most
    :data:`NPZ_MAX_BYTES`, and every array's ``.npy`` header must fit in its
    member, before any data is inflated (a zip bomb or a header declaring
    10**12 values is refused at once).

    Parameters
    ----------
    path : path-like
        The NPZ file.
    param : str
        Parameter name for the messages.
    required : tuple of str
        Arrays that must be present.
    keys : tuple of str, optional
        Read only these arrays (the others are still size-checked); all when omitted.

    Raises
    ------
    InputError
        If the file is missing, not an NPZ, damaged, too large, needs pickle,
        or lacks a ``required`` key.
    """
    p = check_input_file(path, param, what="NPZ file")
    try:
        with zipfile.ZipFile(p) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            if total > NPZ_MAX_BYTES:
                raise fail(param, f"an NPZ of at most {NPZ_MAX_BYTES} bytes unpacked", f"{p} (declares {total} bytes)",
                           "The file is corrupt or not from vision-motion.")
            names = {}
            for info in infos:
                if not info.filename.endswith(".npy") or info.is_dir():
                    raise _npz_error(param, p, f"member {info.filename!r} is not a .npy array")
                _check_member(zf, info, param, p)
                names[info.filename[: -len(".npy")]] = info
            out = {}
            for k, info in names.items():
                if keys is None or k in keys:
                    with zf.open(info) as fh:
                        out[k] = np.lib.format.read_array(fh, allow_pickle=False, max_header_size=_NPY_MAX_HEADER)
    except InputError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError, RuntimeError,
            KeyError, IndexError, TypeError, SyntaxError, RecursionError, tokenize.TokenError) as exc:
        raise _npz_error(param, p, f"{exc.__class__.__name__}: {exc}" if str(exc) else exc.__class__.__name__) from exc
    missing = [k for k in required if k not in names]
    if missing:
        raise fail(param, f"an NPZ with arrays {', '.join(required)}", f"{p} without {', '.join(missing)}", "Was it written by another program or an older version? Recreate it.")
    return out


def load_npz_header(path: str | os.PathLike, param: str = "input") -> dict[str, Any]:
    """The JSON object stored as the ``header_json`` array of a vision_motion NPZ (only that array is read).

    Raises
    ------
    InputError
        If the file is not a valid NPZ, has no ``header_json``, or it is not a JSON object.
    """
    data = load_npz(path, param, required=("header_json",), keys=("header_json",))
    return header_object(data["header_json"], param, str(path))


def header_object(value: Any, param: str, where: str) -> dict[str, Any]:
    """Parse a ``header_json`` array (a 0-d string) into a dict, with a clear error otherwise."""
    arr = np.asarray(value)
    if arr.ndim != 0 or arr.dtype.kind != "U":
        raise fail(param, "a vision_motion NPZ with a valid header", f"{where} (header_json is not a string)",
                   "Recreate the file with vision-motion.")
    doc = loads_json(str(arr), param, f"{where} header_json")
    if not isinstance(doc, dict):
        raise fail(param, "a vision_motion NPZ with a valid header", f"{where} (header_json is a JSON {type(doc).__name__})",
                   "Recreate the file with vision-motion.")
    return doc
