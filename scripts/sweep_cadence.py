"""Cadence sweep: label and probability of a synthetic walk, run, limp and march against the gait period (0.6-1.8 s).

The pattern's shape is fixed (a held-out population member of the walker, ``--seed``, at the views of ``--views``)
and only its ``period_s`` changes, so every change of label is the cadence prior's doing. Compared:

- ``before``: the prior as it first was (fitted on the synthetic training patterns only, spread floor 0.08, exponent 3,
  uncapped);
- ``after``: the built-in model (prior refitted on the calibration set's real cadences, capped at
  ``DEFAULT_CADENCE_CAP`` nats) with its calibrated probability;
- ``cap=<c>`` for each ``--caps`` value: the built-in model with that cap (the measurement that chose the default).

Then the shipped real patterns (``model.real_calibration_patterns``: CMU 07 walks, CMU 09 run, biomechZoo walks, and
the limps made of them), each subject scored by the built-in model built without it (``builtin_model``,
leave-one-subject-out) at every cap and without the prior (``shape``): wrong labels per true style, confident wrong
ones, and labels the prior overturned (``--no-real`` skips it; the held-out models are cached on disk). Also printed:
the spread of the real walks' log period (what ``DEFAULT_CADENCE_SD_FLOOR`` is) and the built-in prior per style.
Bandai-Namco and UCalgary are never read here (evaluation only: ``scripts/eval_generalisation.py``).

"Confident wrong": a label other than the true style given with probability (``after``; D_k for ``before``) >= 0.9.
Writes JSON, PNG and a table to --out.

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/sweep_cadence.py [--out reports/sweep_cadence]
"""
from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path

import numpy as np

