"""``vision-motion estimate``: continuous parameters (direction, view angles, degree of marching)."""
from __future__ import annotations

import argparse

from ._common import add_max_cycles_argument, add_model_argument, add_tracker_arguments, analyse_input, format_field, format_quality

HELP = "estimate walking direction, view angles and degree of marching of a clip, tracks or pattern"
DESCRIPTION = (
    "Classify the movement, then map the least-squares weights over the recognised style's prototypes to each "
    "parameter with that style's RBF network. Prints label, direction_deg, azimuth_deg, elevation_deg and "
    "march_degree (null where the model has no network for it), each with a 90 % interval, the calibrated "
    "probability of the label and any warnings."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="INPUT", help="a marker video, a .tracks.npz or a .pattern.npz")
    add_model_argument(p)
    add_max_cycles_argument(p)
    add_tracker_arguments(p)
    p.add_argument("--json", action="store_true",
                   help='print {"label", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", their "..._interval" '
                   '[lo, hi] (90 %%), "probability", "warnings"} as JSON, with "quality" (the tracks\' quality report, null for a .pattern.npz)')


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable

    result, quality = analyse_input(args)
    res = result.estimates()  # the estimation part of the one pass (cli/analyse.py)
    if args.json:
        print(json.dumps(to_jsonable({**res, "quality": quality}), indent=2))
    else:
        print("\n".join([*(f"{k:14s} {format_field(v)}" for k, v in res.items()),
                         *format_quality(quality)]))
    return 0
