"""``vision-motion classify``: the locomotion style of a clip, its tracks or its pattern."""
from __future__ import annotations

import argparse
from typing import Any

# add_model_argument, load_model_arg and load_input_pattern live in _common; they stay importable from here
# for command modules that still import them from classify (cli/morph.py, cli/render.py)
from ._common import (add_max_cycles_argument, add_model_argument, add_tracker_arguments, analyse_input, format_quality,
                      load_input_pattern, load_model_arg, progress_enabled)

HELP = "classify the locomotion style of a clip (.mp4), tracks (.tracks.npz) or pattern (.pattern.npz)"
DESCRIPTION = (
    "Bring the movement into correspondence with the model's prototypes, estimate the weights of the linear "
    "combination (MSRM) and report the discrimination functions D_k. The label is the class with D_k > 0.5, "
    "else 'unknown'. Without --model the built-in model (walk, run, limp, march) is used."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="INPUT", help="a marker video, a .tracks.npz or a .pattern.npz")
    add_model_argument(p)
    add_max_cycles_argument(p)
    add_tracker_arguments(p)
    p.add_argument("--json", action="store_true", help='print {"label", "scores", "weights", "probability", "probabilities", "fit_residual", '
                   '"correspondence_cost", "fit_quality", "warnings"} as JSON, with "quality" (the tracks\' quality report, null for a .pattern.npz)')


def format_scores(res: dict[str, Any], top: int = 5, quality: dict[str, Any] | None = None) -> str:
    """A short human-readable report of a classification (and of the tracks' ``quality`` report)."""
    lines = [f"label: {res['label']}"]
    if res.get("probability") is not None:
        lines.append(f"probability: {res['probability']:.3f} (calibrated)")
    if res.get("fit_quality") is not None:
        lines.append(f"fit quality: {res['fit_quality']:.2f} (above 1: outside the model's span)")
    lines += [f"warning: {w}" for w in res.get("warnings") or ()]
    lines += format_quality(quality)
    lines.append("scores (D_k):")
    lines += [f"  {k:10s} {v:6.3f}" for k, v in sorted(res["scores"].items(), key=lambda kv: -kv[1])]
    w = sorted(res["weights"].items(), key=lambda kv: -abs(kv[1]))[:top]
    lines.append(f"largest weights (of {len(res['weights'])} prototypes):")
    lines += [f"  {k:28s} {v:6.3f}" for k, v in w]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable

    result, quality = analyse_input(args)
    res = result.classification()  # the classification part of the one pass (cli/analyse.py)
    print(json.dumps(to_jsonable({**res, "quality": quality}), indent=2) if args.json else format_scores(res, quality=quality))
    return 0
