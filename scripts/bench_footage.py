"""Benchmark of the product chain on footage as cameras record it: lighting, colour, clutter, people walking in and out.

Clips: seeded members of the walker population, all four styles, parallel
(walking on the spot, camera azimuth) and perspective (walking along a
heading) views, rendered once by the package's renderer
(:func:`vision_motion.render.plan_clip` and its ``render``, the core of
``render_clip``) into a lossless cache (FFV1 .avi) under ``--cache``. Each
condition is applied with OpenCV to the rendered frames, the result written as
``.mp4`` (as ``render_clip`` writes) and run through the product path,
:func:`vision_motion.pipeline.analyse` with the default model (what
``vision-motion estimate`` / ``classify`` do). Every random draw is seeded by
the clip and the condition.

Conditions (a per-clip draw within the range):

- ``clean``: the rendered frames unchanged;
- ``cast``: white-balance cast, every channel scaled by 1 +- up to 25 % (the
  largest at least 15 %);
- ``exposure``: brightness scaled by 30-60 % or 125-160 % (alternating clips), clipped;
- ``clutter_static`` / ``clutter_moving``: saturated discs and boxes of any hue
  (marker hues included, some of marker size) behind the subject, covering
  5-20 % of the background; still or drifting 1-4 px per frame;
- ``absent``: 20-60 empty background frames before and after the subject;
- ``shake``: smooth camera shake up to 10 px; ``jpeg15``: every frame JPEG-coded
  at quality 15; ``blur11``: 11 px linear motion blur at a random angle;
- two combined: ``cast+clutter_static``, ``exposure+absent``.

Outcome of a clip: *right* (label right and view within ``VIEW_TOL_DEG``,
not flagged), *flagged* (refused with an InputError, or answered with a
quality report marked poor), *silent failure* (answered, not flagged, wrong).
The view error is the larger of the direction and elevation errors (the
direction is the camera azimuth of a parallel clip, the heading of a
perspective one). Per condition it prints label accuracy (refused clips count
as wrong), direction and elevation RMS of the answered clips beside those of
the same clips clean, and the three outcomes; writes ``results<tag>.json`` and
``outcomes<tag>.png`` into ``--out``.

Usage::

    .venv/bin/python scripts/bench_footage.py [--quick] [--tag _before] [--out reports/bench_footage]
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
sys.path.insert(0, str(ROOT))

import cv2  # noqa: E402

STYLES = ("walk", "run", "limp", "march")
PROJECTIONS = ("parallel", "perspective")
VIEW_TOL_DEG = 5.0
"""A clip is right when its label is right and direction and elevation are within this."""
SIZE = (640, 480)
FPS = 30.0
CYCLES = 3.0
NOISE = 2.0
SUBJECT_DIFF = 14.0
"""A pixel differing from the clean background by more than this (8-bit, any channel) is the subject's."""

CONDITIONS = ("clean", "cast", "exposure", "clutter_static", "clutter_moving", "absent", "shake", "jpeg15", "blur11",
              "cast+clutter_static", "exposure+absent")


# --------------------------------------------------------------------------- clips

def clip_specs(n_per: int, seed: int, pool: int = 4) -> list[dict]:
    """``n_per`` of ``pool`` clips per style and projection at seeded random views (population members).

    The draws do not depend on ``n_per``, so ``--quick`` runs a subset of the full set.
    """
    rng = np.random.default_rng(seed)
    specs = []
    for proj in PROJECTIONS:
        for style in STYLES:
            for k in range(max(pool, n_per)):
                view = float(rng.uniform(-35, 35))
                el = float(rng.uniform(-15, 15))
                spec = {"name": f"{style}_{proj[:4]}_{k}", "style": style, "projection": proj, "elevation": round(el, 2),
                        "walker_seed": int(1000 + len(specs)), "seed": int(50 + len(specs)),
                        "start_phase": round(float(rng.uniform(0, 1)), 3)}
                if proj == "parallel":
                    spec["azimuth"] = round(view, 2)
                else:
                    spec["direction"] = round(view, 2)
                if style == "march":
                    spec["march_degree"] = round(float(rng.uniform(0.6, 1.0)), 3)
                specs.append(spec)
    size = max(pool, n_per)
    groups = [specs[i:i + size] for i in range(0, len(specs), size)]
    # a subset takes different members of each group (views, exposures and seeds vary across the subset)
    return [g[(gi + j) % size] for gi, g in enumerate(groups) for j in range(n_per)]


