"""Speed and accuracy of the MSRM weights (eq. 9): the exact solver against cvxpy, on the same problems in one run.

Models of 15 and 240 prototypes (scripts/bench_recognition.py: walk, run, limp x
5 or 80 views) and the built-in model; test patterns are seeded population
members (scripts/fig8_weights.py). Per pattern, one at a time: the time of
``MSRMSolver.solve_features`` with ``solver="exact"`` and with cvxpy + CLARABEL
at its default tolerances (median), and the largest weight difference of each
from a tight CLARABEL solve (tolerances 1e-12, a QP in the coordinates of
``sum(c) = 1``, written independently of MSRMSolver). Targets (issue #15):
<= 0.3 ms at 15 prototypes, <= 2 ms at 240, weights within 1e-6 of the tight solve.

    .venv/bin/python scripts/bench_weights.py [--quick] [--out reports/bench_weights]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

TARGET_MS = {15: 0.3, 240: 2.0}
TARGET_DW = 1e-6


def tight_reference(F: np.ndarray, f: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Eq. 9 (c >= 0, sum c = 1) by CLARABEL at tolerances 1e-12, in the coordinates z of c = 1/P + N z."""
    import cvxpy as cp
    from scipy.linalg import null_space

    P = F.shape[1]
    H = F.T @ F + 0.5 * (W + W.T)
    N, c0 = null_space(np.ones((1, P))), np.full(P, 1.0 / P)
    M = N.T @ H @ N
    q = N.T @ (F.T @ f - H @ c0)
    z = cp.Variable(P - 1)
    prob = cp.Problem(cp.Minimize(cp.quad_form(z, cp.psd_wrap(0.5 * (M + M.T))) - 2 * q @ z), [c0 + N @ z >= 0])
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10, max_iter=400)
    if prob.status != cp.OPTIMAL:
        raise RuntimeError(f"tight reference: status {prob.status}")
    return c0 + N @ z.value


def objective(F: np.ndarray, f: np.ndarray, W: np.ndarray, c: np.ndarray) -> float:
    return float(np.sum((F @ c - f) ** 2) + c @ W @ c)


def kkt_violation(F: np.ndarray, f: np.ndarray, W: np.ndarray, c: np.ndarray) -> float:
    """Largest violation of the KKT conditions of eq. 9, relative to max H_pp + max |F^T f|."""
    H = F.T @ F + 0.5 * (W + W.T)
    g = F.T @ f
    grad = H @ c - g
    free = c > 0
    mu = grad[free].mean()
    viol = max(np.abs(grad[free] - mu).max(), max(0.0, -(grad[~free] - mu).min(initial=0.0)), abs(c.sum() - 1.0),
               max(0.0, -c.min()))
    return float(viol / (np.abs(np.diag(H)).max() + np.abs(g).max()))


def problems(model, tests):
    """The model's prototype design F (D, P), its penalty W and the features (n, D) of the test patterns."""
    from vision_motion.correspondence import correspond
    from vision_motion.weights import field_features, prototype_matrix

    hp = model.hyper_
    F = prototype_matrix(model.proto_tau_, model.proto_xi_, hp["lambda_a"])
    feats = []
    for p in tests:
        c = correspond(model.reference, p, hp["lam"], upsample=hp["upsample"])
        feats.append(field_features(c.tau, c.xi, hp["lambda_a"]))
    return F, model.W_, np.array(feats)


def per_pattern_ms(solver, feats: np.ndarray, repeat: int) -> tuple[float, np.ndarray]:
    solver.solve_features(feats[0])  # compile / load once
    times, C = [], None
    for _ in range(repeat):
        rows = []
        for f in feats:
            t0 = time.perf_counter()
            rows.append(solver.solve_features(f))
            times.append(time.perf_counter() - t0)
        C = np.array(rows)
    return 1e3 * float(np.median(times)), C


def measure(name: str, model, tests, repeat: int) -> dict:
    from vision_motion.weights import MSRMSolver

    F, W, feats = problems(model, tests)
    exact_ms, Ce = per_pattern_ms(MSRMSolver.from_design(F, W), feats, repeat)
    cvx_ms, Cc = per_pattern_ms(MSRMSolver.from_design(F, W, solver="CLARABEL"), feats, 1)
    Ct = np.array([tight_reference(F, f, W) for f in feats])
    obj = lambda C: np.array([objective(F, f, W, c) for f, c in zip(feats, C)])  # noqa: E731
    oe, oc, ot = obj(Ce), obj(Cc), obj(Ct)
    return {"model": name, "prototypes": F.shape[1], "patterns": len(feats), "exact_ms": exact_ms, "cvxpy_ms": cvx_ms,
            "speed_up": cvx_ms / exact_ms, "exact_vs_tight": float(np.abs(Ce - Ct).max()),
            "cvxpy_vs_tight": float(np.abs(Cc - Ct).max()), "exact_vs_cvxpy": float(np.abs(Ce - Cc).max()),
            "exact_obj_minus_tight": float((oe - ot).max()), "cvxpy_obj_minus_tight": float((oc - ot).max()),
            "exact_kkt": max(kkt_violation(F, f, W, c) for f, c in zip(feats, Ce)),
            "mean_nonzero": float((Ce > 0).sum(1).mean())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="12 test patterns instead of 30, fewer repeats")
    ap.add_argument("--out", default="reports/bench_weights")
    args = ap.parse_args()
    from bench_recognition import build
    from fig8_weights import test_patterns

    from vision_motion.model import default_model

    tests = test_patterns(4 if args.quick else 10, 77)
    repeat = 3 if args.quick else 10
    rows = []
    for nv in (5, 80):
        model, _ = build(nv)
        rows.append(measure(f"bench {nv} views", model, tests, repeat))
    rows.append(measure("built-in", default_model(), tests, repeat))
    checks = {f"exact <= {TARGET_MS[r['prototypes']]} ms at {r['prototypes']}": r["exact_ms"] <= TARGET_MS[r["prototypes"]]
              for r in rows if r["prototypes"] in TARGET_MS}
    checks[f"exact within {TARGET_DW:g} of tight"] = all(r["exact_vs_tight"] <= TARGET_DW for r in rows)
    doc = {"rows": rows, "checks": checks, "passed": all(checks.values())}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_weights.json").write_text(json.dumps(doc, indent=2))

    print(f"{'model':>16s} {'P':>4s} {'exact ms':>9s} {'cvxpy ms':>9s} {'speed-up':>8s} {'|exact-tight|':>13s} "
          f"{'|cvxpy-tight|':>13s} {'obj exact-tight':>15s} {'obj cvxpy-tight':>15s} {'KKT exact':>9s} {'nnz':>5s}")
    for r in rows:
        print(f"{r['model']:>16s} {r['prototypes']:4d} {r['exact_ms']:9.3f} {r['cvxpy_ms']:9.3f} {r['speed_up']:8.0f} "
              f"{r['exact_vs_tight']:13.2e} {r['cvxpy_vs_tight']:13.2e} {r['exact_obj_minus_tight']:15.2e} "
              f"{r['cvxpy_obj_minus_tight']:15.2e} {r['exact_kkt']:9.1e} {r['mean_nonzero']:5.1f}")
    print("(per pattern, one at a time, median; weights: max abs difference over the test patterns)")
    for k, ok in checks.items():
        print(f"  {k}: {'PASS' if ok else 'FAIL'}")
    print(f"-> {out}")


if __name__ == "__main__":
    main()
