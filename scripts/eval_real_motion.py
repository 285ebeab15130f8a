"""Real human motion (BVH motion capture) through the whole pipeline: issue 7 "What it must show".

Data credits (keep them with any output): Bandai-Namco Research Motion Dataset, CC BY-NC 4.0, Kobayashi et al.,
"Motion Capture Dataset for Practical Use of AI-based Motion Editing and Stylization", arXiv:2306.08861 (2023);
CMU Graphics Lab Motion Capture Database: "The data used in this project was obtained from mocap.cs.cmu.edu. The
database was created with funding from NSF EIA-0196217."

Renderings (``vision_motion.render.plan_motion_clip``, perspective camera, the subject translating as recorded,
occlusion by the body): every straight walk and run of ../shared/mocap (walk/, run/) turned to each direction of
--directions (-45..45, + = toward the camera); the real walks time-warped into limps (below) at --limp-directions;
the diagonal and turning clips of other/ at their recorded heading (``direction=None``) and turned so that their
mean travel is at 0 and 30 degrees. ``--source video`` (default): each is rendered to mp4, tracked
(``track_video(min_fraction_visible=0)``, raw tracks cached under ``<out>/tracks_*``) and filled by
``vision_motion.pipeline.load_trajectories`` (the tracker's recoverability check, markers hidden for long stretches
rebuilt from gait symmetry, remaining gaps interpolated); ``--source truth``: the projected 3-D points (no
tracking). Patterns: ``make_pattern`` aligned to the built-in model's prototypes (``pipeline.alignment_reference``).

Sections (tables printed, JSON + PNG in <out>):

a. walk vs run: (i) synthetic prototypes only: ``default_model()`` (4 styles; walk-vs-run = larger of D_walk,
   D_run) and its synthetic training set restricted to walk and run; (ii) real prototypes, leave-one-clip-out
   (``MorphableModel.fit(patterns, labels, params, prototypes=mask)`` on the OTHER clips). Prototype choices
   compared (fixed in advance, nothing tuned on the held-out clip): all directions as prototypes, or only the
   directions in --proto-directions as prototypes (the other directions train the direction network); sigma
   from --sigmas. Accuracy, confusion, smallest D_k margin (D_true - D_other). Every variant twice: with the
   model's cadence prior (default; D_k combined with a per-class Gaussian on log period_s, see
   ``MorphableModel``) and, from the same fit, "[no cadence prior]" (periods unknown: D_k of eq. 10 alone).
a2. diagnostic: the synthetic-prototype models at other exponents w of the cadence likelihood (--cadence-weights;
   measured on these same clips, so not a held-out choice of w).
a3. the same models with w chosen by nested leave-one-clip-out: for each held-out clip, w from --nested-weights
   maximising the mean log-probability of the true class on the other clips (the held-out clip never chooses its w);
   also by the one-standard-error rule (smallest w within one SE of the best).
b. heading: the direction estimate of the straight walks (RMS, bias; target <= 5 deg) with the built-in model and
   the real-prototype LOO model; the other/ clips: the estimate against the truth from
   ``vision_motion.bvh.estimate_heading`` on the rendered 3-D motion (travel and body facing, converted to
   "degrees toward the camera"; target: within 10 deg). The built-in model averages each estimate with the one of
   the mirror-image body (``model.mirror_body``; ``DEFAULT_MIRROR_STYLES``); diagnostics: the same model without that
   average (before), the built-in training set refitted with its network examples (not its prototypes) spanning
   +-D deg (--example-directions, against the shrinkage at +-45) or with --diag-population members per style.
c. limp: cycles of each real walk found by ``make_pattern`` on its projected truth at direction 0 (phase
   p(t) = (t - start_frame) / period_frames, start_frame = phase 0 of the walker reference = the warp's fixed
   point); the 3-D joints resampled in time, joints_limp(t) = joints(start + period * limp_warp(p(t))) (linear
   interpolation; frames outside the clip clamped). Classified by the built-in model (limp vs walk), and by a real
   model (real walks + warped walks as prototypes, leave-one-clip-out over the source walk).
d. morph: a MorphableModel with the real walk and the real run (dataset-2 normal, direction 0) as its only two
   prototypes, ``vision_motion.morph.write_morph`` at 50/50 -> <out>/morph_real_walk_run.mp4.
e. baselines on the same real data and the same leave-one-clip-out folds: scikit-learn SVC on flattened patterns,
   tslearn DTW 1-NN, least-squares weights + D_k (as scripts/compare_baselines.py), beside the MSRM model.

Usage: .venv/bin/python scripts/eval_real_motion.py [--quick] [--source video|truth] [--jobs 2]
"""
from __future__ import annotations

import argparse
import copy
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from vision_motion.evaluation import (REAL_CLASSES, REAL_CREDITS, REAL_MORPH_CLIPS, direction_stats, heading_floor, heading_truth,
                                      label_rows, leave_one_clip_out, limp_motion, load_json, plan_real_clip, pyplot, real_motion_args,
                                      real_motion_items, rendering_tag, save_json, score_rows, summarise_labels, summarise_rows)

# --------------------------------------------------------------------------- renderings


