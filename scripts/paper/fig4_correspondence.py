"""Fig. 4 / section 5.2: how well a warped reference reproduces a prototype between the grid steps.

For a reference x1 and a prototype x2 (walker_pattern, 21 steps), the
correspondence gives tau and xi on the 21-step grid; warp_at evaluates
x1(t + tau(t)) + xi(t) on a 10x finer time grid, which is compared with the
generator's continuous truth (the walker's body_joints + parallel projection at
the fine phases, normalised exactly like walker_pattern). On the grid steps the
warp is exact by construction (xi is the residual of eq. 15), so the error
measures whether the 21-step fields describe the movement *between* the steps.

Error measures (in percent; e(t) = |approx(t) - truth(t)| pooled over the 12
points x 2 coordinates, d(t) = |truth(t) - mean posture|):
  RMS% = 100 sqrt(mean_t e^2) / sqrt(mean_t d^2)   (2-norm ratio)
  max% = 100 max_t e / max_t d                      (inf-norm ratio)
Paper: 1-3 %, > 5 % for the goose-step. Goal here: <= 1 % RMS and <= 3 % max.

Sets of pairs: "walk-ref" (the paper's Fig. 4 setting: walking warped into each
other style at the same view), "same-view" (every ordered pair of styles at the
same view), "centroid" (every prototype against the centroid reference of all,
the setting of the morphable model) and "cross-view" (pairs at different views).
Configurations: "paper" (the Appendix on the 21 samples: upsample=1, raw
shifts), "upsampled" (the continuous step on the DEFAULT_UPSAMPLE times denser
trigonometric reference, raw shifts), "default" (that plus the smooth time
map, tau_modes = DEFAULT_TAU_MODES), and two slower variants with the smooth
map: "dense-ref" (DP against the dense reference) and "dense" (DP with both
cycles dense). The first three run the product (correspond_batch); the two
variants are research code kept in this script (``variant_fields``).

    .venv/bin/python scripts/paper/fig4_correspondence.py [--quick] [--lam L] [--out reports/fig4_correspondence]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vision_motion import walker_pattern
from vision_motion.camera import parallel_project
from vision_motion.containers import N_STEPS, Correspondence, cycle_at, step_phases
from vision_motion.correspondence import DEFAULT_LAMBDA, DEFAULT_TAU_MODES, DEFAULT_UPSAMPLE, centroid_reference, correspond_batch, warp_at
from vision_motion.evaluation import pyplot, report_parser, save_figure, write_report_json
from vision_motion.markers import HEAD, HIP, MARKER_INDEX
from vision_motion.walker import body_joints, sample_params

STYLES = (("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.5), ("march", 1.0))
VIEWS = ((0.0, 0.0), (25.0, 0.0), (0.0, 25.0), (-25.0, -25.0))
FINE = 10
GOAL_RMS, GOAL_MAX = 1.0, 3.0


def style_name(style: str, m: float) -> str:
    return "goose" if (style == "march" and m == 1.0) else (f"march{m:g}" if style == "march" else style)


def truth(style: str, march: float, az: float, el: float, phases: np.ndarray) -> np.ndarray:
    """The generator's continuous pattern at ``phases``, normalised like walker_pattern."""
    params = sample_params(style, None)

    def project(ph: np.ndarray) -> np.ndarray:
        p = parallel_project(body_joints(style, ph, march_degree=march, params=params), azimuth=az, elevation=el)
        return p - p[:, HIP : HIP + 1]

    grid = project(step_phases())
    scale = float(np.linalg.norm(grid[:, HEAD] - grid[:, HIP], axis=-1).mean())
    return project(phases) / scale


