"""``vision-motion classify``: the locomotion style of a clip, its tracks or its pattern."""
from __future__ import annotations

import argparse
from typing import Any

HELP = "classify the locomotion style of a clip (.mp4), tracks (.tracks.npz) or pattern (.pattern.npz)"
DESCRIPTION = (
    "Bring the movement into correspondence with the model's prototypes, estimate the weights of the linear "
    "combination (MSRM) and report the discrimination functions D_k. The label is the class with D_k > 0.5, "
    "else 'unknown'. Without --model the built-in model (walk, run, limp, march) is used."
)


def add_model_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", default=None, metavar="MODEL_DIR",
                   help="model folder from 'vision-motion train' (default: the built-in model)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="INPUT", help="a marker video, a .tracks.npz or a .pattern.npz")
    add_model_argument(p)
    p.add_argument("--json", action="store_true", help='print {"label", "scores", "weights"} as JSON')


def load_model_arg(model_dir: str | None) -> Any:
    """The model named by --model, or the built-in one."""
    from ..model import default_model, load_model

    return default_model() if model_dir is None else load_model(model_dir)


def load_input_pattern(path: str, model: Any, progress: bool) -> Any:
    """Any supported input -> Pattern (video: track, fill gaps, normalise), phase-aligned to the model's prototypes."""
    from ..pipeline import alignment_reference, load_pattern

    return load_pattern(path, reference=alignment_reference(model), progress=progress)


def format_scores(res: dict[str, Any], top: int = 5) -> str:
    """A short human-readable report of a classification."""
    lines = [f"label: {res['label']}", "scores (D_k):"]
    lines += [f"  {k:10s} {v:6.3f}" for k, v in sorted(res["scores"].items(), key=lambda kv: -kv[1])]
    w = sorted(res["weights"].items(), key=lambda kv: -abs(kv[1]))[:top]
    lines.append(f"largest weights (of {len(res['weights'])} prototypes):")
    lines += [f"  {k:28s} {v:6.3f}" for k, v in w]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable
    from . import progress_enabled

    model = load_model_arg(args.model)
    pattern = load_input_pattern(args.input, model, progress_enabled(args))
    res = model.classify(pattern)
    print(json.dumps(to_jsonable(res), indent=2) if args.json else format_scores(res))
    return 0
