"""Command-line interface: ``vision-motion <command> ...``.

Each sub-command lives in its own module of this package (``render.py``,
``track.py``, ...) and defines

- ``HELP``: a one-line summary,
- ``add_arguments(parser)``: its options (argparse only; no heavy imports),
- ``run(args) -> int``: calls one library function and saves or prints.

A module may define ``ALIASES`` (older command names that keep working).

A module may also define ``PARAM_NAMES`` (library parameter -> option name)
for library parameters whose name differs from every option's ``dest``.
Modules are discovered automatically, so adding a command is adding a file;
helpers shared by several commands live in ``_common.py``.
Errors caused by the input (:class:`~vision_motion.errors.VisionMotionError`,
``OSError``) are printed as one ``error: ...`` line with exit code 2, the
library's parameter name (``InputError.param``) replaced by the command's
option (``size`` -> ``--size``); the traceback is shown only with ``--debug``.
Usage errors (argparse) are one ``error: ...`` line with exit code 2 as well.
``-q``, ``-v`` and ``--debug`` may come before or after the command.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence
from typing import NoReturn

from .. import __version__
from .._log import close_progress_bars
from ..errors import VisionMotionError
from ._common import error_message, flag_names, progress_enabled

__all__ = ["EXIT_INTERNAL", "EXIT_OK", "EXIT_USAGE", "build_parser", "main", "progress_enabled"]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors as one ``error: ...`` line (exit 2), like every other error of the command line."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"error: {message.rstrip('.')}. See '{self.prog} --help'.\n")


def _common_options(defaults: bool) -> argparse.ArgumentParser:
    """-q, -v, --debug; a command's copy has no defaults, so the same option given before the command is kept."""
    common = argparse.ArgumentParser(add_help=False)
    kw = {} if defaults else {"default": argparse.SUPPRESS}
    common.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bars (shown only when stderr is a terminal), only warnings and errors", **kw)
    common.add_argument("-v", "--verbose", action="store_true", help="log progress messages (INFO)", **kw)
    common.add_argument("--debug", action="store_true", help="show the full traceback on errors", **kw)
    return common


def _command_modules() -> list[tuple[str, object]]:
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        mods.append((info.name.replace("_", "-"), importlib.import_module(f"{__name__}.{info.name}")))
    return mods


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with one sub-parser per command module.

    ``-q``, ``-v`` and ``--debug`` work before or after the command.
    """
    parser = _Parser(
        prog="vision-motion",
        description="Recognise and synthesise locomotion with morphable motion models (Giese & Poggio, IJCV 2000).",
        parents=[_common_options(defaults=True)],
    )
    parser.add_argument("--version", action="version", version=f"vision-motion {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    common = _common_options(defaults=False)
    for name, mod in _command_modules():
        p = sub.add_parser(name, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP), parents=[common],
                           aliases=list(getattr(mod, "ALIASES", ())))
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _flag_names=flag_names(p, getattr(mod, "PARAM_NAMES", None)))
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.DEBUG if args.debug else logging.INFO if args.verbose else logging.WARNING
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    logger = logging.getLogger("vision_motion")
    logger.handlers[:] = [handler]
    logger.setLevel(level)
    logger.propagate = False


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 2 bad input, 1 internal error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    _configure_logging(args)
    from .._threads import blas_threads

    try:
        with blas_threads(1):  # the chain's matrices are small: one BLAS thread is faster (vision_motion._threads)
            return int(args._run(args) or EXIT_OK)
    except VisionMotionError as exc:
        close_progress_bars()
        if args.debug:
            raise
        print(f"error: {error_message(exc, args._flag_names)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        close_progress_bars()
        if args.debug:
            raise
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"error: {where}{exc.strerror or exc}. Check the path, free space and permissions.", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("error: interrupted; finished outputs are kept, partial ones removed.", file=sys.stderr)
        return 130

