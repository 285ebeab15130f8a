"""``vision-motion batch``: analyse every clip of a folder into one CSV (resumable)."""
from __future__ import annotations

import argparse

from ._common import add_max_cycles_argument, add_tracker_arguments

HELP = "analyse every video in a folder (recursively) into a results CSV; resumable, parallel, Dask-ready"
DESCRIPTION = (
    "Track, normalise, classify and estimate every video below INPUT_DIR. One row per clip is appended to the "
    "CSV as soon as it finishes (label, scores, parameters, their confidence and the tracks' quality; format in "
    "the csv_version column); re-running skips clips already in the CSV (a file of the previous format is "
    "upgraded, its rows kept); a failing clip gives an error row."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input_dir", metavar="INPUT_DIR", help="folder of clips (searched recursively)")
    p.add_argument("-o", "--output", required=True, help="results CSV (appended to; existing rows are skipped)")
    p.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--model", default=None, metavar="MODEL_DIR", help="saved model folder (default: built-in model)")
    add_max_cycles_argument(p)
    add_tracker_arguments(p)


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from ..batch import run_batch
    from ._common import progress_enabled, rename_advice, tracker_options_arg

    kw = {} if args.max_cycles is None else {"max_cycles": args.max_cycles or None}
    s = run_batch(args.input_dir, args.output, model_dir=args.model, workers=args.workers,
                  scheduler=args.scheduler, show_progress=progress_enabled(args),
                  tracker_options=tracker_options_arg(args),
                  format_error=partial(rename_advice, names=args._flag_names), **kw)  # error rows name the options
    if not args.quiet:
        print(f"{s.succeeded} ok, {s.failed} failed, {s.skipped} skipped of {s.total} clips in {s.seconds:.1f} s -> {s.output}")
    return 0
