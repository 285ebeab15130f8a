"""Fig. 10: walk, run, limp and march classified from rendered marker video (tracking + preprocessing).

Every pattern here comes from a rendered clip through the whole chain --
render (vision_motion.render) -> track the coloured markers -> fill gaps ->
normalise one 21-step cycle (vision_motion.preprocess) -- never from the
generator's ground truth. Two models:

- "video prototypes": prototypes are tracked clips of the canonical walker
  (each style seen from +-20 deg, marching at degrees 0.5 and 1);
- "built-in": the built-in model (prototypes = the walker's exact patterns).

Test: 12 clips (3 per style) of seeded population members at random views
(azimuth +-(10..25) deg, elevation +-15 deg, marching degree 0.6..1), none of
them a prototype. Target: all correct at D_k > 0.5.

    .venv/bin/python scripts/paper/fig10_video_classification.py [--quick] [--out reports/fig10_video_classification]
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from vision_motion.evaluation import clip_pattern, pyplot, report_parser, write_report_json

STYLES = ("walk", "run", "limp", "march")


def test_clips(folder: Path, n_per_style: int, seed: int, reference=None):
    rng = np.random.default_rng(seed)
    pats, errors = [], []
    for s in STYLES:
        for k in range(n_per_style):
            az = float(rng.choice([-1, 1]) * rng.uniform(10, 25))
            el = float(rng.uniform(-15, 15))
            m = float(rng.uniform(0.6, 1.0)) if s == "march" else None
            name = f"test_{s}_{k}"
            try:
                pats.append(clip_pattern(folder, name, s, reference=reference, azimuth=az, elevation=el, march_degree=m,
                                         walker_seed=seed * 100 + len(pats) + len(errors), seed=seed + k, start_phase=float(rng.uniform(0, 1))))
            except Exception as exc:  # noqa: BLE001 - a failing clip is reported, not fatal
                errors.append({"clip": name, "style": s, "error": f"{type(exc).__name__}: {exc}"})
    return pats, errors


def prototype_clips(folder: Path):
    pats = []
    for s in STYLES:
        for m in ((0.5, 1.0) if s == "march" else (None,)):
            for az in (-20.0, 20.0):
                name = f"proto_{s}{'' if m is None else f'_{m:g}'}_{az:+.0f}"
                pats.append(clip_pattern(folder, name, s, azimuth=az, march_degree=m))
    return pats


def main() -> None:
    args = report_parser(__doc__, "fig10_video_classification", "1 test clip per style", seed=10).parse_args()
    from vision_motion.model import MorphableModel, default_model

    out = Path(args.out)
    clips = out / "clips"
    clips.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    protos = prototype_clips(clips)
    video_model = MorphableModel().fit(protos)
    tests, errors = test_clips(clips, 1 if args.quick else 3, args.seed)
    t_clips = time.perf_counter() - t0
    labels = [p.label for p in tests]
    doc = {"n_test_clips": len(tests) + len(errors), "clip_errors": errors, "seconds_rendering_and_tracking": t_clips,
           "test_clips": [p.meta["clip"] for p in tests], "labels": labels, "models": {}}
    results = {}
    for name, model in (("video prototypes", video_model), ("built-in", default_model())):
        res = model.analyse_batch(tests)
        pred = [r["label"] for r in res]
        true_D = [r["scores"].get(s, 0.0) for r, s in zip(res, labels)]
        results[name] = (model, res)
        doc["models"][name] = {"correct": int(sum(p == s for p, s in zip(pred, labels))), "predicted": pred,
                               "min_true_class_D": float(min(true_D)) if true_D else None,
                               "scores": [r["scores"] for r in res], "prototypes": model.names_}
    doc["passed"] = bool(not errors and all(m["correct"] == len(tests) for m in doc["models"].values()))
    write_report_json(out, "fig10_video_classification", doc)

    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, (name, (model, res)) in zip(axes, results.items()):
        for k, ls in zip(STYLES, ("-", "--", "-.", ":")):
            ax.plot([r["scores"].get(k, 0.0) for r in res], ls, marker="o", ms=3, label=f"D_{k}")
        ax.axhline(0.5, color="grey", lw=0.8, ls="--")
        c = doc["models"][name]["correct"]
        ax.set_title(f"{name}: {c}/{len(tests)} correct", fontsize=9)
        ax.set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=7, ncol=4)
    axes[1].set_xticks(range(len(tests)), [s[0].upper() for s in labels])
    axes[1].set_xlabel("test clip (true style)")
    fig.savefig(out / "fig10_video_classification.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 10: {len(tests)} test clips from video ({len(errors)} failed to track), "
          f"{t_clips:.0f} s rendering + tracking")
    print(f"{'model':18s} {'correct':>8s} {'min true D_k':>12s}")
    for name, m in doc["models"].items():
        print(f"{name:18s} {m['correct']:>5d}/{len(tests):<2d} {m['min_true_class_D']:12.3f}")
    for e in errors:
        print(f"  clip {e['clip']} failed: {e['error']}")
    print(f"target all correct: {'PASS' if doc['passed'] else 'FAIL'}   -> {out}")


if __name__ == "__main__":
    main()
