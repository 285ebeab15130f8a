"""``vision-motion demo``: the end-to-end demonstration (stage 1: one rendered clip per style)."""
from __future__ import annotations

import argparse

HELP = "run the demonstration: render one marker clip of each style and say where they are"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vision-motion demo`` (argparse only)."""
    parser.add_argument("-o", "--out", default="reports/demo", metavar="DIR", help="output folder (default reports/demo)")
    parser.add_argument("--quick", action="store_true", help="small one-cycle clips (a few seconds)")


def format_table(result: dict) -> str:
    """The clips of a demo result as a text table."""
    lines = []
    for stage in result["stages"]:
        if stage["name"] != "render":
            continue
        lines.append(f"{'style':6s} {'projection':11s} {'view':22s} {'frames':>6s}  video")
        for c in stage["clips"]:
            if c["projection"] == "perspective":
                view = f"direction {c['direction_deg']:+.0f}, elev {c['elevation_deg']:+.0f}"
            else:
                view = f"azimuth {c['azimuth_deg']:+.0f}, elev {c['elevation_deg']:+.0f}"
            lines.append(f"{c['style']:6s} {c['projection']:11s} {view:22s} {c['n_frames']:6d}  {c['video']}")
    lines.append(f"each video has a .json sidecar and a .truth.npz beside it; all in {result['out_dir']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the demo and print the table of clips."""
    from ..demo import run_demo
    from . import progress_enabled

    result = run_demo(args.out, progress=progress_enabled(args), quick=args.quick)
    print(format_table(result))
    return 0
