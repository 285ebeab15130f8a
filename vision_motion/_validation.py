"""Shared input checks for the public boundary.

Every check raises :class:`~vision_motion.errors.InputError` with one message
of the form ``"<param>: expected <expected>, got <got>. <fix>"`` so that users
see which argument is wrong, what it should be and how to fix it.
"""
from __future__ import annotations

import math
import os
import stat
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError


def fail(param: str, expected: str, got: Any, fix: str = "") -> InputError:
    """Build the standard error for a bad argument (raise the returned object).

    Parameters
    ----------
    param : str
        Name of the parameter, option or file that is wrong.
    expected : str
        What it should be.
    got : object
        What was given, formatted with ``str`` (pass ``repr(value)`` to quote
        a user-supplied string).
    fix : str, optional
        One sentence telling the user how to fix it.
    """
    msg = f"{param}: expected {expected}, got {format_value(got)}."
    if fix:
        msg += f" {fix}"
    return InputError(msg, param=param)


def format_value(value: Any) -> Any:
    """A number as short text for a message; anything else unchanged.

    Whole numbers below 10**15 and floats whose shortest repr is short (``-1.0``,
    ``1e+300``) are exact; the others are given with ``{:.6g}``.
    """
    if isinstance(value, (bool, np.bool_)):
        return value
    if isinstance(value, (int, np.integer)):
        return str(int(value)) if abs(int(value)) < 10**15 else f"{float(value):.6g}"
    if isinstance(value, (float, np.floating)):
        text = repr(float(value))
        return text if len(text) <= 10 else f"{float(value):.6g}"
    return value


def check_choice(value: Any, param: str, choices: Iterable[Any], fix: str = "") -> Any:
    """Check that ``value`` is one of ``choices`` and return it."""
    choices = tuple(choices)
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise fail(param, f"one of {listed}", repr(value), fix or f"Use one of {listed}.")
    return value


def check_number(
    value: Any,
    param: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    integer: bool = False,
    fix: str = "",
) -> float:
    """Check a finite real number within optional bounds and return it.

    Returns an ``int`` when ``integer`` is true, else a ``float``.
    """
    ok_type = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if integer:
        ok_type = ok_type and float(value).is_integer() if ok_type else False
    if not ok_type or not math.isfinite(float(value)):
        kind = "a whole number" if integer else "a finite number"
        raise fail(param, kind, _short_repr(value) if isinstance(value, str) else value, fix)
    v = int(value) if integer else float(value)
    lo_ok = low is None or (v >= low if low_inclusive else v > low)
    hi_ok = high is None or (v <= high if high_inclusive else v < high)
    if not (lo_ok and hi_ok):
        lo = "-inf" if low is None else f"{low:.6g}"
        hi = "inf" if high is None else f"{high:.6g}"
        rng = ("[" if low_inclusive else "(") + f"{lo}, {hi}" + ("]" if high_inclusive else ")")
        raise fail(param, f"a value in {rng}", v, fix or f"Choose {param} within {rng}.")
    return v


def check_array(
    arr: Any,
    param: str,
    shape: Sequence[int | None],
    *,
    dtype: Any = np.float64,
    allow_nan: bool = False,
    fix: str = "",
) -> np.ndarray:
    """Convert ``arr`` to a new array of ``dtype`` and check its shape.

    Parameters
    ----------
    arr : array_like
        The input.
    param : str
        Parameter name for the message.
    shape : sequence of int or None
        Expected shape; ``None`` matches any length on that axis.
    dtype : dtype, default float64
        Target dtype.
    allow_nan : bool, default False
        Whether NaN entries are allowed (infinities never are for floats).

    Returns
    -------
    ndarray
        A C-contiguous copy with the requested dtype.
    """
    try:
        out = np.array(arr, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise fail(param, f"a numeric array of shape {_shape_text(shape)}", type(arr).__name__, fix) from exc
    if out.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, out.shape)):
        raise fail(param, f"an array of shape {_shape_text(shape)}", f"shape {out.shape}", fix)
    if out.dtype.kind == "f" and not np.isfinite(out).all():  # one pass for the common, clean case
        if np.isinf(out).any():
            raise fail(param, "finite values", "infinite values", fix or "Remove or interpolate the infinite entries.")
        if not allow_nan and np.isnan(out).any():
            n_bad = int(np.isnan(out).sum())
            raise fail(param, "no NaN values", f"{n_bad} NaN entries", fix or "Fill the gaps first (e.g. vision_motion.preprocess.fill_gaps).")
    return np.ascontiguousarray(out)