def make_tracks(job: tuple[dict, dict]) -> tuple[str, dict]:
    """Render + track one item (worker). Writes the raw tracks and a JSON beside them in the cache."""
    it, a = job
    args = argparse.Namespace(**a)
    from vision_motion import containers, read_bvh
    from vision_motion.containers import Trajectories
    from vision_motion.errors import VisionMotionError

    cache = Path(args.cache)
    npz, js = cache / f"{it['tag']}.tracks.npz", cache / f"{it['tag']}.json"
    if npz.is_file() and js.is_file() and not args.no_cache:
        return it["tag"], {}
    info: dict = {}
    try:
        motion = read_bvh(Path(args.mocap) / it["clip"], head_offset_m=args.head_offset)
        if it["kind"] == "limp":
            motion, li = limp_motion(motion, args)
            info.update(li)
        label = it["true"] if it["true"] in ("walk", "run", "limp") else None
        clip = plan_real_clip(motion, label, it["direction"], args)
        info.update(heading_truth(clip))
        w, h = args.size
        if args.source == "truth":
            px, _ = clip.camera.project(np.asarray(clip.motion.joints3d))
            traj = Trajectories(points=px, visible=np.ones(px.shape[:2], bool), fps=float(motion.fps), frame_size=(w, h))
        else:
            from vision_motion.render import clip_paths, load_clip_truth, write_clip
            from vision_motion.tracking import track_video

            with tempfile.TemporaryDirectory(prefix="eval_real_motion_") as tmp:
                video = clip_paths(Path(tmp) / f"{it['tag']}.mp4")["video"]
                t0 = time.perf_counter()
                write_clip(video, clip)
                info["render_s"] = time.perf_counter() - t0
                truth = load_clip_truth(video)
                t0 = time.perf_counter()
                traj = track_video(video, min_fraction_visible=0)
                info["track_s"] = time.perf_counter() - t0
            seen = traj.visible & truth["visible"]
            err = np.linalg.norm(traj.points - truth["points2d"], axis=2)[seen]
            info.update(track_median_px=float(np.median(err)) if err.size else None,
                        truth_visible_fraction=float(truth["visible"].mean()), tracked_visible_fraction=float(traj.visible.mean()),
                        never_seen=[int(m) for m in np.flatnonzero(~traj.visible.any(axis=0))])
        cache.mkdir(parents=True, exist_ok=True)
        containers.save(npz, traj)
    except VisionMotionError as exc:
        info["error"] = f"render/track: {exc}"
    save_json(js, info)
    return it["tag"], info


def collect_tracks(its: list[dict], args: argparse.Namespace) -> None:
    a = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    jobs = [(it, a) for it in its]
    t0 = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            for k, (tg, _) in enumerate(ex.map(make_tracks, jobs), 1):
                print(f"[{k}/{len(jobs)} {time.perf_counter() - t0:6.0f}s] {tg}", flush=True)
    else:
        for k, job in enumerate(jobs, 1):
            tg, _ = make_tracks(job)
            print(f"[{k}/{len(jobs)} {time.perf_counter() - t0:6.0f}s] {tg}", flush=True)


# --------------------------------------------------------------------------- patterns


def load_patterns(its: list[dict], args: argparse.Namespace, reference) -> None:
    """Fill ``it["pattern"]`` (or ``it["error"]``) from the cached tracks, through pipeline.load_trajectories."""
    from vision_motion import containers, symmetry
    from vision_motion.errors import VisionMotionError
    from vision_motion.pipeline import load_trajectories
    from vision_motion.preprocess import make_pattern

    for it in its:
        npz, js = args.cache / f"{it['tag']}.tracks.npz", args.cache / f"{it['tag']}.json"
        info = load_json(js) if js.is_file() else {"error": "not rendered"}
        it.update(info)
        if "error" in info:
            continue
        try:
            raw = containers.load(npz, "trajectories")
            if args.source == "video":
                symmetry.check_recoverable(raw, source=it["tag"])
            traj = load_trajectories(npz)
            pat = make_pattern(traj, reference=reference)
        except VisionMotionError as exc:
            it["error"] = f"pattern: {exc}"
            continue
        d = it["direction"] if it["direction"] is not None else (it.get("facing_toward_camera_deg") or 0.0)
        it["pattern"] = pat.replace(label=it["true"], params={"direction_deg": float(d), "azimuth_deg": float(d), "elevation_deg": float(args.elevation)})
        it.update(frames_used=pat.meta.get("frames_used"), period_frames=pat.meta.get("period_frames"), period_s=pat.period_s,
                  mirrored=pat.meta.get("mirrored"))
        if it["kind"] == "other":  # truth over the frames the pattern used (turns: the heading changes along the clip)
            from vision_motion import read_bvh

            clip = plan_real_clip(read_bvh(args.mocap / it["clip"], head_offset_m=args.head_offset), None, it["direction"], args)
            it.update(heading_truth(clip, tuple(pat.meta["frames_used"])))


# --------------------------------------------------------------------------- scoring


NOCAD = " [no cadence prior]"


def with_nocad(m, pats, res):
    """Also analyse ``pats`` without the cadence prior (periods unknown), into ``r["nocad"]``; returns ``res``."""
    res = [dict(r) for r in res]
    for r, r0 in zip(res, m.analyse_batch(pats, periods=[None] * len(pats))):
        r["nocad"] = r0
    return res


