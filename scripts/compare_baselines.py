"""What a user would pick instead, on the same train and test data: one table.

Train: walk, run, limp on a 5 x 5 grid of camera views within +-25 deg
(canonical walker, 75 patterns). The morphable model uses the 5-view cross of
each style as prototypes (15, the paper's set) and all 75 to train its
per-style view networks. Test: 108 seeded population members at random views
within +-25 deg (as Fig. 9 / 11), optionally with Gaussian noise on the points.

Methods: the morphable model (MSRM + D_k, RBF networks on per-style LS weights);
the same with least-squares weights for the classification (D_k on LS weights)
and one RBF network on LS weights over all prototypes for the angles; tslearn's
DTW 1-nearest-neighbour classifier / regressor on the 21-step multivariate
series; scikit-learn's SVC (RBF kernel, standardised) and KNN regressor (k=3)
on flattened patterns. Columns: accuracy, azimuth / elevation RMS (deg) and time
per test pattern (prediction only, after warm-up).

    .venv/bin/python scripts/compare_baselines.py [--quick] [--noise 0.0] [--out reports/compare_baselines]
"""
from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from vision_motion.evaluation import PAPER_STYLES, PAPER_VIEWS, paper_test_patterns, paper_view_grid, pyplot, report_parser, write_report_json


def train_set():
    pats = paper_view_grid(PAPER_STYLES)
    proto = np.array([(p.params["azimuth_deg"], p.params["elevation_deg"]) in PAPER_VIEWS for p in pats])
    return pats, proto


def rms(a, b):
    return float(np.sqrt(np.mean((np.asarray(a, float) - np.asarray(b, float)) ** 2)))


def timed(fn, n):
    t0 = time.perf_counter()
    out = fn()
    return out, (time.perf_counter() - t0) / n


