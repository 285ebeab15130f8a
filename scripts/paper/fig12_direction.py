"""Fig. 12: walking direction from perspective marker video (render -> track -> normalise -> RBF network).

As in the paper: walking and running, networks trained with examples heading
0, 22.5 and 45 deg relative to the image plane (toward the camera), tested also
at the unseen 11.25 and 33.75 deg. Prototypes: the canonical walker at the three
training directions (per style); network examples: those plus seeded
population members; test clips: other population members (never prototypes
or training examples). Every pattern comes from a rendered perspective clip
through tracking and preprocessing. The networks' smoothing is chosen by
leave-one-out over the training clips. Target: RMS error <= 2 deg.

    .venv/bin/python scripts/paper/fig12_direction.py [--quick] [--out reports/fig12_direction]
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from vision_motion.evaluation import clip_pattern, pyplot, report_parser, write_report_json

STYLES = ("walk", "run")
TRAIN_DIRS = (0.0, 22.5, 45.0)
TEST_DIRS = (0.0, 11.25, 22.5, 33.75, 45.0)


SMOOTHING_GRID = (1e-3, 0.1, 1.0, 10.0)


def choose_smoothing(train, proto):
    """RBF smoothing (deg^2) by leave-one-out over the non-prototype training clips (never the test clips)."""
    from vision_motion.model import MorphableModel

    held = np.flatnonzero(~proto)
    scores = {}
    for sm in SMOOTHING_GRID:
        err = []
        for i in held:
            keep = np.array([j for j in range(len(train)) if j != i])
            m = MorphableModel(rbf_smoothing=sm).fit([train[j] for j in keep], prototypes=proto[keep])
            err.append(m.estimate(train[i])["direction_deg"] - train[i].params["direction_deg"])
        scores[sm] = float(np.sqrt(np.mean(np.square(err))))
    return min(scores, key=scores.get), scores


def main() -> None:
    ap = report_parser(__doc__, "fig12_direction", "1 test clip per direction and style, 1 training member", seed=12)
    ap.add_argument("--elevation", type=float, default=10.0, help="camera elevation in degrees (default 10: from eye level the far-side markers hide behind the body)")
    args = ap.parse_args()
    from vision_motion.model import MorphableModel

    out = Path(args.out)
    clips = out / "clips"
    clips.mkdir(parents=True, exist_ok=True)
    n_train, n_test = (1, 1) if args.quick else (2, 3)
    common = {"projection": "perspective", "elevation": args.elevation}
    t0 = time.perf_counter()
    train, proto, errors = [], [], []

    def add(lst, name, style, d, ws, **kw):
        try:
            p = clip_pattern(clips, name, style, direction=d, walker_seed=ws, **common, **kw)
            lst.append(p.replace(params={"direction_deg": d}))
            return True
        except Exception as exc:  # noqa: BLE001 - reported in the table
            errors.append({"clip": name, "error": f"{type(exc).__name__}: {exc}"})
            return False

    for s in STYLES:
        for d in TRAIN_DIRS:
            if add(train, f"proto_{s}_{d:g}", s, d, None):
                proto.append(True)
            for k in range(n_train):
                if add(train, f"train_{s}_{d:g}_{k}", s, d, args.seed * 100 + k, seed=k + 1, start_phase=0.3 * (k + 1)):
                    proto.append(False)
    smoothing, loo = choose_smoothing(train, np.array(proto))
    model = MorphableModel(rbf_smoothing=smoothing).fit(train, prototypes=np.array(proto))
    tests = []
    for s in STYLES:
        for i, d in enumerate(TEST_DIRS):
            for k in range(n_test):
                add(tests, f"test_{s}_{d:g}_{k}", s, d, args.seed * 1000 + 10 * i + k, seed=50 + k, start_phase=0.17 * k)
    t_clips = time.perf_counter() - t0
    res = model.analyse_batch(tests)
    true = np.array([p.params["direction_deg"] for p in tests])
    est = np.array([np.nan if r["direction_deg"] is None else r["direction_deg"] for r in res])
    labels = [p.label for p in tests]
    err = est - true
    rms = float(np.sqrt(np.nanmean(err**2)))
    unseen = np.isin(true, (11.25, 33.75))
    by = {f"{s} {d:g}": {"mean": float(np.nanmean(est[(true == d) & (np.array(labels) == s)])),
                         "n": int(((true == d) & (np.array(labels) == s)).sum())} for s in STYLES for d in TEST_DIRS}
    doc = {"n_test": len(tests), "rms_deg": rms, "rms_unseen_deg": float(np.sqrt(np.nanmean(err[unseen] ** 2))),
           "max_abs_deg": float(np.nanmax(np.abs(err))), "correct_style": int(sum(r["label"] == s for r, s in zip(res, labels))),
           "by_direction": by, "true": true.tolist(), "estimated": est.tolist(), "labels": labels, "clip_errors": errors,
           "seconds_rendering_and_tracking": t_clips, "target": "RMS <= 2 deg", "passed": bool(rms <= 2.0 and not errors),
           "prototypes": model.names_, "rbf_smoothing": smoothing, "loo_rms_by_smoothing": {str(k): v for k, v in loo.items()}}
    write_report_json(out, "fig12_direction", doc)

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    lab = np.array(labels)
    jitter = np.linspace(-1.5, 1.5, n_test)
    for s, marker in (("walk", "x"), ("run", "o")):
        m = lab == s
        ax.plot(true[m] + np.tile(jitter, m.sum() // n_test + 1)[: m.sum()], est[m], marker, mfc="none", ls="", label=s)
    ax.plot([-5, 50], [-5, 50], "k:", lw=0.8)
    ax.set_xlabel("true walking direction [deg] (+ = toward the camera)")
    ax.set_ylabel("estimated direction [deg]")
    ax.set_title(f"RMS {rms:.2f} deg (unseen 11.25/33.75: {doc['rms_unseen_deg']:.2f})", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(out / "fig12_direction.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 12: {len(tests)} perspective test clips, trained on {len(train)} clips "
          f"({sum(proto)} prototypes), {t_clips:.0f} s rendering + tracking, {len(errors)} clips failed")
    print(f"RBF smoothing {smoothing:g} chosen by leave-one-out on the training clips: "
          + ", ".join(f"{k:g}: {v:.2f}" for k, v in loo.items()))
    print(f"{'style/direction':16s} {'mean est':>8s} {'n':>3s}")
    for k, v in by.items():
        print(f"{k:16s} {v['mean']:8.2f} {v['n']:3d}")
    print(f"RMS {rms:.2f} deg (unseen {doc['rms_unseen_deg']:.2f}), max {doc['max_abs_deg']:.2f}; style correct "
          f"{doc['correct_style']}/{len(tests)}; target RMS <= 2 deg: {'PASS' if doc['passed'] else 'FAIL'}   -> {out}")
    for e in errors:
        print(f"  clip {e['clip']} failed: {e['error']}")


if __name__ == "__main__":
    main()
