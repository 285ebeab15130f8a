"""Benchmark of the marker tracker: speed against decoding, and accuracy against the renderer's truth.

For each clip it measures, side by side in one run (best of ``--repeats``,
interleaved so both see the same machine load):

- decode-only frames/s (``cv2.VideoCapture.read`` of every frame) and
  tracking frames/s (:func:`vision_motion.track_video`, decoding included),
  and their ratio (target >= 0.5); also the CPU-time ratio (process CPU
  seconds of decoding / of tracking), which does not depend on how busy the
  machine is: with two idle cores the wall-clock ratio is at least this,
  since decoding overlaps with tracking;
- the error of the visible markers (tracked and truly visible, visible
  fraction >= 0.95) against ``clip.truth.npz``: median (target <= 0.3 px) and
  99th percentile (target <= 1.0 px);
- identity swaps: visible tracked points nearer to another marker's true
  centre than to their own by more than a marker radius (target 0);
- the RMS error of the filled samples of gaps up to 10 frames
  (:func:`vision_motion.gaps.fill_gaps` with ``method=GAP_METHOD``, target <= 2 px),
  and of all filled gaps; also of the default ``"kinematic"`` filling and of the
  product's chain (``pipeline.load_trajectories``: hip and far-side markers
  rebuilt first, then ``fill_gaps`` with ``pipeline.FILL_METHOD``), for comparison;
- recall (share of the truly visible samples that the tracker reports visible)
  and the worst error of samples the tracker reports visible while the truth
  says partly hidden.

Clips: a 640x480 and a 1280x720 clip rendered into a temporary folder with
:func:`vision_motion.render_clip` (noise on), a few styles/views, and every
clip of ``synthetic_videos/`` that has a truth file. Markers the view never
shows (e.g. the far shoulder in a side view) are allowed
(``min_fraction_visible=0``) so that the accuracy of the others is measured.

Writes ``results.json``, ``accuracy.png`` (per-clip p99 error and gap RMS
against the targets) and ``tracks_walk_640x480.png`` (filled tracks over a
frame) into ``--out``.

Usage::

    .venv/bin/python scripts/bench_tracking.py [--quick] [--out reports/bench_tracking]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from vision_motion import render_clip, track_video
from vision_motion.gaps import fill_gaps, runs
from vision_motion.markers import N_MARKERS
from vision_motion.pipeline import fill_trajectories

ROOT = Path(__file__).resolve().parents[1]

SHORT_GAP = 10
"""Gaps up to this many frames form the 'filled <= 10' column."""

GAP_METHOD = "periodic"
"""Gap filling measured against the target (``"kinematic"`` is reported beside it)."""

TARGETS = {"ratio": 0.5, "median_px": 0.3, "p99_px": 1.0, "swaps": 0, "gap_rms_px": 2.0}


def decode_seconds(path: Path) -> tuple[float, float, int]:
    """Wall and CPU time (all threads of the process) to decode every frame with OpenCV, and the frame count."""
    t, c = time.perf_counter(), time.process_time()
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return time.perf_counter() - t, time.process_time() - c, n


def evaluate(traj, truth: dict) -> dict:
    """Accuracy figures of one tracked clip against its truth arrays."""
    P = np.asarray(truth["points2d"], float)
    V = np.asarray(truth["visible"], bool)
    radius = float(np.median(truth["marker_radius_px"]))
    err = np.linalg.norm(traj.points - P, axis=-1)
    both = traj.visible & V
    d_all = np.linalg.norm(traj.points[:, :, None, :] - P[:, None, :, :], axis=-1)   # (n, tracked, true)
    own = d_all[:, np.arange(N_MARKERS), np.arange(N_MARKERS)]
    other = np.where(np.eye(N_MARKERS, dtype=bool)[None], np.inf, d_all).min(axis=2)
    swaps = int(np.sum(traj.visible & (other + radius < own)))
    extra = traj.visible & ~V

    def rms(parts):
        return float(np.sqrt(np.mean(np.concatenate(parts)))) if parts else float("nan")

    def gap_errors(method: str) -> tuple[list, list]:
        filled = fill_trajectories(traj) if method == "pipeline" else fill_gaps(traj, method=method)
        short_sq, all_sq = [], []
        for m in range(N_MARKERS):
            for a, b in runs(~traj.visible[:, m]):
                if a == 0 or b == traj.n_frames:
                    continue                                   # edges are held, not interpolated
                e2 = np.sum((filled.points[a:b, m] - P[a:b, m]) ** 2, axis=-1)
                all_sq.append(e2)
                if b - a <= SHORT_GAP:
                    short_sq.append(e2)
        return short_sq, all_sq

    short_sq, all_sq = gap_errors(GAP_METHOD)
    kin_short, _ = gap_errors("kinematic")
    pipe_short, _ = gap_errors("pipeline")

    return {
        "median_px": float(np.median(err[both])) if both.any() else float("nan"),
        "p99_px": float(np.percentile(err[both], 99)) if both.any() else float("nan"),
        "max_px": float(err[both].max()) if both.any() else float("nan"),
        "swaps": swaps,
        "gap_rms_px": rms(short_sq),
        "gap_rms_kinematic_px": rms(kin_short),
        "gap_rms_pipeline_px": rms(pipe_short),
        "short_gap_samples": int(sum(len(s) for s in short_sq)),
        "all_gap_rms_px": rms(all_sq),
        "recall": float(both.sum() / max(V.sum(), 1)),
        "extra_visible": int(extra.sum()),
        "extra_max_px": float(err[extra].max()) if extra.any() else 0.0,
        "truth_visible": float(V.mean()),
    }


def bench_clip(path: Path, repeats: int, png: Path | None = None) -> dict:
    """Time decoding and tracking of one clip (interleaved, best of ``repeats``) and evaluate it.

    With ``png``, also draw the filled tracks over the frame with the most filled markers.
    """
    from vision_motion.render import load_clip_truth

    dec, trk, dec_cpu, trk_cpu = [], [], [], []
    traj = None
    n = 0
    for _ in range(repeats):
        s, c, n = decode_seconds(path)
        dec.append(s)
        dec_cpu.append(c)
        t, c = time.perf_counter(), time.process_time()
        traj = track_video(path, min_fraction_visible=0)
        trk.append(time.perf_counter() - t)
        trk_cpu.append(time.process_time() - c)
    truth = load_clip_truth(path)
    row = {"clip": path.name, "size": f"{traj.frame_size[0]}x{traj.frame_size[1]}", "frames": n,
           "decode_fps": n / min(dec), "track_fps": n / min(trk),
           "decode_cpu_ms": 1e3 * min(dec_cpu) / n, "track_cpu_ms": 1e3 * min(trk_cpu) / n}
    row["ratio"] = row["track_fps"] / row["decode_fps"]
    row["cpu_ratio"] = row["decode_cpu_ms"] / row["track_cpu_ms"]
    row.update(evaluate(traj, truth))
    if png is not None:
        from vision_motion.plots import tracks_on_frame
        from vision_motion.tracking import iter_frames

        filled = fill_gaps(traj, method=GAP_METHOD)
        index = int(np.argmax(filled.filled.sum(axis=1)))
        frame = next(f for i, f in enumerate(iter_frames(path)) if i == index)
        tracks_on_frame(frame, filled, index, png)
    return row


def accuracy_png(rows: list[dict], path: Path) -> None:
    """Bars of the per-clip p99 error of visible markers and RMS of filled gaps, with the targets."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["clip"].replace(".mp4", "") for r in rows]
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for ax, key, target, label in ((axes[0], "p99_px", TARGETS["p99_px"], "p99 error of visible markers (px)"),
                                   (axes[1], "gap_rms_px", TARGETS["gap_rms_px"], "RMS of filled gaps <= 10 frames (px)")):
        ax.bar(range(len(rows)), [r[key] for r in rows], color="tab:blue")
        ax.axhline(target, color="tab:red", lw=1, ls="--", label=f"target {target}")
        ax.set_ylabel(label, fontsize=8)
        ax.legend(fontsize=8, loc="upper left")
    axes[1].set_xticks(range(len(rows)))
    axes[1].set_xticklabels(names, rotation=70, ha="right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


RENDERED = [
    # (file name, style, size, keyword arguments of render_clip)
    ("walk_640x480.mp4", "walk", (640, 480), {"elevation": 10.0}),
    ("walk_1280x720.mp4", "walk", (1280, 720), {"elevation": 10.0}),
    ("run_640x480_az30.mp4", "run", (640, 480), {"azimuth": 30.0, "elevation": 10.0}),
    ("limp_640x480_persp.mp4", "limp", (640, 480), {"projection": "perspective", "direction": 30.0}),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="3-cycle clips, 2 repeats, no synthetic_videos/")
    ap.add_argument("--synthetic", type=Path, default=ROOT / "synthetic_videos", help="folder of clips with truth files")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench_tracking", help="folder for results.json")
    ap.add_argument("--repeats", type=int, default=None, help="timing repeats (best of)")
    ap.add_argument("--noise", type=float, default=3.0, help="sensor noise sigma of the rendered clips")
    args = ap.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 5)
    cycles = 3.0 if args.quick else 10.0
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_tracking_") as tmp:
        for k, (name, style, size, kw) in enumerate(RENDERED):
            path = Path(tmp) / name
            render_clip(path, style, size=size, noise=args.noise, cycles=cycles, seed=11 + k, **kw)
            args.out.mkdir(parents=True, exist_ok=True)
            rows.append(bench_clip(path, repeats, png=args.out / f"tracks_{path.stem}.png" if k == 0 else None))
            print_row(rows[-1], header=k == 0)
        synth = args.synthetic
        if synth.is_dir() and not args.quick:
            for path in sorted(synth.glob("*.mp4")):
                if path.with_name(path.stem + ".truth.npz").exists():
                    rows.append(bench_clip(path, 2))
                    print_row(rows[-1], header=False)
    summary = summarise(rows, rows[:len(RENDERED)])
    print()
    for key, value in summary.items():
        print(f"{key}: {value}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps({"rows": rows, "summary": summary, "targets": TARGETS}, indent=2, default=float) + "\n")
    accuracy_png(rows, args.out / "accuracy.png")
    print(f"\nwrote {args.out / 'results.json'}, {args.out / 'accuracy.png'} and the tracks PNG")
    return 0


COLUMNS = [("clip", "{:<32}"), ("size", "{:>9}"), ("frames", "{:>6}"), ("decode_fps", "{:>9.0f}"), ("track_fps", "{:>9.0f}"),
           ("ratio", "{:>5.2f}"), ("cpu_ratio", "{:>5.2f}"), ("median_px", "{:>6.3f}"), ("p99_px", "{:>6.3f}"), ("gap_rms_px", "{:>6.2f}"), ("gap_rms_kinematic_px", "{:>6.2f}"),
           ("gap_rms_pipeline_px", "{:>6.2f}"), ("swaps", "{:>5d}"), ("recall", "{:>6.3f}"), ("extra_max_px", "{:>6.2f}")]
HEADS = {"decode_fps": "dec fps", "track_fps": "trk fps", "cpu_ratio": "cpu r", "median_px": "med", "p99_px": "p99", "gap_rms_px": "gap10", "gap_rms_kinematic_px": "kin10",
         "gap_rms_pipeline_px": "pipe10",
         "extra_max_px": "xtra"}


def print_row(row: dict, *, header: bool) -> None:
    if header:
        print(" ".join(f"{HEADS.get(c, c):>{len(f.format(row[c]))}}" for c, f in COLUMNS))
    print(" ".join(f.format(row[c]) for c, f in COLUMNS), flush=True)


def summarise(rows: list[dict], timed: list[dict]) -> dict:
    """Worst case over the clips of every targeted figure, with pass/fail (and the pooled gap RMS).

    Speed is judged on the ``timed`` rows (the long rendered clips); a clip of
    a few dozen frames decodes in milliseconds, too short to time.
    """
    finite = [r for r in rows if np.isfinite(r["gap_rms_px"])]
    worst = {
        "ratio": min(r["ratio"] for r in timed),
        "cpu_ratio": min(r["cpu_ratio"] for r in timed),
        "median_px": max(r["median_px"] for r in rows),
        "p99_px": max(r["p99_px"] for r in rows),
        "swaps": sum(r["swaps"] for r in rows),
        "gap_rms_px": max((r["gap_rms_px"] for r in finite), default=float("nan")),
    }
    target = dict(TARGETS, cpu_ratio=TARGETS["ratio"])
    out = {}
    for k, v in worst.items():
        higher = k in ("ratio", "cpu_ratio")
        ok = v >= target[k] if higher else v <= target[k]
        out[k] = f"{v:.3f} ({'ok' if ok else 'MISSED'}; target {'>=' if higher else '<='} {target[k]})"
    n = sum(r["short_gap_samples"] for r in finite)
    pooled = np.sqrt(sum(r["gap_rms_px"] ** 2 * r["short_gap_samples"] for r in finite) / max(n, 1))
    out["gap_rms_px pooled over clips"] = f"{pooled:.3f} ({n} filled samples)"
    out["clips with gap_rms_px <= 2"] = f"{sum(r['gap_rms_px'] <= 2 for r in finite)} of {len(finite)}"
    for key, name in (("gap_rms_kinematic_px", "kinematic"), ("gap_rms_pipeline_px", "pipeline chain")):
        vals = [r[key] for r in rows if np.isfinite(r[key])]
        out[f"{name}: worst gap RMS, clips <= 2 px"] = f"{max(vals, default=float('nan')):.3f}, {sum(v <= 2 for v in vals)} of {len(vals)}"
    return out


if __name__ == "__main__":
    raise SystemExit(main())
