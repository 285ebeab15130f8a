"""Recognition on bodies the model has never seen: every real source rendered to video, through the product's path (issue 12).

Every real clip is read with ``vision_motion.motion.read_motion`` (as ``vision-motion render --from-motion`` does;
BVH and AMC head point 0.1 m beyond the skull base, the CLI default), played at about --fps frames per second (every
k-th frame), cut to its middle --max-seconds, turned to a direction -45..45 deg (+ = toward the camera) and seen from a
camera elevation 0..20 deg (``vision_motion.render.plan_motion_clip``), rendered to mp4 and tracked
(``track_video(min_fraction_visible=0)``; raw tracks cached in <out>/cache/, so reruns only analyse). Each is then
refused or analysed exactly as ``vision-motion classify/estimate`` do: ``symmetry.check_recoverable`` on the raw tracks
(the video path of ``pipeline.load_trajectories``), then the calls of ``vision-motion classify/estimate`` (and of
``pipeline.analyse``): ``pipeline.load_pattern(tracks, reference=alignment_reference(default_model()))`` and
``pipeline.recognise`` (the model's classification and estimation; the CLI also refuses a pattern that is not a
moving gait cycle, which no tracked rendering here is). Leave one subject out: a real subject the built-in model
contains (its real training examples or calibration patterns, CMU and biomechZoo) is scored by
``model.builtin_model(exclude_subjects={subject})``, the same recipe without that subject; Bandai-Namco and UCalgary
(never in the model) by the built-in model as shipped.

Sources (credits printed and stored in the JSON; Bandai-Namco and UCalgary are evaluation-only: never shipped):
Bandai-Namco BVH walks and runs (../shared/mocap/walk, run), CMU subject 07 walks and 09 run (ASF/AMC), biomechZoo
C3D straight walks, UCalgary Kinect v2 normal (N: walk) and abnormal (AR, AL: limp) trials. Subjects:
``vision_motion.evaluation.identify`` (Bandai-Namco: data set + style, its actors are not named per file).

Sections (printed tables; JSON + PNG in <out>):

1. per source and style: four-style accuracy, walks read as march, limps read as limp, normal trials as walk,
   refusals (runs at +-45 separately), heading RMS, the estimate-vs-truth gain at +-45 and the fitted slope;
2. calibration (every real subject is held out from the built-in model): ECE of the top-class probability, wrong
   answers with probability >= 0.9, 90 % angle-interval coverage -- "n/a" while the model gives no probability or
   interval (``evaluation.result_probability`` / ``result_interval`` name the keys read); the same figures for D_k
   read as a probability, as a diagnostic;
3. UCalgary leave-one-subject-out: a model with the built-in synthetic training set plus the other subjects' real
   patterns as prototypes (N = walk, AR/AL = limp), beside the built-in model;
4. robustness sweep of the synthetic walker (``WalkerParams``) outside its training range, one factor at a time:
   shoulder width x0.6/x1.4, segment lengths x0.85..1.15 each, arm swing x0.5/x2, cadence at the ends of each style's
   real range (5-95 % of the real clips, section 5; march: the walk range scaled by the walker's march/walk cadence), elevation 0/20; each at a
   seeded direction -45..45; march degree 0..1 from video (Spearman);
5. body and gait statistics of the real subjects per source and style (hip-head units,
   ``evaluation.body_gait_stats``; cadence from the pipeline's period) beside the synthetic walker's (canonical and
   its seeded training population).

Usage: PYTHONPATH=. .venv/bin/python scripts/eval_generalisation.py [--quick] [--jobs 2]
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import zlib  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from vision_motion import evaluation as ev  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
STYLES4 = ("walk", "run", "limp", "march")
CREDITS = {
    "bandai_namco": "Bandai-Namco Research Motion Dataset, CC BY-NC 4.0 (evaluation only, never shipped): Kobayashi et al., "
                    "\"Motion Capture Dataset for Practical Use of AI-based Motion Editing and Stylization\", arXiv:2306.08861 (2023).",
    "cmu": "CMU Graphics Lab Motion Capture Database: \"The data used in this project was obtained from mocap.cs.cmu.edu. "
           "The database was created with funding from NSF EIA-0196217.\"",
    "biomechzoo": "biomechZoo sample study, Apache-2.0: P. C. Dixon, J. J. Loh, Y. Michaud-Paquette, D. J. Pearsall, \"biomechZoo: "
                  "An open-source toolbox for the processing, analysis, and visualization of biomechanical movement data\", "
                  "Computer Methods and Programs in Biomedicine 140 (2017).",
    "ucalgary": "University of Calgary Normal & Abnormal Gait Dataset, research use only (evaluation only, never shipped): "
                "P. Kozlow, N. Abid and S. Yanushkevich, \"Utilizing gait traits to improve e-border watchlist performance\", "
                "IEEE SSCI 2017, pp. 1-8.",
}
TARGETS = {
    "four_style_accuracy_walks_runs": ">= 0.97", "walk_as_march": "<= 0.02", "limp_as_limp": ">= 0.85",
    "normal_as_walk": ">= 0.95", "heading_rms_walk_deg": "<= 4", "heading_rms_run_deg": "<= 5", "gain_45": "0.9..1.1",
    "runs_refused_at_45": "0", "ece": "<= 0.05", "wrong_with_p_ge_0.9": "<= 0.01", "interval_coverage_90": "0.85..0.95",
    "sweep_label_unchanged": ">= 0.98", "sweep_direction_rms_deg": "<= 3", "march_degree_spearman": ">= 0.95",
}


# --------------------------------------------------------------------------- items


def _seed(tag: str) -> int:
    return zlib.crc32(tag.encode()) % (2 ** 31)


def real_files(args: argparse.Namespace) -> list[tuple[Path, str]]:
    """(path, true style) of every real clip of the evaluation (--quick: a few per source)."""
    mocap, gait = args.shared / "mocap", args.shared / "gait"
    bn_w, bn_r = sorted((mocap / "walk").glob("dataset-*.bvh")), sorted((mocap / "run").glob("dataset-*.bvh"))
    cmu_w, cmu_r = sorted((mocap / "cmu-amc" / "07").glob("*.amc")), sorted((mocap / "cmu-amc" / "09").glob("*.amc"))
    bz = sorted((gait / "biomechzoo").glob("*_Straight_*.c3d"))
    uc = sorted((gait / "ucalgary").glob("subject*_GeometricPositions_*.csv"),
                key=lambda p: (ev.ucalgary_trial(p)["subject"], ev.ucalgary_trial(p)["seq"]))
    if args.quick:
        bn_w, bn_r, cmu_w, bz = bn_w[:2], bn_r[:2], cmu_w[:2], bz[:2]
        keep = sorted({ev.ucalgary_trial(p)["subject"] for p in uc})[:3]
        uc = [p for p in uc if ev.ucalgary_trial(p)["subject"] in keep]
    out = [(p, "walk") for p in bn_w + cmu_w + bz] + [(p, "run") for p in bn_r + cmu_r]
    out += [(p, ev.ucalgary_trial(p)["label"]) for p in uc]
    return out


def real_items(args: argparse.Namespace) -> list[dict]:
    """Every rendering of a real clip: its file, subject, true style, direction and elevation."""
    D, E = list(args.directions), list(args.elevations)
    items, counters = [], {}
    for path, label in real_files(args):
        cid = ev.identify(path)
        i = counters.setdefault(cid.source, 0)
        counters[cid.source] = i + 1
        if cid.source == "ucalgary":
            views = [(D[(i + 2 * k) % len(D)], E[(i + k) % len(E)]) for k in range(args.ucal_views)]
        else:
            views = [(d, E[(i + j) % len(E)]) for j, d in enumerate(D)]
        for d, e in views:
            tag = f"{cid.source}/{cid.clip}_d{d:+03.0f}_e{e:02.0f}"
            items.append({"kind": "real", "tag": tag, "path": str(path), "source": cid.source, "subject": cid.subject,
                          "clip": cid.clip, "content": cid.content, "true": label, "direction": float(d), "elevation": float(e)})
    return items


def walker_ranges(body: dict) -> dict[str, tuple[float, float]]:
    """Cadence range (Hz) of each style over the real clips (section 5): 5th to 95th percentile of all sources
    pooled (one wrong period estimate does not set the range); march from walk by the walker's march/walk ratio."""
    from vision_motion.walker import sample_params

    out = {}
    for style in ("walk", "run", "limp"):
        vals = [c for k, v in body.get("cadence_hz_clips", {}).items() if k.endswith(f"/{style}") for c in v]
        if vals:
            out[style] = (float(np.percentile(vals, 5)), float(np.percentile(vals, 95)))
    fallback = {"walk": (0.75, 1.05), "run": (1.15, 1.6), "limp": (0.7, 1.0)}
    for style in ("walk", "run", "limp"):
        out.setdefault(style, fallback[style])
    r = sample_params("march").cadence_hz / sample_params("walk").cadence_hz
    out["march"] = (out["walk"][0] * r, out["walk"][1] * r)
    return out


