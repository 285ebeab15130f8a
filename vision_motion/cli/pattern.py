"""``vision-motion pattern``: a clip (video or tracks) -> the normalised 21-step gait cycle."""
from __future__ import annotations

import argparse

from ._common import add_tracker_arguments

HELP = "normalise a clip (video or .tracks.npz) into one 21-step gait cycle (.pattern.npz)"
DESCRIPTION = (
    "Estimate the gait period, choose the steadiest whole cycles, fit a Fourier series to every marker, centre on the "
    "hip, normalise the scale (hip-head distance 1), mirror right-to-left walkers, align the start phase to the walker's "
    "phase 0 and resample to 21 steps. A video is tracked first (and its gaps filled)."
)


def _cycles(text: str) -> int | str:
    if text in ("auto", "all"):
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto', 'all' or a whole number of cycles, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1 cycle, got {value}")
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="INPUT", help="a marker video (.mp4 ...) or tracks from 'vision-motion track' (.tracks.npz)")
    p.add_argument("-o", "--output", required=True, help="output pattern file (.pattern.npz)")
    p.add_argument("--json", action="store_true", help="print period (frames, s), Fourier residual, mirrored, frames used as JSON")
    p.add_argument("--order", type=int, default=None, help="harmonics of the Fourier fit (default: the library's, 6)")
    p.add_argument("--cycles", type=_cycles, default="auto", help="'auto' (steadiest whole cycles, default), 'all' or a number")
    p.add_argument("--reference", default=None, metavar="PATTERN",
                   help="a .pattern.npz whose phase 0 defines the start (default: the synthetic walker's styles)")
    add_tracker_arguments(p)


def _trajectories(path: str, progress: bool, options: object = None):
    """Tracks of a video (tracked with ``options``, gaps filled) or of a .tracks.npz (filled if saved with --no-fill)."""
    from ..pipeline import load_trajectories

    return load_trajectories(path, progress=progress, tracker_options=options)


def run(args: argparse.Namespace) -> int:
    import json

    from .._checks_pattern import check_moving_cycle
    from .._io import to_jsonable
    from .._validation import check_not_input, check_output_path
    from ..containers import load, save
    from ..preprocess import DEFAULT_ORDER, make_pattern
    from ._common import progress_enabled, tracker_options_arg

    options = tracker_options_arg(args)
    check_output_path(args.output)
    check_not_input(args.output, [args.input, args.reference])
    reference = check_moving_cycle(load(args.reference, "pattern"), "reference", source=args.reference) if args.reference else None
    traj = _trajectories(args.input, progress_enabled(args), options)
    pattern = make_pattern(traj, reference=reference, order=DEFAULT_ORDER if args.order is None else args.order,
                           cycles=args.cycles)
    pattern = pattern.replace(meta={**pattern.meta, "source": str(args.input)})
    save(args.output, pattern)
    m = pattern.meta
    if args.json:
        keys = ("period_frames", "fps", "fourier_order", "fourier_residual", "mirrored", "facing_source",
                "frames_used", "cycles_used", "start_phase", "scale_px")
        print(json.dumps(to_jsonable({"output": args.output, "period_s": pattern.period_s, **{k: m[k] for k in keys}}), indent=2))
    elif not args.quiet:
        print(f"{args.output}: period {m['period_frames']:.2f} frames ({pattern.period_s:.3f} s), frames "
              f"{m['frames_used'][0]}-{m['frames_used'][1]} ({m['cycles_used']} cycles), Fourier residual "
              f"{m['fourier_residual']:.4f}{', mirrored' if m['mirrored'] else ''}")
    return 0
