"""``vision-motion import-motion`` (alias ``import-bvh``): a motion file of any format -> the 12 points in 3-D (NPZ)."""
from __future__ import annotations

import argparse
import json

HELP = "read a motion file (BVH, ASF/AMC, C3D, joint table) as the 12 marker points in 3-D (metres, y up) and save them as NPZ"
DESCRIPTION = (
    "Read a motion-capture file -- BVH (Bandai-Namco, CMU 3dsMax and MotionBuilder conversions), CMU/Acclaim "
    "ASF+AMC (the .asf beside the .amc), C3D (Plug-in Gait markers, with the gait events) or a table of 3-D "
    "joints (CSV/NPZ, e.g. Kinect v2) -- pick the 12 marker points (format and skeleton detected from the "
    "file, overridable with --format and --skeleton), convert to metres in the project's frame (y up; the "
    "recorded heading is kept) and write joints3d (n_frames, 12, 3), fps, names and a JSON header to an NPZ "
    "that render --from-motion reads. --json prints frames, fps, duration, skeleton, speed and heading change. "
    "import-bvh is the same command under its older name."
)

ALIASES = ("import-bvh",)
"""Older names of this command (kept working)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="FILE", help="the motion file (.bvh, .amc, .c3d, .csv/.tsv/.txt/.npz)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.motion.npz", help="output NPZ (written atomically)")
    parser.add_argument("--format", default=None, metavar="FMT",
                        help="bvh, amc, c3d, table or motion3d (default: from the extension, else the content)")
    parser.add_argument("--skeleton", default=None, metavar="NAME",
                        help="layout of the file's joints: BN, CMU-MAX, CMU-MB (BVH), CMU-ASF (AMC), PiG (C3D), "
                             "kinect_v2, markers (tables) (default: detected from the joint names)")
    parser.add_argument("--fps", type=float, default=None, metavar="F",
                        help="frame rate: needed by tables without one, AMC default 120; overrides a stored rate")
    parser.add_argument("--scale", type=float, default=None,
                        help="metres per file unit (default: the format's, e.g. 0.01 for BN, 0.0254/0.45 for CMU)")
    parser.add_argument("--up", default=None, choices=("y", "z"),
                        help="up axis of the file (default: y, z for C3D)")
    parser.add_argument("--head-offset", type=float, default=None, metavar="M",
                        help="BVH and AMC: move the head point M metres beyond the head joint along the neck-head "
                             "bone (default 0: the head joint)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


PARAM_NAMES = {"head_offset_m": "--head-offset", "path": "FILE"}
"""Library parameters whose option is not ``--<dest>`` (for the CLI's error handler)."""


def run(args: argparse.Namespace) -> int:
    from .._io import to_jsonable
    from .._validation import check_not_input, check_output_path
    from ..motion import motion_summary, read_motion, save_motion3d

    check_output_path(args.output)
    check_not_input(args.output, [args.input])
    options = {k: v for k, v in (("scale", args.scale), ("up", args.up), ("head_offset_m", args.head_offset)) if v is not None}
    motion = read_motion(args.input, format=args.format, skeleton=args.skeleton, fps=args.fps, **options)
    summary = motion_summary(motion)
    save_motion3d(args.output, motion, summary=summary)
    if args.json:
        out = {"input": str(args.input), "output": str(args.output), **summary, "format": motion.meta.get("format", ""),
               "credit": motion.meta.get("credit", "")}
        print(json.dumps(to_jsonable(out), indent=2))
    return 0
