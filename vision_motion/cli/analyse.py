"""``vision-motion analyse``: style, scores, weights and every parameter of a clip in one pass."""
from __future__ import annotations

import argparse
from typing import Any

from ._common import add_analysis_arguments, analyse_input, format_field, format_quality, print_result

HELP = "classify a clip (.mp4), tracks or pattern and estimate its parameters in one pass"
DESCRIPTION = (
    "Track and normalise the input once, then classify it and estimate its continuous parameters: what "
    "'classify' and 'estimate' print, together (they are views of this). Without --model the built-in model "
    "(walk, run, limp, march) is used."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_analysis_arguments(p, '{"label", "scores", "weights", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", ...}')


def format_result(res: dict[str, Any], top: int = 5, quality: dict[str, Any] | None = None) -> str:
    """A short human-readable report: label, scores, the largest weights, the parameters and the tracks' ``quality``."""
    lines = [f"label: {res['label']}", "scores (D_k):"]
    lines += [f"  {k:10s} {v:6.3f}" for k, v in sorted(res["scores"].items(), key=lambda kv: -kv[1])]
    w = sorted(res["weights"].items(), key=lambda kv: -abs(kv[1]))[:top]
    lines.append(f"largest weights (of {len(res['weights'])} prototypes):")
    lines += [f"  {k:28s} {v:6.3f}" for k, v in w]
    lines.append("parameters:")
    for k, v in res.items():
        if k not in ("label", "scores", "weights", "warnings") and not isinstance(v, dict):
            lines.append(f"  {k:14s} {format_field(v)}")
    lines += [f"warning: {w}" for w in res.get("warnings") or ()]
    lines += format_quality(quality)
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    result, quality = analyse_input(args)
    res = result.to_dict()
    return print_result(args, res, quality, format_result(res, quality=quality))