def errors(approx: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    n = x.shape[0]
    e = np.linalg.norm((approx - x).reshape(n, -1), axis=1)
    d = np.linalg.norm((x - x.mean(0)).reshape(n, -1), axis=1)
    return 100 * float(np.sqrt((e**2).mean() / (d**2).mean())), 100 * float(e.max() / d.max())


CONFIGS = {
    "paper": (1, "local", 0),  # the Appendix on the 21 samples
    "upsampled": (DEFAULT_UPSAMPLE, "local", 0),  # continuous step on the denser reference, raw eq. 17 shifts
    "default": (DEFAULT_UPSAMPLE, "local", DEFAULT_TAU_MODES),  # ... plus the smooth time map
    "dense-ref": (DEFAULT_UPSAMPLE, "reference", DEFAULT_TAU_MODES),  # DP against the denser reference
    "dense": (DEFAULT_UPSAMPLE, "dense", DEFAULT_TAU_MODES),  # both cycles dense (slowest)
}


def fields(ref: np.ndarray, pats: np.ndarray, lam: float, config: str) -> list[Correspondence]:
    u, method, modes = CONFIGS[config]
    if method == "local":  # the product
        return list(correspond_batch(ref, pats, lam, upsample=u, tau_modes=modes))
    return [variant_fields(ref, p, lam, u, method, modes) for p in pats]


# ---------------------------------------------------------------- research variants (not in the package)


def dense_rows(x: np.ndarray, u: int) -> np.ndarray:
    """The closed cycle ``x (N_STEPS, D)`` at the ``(N_STEPS - 1) u + 1`` times ``j / u`` (trigonometric)."""
    n = N_STEPS - 1
    return cycle_at(x, np.arange(n * u + 1) / (n * u))


def dp(cost: np.ndarray, max_step: int) -> tuple[float, np.ndarray]:
    """Eq. 12-14 with advances 0 .. max_step through ``cost (M, R)``; ties prefer the diagonal, then by distance from it."""
    m_len, r_len = cost.shape
    order = sorted(range(max_step + 1), key=lambda k: (abs(2 * k - max_step), k))
    acc = np.full((m_len, r_len + max_step), np.inf)  # column r + max_step holds r; the left pad is r < 0
    acc[0, max_step] = cost[0, 0]
    for m in range(1, m_len):
        prev = acc[m - 1]
        acc[m, max_step:] = np.min([prev[max_step - k : max_step - k + r_len] for k in range(max_step + 1)], axis=0) + cost[m]
    path = np.empty(m_len, np.int64)
    path[-1] = r = r_len - 1
    for m in range(m_len - 1, 0, -1):
        r -= order[int(np.argmin([acc[m - 1, r + max_step - k] for k in order]))]
        path[m - 1] = r
    return float(acc[-1, -1]), path


def continuous_step(rows: np.ndarray, p: np.ndarray, center: np.ndarray, mpos: np.ndarray, lam: float) -> np.ndarray:
    """Eq. 15-17: the better optimal time (grid units) on the two intervals of ``rows`` around ``center[m]``, for ``p (M, D)``."""
    r_len = rows.shape[0]
    e = p - rows[center]
    best_s = best_err = None
    for side in (-1, 1):
        q = np.clip(center + side, 0, r_len - 1)  # past either end the interval degenerates to [j, j]
        lo = np.minimum(np.minimum(center, q), r_len - 2)
        dd = ((rows[lo + 1] - rows[lo]) ** 2).sum(-1)
        de = side * ((rows[q] - rows[center]) * e).sum(-1)
        den = lam + dd
        s = np.divide(center * dd + lam * mpos + de, den, out=center.astype(np.float64), where=den > 0)
        s = np.clip(s, np.minimum(center, q), np.maximum(center, q))
        v = s - center
        err = v * (v * dd - 2.0 * de) + lam * (s - mpos) ** 2  # minus the common |e|^2
        if best_s is None:
            best_s, best_err = s, err
        else:
            best_s = np.where(err < best_err, s, best_s)
    return best_s


def variant_fields(ref: np.ndarray, pat: np.ndarray, lam: float, u: int, method: str, modes: int) -> Correspondence:
    """"reference": the DP matches the 21 pattern rows to the dense reference (slope bound of eq. 13 at 1/u-step
    resolution), then eq. 17 on the dense intervals; "dense": DP and continuous step with both cycles dense."""
    x, y = ref.reshape(N_STEPS, -1), pat.reshape(N_STEPS, -1)
    rows = dense_rows(x, u)
    lam_g = lam / u**2
    grid_t = np.arange(rows.shape[0])
    if method == "reference":
        mpos = np.arange(N_STEPS) * float(u)
        cost = ((y[:, None, :] - rows[None]) ** 2).sum(-1) + lam_g * (grid_t[None, :] - mpos[:, None]) ** 2
        total, center = dp(cost, 2 * u)
        path = np.rint(center / u).astype(np.int64)
        s = continuous_step(rows, y, center, mpos, lam_g) / u
    else:
        y_g = dense_rows(y, u)
        cost = ((y_g[:, None, :] - rows[None]) ** 2).sum(-1) + lam_g * (grid_t[None, :] - grid_t[:, None]) ** 2
        total, path_g = dp(cost, 2)
        s_g = np.maximum.accumulate(continuous_step(rows, y_g, path_g, grid_t.astype(np.float64), lam_g))
        total, path, s = total / u, np.rint(path_g[::u] / u).astype(np.int64), s_g[::u] / u
    # eq. 6-7 and the smooth time map, as the product does
    m = np.arange(N_STEPS)
    s[0], s[-1] = 0.0, N_STEPS - 1.0
    s = np.maximum.accumulate(s)
    if modes:
        basis = np.sin(np.pi * np.outer(m, np.arange(1, modes + 1)) / (N_STEPS - 1))
        s = np.maximum.accumulate(np.clip(m + (s - m) @ (basis @ np.linalg.pinv(basis)), 0.0, N_STEPS - 1.0))
    tau = s - m
    tau[0] = tau[-1] = 0.0
    xi = pat - cycle_at(ref, s / (N_STEPS - 1))
    return Correspondence(tau=tau, xi=xi, cost=total, path=path, lam=lam)


def evaluate(protos: list[tuple], pats: dict, tr: dict, fine: np.ndarray, lam: float, config: str, quick: bool) -> list[dict]:
    u = CONFIGS[config][0]
    rows = []
    for a in protos:
        targets = [b for b in protos if b != a and (not quick or b[2:] == a[2:])]
        corrs = fields(pats[a], np.stack([pats[b] for b in targets]), lam, config)
        for b, c in zip(targets, corrs):
            rms, mx = errors(warp_at(pats[a], c, fine, upsample=u), tr[b])
            same = a[2:] == b[2:]
            sets = ["same-view" if same else "cross-view"]
            if same and a[0] == "walk" and a[1] == 0.0:
                sets.append("walk-ref")
            rows.append({"reference": list(a), "pattern": list(b), "sets": sets, "rms_pct": rms, "max_pct": mx,
                         "mean_abs_tau": float(np.abs(c.tau).mean())})
    # every prototype against the centroid reference of all prototypes
    ref, batch = centroid_reference(np.stack([pats[p] for p in protos]), lam, upsample=u, tau_modes=CONFIGS[config][2])
    if config == "dense":  # re-express against the same centroid with the dense DP
        corrs = fields(ref.points, np.stack([pats[p] for p in protos]), lam, config)
    else:
        corrs = list(batch)
    for p, c in zip(protos, corrs):
        rms, mx = errors(warp_at(ref, c, fine, upsample=u), tr[p])
        rows.append({"reference": ["centroid"], "pattern": list(p), "sets": ["centroid"], "rms_pct": rms, "max_pct": mx,
                     "mean_abs_tau": float(np.abs(c.tau).mean())})
    return rows


def summarise(rows: list[dict], name: str) -> dict:
    sel = [r for r in rows if name in r["sets"]]
    if not sel:
        return {}
    rms = np.array([r["rms_pct"] for r in sel])
    mx = np.array([r["max_pct"] for r in sel])
    worst = max(sel, key=lambda r: r["rms_pct"])
    return {"n": len(sel), "rms_mean": float(rms.mean()), "rms_max": float(rms.max()), "max_mean": float(mx.mean()),
            "max_max": float(mx.max()), "n_goal": int(np.sum((rms <= GOAL_RMS) & (mx <= GOAL_MAX))),
            "worst": f"{worst['reference']} -> {worst['pattern']}"}


def main() -> int:
    ap = report_parser(__doc__, "fig4_correspondence", "two views, same-view pairs only")
    ap.add_argument("--lam", type=float, default=DEFAULT_LAMBDA)
    args = ap.parse_args()
    out = Path(args.out)

    views = VIEWS[:2] if args.quick else VIEWS
    protos = [(s, m, az, el) for (az, el) in views for (s, m) in STYLES]
    fine = np.linspace(0.0, 1.0, FINE * (N_STEPS - 1) + 1)
    pats = {p: walker_pattern(p[0], march_degree=p[1], azimuth=p[2], elevation=p[3]).points for p in protos}
    tr = {p: truth(*p, fine) for p in protos}
    for p in protos:  # the truth helper reproduces walker_pattern on the grid
        assert np.allclose(truth(*p, step_phases()), pats[p], atol=1e-12)

    results = {c: evaluate(protos, pats, tr, fine, args.lam, c, args.quick) for c in CONFIGS}
    summary = {c: {s: summarise(rows, s) for s in ("walk-ref", "same-view", "centroid", "cross-view")} for c, rows in results.items()}

    print(f"Fig. 4 accuracy (lambda = {args.lam:g}; RMS% / max% of the pattern amplitude on a {FINE}x finer grid; goal <= {GOAL_RMS:g} / {GOAL_MAX:g})")
    print("walking warped into each style at the same view (the paper's Fig. 4 setting):")
    header = f"{'view':>12} {'pattern':>8} " + " ".join(f"{c:>15}" for c in CONFIGS)
    print(header)
    for (az, el) in views:
        for (s, m) in STYLES[1:]:
            cells = []
            for c in CONFIGS:
                r = next(r for r in results[c] if r["reference"] == ["walk", 0.0, az, el] and r["pattern"] == [s, m, az, el])
                cells.append(f"{r['rms_pct']:6.2f} / {r['max_pct']:6.2f}")
            print(f"{f'({az:g},{el:g})':>12} {style_name(s, m):>8} " + " ".join(f"{x:>15}" for x in cells))
    print("summary: set, config: n pairs, RMS% mean / max, max% mean / max, pairs meeting the goal, worst pair")
    for s in ("walk-ref", "same-view", "centroid", "cross-view"):
        for c in CONFIGS:
            d = summary[c][s]
            if d:
                print(f"  {s:>10} {c:>8}: n={d['n']:3d}  RMS {d['rms_mean']:5.2f} / {d['rms_max']:6.2f}  max {d['max_mean']:5.2f} / {d['max_max']:6.2f}"
                      f"  goal {d['n_goal']:3d}/{d['n']:<3d} worst {d['worst']}")

    example = fig4_example(pats, tr, fine, views[0], args.lam)
    payload = {"figure": "fig4_correspondence", "lam": args.lam, "upsample_default": DEFAULT_UPSAMPLE, "fine_factor": FINE,
               "goal": {"rms_pct": GOAL_RMS, "max_pct": GOAL_MAX}, "summary": summary, "pairs": results, "example": example}
    write_report_json(out, "fig4_correspondence", payload, indent=1)
    plot(out / "fig4_correspondence.png", payload, views)
    print(f"wrote {out / 'fig4_correspondence.png'} and {out / 'fig4_correspondence.json'}")
    return 0


def fig4_example(pats: dict, tr: dict, fine: np.ndarray, view: tuple, lam: float) -> dict:
    """Walking vs running for one coordinate (right ankle, x) and the re-warped walking trajectory."""
    a, b = ("walk", 0.0) + view, ("run", 0.0) + view
    k = MARKER_INDEX["right_ankle"]
    out = {"coordinate": "right_ankle x", "view": list(view), "phase": fine.tolist(),
           "walk": tr[a][:, k, 0].tolist(), "run": tr[b][:, k, 0].tolist()}
    for config, (u, _, _) in CONFIGS.items():
        c = fields(pats[a], pats[b][None], lam, config)[0]
        out[f"warped_walk_{config}"] = warp_at(pats[a], c, fine, upsample=u)[:, k, 0].tolist()
        out[f"time_map_{config}"] = (np.arange(N_STEPS) + c.tau).tolist()
    return out


def plot(path: Path, payload: dict, views: tuple) -> None:
    plt = pyplot()
    ex = payload["example"]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    a = axes[0]
    ph = np.array(ex["phase"])
    a.plot(ph, ex["walk"], "-.", color="0.4", label="walking")
    a.plot(ph, ex["run"], "-", color="k", label="running")
    a.plot(ph, ex["warped_walk_default"], "--", color="C3", label="walking re-warped (default)")
    a.plot(ph, ex["warped_walk_paper"], ":", color="C0", label="walking re-warped (paper: upsample 1, raw shifts)")
    a.set_xlabel("phase (cycles)")
    a.set_ylabel(f"{ex['coordinate']} (hip-head units)")
    a.set_title(f"Fig. 4: walking vs running, view {tuple(ex['view'])}")
    a.legend(fontsize=7)

    b = axes[1]
    names = [style_name(s, m) for s, m in STYLES]
    rows = payload["pairs"]["default"]
    view = [*views[0]]
    mat = np.full((len(STYLES), len(STYLES)), np.nan)
    for i, (s1, m1) in enumerate(STYLES):
        for j, (s2, m2) in enumerate(STYLES):
            r = next((r for r in rows if r["reference"] == [s1, m1, *view] and r["pattern"] == [s2, m2, *view]), None)
            if r:
                mat[i, j] = r["rms_pct"]
    im = b.imshow(mat, cmap="viridis")
    for i in range(len(STYLES)):
        for j in range(len(STYLES)):
            if np.isfinite(mat[i, j]):
                b.text(j, i, f"{mat[i, j]:.1f}", ha="center", va="center", color="w", fontsize=8)
    b.set_xticks(range(len(names)), names, rotation=30)
    b.set_yticks(range(len(names)), names)
    b.set_xlabel("pattern")
    b.set_ylabel("reference")
    b.set_title(f"RMS % (default), view {tuple(view)}")
    fig.colorbar(im, ax=b, fraction=0.046)

    c = axes[2]
    sets = ("walk-ref", "same-view", "centroid", "cross-view")
    width = 0.16
    for k, config in enumerate(CONFIGS):
        vals = [payload["summary"][config][s].get("rms_max", np.nan) for s in sets]
        means = [payload["summary"][config][s].get("rms_mean", np.nan) for s in sets]
        x = np.arange(len(sets)) + (k - 2) * width
        c.bar(x, vals, width, alpha=0.5, color=f"C{k}", label=f"{config}: max over pairs")
        c.plot(x, means, "o", color=f"C{k}", label=f"{config}: mean")
    c.axhline(GOAL_RMS, color="r", lw=0.8, ls=":", label="goal 1 %")
    c.set_xticks(range(len(sets)), sets)
    c.set_ylabel("RMS error (% of amplitude)")
    c.set_yscale("log")
    c.set_title("accuracy between the grid steps")
    c.legend(fontsize=6, ncol=2, loc="upper left")
    save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
