"""Fig. 13: an abstract parameter, the degree of marching, from an RBF network on the weights.

As in the paper: the network is trained with walking (m = 0), medium marching
(m = 0.5) and the goose-step (m = 1) -- here canonical walker plus seeded
population members for each -- and tested on 20 new population members over
five degrees (0, 0.25, 0.5, 0.75, 1), the intermediate ones never seen in
training. Prototypes: the three degrees ("march" class) plus run and limp so
that the model has more than one class. Side view (azimuth 0).
Targets: Spearman rank correlation >= 0.95 and RMS error <= 0.1.

    .venv/bin/python scripts/paper/fig13_march_degree.py [--out reports/fig13_march_degree]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vision_motion.evaluation import pyplot, report_parser, write_report_json

TRAIN_DEGREES = (0.0, 0.5, 1.0)
TEST_DEGREES = (0.0, 0.25, 0.5, 0.75, 1.0)


def main() -> None:
    ap = report_parser(__doc__, "fig13_march_degree", "same as the full run (it takes about a second)", seed=13)
    ap.add_argument("--train-members", type=int, default=4, help="population members per training degree (plus the canonical walker)")
    args = ap.parse_args()
    from scipy.stats import spearmanr

    from vision_motion.model import MorphableModel
    from vision_motion.walker import walker_pattern

    def march(m, rs):
        return walker_pattern("march", march_degree=m, random_state=rs).replace(params={"march_degree": m})

    protos = [march(m, None) for m in TRAIN_DEGREES] + [walker_pattern(s) for s in ("run", "limp")]
    train = [march(m, args.seed * 100 + k + 10 * i) for i, m in enumerate(TRAIN_DEGREES) for k in range(args.train_members)]
    model = MorphableModel().fit(protos + train, prototypes=np.arange(len(protos)))
    tests = [march(m, args.seed * 1000 + 10 * i + k) for i, m in enumerate(TEST_DEGREES) for k in range(4)]
    true = np.array([p.params["march_degree"] for p in tests])
    res = model.analyse_batch(tests)
    est = np.array([np.nan if r["march_degree"] is None else r["march_degree"] for r in res])
    rms = float(np.sqrt(np.nanmean((est - true) ** 2)))
    rho = float(spearmanr(true, est, nan_policy="omit").statistic)
    by_degree = {f"{m:g}": {"mean": float(np.nanmean(est[true == m])), "std": float(np.nanstd(est[true == m]))} for m in TEST_DEGREES}
    doc = {"n_test": len(tests), "spearman": rho, "rms": rms, "by_degree": by_degree,
           "labels": [r["label"] for r in res], "true": true.tolist(), "estimated": est.tolist(),
           "targets": {"spearman": ">= 0.95", "rms": "<= 0.1"}, "passed": bool(rho >= 0.95 and rms <= 0.1),
           "hyper_parameters": model.hyper_}
    out = Path(args.out)
    write_report_json(out, "fig13_march_degree", doc)

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(np.arange(len(tests)), est, "o", color="0.4", label="estimated")
    ax.plot(np.arange(len(tests)), true, "k_", ms=14, label="executed degree")
    for name, m in (("W", 0.0), ("MM", 0.5), ("SM", 1.0)):
        ax.annotate(name, (float(np.flatnonzero(true == m).mean()), m + 0.08), ha="center")
    ax.set_xlabel("test pattern (ordered by the executed degree of marching)")
    ax.set_ylabel("estimated degree of marching")
    ax.set_title(f"Spearman {rho:.3f}, RMS {rms:.3f} (trained on m = 0, 0.5, 1)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(out / "fig13_march_degree.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 13: {len(tests)} test patterns over degrees {TEST_DEGREES}")
    print(f"{'degree':>6s} {'mean est':>8s} {'std':>6s}")
    for m, v in by_degree.items():
        print(f"{m:>6s} {v['mean']:8.3f} {v['std']:6.3f}")
    print(f"Spearman {rho:.3f} (>= 0.95), RMS {rms:.3f} (<= 0.1): {'PASS' if doc['passed'] else 'FAIL'}   -> {out}")


if __name__ == "__main__":
    main()