def main() -> None:
    ap = report_parser(__doc__, "compare_baselines", "27 test patterns", seed=9)
    ap.add_argument("--noise", type=float, default=0.0, help="std of Gaussian noise added to the test points (hip-head units)")
    args = ap.parse_args()
    from sklearn.neighbors import KNeighborsRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from vision_motion.containers import N_STEPS
    from vision_motion.model import MorphableModel
    from vision_motion.recognition import RBFNetwork, decide, discrimination

    pats, proto = train_set()
    tests = paper_test_patterns(9 if args.quick else 36, args.seed)
    rng = np.random.default_rng(args.seed)
    if args.noise > 0:
        tests = [p.replace(points=p.points + rng.normal(0, args.noise, p.points.shape)) for p in tests]
    Xtr = np.array([p.points for p in pats])
    ytr = np.array([p.label for p in pats])
    Atr = np.array([[p.params["azimuth_deg"], p.params["elevation_deg"]] for p in pats])
    Xte = np.array([p.points for p in tests])
    yte = np.array([p.label for p in tests])
    Ate = np.array([[p.params["azimuth_deg"], p.params["elevation_deg"]] for p in tests])
    n = len(tests)
    rows = {}

    model = MorphableModel().fit(pats, prototypes=proto)
    model.analyse(tests[0])
    res, t = timed(lambda: [model.analyse(p) for p in tests], n)
    est = np.array([[r["azimuth_deg"], r["elevation_deg"]] for r in res], float)
    rows["morphable model (MSRM + D_k, RBF)"] = {"accuracy": float(np.mean([r["label"] for r in res] == yte)),
                                                  "azimuth_rms": rms(est[:, 0], Ate[:, 0]), "elevation_rms": rms(est[:, 1], Ate[:, 1]), "ms": 1e3 * t}

    def ls_pipeline():
        C = model.weights(tests, "ls")
        D, classes = discrimination(C, Cr_ls, model.labels_, model.hyper_["sigma"], model.classes_)
        return decide(D, classes), C

    Cr_ls = model.weights(model.prototype_points_, "ls")
    C_tr = model.weights(pats, "ls")
    nets = [RBFNetwork(smoothing=1e-3).fit(C_tr, Atr[:, j]) for j in range(2)]
    (lab_ls, C_te), t = timed(ls_pipeline, n)
    rows["LS weights (eq. 8) + D_k, one RBF"] = {"accuracy": float(np.mean(np.array(lab_ls) == yte)),
                                                 "azimuth_rms": rms(nets[0].predict(C_te), Ate[:, 0]),
                                                 "elevation_rms": rms(nets[1].predict(C_te), Ate[:, 1]), "ms": 1e3 * t}

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tslearn.neighbors import KNeighborsTimeSeriesClassifier, KNeighborsTimeSeriesRegressor

    series = lambda X: X.reshape(len(X), N_STEPS, -1)  # noqa: E731
    dtw_c = KNeighborsTimeSeriesClassifier(n_neighbors=1, metric="dtw").fit(series(Xtr), ytr)
    dtw_r = KNeighborsTimeSeriesRegressor(n_neighbors=1, metric="dtw").fit(series(Xtr), Atr)
    dtw_c.predict(series(Xte[:2]))
    dtw_r.predict(series(Xte[:2]))  # numba warm-up
    (lab, A), t = timed(lambda: (dtw_c.predict(series(Xte)), dtw_r.predict(series(Xte))), n)
    rows["tslearn DTW 1-NN"] = {"accuracy": float(np.mean(lab == yte)), "azimuth_rms": rms(A[:, 0], Ate[:, 0]),
                                "elevation_rms": rms(A[:, 1], Ate[:, 1]), "ms": 1e3 * t}

    flat = lambda X: X.reshape(len(X), -1)  # noqa: E731
    svc = make_pipeline(StandardScaler(), SVC()).fit(flat(Xtr), ytr)
    knn = KNeighborsRegressor(n_neighbors=3).fit(flat(Xtr), Atr)
    (lab, A), t = timed(lambda: (svc.predict(flat(Xte)), knn.predict(flat(Xte))), n)
    rows["sklearn SVC / KNN regressor (k=3)"] = {"accuracy": float(np.mean(lab == yte)), "azimuth_rms": rms(A[:, 0], Ate[:, 0]),
                                                 "elevation_rms": rms(A[:, 1], Ate[:, 1]), "ms": 1e3 * t}

    doc = {"n_train": len(pats), "n_prototypes": int(proto.sum()), "n_test": n, "noise": args.noise, "rows": rows}
    out = Path(args.out)
    suffix = "" if args.noise == 0 else f"_noise{args.noise:g}"
    write_report_json(out, f"compare_baselines{suffix}", doc)

    plt = pyplot()
    names = list(rows)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, key, title in zip(axes, ("accuracy", "azimuth_rms", "elevation_rms"), ("style accuracy", "azimuth RMS [deg]", "elevation RMS [deg]")):
        ax.barh(range(len(names)), [rows[k][key] for k in names], color=["C0"] + ["0.6"] * (len(names) - 1))
        ax.set_yticks(range(len(names)), names if ax is axes[0] else [""] * len(names), fontsize=8)
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"{n} test patterns (population members, random views, noise {args.noise:g})", fontsize=9)
    fig.savefig(out / f"compare_baselines{suffix}.png", dpi=120, bbox_inches="tight")

    print(f"train {len(pats)} patterns ({int(proto.sum())} prototypes for the morphable model), test {n}, noise {args.noise:g}")
    print(f"{'method':38s} {'accuracy':>8s} {'az RMS':>7s} {'el RMS':>7s} {'ms/pattern':>10s}")
    for k, r in rows.items():
        print(f"{k:38s} {r['accuracy']:8.3f} {r['azimuth_rms']:7.2f} {r['elevation_rms']:7.2f} {r['ms']:10.2f}")
    print(f"-> {out}")


if __name__ == "__main__":
    main()