def sweep_items(args: argparse.Namespace, cadence: dict[str, tuple[float, float]]) -> list[dict]:
    """The one-factor-at-a-time sweep of the synthetic walker and the march-degree series."""
    styles = ("walk",) if args.quick else STYLES4
    factors: list[tuple[str, str, dict]] = [("shoulder width", "x0.6", {"shoulder": 0.6}), ("shoulder width", "x1.4", {"shoulder": 1.4})]
    factors += [("segments +-15%", f"seed {k}", {"segments": k}) for k in range(1 if args.quick else 3)]
    factors += [("arm swing", "x0.5", {"arm": 0.5}), ("arm swing", "x2", {"arm": 2.0})]
    factors += [("cadence", "low", {"cadence": 0}), ("cadence", "high", {"cadence": 1})]
    factors += [("elevation", "0", {"elevation": 0.0}), ("elevation", "20", {"elevation": 20.0})]
    items = []
    for style in styles:
        for factor, value, f in factors:
            name = f"{factor} {value}"
            tag = f"sweep/{style}_{name.replace(' ', '_').replace('+-', '').replace('%', '')}"
            rng = np.random.default_rng(_seed(tag))
            d, e = float(rng.uniform(-45, 45)), float(rng.uniform(0, 20))
            if "elevation" in f:
                e = f["elevation"]
            spec = dict(f)
            if "cadence" in spec:  # the value is part of the tag: the cached tracks are of this cadence
                spec["cadence_hz"] = round(float(cadence[style][spec.pop("cadence")]), 3)
                tag += f"_{spec['cadence_hz']:.3f}Hz"
            items.append({"kind": "sweep", "tag": tag, "factor": factor, "factor_value": name, "spec": spec, "true": style, "march_degree": 1.0 if style == "march" else 0.0,
                          "direction": round(d, 2), "elevation": round(e, 2), "source": "walker", "subject": "walker", "clip": tag})
    for m in ((0.0, 0.5, 1.0) if args.quick else (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)):
        for k in range(1 if args.quick else 2):
            tag = f"sweep/march_degree_{m:.1f}_{k}"
            rng = np.random.default_rng(_seed(tag))
            items.append({"kind": "march_degree", "tag": tag, "factor": "march degree", "factor_value": f"{m:.1f}", "spec": {},
                          "true": "march", "march_degree": m, "direction": round(float(rng.uniform(-45, 45)), 2),
                          "elevation": round(float(rng.uniform(0, 20)), 2), "source": "walker", "subject": "walker", "clip": tag})
    return items


# --------------------------------------------------------------------------- motion of an item


def prepared_motion(path: str, args: argparse.Namespace):
    """The clip as rendered: read as the CLI does, every k-th frame (about --fps), the middle --max-seconds."""
    from vision_motion.motion import read_motion

    fmt = Path(path).suffix.lower()
    kw = {"head_offset_m": 0.1} if fmt in (".bvh", ".amc") else {}
    m = read_motion(path, **kw)
    k = ev.frame_step(m.fps, args.fps)
    fps = m.fps / k
    j = np.asarray(m.joints3d)[::k]
    j = j[ev.middle_window(len(j), fps, args.max_seconds)]
    return m.replace(joints3d=j, fps=fps, meta={**m.meta, "frame_step": k})


