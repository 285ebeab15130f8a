"""Fig. 8: weights of 48 test patterns by least squares (eq. 8) and by MSRM (eq. 9), side by side.

15 prototypes (walk, run, limp x 5 camera views: frontal, +-25 deg to the side,
+-25 deg up/down), test patterns = seeded members of the walker population at
random views within +-25 deg. Reports the share of the absolute weight that
falls on prototypes of the true style (target: mean >= 0.9 for MSRM).

    .venv/bin/python scripts/paper/fig8_weights.py [--quick] [--out reports/fig8_weights]
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from vision_motion.evaluation import (
    PAPER_STYLES,
    PAPER_VIEWS,
    paper_model,
    paper_test_patterns,
    pyplot,
    report_parser,
    write_report_json,
)


def true_share(C: np.ndarray, proto_labels, labels) -> np.ndarray:
    A = np.abs(C)
    pl = np.asarray(proto_labels)
    return np.array([A[i, pl == lab].sum() / A[i].sum() for i, lab in enumerate(labels)])


def main() -> None:
    args = report_parser(__doc__, "fig8_weights", "12 test patterns instead of 48", seed=8).parse_args()
    n = 4 if args.quick else 16
    model = paper_model()
    tests = paper_test_patterns(n, args.seed)
    labels = [p.label for p in tests]
    t0 = time.perf_counter()
    C_ls = model.weights(tests, method="ls")
    t_ls = time.perf_counter() - t0
    t0 = time.perf_counter()
    C_ms = model.weights(tests, method="msrm")
    t_ms = time.perf_counter() - t0
    s_ls, s_ms = true_share(C_ls, model.labels_, labels), true_share(C_ms, model.labels_, labels)
    nz = lambda C: float(np.mean((np.abs(C) > 1e-3 * np.abs(C).max(1, keepdims=True)).sum(1)))  # noqa: E731
    res = {
        "n_test": len(tests), "n_prototypes": len(model.names_), "prototypes": model.names_, "test_labels": labels,
        "share_true_style": {"ls": {"mean": float(s_ls.mean()), "min": float(s_ls.min())},
                             "msrm": {"mean": float(s_ms.mean()), "min": float(s_ms.min())}},
        "active_prototypes_mean": {"ls": nz(C_ls), "msrm": nz(C_ms)},
        "seconds_per_pattern": {"ls": t_ls / len(tests), "msrm": t_ms / len(tests)},
        "target": "msrm mean share >= 0.9", "passed": bool(s_ms.mean() >= 0.9),
        "weights_ls": C_ls.tolist(), "weights_msrm": C_ms.tolist(), "hyper_parameters": model.hyper_,
    }
    out = Path(args.out)
    write_report_json(out, "fig8_weights", res)

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, C, title in ((axes[0], C_ls, "least squares (eq. 8)"), (axes[1], C_ms, "MSRM (eq. 9)")):
        im = ax.imshow(np.abs(C).T, aspect="auto", cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
        ax.set_title(f"{title}: true-style share {true_share(C, model.labels_, labels).mean():.2f}")
        ax.set_xlabel("test pattern (W | R | L)")
        for k in range(1, len(PAPER_STYLES)):
            ax.axvline(k * n - 0.5, color="w", lw=1)
            ax.axhline(k * len(PAPER_VIEWS) - 0.5, color="w", lw=1)
    axes[0].set_yticks(range(len(model.names_)), model.names_, fontsize=7)
    axes[0].set_ylabel("prototype")
    fig.colorbar(im, ax=axes, label="|c_p|", shrink=0.8)
    fig.savefig(out / "fig8_weights.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 8: {len(tests)} test patterns x {len(model.names_)} prototypes")
    print(f"{'method':8s} {'share mean':>10s} {'share min':>9s} {'active':>7s} {'ms/pattern':>10s}")
    for k, s, C, t in (("LS", s_ls, C_ls, t_ls), ("MSRM", s_ms, C_ms, t_ms)):
        print(f"{k:8s} {s.mean():10.3f} {s.min():9.3f} {nz(C):7.1f} {1e3 * t / len(tests):10.2f}")
    print(f"target MSRM mean share >= 0.9: {'PASS' if res['passed'] else 'FAIL'}   -> {out}/fig8_weights.png, .json")


if __name__ == "__main__":
    main()
