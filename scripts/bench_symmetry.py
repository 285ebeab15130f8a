"""Side views: far-side markers reconstructed from gait symmetry (vision_motion.symmetry).

Two parts, each printing a table and written to <out>/bench_symmetry.json:

1. Synthetic walker (truth known): every style rendered as a parallel eye-level side view (azimuth 0,
   elevation 0) and as perspective walks at directions -15, 0, +15 and elevations 0 and 5 degrees. Each clip is
   tracked with ``min_fraction_visible=0``, checked (``check_recoverable``), the long gaps filled as the
   product does (``pipeline.rebuild_hidden``: the hip regression, then the partner), the rest by
   ``gaps.fill_gaps`` (``pipeline.FILL_METHOD``), and made into a pattern. Reported: which
   markers were reconstructed, their RMS error (px) against ``clip.truth.npz`` ``points2d`` beside what
   ``fill_gaps`` alone gives on the same samples, the pattern RMS (hip-head units) against
   ``walker_pattern(style, azimuth=direction, elevation=...)`` and, for comparison, the pattern the same
   preprocessing gives from the truth tracks with every marker visible; "old" = whether the chain before this
   module (tracker default: every marker in >= 50 % of the frames) gave a pattern.
2. Real motion capture (../shared/mocap walk/ and run/): every clip rendered (``render.plan_motion_clip``,
   perspective, the subject translating as recorded) at directions -45..45, tracked, and run through the old
   chain and the new one; how many give a pattern, walk/run accuracy with ``default_model()`` on each, and
   the reconstruction error against the rendered truth. "old" = tracker default (every marker in >= 50 % of the
   frames); "old0" = tracked with min_fraction_visible=0 and gaps.fill_gaps only (as scripts/eval_real_motion.py).

Data credits (keep them with any output): Bandai-Namco Research Motion Dataset, CC BY-NC 4.0, Kobayashi et al.,
arXiv:2306.08861 (2023); CMU Graphics Lab Motion Capture Database: "The data used in this project was obtained
from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."

"hip px": the final chain's hip on the frames where the tracker lost it, against the truth; with
``--hip-rule regress|interpolate`` instead of the product's ``validate`` (``experimental.symmetry.HIP_RULES``) it repeats
the comparison behind ``symmetry.fill_hip``'s per-clip check (JSON name gets ``_hip-<rule>``).

Usage: .venv/bin/python scripts/bench_symmetry.py [--quick] [--part synthetic|mocap|both] [--hip-rule RULE] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CREDITS = ("Bandai-Namco Research Motion Dataset, CC BY-NC 4.0, Kobayashi et al., arXiv:2306.08861 (2023); "
           "CMU Graphics Lab Motion Capture Database: \"The data used in this project was obtained from mocap.cs.cmu.edu. "
           "The database was created with funding from NSF EIA-0196217.\"")


def old_ok(traj) -> bool:
    """The tracker's default check (every marker visible in at least half of the frames)."""
    return bool((traj.visible.sum(axis=0) >= 0.5 * traj.n_frames).all())


def chains(traj, hip_rule: str = "validate"):
    """(old filled tracks or None, new filled tracks or error string, symmetry-only tracks)."""
    from vision_motion.errors import VisionMotionError
    from vision_motion.experimental.symmetry import rebuild_hidden
    from vision_motion.gaps import fill_gaps
    from vision_motion.pipeline import FILL_METHOD
    from vision_motion.symmetry import check_recoverable

    old = fill_gaps(traj) if old_ok(traj) else None
    try:
        check_recoverable(traj)
        sym = rebuild_hidden(traj, hip_rule=hip_rule)
        new = fill_gaps(sym, method=FILL_METHOD)
    except VisionMotionError as exc:
        return old, str(exc), None
    return old, new, sym


def recon_error(traj, sym, truth_pts):
    """RMS (px) of the samples filled from the partner, and of fill_gaps alone on the same samples."""
    from vision_motion.gaps import fill_gaps

    if sym is None:
        return None, None, 0
    mask = np.asarray(sym.filled) & ~np.asarray(traj.filled)
    if not mask.any():
        return None, None, 0
    e_sym = np.sum((sym.points - truth_pts) ** 2, axis=2)[mask]
    base = fill_gaps(traj).points
    e_base = np.sum((base - truth_pts) ** 2, axis=2)[mask]
    e_base = e_base[np.isfinite(e_base)]
    return float(np.sqrt(e_sym.mean())), (float(np.sqrt(e_base.mean())) if e_base.size else None), int(mask.sum())


