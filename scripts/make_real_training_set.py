"""Real training patterns of the built-in model: ``vision_motion/model/data/training_real.npz`` from ../shared.

Only sources whose licence allows shipping them: CMU subjects 07 (walks) and 09 (run) ("The data used in this project
was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217.") and the biomechZoo
straight walks (Apache-2.0; P. C. Dixon, J. J. Loh, Y. Michaud-Paquette, D. J. Pearsall, Comput. Methods Programs
Biomed. 140, 2017). Bandai-Namco and UCalgary are evaluation-only and are never read here.

Each clip is read as ``vision-motion render --from-motion`` reads it (``read_motion``; AMC head point 0.1 m beyond the
skull base), played at about 30 fps, cut to its middle 4 s, turned to each direction -45..45 and seen from a camera
elevation 0..20 (cycled; ``render.plan_motion_clip``, 640x480 perspective). ``--kind tracked`` (default, shipped):
rendered to marker video, tracked, refused or filled and normalised as ``vision-motion classify`` does (the tracks are
cached in --cache). ``--kind projected``: the 12 joints projected straight through that camera (no video, every marker
seen), normalised by ``preprocess.make_pattern``. Both are phase-aligned to the built-in model's synthetic prototypes.
Tracked patterns train better than projected ones (these shrink the headings of tracked clips toward 0), measured
leave-one-subject-out by ``scripts/eval_real_training.py``. Default: the subjects of
``vision_motion.model.REAL_TRAINING_SUBJECTS``; ``--all-subjects`` for that script.

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/make_real_training_set.py [--shared ../shared] [--out FILE] [--notice]
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
DIRECTIONS = (-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0)
ELEVATIONS = (0.0, 10.0, 20.0)
NOTICE_ENTRY = """
# Real training patterns (vision_motion/model/data/training_real.npz)

21-step gait patterns (12 projected markers) of some of the same real people (CMU subject 09, biomechZoo straight
walks; credits above), rendered to marker video at directions -45..45 deg and camera elevations 0..20 deg, tracked
and normalised to one gait cycle, used as network examples of the built-in model
(`vision_motion.model.real_training_patterns`). Written by `scripts/make_real_training_set.py`. Derived data;
changes: joint centres reduced to 12 markers, turned, rendered, tracked, normalised to one gait cycle.
"""


def real_clips(shared: Path) -> list[dict]:
    """The shippable clips: path, source, subject, label (``vision_motion.evaluation.shippable_clips``)."""
    from vision_motion import evaluation as ev

    return ev.shippable_clips(shared)


def prepared_motion(path: Path, fps: float = 30.0, max_seconds: float = 4.0):
    """The clip as ``scripts/eval_generalisation.py`` renders it: every k-th frame (about ``fps``), the middle ``max_seconds``."""
    from vision_motion import evaluation as ev
    from vision_motion.motion import read_motion

    kw = {"head_offset_m": 0.1} if path.suffix.lower() in (".bvh", ".amc") else {}
    m = read_motion(path, **kw)
    k = ev.frame_step(m.fps, fps)
    j = np.asarray(m.joints3d)[::k]
    j = j[ev.middle_window(len(j), m.fps / k, max_seconds)]
    return m.replace(joints3d=j, fps=m.fps / k)


def prototype_reference() -> np.ndarray:
    """The built-in model's synthetic prototypes (the alignment reference), without building the model."""
    from vision_motion.model import default_training_set

    pats, proto = default_training_set(real=False)
    return np.stack([p.points for p, q in zip(pats, proto) if q])


def projected_pattern(motion, label: str, direction: float, elevation: float, reference: np.ndarray, size=(640, 480)):
    """The pattern of ``motion`` turned to ``direction`` and seen at ``elevation``: joints projected, every marker seen."""
    from vision_motion.containers import Trajectories
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import plan_motion_clip

    plan = plan_motion_clip(motion, label=label, direction=direction, elevation=elevation, size=size)
    px, _ = plan.camera.project(np.asarray(plan.motion.joints3d))
    traj = Trajectories(points=np.asarray(px, float), visible=np.ones(px.shape[:2], bool), fps=motion.fps, frame_size=size)
    return make_pattern(traj, reference=reference)


def tracked_pattern(job: tuple) -> tuple[str, object]:
    """The product's pattern of one rendering (worker): rendered to mp4, tracked, refused or filled and normalised as
    ``vision-motion classify`` does (``symmetry.check_recoverable``, ``pipeline.load_pattern``); tracks cached."""
    path, label, d, e, reference, cache, tag = job
    from vision_motion import containers, symmetry
    from vision_motion.errors import VisionMotionError
    from vision_motion.pipeline import load_pattern
    from vision_motion.render import plan_motion_clip, write_clip
    from vision_motion.tracking import track_video

    npz = Path(cache) / f"{tag}.tracks.npz"
    try:
        if not npz.is_file():
            motion = prepared_motion(Path(path))
            plan = plan_motion_clip(motion, label=label, direction=d, elevation=e, size=(640, 480))
            with tempfile.TemporaryDirectory(prefix="real_training_") as tmp:
                video = Path(tmp) / "clip.mp4"
                write_clip(video, plan)
                traj = track_video(video, min_fraction_visible=0)
            npz.parent.mkdir(parents=True, exist_ok=True)
            part = npz.with_name(f".{npz.name}.part.npz")
            containers.save(part, traj)
            part.replace(npz)
        symmetry.check_recoverable(containers.load(npz, "trajectories"), source=tag)
        return tag, load_pattern(npz, reference=reference)
    except VisionMotionError as exc:
        return tag, f"{type(exc).__name__}: {exc}"