def table(title: str, named: dict[str, dict], classes=REAL_CLASSES) -> None:
    print(f"\n{title}")
    head = " ".join(f"{t}->{p}" for t in classes for p in classes)
    print(f"{'model':58s} {'n':>4s} {'fail':>4s} {'acc %':>6s} {'min margin':>10s}  confusion ({head})")
    for name, s in named.items():
        conf = " ".join(f"{s['confusion'][t][p]:d}" for t in classes for p in classes) if "confusion" in s else "-"
        print(f"{name:58s} {s['n']:4d} {s['n_no_pattern']:4d} {100 * s.get('accuracy', float('nan')):6.1f} "
              f"{s.get('smallest_margin', float('nan')):10.3f}  {conf}")


def dstr(d) -> str:
    return "rec" if d is None else f"{d:+.0f}"


def real_fit_predict(sigma: float, proto_dirs, classes=REAL_CLASSES):
    """MSRM model on the training items (prototypes: directions in ``proto_dirs``, all if None) and, with the same
    fit, least-squares weights + D_k (compare_baselines' "LS weights" row)."""
    def run(train, test):
        from vision_motion.model import MorphableModel
        from vision_motion.recognition import decide, discrimination

        mask = [proto_dirs is None or it["direction"] in proto_dirs for it in train]
        m = MorphableModel(sigma=sigma).fit([it["pattern"] for it in train], prototypes=mask)
        pats = [it["pattern"] for it in test]
        res = with_nocad(m, pats, m.analyse_batch(pats))
        C = m.weights(pats, "ls")
        Cr = m.weights(m.prototype_points_, "ls")
        D, cl = discrimination(C, Cr, m.labels_, sigma, m.classes_)
        lab = decide(D, cl)
        for r, d, lb in zip(res, D, lab):
            r["ls"] = {"label": lb, "scores": {k: float(v) for k, v in zip(cl, d)}}
        return res
    return run


def mixed_fit_predict(sigma: float, proto_dirs, syn_pats, syn_proto):
    """The synthetic walk/run training set (its prototypes) plus the real training clips (prototypes at ``proto_dirs``)."""
    def run(train, test):
        from vision_motion.model import MorphableModel

        mask = list(syn_proto) + [it["direction"] in proto_dirs for it in train]
        m = MorphableModel(sigma=sigma).fit(list(syn_pats) + [it["pattern"] for it in train], prototypes=mask)
        pats = [it["pattern"] for it in test]
        return with_nocad(m, pats, m.analyse_batch(pats))
    return run


def cadence_sweep(wr: list[dict], models: dict, weights, nf: int) -> dict:
    """Diagnostic: walk vs run of the synthetic-prototype models at other exponents ``w`` of the cadence likelihood
    (``D_k L_k^w``; the models' default is ``MorphableModel.cadence_weight``). Measured on the evaluation clips
    themselves -- a w picked from this table would be tuned on the test set, so it is printed, not used."""
    out: dict = {}
    print("\na2. cadence weight w (D_k L_k^w) -- diagnostic on the same clips, not a held-out choice")
    print(f"{'model':40s} " + " ".join(f"{'w=' + format(w, 'g'):>14s}" for w in weights) + "   (acc % / min margin)")
    for name, m in models.items():
        cells = []
        for w in weights:
            mw = _with_weight(m, w)
            sm = summarise_rows(score_rows(wr, mw.analyse_batch([it["pattern"] for it in wr])), REAL_CLASSES, nf)
            out.setdefault(name, {})[f"{w:g}"] = {"accuracy": sm["accuracy"], "smallest_margin": sm["smallest_margin"]}
            cells.append(f"{100 * sm['accuracy']:6.1f}/{sm['smallest_margin']:+6.2f}")
        print(f"{name:40s} " + " ".join(f"{c:>14s}" for c in cells))
    return out


def _with_weight(m, w: float):
    """A shallow copy of the model ``m`` with the cadence exponent ``w``."""
    return copy.copy(m).set_params(cadence_weight=float(w))


