"""How often the quality report flags clean clips: the false-flag rate of every check of ``vision_motion.quality``.

Sets (each a folder, searched recursively; one row per subfolder that holds clips):

- the bundled clips of ``synthetic_videos/`` (tracked here with
  :func:`vision_motion.pipeline.load_trajectories`, as the product does);
- folders of ``.tracks.npz`` given with ``--tracks DIR`` or ``--tracks DIR:GLOB``
  (raw tracks are filled by the product's chain, filled ones used as they are):
  e.g. the clean clips kept by ``scripts/bench_footage.py --keep-tracks DIR``
  (``DIR:*_clean.tracks.npz``) and the tracked renderings of recorded motion
  of ``scripts/eval_generalisation.py`` (its cache).

Every clip is clean (no condition applied), so every ``poor`` report is a
false flag. Per set it prints the clips, the poor ones and, per check, how
many clips it flagged (the warning kinds of :data:`KINDS`; ``extrapolated``
is a warning only, never poor); writes ``results<tag>.json`` into ``--out``.

Usage::

    .venv/bin/python scripts/eval_quality_flags.py [--no-bundled] [--tracks DIR[:GLOB]] ... [--out reports/eval_quality_flags]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

KINDS: tuple[tuple[str, str], ...] = (
    ("did not move with the body", "overlong"), ("held still in the image", "still_run"),
    ("gap filling filled a gap", "filled_off_body"), ("gap filling extrapolated", "extrapolated"),
    ("limb segment lengths vary", "segment_cv"), ("markers that do not move", "static"),
    ("seen rarely and not rebuilt", "rare"), ("markers seen in", "low_visible"),
    ("do not repeat after the gait period", "period"),
)
"""(text in the warning, the name of the check)."""


def kinds(warnings: list[str]) -> set[str]:
    """The checks that produced ``warnings`` (see :data:`KINDS`)."""
    return {name for w in warnings for text, name in KINDS if text in w}


def assess_file(path: Path) -> dict:
    from vision_motion import pipeline
    from vision_motion.errors import InputError

    try:
        traj = pipeline.load_trajectories(path)
    except InputError as exc:
        return {"file": str(path), "refused": True, "error": str(exc)}
    q = pipeline.clip_quality(traj)
    return {"file": str(path), "refused": False, "poor": bool(q.poor), "cause": q.cause, "warnings": list(q.warnings),
            "checks": sorted(kinds(list(q.warnings)))}


def gather(spec: str, pattern: str) -> dict[str, list[Path]]:
    """Files of one set, grouped by their folder (relative to the set's root)."""
    root, _, glob = spec.partition(":")
    base = Path(root)
    groups: dict[str, list[Path]] = {}
    for p in sorted(base.rglob(glob or pattern)):
        rel = p.parent.relative_to(base)
        groups.setdefault(f"{base.name}/{rel}" if str(rel) != "." else base.name, []).append(p)
    return groups


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--no-bundled", action="store_true", help="skip the clips of synthetic_videos/")
    ap.add_argument("--tracks", action="append", default=[], help="a folder of .tracks.npz (DIR or DIR:GLOB); repeatable")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "eval_quality_flags")
    ap.add_argument("--tag", default="", help="suffix of the output file")
    args = ap.parse_args(argv)
    sets: dict[str, list[Path]] = {}
    if not args.no_bundled:
        sets.update(gather(str(ROOT / "synthetic_videos"), "*.mp4"))
    for spec in args.tracks:
        if not Path(spec.partition(":")[0]).is_dir():
            ap.error(f"--tracks: no folder {spec.partition(':')[0]}")
        sets.update(gather(spec, "*.tracks.npz"))
    t0 = time.perf_counter()
    rows, summary = [], {}
    for name, files in sets.items():
        rs = [{"set": name, **assess_file(p)} for p in files]
        rows += rs
        ok = [r for r in rs if not r["refused"]]
        per = Counter(c for r in ok for c in r["checks"])
        summary[name] = {"clips": len(rs), "refused": len(rs) - len(ok), "poor": sum(r["poor"] for r in ok),
                         "checks": dict(sorted(per.items()))}
        s = summary[name]
        print(f"{name:<34}{s['clips']:>5} clips{s['refused']:>4} refused{s['poor']:>4} poor "
              f"({100 * s['poor'] / max(1, len(ok)):.1f} %)   " + " ".join(f"{k}={v}" for k, v in s["checks"].items()), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / f"results{args.tag}.json"
    out.write_text(json.dumps({"seconds": time.perf_counter() - t0, "summary": summary, "rows": rows}, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
