"""Walk vs run on real motion capture: render BVH clips from several directions, track, classify.

For every straight walk and run of ../shared/mocap (folders walk/ and run/):

1. read the BVH (vision_motion.read_bvh; the head point moved --head-offset metres beyond the skull-base
   ``Head`` joint, so that it sits near the head centre like the synthetic walker's head marker);
2. turn the recorded walk so that its mean travel is +x, then head it ``D`` degrees toward the camera
   (vision_motion.camera.heading_rotation) for every direction ``D`` of --directions;
3. ``--source video`` (default): render a marker video with the renderer's generic ``render_motion`` (perspective
   camera from ``frame_camera``, the subject translating as recorded, occlusion by the body), write it as mp4,
   track it (``track_video``) and fill the gaps; ``--source truth``: the projected 3-D points themselves (no video,
   no tracking: isolates the recognition from the tracker);
4. make the 21-step pattern (``make_pattern``, cycles chosen automatically; the frames used are reported) and
   classify it with ``vision_motion.default_model()`` (trained on the synthetic walker only).

Reported: the 4-class label (walk/run/limp/march), the walk-vs-run decision (the larger of D_walk and D_run),
accuracy, confusion matrices, the smallest D_k margin of the walk-vs-run decision (D_true - D_other), and the
direction estimate's error. Writes reports/eval_real_motion/eval_real_motion.json and a PNG.

Data credits (keep them with any output): Bandai-Namco Research Motion Dataset, CC BY-NC 4.0, Kobayashi et al.,
arXiv:2306.08861 (2023); CMU Graphics Lab Motion Capture Database: "The data used in this project was obtained
from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."

Usage: .venv/bin/python scripts/eval_real_motion.py [--quick] [--source video|truth] [--directions -45 0 45]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CLASSES = ("walk", "run")


def plan(motion, label: str, direction_deg: float, args: argparse.Namespace):
    """The renderer's perspective clip plan (as ``vision-motion render --from-bvh``): the recorded motion
    turned about the vertical so that it heads ``direction_deg`` toward the camera, translating as recorded."""
    from vision_motion.render import plan_motion_clip

    return plan_motion_clip(motion, label=label, direction=direction_deg, elevation=args.elevation, size=args.size,
                            noise=args.noise, seed=args.seed)


def trajectories(clip, args: argparse.Namespace, workdir: Path, tag: str):
    """2-D tracks of a planned clip: from the rendered and tracked video, or the projected truth."""
    from vision_motion.containers import Trajectories

    w, h = args.size
    fps = float(clip.motion.fps)
    if args.source == "truth":
        px, _ = clip.camera.project(np.asarray(clip.motion.joints3d))
        return Trajectories(points=px, visible=np.ones(px.shape[:2], bool), fps=fps, frame_size=(w, h)), {}
    from vision_motion.gaps import fill_gaps
    from vision_motion.render import clip_paths, load_clip_truth, write_clip
    from vision_motion.tracking import track_video

    video = clip_paths(workdir / f"{tag}.mp4")["video"]
    t0 = time.perf_counter()
    write_clip(video, clip)
    t_render = time.perf_counter() - t0
    truth = load_clip_truth(video)
    t0 = time.perf_counter()
    traj = track_video(video, min_fraction_visible=args.min_visible)
    t_track = time.perf_counter() - t0
    seen = traj.visible & truth["visible"]
    err = np.linalg.norm(traj.points - truth["points2d"], axis=2)[seen]
    filled = fill_gaps(traj)
    info = {
        "render_s": t_render, "track_s": t_track,
        "track_median_px": float(np.median(err)) if err.size else None,
        "track_p99_px": float(np.percentile(err, 99)) if err.size else None,
        "truth_visible_fraction": float(truth["visible"].mean()),
        "tracked_visible_fraction": float(traj.visible.mean()),
        "filled_rms_px": float(np.sqrt(np.nanmean(np.sum((filled.points - truth["points2d"]) ** 2, axis=2)))),
    }
    return filled, info


def cached_trajectories(motion, label: str, d: float, args: argparse.Namespace, workdir: Path, tag: str):
    """:func:`trajectories`, kept under ``<out>/tracks_<source>/`` so that a second model reuses the tracking."""
    from vision_motion import containers
    from vision_motion._io import load_json, save_json

    cache = args.out / f"tracks_{args.source}_h{args.head_offset:g}_n{args.noise:g}"
    npz, js = cache / f"{tag}.tracks.npz", cache / f"{tag}.json"
    if not args.no_cache and npz.is_file() and js.is_file():
        return containers.load(npz, "trajectories"), load_json(js)
    traj, info = trajectories(plan(motion, label, d, args), args, workdir, tag)
    cache.mkdir(parents=True, exist_ok=True)
    containers.save(npz, traj)
    save_json(js, info)
    return traj, info


def build_model(classes: str):
    """``default_model()`` (4 styles), or the same synthetic training set restricted to walk and run."""
    from vision_motion import default_model

    if classes == "all":
        return default_model()
    from vision_motion.model import MorphableModel, default_training_set

    pats, proto = default_training_set()
    keep = [i for i, p in enumerate(pats) if p.label in CLASSES]
    return MorphableModel().fit([pats[i] for i in keep], prototypes=np.asarray(proto)[keep])


def evaluate(args: argparse.Namespace) -> dict:
    from vision_motion import read_bvh
    from vision_motion.errors import VisionMotionError
    from vision_motion.preprocess import make_pattern

    model = build_model(args.classes)
    files = [(f, "walk") for f in sorted((args.mocap / "walk").glob("*.bvh"))] + [(f, "run") for f in sorted((args.mocap / "run").glob("*.bvh"))]
    if args.quick:
        files = files[:2] + [x for x in files if x[1] == "run"][:2]
    rows: list[dict] = []
    patterns: dict[int, object] = {}
    with tempfile.TemporaryDirectory(prefix="eval_real_motion_") as tmp:
        for path, truth_label in files:
            motion = read_bvh(path, head_offset_m=args.head_offset)
            for d in args.directions:
                rel = path.relative_to(args.mocap).as_posix()
                row = {"clip": rel, "true": truth_label, "direction_deg": d, "elevation_deg": args.elevation}
                t0 = time.perf_counter()
                try:
                    traj, info = cached_trajectories(motion, truth_label, d, args, Path(tmp), f"{path.stem}_{d:+.0f}_e{args.elevation:+.0f}")
                    pat = make_pattern(traj, reference=model.reference)
                    res = model.analyse(pat)
                except VisionMotionError as exc:
                    row.update(error=str(exc))
                    rows.append(row)
                    print(f"{rel:45s} {d:+4.0f}  ERROR {exc}", flush=True)
                    continue
                scores = {k: float(v) for k, v in res["scores"].items()}
                wr = max(CLASSES, key=lambda c: scores.get(c, 0.0))
                other = "run" if truth_label == "walk" else "walk"
                row.update(info)
                row.update(
                    label=res["label"], walk_vs_run=wr, scores=scores,
                    margin=scores.get(truth_label, 0.0) - scores.get(other, 0.0),
                    direction_est_deg=res.get("direction_deg"), frames_used=pat.meta.get("frames_used"),
                    period_frames=pat.meta.get("period_frames"), mirrored=pat.meta.get("mirrored"),
                    seconds=time.perf_counter() - t0,
                )
                rows.append(row)
                patterns[len(rows) - 1] = pat.replace(label=truth_label, params={"direction_deg": float(d), "elevation_deg": float(args.elevation)})
                de = row["direction_est_deg"]
                print(f"{rel:45s} {d:+4.0f}  {res['label']:6s} w/r={wr:4s} margin={row['margin']:+.2f} "
                      f"dir={'-' if de is None else f'{de:+5.1f}'} frames={row['frames_used']} {row['seconds']:.1f}s", flush=True)
    result = {"rows": rows, "summary": summarise(rows), "settings": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}}
    if args.real_loo:
        result["real_loo"] = leave_one_clip_out(rows, patterns)
    return result


def leave_one_clip_out(rows: list[dict], patterns: dict[int, object]) -> dict:
    """Real prototypes: for every clip, a model fitted on the patterns of all OTHER clips (every direction),
    classifying the held-out clip's patterns. Returns rows (clip, direction, label, scores, margin) and a summary."""
    from vision_motion.model import MorphableModel

    clips = sorted({rows[i]["clip"] for i in patterns})
    out_rows = []
    for clip in clips:
        train = [i for i in patterns if rows[i]["clip"] != clip]
        test = [i for i in patterns if rows[i]["clip"] == clip]
        if len({rows[i]["true"] for i in train}) < 2:
            continue
        t0 = time.perf_counter()
        model = MorphableModel().fit([patterns[i] for i in train])
        for i in test:
            res = model.analyse(patterns[i])
            scores = {k: float(v) for k, v in res["scores"].items()}
            truth = rows[i]["true"]
            other = "run" if truth == "walk" else "walk"
            wr = max(CLASSES, key=lambda c: scores.get(c, 0.0))
            out_rows.append({"clip": clip, "true": truth, "direction_deg": rows[i]["direction_deg"], "label": res["label"],
                             "walk_vs_run": wr, "scores": scores, "margin": scores.get(truth, 0.0) - scores.get(other, 0.0),
                             "direction_est_deg": res.get("direction_deg")})
        print(f"LOO {clip:45s} {sum(r['walk_vs_run'] == r['true'] for r in out_rows if r['clip'] == clip)}/{len(test)} correct "
              f"({len(train)} training patterns, {time.perf_counter() - t0:.1f}s)", flush=True)
    return {"rows": out_rows, "summary": summarise(out_rows)}


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if "error" not in r]
    out: dict = {"n": len(rows), "n_errors": len(rows) - len(ok)}
    if not ok:
        return out
    out["walk_vs_run_accuracy"] = float(np.mean([r["walk_vs_run"] == r["true"] for r in ok]))
    out["four_class_accuracy"] = float(np.mean([r["label"] == r["true"] for r in ok]))
    out["smallest_margin"] = float(min(r["margin"] for r in ok))
    out["confusion_walk_vs_run"] = {t: {p: sum(1 for r in ok if r["true"] == t and r["walk_vs_run"] == p) for p in CLASSES} for t in CLASSES}
    labels = sorted({r["label"] for r in ok} | set(CLASSES))
    out["confusion_four_class"] = {t: {p: sum(1 for r in ok if r["true"] == t and r["label"] == p) for p in labels} for t in CLASSES}
    est = [(r["direction_est_deg"], r["direction_deg"]) for r in ok if r.get("direction_est_deg") is not None]
    if est:
        e = np.array([a - b for a, b in est])
        out["direction_rms_deg"] = float(np.sqrt(np.mean(e**2)))
        out["direction_bias_deg"] = float(e.mean())
    return out