def nested_cadence_weight(wr: list[dict], models: dict, grid, nf: int) -> dict:
    """Held-out choice of the cadence exponent ``w`` for the synthetic-prototype models: nested leave-one-clip-out.

    The models are fitted on synthetic patterns only; ``w`` is the one scalar chosen on real data. For each
    held-out clip, ``w`` is picked from the fixed ``grid`` by the mean log-probability of the true class
    (walk vs run, ``D'_true / (D'_walk + D'_run)``) on the OTHER clips, and the held-out clip is scored with it:
    no clip is scored with a ``w`` that saw it. Also with the one-standard-error rule (the smallest w whose mean over
    the other clips is within one standard error, over clips, of the best; added after the plain rule's result)."""
    pats = [it["pattern"] for it in wr]
    periods = [it["pattern"].period_s for it in wr]
    clips = np.array([it["clip"] for it in wr])
    y = np.array([REAL_CLASSES.index(it["true"]) for it in wr])
    out: dict = {}
    print("\na3. cadence weight w chosen by nested leave-one-clip-out (w from " + ",".join(f"{w:g}" for w in grid)
          + " maximising the mean log-probability of the true class on the other clips)")
    for name, m in models.items():
        D0 = np.array([[r["scores"][k] for k in m.classes_] for r in m.analyse_batch(pats, periods=[None] * len(pats))])
        jw = [m.classes_.index(k) for k in REAL_CLASSES]
        logp = {}
        for w in grid:
            Dw = _with_weight(m, w).combine_cadence(D0, periods)[:, jw]
            with np.errstate(divide="ignore"):
                logp[w] = np.log(np.maximum(Dw[np.arange(len(y)), y], 1e-300)) - np.log(Dw.sum(axis=1))
        for rule in ("max", "1se"):
            res: list[dict | None] = [None] * len(wr)
            chosen = {}
            for c in sorted(set(clips)):
                te = np.flatnonzero(clips == c)
                others = sorted(set(clips) - {c})
                per_clip = {w: np.array([np.mean(logp[w][clips == u]) for u in others]) for w in grid}
                best = max(grid, key=lambda w: float(np.mean(logp[w][clips != c])))
                if rule == "1se":   # the smallest w within one standard error (over clips) of the best mean over clips
                    best = max(grid, key=lambda w: float(per_clip[w].mean()))
                    se = float(per_clip[best].std(ddof=1) / np.sqrt(len(others)))
                    best = min(w for w in grid if per_clip[w].mean() >= per_clip[best].mean() - se)
                chosen[c] = float(best)
                Dw = _with_weight(m, best).combine_cadence(D0[te], [periods[i] for i in te])
                for i, d in zip(te, Dw):
                    res[i] = {"scores": {k: float(v) for k, v in zip(m.classes_, d)}, "label": m.classes_[int(np.argmax(d))]}
            sm = summarise_rows(score_rows(wr, res), REAL_CLASSES, nf)
            sm["chosen_w"] = chosen
            counts = {f"{w:g}": sum(1 for v in chosen.values() if v == w) for w in grid if any(v == w for v in chosen.values())}
            sm["chosen_w_counts"] = counts
            label = name if rule == "max" else name + ", one-SE rule"
            out[label] = sm
            lo, hi = sm["accuracy_ci95_clip_bootstrap"]
            print(f"  {label:38s} acc {100 * sm['accuracy']:5.1f} % (95 % clip bootstrap {100 * lo:.1f}-{100 * hi:.1f})  min margin {sm['smallest_margin']:+.3f}  confusion "
                  + " ".join(f"{sm['confusion'][t][p]:d}" for t in REAL_CLASSES for p in REAL_CLASSES) + f"  w chosen (folds): {counts}")
            if sm["errors"]:
                print(f"    wrong: {', '.join(sm['errors'])}")
    return out


def period_fit_predict(train, test):
    """Diagnostic: the label of the training pattern with the nearest gait period (seconds) -- the cadence that
    the normalisation to one 21-step cycle removes."""
    tp = np.array([it["pattern"].period_s for it in train])
    return [train[int(np.argmin(np.abs(tp - it["pattern"].period_s)))]["true"] for it in test]


