"""Fig. 9: discrimination functions D_k (eq. 10) for 108 simulated walk/run/limp test patterns.

Prototypes as in Fig. 8 (15 = 3 styles x 5 views); test patterns = seeded
population members at random views within +-25 deg. Target: every pattern
correctly classified at the threshold D_k > 0.5; reports the smallest D_k of the
true class, and the same count for least-squares weights and for other sigma.

    .venv/bin/python scripts/paper/fig9_classification.py [--quick] [--out reports/fig9_classification]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vision_motion.evaluation import PAPER_STYLES, paper_model, paper_test_patterns, pyplot, report_parser, write_report_json

SIGMAS = (0.05, 0.1, 0.2, 0.3, 0.5)


def score(model, C, Cr, labels, sigma):
    from vision_motion.recognition import decide, discrimination

    D, classes = discrimination(C, Cr, model.labels_, sigma, model.classes_)
    pred = decide(D, classes, 0.5)
    true_D = D[np.arange(len(labels)), [classes.index(s) for s in labels]]
    return D, classes, pred, true_D


def main() -> None:
    args = report_parser(__doc__, "fig9_classification", "27 test patterns instead of 108", seed=9).parse_args()
    n = 9 if args.quick else 36
    model = paper_model()
    tests = paper_test_patterns(n, args.seed)
    labels = [p.label for p in tests]
    res = model.analyse_batch(tests)
    pred = [r["label"] for r in res]
    D = np.array([[r["scores"][k] for k in model.classes_] for r in res])
    true_D = np.array([r["scores"][s] for r, s in zip(res, labels)])
    correct = int(sum(p == s for p, s in zip(pred, labels)))

    C_ms = model.weights(tests, "msrm")
    C_ls = model.weights(tests, "ls")
    Cr_ls = model.weights(model.prototype_points_, "ls")
    sweep = {}
    for sigma in SIGMAS:
        row = {}
        for name, C, Cr in (("msrm", C_ms, model.proto_weights_), ("ls", C_ls, Cr_ls)):
            _, _, p, tD = score(model, C, Cr, labels, sigma)
            row[name] = {"correct": int(sum(a == b for a, b in zip(p, labels))), "min_true_D": float(tD.min())}
        sweep[str(sigma)] = row
    doc = {"n_test": len(tests), "correct": correct, "all_correct": correct == len(tests),
           "min_true_class_D": float(true_D.min()), "sigma": model.hyper_["sigma"], "threshold": model.hyper_["threshold"],
           "classes": model.classes_, "labels": labels, "predicted": pred, "D": D.tolist(), "sigma_sweep": sweep,
           "hyper_parameters": model.hyper_}
    out = Path(args.out)
    write_report_json(out, "fig9_classification", doc)

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 3.8))
    for k, ls in zip(PAPER_STYLES, ("-", "--", "-.")):
        ax.plot(D[:, model.classes_.index(k)], ls, label=f"D_{k}", lw=1.5)
    ax.axhline(0.5, color="grey", lw=0.8, ls=":")
    for j in range(1, len(PAPER_STYLES)):
        ax.axvline(j * n - 0.5, color="k", lw=0.6)
    ax.set_xticks([n / 2 + j * n for j in range(len(PAPER_STYLES))], ["W", "R", "L"])
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("discrimination function")
    ax.set_title(f"{correct}/{len(tests)} correct at D_k > 0.5, smallest true-class D_k = {true_D.min():.3f} (sigma={model.hyper_['sigma']})")
    ax.legend(loc="center right", fontsize=8)
    fig.savefig(out / "fig9_classification.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 9: {correct}/{len(tests)} correct (threshold 0.5), smallest true-class D_k {true_D.min():.3f} "
          f"at sigma {model.hyper_['sigma']}")
    print(f"{'sigma':>6s} {'MSRM correct':>12s} {'MSRM min D':>10s} {'LS correct':>10s} {'LS min D':>8s}")
    for sigma, row in sweep.items():
        print(f"{sigma:>6s} {row['msrm']['correct']:>12d} {row['msrm']['min_true_D']:10.3f} {row['ls']['correct']:>10d} {row['ls']['min_true_D']:8.3f}")
    print(f"target all correct: {'PASS' if correct == len(tests) else 'FAIL'}   -> {out}/fig9_classification.png, .json")


if __name__ == "__main__":
    main()
