"""Helpers shared by the command modules: the ``--model`` and tracker options, input loading, progress and error naming.

Command modules import from here, never from each other. Nothing heavy is
imported at module level, so building the parser stays fast.
"""
from __future__ import annotations

import argparse
import re
import sys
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


def load_input_pattern(path: str, model: Any, progress: bool, max_cycles: int | None = None,
                       tracker_options: Any = None) -> Any:
    """Any supported input -> Pattern (video: track, fill gaps, normalise), phase-aligned to the model's prototypes.

    ``max_cycles``: the ``--max-cycles`` value (None = the library's default, 0 = no bound);
    ``tracker_options``: :func:`tracker_options_arg` of the command's arguments (None = the defaults).
    """
    from .._checks_pattern import check_moving_cycle
    from ..pipeline import alignment_reference, load_pattern

    kw = {} if max_cycles is None else {"max_cycles": max_cycles or None}
    pattern = load_pattern(path, reference=alignment_reference(model), progress=progress,
                           tracker_options=tracker_options, **kw)
    return check_moving_cycle(pattern, "input", source=path)


HUE_TOL_DEFAULT_DEG = 12.0
"""The tracker's default hue band half-width (``vision_motion.tracking.detect.HUE_TOL_DEG``), as text for --help
(the parser imports no numpy; a test checks that they agree)."""

MIN_VISIBLE_DEFAULT = 0.5
"""The default visibility a marker or its partner needs (``vision_motion.symmetry.MIN_FRACTION``), for --help."""


def add_tracker_arguments(p: argparse.ArgumentParser) -> None:
    """Add the tracker options of every command that tracks a clip (the fields of ``pipeline.TrackingOptions``).

    Each option's ``dest`` is the library's parameter name, so the library's
    messages about it name the option (:func:`flag_names`, :func:`error_message`).
    """
    g = p.add_argument_group("tracking a video", "defaults need no tuning on ordinary footage: each clip's colours, "
                             "exposure and clutter are calibrated from the clip itself")
    g.add_argument("--hue-tolerance", dest="hue_tol_deg", type=float, default=None, metavar="DEG",
                   help=f"largest half-width of a marker's hue band, 1-15 degrees (default {HUE_TOL_DEFAULT_DEG:g}); "
                        "wider accepts marker colours farther from the protocol's, narrower rejects objects in neighbouring hues")
    g.add_argument("--min-visible", dest="min_fraction_visible", type=float, default=None, metavar="FRACTION",
                   help=f"share of the frames every marker (or its left/right partner) must be seen in, 0-1 "
                        f"(default {MIN_VISIBLE_DEFAULT:g}); lower accepts longer gaps, 0 any visibility")
    g.add_argument("--search-window", dest="window", type=int, default=None, metavar="PX",
                   help="half-size in pixels of the window searched around each marker's predicted position, 2-512 "
                        "(default: from the marker size); larger follows faster motion")


def tracker_options_arg(args: argparse.Namespace) -> Any:
    """The command's tracker options as a checked ``pipeline.TrackingOptions`` (before any slow work)."""
    from ..pipeline import TrackingOptions

    return TrackingOptions(hue_tol_deg=getattr(args, "hue_tol_deg", None),
                           min_fraction_visible=getattr(args, "min_fraction_visible", None),
                           window=getattr(args, "window", None))


