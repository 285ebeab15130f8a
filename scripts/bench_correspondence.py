"""Speed of the spatio-temporal correspondence: microseconds per pair, next to tslearn and dtaidistance.

Inputs: walker_pattern cycles of a natural population (walk/run/limp/march,
seeded walkers, several views), flattened to (21, 24) sequences, all against
one reference. vision_motion computes the DP path, the continuous step, both
fields (tau, xi) and (by default) the smooth time map; tslearn's dtw_path
(numpy backend) computes a symmetric DTW path + distance; dtaidistance's
dtw_ndim.distance_fast (C) only the DTW distance. All on the same inputs, in
the same run; vision_motion runs its one engine, compiled with numba; best of
several repeats, wall clock (the process CPU time in parentheses: it exceeds
the wall clock when BLAS uses both cores, and it is the better guide when other
jobs share the machine -- the load average is printed).
Targets: <= 150 us for a single pair, <= 20 us per pair in a batch of 1000.

The single-pair section times, interleaved round by round on the same pairs,
one ``correspond()`` call on arrays (as the batches above) and on Patterns, the
compiled call it makes alone on prepared inputs and ready output arrays
(``solve_one``: the wrapper's overhead, target <= 2x this kernel), the batch
kernel on a batch of one (for reference), tslearn's ``dtw_path`` (its numpy
backend, the default) and dtaidistance's C warping path, both as
``dtw_ndim.warping_path(use_c=True)`` and as the ``dtw.warping_path_fast``
that it forwards to (its fastest public path; target: ``correspond()`` faster
than all). Every method gets the same pairs: the
competitors the flattened (21, 24) C-contiguous float64 copies, correspond()
the (21, 12, 2) arrays, with its defaults.

    .venv/bin/python scripts/bench_correspondence.py [--quick] [--out reports/bench_correspondence]
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from vision_motion import Pattern, correspond, correspond_batch, walker_pattern
from vision_motion.correspondence import DEFAULT_LAMBDA, DEFAULT_TAU_MODES, DEFAULT_UPSAMPLE
from vision_motion.evaluation import pyplot, report_parser, save_figure, write_report_json

BATCHES = (1, 15, 100, 1000)
DTAI = ("dtaidistance dtw_ndim.warping_path (C)", "dtaidistance dtw.warping_path_fast (C, ndim)")
KERNEL = "kernel alone (solve_one, reference inputs bound)"
"""The compiled call correspond() makes, on prepared inputs and output arrays: the floor of a single call."""
TARGETS = {1: 150.0, 1000: 20.0}


def patterns(n: int) -> np.ndarray:
    styles = (("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.5), ("march", 1.0))
    views = ((0.0, 0.0), (25.0, 0.0), (-25.0, 10.0), (0.0, 25.0))
    base = [walker_pattern(s, march_degree=m, azimuth=az, elevation=el, random_state=seed).points
            for seed in range(3) for s, m in styles for az, el in views]
    base = np.stack(base)
    reps = int(np.ceil(n / len(base)))
    rng = np.random.default_rng(0)
    out = np.concatenate([base] * reps)[:n]
    return out + rng.normal(scale=0.005, size=out.shape)  # distinct inputs


def best_time(fn, repeats: int) -> tuple[float, float]:
    """Best (CPU seconds, wall seconds) of ``repeats`` runs after one warm-up."""
    fn()
    cpu = wall = np.inf
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu = min(cpu, time.process_time() - c0)
        wall = min(wall, time.perf_counter() - w0)
    return cpu, wall


def add(rows: list[dict], method: str, batch: int, times: tuple[float, float], n: int) -> None:
    rows.append({"method": method, "batch": batch, "us_per_pair": times[1] / n * 1e6, "cpu_us_per_pair": times[0] / n * 1e6})


def single_pair(flat_ref: np.ndarray, flat: np.ndarray, ref: np.ndarray, pats: np.ndarray, n: int,
                rounds: int) -> dict[str, tuple[float, float]]:
    """Best (wall, CPU) microseconds per single-pair call of each method over ``rounds`` rounds of ``n`` calls, the
    methods interleaved round by round (many short rounds: the best one is the least disturbed by other jobs)."""
    from vision_motion.correspondence import _solve
    from vision_motion.correspondence._checks import DIM

    ref_pattern, pattern_objs = Pattern(points=ref), [Pattern(points=p) for p in pats[:50]]

    flat_ref_c = np.ascontiguousarray(ref.reshape(ref.shape[0], DIM))
    # the kernel and its inputs, prepared exactly as correspond() prepares them (default options)
    *_, inputs, kernel, kernel_one = _solve.prepare(flat_ref_c.tobytes(), DEFAULT_LAMBDA, DEFAULT_UPSAMPLE, DEFAULT_TAU_MODES, DIM)
    ready = [_solve.read_only(pats[i % 50].reshape(1, ref.shape[0], DIM)) for i in range(50)]
    ready_one = [_solve.read_only(pats[i % 50]) for i in range(50)]
    tau, xi, path = np.empty(ref.shape[0]), np.empty(ref.shape), np.empty(ref.shape[0], np.int64)
    fns = {"correspond() (default)": lambda: [correspond(ref, pats[i % 50]) for i in range(n)],
           "correspond() on Patterns": lambda: [correspond(ref_pattern, pattern_objs[i % 50]) for i in range(n)],
           KERNEL: lambda: [kernel_one(ready_one[i % 50], tau, xi, path) for i in range(n)],
           "kernel solve_local, batch of one": lambda: [kernel(ready[i % 50]) for i in range(n)]}
    try:
        from tslearn.metrics import dtw_path

        fns["tslearn dtw_path"] = lambda: [dtw_path(flat_ref, flat[i % 50], be="numpy") for i in range(n)]
    except ImportError:  # pragma: no cover - test-only dependency
        pass
    try:
        from dtaidistance import dtw, dtw_ndim

        fns[DTAI[0]] = lambda: [dtw_ndim.warping_path(flat_ref, flat[i % 50], use_c=True) for i in range(n)]
        # the C function that call forwards to, without its settings wrapper: dtaidistance's fastest public path
        fns[DTAI[1]] = lambda: [dtw.warping_path_fast(flat_ref, flat[i % 50], use_ndim=True) for i in range(n)]
    except ImportError:  # pragma: no cover
        pass
    for fn in fns.values():
        fn()  # warm up
    best = {k: (np.inf, np.inf) for k in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            c0, w0 = time.process_time(), time.perf_counter()
            fn()
            c, w = time.process_time() - c0, time.perf_counter() - w0
            best[name] = (min(best[name][0], w / n * 1e6), min(best[name][1], c / n * 1e6))
    return best


def main() -> int:
    args = report_parser(__doc__, "bench_correspondence", "fewer repeats").parse_args()
    out = Path(args.out)

    ref = walker_pattern("walk").points
    pats = patterns(max(BATCHES))
    flat_ref = np.array(ref.reshape(ref.shape[0], -1), dtype=np.float64, order="C")  # writeable (dtaidistance)
    flat = np.array(pats.reshape(len(pats), ref.shape[0], -1), dtype=np.float64, order="C")
    repeats = 3 if args.quick else 7

    methods = {
        f"vision_motion default (upsample {DEFAULT_UPSAMPLE}, tau_modes {DEFAULT_TAU_MODES})": {},
        "vision_motion paper (upsample 1, tau_modes 0)": {"upsample": 1, "tau_modes": 0},
    }
    rows = []
    correspond(ref, pats[0])  # load (or compile) the numba kernel before timing
    for name, kw in methods.items():
        for b in BATCHES:
            if b == 1:
                n_calls = 200 if not args.quick else 50
                add(rows, name, b, best_time(lambda: [correspond(ref, pats[i % 50], **kw) for i in range(n_calls)], repeats), n_calls)
            else:
                add(rows, name, b, best_time(lambda: correspond_batch(ref, pats[:b], **kw), repeats), b)

    try:
        from tslearn.metrics import dtw_path

        for b in BATCHES:
            n = max(b, 20)
            add(rows, "tslearn dtw_path (numpy backend)", b, best_time(lambda: [dtw_path(flat_ref, flat[i], be="numpy") for i in range(n)], repeats), n)
    except ImportError:  # pragma: no cover - test-only dependency
        pass
    try:
        from dtaidistance import dtw_ndim

        for b in BATCHES:
            n = max(b, 200)
            add(rows, "dtaidistance dtw_ndim.distance_fast (C)", b, best_time(lambda: [dtw_ndim.distance_fast(flat_ref, flat[i]) for i in range(n)], repeats), n)
    except ImportError:  # pragma: no cover
        pass

    single = single_pair(flat_ref, flat, ref, pats, 100, 10 if args.quick else 30)

    load = os.getloadavg()
    print(f"correspondence speed, microseconds per pair: wall clock (process CPU time), best of {repeats}; "
          f"load average {load[0]:.2f} on {os.cpu_count()} cores")
    names = list(dict.fromkeys(r["method"] for r in rows))
    print(f"{'method':>78} " + " ".join(f"{'B=' + str(b):>17}" for b in BATCHES))
    for name in names:
        cells = [next(r for r in rows if r["method"] == name and r["batch"] == b) for b in BATCHES]
        print(f"{name:>78} " + " ".join(f"{c['us_per_pair']:8.1f} ({c['cpu_us_per_pair']:6.1f})" for c in cells))
    print("targets: " + ", ".join(f"B={b}: <= {t:g} us" for b, t in TARGETS.items()))
    for name in list(methods):
        for b, target in TARGETS.items():
            v = next(r["us_per_pair"] for r in rows if r["method"] == name and r["batch"] == b)
            print(f"  {name}, B={b}: {v:.1f} us  [{'PASS' if v <= target else 'MISS'}]")

    print("single pair, interleaved rounds, microseconds per pair: best wall (best process CPU)")
    for name, (wall, cpu) in single.items():
        print(f"  {name:44s} {wall:8.1f} ({cpu:6.1f})")
    k, c = single["correspond() (default)"], single[KERNEL]
    print(f"  correspond() / kernel: {k[0] / c[0]:.2f} wall, {k[1] / c[1]:.2f} CPU  [{'PASS' if k[1] <= 2 * c[1] else 'MISS'} <= 2]")
    for other in ("tslearn dtw_path", *DTAI):
        if other in single:
            print(f"  correspond() vs {other}: {single[other][1] / k[1]:.2f}x faster (CPU)  "
                  f"[{'PASS' if k[1] < single[other][1] else 'MISS'}]")

    payload = {"bench": "bench_correspondence", "load_average": load, "cpu_count": os.cpu_count(), "repeats": repeats,
               "targets_us": TARGETS, "rows": rows, "single_pair_us": {k: {"wall": v[0], "cpu": v[1]} for k, v in single.items()}}
    write_report_json(out, "bench_correspondence", payload, indent=1)
    plot(out / "bench_correspondence.png", rows, names)
    print(f"wrote {out / 'bench_correspondence.png'} and {out / 'bench_correspondence.json'}")
    return 0


def plot(path: Path, rows: list[dict], names: list[str]) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name in names:
        sel = [r for r in rows if r["method"] == name]
        ax.loglog([r["batch"] for r in sel], [r["us_per_pair"] for r in sel], "o-", label=name)
    for b, t in TARGETS.items():
        ax.plot([b], [t], "r*", ms=12)
    ax.set_xlabel("pairs per call (batch)")
    ax.set_ylabel("microseconds per pair")
    ax.set_title("correspondence speed (red stars: targets)")
    ax.legend(fontsize=7)
    save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
