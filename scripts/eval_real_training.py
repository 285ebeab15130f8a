"""How should real people train the built-in model? Leave-subject-out on the shippable subjects (CMU 07/09, biomechZoo).

Patterns of every shippable subject from ``scripts/make_real_training_set.py --all-subjects``: --tracked (rendered to
marker video, tracked and normalised through the product chain, ``--kind tracked``) and --projected (the joints
projected straight through the camera, ``--kind projected``). Only CMU and biomechZoo are read here, never an
evaluation-only source. Test patterns: the tracked ones of the held-out fold. For each fold (--folds, subjects), a
model is built from the synthetic recipe (``default_training_set(real=False)``) plus the candidates of the OTHER
folds' subjects, in each variant:

- ``synthetic``: no real pattern;
- ``projected``: the projected patterns as network examples (what the built-in model ships);
- ``tracked``: the tracked renders as network examples;
- ``projected+tracked``: both;
- ``projected+prototypes``: the projected patterns as examples and each subject's side view (0, 0) as a prototype;
- ``tracked-no-cmu07``: ``tracked`` without CMU subject 07 (whose clips could calibrate instead of train);
- ``shipped``: ``tracked`` of the built-in model's training subjects only (``model.REAL_TRAINING_SUBJECTS``).

Per variant and group (CMU walks, CMU run, biomechZoo walks, warped limps, all walks and runs): four-style accuracy,
walks read as march, heading RMS and the estimate-vs-truth slope. No calibration (it changes no label or estimate).
Table + JSON in --out.

Data credits: CMU Graphics Lab Motion Capture Database ("The data used in this project was obtained from
mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."); biomechZoo sample study (Apache-2.0;
Dixon et al., Comput. Methods Programs Biomed. 140, 2017).

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/eval_real_training.py --tracked T.npz --projected P.npz
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHIPPABLE = ("cmu", "biomechzoo")
VARIANTS = ("synthetic", "projected", "tracked", "projected+tracked", "projected+prototypes", "tracked-no-cmu07", "shipped")
GROUPS = {
    "cmu/walk": lambda r: r["source"] == "cmu" and r["truth"] == "walk",
    "cmu/run": lambda r: r["truth"] == "run",
    "biomechzoo/walk": lambda r: r["source"] == "biomechzoo" and r["truth"] == "walk",
    "all walk+run": lambda r: r["truth"] != "limp",
}


def extra_of(variant: str, projected: list, tracked: list) -> tuple[list, list]:
    """The real patterns a variant adds and which of them are prototypes."""
    if variant == "synthetic":
        return [], []
    if variant == "projected":
        return projected, [False] * len(projected)
    if variant == "tracked":
        return tracked, [False] * len(tracked)
    if variant == "shipped":
        from vision_motion.model import REAL_TRAINING_SUBJECTS

        keep = [p for p in tracked if p.meta["subject"] in REAL_TRAINING_SUBJECTS]
        return keep, [False] * len(keep)
    if variant == "tracked-no-cmu07":
        keep = [p for p in tracked if p.meta["subject"] != "cmu07"]
        return keep, [False] * len(keep)
    if variant == "projected+tracked":
        return projected + tracked, [False] * (len(projected) + len(tracked))
    if variant == "projected+prototypes":
        seen, protos = set(), []
        for p in projected:
            if p.params["direction_deg"] == 0 and p.params["elevation_deg"] == 0 and p.meta["subject"] not in seen:
                seen.add(p.meta["subject"])
                protos.append(p)
        return projected + protos, [False] * len(projected) + [True] * len(protos)
    raise ValueError(variant)


def names_of(pats: list, proto: list) -> list[str]:
    """Distinct prototype names (the real ones by their tag)."""
    out = []
    for p, q in zip(pats, proto):
        if q:
            tag = p.meta.get("tag")
            out.append(f"real_{tag}" if tag else f"{p.label}_az{p.params['direction_deg']:+.0f}_el{p.params['elevation_deg']:.0f}"
                       + (f"_m{p.params['march_degree']:.2f}" if "march_degree" in p.params else ""))
    return out


def summary(rows: list[dict]) -> dict:
    if not rows:
        return {"n": 0}
    walks = [r for r in rows if r["truth"] == "walk"]
    err = np.array([r["direction"] - r["direction_true"] for r in rows if r["direction"] is not None])
    t = np.array([r["direction_true"] for r in rows if r["direction"] is not None])
    return {"n": len(rows), "accuracy": float(np.mean([r["label"] == r["truth"] for r in rows])),
            "walk_as_march": float(np.mean([r["label"] == "march" for r in walks])) if walks else None,
            "heading_rms_deg": float(np.sqrt(np.mean(err ** 2))) if len(err) else None,
            "slope": float(np.polyfit(t, t + err, 1)[0]) if len(set(t)) > 1 else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tracked", type=Path, default=Path("/tmp/real_training/tracked_all.npz"))
    ap.add_argument("--projected", type=Path, default=Path("/tmp/real_training/projected_all.npz"))
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "eval_real_training")
    ap.add_argument("--folds", default="cmu07|cmu09|HC002D,HC021A,HC030A,HC031A|HC032A,HC034A,HC036A,HC038A|HC039A,HC042A,HC044A,HC050A")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    a = ap.parse_args(argv)
    missing = [str(p) for p in (a.tracked, a.projected) if not p.is_file()]
    if missing:
        print(f"error: not found: {', '.join(missing)} (write them with scripts/make_real_training_set.py --all-subjects "
              "--kind tracked / projected --out FILE)", file=sys.stderr)
        return 2
    from vision_motion import model as mm

    tracked_all = [p for p in mm.load_patterns(a.tracked) if p.meta.get("source") in SHIPPABLE]
    projected_all = [p for p in mm.load_patterns(a.projected) if p.meta.get("source") in SHIPPABLE]
    print(f"{len(tracked_all)} tracked and {len(projected_all)} projected patterns", flush=True)
    syn, syn_proto = mm.default_training_set(real=False)
    hyper = {"mirror_styles": mm.DEFAULT_MIRROR_STYLES}
    rows = []
    for variant in a.variants.split(","):
        for fold in a.folds.split("|"):
            out = set(fold.split(","))
            test = [p for p in tracked_all if p.meta["subject"] in out]
            if not test:
                continue
            proj = [p for p in projected_all if p.meta["subject"] not in out]
            trk = [p for p in tracked_all if p.meta["subject"] not in out]
            extra, ep = extra_of(variant, proj, trk)
            pats, proto = list(syn) + extra, list(syn_proto) + ep
            m = mm.MorphableModel(**hyper).fit(pats, prototypes=np.array(proto), groups=mm.training_groups(pats),
                                              names=names_of(pats, proto) if any(ep) else None)
            for p, r in zip(test, m.analyse_batch(test)):
                rows.append({"variant": variant, "fold": fold, "subject": p.meta["subject"], "source": p.meta["source"],
                             "tag": p.meta.get("tag"), "truth": p.label, "label": r.label, "direction": r["direction_deg"],
                             "direction_true": p.params["direction_deg"]})
            print(f"{variant:22s} without {fold}: {len(extra)} real patterns, tested on {len(test)}", flush=True)
    table = {v: {g: summary([r for r in rows if r["variant"] == v and f(r)]) for g, f in GROUPS.items()} for v in a.variants.split(",")}
    print(f"\n{'variant':22s} {'group':16s} {'n':>4s} {'acc%':>6s} {'walk->march%':>12s} {'headRMS':>7s} {'slope':>5s}")
    for v, gs in table.items():
        for g, s in gs.items():
            if not s["n"]:
                continue
            f = lambda x, k: "-" if x is None else format(x, k)  # noqa: E731
            print(f"{v:22s} {g:16s} {s['n']:4d} {f(None if s['accuracy'] is None else 100 * s['accuracy'], '.1f'):>6s} "
                  f"{f(None if s['walk_as_march'] is None else 100 * s['walk_as_march'], '.1f'):>12s} "
                  f"{f(s['heading_rms_deg'], '.2f'):>7s} {f(s['slope'], '.2f'):>5s}")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "eval_real_training.json").write_text(json.dumps({"table": table, "rows": rows, "folds": a.folds}, indent=1))
    print("wrote", a.out / "eval_real_training.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