def cached_clip(cache: Path, spec: dict) -> tuple[list[np.ndarray], dict]:
    """The clean rendered frames of ``spec`` (lossless cache) and its truth (label, direction, elevation)."""
    from vision_motion.render import plan_clip

    import hashlib

    key = hashlib.sha1(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:8]
    path = cache / f"{spec['name']}_{key}.avi"
    meta_path = path.with_suffix(".json")
    kw = {k: v for k, v in spec.items() if k != "name"}
    if path.exists() and meta_path.exists() and json.loads(meta_path.read_text()).get("spec") == spec:
        cap = cv2.VideoCapture(str(path))
        frames = []
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f)
        cap.release()
        return frames, json.loads(meta_path.read_text())
    plan = plan_clip(cycles=CYCLES, fps=FPS, size=SIZE, noise=NOISE, **kw)
    it, _ = plan.render()
    frames = list(it)
    cache.mkdir(parents=True, exist_ok=True)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), FPS, SIZE)
    for f in frames:
        w.write(f)
    w.release()
    side = plan.sidecar(path.name)
    meta = {"spec": spec, "label": spec["style"], "elevation_deg": side["elevation_deg"],
            "direction_deg": side["azimuth_deg"] if spec["projection"] == "parallel" else side["direction_deg"],
            "n_frames": len(frames)}
    meta_path.write_text(json.dumps(meta, indent=1))
    return frames, meta


def background(spec: dict) -> np.ndarray:
    """The clean background of a clip, float32 (h, w, 3)."""
    from vision_motion.render import background_image

    return background_image(SIZE[0], SIZE[1], seed=spec["seed"], textured=True).astype(np.float32)


