"""Fig. 11: camera azimuth and elevation of 108 simulated walking patterns from RBF networks.

Prototypes as in Fig. 8 (15 = walk, run, limp x 5 views). The walking network
is trained on a 5 x 5 grid of known views (+-25 deg) of the canonical walker;
its inputs are the least-squares weights (eq. 8, sum 1) over the walking
prototypes; the networks of all styles are mixed with the thresholded D_k.
Test: seeded population members at random views within +-25 deg.
Target: RMS error <= 1 deg for each angle.

    .venv/bin/python scripts/paper/fig11_view_angles.py [--quick] [--out reports/fig11_view_angles]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vision_motion.evaluation import paper_prototypes, paper_test_patterns, paper_view_grid, pyplot, report_parser, write_report_json


def main() -> None:
    args = report_parser(__doc__, "fig11_view_angles", "27 test patterns instead of 108", seed=11).parse_args()
    from vision_motion.model import MorphableModel

    protos = paper_prototypes()
    grid = paper_view_grid()
    model = MorphableModel().fit(protos + grid, prototypes=np.arange(len(protos)))
    tests = paper_test_patterns(27 if args.quick else 108, args.seed, styles=("walk",))
    true = np.array([[p.params["azimuth_deg"], p.params["elevation_deg"]] for p in tests])
    res = model.analyse_batch(tests)
    est = np.array([[r["azimuth_deg"], r["elevation_deg"]] for r in res], float)
    err = est - true
    rms = np.sqrt(np.mean(err**2, axis=0))
    labels_ok = sum(r["label"] == "walk" for r in res)
    doc = {"n_test": len(tests), "rms_deg": {"azimuth": float(rms[0]), "elevation": float(rms[1])},
           "max_abs_deg": {"azimuth": float(np.abs(err[:, 0]).max()), "elevation": float(np.abs(err[:, 1]).max())},
           "classified_walk": int(labels_ok), "target": "RMS <= 1 deg each", "passed": bool((rms <= 1.0).all()),
           "true": true.tolist(), "estimated": est.tolist(), "n_training_views": len(grid), "hyper_parameters": model.hyper_}
    out = Path(args.out)
    write_report_json(out, "fig11_view_angles", doc)

    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    order = np.argsort(true[:, 0])
    for ax, j, name in ((axes[0], 0, "azimuth (side) phi"), (axes[1], 1, "elevation (up/down) theta")):
        ax.plot(true[order, j], "k-", lw=1.5, label="true")
        ax.plot(est[order, j], "-", color="0.6", lw=1.5, label="estimated")
        ax.set_ylabel(f"{name} [deg]")
        ax.set_title(f"RMS error {rms[j]:.2f} deg", fontsize=9)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("test pattern (sorted by true azimuth)")
    fig.savefig(out / "fig11_view_angles.png", dpi=120, bbox_inches="tight")

    print(f"Fig. 11: {len(tests)} walking patterns, networks trained on a {len(grid)}-view grid")
    print(f"{'angle':10s} {'RMS deg':>8s} {'max deg':>8s}")
    print(f"{'azimuth':10s} {rms[0]:8.2f} {doc['max_abs_deg']['azimuth']:8.2f}")
    print(f"{'elevation':10s} {rms[1]:8.2f} {doc['max_abs_deg']['elevation']:8.2f}")
    print(f"classified as walk: {labels_ok}/{len(tests)}; target RMS <= 1 deg: {'PASS' if doc['passed'] else 'FAIL'}   -> {out}")


if __name__ == "__main__":
    main()
