"""``vision-motion import-bvh``: a BVH motion-capture file -> the 12 points in 3-D (NPZ)."""
from __future__ import annotations

import argparse
import json

HELP = "read a BVH motion-capture file as the 12 marker points in 3-D (metres, y up) and save them as NPZ"
DESCRIPTION = (
    "Parse a BVH file (hierarchy + motion), run forward kinematics, pick the 12 marker points of the "
    "Bandai-Namco (BN) or CMU-MAX skeleton (detected from the joint names), convert to metres in the "
    "project's frame (y up; the recorded heading is kept) and write joints3d (n_frames, 12, 3), fps, names "
    "and a JSON header to an NPZ. --json prints frames, fps, duration, skeleton, speed and heading change."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="FILE.bvh", help="the BVH file")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.tracks3d.npz", help="output NPZ (written atomically)")
    parser.add_argument("--skeleton", default="auto", choices=("auto", "BN", "CMU-MAX"), help="skeleton of the file (default: detect from the joint names)")
    parser.add_argument("--scale", type=float, default=None, help="metres per file unit (default: 0.01 for BN, 0.0254/0.45 for CMU-MAX)")
    parser.add_argument("--up", default="y", choices=("y", "z"), help="up axis of the file (default y)")
    parser.add_argument("--head-offset", type=float, default=0.0, metavar="M", help="move the head point M metres beyond the head joint along the neck-head bone (default 0: the Head joint)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def run(args: argparse.Namespace) -> int:
    from .._io import to_jsonable
    from .._validation import check_not_input, check_output_path
    from ..bvh import motion_summary, read_bvh, save_motion3d

    check_output_path(args.output)
    check_not_input(args.output, [args.input])
    motion = read_bvh(args.input, skeleton=args.skeleton, scale=args.scale, up=args.up, head_offset_m=args.head_offset)
    summary = motion_summary(motion)
    save_motion3d(args.output, motion, summary=summary)
    if args.json:
        out = {"input": str(args.input), "output": str(args.output), **summary, "credit": motion.meta.get("credit", "")}
        print(json.dumps(to_jsonable(out), indent=2))
    return 0