def add_max_cycles_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--max-cycles N``: most gait cycles of a clip analysed (default the library's, 0 = no bound)."""
    p.add_argument("--max-cycles", type=int, default=None, metavar="N",
                   help="most gait cycles of a clip analysed (default 8; 0 = all; bounds the time of long clips)")


def add_analysis_arguments(p: argparse.ArgumentParser, json_keys: str) -> None:
    """The arguments of ``analyse``, ``classify`` and ``estimate``: the input, ``--model``, ``--max-cycles``, the tracker
    options and ``--json`` (whose help lists ``json_keys``, then the ``quality`` report every one of them ends with)."""
    p.add_argument("input", metavar="INPUT", help="a marker video, a .tracks.npz or a .pattern.npz")
    add_model_argument(p)
    add_max_cycles_argument(p)
    add_tracker_arguments(p)
    p.add_argument("--json", action="store_true",
                   help=f"print {json_keys} as JSON, ending with \"quality\" (the tracks' quality report, null for a .pattern.npz)")


def print_result(args: argparse.Namespace, res: Mapping[str, Any], quality: dict[str, Any] | None, text: str) -> int:
    """Print a result of :func:`analyse_input`: with ``--json`` its keys, then ``quality``; else ``text``. Returns 0."""
    import json

    from .._io import to_jsonable

    print(json.dumps(to_jsonable({**res, "quality": quality}), indent=2) if args.json else text)
    return 0


def analyse_input(args: argparse.Namespace) -> tuple[Any, dict[str, Any] | None]:
    """The one pass of ``analyse``, ``classify`` and ``estimate``: model, pattern, then its AnalysisResult.

    Returns the result and the quality report of the clip's tracks
    (:meth:`vision_motion.quality.QualityReport.to_dict`; None for a pattern file).
    """
    options = tracker_options_arg(args)
    model = load_model_arg(args.model)
    pattern = load_input_pattern(args.input, model, progress_enabled(args), getattr(args, "max_cycles", None), options)
    return model.analyse(pattern), pattern.meta.get("quality")


def format_field(value: Any) -> str:
    """A result value for the human-readable outputs: '-' for None, floats (also in ``[lo, hi]``) to 2 decimals."""
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.2f}"
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, float) for v in value):
        return "[" + ", ".join(f"{v:.2f}" for v in value) + "]"
    return str(value)


def format_quality(quality: dict[str, Any] | None) -> list[str]:
    """Text lines of a quality report for the human-readable outputs (none for a pattern file)."""
    if not quality:
        return []
    visible = quality.get("visible") or {}
    worst = min(visible, key=visible.get) if visible else None
    line = f"quality: {'POOR, ' if quality.get('poor') else ''}{quality.get('frames_used')} of {quality.get('frames_decoded')} frames used"
    if worst is not None:
        line += f", least visible marker {worst} ({visible[worst]:.0%})"
    if quality.get("cause"):
        line += f", likely cause: {quality['cause']}"
    return [line, *(f"warning: {w}" for w in quality.get("warnings") or ())]


def progress_enabled(args: argparse.Namespace) -> bool:
    """Whether a command shows progress bars: on a terminal, unless ``--quiet``.

    Like tqdm's ``disable=None``: stderr redirected to a file or a pipe (a log,
    a CI job) gets no bars, whose carriage returns would litter it.
    """
    if getattr(args, "quiet", False):
        return False
    isatty = getattr(sys.stderr, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (OSError, ValueError):  # a closed or detached stream
        return False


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


_ADVICE = re.compile(r"(?<![\w.-])([a-z_][a-z0-9_]*)=([-+]?[\w.]+|'[^'\s]*'|\"[^\"\s]*\")(?![\w{\[(=])")
"""Advice of the form ``name=value`` with a plain value (a number, a word, a quoted word) in a library message
(``Or accept ... with min_fraction_visible=0.35``); a mapping or a call (``skeleton={...}``) has no option form."""


def error_message(exc: BaseException, names: Mapping[str, str]) -> str:
    """The message of ``exc`` with its leading ``param:`` and advised settings renamed to the command's options.

    Only errors that carry the library's parameter name (``exc.param``, set by
    :func:`vision_motion._validation.fail`) and start with it have that
    renamed; a parameter with a qualifier (``"size width"``) has its first word
    renamed, and so has the default fix of
    :func:`~vision_motion._validation.check_number` (``"Choose <param> within
    [lo, hi]."``), which names the parameter again. Advice to set a library
    parameter to a plain value (``name=0.3``, ``name='auto'``) that is one of
    the command's options becomes ``--option value``; other advice is left as it is.
    """
    msg = rename_advice(str(exc), names)
    param = getattr(exc, "param", None)
    if not param or not msg.startswith(f"{param}:"):
        return msg
    head, sep, rest = param.partition(" ")
    if head not in names or names[head] == head:
        return msg
    flag = names[head] + sep + rest
    return flag + msg[len(param):].replace(f" Choose {param} within ", f" Choose {flag} within ")


def rename_advice(msg: str, names: Mapping[str, str]) -> str:
    """``msg`` with advice to set a library parameter to a plain value (``name=0.3``) as ``--option 0.3`` (see :func:`error_message`)."""
    def sub(m: re.Match[str]) -> str:
        flag = names.get(m[1], "")
        return f"{flag} {m[2]}" if flag.startswith("--") else m[0]

    return _ADVICE.sub(sub, msg)
