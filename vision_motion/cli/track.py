"""``vision-motion track``: video -> 12 marker trajectories (.tracks.npz)."""
from __future__ import annotations

import argparse

from ._common import add_tracker_arguments

HELP = "track the 12 coloured markers of a video into a .tracks.npz"
DESCRIPTION = (
    "Track the 12 coloured markers of the marker protocol through a video (colour detection in small windows "
    "around a motion prediction, Lucas-Kanade bridging, re-acquisition of lost markers). Occlusion gaps are "
    "filled (markers hidden for long rebuilt from gait symmetry, then each limb segment's angle and length "
    "interpolated along its gait-periodic course; flagged in 'filled') unless --no-fill. The output is written atomically."
)


FILL_METHODS = "periodic, kinematic, spline"
"""The gap-filling methods of vision_motion.gaps.METHODS, default first (kept as text: the parser imports no numpy)."""

# Library parameter -> option name: gaps.fill_gaps validates its ``method``, which is --fill here.
PARAM_NAMES = {"method": "--fill"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("video", help="input video (e.g. clip.mp4)")
    parser.add_argument("-o", "--output", help="output .tracks.npz (default: beside the video, <name>.tracks.npz)")
    parser.add_argument("--json", action="store_true", help="print frames, fps, frame size and per-marker visibility as JSON")
    parser.add_argument("--no-fill", action="store_true", help="keep occlusion gaps as NaN (no interpolation)")
    parser.add_argument("--max-gap", type=int, default=None, metavar="FRAMES", help="fill only gaps up to this many frames")
    parser.add_argument("--fill", default="periodic", metavar="METHOD",
                        help=f"gap filling, one of {FILL_METHODS}: splines of each limb segment's angle and length, replaced "
                             "by their Fourier series over the gait cycle where that fits (periodic, the default), the splines "
                             "alone (kinematic), of each marker's position, or low-rank completion across markers "
                             "(see vision_motion.gaps)")
    add_tracker_arguments(parser)


def _default_output(video: str) -> str:
    from pathlib import Path

    p = Path(video)
    return str(p.with_name(p.stem + ".tracks.npz"))


def run(args: argparse.Namespace) -> int:
    import json

    from .. import containers
    from .._io import to_jsonable
    from .._validation import check_choice, check_not_input, check_output_path, fail
    from ..gaps import METHODS, gap_summary
    from ..pipeline import input_kind, load_trajectories
    from ._common import progress_enabled, tracker_options_arg

    out = args.output or _default_output(args.video)
    if not str(out).endswith(".npz"):
        raise fail("output", "a file name ending in .npz", repr(str(out)), "Name it e.g. clip.tracks.npz.")
    check_output_path(out)
    check_not_input(out, [args.video])
    check_choice(args.fill, "method", METHODS)  # before tracking, which is slow
    options = tracker_options_arg(args)
    if input_kind(args.video, "video") != "video":
        raise fail("video", "a video file", str(args.video), "Pass the clip; 'vision-motion pattern' takes tracks files.")
    # tracking, the marker check with gait symmetry, far-side reconstruction and gap filling: the same chain as
    # 'pattern', 'classify' and 'batch' (vision_motion.pipeline.load_trajectories)
    traj = load_trajectories(args.video, fill=not args.no_fill, progress=progress_enabled(args), param="video",
                             max_gap=args.max_gap, method=args.fill, tracker_options=options)
    summary = gap_summary(traj)
    containers.save(out, traj)
    if args.json:
        doc = {
            "frames": traj.n_frames,
            "fps": traj.fps,
            "frame_size": list(traj.frame_size) if traj.frame_size else None,
            "output": str(out),
            "markers": {name: {"fraction_visible": s["fraction_visible"], "longest_gap": s["longest_gap"]} for name, s in summary.items()},
        }
        print(json.dumps(to_jsonable(doc), indent=2))
    return 0