def _short_repr(text: str, limit: int = 80) -> str:
    """``repr`` of a user string, cut to about ``limit`` characters."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + f"... ({len(text)} characters)"


def _shape_text(shape: Sequence[int | None]) -> str:
    """``(n, 12, 2)``-style text of an expected shape (``None`` = any length)."""
    return "(" + ", ".join("n" if s is None else str(s) for s in shape) + (",)" if len(shape) == 1 else ")")


def as_rng(random_state: Any) -> np.random.Generator:
    """Turn ``None``, an int seed or a Generator into a :class:`numpy.random.Generator`."""
    if random_state is None or isinstance(random_state, (int, np.integer)) and not isinstance(random_state, bool):
        return np.random.default_rng(random_state)
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(0, 2**31 - 1))
    raise fail("random_state", "None, an int seed or a numpy Generator", type(random_state).__name__)


def check_path(path: Any, param: str = "path") -> Path:
    """Turn a str or path-like into a :class:`~pathlib.Path`, refusing what no file system accepts (a NUL byte)."""
    try:
        text = os.fspath(path)
    except TypeError as exc:
        raise fail(param, "a file path", type(path).__name__) from exc
    if (b"\0" if isinstance(text, bytes) else "\0") in text:
        raise fail(param, "a path without NUL bytes", _short_repr(os.fsdecode(text)), "Remove the NUL character from the name.")
    return Path(text)


def check_input_file(path: Any, param: str = "input", *, what: str = "file") -> Path:
    """Check that ``path`` names an existing, non-empty, readable regular file."""
    p = check_path(path, param)
    if not p.exists():
        raise fail(param, f"an existing {what}", str(p), "Check the path and spelling.")
    if not p.is_file():
        raise fail(param, f"a {what}, not a folder", str(p), f"Name a {what} inside that folder.")
    if p.stat().st_size == 0:
        raise fail(param, f"a non-empty {what}", f"{p} (0 bytes)", "The file is empty; record or copy it again.")
    if not os.access(p, os.R_OK):
        raise fail(param, f"a readable {what}", str(p), "Fix the file permissions.")
    return p


_SPECIAL_FILES = ((stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
                  (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def check_output_path(path: Any, param: str = "output") -> Path:
    """Check that the folder of an output path exists and that the path is new or a regular file.

    A folder, a named pipe, a device or a socket at the path is refused:
    outputs are written to a temporary file and renamed over the path, which
    would replace such a node by a regular file.
    """
    p = check_path(path, param)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise fail(param, "a path in an existing folder", str(p), f"Create the folder first: mkdir -p {parent}")
    if p.is_dir():
        raise fail(param, "a file path, not a folder", str(p), "Add a file name.")
    try:
        mode = p.stat().st_mode
    except OSError:
        return p  # new (or a dangling link, which the rename replaces)
    for test, what in _SPECIAL_FILES:
        if test(mode):
            raise fail(param, "a new or regular file", f"{p} ({what})", "Name a regular file; vision-motion does not write into pipes or devices.")
    return p


def check_not_input(output: Any, inputs: Iterable[Any], param: str = "output") -> None:
    """Refuse an output path that names one of the ``inputs`` (same path, or the same file through a link).

    ``None`` entries of ``inputs`` are skipped.
    """
    out = check_path(output, param)
    for inp in inputs:
        if inp is None:
            continue
        src = Path(os.fspath(inp))
        if "\0" in str(src):
            continue  # not a path; its own check names it
        try:
            same = out.exists() and src.exists() and os.path.samefile(out, src)
        except (OSError, ValueError):
            same = False
        if same or out.resolve() == src.resolve():
            raise fail(param, "a path other than the input", f"{out} (the input {src})",
                       "Choose another output name; vision-motion never writes over its input.")
