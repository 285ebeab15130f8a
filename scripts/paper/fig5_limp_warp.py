"""Fig. 5: recovering the footnote-3 time warp between "walk" and "limp", and the space-time trade-off.

walker_pattern("limp") is walker_pattern("walk") re-timed by the footnote-3 warp
(vision_motion.limp_warp), so the correspondence limp -> walk should explain it
by temporal shifts alone: pattern(t) = walk(t + tau(t)), i.e. the recovered map
t + tau(t) (steps of the 21-step grid) should equal 20 * limp_warp(t / 20).
Target: max error <= 0.25 steps at a small lambda. The lambda sweep shows the
trade-off: as lambda grows, temporal shifts give way to spatial shifts.

    .venv/bin/python scripts/paper/fig5_limp_warp.py [--quick] [--out reports/fig5_limp_warp]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vision_motion import correspond, limp_warp, walker_pattern
from vision_motion.containers import N_STEPS, step_phases
from vision_motion.correspondence import DEFAULT_LAMBDA, DEFAULT_UPSAMPLE
from vision_motion.evaluation import pyplot, report_parser, save_figure, write_report_json

SMALL_LAMBDA = 1e-4
"""The small lambda of the figure (hip-head units^2 per step^2)."""


def true_time_map() -> np.ndarray:
    """20 * limp_warp(t / 20) on the grid, in steps."""
    return limp_warp(step_phases()) * (N_STEPS - 1)


def recovered(walk, limp, lam: float, upsample: int) -> dict:
    c = correspond(walk, limp, lam=lam, upsample=upsample)
    s = np.arange(N_STEPS) + c.tau
    err = s - true_time_map()
    return {
        "lam": lam,
        "upsample": upsample,
        "time_map": s.tolist(),
        "max_abs_error_steps": float(np.abs(err).max()),
        "mean_abs_tau_steps": float(np.abs(c.tau).mean()),
        "mean_abs_xi_hh": float(np.linalg.norm(c.xi, axis=-1).mean()),
        "cost": c.cost,
    }


def main() -> int:
    args = report_parser(__doc__, "fig5_limp_warp", "fewer lambda values").parse_args()
    out = Path(args.out)

    walk, limp = walker_pattern("walk"), walker_pattern("limp")
    lams = np.logspace(-5, 1, 7 if args.quick else 25)
    sweep = {u: [recovered(walk, limp, float(lam), u) for lam in lams] for u in (1, DEFAULT_UPSAMPLE)}
    main_fits = {u: recovered(walk, limp, SMALL_LAMBDA, u) for u in (1, DEFAULT_UPSAMPLE)}
    default_fit = recovered(walk, limp, DEFAULT_LAMBDA, DEFAULT_UPSAMPLE)

    print(f"Fig. 5: walk -> limp, recovered t + tau(t) vs 20 * limp_warp(t / 20) (max |error| in steps; target <= 0.25 at a small lambda)")
    print(f"{'lambda':>10} {'upsample':>8} {'max err':>8} {'mean|tau|':>10} {'mean|xi|':>9}")
    for u, rows in sweep.items():
        for r in rows:
            print(f"{r['lam']:10.2e} {u:8d} {r['max_abs_error_steps']:8.3f} {r['mean_abs_tau_steps']:10.3f} {r['mean_abs_xi_hh']:9.4f}")
    for u, r in main_fits.items():
        verdict = "PASS" if r["max_abs_error_steps"] <= 0.25 else "FAIL"
        print(f"small lambda {SMALL_LAMBDA:g}, upsample {u}: max error {r['max_abs_error_steps']:.3f} steps  [{verdict}]")
    print(f"default lambda {DEFAULT_LAMBDA:g}, upsample {DEFAULT_UPSAMPLE}: max error {default_fit['max_abs_error_steps']:.3f} steps, "
          f"mean |tau| {default_fit['mean_abs_tau_steps']:.2f} of the true {np.abs(true_time_map() - np.arange(N_STEPS)).mean():.2f}")

    result = {
        "figure": "fig5_limp_warp",
        "true_time_map": true_time_map().tolist(),
        "small_lambda": SMALL_LAMBDA,
        "small_lambda_fits": {str(u): r for u, r in main_fits.items()},
        "default_fit": default_fit,
        "sweep": {str(u): rows for u, rows in sweep.items()},
        "target_max_error_steps": 0.25,
    }
    write_report_json(out, "fig5_limp_warp", result)
    plot(out / "fig5_limp_warp.png", result, lams)
    print(f"wrote {out / 'fig5_limp_warp.png'} and {out / 'fig5_limp_warp.json'}")
    return 0


def plot(path: Path, result: dict, lams: np.ndarray) -> None:
    plt = pyplot()
    t = np.arange(N_STEPS)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    a.plot(t, result["true_time_map"], "k--", lw=2, label="true warp 20 limp_warp(t/20)")
    for u, r in result["small_lambda_fits"].items():
        a.plot(t, r["time_map"], "o-" if u != "1" else "s:", ms=4, label=f"recovered t+tau, lam={r['lam']:g}, upsample={u}")
    d = result["default_fit"]
    a.plot(t, d["time_map"], "^-", ms=3, alpha=0.7, label=f"recovered, default lam={d['lam']:g}")
    a.plot(t, t, color="0.7", lw=1, label="identity")
    a.set_xlabel("t (steps of the 21-step cycle)")
    a.set_ylabel("t' = t + tau(t) (steps)")
    a.set_title("walk vs limp: time-warp recovery (Fig. 5)")
    a.legend(fontsize=7)
    for u, rows in result["sweep"].items():
        lam = [r["lam"] for r in rows]
        b.semilogx(lam, [r["mean_abs_tau_steps"] for r in rows], "o-", label=f"mean |tau| (steps), upsample={u}")
        b.semilogx(lam, [10 * r["mean_abs_xi_hh"] for r in rows], "s--", label=f"10 x mean |xi| (hip-head), upsample={u}")
        b.semilogx(lam, [r["max_abs_error_steps"] for r in rows], ":", label=f"max warp error (steps), upsample={u}")
    b.axhline(0.25, color="r", lw=0.8, ls=":")
    b.set_xlabel("lambda ((hip-head units / step)^2)")
    b.set_title("trade-off between temporal and spatial shifts")
    b.legend(fontsize=7)
    save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
