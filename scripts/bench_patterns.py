"""Accuracy of the preprocessing (issue 3): period, pattern vs the generator, start-frame and mirror invariance.

Clips come from the synthetic walker in one of three ways (``--source``):

- ``direct-parallel``: walker joints, parallel projection, pixels (y down), Gaussian
  noise on every coordinate -- the preprocessing alone, no camera effects;
- ``direct-perspective``: the same through :func:`vision_motion.camera.frame_camera`
  (640x480, the subject crossing the view along ``direction``) -- adds the
  perspective of a real camera;
- ``video``: :func:`vision_motion.render.render_clip` (perspective, 640x480,
  sensor noise) -> :func:`vision_motion.tracking.track_video` ->
  :func:`vision_motion.gaps.fill_gaps` -- the whole chain;
- ``synthetic-videos``: the committed clip set (``synthetic_videos/*.mp4`` with
  their sidecars; parallel and perspective) through tracking and filling --
  period and RMS only;
- ``mocap``: the real motion-capture clips of ``../shared/mocap`` (BVH, issue 7),
  side view along the mean travel, 0.3 px noise: cadence against the
  README's rough figure, the cycles chosen, the residual, and the two
  invariances (the clip without its first 7 frames; the clip turned by 180
  degrees so it crosses the other way -- real bodies are not exactly
  symmetric, so this also measures the subject's asymmetry). No truth pattern.

For each clip: period error (% of the true cycle), RMS difference to
``walker_pattern(style, azimuth=direction, elevation=..., random_state=seed)``
in hip-head units, the RMS difference between the patterns of the same motion
started at another phase (``start``), and of the clip crossing the image the
other way (``mirror``: the walker heading right to left at the same angle
toward the camera; for ``video``, where the renderer has no such heading, the
tracks flipped about the image centre, side views only). Targets: period
<= 2 %, RMS <= 0.02, invariances <= 0.02.

``--orders`` also sweeps the Fourier order on ``direct-parallel`` clips (the
measurement behind :data:`vision_motion.preprocess.DEFAULT_ORDER`).

Usage::

    .venv/bin/python scripts/bench_patterns.py [--quick] [--source direct-perspective] [--orders] [--out DIR]
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vision_motion import preprocess as pp
from vision_motion.camera import frame_camera, parallel_project
from vision_motion.containers import Trajectories
from vision_motion.bvh import rotate_yaw
from vision_motion.evaluation import save_json
from vision_motion.walker import simulate_walker, walker_pattern

SOURCES = ("direct-parallel", "direct-perspective", "video", "synthetic-videos", "mocap")
TARGET_PERIOD_PCT = 2.0
TARGET_RMS = 0.02


def direct_tracks(style: str, *, march: float, direction: float, elevation: float, seed: int, start_phase: float,
                  projection: str, noise_px: float, rng: np.random.Generator, reverse: bool = False, cycles: float = 3.0,
                  fps: float = 30.0, size: tuple[int, int] = (640, 480)) -> tuple[Trajectories, float]:
    """Tracks straight from the walker (no rendering): pixels, y down, noisy. Returns (tracks, true period).

    ``reverse=True``: the same walker heading the other way (right to left in
    the image, still ``direction`` toward the camera), i.e. the joints rotated
    by 180 - 2 direction degrees more about the vertical.
    """
    mo = simulate_walker(style, cycles=cycles, fps=fps, start_phase=start_phase, random_state=seed,
                         march_degree=march, translate=projection == "perspective")
    joints = rotate_yaw(mo.joints3d, direction - 180.0 if reverse else -direction)  # -d: camera.heading_rotation(d)
    if projection == "parallel":
        p2 = parallel_project(joints, elevation=elevation)  # = parallel_project(joints3d, azimuth=direction, ...)
        px_per_m = 0.8 * size[1] / 1.75
        px = np.empty_like(p2)
        px[..., 0] = size[0] / 2 + px_per_m * p2[..., 0]
        px[..., 1] = size[1] * 0.9 - px_per_m * p2[..., 1]
    else:
        cam = frame_camera(joints, *size, elevation=elevation)
        px, _ = cam.project(joints)
    px = px + rng.normal(0.0, noise_px, px.shape)
    traj = Trajectories(px, np.ones(px.shape[:2], bool), fps, frame_size=size)
    return traj, mo.period_frames


def perspective_oracle(style: str, *, march: float, direction: float, elevation: float, seed: int,
                       cycles: float = 3.0, size: tuple[int, int] = (640, 480)) -> np.ndarray:
    """The cycle a perfect preprocessing would give for a perspective clip: the body at step_phases() placed at
    the middle of the clip's path, projected by that clip's camera, hip-centred and scaled like walker_pattern.
    Its distance to walker_pattern is the part of the error due to perspective alone."""
    from vision_motion.containers import step_phases
    from vision_motion.markers import HEAD, HIP
    from vision_motion.walker import body_joints, sample_params

    mo = simulate_walker(style, cycles=cycles, random_state=seed, march_degree=march)
    joints = rotate_yaw(mo.joints3d, -direction)
    cam = frame_camera(joints, *size, elevation=elevation)
    body = body_joints(style, step_phases(), march_degree=march, params=sample_params(style, seed))
    body = rotate_yaw(body, -direction)
    px, _ = cam.project(body + joints[:, HIP].mean(axis=0))
    px[..., 1] *= -1.0
    px = px - px[:, HIP : HIP + 1]
    return px / np.linalg.norm(px[:, HEAD], axis=1).mean()


def video_tracks(style: str, *, march: float, direction: float, elevation: float, seed: int, start_phase: float,
                 workdir: Path, cycles: float = 3.0, min_visible: float | None = None) -> tuple[Trajectories, float]:
    """Render a perspective clip (640x480, sensor noise 2 levels), track it and fill its gaps."""
    from vision_motion.gaps import fill_gaps
    from vision_motion.render import render_clip
    from vision_motion.tracking import track_video

    path = workdir / f"{style}_{march:g}_{direction:g}_{elevation:g}_{seed}_{start_phase:g}.mp4"
    side = render_clip(path, style, march_degree=march if style == "march" else None, direction=direction,
                       elevation=elevation, projection="perspective", cycles=cycles, noise=2.0, seed=seed,
                       walker_seed=seed, start_phase=start_phase)
    opts = {} if min_visible is None else {"min_fraction_visible": min_visible}
    return fill_gaps(track_video(path, **opts)), float(side["period_frames"])


def synthetic_video_rows(folder: Path, order: int, min_visible: float | None) -> list[dict]:
    """Every clip of the committed set (``synthetic_videos/``): track, fill, pattern, compare with its truth."""
    from vision_motion.gaps import fill_gaps
    from vision_motion.tracking import track_video

    rows = []
    for sidecar in sorted(folder.glob("*.json")):
        sc = json.loads(sidecar.read_text())
        if sc.get("format") != "vision_motion.clip":
            continue
        persp = sc["projection"] == "perspective"
        row = {"clip": sidecar.stem, "style": sc["style"], "march_degree": sc["march_degree"],
               "direction": sc["direction_deg"] if persp else sc["azimuth_deg"], "elevation": sc["elevation_deg"],
               "seed": sc["walker_seed"] if sc["walker_seed"] is not None else -1, "projection": sc["projection"],
               "period_true": sc["period_frames"], "start_rms": float("nan"), "mirror_rms": float("nan"),
               "perspective_rms": float("nan")}
        try:
            opts = {} if min_visible is None else {"min_fraction_visible": min_visible}
            traj = fill_gaps(track_video(sidecar.with_suffix(".mp4"), **opts))
            t0 = time.perf_counter()
            pat = pp.make_pattern(traj, order=order)
            row["seconds"] = time.perf_counter() - t0
        except Exception as exc:  # noqa: BLE001 - a failing clip is a row of the report
            row.update(error=f"{type(exc).__name__}: {exc}", period_est=float("nan"), period_err_pct=float("nan"),
                       rms=float("nan"), residual=float("nan"), frames_used=None, seconds=float("nan"))
            rows.append(row)
            continue
        truth = walker_pattern(sc["style"], march_degree=sc["march_degree"], azimuth=row["direction"],
                               elevation=sc["elevation_deg"], random_state=sc["walker_seed"])
        row.update(error=None, period_est=pat.meta["period_frames"],
                   period_err_pct=100.0 * abs(pat.meta["period_frames"] / sc["period_frames"] - 1.0),
                   rms=rms(pat.points, truth.points), residual=pat.meta["fourier_residual"],
                   frames_used=pat.meta["frames_used"])
        rows.append(row)
    return rows


def flip_x(traj: Trajectories) -> Trajectories:
    """Tracks mirrored about the image centre: the walker crossing the other way for a side view
    (direction 0, elevation 0); at other views a mirror-image person (near and far side swapped)."""
    width = traj.frame_size[0] if traj.frame_size else 2.0 * float(np.nanmax(traj.points[..., 0]))
    pts = np.array(traj.points)
    pts[..., 0] = (width - 1) - pts[..., 0]
    return traj.replace(points=pts)


def _readme_cadence(folder: Path) -> dict[str, float]:
    out = {}
    readme = folder / "README.md"
    if readme.is_file():
        for line in readme.read_text().splitlines():
            cells = [c.strip(" `") for c in line.split("|")]
            if len(cells) > 9 and cells[1].endswith(".bvh"):
                try:
                    out[cells[1]] = float(cells[9])
                except ValueError:
                    pass
    return out


def mocap_rows(folder: Path, order: int, noise_px: float) -> list[dict]:
    """Real clips: side-view tracks along the mean travel; cadence, cycles used, invariances."""
    from vision_motion.bvh import read_bvh
    from vision_motion.markers import HIP

    cadence = _readme_cadence(folder)
    rows = []
    rng = np.random.default_rng(0)
    for path in sorted(folder.glob("*/*.bvh")):
        name = str(path.relative_to(folder))
        mo = read_bvh(path, head_offset_m=0.1)
        joints = np.array(mo.joints3d)
        d = joints[-1, HIP] - joints[0, HIP]
        joints = rotate_yaw(joints, np.degrees(np.arctan2(d[2], d[0])))

        def tracks(j: np.ndarray) -> Trajectories:
            px = np.stack([320.0 + 150.0 * j[..., 0], 420.0 - 150.0 * j[..., 1]], axis=-1)
            return Trajectories(px + rng.normal(0, noise_px, px.shape), np.ones(px.shape[:2], bool), mo.fps)

        row = {"clip": name, "style": path.parent.name, "march_degree": 0.0, "direction": 0.0, "elevation": 0.0, "seed": -1,
               "n_frames": mo.n_frames, "fps": mo.fps, "readme_steps_per_min": cadence.get(name, float("nan")),
               "period_true": float("nan"), "period_err_pct": float("nan"), "rms": float("nan"), "perspective_rms": float("nan")}
        try:
            t0 = time.perf_counter()
            pat = pp.make_pattern(tracks(joints), order=order)
            row["seconds"] = time.perf_counter() - t0
            late = pp.make_pattern(tracks(joints[7:]), order=order)
            back = pp.make_pattern(tracks(rotate_yaw(joints, 180.0)), order=order)
        except Exception as exc:  # noqa: BLE001 - a clip the preprocessing rejects is a row of the report
            rows.append({**row, "error": f"{type(exc).__name__}: {exc}", "start_rms": float("nan"),
                         "mirror_rms": float("nan"), "residual": float("nan"), "seconds": float("nan")})
            continue
        m = pat.meta
        rows.append({**row, "error": None, "period_est": m["period_frames"], "steps_per_min": 120.0 / m["period_s"],
                     "frames_used": m["frames_used"], "cycles_used": m["cycles_used"], "residual": m["fourier_residual"],
                     "start_rms": rms(pat.points, late.points), "mirror_rms": rms(pat.points, back.points),
                     "mirrored_ok": (not m["mirrored"]) and back.meta["mirrored"]})
    return rows


def print_mocap(rows: list[dict]) -> None:
    head = f"{'clip':48} {'frames':>6} {'steps/min':>9} {'README':>6} {'used':>11} {'cyc':>3} {'resid':>6} {'start':>6} {'mirror':>6}"
    print(head)
    print("-" * len(head))
    for r in rows:
        if r.get("error"):
            print(f"{r['clip']:48} {r['n_frames']:6d}  FAILED {r['error'][:90]}")
            continue
        used = f"{r['frames_used'][0]}-{r['frames_used'][1]}"
        print(f"{r['clip']:48} {r['n_frames']:6d} {r['steps_per_min']:9.1f} {r['readme_steps_per_min']:6.0f} {used:>11} "
              f"{r['cycles_used']:3d} {r['residual']:6.3f} {r['start_rms']:6.3f} {r['mirror_rms']:6.3f}")


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def run_case(style: str, march: float, direction: float, elevation: float, seed: int, args: argparse.Namespace,
             rng: np.random.Generator, workdir: Path, order: int) -> dict:
    def tracks(start: float, reverse: bool = False) -> tuple[Trajectories, float]:
        if args.source == "video":
            return video_tracks(style, march=march, direction=direction, elevation=elevation, seed=seed,
                                start_phase=start, workdir=workdir, min_visible=args.min_visible)
        return direct_tracks(style, march=march, direction=direction, elevation=elevation, seed=seed, start_phase=start,
                             projection=args.source.split("-")[1], noise_px=args.noise, rng=rng, reverse=reverse)

    nan = float("nan")
    failed = {"style": style, "march_degree": march, "direction": direction, "elevation": elevation, "seed": seed,
              "period_true": nan, "period_est": nan, "period_err_pct": nan, "rms": nan, "start_rms": nan,
              "mirror_rms": nan, "residual": nan, "perspective_rms": nan, "frames_used": None, "seconds": nan}
    try:
        traj, period = tracks(0.0)
        other, _ = tracks(0.37)
        t0 = time.perf_counter()
        pat = pp.make_pattern(traj, order=order)
        seconds = time.perf_counter() - t0
        pat_start = pp.make_pattern(other, order=order)
        if args.source != "video":
            pat_mirror = pp.make_pattern(tracks(0.0, reverse=True)[0], order=order)
            mirror_rms = rms(pat.points, pat_mirror.points)
        elif direction == 0 and elevation == 0:  # the renderer cannot walk right to left; flip the tracks
            pat_mirror = pp.make_pattern(flip_x(traj), order=order)
            mirror_rms = rms(pat.points, pat_mirror.points)
        else:
            pat_mirror, mirror_rms = None, nan
    except Exception as exc:  # noqa: BLE001 - a clip the tracker or the preprocessing rejects is a row of the report
        return {**failed, "error": f"{type(exc).__name__}: {exc}"}
    truth = walker_pattern(style, march_degree=march, azimuth=direction, elevation=elevation, random_state=seed)
    oracle = float("nan")
    if args.source != "direct-parallel":
        oracle = rms(perspective_oracle(style, march=march, direction=direction, elevation=elevation, seed=seed), truth.points)
    return {
        "style": style, "march_degree": march, "perspective_rms": oracle, "error": None, "direction": direction, "elevation": elevation, "seed": seed,
        "period_true": period, "period_est": pat.meta["period_frames"],
        "period_err_pct": 100.0 * abs(pat.meta["period_frames"] / period - 1.0),
        "rms": rms(pat.points, truth.points), "start_rms": rms(pat.points, pat_start.points),
        "mirror_rms": mirror_rms,
        "mirrored_ok": None if pat_mirror is None else (not pat.meta["mirrored"]) and pat_mirror.meta["mirrored"],
        "residual": pat.meta["fourier_residual"], "frames_used": pat.meta["frames_used"], "seconds": seconds,
    }


STYLES_ORDER = ("walk", "run", "limp", "march")
STYLE_CASES = (("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.5), ("march", 1.0))


def grid(quick: bool) -> list[tuple]:
    if quick:
        return [(s, m, d, e, 3) for (s, m), (d, e) in itertools.product(STYLE_CASES, [(0.0, 0.0), (45.0, -25.0), (-45.0, 25.0)])]
    views = list(itertools.product((-45.0, -20.0, 0.0, 20.0, 45.0), (-25.0, 0.0, 25.0)))
    return [(s, m, d, e, seed) for (s, m), (d, e), seed in itertools.product(STYLE_CASES, views, (3, 11))]


def print_table(rows: list[dict]) -> None:
    head = f"{'style':6} {'m':>4} {'dir':>5} {'elev':>5} {'seed':>4} {'T true':>7} {'err %':>6} {'RMS':>7} {'start':>7} {'mirror':>7} {'resid':>7} {'persp':>7}"
    print(head)
    print("-" * len(head))
    for r in rows:
        if r.get("error"):
            print(f"{r['style']:6} {r['march_degree']:4.2f} {r['direction']:5.0f} {r['elevation']:5.0f} {r['seed']:4d}  "
                  f"FAILED {r['error'][:110]}")
            continue
        print(f"{r['style']:6} {r['march_degree']:4.2f} {r['direction']:5.0f} {r['elevation']:5.0f} {r['seed']:4d} "
              f"{r['period_true']:7.2f} {r['period_err_pct']:6.3f} {r['rms']:7.4f} {r['start_rms']:7.4f} "
              f"{r['mirror_rms']:7.4f} {r['residual']:7.4f} {r['perspective_rms']:7.4f}")


def _nanmax(values: list[float]) -> float:
    arr = np.asarray(values, float)
    return float(np.nanmax(arr)) if np.isfinite(arr).any() else float("nan")


def summary(rows: list[dict]) -> dict:
    out = {}
    cases = sorted({(r["style"], float(r["march_degree"])) for r in rows}, key=lambda c: (STYLES_ORDER.index(c[0]), c[1]))
    for style, m in cases:
        sel = [r for r in rows if r["style"] == style and r["march_degree"] == m and not r.get("error")]
        if not sel:
            continue
        out[f"{style}{'' if style != 'march' else f'({m:g})'}"] = {
            key: _nanmax([r[key] for r in sel]) for key in ("period_err_pct", "rms", "start_rms", "mirror_rms", "perspective_rms")}
    return out


def print_summary(summ: dict) -> None:
    print(f"\n{'worst case':12} {'period %':>9} {'RMS':>7} {'start':>7} {'mirror':>7} {'persp':>7}   (targets {TARGET_PERIOD_PCT} %, {TARGET_RMS}; "
          "persp = RMS of a perfect preprocessing, perspective alone)")
    for name, s in summ.items():
        flags = "".join("!" if s[k] > t else " " for k, t in (("period_err_pct", TARGET_PERIOD_PCT), ("rms", TARGET_RMS),
                                                                 ("start_rms", TARGET_RMS), ("mirror_rms", TARGET_RMS)))
        print(f"{name:12} {s['period_err_pct']:9.3f} {s['rms']:7.4f} {s['start_rms']:7.4f} {s['mirror_rms']:7.4f} "
              f"{s['perspective_rms']:7.4f}   {flags}")


def figure(rows: list[dict], path: Path, title: str) -> None:
    """PNG: pattern RMS of every clip by style (and the perspective-only part), with the 0.02 target."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r.get("error")]
    names = list(summary(ok))
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for i, name in enumerate(names):
        sel = [r for r in ok if (r["style"] + ("" if r["style"] != "march" else f"({r['march_degree']:g})")) == name]
        jitter = np.linspace(-0.25, 0.25, len(sel)) if len(sel) > 1 else np.zeros(1)
        ax.scatter(i + jitter, [r["rms"] for r in sel], s=14, c="C0", label="pattern vs walker_pattern" if i == 0 else None)
        persp = [r["perspective_rms"] for r in sel]
        if np.isfinite(persp).any():
            ax.scatter(i + jitter, persp, s=10, marker="x", c="C1", label="perspective alone" if i == 0 else None)
    ax.axhline(TARGET_RMS, color="r", lw=1, ls="--", label=f"target {TARGET_RMS}")
    ax.set_xticks(range(len(names)), names)
    ax.set_ylabel("RMS (hip-head units)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.partial.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def order_sweep(args: argparse.Namespace, orders: tuple[int, ...]) -> dict:
    """Worst pattern RMS per style for each Fourier order (direct-parallel clips)."""
    sweep_args = argparse.Namespace(**{**vars(args), "source": "direct-parallel"})
    cases = grid(True)
    result: dict[str, dict[str, float]] = {}
    for order in orders:
        rng = np.random.default_rng(0)
        rows = [run_case(*c, sweep_args, rng, Path("."), order) for c in cases]
        result[str(order)] = {k: v["rms"] for k, v in summary(rows).items()}
        result[str(order)]["residual"] = float(np.median([r["residual"] for r in rows]))
    names = list(next(iter(result.values())))
    print(f"\nFourier order sweep (direct-parallel, noise {args.noise} px): worst RMS vs walker_pattern, median residual")
    print(f"{'order':>5} " + " ".join(f"{n:>10}" for n in names))
    for order, vals in result.items():
        print(f"{order:>5} " + " ".join(f"{vals[n]:10.4f}" for n in names))
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="few views, one seed")
    ap.add_argument("--source", choices=SOURCES, default="direct-perspective")
    ap.add_argument("--noise", type=float, default=0.3, help="tracking noise in px for the direct sources (default 0.3)")
    ap.add_argument("--order", type=int, default=pp.DEFAULT_ORDER, help="Fourier order")
    ap.add_argument("--orders", action="store_true", help="also sweep the Fourier order (2, 3, 4, 6, 8)")
    ap.add_argument("--out", default="reports/bench_patterns", help="folder for results.json")
    ap.add_argument("--min-visible", type=float, default=None,
                    help="tracker's min_fraction_visible for the video sources (default: the tracker's)")
    ap.add_argument("--videos", default="synthetic_videos", help="folder of --source synthetic-videos")
    ap.add_argument("--mocap", default=str(Path(__file__).resolve().parents[2] / "shared" / "mocap"),
                    help="folder of --source mocap (default ../shared/mocap)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    if args.source == "mocap":
        rows = mocap_rows(Path(args.mocap), args.order, args.noise)
        print_mocap(rows)
        save_json(out / "results_mocap.json", {"source": "mocap", "order": args.order, "rows": rows})
        print(f"\nwrote {out / 'results_mocap.json'}")
        return 0
    if args.source == "synthetic-videos":
        rows = synthetic_video_rows(Path(args.videos), args.order, args.min_visible)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            rows = [run_case(*c, args, rng, Path(tmp), args.order) for c in grid(args.quick)]
    n_failed = sum(1 for r in rows if r.get("error"))
    print(f"source {args.source}, Fourier order {args.order}, {len(rows)} clips ({n_failed} failed before the "
          f"pattern), {np.nanmean([r['seconds'] for r in rows]) * 1000:.0f} ms per make_pattern\n")
    print_table(rows)
    summ = summary(rows)
    print_summary(summ)
    by_elev = {}
    for e in sorted({r["elevation"] for r in rows}):
        vals = [r["rms"] for r in rows if r["elevation"] == e and not r.get("error")]
        persp = [r["perspective_rms"] for r in rows if r["elevation"] == e and not r.get("error")]
        if vals:
            by_elev[str(e)] = {"rms": _nanmax(vals), "perspective_rms": _nanmax(persp)}
    print("\nworst RMS by elevation: " + ", ".join(f"{e} deg: {v['rms']:.4f} (perspective alone {v['perspective_rms']:.4f})"
                                                for e, v in by_elev.items()))
    summ = {**summ, "by_elevation": by_elev}
    result = {"source": args.source, "order": args.order, "noise_px": args.noise, "rows": rows, "summary": summ}
    if args.orders:
        result["order_sweep"] = order_sweep(args, (2, 3, 4, 6, 8))
    save_json(out / f"results_{args.source}.json", result)
    figure(rows, out / f"rms_{args.source}.png", f"bench_patterns --source {args.source}, Fourier order {args.order}")
    print(f"\nwrote {out / f'results_{args.source}.json'} and {out / f'rms_{args.source}.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