def collect_tracked(shared: Path, subjects=None, directions=DIRECTIONS, elevations=ELEVATIONS, *, cache: Path, jobs: int = 1) -> list:
    """Every clip of ``subjects`` (None = all) at every direction, elevations cycled over clips and directions, rendered
    to video and tracked (``tracked_pattern``): the product's path, hidden markers and tracking errors included."""
    ref = prototype_reference()
    jobs_ = []
    for i, c in enumerate(real_clips(shared)):  # the index over every clip: a subject's views do not depend on the others kept
        if subjects is not None and c["subject"] not in subjects:
            continue
        for j, d in enumerate(directions):
            e = elevations[(i + j) % len(elevations)]
            tag = f"{c['source']}_{c['path'].stem}_tracked_d{d:+.0f}_e{e:.0f}"
            jobs_.append(((str(c["path"]), c["label"], d, e, ref, str(cache), tag), c))
    run = ProcessPoolExecutor(jobs).map(tracked_pattern, [j for j, _ in jobs_]) if jobs > 1 else map(tracked_pattern, [j for j, _ in jobs_])
    out = []
    for (job, c), (tag, pat) in zip(jobs_, run):
        if isinstance(pat, str):
            print(f"skip {tag}: {pat[:200]}", file=sys.stderr)
            continue
        d, e = job[2], job[3]
        meta = {"source": c["source"], "subject": c["subject"], "clip": c["path"].stem, "kind": "tracked", "tag": tag}
        if "symmetry_check" in pat.meta:
            meta["symmetry_check"] = pat.meta["symmetry_check"]
        out.append(pat.replace(label=c["label"], params={"direction_deg": d, "azimuth_deg": d, "elevation_deg": e}, meta=meta))
        print(f"{tag}: ok ({len(out)})", flush=True)
    return out


def collect(shared: Path, subjects=None, directions=DIRECTIONS, elevations=ELEVATIONS) -> list:
    """Every clip of ``subjects`` (None = all) at every direction: a subject with one clip at every elevation, one with
    several at one elevation per direction, cycled, so that every subject gives about as many patterns."""
    from vision_motion.errors import VisionMotionError

    ref = prototype_reference()
    clips = real_clips(shared)
    n_clips = {s: sum(c["subject"] == s for c in clips) for s in {c["subject"] for c in clips}}
    out = []
    for i, c in enumerate(clips):  # the index over every clip: a subject's views do not depend on the others kept
        if subjects is not None and c["subject"] not in subjects:
            continue
        motion = prepared_motion(c["path"])
        for j, d in enumerate(directions):
            es = elevations if n_clips[c["subject"]] == 1 else (elevations[(i + j) % len(elevations)],)
            try:
                pats = [(e, projected_pattern(motion, c["label"], d, e, ref)) for e in es]
            except VisionMotionError as exc:
                print(f"skip {c['path'].name}: {exc}", file=sys.stderr)
                break
            for e, pat in pats:
                meta = {"source": c["source"], "subject": c["subject"], "clip": c["path"].stem, "kind": "projected",
                        "tag": f"{c['source']}_{c['path'].stem}_projected_d{d:+.0f}_e{e:.0f}"}
                out.append(pat.replace(label=c["label"], params={"direction_deg": d, "azimuth_deg": d, "elevation_deg": e},
                                       meta=meta))
        print(f"{c['path'].name}: {len(out)} patterns so far", flush=True)
    return out


def write(path: Path, pats: list, dtype=np.float16) -> None:
    """The patterns as ``points``, ``period_s`` and ``items_json`` (label, params, meta), compressed."""
    items = [{"label": p.label, "params": p.params, "meta": p.meta} for p in pats]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.npz")
    np.savez_compressed(tmp, points=np.stack([p.points for p in pats]).astype(dtype),
                        period_s=np.array([p.period_s for p in pats], float), items_json=np.array(json.dumps(items)))
    tmp.replace(path)
    print(f"{len(pats)} patterns -> {path} ({path.stat().st_size / 1e3:.0f} kB)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shared", type=Path, default=SHARED)
    ap.add_argument("--out", type=Path, default=ROOT / "vision_motion" / "model" / "data" / "training_real.npz")
    ap.add_argument("--all-subjects", action="store_true", help="every shippable subject (default: the training subjects, "
                    "vision_motion.model.REAL_TRAINING_SUBJECTS)")
    ap.add_argument("--float32", action="store_true", help="store float32 (default float16: half the size)")
    ap.add_argument("--kind", choices=("tracked", "projected"), default="tracked",
                    help="tracked: rendered to video and tracked (the product's path, default); projected: joints projected")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/real_training_tracks"), help="tracks of the renderings (reused)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--notice", action="store_true", help="append the credit of this file to data/NOTICE.md if missing")
    a = ap.parse_args(argv)
    if not (a.shared / "mocap").is_dir() or not (a.shared / "gait").is_dir():
        print(f"error: {a.shared} holds no mocap/ and gait/ folders (use --shared)", file=sys.stderr)
        return 2
    from vision_motion.model import REAL_TRAINING_SUBJECTS

    subjects = None if a.all_subjects else REAL_TRAINING_SUBJECTS
    pats = (collect_tracked(a.shared, subjects, cache=a.cache, jobs=a.jobs) if a.kind == "tracked" else collect(a.shared, subjects))
    write(a.out, pats, np.float32 if a.float32 else np.float16)
    if a.notice:
        notice = a.out.parent / "NOTICE.md"
        text = notice.read_text() if notice.is_file() else ""
        if "training_real.npz" not in text:
            notice.write_text(text.rstrip("\n") + "\n" + NOTICE_ENTRY)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
