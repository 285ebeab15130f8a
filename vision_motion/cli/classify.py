"""``vision-motion classify``: the locomotion style of a clip, its tracks or its pattern."""
from __future__ import annotations

import argparse
from typing import Any

from ._common import add_analysis_arguments, analyse_input, format_quality, print_result

HELP = "classify the locomotion style of a clip (.mp4), tracks (.tracks.npz) or pattern (.pattern.npz)"
DESCRIPTION = (
    "Bring the movement into correspondence with the model's prototypes, estimate the weights of the linear "
    "combination (MSRM) and report the discrimination functions D_k. The label is the class with D_k > 0.5, "
    "else 'unknown'. Without --model the built-in model (walk, run, limp, march) is used."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_analysis_arguments(p, '{"label", "scores", "weights", "probability", "probabilities", "fit_residual", "correspondence_cost", '
                              '"fit_quality", "warnings", "limp_probability", "asymmetry"}')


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
    result, quality = analyse_input(args)
    res = result.classification()  # the classification part of the one pass (cli/analyse.py)
    return print_result(args, res, quality, format_scores(res, quality=quality))
