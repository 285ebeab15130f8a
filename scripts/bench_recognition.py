"""Speed of recognition: one pattern through correspondence + MSRM + D_k + RBF networks.

Models of 15 (paper set: walk, run, limp x 5 views), 60 and 240 prototypes
(3 styles x 5, 20, 80 views on a grid within +-25 deg); per-pattern time of
each stage (median over test patterns, one pattern at a time) and of the whole
chain (MorphableModel.analyse). Target: <= 5 ms per pattern with 15 prototypes.
Also the built-in model's accuracy on new population members (the numbers
quoted in vision_motion.model).

    .venv/bin/python scripts/bench_recognition.py [--quick] [--out reports/bench_recognition]
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from vision_motion.evaluation import PAPER_STYLES, PAPER_VIEWS, paper_test_patterns, paper_view_grid, pyplot, report_parser, write_report_json


def views(n: int):
    if n == 5:
        return list(PAPER_VIEWS)
    rows = {20: (5, 4), 80: (10, 8)}[n]
    return [(float(a), float(e)) for a in np.linspace(-25, 25, rows[0]) for e in np.linspace(-25, 25, rows[1])]


def build(n_views: int):
    from vision_motion.model import MorphableModel
    from vision_motion.walker import walker_pattern

    pats = [walker_pattern(s, azimuth=a, elevation=e).replace(params={"azimuth_deg": a, "elevation_deg": e})
            for s in PAPER_STYLES for a, e in views(n_views)]
    grid = paper_view_grid(PAPER_STYLES)
    t0 = time.perf_counter()
    model = MorphableModel().fit(pats + grid, prototypes=np.arange(len(pats)))
    return model, time.perf_counter() - t0


def stage_times(model, tests, repeat: int):
    from vision_motion.correspondence import correspond
    from vision_motion.model import field_rows
    from vision_motion.recognition import discrimination

    hp = model.hyper_
    t = {"correspondence": [], "msrm": [], "discrimination": [], "rbf": [], "total (analyse)": []}
    for _ in range(repeat):
        for p in tests:
            t0 = time.perf_counter()
            c = correspond(model.reference, p, hp["lam"], upsample=hp["upsample"])
            t1 = time.perf_counter()
            w = model.solver_.solve(c.tau, c.xi)
            t2 = time.perf_counter()
            D, classes = discrimination(w, model.proto_weights_, model.labels_, hp["sigma"], model.classes_)
            t3 = time.perf_counter()
            model.estimate_from_features(field_rows(c.tau, c.xi, hp["lambda_a"])[0], dict(zip(classes, D)))
            t4 = time.perf_counter()
            model.analyse_batch([p])  # analyse(p) without its one-result cache
            t5 = time.perf_counter()
            for k, dt in zip(t, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
                t[k].append(dt)
    return {k: float(np.median(v)) for k, v in t.items()}


def default_accuracy(n: int, seed: int):
    from vision_motion.model import default_model
    from vision_motion.walker import STYLES as ALL, walker_pattern

    model = default_model()
    rng = np.random.default_rng(seed)
    out = {}
    for s in ALL:
        pats, truth = [], []
        for _ in range(n):
            d, e = rng.uniform(-45, 45), rng.uniform(-25, 25)
            m = float(rng.uniform(0.5, 1.0)) if s == "march" else 0.0
            pats.append(walker_pattern(s, azimuth=d, elevation=e, march_degree=m, random_state=int(rng.integers(10**6))))
            truth.append((d, e, m))
        res = model.analyse_batch(pats)
        tr = np.array(truth)
        dd = np.array([r["direction_deg"] for r in res]) - tr[:, 0]
        de = np.array([r["elevation_deg"] for r in res]) - tr[:, 1]
        row = {"correct": int(sum(r["label"] == s for r in res)), "n": n,
               "direction_rms": float(np.sqrt(np.mean(dd**2))), "direction_max": float(np.abs(dd).max()),
               "elevation_rms": float(np.sqrt(np.mean(de**2))), "elevation_max": float(np.abs(de).max())}
        if s == "march":
            dm = np.array([r["march_degree"] for r in res]) - tr[:, 2]
            row["march_rms"] = float(np.sqrt(np.mean(dm**2)))
        out[s] = row
    return out


def main() -> None:
    args = report_parser(__doc__, "bench_recognition", "15 and 60 prototypes only, fewer repeats").parse_args()
    tests = paper_test_patterns(3 if args.quick else 10, 77)
    rows = {}
    for nv in ((5, 20) if args.quick else (5, 20, 80)):
        model, t_build = build(nv)
        model.analyse(tests[0])  # compile the cvxpy problem once
        times = stage_times(model, tests, 1 if args.quick or nv == 80 else 3)
        t0 = time.perf_counter()
        model.analyse_batch(tests)
        batch = (time.perf_counter() - t0) / len(tests)
        rows[len(model.names_)] = {"build_s": t_build, **{f"{k}_ms": 1e3 * v for k, v in times.items()}, "batch_ms_per_pattern": 1e3 * batch}
    acc = default_accuracy(10 if args.quick else 30, 5)
    doc = {"per_pattern": rows, "target": "<= 5 ms per pattern with 15 prototypes",
           "passed": bool(rows[15]["total (analyse)_ms"] <= 5.0), "default_model_accuracy": acc}
    out = Path(args.out)
    write_report_json(out, "bench_recognition", doc)

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    P = sorted(rows)
    for k in ("correspondence", "msrm", "discrimination", "rbf", "total (analyse)"):
        ax.plot(P, [rows[p][f"{k}_ms"] for p in P], "o-", label=k)
    ax.axhline(5.0, color="grey", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("prototypes")
    ax.set_ylabel("ms per pattern")
    ax.legend(fontsize=8)
    fig.savefig(out / "bench_recognition.png", dpi=120, bbox_inches="tight")

    cols = ("correspondence", "msrm", "discrimination", "rbf", "total (analyse)")
    print(f"{'prototypes':>10s} " + " ".join(f"{c[:14]:>14s}" for c in cols) + f" {'batch':>8s} {'build s':>8s}   (ms per pattern)")
    for p in P:
        r = rows[p]
        print(f"{p:10d} " + " ".join(f"{r[c + '_ms']:14.3f}" for c in cols) + f" {r['batch_ms_per_pattern']:8.2f} {r['build_s']:8.2f}")
    print(f"target <= 5 ms with 15 prototypes: {'PASS' if doc['passed'] else 'FAIL'}")
    print("built-in model on new population members (direction -45..45, elevation -25..25):")
    for s, r in acc.items():
        extra = f", march RMS {r['march_rms']:.3f}" if "march_rms" in r else ""
        print(f"  {s:6s} {r['correct']}/{r['n']} correct, direction RMS {r['direction_rms']:.2f} (max {r['direction_max']:.2f}) deg, "
              f"elevation RMS {r['elevation_rms']:.2f} (max {r['elevation_max']:.2f}) deg{extra}")
    print(f"-> {out}")


if __name__ == "__main__":
    main()
