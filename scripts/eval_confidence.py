"""Is the confidence honest on real people? ECE, confident-wrong rate and interval coverage on held-out real renders.

Input: the patterns of ``scripts/make_calibration_set.py --all-out FILE`` (real motion rendered to marker video,
tracked and normalised through the product chain; sources and credits in ``scripts/_real_renders.py``).

- shippable sources (CMU 07/09, biomechZoo and their warped limps): leave-subject-out folds (--folds): each fold is
  analysed by ``model.builtin_model(exclude_subjects=fold)``, the built-in recipe without the fold's subjects (neither
  its real training examples nor its calibration patterns);
- evaluation-only sources (Bandai-Namco, UCalgary): analysed by the built-in model as shipped (calibrated on every
  shippable pattern, never on these);
- ``before``: the same patterns with the model as it was (``D_k`` of eq. 10 with the uncapped training-set cadence
  prior as the "probability", no intervals).

Per group: top-label accuracy, expected calibration error (10 bins), share of wrong answers given with probability
>= 0.9, coverage of the 90 % intervals of direction and elevation, warnings. JSON + PNG (reliability) + table in --out.

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/eval_confidence.py --patterns /tmp/confid_work/real_all.npz
"""
from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path

import numpy as np

SHIPPABLE = ("cmu", "biomechzoo")


def load(path: Path):
    from vision_motion.model import real_calibration_patterns

    return real_calibration_patterns(path)


def before_model(model):
    from vision_motion import model as mm

    pats, _ = mm.default_training_set()
    m = copy.deepcopy(model).set_params(cadence_cap=None)
    m.cadence_ = mm.fit_cadence([p.label for p in pats], np.array([p.period_s for p in pats]), m.classes_, m.cadence_sd_floor)
    m.calibration_ = None
    return m


def rows_of(pats, results, variant: str) -> list[dict]:
    out = []
    for p, r in zip(pats, results):
        top = max(r.scores, key=r.scores.get)
        prob = r.probability if r.probability is not None else r.scores[top]
        row = {"variant": variant, "source": p.meta["source"], "subject": p.meta["subject"], "tag": p.meta["tag"], "truth": p.label,
               "label": r.label, "top": top, "probability": float(prob), "correct": top == p.label, "fit_quality": r.fit_quality,
               "warnings": list(r.warnings), "rebuilt": bool((p.meta.get("symmetry_check") or {}).get("rebuilt"))}
        for name in ("direction_deg", "elevation_deg"):
            iv = r[f"{name}_interval"]
            row[f"{name}_error"] = None if r[name] is None else float(r[name] - p.params[name])
            row[f"{name}_covered"] = None if iv is None else bool(iv[0] <= p.params[name] <= iv[1])
            row[f"{name}_halfwidth"] = None if iv is None else float((iv[1] - iv[0]) / 2)
        out.append(row)
    return out