def plot(result: dict, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in result["rows"] if "error" not in r]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for t, c in zip(CLASSES, ("tab:blue", "tab:red")):
        rr = [r for r in ok if r["true"] == t]
        axes[0].scatter([r["direction_deg"] for r in rr], [r["margin"] for r in rr], c=c, label=f"true {t}", s=18)
        rr = [r for r in rr if r.get("direction_est_deg") is not None]
        axes[1].scatter([r["direction_deg"] for r in rr], [r["direction_est_deg"] for r in rr], c=c, label=f"true {t}", s=18)
    axes[0].axhline(0, color="k", lw=0.8)
    axes[0].set(xlabel="rendered direction (deg, + = toward camera)", ylabel="D_true - D_other (walk vs run)", title="walk vs run margin, real clips")
    lim = [min(r["direction_deg"] for r in ok) - 10, max(r["direction_deg"] for r in ok) + 10] if ok else [-50, 50]
    axes[1].plot(lim, lim, "k--", lw=0.8)
    axes[1].set(xlabel="rendered direction (deg)", ylabel="estimated direction (deg)", title="direction estimate")
    for ax in axes:
        ax.legend(fontsize=8)
    s = result["summary"]
    fig.suptitle(f"{result['settings']['classes']} model (synthetic prototypes), {result['settings']['source']}: {s['n'] - s['n_errors']} of {s['n']} "
                 f"renderings of real clips gave a pattern; walk-vs-run accuracy "
                 f"{100 * s.get('walk_vs_run_accuracy', float('nan')):.0f} %, 4-class {100 * s.get('four_class_accuracy', float('nan')):.0f} %", fontsize=10)
    fig.text(0.01, 0.01, "Data: Bandai-Namco Research Motion Dataset (CC BY-NC 4.0, arXiv:2306.08861)", fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(png, dpi=110)
    plt.close(fig)


def _size(text: str) -> tuple[int, int]:
    w, h = text.lower().split("x")
    return int(w), int(h)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mocap", type=Path, default=ROOT.parent / "shared" / "mocap")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "eval_real_motion")
    ap.add_argument("--quick", action="store_true", help="2 walks, 2 runs, directions 0 and 30")
    ap.add_argument("--source", choices=("video", "truth"), default="video")
    ap.add_argument("--directions", type=float, nargs="+", default=[-45, -30, -15, 0, 15, 30, 45])
    ap.add_argument("--elevation", type=float, default=0.0)
    ap.add_argument("--classes", choices=("all", "walk-run"), default="all",
                    help="all = default_model() (walk, run, limp, march); walk-run = its synthetic training set restricted to walk and run")
    ap.add_argument("--head-offset", type=float, default=0.1, help="metres beyond the Head joint (default 0.1)")
    ap.add_argument("--size", type=_size, default=(640, 480))
    ap.add_argument("--noise", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--real-loo", action="store_true", help="also classify with real prototypes, leave-one-clip-out")
    ap.add_argument("--no-cache", action="store_true", help="track again even if the tracks are in <out>/tracks_*/")
    ap.add_argument("--min-visible", type=float, default=0.0,
                    help="tracker's min_fraction_visible (default 0: accept long gaps; a marker never seen still fails)")
    args = ap.parse_args(argv)
    if args.quick:
        args.directions = [0.0, 30.0]
    if not args.mocap.is_dir():
        print(f"error: mocap folder not found: {args.mocap}", file=sys.stderr)
        return 2
    from vision_motion._io import save_json

    args.out.mkdir(parents=True, exist_ok=True)
    result = evaluate(args)
    s = result["summary"]
    print("\nsummary:", {k: v for k, v in s.items() if not k.startswith("confusion")})
    print("walk vs run confusion (rows true, columns predicted):", s.get("confusion_walk_vs_run"))
    print("4-class confusion:", s.get("confusion_four_class"))
    if "real_loo" in result:
        s2 = result["real_loo"]["summary"]
        print("real prototypes, leave-one-clip-out:", {k: v for k, v in s2.items() if not k.startswith("confusion")})
        print("  walk vs run confusion:", s2.get("confusion_walk_vs_run"))
    name = f"eval_real_motion_{args.source}_{args.classes}"
    print("wrote", save_json(args.out / f"{name}.json", result))
    png = args.out / f"{name}.png"
    plot(result, png)
    print("wrote", png)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
