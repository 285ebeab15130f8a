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
    found, and how to fix it.
    """


class SolverError(VisionMotionError, RuntimeError):
    """A numerical solver (e.g. the MSRM quadratic programme) did not succeed."""