def baseline_fit_predict(train, test):
    """scikit-learn SVC (RBF, standardised) on flattened patterns and tslearn DTW 1-NN, as compare_baselines."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from vision_motion.containers import N_STEPS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tslearn.neighbors import KNeighborsTimeSeriesClassifier
    Xtr = np.array([it["pattern"].points for it in train])
    ytr = np.array([it["true"] for it in train])
    Xte = np.array([it["pattern"].points for it in test])
    svc = make_pipeline(StandardScaler(), SVC()).fit(Xtr.reshape(len(Xtr), -1), ytr).predict(Xte.reshape(len(Xte), -1))
    dtw = KNeighborsTimeSeriesClassifier(n_neighbors=1, metric="dtw").fit(Xtr.reshape(len(Xtr), N_STEPS, -1), ytr)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pd = dtw.predict(Xte.reshape(len(Xte), N_STEPS, -1))
    return [{"svc": str(a), "dtw": str(b)} for a, b in zip(svc, pd)]


def evaluate(args: argparse.Namespace) -> dict:
    from vision_motion import default_model
    from vision_motion.model import DEFAULT_MIRROR_STYLES, MorphableModel, default_training_set
    from vision_motion.pipeline import alignment_reference

    t_start = time.perf_counter()
    its = real_motion_items(args)
    for it in its:
        it["tag"] = rendering_tag(it, args)
    collect_tracks(its, args)
    base = default_model()
    load_patterns(its, args, alignment_reference(base))
    ok = [it for it in its if "pattern" in it]
    print(f"\n{len(ok)} of {len(its)} renderings gave a pattern ({time.perf_counter() - t_start:.0f} s)")
    for it in its:
        if "pattern" not in it:
            print(f"  no pattern: {it['tag']}: {it['error'][:160]}")
    failed = lambda kind, true=None: sum(1 for it in its if it["kind"] == kind and "pattern" not in it and (true is None or it["true"] == true))  # noqa: E731
    out: dict = {"n_renderings": len(its), "n_patterns": len(ok),
                 "no_pattern": [{"item": it["tag"], "error": it["error"]} for it in its if "pattern" not in it]}

    # ---- a. walk vs run
    wr = [it for it in ok if it["kind"] == "straight"]
    nf = failed("straight")
    res_base = with_nocad(base, [it["pattern"] for it in wr], base.analyse_batch([it["pattern"] for it in wr]))
    rows = {"built-in model (synthetic; 4 styles, walk vs run = max D)": score_rows(wr, res_base)}
    four = [r["label"] == it["true"] for r, it in zip(res_base, wr)]
    pats, proto = default_training_set()
    keep = [i for i, p in enumerate(pats) if p.label in REAL_CLASSES]
    syn_wr = MorphableModel().fit([pats[i] for i in keep], prototypes=np.asarray(proto)[keep])
    res_syn = with_nocad(syn_wr, [it["pattern"] for it in wr], syn_wr.analyse_batch([it["pattern"] for it in wr]))
    rows["synthetic walk+run prototypes only"] = score_rows(wr, res_syn)
    variants = [(s, pd) for s in args.sigmas for pd in (None, tuple(args.proto_directions))]
    real_res = {}
    for sigma, pd in variants:
        name = f"real LOO: prototypes {'all directions' if pd is None else 'dirs ' + ','.join(f'{d:g}' for d in pd)}, sigma {sigma:g}"
        t0 = time.perf_counter()
        real_res[name] = leave_one_clip_out(wr, real_fit_predict(sigma, pd))
        rows[name] = score_rows(wr, real_res[name])
        print(f"{name}: {time.perf_counter() - t0:.0f} s", flush=True)
    name = f"synthetic walk+run prototypes + real LOO (dirs {','.join(f'{d:g}' for d in args.proto_directions)}), sigma {args.sigmas[0]:g}"
    t0 = time.perf_counter()
    real_res[name] = leave_one_clip_out(wr, mixed_fit_predict(args.sigmas[0], tuple(args.proto_directions), [pats[i] for i in keep], np.asarray(proto)[keep]))
    rows[name] = score_rows(wr, real_res[name])
    print(f"{name}: {time.perf_counter() - t0:.0f} s", flush=True)
    nocad = {"built-in model (synthetic; 4 styles, walk vs run = max D)": res_base, "synthetic walk+run prototypes only": res_syn, **real_res}
    for k, v in nocad.items():
        rows[k + NOCAD] = score_rows(wr, [r["nocad"] for r in v])
    a = {k: summarise_rows(v, REAL_CLASSES, nf) for k, v in rows.items()}
    a["built-in model (synthetic; 4 styles, walk vs run = max D)"]["four_class_accuracy"] = float(np.mean(four))
    a["built-in model (synthetic; 4 styles, walk vs run = max D)" + NOCAD]["four_class_accuracy"] = float(np.mean(
        [r["nocad"]["label"] == it["true"] for r, it in zip(res_base, wr)]))
    print("  four-class accuracy of the built-in model on these clips: "
          f"{100 * np.mean(four):.1f} % with the cadence prior, "
          f"{100 * a['built-in model (synthetic; 4 styles, walk vs run = max D)' + NOCAD]['four_class_accuracy']:.1f} % without")
    table("a. walk vs run on real clips (straight walks/runs, directions " + ",".join(f"{d:g}" for d in args.directions) + ")", a)
    for k, s in a.items():
        if s.get("errors"):
            print(f"  {k}: wrong: {', '.join(s['errors'])}")
    out["walk_vs_run"] = {"summary": a, "rows": rows}
    out["cadence_weight_sweep"] = cadence_sweep(wr, {"built-in model": base, "synthetic walk+run prototypes only": syn_wr},
                                                args.cadence_weights, nf)
    out["cadence_weight_nested"] = nested_cadence_weight(wr, {"built-in model": base, "synthetic walk+run prototypes only": syn_wr},
                                                         args.nested_weights, nf)

    # ---- e. baselines (same folds as the real LOO)
    main_real = f"real LOO: prototypes dirs {','.join(f'{d:g}' for d in args.proto_directions)}, sigma {args.sigmas[0]:g}"
    bl = leave_one_clip_out(wr, baseline_fit_predict)
    e = {"morphable model (MSRM + D_k), " + main_real[10:]: a[main_real],
         "morphable model (MSRM + D_k), " + main_real[10:] + NOCAD: a[main_real + NOCAD],
         "least-squares weights (eq. 8) + D_k, same prototypes": summarise_rows(score_rows(wr, [r["ls"] for r in real_res[main_real]]), REAL_CLASSES, nf),
         "scikit-learn SVC (RBF, standardised) on flattened patterns": summarise_labels(label_rows(wr, [r["svc"] for r in bl]), REAL_CLASSES, nf),
         "tslearn DTW 1-NN": summarise_labels(label_rows(wr, [r["dtw"] for r in bl]), REAL_CLASSES, nf),
         "cadence only: 1-NN on the pattern's period_s (NOT the paper's method)": summarise_labels(label_rows(wr, leave_one_clip_out(wr, period_fit_predict)), REAL_CLASSES, nf),
         "built-in model (synthetic prototypes only)": a["built-in model (synthetic; 4 styles, walk vs run = max D)"]}
    table("e. baselines on the same real data (walk vs run, leave-one-clip-out)", e)
    out["baselines"] = e

    # ---- b. heading
    walks = [it for it in wr if it["true"] == "walk"]
    b = {"built-in model": direction_stats(score_rows(walks, [r for r, it in zip(res_base, wr) if it["true"] == "walk"]))}
    for k, v in real_res.items():
        b[k] = direction_stats(score_rows(walks, [r for r, it in zip(v, wr) if it["true"] == "walk"]))
    per_dir = {}
    for d in args.directions:
        ee = [r["direction_deg"] - d for r, it in zip(res_base, wr) if it["true"] == "walk" and it["direction"] == d and r.get("direction_deg") is not None]
        per_dir[f"{d:+.0f}"] = {"n": len(ee), "mean_est_deg": float(np.mean(ee) + d) if ee else None}
    b["built-in model"]["per_direction"] = per_dir
    diag_models = {}
    nomirror = copy.copy(base).set_params(mirror_styles=[])  # before: the networks on the input alone (no mirror-image average)
    diag_models["built-in model without the mirror-image average (before)"] = nomirror
    for dmax in args.example_directions:       # diagnostic: the built-in training set with network examples to +-dmax
        pw, prw = default_training_set(dmax)
        diag_models[f"built-in training set, network examples to +-{dmax:g} deg (diagnostic)"] = \
            MorphableModel(mirror_styles=DEFAULT_MIRROR_STYLES).fit(pw, prototypes=prw)
    for pop in args.diag_population:           # diagnostic: more population members in the network examples
        pw, prw = default_training_set(population=pop)
        diag_models[f"built-in training set, {pop} population members per style (diagnostic)"] = \
            MorphableModel(mirror_styles=DEFAULT_MIRROR_STYLES).fit(pw, prototypes=prw)
    for key, wide in diag_models.items():
        rw = wide.analyse_batch([it["pattern"] for it in walks])
        b[key] = direction_stats(score_rows(walks, rw))
        b[key]["per_direction"] = {f"{d:+.0f}": float(np.mean([r["direction_deg"] for r, it in zip(rw, walks) if it["direction"] == d
                                                                and r.get("direction_deg") is not None] or [np.nan])) for d in args.directions}
    print("\nb. heading of the straight real walks from video (target RMS <= 5 deg)")
    print(f"{'model':58s} {'n':>4s} {'RMS':>6s} {'bias':>6s} {'RMS-bias':>8s} {'max':>6s} {'<=5deg':>6s}")
    for k, s in b.items():
        if s.get("n"):
            print(f"{k:58s} {s['n']:4d} {s['rms_deg']:6.1f} {s['bias_deg']:+6.1f} {s['rms_debiased_deg']:8.1f} {s['max_abs_deg']:6.1f} {100 * s['within_5_deg']:5.0f}%")
    print("  built-in model, mean estimate per rendered direction:", {k: None if v["mean_est_deg"] is None else round(v["mean_est_deg"], 1) for k, v in per_dir.items()})
    for k, s_ in b.items():
        if k in diag_models:
            print(f"  {k}, mean estimate per rendered direction:", {d: round(v, 1) for d, v in s_["per_direction"].items()})
    b["floor"] = heading_floor([(it, r) for it, r in zip(wr, res_base) if it["true"] == "walk"])
    print_heading_floor(b["floor"])
    oth = [it for it in ok if it["kind"] == "other"]
    res_o = base.analyse_batch([it["pattern"] for it in oth]) if oth else []
    diag = []
    print("\n   other/ clips: estimated direction vs truth (estimate_heading on the rendered 3-D motion; target within 10 deg)")
    print(f"   {'clip':48s} {'render':>6s} {'est':>6s} {'facing':>6s} {'travel':>6s} {'err(f)':>6s} {'err(t)':>6s} label")
    for it, r in zip(oth, res_o):
        est, fa, tr = r.get("direction_deg"), it.get("facing_toward_camera_deg"), it.get("travel_toward_camera_deg")
        row = {"clip": it["clip"], "render_direction": it["direction"], "est_deg": est, "facing_deg": fa, "travel_deg": tr,
               "travel_vs_facing_deg": it.get("travel_vs_facing_deg"), "heading_change_deg": it.get("heading_change_deg"), "label": r["label"],
               "err_facing": None if est is None or fa is None else est - fa, "err_travel": None if est is None or tr is None else est - tr}
        diag.append(row)
        f = lambda v: "   -  " if v is None else f"{v:+6.1f}"  # noqa: E731
        print(f"   {it['clip']:48s} {dstr(it['direction']):>6s} {f(est)} {f(fa)} {f(tr)} {f(row['err_facing'])} {f(row['err_travel'])} {r['label']}")
    for it in its:
        if it["kind"] == "other" and "pattern" not in it:
            print(f"   {it['clip']:48s} {dstr(it['direction']):>6s}  no pattern")
    ef = [abs(r["err_facing"]) for r in diag if r["err_facing"] is not None]
    et = [abs(r["err_travel"]) for r in diag if r["err_travel"] is not None]
    rng_ = [abs(r["err_facing"]) for r in diag if r["err_facing"] is not None and abs(r["facing_deg"]) <= max(abs(d) for d in args.directions)]
    b["other_clips"] = {"rows": diag, "within_10_facing": int(sum(x <= 10 for x in ef)), "within_10_travel": int(sum(x <= 10 for x in et)),
                        "n": len(diag), "n_no_pattern": failed("other"), "n_facing_in_range": len(rng_),
                        "within_10_facing_in_range": int(sum(x <= 10 for x in rng_))}
    print(f"   within 10 deg: {b['other_clips']['within_10_facing']}/{len(ef)} of body facing, {b['other_clips']['within_10_travel']}/{len(et)} of travel; "
          f"{failed('other')} renderings without pattern; facing inside the trained range (|facing| <= {max(abs(d) for d in args.directions):g}): "
          f"{b['other_clips']['within_10_facing_in_range']}/{len(rng_)} within 10 deg")
    out["heading"] = b

    # ---- c. limp
    lc = ("walk", "limp")
    limps = [it for it in ok if it["kind"] == "limp"]
    wl = [it for it in wr if it["true"] == "walk" and it["direction"] in args.limp_directions] + limps
    res_l = base.analyse_batch([it["pattern"] for it in wl])
    c = {"built-in model (walk vs limp = max D)": summarise_rows(score_rows(wl, res_l, lc), lc, failed("limp"))}
    c["built-in model (walk vs limp = max D)"]["four_class_labels"] = {t: {k: sum(1 for r, it in zip(res_l, wl) if it["true"] == t and r["label"] == k) for k in ("walk", "run", "limp", "march", "unknown")} for t in lc}
    if len({it["true"] for it in wl}) == 2:
        rl = leave_one_clip_out(wl, real_fit_predict(args.sigmas[0], None, lc))
        c["real walks + warped walks as prototypes, LOO over the source walk"] = summarise_rows(score_rows(wl, rl, lc), lc, failed("limp"))
    table("c. limp: real walks time-warped by footnote 3 (limp) vs unwarped (walk), directions " + ",".join(f"{d:g}" for d in args.limp_directions), c, lc)
    print("   built-in model 4-style labels:", c["built-in model (walk vs limp = max D)"]["four_class_labels"])
    out["limp"] = c

    # ---- f. body and gait beside the walker
    out["body_and_gait"] = body_and_gait(ok, args)

    # ---- d. morph
    out["morph"] = morph_real(ok, args)
    out["seconds"] = time.perf_counter() - t_start
    return out


def print_heading_floor(out: dict) -> None:
    """Print the heading floor of :func:`vision_motion.evaluation.heading_floor` (nothing when it has too few rows)."""
    if "rms_deg" not in out:
        return
    print("\n   heading floor of the built-in model (straight walks): RMS %.2f deg; per-direction bias removed (lower bound, "
          "uses the truth) %.2f deg; affine recalibration fitted on the other clips (LOO) %.2f deg"
          % (out["rms_deg"], out["per_direction_bias_removed_rms_deg"], out["affine_recalibration_loo_rms_deg"]))
    print(f"   {'clip':44s} {'RMS':>5s} {'gain':>5s} {'offset':>6s}   (est = gain * true + offset over its directions)")
    for c, v in out["clips"].items():
        print(f"   {c:44s} {v['rms_deg']:5.1f} {v['gain']:5.2f} {v['offset_deg']:+6.1f}")


def body_and_gait(ok: list[dict], args: argparse.Namespace) -> dict:
    """f. The real clips' body proportions and gait measures beside the synthetic walker's (what the built-in prototypes
    assume). 3-D: shoulder-to-shoulder and hip-to-knee / knee-to-ankle distances in hip-head units, from the BVH
    joints. From the patterns at the rendered direction nearest 0 (hip-head units): x-range of the wrist over the cycle (arm swing), the
    mean elbow angle, the largest knee angle, the trunk lean (head ahead of the hip)."""
    from vision_motion import read_bvh
    from vision_motion.markers import MARKER_INDEX as I
    from vision_motion.walker import body_joints, walker_pattern

    def body(j: np.ndarray) -> dict:
        hh = float(np.linalg.norm(j[:, I["head"]] - j[:, I["hip"]], axis=1).mean())
        dist = lambda a, b: float(np.linalg.norm(j[:, I[a]] - j[:, I[b]], axis=1).mean()) / hh  # noqa: E731
        return {"shoulder_width_hh": dist("left_shoulder", "right_shoulder"),
                "thigh_hh": 0.5 * (dist("left_knee", "hip") + dist("right_knee", "hip")),
                "shank_hh": 0.5 * (dist("left_knee", "left_ankle") + dist("right_knee", "right_ankle"))}

    def angle(p: np.ndarray, a: str, b: str, c: str) -> np.ndarray:
        u, v = p[:, I[b]] - p[:, I[a]], p[:, I[c]] - p[:, I[b]]
        cos = (u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    def gait(p: np.ndarray) -> dict:
        return {"wrist_x_range_hh": float(np.ptp(p[:, I["left_wrist"], 0])),
                "elbow_angle_mean_deg": float(angle(p, "left_shoulder", "left_elbow", "left_wrist").mean()),
                "knee_angle_max_deg": float(angle(p, "hip", "left_knee", "left_ankle").max()),
                "trunk_lean_deg": float(np.degrees(np.arctan2(p[:, I["head"], 0], p[:, I["head"], 1])).mean())}

    d0 = min(args.directions, key=abs)
    rows: dict = {}
    for label in REAL_CLASSES:
        its0 = [it for it in ok if it["kind"] == "straight" and it["true"] == label and it["direction"] == d0]
        if not its0:
            continue
        real_b = [body(np.asarray(read_bvh(args.mocap / it["clip"], head_offset_m=args.head_offset).joints3d)) for it in its0]
        real_g = [gait(np.asarray(it["pattern"].points)) for it in its0]
        syn_b = body(body_joints(label, np.linspace(0.0, 1.0, 50, endpoint=False)))
        syn_g = gait(np.asarray(walker_pattern(label, azimuth=d0).points))
        for k in list(syn_b) + list(syn_g):
            vals = np.array([r[k] for r in (real_b if k in syn_b else real_g)])
            rows[f"{label}: {k}"] = {"real_mean": float(vals.mean()), "real_min": float(vals.min()), "real_max": float(vals.max()),
                                     "walker": float((syn_b if k in syn_b else syn_g)[k]), "n_clips": int(len(vals))}
    print(f"\nf. body and gait of the real clips (direction {d0:+g}) beside the synthetic walker the built-in prototypes come from")
    print(f"   {'measure':34s} {'real mean':>9s} {'real range':>15s} {'walker':>7s}")
    for k, v in rows.items():
        print(f"   {k:34s} {v['real_mean']:9.3f} {v['real_min']:7.3f}..{v['real_max']:<7.3f} {v['walker']:7.3f}")
    return rows


def morph_real(ok: list[dict], args: argparse.Namespace) -> dict:
    from vision_motion.model import MorphableModel
    from vision_motion.morph import write_morph

    pick = {}
    for clip in REAL_MORPH_CLIPS:
        cands = [it for it in ok if it["clip"] == clip and it["kind"] == "straight"]
        cands.sort(key=lambda it: abs(it["direction"]))
        if cands:
            pick[clip] = cands[0]
    if len(pick) < 2:
        print("\nd. morph: the two clips gave no pattern")
        return {"error": "no patterns"}
    w, r = pick[REAL_MORPH_CLIPS[0]], pick[REAL_MORPH_CLIPS[1]]
    m = MorphableModel().fit([w["pattern"], r["pattern"]], names=["real_walk", "real_run"])
    path = args.out / "morph_real_walk_run.mp4"
    period_s = 0.5 * (w["pattern"].period_s + r["pattern"].period_s)
    info = write_morph(path, m, {"real_walk": 0.5, "real_run": 0.5}, period_s=period_s)
    info.update(walk=f"{w['clip']} @ {w['direction']:+.0f}", run=f"{r['clip']} @ {r['direction']:+.0f}", period_s=period_s)
    print(f"\nd. morph: 50/50 {info['walk']} + {info['run']} -> {info['video']} ({info['n_frames']} frames, period {period_s:.2f} s, "
          f"naturalness {info.get('naturalness')})")
    return info


# --------------------------------------------------------------------------- figure and entry point


def plot(out: dict, png: Path, args: argparse.Namespace) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    rows = out["walk_vs_run"]["rows"]
    names = list(rows)
    for k, name in enumerate(names[:4]):
        rr = rows[name]
        for t, c in zip(REAL_CLASSES, ("tab:blue", "tab:red")):
            sel = [r for r in rr if r["true"] == t]
            axes[0].scatter(np.array([r["direction_deg"] for r in sel]) + 2.0 * (k - 1.5), [r["margin"] for r in sel], c=c,
                            marker="os^v"[k], s=14, alpha=0.7, label=f"{name[:34]} / {t}" if t == "walk" or k == 0 else None)
    axes[0].axhline(0, color="k", lw=0.8)
    axes[0].set(xlabel="rendered direction (deg)", ylabel="D_true - D_other", title="a. walk vs run margin (blue walk, red run)")
    axes[0].legend(fontsize=6)
    walks = [r for r in rows[names[0]] if r["true"] == "walk" and r.get("direction_est_deg") is not None]
    axes[1].scatter([r["direction_deg"] for r in walks], [r["direction_est_deg"] for r in walks], s=14, label="built-in model")
    axes[1].plot([-50, 50], [-50, 50], "k--", lw=0.8)
    for r in out["heading"]["other_clips"]["rows"]:
        if r["est_deg"] is not None and r["facing_deg"] is not None:
            axes[1].scatter(r["facing_deg"], r["est_deg"], marker="x", c="tab:green", s=24)
    h = out["heading"]["built-in model"]
    axes[1].set(xlabel="true direction (deg; x: other/ clips, body facing)", ylabel="estimated (deg)",
                title=f"b. heading, straight walks RMS {h.get('rms_deg', float('nan')):.1f} deg")
    c = out["limp"]
    labels = list(c)
    axes[2].bar(range(len(labels)), [100 * c[k].get("accuracy", 0) for k in labels], color="0.6")
    axes[2].set_xticks(range(len(labels)), [k[:30] for k in labels], fontsize=7)
    axes[2].set(ylim=(0, 100), ylabel="walk vs limp accuracy %", title="c. limp (footnote-3 warp of real walks)")
    a = out["walk_vs_run"]["summary"]
    fig.suptitle(f"{args.source}: {out['n_patterns']} of {out['n_renderings']} renderings gave a pattern; walk vs run accuracy: "
                 + "; ".join(f"{k[:40]} {100 * v.get('accuracy', float('nan')):.0f}%" for k, v in list(a.items())[:4]), fontsize=8)
    fig.text(0.01, 0.01, REAL_CREDITS, fontsize=6)
    fig.tight_layout(rect=(0, 0.04, 1, 0.94))
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = real_motion_args(argv, description=__doc__.splitlines()[0])
    if not args.mocap.is_dir():
        print(f"error: mocap folder not found: {args.mocap}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    out = evaluate(args)
    out["credits"] = REAL_CREDITS
    out["settings"] = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    name = f"eval_real_motion_{args.source}{'_quick' if args.quick else ''}"
    print("\nwrote", save_json(args.out / f"{name}.json", out))
    plot(out, args.out / f"{name}.png", args)
    print("wrote", args.out / f"{name}.png")
    print(REAL_CREDITS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
