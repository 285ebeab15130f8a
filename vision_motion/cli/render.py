"""``vision-motion render``: a marker video of the synthetic walker or of recorded motion, with truth sidecars."""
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
    "changes over time. --from-motion FILE renders recorded motion instead: BVH, CMU ASF/AMC (its .asf beside "
    "it), C3D, a table of 3-D joints (CSV/NPZ, e.g. Kinect v2) or an import-motion NPZ; format and skeleton "
    "detected from the file, overridable with --format and --skeleton, --fps overriding its frame rate "
    "(perspective, the subject translating as recorded; --direction turns the whole clip so its mean travel "
    "heads toward the camera by D degrees, default: the recorded heading; --style then only sets the label). "
    "--from-bvh FILE is the same option under its older name."
)

PARAM_NAMES = {"background": "--no-background"}
"""Library parameters whose option is not ``--<dest>`` (for the CLI's error handler)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vision-motion render`` (argparse only)."""
    parser.add_argument("--style", help="walk, run, limp or march (with --from-motion: only the label written to the sidecar)")
    parser.add_argument("--march-degree", type=float, default=None, metavar="M",
                        help="style march only: 0 walking .. 0.5 medium marching .. 1 goose-step (default 1)")
    parser.add_argument("--direction", type=float, default=None, metavar="D",
                        help="perspective: heading in degrees, 0 = across the view, + = toward the camera (-60..60)")
    parser.add_argument("--azimuth", type=float, default=0.0, metavar="A",
                        help="parallel: camera turned to see the walker partly from the front, degrees (-45..45)")
    parser.add_argument("--elevation", type=float, default=0.0, metavar="E",
                        help="camera above (+) or below (-) the walker, degrees (-30..30)")
    parser.add_argument("--projection", default=None, help="parallel (default) or perspective (always with --from-motion)")
    parser.add_argument("--cycles", type=float, default=None, metavar="N", help="gait cycles in the clip (default 3)")
    parser.add_argument("--fps", type=float, default=None, metavar="F",
                        help="frames per second (default 30); with --from-motion: the file's frame rate (default: "
                             "the stored one; tables without one and AMC need or take it)")
    parser.add_argument("--size", default="640x480", metavar="WxH", help="frame size in pixels (default 640x480)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the background texture and noise")
    parser.add_argument("--walker-seed", type=int, default=None, metavar="S",
                        help="a seeded member of the walker population (default: the canonical walker)")
    parser.add_argument("--start-phase", type=float, default=None, metavar="P", help="gait phase of the first frame, [0, 1) (default 0)")
    parser.add_argument("--noise", type=float, default=0.0, metavar="SIGMA",
                        help="Gaussian sensor noise, standard deviation in 8-bit levels (default 0)")
    parser.add_argument("--no-background", action="store_true", help="plain grey background instead of a texture")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--from-motion", default=None, metavar="FILE",
                        help="render this motion file (.bvh, .amc, .c3d, .csv/.npz joint table, import-motion .npz) "
                             "instead of the synthetic walker")
    source.add_argument("--from-bvh", default=None, metavar="FILE.bvh", help="the older name of --from-motion")
    parser.add_argument("--format", default=None, metavar="FMT",
                        help="with --from-motion: bvh, amc, c3d, table or motion3d (default: from the file)")
    parser.add_argument("--skeleton", default=None, metavar="NAME",
                        help="with --from-motion: layout of the file's joints, e.g. BN, CMU-MAX, CMU-MB, CMU-ASF, PiG, "
                             "kinect_v2, markers (default: detected from the joint names)")
    parser.add_argument("--head-offset", type=float, default=None, metavar="M",
                        help="with --from-motion of a BVH or AMC file: head marker M metres beyond the file's head "
                             "joint (skull base) along the neck-head bone, 0.1 reaches about the head centre like the "
                             "walker's (default 0.1)")
    parser.add_argument("-o", "--output", required=True, metavar="CLIP.mp4", help="output video (must end in .mp4)")


HEAD_OFFSET_FORMATS = ("bvh", "amc")
"""Formats whose head point is a skeleton's head joint (the skull base), moved by ``--head-offset``."""

DEFAULT_HEAD_OFFSET_M = 0.1
"""``--head-offset`` default for those formats: about the head centre, like the walker's head marker."""


def _motion_flag(args: argparse.Namespace) -> str:
    return "--from-bvh" if args.from_bvh is not None else "--from-motion"