def summary(rows: list[dict]) -> dict:
    from vision_motion.model import expected_calibration_error

    if not rows:
        return {"n": 0}
    p = np.array([r["probability"] for r in rows])
    y = np.array([r["correct"] for r in rows])
    out = {"n": len(rows), "accuracy": float(y.mean()), "mean_probability": float(p.mean()), "ece": expected_calibration_error(p, y),
           "wrong": int((~y).sum()), "wrong_p_ge_0.9": int(((~y) & (p >= 0.9)).sum()),
           "wrong_p_ge_0.9_share": float(((~y) & (p >= 0.9)).mean()), "warned": int(sum(bool(r["warnings"]) for r in rows)),
           "warned_wrong": int(sum(bool(r["warnings"]) and not r["correct"] for r in rows))}
    for name in ("direction_deg", "elevation_deg"):
        cov = [r[f"{name}_covered"] for r in rows if r[f"{name}_covered"] is not None]
        err = [r[f"{name}_error"] for r in rows if r[f"{name}_error"] is not None]
        hw = [r[f"{name}_halfwidth"] for r in rows if r[f"{name}_halfwidth"] is not None]
        out[name] = {"rms": float(np.sqrt(np.mean(np.square(err)))) if err else None, "coverage": float(np.mean(cov)) if cov else None,
                     "median_halfwidth": float(np.median(hw)) if hw else None}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--patterns", type=Path, default=Path("/tmp/confid_work/real_all.npz"))
    ap.add_argument("--out", type=Path, default=Path("reports/eval_confidence"))
    ap.add_argument("--folds", default="cmu07|cmu09|HC002D,HC021A,HC030A,HC031A|HC032A,HC034A,HC036A,HC038A|HC039A,HC042A,HC044A,HC050A")
    a = ap.parse_args(argv)
    from vision_motion import model as mm

    pats = load(a.patterns)
    ship = [p for p in pats if p.meta["source"] in SHIPPABLE]
    evalonly = [p for p in pats if p.meta["source"] not in SHIPPABLE]
    model = mm.default_model()
    rows = []
    rows += rows_of(evalonly, model.analyse_batch(evalonly), "after")
    old = before_model(model)
    rows += rows_of(pats, old.analyse_batch(pats), "before")
    for fold in a.folds.split("|"):
        subjects = set(fold.split(","))
        test = [p for p in ship if p.meta["subject"] in subjects]
        if not test:
            continue
        m = mm.builtin_model(exclude_subjects=subjects)
        rows += rows_of(test, m.analyse_batch(test), "after")
        n_cal = len(mm.default_calibration_set(exclude_subjects=subjects))
        print(f"fold {fold}: the built-in model without it (calibrated on {n_cal} patterns), tested on {len(test)}", flush=True)
    groups = {}
    for variant in ("before", "after"):
        for src in ("cmu", "biomechzoo", "bandai", "ucalgary"):
            for truth in ("walk", "run", "limp"):
                sel = [r for r in rows if r["variant"] == variant and r["source"] == src and r["truth"] == truth]
                if sel:
                    groups[f"{variant}/{src}/{truth}"] = summary(sel)
        groups[f"{variant}/shippable (LOSO)"] = summary([r for r in rows if r["variant"] == variant and r["source"] in SHIPPABLE])
        groups[f"{variant}/evaluation-only"] = summary([r for r in rows if r["variant"] == variant and r["source"] not in SHIPPABLE])
        groups[f"{variant}/all"] = summary([r for r in rows if r["variant"] == variant])
    print(f"\n{'group':34s} {'n':>4s} {'acc':>6s} {'meanP':>6s} {'ECE':>6s} {'wrong':>5s} {'w>=.9':>5s} {'warned':>6s} "
          f"{'dirRMS':>6s} {'dirCov':>6s} {'dirHW':>6s} {'elCov':>6s}")
    for name, s in groups.items():
        if not s["n"]:
            continue
        d, e = s["direction_deg"], s["elevation_deg"]
        f = lambda v, k=".3f": "-" if v is None else format(v, k)  # noqa: E731
        print(f"{name:34s} {s['n']:4d} {s['accuracy']:6.3f} {s['mean_probability']:6.3f} {s['ece']:6.3f} {s['wrong']:5d} "
              f"{s['wrong_p_ge_0.9']:5d} {s['warned']:6d} {f(d['rms'], '.2f'):>6s} {f(d['coverage'], '.2f'):>6s} "
              f"{f(d['median_halfwidth'], '.1f'):>6s} {f(e['coverage'], '.2f'):>6s}")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "eval_confidence.json").write_text(json.dumps({"groups": groups, "rows": rows,
                                                           "calibration": model.calibration_, "cadence": model.cadence_}, indent=1))
    plot(rows, a.out / "eval_confidence.png")
    return 0


def plot(rows, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 4.2))
    edges = np.linspace(0, 1, 11)
    for variant, mk in (("before", "s--"), ("after", "o-")):
        rs = [r for r in rows if r["variant"] == variant]
        p = np.array([r["probability"] for r in rs])
        y = np.array([r["correct"] for r in rs], float)
        idx = np.minimum((p * 10).astype(int), 9)
        xs = [p[idx == b].mean() for b in range(10) if (idx == b).any()]
        ys = [y[idx == b].mean() for b in range(10) if (idx == b).any()]
        ax.plot(xs, ys, mk, label=variant)
    ax.plot(edges, edges, color="grey", lw=0.5)
    ax.set_xlabel("probability given")
    ax.set_ylabel("share right")
    ax.set_title("real renders: reliability")
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
