"""Exceptions raised by vision_motion.

Every error caused by the user's input derives from :class:`VisionMotionError`;
the command-line interface turns it into one ``error: ...`` line and exit code 2.
"""
from __future__ import annotations


class VisionMotionError(Exception):
    """Base class of all errors that vision_motion raises on purpose."""


class InputError(VisionMotionError, ValueError):
    """An argument, file or data set is not what the function expects.

    The message names the parameter (or file), what was expected, what was
    found, and how to fix it. ``param`` is the library's name of the wrong
    parameter (or file) when one is known, so that the command-line interface
    can name its own option instead (``param="size"`` -> ``--size``).
    """

    def __init__(self, message: str = "", *, param: str | None = None) -> None:
        super().__init__(message)
        self.param = param


class SolverError(VisionMotionError, RuntimeError):
    """A numerical solver (e.g. the MSRM quadratic programme) did not succeed."""
