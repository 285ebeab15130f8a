"""Table I: which linear combinations of prototypes look natural (the naturalness indicator).

15 prototypes as in the paper (walk, run, limp x 5 views: azimuth 0, +-25 and
elevation +-25 degrees), the centroid reference of all of them, and every pair
blended 50/50 with vision_motion.correspondence.synthesize. Each blend is scored
by vision_motion.correspondence.naturalness (the geometric mean of the worst
limb and the worst trunk length distortion, hip-head units) and flagged above
NATURALNESS_THRESHOLD. Paper (Table I): same style / different views "++",
different styles / same view "+", different styles / different views "-"
(e.g. limp 25 deg to the side with run 25 deg from above). The table also
splits the last cell by the angle between the two views.

    .venv/bin/python scripts/paper/table1_naturalness.py [--quick] [--out reports/table1_naturalness]
"""
from __future__ import annotations

import itertools
from collections import defaultdict
from pathlib import Path

import numpy as np

from vision_motion import walker_pattern
from vision_motion.correspondence import NATURALNESS_THRESHOLD, centroid_reference, naturalness, synthesize
from vision_motion.evaluation import pyplot, report_parser, save_figure, write_report_json

STYLES = ("walk", "run", "limp")
VIEWS = ((0.0, 0.0), (25.0, 0.0), (-25.0, 0.0), (0.0, 25.0), (0.0, -25.0))


def cell(a: tuple, b: tuple) -> str:
    if a[0] == b[0]:
        return "same style / different view"
    if a[1:] == b[1:]:
        return "different style / same view"
    angle = float(np.hypot(a[1] - b[1], a[2] - b[2]))
    return f"different style / views {angle:.0f} deg apart"


def run_set(seed: int | None) -> list[dict]:
    protos = [(s, az, el) for s in STYLES for (az, el) in VIEWS]
    pats = np.stack([walker_pattern(s, azimuth=az, elevation=el, random_state=seed).points for s, az, el in protos])
    ref, batch = centroid_reference(pats)
    rows = []
    for i, j in itertools.combinations(range(len(protos)), 2):
        w = np.zeros(len(protos))
        w[i] = w[j] = 0.5
        n = naturalness(ref, batch, w)
        rows.append({"seed": seed, "a": list(protos[i]), "b": list(protos[j]), "cell": cell(protos[i], protos[j]),
                     "score": n.score, "limb": n.limb, "trunk": n.trunk, "natural": n.natural})
    return rows


def main() -> int:
    args = report_parser(__doc__, "table1_naturalness", "the canonical walker only (no population members)").parse_args()
    out = Path(args.out)

    seeds = [None] if args.quick else [None, 1, 2, 3]
    rows = [r for seed in seeds for r in run_set(seed)]
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        groups[r["cell"]].append(r)
    order = sorted(groups, key=lambda k: (not k.startswith("same"), "same view" not in k, float(k.split()[-3]) if "apart" in k else 0.0))
    paper = {"same style / different view": "++ natural", "different style / same view": "+ natural"}
    print(f"Table I: 50/50 blends of walk/run/limp x {len(VIEWS)} views (walkers: {['canonical' if s is None else f'seed {s}' for s in seeds]})")
    print(f"naturalness score = sqrt(limb x trunk length distortion), hip-head units; flagged above {NATURALNESS_THRESHOLD:g}")
    print(f"{'cell':>44} {'n':>4} {'natural':>8} {'score min':>9} {'mean':>6} {'max':>6}   paper")
    summary = {}
    for k in order:
        g = groups[k]
        sc = np.array([r["score"] for r in g])
        nat = sum(r["natural"] for r in g)
        expect = paper.get(k, "- unnatural")
        summary[k] = {"n": len(g), "natural": nat, "score_min": float(sc.min()), "score_mean": float(sc.mean()), "score_max": float(sc.max()),
                      "paper": expect}
        print(f"{k:>44} {len(g):4d} {nat:4d}/{len(g):<3d} {sc.min():9.4f} {sc.mean():6.4f} {sc.max():6.4f}   {expect}")

    payload = {"table": "table1_naturalness", "threshold": NATURALNESS_THRESHOLD, "views": VIEWS, "styles": STYLES,
               "summary": summary, "blends": rows}
    write_report_json(out, "table1_naturalness", payload, indent=1)
    plot(out / "table1_naturalness.png", groups, order)
    print(f"wrote {out / 'table1_naturalness.png'} and {out / 'table1_naturalness.json'}")
    return 0


def plot(path: Path, groups: dict, order: list[str]) -> None:
    plt = pyplot()
    from vision_motion.markers import SKELETON_SEGMENTS

    fig = plt.figure(figsize=(15, 5))
    ax = fig.add_subplot(1, 3, 1)
    for i, k in enumerate(order):
        sc = np.array([r["score"] for r in groups[k]])
        jitter = np.random.default_rng(i).uniform(-0.15, 0.15, sc.size)
        ax.plot(sc, i + jitter, "o", ms=3, alpha=0.6, color="C2" if ("same" in k) else "C3")
    ax.axvline(NATURALNESS_THRESHOLD, color="k", ls=":", label="threshold")
    ax.set_yticks(range(len(order)), [k.replace(" / ", "\n") for k in order], fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("naturalness score (hip-head units; larger = less natural)")
    ax.set_title("Table I: 50/50 blends")
    ax.legend(fontsize=7)

    # stick figures: a natural blend (walk + run, same view) and a flagged one (the paper's limp + run example)
    examples = ((("walk", 0.0, 0.0), ("run", 0.0, 0.0)), (("limp", 25.0, 0.0), ("run", 0.0, 25.0)))
    protos = [(s, az, el) for s in STYLES for (az, el) in VIEWS]
    pats = np.stack([walker_pattern(s, azimuth=az, elevation=el).points for s, az, el in protos])
    ref, batch = centroid_reference(pats)
    for k, (a, b) in enumerate(examples):
        w = np.zeros(len(protos))
        w[protos.index(a)] = w[protos.index(b)] = 0.5
        morph = synthesize(ref, batch, w).points
        n = naturalness(ref, batch, w)
        ax = fig.add_subplot(1, 3, 2 + k)
        for step in range(0, 11, 2):  # half a cycle, equally spaced (as in Fig. 6)
            x = morph[step] + np.array([0.9 * step / 2, 0.0])
            for i, j in SKELETON_SEGMENTS:
                ax.plot(x[[i, j], 0], x[[i, j], 1], "-", color=f"C{step // 2}", lw=1.5)
        ax.set_aspect("equal")
        ax.set_title(f"{a} + {b}\nscore {n.score:.3f} -> {'natural' if n.natural else 'FLAGGED'}", fontsize=8)
        ax.axis("off")
    save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
