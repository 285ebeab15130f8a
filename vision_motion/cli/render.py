"""``vision-motion render``: a marker video of the synthetic walker, with truth sidecars."""
from __future__ import annotations

import argparse

HELP = "render a marker video of the synthetic walker (clip.mp4 + clip.json + clip.truth.npz)"
DESCRIPTION = (
    "Simulate the 3-D walker in a locomotion style and render it as a video of a person wearing the 12 "
    "coloured markers, like a real recording (filled limbs in depth order, so far-side markers are hidden "
    "at times; optional background texture and sensor noise). Writes the video and, beside it, clip.json "
    "(every parameter, the label, the software version) and clip.truth.npz (true 2-D marker centres, "
    "visibility, 3-D joints, phase). Parallel projection (the paper's simulated data): the walker walks on "
    "the spot, seen at --azimuth/--elevation. Perspective: it walks along --direction, so its image size "
    "changes over time."
)

# Library parameter -> option name, so error messages name the option the user typed.
OPTION_NAMES = {
    "style": "--style", "march_degree": "--march-degree", "direction": "--direction", "azimuth": "--azimuth",
    "elevation": "--elevation", "projection": "--projection", "cycles": "--cycles", "fps": "--fps",
    "size": "--size", "noise": "--noise", "seed": "--seed", "walker_seed": "--walker-seed",
    "start_phase": "--start-phase", "background": "--no-background",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vision-motion render`` (argparse only)."""
    parser.add_argument("--style", help="walk, run, limp or march")
    parser.add_argument("--march-degree", type=float, default=None, metavar="M",
                        help="style march only: 0 walking .. 0.5 medium marching .. 1 goose-step (default 1)")
    parser.add_argument("--direction", type=float, default=0.0, metavar="D",
                        help="perspective: heading in degrees, 0 = across the view, + = toward the camera (-60..60)")
    parser.add_argument("--azimuth", type=float, default=0.0, metavar="A",
                        help="parallel: camera turned to see the walker partly from the front, degrees (-45..45)")
    parser.add_argument("--elevation", type=float, default=0.0, metavar="E",
                        help="camera above (+) or below (-) the walker, degrees (-30..30)")
    parser.add_argument("--projection", default="parallel", help="parallel (default) or perspective")
    parser.add_argument("--cycles", type=float, default=3.0, metavar="N", help="gait cycles in the clip (default 3)")
    parser.add_argument("--fps", type=float, default=30.0, metavar="F", help="frames per second (default 30)")
    parser.add_argument("--size", default="640x480", metavar="WxH", help="frame size in pixels (default 640x480)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the background texture and noise")
    parser.add_argument("--walker-seed", type=int, default=None, metavar="S",
                        help="a seeded member of the walker population (default: the canonical walker)")
    parser.add_argument("--start-phase", type=float, default=0.0, metavar="P", help="gait phase of the first frame, [0, 1)")
    parser.add_argument("--noise", type=float, default=0.0, metavar="SIGMA",
                        help="Gaussian sensor noise, standard deviation in 8-bit levels (default 0)")
    parser.add_argument("--no-background", action="store_true", help="plain grey background instead of a texture")
    parser.add_argument("-o", "--output", required=True, metavar="CLIP.mp4", help="output video (must end in .mp4)")


def run(args: argparse.Namespace) -> int:
    """Validate everything, render, write the three files and print where they are."""
    from .. import render
    from . import progress_enabled
    from .._validation import fail

    if args.style is None:
        raise fail("--style", "one of walk, run, limp, march", "nothing", "Add e.g. --style walk.")
    render.check_clip_path(args.output, "--output")
    if args.march_degree is not None and args.style != "march":
        from ..walker import STYLES

        if args.style in STYLES:
            raise fail("--march-degree", f"no march degree for style {args.style!r}", args.march_degree,
                       "The march degree applies to --style march only; drop it or use --style march.")
    size = render.parse_size(args.size, "--size")
    plan = render.plan_clip(args.style, march_degree=args.march_degree, direction=args.direction,
                            azimuth=args.azimuth, elevation=args.elevation, projection=args.projection,
                            cycles=args.cycles, fps=args.fps, size=size, noise=args.noise, seed=args.seed,
                            background=not args.no_background, walker_seed=args.walker_seed,
                            start_phase=args.start_phase, names=OPTION_NAMES)
    render.write_clip(args.output, plan, progress=progress_enabled(args))
    if not args.quiet:
        for path in render.clip_paths(args.output).values():
            print(path)
    return 0
