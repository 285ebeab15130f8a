"""``vision-motion morph``: synthesise a new movement as a weighted combination of prototypes (eq. 4)."""
from __future__ import annotations

import argparse


HELP = "synthesise a movement from weighted prototypes (e.g. --weights walk=0.5,run=0.5) and render it as a video"
DESCRIPTION = (
    "Linearly combine the prototypes' spatio-temporal correspondence fields with the given weights (paper eq. 4), "
    "warp the reference with them, render the result as a marker video on the spot and save the pattern beside "
    "it (NAME.pattern.npz). Names are prototype names of the model or style names (a style stands for its "
    "prototype at the frontal-most view). Warns when the combination is flagged as unnatural."
)

def parse_weights(text: str) -> dict[str, float]:
    """Parse ``name=value,name=value`` into a dict (InputError on bad syntax)."""
    from .._validation import fail

    out: dict[str, float] = {}
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        name, sep, value = item.rpartition("=")
        if not sep or not name.strip():
            raise fail("--weights", "name=value pairs separated by commas", repr(item), "E.g. --weights walk=0.5,run=0.5.")
        try:
            v = float(value)
        except ValueError:
            raise fail("--weights", f"a number after '{name.strip()}='", repr(value), "E.g. --weights walk=0.5,run=0.5.") from None
        out[name.strip()] = out.get(name.strip(), 0.0) + v
    if not out:
        raise fail("--weights", "at least one name=value pair", repr(text), "E.g. --weights walk=0.5,run=0.5.")
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ._common import add_model_argument

    p.add_argument("--weights", required=True, metavar="NAME=W,...", help="weights per prototype or style, e.g. walk=0.5,run=0.5")
    add_model_argument(p)
    p.add_argument("-o", "--output", required=True, help="output video (.mp4); the pattern goes to NAME.pattern.npz beside it")
    p.add_argument("--cycles", type=float, default=3.0, help="gait cycles to render (default 3)")
    p.add_argument("--period", type=float, default=1.1, help="duration of one cycle in seconds (default 1.1)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate (default 30)")
    p.add_argument("--size", default="480x480", help="frame size WIDTHxHEIGHT (default 480x480)")
    p.add_argument("--json", action="store_true", help="print the weights used, output files and naturalness as JSON")


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable
    from ..morph import write_morph
    from ..render import parse_size
    from . import progress_enabled
    from ._common import load_model_arg

    weights = parse_weights(args.weights)
    size = parse_size(args.size)
    model = load_model_arg(args.model)
    doc = write_morph(args.output, model, weights, cycles=args.cycles, period_s=args.period, fps=args.fps,
                      size=size, progress=progress_enabled(args))
    if args.json:
        print(json.dumps(to_jsonable(doc), indent=2))
    elif not args.quiet:
        print(f"wrote {doc['video']} ({doc['n_frames']} frames) and {doc['pattern']}; weights: "
              + ", ".join(f"{k}={v:g}" for k, v in doc["weights"].items()))
    return 0