def hip_gap_error(traj, new, truth_pts) -> tuple[float | None, int]:
    """Sum of squared errors (px^2) and count of the final chain's hip on the frames where the tracker lost it."""
    if new is None or isinstance(new, str):
        return None, 0
    from vision_motion.markers import HIP

    miss = ~np.asarray(traj.visible[:, HIP])
    e = np.sum((np.asarray(new.points)[miss, HIP] - truth_pts[miss, HIP]) ** 2, axis=1)
    e = e[np.isfinite(e)]
    return (float(e.sum()), int(e.size)) if e.size else (None, 0)


def pattern_rms(a, b) -> float:
    return float(np.sqrt(((np.asarray(a) - np.asarray(b)) ** 2).sum(-1).mean()))


def synthetic(args, tmp: Path) -> list[dict]:
    import vision_motion as vm
    from vision_motion.containers import Trajectories
    from vision_motion.markers import MARKER_NAMES
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import load_clip_truth
    from vision_motion.tracking import track_video

    views = [("parallel", 0.0, 0.0)] + [("perspective", d, e) for e in (0.0, 5.0) for d in (-15.0, 0.0, 15.0)]
    styles = vm.STYLES
    if args.quick:
        views, styles = views[:2], ("walk", "run")
    rows = []
    print(f"{'style':6s} {'view':22s} {'old':4s} {'reconstructed':40s} {'sym px':>7s} {'gaps px':>7s} "
          f"{'pat RMS':>8s} {'all-vis':>8s} {'diff':>7s} {'hip px':>7s}")
    for style in styles:
        for proj, d, e in views:
            path = tmp / f"{style}_{proj}_{d:+.0f}_{e:+.0f}.mp4"
            kw = dict(azimuth=d) if proj == "parallel" else dict(direction=d)
            vm.render_clip(path, style, projection=proj, elevation=e, cycles=args.cycles, size=(640, 480),
                                  noise=2.0, seed=1, **kw)
            truth = load_clip_truth(path)
            traj = track_video(path, min_fraction_visible=0)
            old, new, sym = chains(traj, args.hip_rule)
            hip_sse, hip_n = hip_gap_error(traj, new, truth["points2d"])
            md = 1.0 if style == "march" else 0.0  # render_clip's default march degree
            ref = vm.walker_pattern(style, azimuth=d, elevation=e, march_degree=md)
            all_vis = make_pattern(Trajectories(points=truth["points2d"], visible=np.ones(truth["visible"].shape, bool),
                                                fps=traj.fps, frame_size=traj.frame_size))
            row = {"style": style, "projection": proj, "direction_deg": d, "elevation_deg": e, "march_degree": md,
                   "truth_visible_fraction": {MARKER_NAMES[m]: float(v) for m, v in enumerate(truth["visible"].mean(0))},
                   "old_gives_pattern": old is not None, "pattern_all_visible_rms": pattern_rms(all_vis.points, ref.points),
                   "hip_gap_sse_px2": hip_sse, "hip_gap_samples": hip_n}
            if old is not None:
                try:
                    row["old_pattern_rms"] = pattern_rms(make_pattern(old).points, ref.points)
                except vm.VisionMotionError as exc:
                    row["old_gives_pattern"], row["old_error"] = False, str(exc)
            if isinstance(new, str):
                row["error"] = new
            else:
                rms, base, k = recon_error(traj, sym, truth["points2d"])
                row.update(reconstructed=sym.meta.get("symmetry", {}).get("markers", {}), recon_rms_px=rms,
                           gaps_only_rms_px=base, recon_samples=k)
                try:
                    row["pattern_rms"] = pattern_rms(make_pattern(new).points, ref.points)
                except vm.VisionMotionError as exc:
                    row["error"] = str(exc)
            rows.append(row)
            view = f"{proj[:5]} d{d:+.0f} e{e:+.0f}"
            names = ",".join(f"{k[:1]}{k.split('_')[1][:3]}" for k in row.get("reconstructed", {})) or "-"
            f = lambda v, fmt: "-" if v is None else format(v, fmt)  # noqa: E731
            diff = None if "pattern_rms" not in row else row["pattern_rms"] - row["pattern_all_visible_rms"]
            print(f"{style:6s} {view:22s} {'yes' if row['old_gives_pattern'] else 'no':4s} {names:40s} "
                  f"{f(row.get('recon_rms_px'), '7.2f')} {f(row.get('gaps_only_rms_px'), '7.2f')} "
                  f"{f(row.get('pattern_rms'), '8.4f')} {row['pattern_all_visible_rms']:8.4f} {f(diff, '+7.4f')} {f(hip_rms(row), '7.2f')}"
                  + (f"  ERROR {row['error']}" if "error" in row else ""), flush=True)
    return rows