STYLES = (("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 1.0), ("march", 0.5))
FIRST_SD_FLOOR = 0.08  # the spread floor of the first prior (the synthetic population's), for ``before``


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("reports/sweep_cadence"))
    ap.add_argument("--periods", default="0.6,1.8,0.05")
    ap.add_argument("--views", default="0:10,30:5,-40:15", help="direction:elevation pairs")
    ap.add_argument("--seed", type=int, default=777)
    ap.add_argument("--caps", default="1,3,5,6,7,8,9,10,12,inf")
    ap.add_argument("--no-real", dest="real", action="store_false", help="skip the shipped real patterns (leave-one-subject-out)")
    a = ap.parse_args(argv)
    from vision_motion import model as mm
    from vision_motion.walker import walker_pattern

    lo, hi, step = (float(v) for v in a.periods.split(","))
    periods = np.round(np.arange(lo, hi + 1e-9, step), 3)
    views = [tuple(float(x) for x in v.split(":")) for v in a.views.split(",")]
    after = mm.default_model()
    pats, _ = mm.default_training_set()
    before = copy.copy(after).set_params(cadence_cap=None)
    before.cadence_ = mm.fit_cadence([p.label for p in pats], np.array([p.period_s for p in pats]), after.classes_, FIRST_SD_FLOOR)
    before.calibration_ = None
    variants = {"before": before, "after": after}
    caps = [float(v) for v in a.caps.split(",")]
    for c in caps:
        variants[f"cap={c:g}"] = copy.copy(after).set_params(cadence_cap=None if not np.isfinite(c) else c)
    rows = []
    for style, m in STYLES:
        for d, e in views:
            base = walker_pattern(style, azimuth=d, elevation=e, march_degree=m, random_state=a.seed)
            batch = [base.replace(period_s=float(T)) for T in periods]
            truth = "walk" if style == "march" and m == 0 else style
            for name, model in variants.items():
                for T, r in zip(periods, model.analyse_batch(batch)):
                    p = r.probability if r.probability is not None else max(r.scores.values())
                    rows.append({"variant": name, "style": style, "march_degree": m, "direction": d, "elevation": e, "period_s": float(T),
                                 "truth": truth, "label": r.label, "probability": float(p), "scores": r.scores})
    a.out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for name in variants:
        rs = [r for r in rows if r["variant"] == name]
        wrong = [r for r in rs if r["label"] != r["truth"]]
        summary[name] = {"n": len(rs), "wrong": len(wrong), "confident_wrong": sum(r["probability"] >= 0.9 for r in wrong),
                         "wrong_by_style": {f"{s}{'' if s != 'march' else m}": sum(1 for r in wrong if r["style"] == s and r["march_degree"] == m)
                                            for s, m in STYLES}}
    print(f"{'variant':10s} {'n':>4s} {'wrong':>6s} {'conf.wrong':>10s}  wrong by style")
    for name, s in summary.items():
        print(f"{name:10s} {s['n']:4d} {s['wrong']:6d} {s['confident_wrong']:10d}  {s['wrong_by_style']}")
    print("\nlabel / probability vs period (view 1), before -> after")
    d0, e0 = views[0]
    print("period " + " ".join(f"{s + ('' if s != 'march' else f'{m:g}'):>22s}" for s, m in STYLES))
    for T in periods:
        cells = []
        for s, m in STYLES:
            b = next(r for r in rows if r["variant"] == "before" and r["style"] == s and r["march_degree"] == m and r["direction"] == d0 and r["period_s"] == T)
            f = next(r for r in rows if r["variant"] == "after" and r["style"] == s and r["march_degree"] == m and r["direction"] == d0 and r["period_s"] == T)
            cells.append(f"{b['label'][:4]}{b['probability']:.2f}>{f['label'][:4]}{f['probability']:.2f}")
        print(f"{T:6.2f} " + " ".join(f"{c:>22s}" for c in cells))
    real = real_section(after, [c for c in caps]) if a.real else None
    (a.out / "sweep_cadence.json").write_text(json.dumps({"summary": summary, "cadence_before": before.cadence_, "cadence_after": after.cadence_,
                                                         "cap": after.cadence_cap, "sd_floor": after.cadence_sd_floor, "rows": rows,
                                                         "real": real}, indent=1))
    plot(rows, periods, views[0], a.out / "sweep_cadence.png")
    return 0


def real_section(after, caps) -> dict:
    """The shipped real patterns, each subject by the model built without it, at every cap and without the prior."""
    from vision_motion import model as mm

    pats = mm.real_calibration_patterns()
    lw = np.log([p.period_s for p in pats if p.label == "walk"])
    spread = float(lw.std(ddof=1))
    print(f"\nreal walks' log period: sd {spread:.3f} over {len(lw)} patterns (DEFAULT_CADENCE_SD_FLOOR {mm.DEFAULT_CADENCE_SD_FLOOR:g}); "
          "built-in prior per style: " + ", ".join(f"{k} {np.exp(m):.3f} s x/ {np.exp(sd):.3f}" for k, (m, sd) in after.cadence_.items()))
    names = ["shape"] + [f"cap={c:g}" for c in caps]
    rows = []
    for subj in sorted({str(p.meta.get("subject")) for p in pats}):
        mine = [p for p in pats if str(p.meta.get("subject")) == subj]
        held = mm.builtin_model({subj})
        shape = copy.copy(held)
        shape.cadence_ = None
        shape_labels = [r.label for r in shape.analyse_batch(mine)]
        for name in names:
            m = shape if name == "shape" else copy.copy(held).set_params(cadence_cap=None if name == "cap=inf" else float(name[4:]))
            for p, r, sl in zip(mine, m.analyse_batch(mine), shape_labels):
                prob = r.probability if r.probability is not None else max(r.scores.values())
                rows.append({"variant": name, "subject": subj, "source": p.meta.get("source"), "truth": p.label, "period_s": p.period_s,
                             "label": r.label, "probability": float(prob), "shape_label": sl})
    styles = sorted({r["truth"] for r in rows})
    print(f"shipped real patterns, leave-one-subject-out ({len(pats)} patterns, {len({r['subject'] for r in rows})} subjects): right / n per true "
          "style, confident wrong (p >= 0.9), labels the prior overturned (right / wrong)")
    print(f"{'variant':10s} " + " ".join(f"{s:>9s}" for s in styles) + f" {'conf.wrong':>10s} {'overturned':>10s}")
    summary = {}
    for name in names:
        rs = [r for r in rows if r["variant"] == name]
        per = {s: (sum(r["label"] == s for r in rs if r["truth"] == s), sum(r["truth"] == s for r in rs)) for s in styles}
        cw = sum(r["label"] != r["truth"] and r["probability"] >= 0.9 for r in rs)
        ov = [r for r in rs if r["label"] != r["shape_label"]]
        ov_right = sum(r["label"] == r["truth"] for r in ov)
        summary[name] = {"right_n": per, "confident_wrong": cw, "overturned_right": ov_right, "overturned_wrong": len(ov) - ov_right}
        print(f"{name:10s} " + " ".join(f"{per[s][0]:4d}/{per[s][1]:<4d}" for s in styles) + f" {cw:10d} {ov_right:5d}/{len(ov) - ov_right:<4d}")
    return {"walk_log_period_sd": spread, "summary": summary, "rows": rows}


def plot(rows, periods, view, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(STYLES), figsize=(3.2 * len(STYLES), 3.2), sharey=True)
    for ax, (s, m) in zip(axes, STYLES):
        for name, ls in (("before", "--"), ("after", "-")):
            rs = [r for r in rows if r["variant"] == name and r["style"] == s and r["march_degree"] == m and r["direction"] == view[0]]
            p_true = [r["probability"] if r["label"] == r["truth"] else -r["probability"] for r in rs]
            ax.plot([r["period_s"] for r in rs], p_true, ls, marker=".", label=name)
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_title(f"{s}{'' if s != 'march' else f' {m:g}'}")
        ax.set_xlabel("period (s)")
    axes[0].set_ylabel("+p right label / -p wrong label")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
