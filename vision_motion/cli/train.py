"""``vision-motion train``: build a morphable model from labelled clips, tracks or patterns."""
from __future__ import annotations

import argparse

from ._common import progress_enabled

HELP = "train a morphable model from labelled clips/tracks/patterns (a folder with .json sidecars, or a CSV manifest)"
DESCRIPTION = (
    "Inputs: a folder (searched recursively) of videos, .tracks.npz or .pattern.npz files, each labelled by a JSON "
    "sidecar NAME.json ('label' or 'style', optional direction_deg, azimuth_deg, elevation_deg, march_degree, "
    "prototype) -- the sidecars 'vision-motion render' writes; or a CSV manifest with columns path,label and "
    "optional parameter columns and a 'prototype' column (1/0). Manifest paths are relative to the manifest's folder "
    "and may not leave it unless --allow-absolute. Every input is a prototype unless marked otherwise; all inputs "
    "train the parameter networks."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", metavar="CLIPS_DIR_OR_MANIFEST", help="folder of labelled inputs, or a CSV manifest")
    p.add_argument("-o", "--output", required=True, metavar="MODEL_DIR", help="model folder to write (model.json + model.npz)")
    p.add_argument("--styles", default="walk,run,limp,march",
                   help="comma-separated allowed labels (default walk,run,limp,march); other labels are an error")
    p.add_argument("--allow-absolute", action="store_true", help="let manifest paths be absolute or leave the manifest's folder")
    p.add_argument("--sigma", type=float, default=None, help="width of the discrimination functions (default: the model's)")
    p.add_argument("--json", action="store_true", help="print a summary of the trained model as JSON")


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable
    from .._validation import check_output_path, fail
    from ..dataset import load_patterns, read_labelled
    from ..model import MorphableModel

    styles = [s.strip() for s in args.styles.split(",") if s.strip()]
    if "unknown" in styles or len(styles) < 2:
        raise fail("styles", "at least two style names other than 'unknown'", repr(args.styles))
    check_output_path(args.output)
    dataset = read_labelled(args.source, allow_absolute=args.allow_absolute)
    pats = load_patterns(dataset, styles, progress=progress_enabled(args))
    proto = dataset.prototypes
    kwargs = {} if args.sigma is None else {"sigma": args.sigma}
    model = MorphableModel(**kwargs).fit(pats, prototypes=proto)
    out = model.save(args.output)
    summary = {"model": str(out), "n_inputs": len(pats), "n_prototypes": len(model.names_), "classes": model.classes_,
               "networks": {k: sorted(v) for k, v in model.networks_.items()}, "prototypes": model.names_}
    if args.json:
        print(json.dumps(to_jsonable(summary), indent=2))
    elif not args.quiet:
        nets = "; ".join(f"{k}: {', '.join(v)}" for k, v in summary["networks"].items()) or "none"
        print(f"trained {out}: {summary['n_prototypes']} prototypes of {', '.join(model.classes_)} from {len(pats)} inputs; "
              f"networks: {nets}")
    return 0
