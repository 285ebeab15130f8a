"""``vision-motion demo``: the whole pipeline on the bundled clips, with a table and a report folder."""
from __future__ import annotations

import argparse

# Library parameter -> option name, so that error messages name the option the user typed.
PARAM_NAMES = {"clips_dir": "--clips", "out_dir": "--out"}

HELP = "run the whole pipeline on the bundled synthetic clips: table, accuracy, PNG report and a morph video"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vision-motion demo`` (argparse only)."""
    parser.add_argument("-o", "--out", default="reports/demo", metavar="DIR", help="report folder (default reports/demo)")
    parser.add_argument("--clips", default=None, metavar="DIR", help="folder of clips with manifest.csv (default: the bundled synthetic_videos/)")
    parser.add_argument("--quick", action="store_true", help="one clip per style and a short morph")


def _fmt(v, spec: str) -> str:
    return "-" if v is None or v == "" else format(v, spec)


def format_table(result: dict) -> str:
    """The demo result as a text table plus the summary lines."""
    head = f"{'clip':34s} {'true':6s} {'predicted':9s} {'D_k':>5s} {'view':>13s} {'elev':>13s} {'march':>11s} {'time':>6s}"
    lines = [head, "-" * len(head)]
    for r in result["rows"]:
        ok = "" if r["predicted"] == r["expected"] else " *"
        view = f"{_fmt(r['true_view_deg'], '+.0f')} / {_fmt(r.get('est_view_deg'), '+.1f')}"
        elev = f"{_fmt(r['true_elevation_deg'], '+.0f')} / {_fmt(r.get('est_elevation_deg'), '+.1f')}"
        march = f"{_fmt(r['true_march_degree'], '.2f')} / {_fmt(r.get('est_march_degree'), '.2f')}"
        lines.append(f"{r['clip'][:34]:34s} {r['true_style']:6s} {(r['predicted'] + ok):9s} {_fmt(r.get('score'), '.2f'):>5s} "
                     f"{view:>13s} {elev:>13s} {march:>11s} {r['seconds']:5.2f}s")
        if r["error"]:
            lines.append(f"    error: {r['error']}")
    lines.append("(view = walking direction for perspective clips, camera azimuth for parallel ones; true / estimated; "
                 "* = not the expected style; march degree 0 counts as walking)")
    lines.append(f"accuracy: {result['n_correct']}/{result['n_clips']} = {result['accuracy']:.0%}   "
                 f"model {result['model_seconds']:.1f} s, total {result['seconds']:.1f} s")
    nat = result["morph"].get("naturalness") or {}
    lines.append(f"morph walk/run 50/50: {result['morph']['video']} (natural: {nat.get('natural')})")
    lines.append("figures: " + ", ".join(result["figures"].values()))
    lines.append(f"report: {result['out_dir']}/results.csv, results.json")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the demo and print the table."""
    from ..demo import run_demo
    from ._common import progress_enabled

    result = run_demo(args.out, clips_dir=args.clips, progress=progress_enabled(args), quick=args.quick)
    print(format_table(result))
    return 0