def noisy_background(base: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(base + rng.normal(0, NOISE, base.shape) + 0.5, 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------- conditions

def _cast(frames, rng, spec, base):
    while True:
        dev = rng.uniform(-0.25, 0.25, 3)
        if np.abs(dev).max() >= 0.15:
            break
    gain = (1 + dev).astype(np.float32)
    return [np.clip(f * gain, 0, 255).astype(np.uint8) for f in frames], {"gain_bgr": gain.round(3).tolist()}


def _exposure(frames, rng, spec, base):
    g = float(rng.uniform(0.3, 0.6) if spec["index"] % 2 == 0 else rng.uniform(1.25, 1.6))
    return [np.clip(f.astype(np.float32) * g, 0, 255).astype(np.uint8) for f in frames], {"gain": round(g, 3)}


def _shapes(rng, coverage: float, moving: bool):
    """Saturated discs and boxes of random hue until ``coverage`` of the frame is covered (their union)."""
    w, h = SIZE
    mask = np.zeros((h, w), np.uint8)
    shapes = []
    while mask.mean() / 255 < coverage and len(shapes) < 200:
        hue = int(rng.integers(0, 180))
        hsv = np.uint8([[[hue, int(rng.integers(190, 256)), int(rng.integers(150, 256))]]])
        color = tuple(int(c) for c in cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0])
        size = float(rng.choice([rng.uniform(3, 6), rng.uniform(6, 40)]))     # some of marker size
        s = {"kind": "disc" if rng.uniform() < 0.6 else "box", "x": float(rng.uniform(0, w)), "y": float(rng.uniform(0, h)),
             "r": size, "a": float(rng.uniform(0.5, 2.0)), "color": color,
             "v": rng.uniform(1, 4) * np.array([np.cos(t := rng.uniform(0, 2 * np.pi)), np.sin(t)]) if moving else np.zeros(2)}
        shapes.append(s)
        _draw_shape(mask, s, 0, (255,))
    return shapes


def _draw_shape(img, s, i, color=None):
    w, h = SIZE
    x, y = s["x"] + s["v"][0] * i, s["y"] + s["v"][1] * i
    # bounce inside the frame
    x = abs((x % (2 * w)) - w) if s["v"][0] else x
    y = abs((y % (2 * h)) - h) if s["v"][1] else y
    c = s["color"] if color is None else color
    if s["kind"] == "disc":
        cv2.circle(img, (int(round(x)), int(round(y))), int(round(s["r"])), c, -1, cv2.LINE_AA)
    else:
        rx, ry = s["r"] * s["a"], s["r"] / s["a"]
        cv2.rectangle(img, (int(x - rx), int(y - ry)), (int(x + rx), int(y + ry)), c, -1)


def _clutter(frames, rng, spec, base, moving):
    coverage = float(rng.uniform(0.05, 0.20))
    shapes = _shapes(rng, coverage, moving)
    out = []
    layer = np.zeros_like(frames[0])
    cover = np.zeros(frames[0].shape[:2], np.uint8)
    for i, f in enumerate(frames):
        if moving or i == 0:
            layer[:] = 0
            cover[:] = 0
            for s in shapes:
                _draw_shape(layer, s, i)
                _draw_shape(cover, s, i, (255,))
        subject = (np.abs(f.astype(np.float32) - base).max(axis=2) > SUBJECT_DIFF)
        put = (cover > 0) & ~subject
        g = f.copy()
        g[put] = layer[put]
        out.append(g)
    return out, {"coverage": round(coverage, 3), "shapes": len(shapes)}


def _absent(frames, rng, spec, base):
    a, b = (int(v) for v in rng.integers(20, 61, 2))
    pre = [noisy_background(base, rng) for _ in range(a)]
    post = [noisy_background(base, rng) for _ in range(b)]
    return pre + list(frames) + post, {"before": a, "after": b}


def _shake(frames, rng, spec, base):
    n = len(frames)
    t = np.arange(n) / FPS
    off = np.zeros((n, 2))
    for d in range(2):
        for _ in range(3):
            off[:, d] += rng.uniform(0.5, 1) * np.sin(2 * np.pi * rng.uniform(0.5, 3.0) * t + rng.uniform(0, 2 * np.pi))
        off[:, d] *= 10.0 / np.abs(off[:, d]).max()
    out = [cv2.warpAffine(f, np.float32([[1, 0, dx], [0, 1, dy]]), SIZE, flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REFLECT101) for f, (dx, dy) in zip(frames, off)]
    return out, {"max_px": 10.0}


def _jpeg(frames, rng, spec, base):
    enc = [int(cv2.IMWRITE_JPEG_QUALITY), 15]
    return [cv2.imdecode(cv2.imencode(".jpg", f, enc)[1], cv2.IMREAD_COLOR) for f in frames], {"quality": 15}


def _blur(frames, rng, spec, base):
    k = np.zeros((11, 11), np.float32)
    k[5, :] = 1.0 / 11
    ang = float(rng.uniform(0, 180))
    k = cv2.warpAffine(k, cv2.getRotationMatrix2D((5, 5), ang, 1.0), (11, 11))
    k /= k.sum()
    return [cv2.filter2D(f, -1, k) for f in frames], {"length_px": 11, "angle_deg": round(ang, 1)}


APPLY = {
    "clean": lambda frames, rng, spec, base: (list(frames), {}),
    "cast": _cast, "exposure": _exposure,
    "clutter_static": lambda *a: _clutter(*a, moving=False), "clutter_moving": lambda *a: _clutter(*a, moving=True),
    "absent": _absent, "shake": _shake, "jpeg15": _jpeg, "blur11": _blur,
}


def degrade(condition: str, frames, spec: dict, base: np.ndarray, seed: int):
    """Apply ``condition`` (parts joined by '+', applied in order; clutter before the rest) to the frames."""
    info = {}
    for k, part in enumerate(condition.split("+")):
        rng = np.random.default_rng([seed, spec["index"], CONDITIONS.index(condition), k])
        frames, inf = APPLY[part](frames, rng, spec, base)
        info.update({f"{part}.{key}": v for key, v in inf.items()})
    return frames, info


# --------------------------------------------------------------------------- running

def run_clip(path: Path, model, keep: Path | None = None) -> dict:
    """One clip through :func:`vision_motion.pipeline.analyse`; with ``keep``, the tracks it analysed are saved there
    (``<clip>.tracks.npz``, captured at :func:`vision_motion.pipeline.clip_quality`, so the answer is unchanged)."""
    from vision_motion import containers, pipeline
    from vision_motion.errors import InputError

    original = pipeline.clip_quality
    if keep is not None:
        def capture(traj):
            containers.save(keep / (path.stem + ".tracks.npz"), traj)
            return original(traj)
        pipeline.clip_quality = capture
    try:
        res = pipeline.analyse(path, model=model)
    except InputError as exc:
        return {"refused": True, "error": str(exc)}
    finally:
        pipeline.clip_quality = original
    q = res.get("quality")
    q = q if isinstance(q, dict) else (q.to_dict() if hasattr(q, "to_dict") else None)
    return {"refused": False, "label": res["label"], "direction_deg": float(res["direction_deg"]),
            "elevation_deg": float(res["elevation_deg"]), "poor": bool(q and q.get("poor")),
            "quality_cause": (q or {}).get("cause"), "warnings": (q or {}).get("warnings", []),
            "segment_cv": (q or {}).get("segment_cv"), "period_repeat": (q or {}).get("period_repeat"),
            "fit_quality": res.get("fit_quality"),
            "probability": res.get("probability"), "model_warnings": list(res.get("warnings") or []),
            "mean_visible": float(np.mean(list((q or {}).get("visible", {}).values()))) if q else None}


def outcome(row: dict, truth: dict) -> str:
    if row["refused"] or row["poor"]:
        return "flagged"
    return "right" if row["right"] else "silent"


def judge(row: dict, truth: dict) -> dict:
    if not row["refused"]:
        row["direction_err"] = row["direction_deg"] - truth["direction_deg"]
        row["elevation_err"] = row["elevation_deg"] - truth["elevation_deg"]
        row["label_ok"] = row["label"] == truth["label"]
        row["right"] = bool(row["label_ok"] and max(abs(row["direction_err"]), abs(row["elevation_err"])) <= VIEW_TOL_DEG)
    else:
        row["label_ok"] = row["right"] = False
    row["outcome"] = outcome(row, truth)
    return row


def summarise(rows: list[dict]) -> dict:
    """Per condition: accuracy, RMS of the answered clips beside the same clips clean, outcomes."""
    clean = {r["clip"]: r for r in rows if r["condition"] == "clean"}
    out = {}
    for cond in dict.fromkeys(r["condition"] for r in rows):
        rs = [r for r in rows if r["condition"] == cond]
        ans = [r for r in rs if not r["refused"]]
        both = [r for r in ans if r["clip"] in clean and not clean[r["clip"]]["refused"]]

        def rms(vals):
            return float(np.sqrt(np.mean(np.square(vals)))) if len(vals) else float("nan")

        out[cond] = {
            "clips": len(rs),
            "label_accuracy": float(np.mean([r["label_ok"] for r in rs])),
            "answered": len(ans),
            "direction_rms": rms([r["direction_err"] for r in both]),
            "direction_rms_clean": rms([clean[r["clip"]]["direction_err"] for r in both]),
            "elevation_rms": rms([r["elevation_err"] for r in both]),
            "elevation_rms_clean": rms([clean[r["clip"]]["elevation_err"] for r in both]),
            "right": sum(r["outcome"] == "right" for r in rs),
            "flagged": sum(r["outcome"] == "flagged" for r in rs),
            "flagged_right": sum(r["outcome"] == "flagged" and r["right"] for r in rs),
            "silent": sum(r["outcome"] == "silent" for r in rs),
        }
    return out


def print_table(summary: dict) -> None:
    head = (f"{'condition':<22}{'n':>4}{'acc':>7}{'ans':>5}{'dir':>7}{'dir0':>7}{'el':>7}{'el0':>7}"
            f"{'right':>7}{'flag':>6}{'(ok)':>6}{'silent':>7}")
    print(head)
    for cond, s in summary.items():
        print(f"{cond:<22}{s['clips']:>4}{100 * s['label_accuracy']:>6.1f}%{s['answered']:>5}{s['direction_rms']:>7.2f}"
              f"{s['direction_rms_clean']:>7.2f}{s['elevation_rms']:>7.2f}{s['elevation_rms_clean']:>7.2f}"
              f"{s['right']:>7}{s['flagged']:>6}{s['flagged_right']:>6}{s['silent']:>7}", flush=True)


def outcomes_png(summary: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(summary)
    x = np.arange(len(names))
    right = np.array([summary[c]["right"] for c in names])
    flag = np.array([summary[c]["flagged"] for c in names])
    silent = np.array([summary[c]["silent"] for c in names])
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    ax = axes[0]
    ax.bar(x, right, color="tab:green", label="right")
    ax.bar(x, flag, bottom=right, color="tab:orange", label="refused / flagged")
    ax.bar(x, silent, bottom=right + flag, color="tab:red", label="silent failure")
    ax.set_ylabel("clips")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[1]
    ax.plot(x, [summary[c]["direction_rms"] for c in names], "o-", label="direction RMS (answered)")
    ax.plot(x, [summary[c]["direction_rms_clean"] for c in names], "k--", lw=1, label="same clips clean")
    ax.plot(x, [summary[c]["elevation_rms"] for c in names], "s-", label="elevation RMS (answered)")
    ax.set_ylabel("deg")
    ax.legend(fontsize=8)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="1 clip per style and projection (8), else 4 (32)")
    ap.add_argument("--clips-per", type=int, default=None, help="clips per style and projection")
    ap.add_argument("--conditions", default=",".join(CONDITIONS), help="comma-separated subset of " + ", ".join(CONDITIONS))
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--cache", type=Path, default=ROOT / "reports" / "bench_footage" / "clips", help="rendered clip cache")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench_footage")
    ap.add_argument("--tag", default="", help="suffix of the output files (e.g. _before)")
    ap.add_argument("--keep-tracks", type=Path, default=None,
                    help="save the analysed tracks of every clip here (<clip>_<condition>.tracks.npz)")
    args = ap.parse_args(argv)
    conditions = [c for c in args.conditions.split(",") if c]
    for c in conditions:
        if c not in CONDITIONS:
            ap.error(f"unknown condition {c!r}")
    if "clean" not in conditions:
        conditions.insert(0, "clean")
    n_per = args.clips_per or (1 if args.quick else 4)
    from vision_motion.model import default_model
    from vision_motion.tracking import write_video

    model = default_model()
    if args.keep_tracks is not None:
        args.keep_tracks.mkdir(parents=True, exist_ok=True)
    specs = clip_specs(n_per, args.seed)
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_footage_") as tmp:
        for i, spec in enumerate(specs):
            frames, truth = cached_clip(args.cache, spec)
            base = background(spec)
            for cond in conditions:
                deg, info = degrade(cond, frames, {**spec, "index": spec["seed"] - 50}, base, args.seed)
                path = Path(tmp) / f"{spec['name']}_{cond.replace('+', '_')}.mp4"
                write_video(path, deg, FPS)
                row = {"clip": spec["name"], "condition": cond, "style": spec["style"], "projection": spec["projection"],
                       "truth": truth, "params": info, **run_clip(path, model, args.keep_tracks)}
                rows.append(judge(row, truth))
                path.unlink()
            print(f"[{i + 1}/{len(specs)}] {spec['name']}: "
                  + " ".join(f"{r['condition']}={r['outcome'][0]}" for r in rows[-len(conditions):]), flush=True)
    summary = summarise(rows)
    print()
    print_table(summary)
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {"clips": len(specs), "seed": args.seed, "view_tol_deg": VIEW_TOL_DEG, "seconds": time.perf_counter() - t0,
           "summary": summary, "rows": rows}
    (args.out / f"results{args.tag}.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    outcomes_png(summary, args.out / f"outcomes{args.tag}.png", f"{len(specs)} clips per condition (tag {args.tag or '-'})")
    print(f"\nwrote {args.out / f'results{args.tag}.json'} and outcomes{args.tag}.png ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