def _motion_read_kwargs(args: argparse.Namespace, flag: str) -> dict:
    """``read_motion`` options from --format, --skeleton, --fps and --head-offset."""
    from .._validation import fail
    from ..motion import detect_format

    path = args.from_bvh if args.from_bvh is not None else args.from_motion
    fmt = args.format if args.format is not None else detect_format(path)
    kwargs: dict = {} if args.format is None else {"format": args.format}
    if args.skeleton is not None:
        kwargs["skeleton"] = args.skeleton
    if args.fps is not None:
        kwargs["fps"] = args.fps
    if fmt in HEAD_OFFSET_FORMATS:
        kwargs["head_offset_m"] = DEFAULT_HEAD_OFFSET_M if args.head_offset is None else args.head_offset
    elif args.head_offset is not None:
        raise fail("--head-offset", f"a BVH or AMC file with --head-offset (this {flag} file is {fmt})", args.head_offset,
                   "Drop --head-offset: the head point of this format is already the head centre.")
    return kwargs


def _plan_motion(args: argparse.Namespace, size):
    from .. import render
    from .._validation import fail

    flag = _motion_flag(args)
    for key in render.WALKER_ONLY:
        if key != "fps" and getattr(args, key) is not None:
            opt = "--" + key.replace("_", "-")
            raise fail(opt, f"no {opt} with {flag}", getattr(args, key),
                       "It applies to the synthetic walker only; the file gives the motion (--fps: its frame rate).")
    if args.projection not in (None, "perspective"):
        raise fail("--projection", f"perspective with {flag}", repr(args.projection), "Drop --projection.")
    if args.azimuth:
        raise fail("--azimuth", f"0 with {flag}", args.azimuth, "Use --direction to turn the clip.")
    params = render.ClipParams(style=args.style, direction=args.direction, elevation=args.elevation, size=size,
                               noise=args.noise, seed=args.seed, background=not args.no_background)
    path = args.from_bvh if args.from_bvh is not None else args.from_motion
    return render.plan_motion_file_clip(path, params, read_kwargs=_motion_read_kwargs(args, flag))


def _plan_walker(args: argparse.Namespace, size):
    from .. import render
    from .._validation import fail

    if args.style is None:
        raise fail("--style", "one of walk, run, limp, march", "nothing", "Add e.g. --style walk.")
    if args.march_degree is not None and args.style != "march":
        from ..walker import STYLES

        if args.style in STYLES:
            raise fail("--march-degree", f"no march degree for style {args.style!r}", args.march_degree,
                       "The march degree applies to --style march only; drop it or use --style march.")
    params = render.ClipParams(
        style=args.style, march_degree=args.march_degree, direction=args.direction, azimuth=args.azimuth,
        elevation=args.elevation, projection=args.projection, size=size, noise=args.noise, seed=args.seed,
        background=not args.no_background, walker_seed=args.walker_seed,
        **{k: getattr(args, k) for k in ("cycles", "fps", "start_phase") if getattr(args, k) is not None})
    return render.plan_clip(params)


def run(args: argparse.Namespace) -> int:
    """Validate everything, render, write the three files and print where they are."""
    from .. import render
    from .._validation import fail
    from . import progress_enabled

    recorded = args.from_bvh is not None or args.from_motion is not None
    if recorded:  # the walker's options are not given: a frame-rate error is the file's, unless --fps was given
        keep = () if args.fps is None else ("fps",)
        args._flag_names = {k: v for k, v in args._flag_names.items() if k not in render.WALKER_ONLY or k in keep}
    else:
        for opt in ("format", "skeleton", "head_offset"):
            if getattr(args, opt) is not None:
                flag = "--" + opt.replace("_", "-")
                raise fail(flag, f"{flag} with --from-motion only", getattr(args, opt),
                           "It describes a motion file; add --from-motion FILE or drop it.")
    render.check_clip_path(args.output)
    if recorded:  # none of the clip's outputs may name the recording it is made from
        from .._validation import check_not_input

        for out in render.clip_paths(args.output).values():
            check_not_input(out, [args.from_bvh, args.from_motion])
    size = render.parse_size(args.size)
    plan = _plan_motion(args, size) if recorded else _plan_walker(args, size)
    render.write_clip(args.output, plan, progress=progress_enabled(args))
    if not args.quiet:
        for path in render.clip_paths(args.output).values():
            print(path)
    return 0
