"""``vision-motion estimate``: continuous parameters (direction, view angles, degree of marching)."""
from __future__ import annotations

import argparse

from ._common import add_analysis_arguments, analyse_input, format_field, format_quality, print_result

HELP = "estimate walking direction, view angles and degree of marching of a clip, tracks or pattern"
DESCRIPTION = (
    "Classify the movement, then map the least-squares weights over the recognised style's prototypes to each "
    "parameter with that style's RBF network. Prints label, direction_deg, azimuth_deg, elevation_deg and "
    "march_degree (null where the model has no network for it), each with a 90 % interval, the calibrated "
    "probability of the label and any warnings."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_analysis_arguments(p, '{"label", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", their "..._interval" '
                              '[lo, hi] (90 %%), "probability", "warnings", "limp_probability"}')


def run(args: argparse.Namespace) -> int:
    result, quality = analyse_input(args)
    res = result.estimates()  # the estimation part of the one pass (cli/analyse.py)
    text = "\n".join([*(f"{k:14s} {format_field(v)}" for k, v in res.items()), *format_quality(quality)])
    return print_result(args, res, quality, text)