def mocap(args, tmp: Path) -> list[dict]:
    from vision_motion import containers, read_bvh
    from vision_motion.errors import VisionMotionError
    from vision_motion.model import default_model
    from vision_motion.pipeline import alignment_reference
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import load_clip_truth, plan_motion_clip, write_clip
    from vision_motion.tracking import track_video

    print(f"\nReal motion capture. Credits: {CREDITS}")
    model = default_model()
    refs = alignment_reference(model)
    files = [(f, "walk") for f in sorted((args.mocap / "walk").glob("*.bvh"))] + \
            [(f, "run") for f in sorted((args.mocap / "run").glob("*.bvh"))]
    dirs = args.directions
    if args.quick:
        files, dirs = files[:2] + [x for x in files if x[1] == "run"][:1], [-15.0, 0.0]
    cache = args.out / "tracks"
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"{'clip':42s} {'dir':>4s} {'old':>5s} {'new':>5s} {'reconstructed':34s} {'sym px':>7s} {'gaps px':>7s} {'hip px':>7s}")
    for path, label in files:
        motion = read_bvh(path, head_offset_m=0.1)
        for d in dirs:
            tag = f"{path.stem}_{d:+.0f}"
            npz, tnpz = cache / f"{tag}.tracks.npz", cache / f"{tag}.truth.npz"
            if npz.is_file() and tnpz.is_file():
                traj = containers.load(npz, "trajectories")
                truth_pts = np.load(tnpz)["points2d"]
            else:
                video = tmp / f"{tag}.mp4"
                write_clip(video, plan_motion_clip(motion, label=label, direction=d, elevation=0.0, size=(640, 480),
                                                   noise=2.0, seed=0))
                traj = track_video(video, min_fraction_visible=0)
                truth_pts = load_clip_truth(video)["points2d"]
                containers.save(npz, traj)
                np.savez(tnpz, points2d=truth_pts)
            old, new, sym = chains(traj, args.hip_rule)
            row = {"clip": path.relative_to(args.mocap).as_posix(), "true": label, "direction_deg": d}
            row["hip_gap_sse_px2"], row["hip_gap_samples"] = hip_gap_error(traj, new, truth_pts)
            from vision_motion.gaps import fill_gaps

            gaps_only = fill_gaps(traj)      # the old chain with min_fraction_visible=0 (as eval_real_motion.py)
            for name, tr in (("old", old), ("old0", gaps_only), ("new", None if isinstance(new, str) else new)):
                if tr is None:
                    row[f"{name}_label"] = None
                    continue
                try:
                    res = model.analyse(make_pattern(tr, reference=refs))
                    sc = res["scores"]
                    row[f"{name}_label"] = max(("walk", "run"), key=lambda c: sc.get(c, -np.inf))
                except VisionMotionError as exc:
                    row[f"{name}_label"], row[f"{name}_error"] = None, str(exc)
            if isinstance(new, str):
                row["new_error"] = new
            rms, base, k = recon_error(traj, sym, truth_pts)
            row.update(recon_rms_px=rms, gaps_only_rms_px=base, recon_samples=k,
                       reconstructed=sorted((sym.meta.get("symmetry", {}).get("markers", {}) if sym else {})))
            rows.append(row)
            f = lambda v: "-" if v is None else f"{v:7.2f}"  # noqa: E731
            st = lambda v: "-" if v is None else ("ok" if v == label else "WRONG")  # noqa: E731
            names = ",".join(f"{k[:1]}{k.split('_')[1][:3]}" for k in row["reconstructed"]) or "-"
            print(f"{row['clip'][:42]:42s} {d:+4.0f} {st(row['old_label']):>5s} {st(row['new_label']):>5s} {names:34s} "
                  f"{f(rms)} {f(base)} {f(hip_rms(row))}" + (f"  {row.get('new_error', '')[:90]}" if row["new_label"] is None else ""), flush=True)
    return rows


