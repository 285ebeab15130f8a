#!/usr/bin/env python
"""Make the committed, labelled synthetic clip set ``synthetic_videos/`` (deterministic).

The set (which clips, their labels, and why no clip is an exact side view at
eye level) is defined in the package, :func:`vision_motion.render.clip_set_specs`;
this script writes it, or checks that the committed labels are up to date. The labels (manifest rows and JSON sidecars)
regenerate byte-for-byte; the videos may differ between OpenCV/codec versions.

    .venv/bin/python scripts/make_synthetic_videos.py            # the whole set into synthetic_videos/
    .venv/bin/python scripts/make_synthetic_videos.py --quick    # the first 4 clips, 160x120, into reports/synthetic_videos_quick/
    .venv/bin/python scripts/make_synthetic_videos.py --check    # labels in synthetic_videos/ up to date? (no rendering)
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vision_motion.render import check_clip_set, clip_set_specs, write_clip_set

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "synthetic_videos"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)}; "
                                                           "--quick: reports/synthetic_videos_quick)")
    ap.add_argument("--quick", action="store_true", help="only 4 small, short clips")
    ap.add_argument("--check", action="store_true", help="only check that the labels in --out are up to date")
    args = ap.parse_args(argv)
    specs = clip_set_specs(quick=args.quick)
    out = args.out or (ROOT / "reports" / "synthetic_videos_quick" if args.quick else DEFAULT_OUT)
    if args.check:
        bad = check_clip_set(out, specs)
        for name in bad:
            print(f"out of date: {out / name}")
        print("labels up to date" if not bad else f"{len(bad)} label files out of date; rerun without --check")
        return 1 if bad else 0
    t0 = time.perf_counter()
    results = write_clip_set(out, specs, progress=True)
    total = sum(r["kbytes"] for r in results)
    print(f"{'file':36s} {'frames':>6s} {'kB':>7s} {'s':>5s} {'min vis%':>8s}  longest occlusion (frames)")
    for r in results:
        print(f"{r['file']:36s} {r['n_frames']:6d} {r['kbytes']:7.1f} {r['seconds']:5.2f} {r['visible_pct']:8.1f}  "
              f"{r['longest_gap']:3d} {r['gap_marker']}")
    print(f"{len(results)} clips, {total / 1e3:.2f} MB of video, {time.perf_counter() - t0:.1f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
