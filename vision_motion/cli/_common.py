"""Helpers shared by the command modules: the ``--model`` option, input loading and error naming.

Command modules import from here, never from each other. Nothing heavy is
imported at module level, so building the parser stays fast.
"""
from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any


def add_model_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--model MODEL_DIR`` (a folder from ``vision-motion train``; default the built-in model)."""
    p.add_argument("--model", default=None, metavar="MODEL_DIR",
                   help="model folder from 'vision-motion train' (default: the built-in model)")


def load_model_arg(model_dir: str | None) -> Any:
    """The model named by --model, or the built-in one."""
    from ..model import default_model, load_model

    return default_model() if model_dir is None else load_model(model_dir)


def load_input_pattern(path: str, model: Any, progress: bool, max_cycles: int | None = None) -> Any:
    """Any supported input -> Pattern (video: track, fill gaps, normalise), phase-aligned to the model's prototypes.

    ``max_cycles``: the ``--max-cycles`` value (None = the library's default, 0 = no bound).
    """
    from .._checks_pattern import check_moving_cycle
    from ..pipeline import alignment_reference, load_pattern

    kw = {} if max_cycles is None else {"max_cycles": max_cycles or None}
    pattern = load_pattern(path, reference=alignment_reference(model), progress=progress, **kw)
    return check_moving_cycle(pattern, "input", source=path)


def add_max_cycles_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--max-cycles N``: most gait cycles of a clip analysed (default the library's, 0 = no bound)."""
    p.add_argument("--max-cycles", type=int, default=None, metavar="N",
                   help="most gait cycles of a clip analysed (default 8; 0 = all; bounds the time of long clips)")


def analyse_input(args: argparse.Namespace) -> Any:
    """The one pass of ``analyse``, ``classify`` and ``estimate``: model, pattern, then its AnalysisResult."""
    model = load_model_arg(args.model)
    pattern = load_input_pattern(args.input, model, progress_enabled(args), getattr(args, "max_cycles", None))
    return model.analyse(pattern)


def progress_enabled(args: argparse.Namespace) -> bool:
    """Whether a command should show progress bars (not with ``--quiet``)."""
    return not getattr(args, "quiet", False)


def flag_names(parser: argparse.ArgumentParser, extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Library parameter name -> the name the user typed, for one command's parser.

    Each argparse action's ``dest`` maps to its long option string (``size`` ->
    ``--size``; the first one when there is no long form) or, for a positional,
    to the name its usage line shows (the metavar, else the dest). ``extra``
    adds library parameters that differ from every ``dest`` (e.g.
    ``{"background": "--no-background"}``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's sub-parser, after its arguments were added.
    extra : mapping of str to str, optional
        Further library parameter -> option name pairs; they win over the derived ones.

    Returns
    -------
    dict of str to str
    """
    names: dict[str, str] = {}
    for action in parser._actions:  # argparse keeps no public list of a parser's actions
        if action.dest in (argparse.SUPPRESS, None):
            continue
        if action.option_strings:
            longs = [s for s in action.option_strings if s.startswith("--")]
            names[action.dest] = (longs or action.option_strings)[0]
        else:
            names[action.dest] = action.metavar if isinstance(action.metavar, str) else action.dest
    names.update(extra or {})
    return names


def error_message(exc: BaseException, names: Mapping[str, str]) -> str:
    """The message of ``exc`` with its leading ``param:`` renamed to the command's option.

    Only errors that carry the library's parameter name (``exc.param``, set by
    :func:`vision_motion._validation.fail`) and start with it are renamed; a
    parameter with a qualifier (``"size width"``) has its first word renamed,
    and so has the default fix of :func:`~vision_motion._validation.check_number`
    (``"Choose <param> within [lo, hi]."``), which names the parameter again.
    """
    msg = str(exc)
    param = getattr(exc, "param", None)
    if not param or not msg.startswith(f"{param}:"):
        return msg
    head, sep, rest = param.partition(" ")
    if head not in names or names[head] == head:
        return msg
    flag = names[head] + sep + rest
    return flag + msg[len(param):].replace(f" Choose {param} within ", f" Choose {flag} within ")
