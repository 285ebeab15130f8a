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
    p.add_argument("--overwrite", action="store_true",
                   help="replace the model already in MODEL_DIR (the new one is written beside it and swapped in when complete)")
    p.add_argument("--sigma", type=float, default=None, help="width of the discrimination functions (default: the model's)")
    p.add_argument("--json", action="store_true", help="print a summary of the trained model as JSON")


def check_model_dir(output: str, source: str, *, overwrite: bool) -> None:
    """Refuse, before any training, a model folder that exists (unless empty, or a model with ``overwrite``) or holds the inputs."""
    from pathlib import Path

    from .._validation import check_not_input, check_path, fail

    out = check_path(output, "output")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise fail("output", "a folder path in an existing folder", str(out), f"Create the folder first: mkdir -p {parent}")
    check_not_input(out, [source])
    src = check_path(source, "source")
    if src.exists() and src.resolve().is_relative_to(out.resolve()):
        raise fail("output", "a model folder outside the training inputs", f"{out} (it holds {src})", "Choose another folder.")
    if not out.exists():
        return
    if not out.is_dir():
        raise fail("output", "a new folder for the model", f"{out} (a file)", "Choose a folder name that does not exist yet.")
    is_model = (out / "model.json").is_file()
    if not any(out.iterdir()):
        return
    if not is_model:
        raise fail("output", "a new or empty folder for the model", f"{out} (a folder with other files)",
                   "Choose a new folder; --overwrite replaces only a model folder (one with model.json).")
    if not overwrite:
        raise fail("output", "a new or empty folder for the model", f"{out} (holds a model)",
                   "Choose a new folder, or add --overwrite to replace that model.")


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable
    from .._validation import fail
    from ..dataset import load_patterns, read_labelled
    from ..model import MorphableModel

    styles = [s.strip() for s in args.styles.split(",") if s.strip()]
    if "unknown" in styles or len(styles) < 2:
        raise fail("styles", "at least two style names other than 'unknown'", repr(args.styles))
    check_model_dir(args.output, args.source, overwrite=args.overwrite)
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