def hip_rms(row: dict) -> float | None:
    return None if row.get("hip_gap_sse_px2") is None else float(np.sqrt(row["hip_gap_sse_px2"] / row["hip_gap_samples"]))


def _hip_pooled(rows: list[dict]) -> dict:
    """Pooled RMS (px) of the final chain's hip over every frame where the tracker lost it."""
    hip = [r for r in rows if r.get("hip_gap_sse_px2") is not None]
    n = sum(r["hip_gap_samples"] for r in hip)
    return {"hip_gaps_rms_px_pooled": float(np.sqrt(sum(r["hip_gap_sse_px2"] for r in hip) / n)) if n else None,
            "hip_gaps_samples": int(n)}


def summary(syn: list[dict], mo: list[dict]) -> dict:
    out: dict = {}
    if syn:
        rec = [r for r in syn if r.get("recon_rms_px") is not None]
        w = np.array([r["recon_samples"] for r in rec], float)
        out["synthetic"] = {
            "clips": len(syn), "new_gives_pattern": sum("pattern_rms" in r for r in syn),
            "old_gives_pattern": sum(r["old_gives_pattern"] for r in syn),
            "recon_rms_px_pooled": float(np.sqrt(np.sum(w * np.array([r["recon_rms_px"] ** 2 for r in rec])) / w.sum())) if rec else None,
            "recon_rms_px_worst": max((r["recon_rms_px"] for r in rec), default=None),
            "pattern_rms_minus_all_visible_max": max((r["pattern_rms"] - r["pattern_all_visible_rms"] for r in syn if "pattern_rms" in r), default=None),
            "pattern_rms_max": max((r["pattern_rms"] for r in syn if "pattern_rms" in r), default=None),
            **_hip_pooled(syn),
        }
    if mo:
        n = len(mo)
        old = [r for r in mo if r["old_label"] is not None]
        old0 = [r for r in mo if r.get("old0_label") is not None]
        new = [r for r in mo if r["new_label"] is not None]
        rec = [r for r in mo if r.get("recon_rms_px") is not None]
        w = np.array([r["recon_samples"] for r in rec], float)
        out["mocap"] = {
            "renderings": n, "old_gives_pattern": len(old), "old_min_visible0_gives_pattern": len(old0),
            "new_gives_pattern": len(new),
            "old_min_visible0_walk_run_accuracy": float(np.mean([r["old0_label"] == r["true"] for r in old0])) if old0 else None,
            "old_walk_run_accuracy": float(np.mean([r["old_label"] == r["true"] for r in old])) if old else None,
            "new_walk_run_accuracy": float(np.mean([r["new_label"] == r["true"] for r in new])) if new else None,
            "recon_rms_px_pooled": float(np.sqrt(np.sum(w * np.array([r["recon_rms_px"] ** 2 for r in rec])) / w.sum())) if rec else None,
            **_hip_pooled(mo),
            "credits": CREDITS,
        }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="walk and run, two views; 3 mocap clips at 2 directions")
    ap.add_argument("--part", choices=("synthetic", "mocap", "both"), default="both")
    ap.add_argument("--cycles", type=float, default=3.0)
    ap.add_argument("--mocap", type=Path, default=ROOT.parent / "shared" / "mocap")
    ap.add_argument("--directions", type=float, nargs="+", default=[-45, -30, -15, 0, 15, 30, 45])
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench_symmetry")
    from vision_motion.experimental.symmetry import HIP_RULES

    ap.add_argument("--hip-rule", choices=HIP_RULES, default=HIP_RULES[0],
                    help="experimental.symmetry.fill_hip rule for a hip seen in most frames (default validate, the product's)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_symmetry_") as tmp:
        syn = synthetic(args, Path(tmp)) if args.part in ("synthetic", "both") else []
        mo = mocap(args, Path(tmp)) if args.part in ("mocap", "both") and args.mocap.is_dir() else []
    res = {"summary": summary(syn, mo), "synthetic": syn, "mocap": mo,
           "settings": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
           "seconds": time.perf_counter() - t0}
    print("\n" + json.dumps(res["summary"], indent=1))
    name = "bench_symmetry" + ("_quick" if args.quick else "") + ("" if args.part == "both" else f"_{args.part}") \
        + ("" if args.hip_rule == "validate" else f"_hip-{args.hip_rule}")
    (args.out / f"{name}.json").write_text(json.dumps(res, indent=1, default=float))
    print(f"wrote {args.out / (name + '.json')}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