def walker_motion(it: dict, args: argparse.Namespace):
    from vision_motion.walker import sample_params, simulate_walker

    style = it["true"]
    p = sample_params(style)
    spec = it["spec"]
    ch: dict = {}
    if "shoulder" in spec:
        ch["shoulder_half_width"] = p.shoulder_half_width * spec["shoulder"]
    if "arm" in spec:
        ch["arm_amplitude"] = p.arm_amplitude * spec["arm"]
    if "cadence_hz" in spec:
        ch["cadence_hz"] = spec["cadence_hz"]
    if "segments" in spec:
        rng = np.random.default_rng([20261, int(spec["segments"])])
        for name in ("thigh", "shank", "trunk", "neck_head", "upper_arm", "forearm", "pelvis_half_width", "shoulder_half_width"):
            ch[name] = getattr(p, name) * float(rng.uniform(0.85, 1.15))
        ch["stride_m"] = p.stride_m * (ch["thigh"] + ch["shank"]) / (p.thigh + p.shank)
    p = p.replace(**ch)
    cycles = max(3.0, args.sweep_seconds * p.cadence_hz)
    return simulate_walker(style, cycles=cycles, fps=args.fps, march_degree=it["march_degree"], params=p), p


# --------------------------------------------------------------------------- workers


def make_tracks(job: tuple[dict, dict]) -> tuple[str, dict]:
    """Render + track one item into the cache (worker); returns its info."""
    it, a = job
    args = argparse.Namespace(**a)
    _quiet_library()
    from vision_motion import containers
    from vision_motion._io import load_json, save_json
    from vision_motion.errors import VisionMotionError
    from vision_motion.render import load_clip_truth, plan_motion_clip, write_clip
    from vision_motion.tracking import track_video

    cache = Path(args.cache)
    npz, js = cache / f"{it['tag']}.tracks.npz", cache / f"{it['tag']}.json"
    if js.is_file() and (npz.is_file() or "error" in load_json(js)):
        return it["tag"], load_json(js)
    info: dict = {}
    try:
        if it["kind"] == "real":
            motion = prepared_motion(it["path"], args)
            info.update(frame_step=motion.meta["frame_step"], fps=motion.fps)
        else:
            motion, _ = walker_motion(it, args)
        plan = plan_motion_clip(motion, label=it["true"], direction=it["direction"], elevation=it["elevation"], size=tuple(args.size),
                                noise=args.noise, seed=_seed(it["tag"]))
        with tempfile.TemporaryDirectory(prefix="eval_gen_") as tmp:
            video = Path(tmp) / "clip.mp4"
            t0, c0 = time.perf_counter(), time.process_time()
            write_clip(video, plan)
            info["render_s"], info["render_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
            truth = load_clip_truth(video)
            t0, c0 = time.perf_counter(), time.process_time()
            traj = track_video(video, min_fraction_visible=0)
            info["track_s"], info["track_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
        seen = traj.visible & truth["visible"]
        err = np.linalg.norm(traj.points - truth["points2d"], axis=2)[seen]
        info.update(n_frames=int(traj.points.shape[0]), track_median_px=float(np.median(err)) if err.size else None,
                    truth_visible_fraction=float(truth["visible"].mean()), tracked_visible_fraction=float(traj.visible.mean()))
        npz.parent.mkdir(parents=True, exist_ok=True)
        containers.save(npz, traj)
    except VisionMotionError as exc:
        info["error"] = f"render/track: {exc}"
    js.parent.mkdir(parents=True, exist_ok=True)
    save_json(js, info)
    return it["tag"], info


def analyse_item(job: tuple[dict, dict]) -> tuple[str, dict]:
    """The product's path on the cached tracks (worker): the video path's refusal check, then what
    ``vision-motion classify/estimate`` do (``pipeline.load_pattern`` aligned to the model, the model's analysis)."""
    it, a = job
    args = argparse.Namespace(**a)
    from vision_motion import containers, symmetry
    from vision_motion.errors import VisionMotionError
    from vision_motion.model import builtin_model
    from vision_motion.pipeline import alignment_reference, load_pattern, recognise

    _quiet_library()
    npz = Path(args.cache) / f"{it['tag']}.tracks.npz"
    out: dict = {}
    try:
        symmetry.check_recoverable(containers.load(npz, "trajectories"), source=it["tag"])
        model = builtin_model(exclude_subjects=it.get("held_out", ()))
        t0, c0 = time.perf_counter(), time.process_time()
        pattern = load_pattern(npz, reference=alignment_reference(model))
        res = recognise(pattern, model)
        out["result"] = {**{k: v for k, v in res.items() if k != "weights"}, "period_s": pattern.period_s,
                         "seconds": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
        if it["source"] == "ucalgary":
            out["pattern"] = pattern
    except VisionMotionError as exc:
        out["error"] = f"refused: {exc}"
    return it["tag"], out


def builtin_subjects() -> set[str]:
    """The real subjects the built-in model contains: they train its networks or calibrate it."""
    from vision_motion.model import real_calibration_patterns, real_training_patterns

    return {str(p.meta["subject"]) for p in real_training_patterns(subjects=None) + real_calibration_patterns()}


def build_model(exclude: tuple[str, ...]) -> tuple[tuple[str, ...], float]:
    """Build (and cache on disk) the built-in model without ``exclude`` (worker); returns the seconds it took."""
    _quiet_library()
    from vision_motion.model import builtin_model

    t0 = time.perf_counter()
    builtin_model(exclude_subjects=exclude)
    return exclude, time.perf_counter() - t0


def hold_out(items: list[dict], args: argparse.Namespace) -> None:
    """Leave one subject out: every item of a subject the built-in model contains is scored by the model built
    without that subject (``it["held_out"]``); those models are built (and disk-cached) here, before the workers."""
    inside = builtin_subjects()
    for it in items:
        if it["subject"] in inside:
            it["held_out"] = (it["subject"],)
    need = sorted({it["held_out"] for it in items if "held_out" in it})
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(args.jobs).map(build_model, need) if args.jobs > 1 else map(build_model, need)
    for ex, sec in pool:
        print(f"  held-out model without {', '.join(ex)}: {sec:.0f} s", flush=True)
    print(f"{len(need)} leave-one-subject-out models ready in {time.perf_counter() - t0:.0f} s "
          f"({sum('held_out' in it for it in items)} renderings scored by them)", flush=True)


def _quiet_library() -> None:
    """The library's warnings (hidden markers ...) are expected here: keep them off the console."""
    import logging

    lg = logging.getLogger("vision_motion")
    if not lg.handlers:
        lg.addHandler(logging.NullHandler())
    lg.setLevel(logging.ERROR)


def run_pool(fn, items: list[dict], args: argparse.Namespace, what: str) -> dict[str, dict]:
    a = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    jobs = [(it, a) for it in items]
    out: dict[str, dict] = {}
    t0 = time.perf_counter()
    step = max(1, len(jobs) // 20)
    it_map = ProcessPoolExecutor(args.jobs).map(fn, jobs, chunksize=1) if args.jobs > 1 else map(fn, jobs)
    for k, (tag, info) in enumerate(it_map, 1):
        out[tag] = info
        if k % step == 0 or k == len(jobs):
            print(f"  {what} [{k}/{len(jobs)} {time.perf_counter() - t0:5.0f}s] {tag}", flush=True)
    return out


def process(items: list[dict], args: argparse.Namespace, what: str) -> None:
    """Render/track (cached) and analyse ``items`` in place: ``it["info"]``, ``it["result"]`` or ``it["error"]``."""
    infos = run_pool(make_tracks, items, args, f"{what} render+track")
    ok = []
    for it in items:
        it["info"] = infos[it["tag"]]
        if "error" in it["info"]:
            it["error"] = it["info"]["error"]
        else:
            ok.append(it)
    res = run_pool(analyse_item, ok, args, f"{what} analyse")
    for it in ok:
        r = res[it["tag"]]
        it.update({k: v for k, v in r.items()})


# --------------------------------------------------------------------------- scoring


def _label(it: dict) -> str | None:
    return it["result"]["label"] if "result" in it else None


def _dir_err(it: dict) -> float:
    d = it.get("result", {}).get("direction_deg")
    return float("nan") if d is None else float(d) - it["direction"]


def group_stats(its: list[dict]) -> dict:
    """The section-1 figures of one group of renderings."""
    n = len(its)
    got = [it for it in its if "result" in it]
    labels = [_label(it) for it in got]
    true = [it["true"] for it in got]
    out: dict = {"n": n, "n_refused": n - len(got), "n_subjects": len({it["subject"] for it in its}),
                 "n_clips": len({it["clip"] for it in its})}
    if got:
        out["accuracy"] = ev.accuracy(labels, true)
        out["accuracy_ci95_subject_bootstrap"] = list(ev.cluster_bootstrap_ci([lb == t for lb, t in zip(labels, true)],
                                                                              [it["subject"] for it in got]))
        out["labels"] = {k: int(sum(lb == k for lb in labels)) for k in (*STYLES4, "unknown")}
        out["rate"] = {k: v / len(got) for k, v in out["labels"].items()}
        e = np.array([_dir_err(it) for it in got])
        t = np.array([it["direction"] for it in got])
        est = t + e
        out["heading_rms_deg"] = ev.rms(e)
        out["heading_bias_deg"] = float(np.nanmean(e)) if np.isfinite(e).any() else float("nan")
        out["gain_45"] = ev.end_gain(t, est, 45.0)
        out["slope"] = ev.gain_fit(t, est)["gain"]
        out["errors"] = [f"{it['clip']}@{it['direction']:+.0f}/e{it['elevation']:.0f}->{_label(it)}" for it in got if _label(it) != it["true"]]
    out["refused_at_45"] = int(sum(1 for it in its if "result" not in it and abs(it["direction"]) == 45))
    out["refusals"] = [f"{it['clip']}@{it['direction']:+.0f}/e{it['elevation']:.0f}: {it.get('error', '')[:160]}" for it in its if "result" not in it]
    return out


def section_real(items: list[dict]) -> dict:
    groups: dict[str, list[dict]] = {}
    for it in items:
        groups.setdefault(f"{it['source']}/{it['true']}", []).append(it)
        groups.setdefault(f"all/{it['true']}", []).append(it)
    wr = [it for it in items if it["true"] in ("walk", "run") and not (it["source"] == "ucalgary")]
    groups["all mocap/walk+run"] = wr
    return {k: group_stats(v) for k, v in sorted(groups.items())}


def _fmt(v, pct: bool = False, nd: int = 1) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{100 * v:.{nd}f}" if pct else f"{v:.{nd}f}" if isinstance(v, float) else str(v)


def print_real(stats: dict) -> None:
    print("\n1. real sources through the product's path (built-in model; a subject it contains: the model built without it), "
          "per source and true style")
    print(f"   {'group':24s} {'n':>4s} {'subj':>4s} {'refus':>5s} {'r@45':>4s} {'acc%':>6s} {'95% CI (subj)':>13s} "
          f"{'walk%':>6s} {'run%':>6s} {'limp%':>6s} {'march%':>6s} {'unk%':>5s} {'headRMS':>7s} {'bias':>6s} {'gain45':>6s} {'slope':>5s}")
    for k, s in stats.items():
        r = s.get("rate", {})
        ci = s.get("accuracy_ci95_subject_bootstrap")
        cis = f"{100 * ci[0]:.0f}-{100 * ci[1]:.0f}" if ci else "-"
        print(f"   {k:24s} {s['n']:4d} {s['n_subjects']:4d} {s['n_refused']:5d} {s['refused_at_45']:4d} {_fmt(s.get('accuracy'), True):>6s} "
              f"{cis:>13s} {_fmt(r.get('walk'), True):>6s} {_fmt(r.get('run'), True):>6s} {_fmt(r.get('limp'), True):>6s} "
              f"{_fmt(r.get('march'), True):>6s} {_fmt(r.get('unknown'), True):>5s} {_fmt(s.get('heading_rms_deg')):>7s} "
              f"{_fmt(s.get('heading_bias_deg')):>6s} {_fmt(s.get('gain_45'), nd=2):>6s} {_fmt(s.get('slope'), nd=2):>5s}")


def calibration(items: list[dict]) -> dict:
    """Section 2: ECE, confident wrong answers, interval coverage (n/a without probabilities / intervals)."""
    out: dict = {}
    groups: dict[str, list[dict]] = {"all": [it for it in items if "result" in it]}
    for it in groups["all"]:
        groups.setdefault(it["source"], []).append(it)
    for name, its in groups.items():
        correct = [_label(it) == it["true"] for it in its]
        p = [ev.result_probability(it["result"]) for it in its]
        iv = [ev.result_interval(it["result"], "direction_deg") for it in its]
        dk = [max(it["result"]["scores"].values()) for it in its]
        g: dict = {"n": len(its)}
        if its and all(v is not None for v in p):
            g["ece"] = ev.expected_calibration_error(p, correct)
            g["wrong_with_p_ge_0.9"] = ev.confident_wrong_rate(p, correct)
        else:
            g["ece"] = g["wrong_with_p_ge_0.9"] = "n/a"
        g["direction_interval_coverage"] = ev.interval_coverage(iv, [it["direction"] for it in its]) if its and any(v is not None for v in iv) else "n/a"
        g["diagnostic_ece_of_max_D"] = ev.expected_calibration_error(dk, correct) if its else float("nan")
        g["diagnostic_wrong_with_max_D_ge_0.9"] = ev.confident_wrong_rate(dk, correct) if its else float("nan")
        g["n_wrong"] = int(len(its) - sum(correct))
        g["wrong_with_max_D_ge_0.99"] = int(sum(1 for c, d in zip(correct, dk) if not c and d >= 0.99))
        out[name] = g
    print("\n2. calibration (every real subject is held out from the built-in model)")
    print(f"   {'group':14s} {'n':>4s} {'ECE':>6s} {'wrong p>=.9':>11s} {'dir 90% cover':>13s} | diagnostic, max D_k as probability: "
          f"{'ECE':>6s} {'wrong D>=.9':>11s} {'wrong':>5s} {'of them D>=.99':>14s}")
    for name, g in out.items():
        f = lambda v: v if isinstance(v, str) else _fmt(v, nd=3)  # noqa: E731
        print(f"   {name:14s} {g['n']:4d} {f(g['ece']):>6s} {f(g['wrong_with_p_ge_0.9']):>11s} {f(g['direction_interval_coverage']):>13s} |"
              f" {'':37s}{_fmt(g['diagnostic_ece_of_max_D'], nd=3):>6s} {_fmt(g['diagnostic_wrong_with_max_D_ge_0.9'], nd=3):>11s} "
              f"{g['n_wrong']:5d} {g['wrong_with_max_D_ge_0.99']:14d}")
    return out


def loso_ucalgary(items: list[dict], args: argparse.Namespace) -> dict:
    """Section 3: the built-in synthetic training set + the other UCalgary subjects' real patterns as prototypes."""
    from vision_motion.model import MorphableModel, default_model, default_training_set

    uc = [it for it in items if it["source"] == "ucalgary" and "pattern" in it]
    if len({it["subject"] for it in uc}) < 2:
        return {"error": "fewer than two UCalgary subjects gave a pattern"}
    base = default_model()
    syn, syn_proto = default_training_set()
    hyper = base.get_params()
    t0 = time.perf_counter()

    def fit_predict(train: list[dict], test: list[dict]) -> list[dict]:
        real = [it["pattern"].replace(label=it["true"], params={"direction_deg": it["direction"], "azimuth_deg": it["direction"],
                                                                 "elevation_deg": it["elevation"]}) for it in train]
        m = MorphableModel(**hyper).fit(list(syn) + real, prototypes=list(syn_proto) + [True] * len(real))
        return [{k: v for k, v in r.items() if k != "weights"} for r in m.analyse_batch([it["pattern"] for it in test])]

    preds = ev.loso_predict(uc, [it["subject"] for it in uc], fit_predict)
    rows = []
    for it, r in zip(uc, preds):
        rows.append({"subject": it["subject"], "clip": it["clip"], "true": it["true"], "direction": it["direction"],
                     "builtin": _label(it), "loso": r["label"], "loso_direction_deg": r.get("direction_deg"),
                     "builtin_direction_deg": it["result"].get("direction_deg")})
    out: dict = {"n": len(rows), "n_subjects": len({r["subject"] for r in rows}), "seconds": time.perf_counter() - t0}
    for model in ("builtin", "loso"):
        g = {}
        for style in ("walk", "limp"):
            sel = [r for r in rows if r["true"] == style]
            hits = [r[model] == style for r in sel]
            g[f"{style}_as_{style}"] = float(np.mean(hits)) if sel else float("nan")
            g[f"{style}_as_{style}_ci95_subject_bootstrap"] = list(ev.cluster_bootstrap_ci(hits, [r["subject"] for r in sel])) if sel else None
            g[f"{style}_labels"] = {k: sum(1 for r in sel if r[model] == k) for k in (*STYLES4, "unknown")}
        key = "loso_direction_deg" if model == "loso" else "builtin_direction_deg"
        g["heading_rms_deg"] = ev.rms([np.nan if r[key] is None else r[key] - r["direction"] for r in rows])
        out[model] = g
    out["rows"] = rows
    print(f"\n3. UCalgary leave-one-subject-out ({out['n_subjects']} subjects, {out['n']} patterns, {out['seconds']:.0f} s): "
          "built-in synthetic training set + the other subjects' real patterns as prototypes")
    print(f"   {'model':44s} {'limp->limp %':>12s} {'normal->walk %':>14s} {'heading RMS':>11s}  limp labels / normal labels")
    for model, name in (("builtin", "built-in model"), ("loso", "built-in + real UCalgary prototypes (LOSO)")):
        g = out[model]
        print(f"   {name:44s} {_fmt(g['limp_as_limp'], True):>12s} {_fmt(g['walk_as_walk'], True):>14s} {_fmt(g['heading_rms_deg']):>11s}  "
              f"{g['limp_labels']} / {g['walk_labels']}")
    return out


def sweep_summary(items: list[dict]) -> dict:
    """Section 4: label unchanged and direction RMS per factor; march degree Spearman."""
    fac = [it for it in items if it["kind"] == "sweep"]
    out: dict = {"factors": {}}
    groups: dict[str, list[dict]] = {}
    for it in fac:
        groups.setdefault(it["factor"], []).append(it)
    for it in fac:
        groups.setdefault(f"style {it['true']}", []).append(it)
    groups["all"] = fac
    for name, its in groups.items():
        got = [it for it in its if "result" in it]
        out["factors"][name] = {
            "n": len(its), "n_refused": len(its) - len(got),
            "label_unchanged": float(np.mean([_label(it) == it["true"] for it in its])) if its else float("nan"),
            "direction_rms_deg": ev.rms([_dir_err(it) for it in got]),
            "errors": [f"{it['factor_value']}/{it['true']}@{it['direction']:+.0f}/e{it['elevation']:.0f}->{_label(it) or 'refused'}"
                       for it in its if _label(it) != it["true"]]}
    md = [it for it in items if it["kind"] == "march_degree"]
    true_m = [it["march_degree"] for it in md if "result" in it]
    est_m = [(it["result"].get("march_degree") or 0.0) for it in md if "result" in it]
    out["march_degree"] = {"n": len(md), "n_refused": len(md) - len(true_m), "spearman": ev.spearman(true_m, est_m),
                           "rows": [{"true": it["march_degree"], "est": it.get("result", {}).get("march_degree"), "label": _label(it),
                                     "direction": it["direction"], "elevation": it["elevation"]} for it in md]}
    print("\n4. robustness sweep of the synthetic walker (one factor at a time, seeded direction -45..45, elevation 0..20)")
    print(f"   {'factor':22s} {'n':>3s} {'refus':>5s} {'label ok %':>10s} {'dir RMS':>7s}  wrong")
    for name, g in out["factors"].items():
        print(f"   {name:22s} {g['n']:3d} {g['n_refused']:5d} {_fmt(g['label_unchanged'], True):>10s} {_fmt(g['direction_rms_deg']):>7s}  "
              f"{'; '.join(g['errors'][:4])}")
    m = out["march_degree"]
    pairs = ", ".join(f"{r['true']:.1f}->{_fmt(r['est'], nd=2)}" for r in m["rows"])
    print(f"   march degree from video: Spearman {_fmt(m['spearman'], nd=3)} over {m['n'] - m['n_refused']} clips "
          f"(true -> est: {pairs}; None = not read as march, counted 0)")
    return out


def body_gait(items: list[dict], args: argparse.Namespace) -> dict:
    """Section 5: body and gait of every real clip (3-D, as rendered) and of the walker, in hip-head units."""
    from vision_motion.model import DEFAULT_HIP_AMPLITUDES
    from vision_motion.walker import sample_params, simulate_walker

    per_clip: dict[str, dict] = {}
    for it in items:
        if it["kind"] != "real":
            continue
        key = f"{it['source']}/{it['true']}"
        c = per_clip.setdefault(it["path"], {"key": key, "periods": []})
        p = it.get("result", {}).get("period_s")
        if p:
            c["periods"].append(float(p))
    groups: dict[str, list[dict]] = {}
    for path, c in per_clip.items():
        m = prepared_motion(path, args)
        s = ev.body_gait_stats(m.joints3d, m.fps)
        if c["periods"]:
            s["cadence_hz"] = 1.0 / float(np.median(c["periods"]))
        groups.setdefault(c["key"], []).append(s)
    real = {k: ev.summarise_stats(v) for k, v in sorted(groups.items())}
    cadences = {k: [r["cadence_hz"] for r in v if "cadence_hz" in r] for k, v in sorted(groups.items())}
    walker: dict = {}
    for style in STYLES4:
        mdeg = 1.0 if style == "march" else 0.0
        rows = []
        for seed in range(args.population):
            p = sample_params(style, seed, hip_amplitude=DEFAULT_HIP_AMPLITUDES.get(style))  # as the built-in model's population
            mo = simulate_walker(style, cycles=3.0, fps=args.fps, march_degree=mdeg, params=p)
            rows.append({**ev.body_gait_stats(mo.joints3d, mo.fps), "cadence_hz": p.cadence_hz})
        p = sample_params(style)
        mo = simulate_walker(style, cycles=3.0, fps=args.fps, march_degree=mdeg, params=p)
        walker[style] = {"canonical": {**ev.body_gait_stats(mo.joints3d, mo.fps), "cadence_hz": p.cadence_hz},
                         "population": ev.summarise_stats(rows)}
    keys = ("shoulder_width_hh", "trunk_hh", "neck_head_hh", "upper_arm_hh", "forearm_hh", "thigh_hh", "shank_hh",
            "arm_swing_hh", "step_width_hh", "cadence_hz", "speed_hh_per_s", "hip_head_m")
    print("\n5. body and gait (hip-head units, cadence in Hz; real: mean and min-max over clips; walker: canonical and "
          f"its {args.population}-member population's min-max)")
    cols = [(k, s) for k, s in real.items()] + [(f"walker/{st}", w) for st, w in walker.items()]
    print(f"   {'measure':16s}" + "".join(f"{k[:17]:>18s}" for k, _ in cols))
    print(f"   {'n clips':16s}" + "".join(f"{(s.get('shoulder_width_hh', {}).get('n', 0) if not k.startswith('walker') else args.population):>18}"
                                       for k, s in cols))
    for q in keys:
        cells = []
        for k, s in cols:
            if k.startswith("walker"):
                c, pop = s["canonical"], s["population"]
                cells.append(f"{c[q]:.2f} {pop[q]['min']:.2f}-{pop[q]['max']:.2f}" if q in pop else "-")
            else:
                cells.append(f"{s[q]['mean']:.2f} {s[q]['min']:.2f}-{s[q]['max']:.2f}" if q in s else "-")
        print(f"   {q.replace('_hh', ''):16s}" + "".join(f"{c:>18s}" for c in cells))
    return {"real": real, "walker": walker, "population_seeds": args.population, "cadence_hz_clips": cadences}


def targets(real: dict, cal: dict, sweep: dict, loso: dict) -> dict:
    """Each issue-12 target with the measured figure of the built-in model."""
    def g(k: str, f: str):
        return real.get(k, {}).get(f)

    wr = real.get("all mocap/walk+run", {})
    walk_rows = [v for k, v in real.items() if k.endswith("/walk") and not k.startswith("all")]
    out = {
        "four_style_accuracy_walks_runs": wr.get("accuracy"),
        "walk_as_march": g("all/walk", "rate") and g("all/walk", "rate").get("march"),
        "limp_as_limp": g("ucalgary/limp", "rate") and g("ucalgary/limp", "rate").get("limp"),
        "normal_as_walk": g("ucalgary/walk", "rate") and g("ucalgary/walk", "rate").get("walk"),
        "heading_rms_walk_deg": g("all/walk", "heading_rms_deg"),
        "heading_rms_run_deg": g("all/run", "heading_rms_deg"),
        "gain_45": {"walk": g("all/walk", "gain_45"), "run": g("all/run", "gain_45")},
        "runs_refused_at_45": g("all/run", "refused_at_45"),
        "ece": cal.get("all", {}).get("ece"), "wrong_with_p_ge_0.9": cal.get("all", {}).get("wrong_with_p_ge_0.9"),
        "interval_coverage_90": cal.get("all", {}).get("direction_interval_coverage"),
        "sweep_label_unchanged": sweep["factors"].get("all", {}).get("label_unchanged"),
        "sweep_direction_rms_deg": sweep["factors"].get("all", {}).get("direction_rms_deg"),
        "march_degree_spearman": sweep["march_degree"]["spearman"],
        "loso_limp_as_limp": loso.get("loso", {}).get("limp_as_limp"),
        "walk_sources": len(walk_rows),
    }
    print("\ntargets (issue 12) -- measured with the built-in model")
    for k, t in TARGETS.items():
        v = out.get(k)
        s = json.dumps(v) if isinstance(v, dict) else v if isinstance(v, str) else _fmt(v, nd=3)
        print(f"   {k:34s} target {t:>10s}   measured {s}")
    return out


# --------------------------------------------------------------------------- figure


def plot(out: dict, items: list[dict], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 3, figsize=(17, 9.5))
    real = {k: v for k, v in out["real"].items() if not k.startswith("all")}
    names = list(real)
    x = np.arange(len(names))
    ax[0, 0].bar(x - 0.2, [100 * real[k].get("accuracy", 0) for k in names], 0.4, color="0.6", label="right style")
    ax[0, 0].bar(x + 0.2, [100 * real[k].get("rate", {}).get("march", 0) for k in names], 0.4, color="tab:red", label="read as march")
    ax[0, 0].axhline(97, color="k", lw=0.8, ls="--")
    ax[0, 0].set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=7)
    ax[0, 0].set(ylabel="% of renderings with a pattern", title="1. four-style accuracy and walks read as march", ylim=(0, 100))
    ax[0, 0].legend(fontsize=7)
    colors = {"bandai_namco": "tab:blue", "cmu": "tab:orange", "biomechzoo": "tab:green", "ucalgary": "tab:purple"}
    for src, c in colors.items():
        sel = [it for it in items if it["kind"] == "real" and it["source"] == src and it.get("result", {}).get("direction_deg") is not None]
        ax[0, 1].scatter([it["direction"] + np.random.default_rng(1).uniform(-1.5, 1.5) for it in sel],
                         [it["result"]["direction_deg"] for it in sel], s=9, c=c, alpha=0.6, label=src)
    ax[0, 1].plot([-50, 50], [-50, 50], "k--", lw=0.8)
    ax[0, 1].set(xlabel="true direction (deg)", ylabel="estimated (deg)", title="1. heading of the real renderings")
    ax[0, 1].legend(fontsize=7)
    lo = out.get("loso", {})
    if "builtin" in lo:
        x = np.arange(2)
        ax[0, 2].bar(x - 0.2, [100 * lo["builtin"]["limp_as_limp"], 100 * lo["builtin"]["walk_as_walk"]], 0.4, label="built-in")
        ax[0, 2].bar(x + 0.2, [100 * lo["loso"]["limp_as_limp"], 100 * lo["loso"]["walk_as_walk"]], 0.4, label="+ real UCalgary (LOSO)")
        ax[0, 2].set_xticks(x, ["AR/AL -> limp", "N -> walk"])
        ax[0, 2].axhline(85, color="k", lw=0.8, ls="--")
        ax[0, 2].legend(fontsize=7)
    ax[0, 2].set(ylim=(0, 100), ylabel="%", title="3. UCalgary limps and normal gait")
    fs = {k: v for k, v in out["sweep"]["factors"].items() if not k.startswith("style") and k != "all"}
    ax[1, 0].bar(range(len(fs)), [100 * v["label_unchanged"] for v in fs.values()], color="0.6")
    ax[1, 0].axhline(98, color="k", lw=0.8, ls="--")
    ax2 = ax[1, 0].twinx()
    ax2.plot(range(len(fs)), [v["direction_rms_deg"] for v in fs.values()], "o-", c="tab:red")
    ax2.set_ylabel("direction RMS (deg, red)")
    ax[1, 0].set_xticks(range(len(fs)), list(fs), rotation=30, ha="right", fontsize=7)
    ax[1, 0].set(ylim=(0, 100), ylabel="label unchanged %", title="4. walker sweep")
    md = out["sweep"]["march_degree"]["rows"]
    ax[1, 1].scatter([r["true"] for r in md], [r["est"] if r["est"] is not None else 0.0 for r in md], c="tab:purple")
    ax[1, 1].plot([0, 1], [0, 1], "k--", lw=0.8)
    ax[1, 1].set(xlabel="true march degree", ylabel="estimated (None = 0)",
                 title=f"4. march degree, Spearman {out['sweep']['march_degree']['spearman']:.2f}")
    bg = out["body_gait"]
    qs = ("shoulder_width_hh", "arm_swing_hh", "step_width_hh", "thigh_hh", "shank_hh")
    rk = [k for k in bg["real"] if k.endswith("/walk")]
    for j, k in enumerate(rk):
        ax[1, 2].errorbar(np.arange(len(qs)) + 0.1 * j, [bg["real"][k][q]["mean"] for q in qs],
                          yerr=[[bg["real"][k][q]["mean"] - bg["real"][k][q]["min"] for q in qs],
                                [bg["real"][k][q]["max"] - bg["real"][k][q]["mean"] for q in qs]], fmt="o", ms=4, label=k)
    w = bg["walker"]["walk"]["population"]
    ax[1, 2].errorbar(np.arange(len(qs)) - 0.15, [bg["walker"]["walk"]["canonical"][q] for q in qs],
                      yerr=[[bg["walker"]["walk"]["canonical"][q] - w[q]["min"] for q in qs], [w[q]["max"] - bg["walker"]["walk"]["canonical"][q] for q in qs]],
                      fmt="s", c="k", ms=5, label="walker (population range)")
    ax[1, 2].set_xticks(range(len(qs)), [q.replace("_hh", "") for q in qs], fontsize=7)
    ax[1, 2].set(ylabel="hip-head units", title="5. body and gait of real walks vs the walker")
    ax[1, 2].legend(fontsize=6)
    fig.text(0.01, 0.005, " | ".join(v.split(":")[0] for v in CREDITS.values()) + ". Full credits in the JSON.", fontsize=6)
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(png, dpi=100)
    plt.close(fig)


# --------------------------------------------------------------------------- entry point


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", type=Path, default=SHARED, help="folder holding mocap/ and gait/ (default ../shared)")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "eval_generalisation")
    ap.add_argument("--quick", action="store_true", help="2 clips per mocap source, 3 UCalgary subjects, 3 directions, a small sweep")
    ap.add_argument("--directions", type=float, nargs="+", default=None,
                    help="directions of every mocap clip (UCalgary: cycled over its trials, --ucal-views per trial); "
                         "default -45 -20 0 20 45 (--quick: -45 0 45)")
    ap.add_argument("--elevations", type=float, nargs="+", default=[0.0, 10.0, 20.0])
    ap.add_argument("--ucal-views", type=int, default=1, help="renderings per UCalgary trial (directions and elevations cycled)")
    ap.add_argument("--fps", type=float, default=30.0, help="frame rate of the renderings (every k-th recorded frame)")
    ap.add_argument("--max-seconds", type=float, default=4.0, help="render the middle S seconds of each clip")
    ap.add_argument("--sweep-seconds", type=float, default=3.5, help="length of the sweep's walker clips (at least 3 cycles)")
    ap.add_argument("--size", type=lambda t: tuple(int(v) for v in t.lower().split("x")), default=(640, 480))
    ap.add_argument("--noise", type=float, default=0.0, help="sensor noise of the renderings (8-bit levels)")
    ap.add_argument("--population", type=int, default=40, help="seeded walker population members per style in section 5")
    ap.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    if args.directions is None:
        args.directions = [-45.0, 0.0, 45.0] if args.quick else [-45.0, -20.0, 0.0, 20.0, 45.0]
    if args.quick:
        args.population = 8
    w, h = args.size
    args.cache = args.out / "cache" / f"s{w}x{h}_n{args.noise:g}_f{args.fps:g}_t{args.max_seconds:g}_w{args.sweep_seconds:g}"
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    missing = [p for p in (args.shared / "mocap", args.shared / "gait") if not p.is_dir()]
    if missing:
        print(f"error: data folder not found: {', '.join(map(str, missing))}", file=sys.stderr)
        return 2
    from vision_motion._io import save_json
    from vision_motion.model import default_model

    t_start = time.perf_counter()
    _quiet_library()
    args.out.mkdir(parents=True, exist_ok=True)
    print("Data credits:\n  " + "\n  ".join(CREDITS.values()), flush=True)
    t0 = time.perf_counter()
    default_model()  # built (and cached on disk) once, before the workers load it
    print(f"built-in model ready in {time.perf_counter() - t0:.1f} s", flush=True)
    real = real_items(args)
    print(f"{len(real)} real renderings ({len({it['clip'] for it in real})} clips, {len({it['subject'] for it in real})} subjects)", flush=True)
    hold_out(real, args)
    process(real, args, "real")
    out: dict = {"credits": CREDITS, "targets_issue_12": TARGETS}
    out["real"] = section_real(real)
    print_real(out["real"])
    out["calibration"] = calibration(real)
    out["loso"] = loso_ucalgary(real, args)
    out["body_gait"] = body_gait(real, args)
    cad = walker_ranges(out["body_gait"])
    out["sweep_cadence_hz"] = cad
    sweep = sweep_items(args, cad)
    print(f"\n{len(sweep)} walker sweep renderings (cadence ranges, 5-95 % of the real clips of section 5: "
          + ", ".join(f"{k} {a:.2f}-{b:.2f} Hz" for k, (a, b) in cad.items()) + ")", flush=True)
    process(sweep, args, "sweep")
    out["sweep"] = sweep_summary(sweep)
    out["sweep_could_not_vary"] = ("step width (no parameter: it follows from the hip adduction curve and pelvis_half_width)",
                                   "per-joint curves (only the overall leg_amplitude / arm_amplitude scales)",
                                   "head size, foot length, body mass distribution (not modelled)")
    out["targets_measured"] = targets(out["real"], out["calibration"], out["sweep"], out["loso"])
    keep = ("tag", "source", "subject", "clip", "content", "true", "direction", "elevation", "kind", "factor_value", "march_degree", "error",
            "held_out")
    out["renderings"] = [{**{k: it[k] for k in keep if k in it}, "result": it.get("result"), "info": it.get("info")} for it in real + sweep]
    out["seconds"] = time.perf_counter() - t_start
    cpu = {k: float(sum((it.get("info") or {}).get(k, 0.0) for it in real + sweep)) for k in ("render_cpu_s", "track_cpu_s")}
    cpu["analyse_cpu_s"] = float(sum(it.get("result", {}).get("cpu_s", 0.0) for it in real + sweep))
    out["cpu_seconds"] = cpu  # render/track: as recorded in the cache when the tracks were made
    out["settings"] = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    name = "eval_generalisation" + ("_quick" if args.quick else "")
    print("\nwrote", save_json(args.out / f"{name}.json", out))
    plot(out, real, args.out / f"{name}.png")
    print("wrote", args.out / f"{name}.png")
    print(f"total {out['seconds']:.0f} s wall; CPU of the workers (render/track as recorded in the cache): " + ", ".join(f"{k} {v:.0f}" for k, v in cpu.items()))
    print("Data credits:\n  " + "\n  ".join(CREDITS.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
