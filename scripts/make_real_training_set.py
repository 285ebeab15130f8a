"""Real training patterns of the built-in model: ``vision_motion/model/data/training_real.npz`` from ../shared.

Only sources whose licence allows shipping them: CMU subjects 07 (walks) and 09 (run) ("The data used in this project
was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217.") and the biomechZoo
straight walks (Apache-2.0; P. C. Dixon, J. J. Loh, Y. Michaud-Paquette, D. J. Pearsall, Comput. Methods Programs
Biomed. 140, 2017). Bandai-Namco and UCalgary are evaluation-only and are never read here.

Each clip is read as ``vision-motion render --from-motion`` reads it (``read_motion``; AMC head point 0.1 m beyond the
skull base), played at about 30 fps, cut to its middle 4 s, turned to each direction and seen from each camera elevation
(``render.plan_motion_clip``, the perspective camera of a 640x480 rendering). Its 12 joints are projected straight
through that camera (no video, no tracking, every marker seen) and normalised by the product's chain
(``preprocess.make_pattern``, phase-aligned to the built-in model's synthetic prototypes). Which works better as
training examples, these or rendered + tracked patterns, was measured leave-one-subject-out by ``scripts/eval_real_training.py``.

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/make_real_training_set.py [--shared ../shared] [--out FILE] [--notice]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
DIRECTIONS = (-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0)
ELEVATIONS = (0.0, 10.0, 20.0)
NOTICE_ENTRY = """
# Real training patterns (vision_motion/model/data/training_real.npz)

21-step gait patterns (12 projected markers) of the same real people (CMU subjects 07 and 09, biomechZoo straight
walks; credits above), their joint centres projected through a perspective camera at directions -45..45 deg and
elevations 0..20 deg and normalised to one gait cycle, used as network examples of the built-in model
(`vision_motion.model.real_training_patterns`). Written by `scripts/make_real_training_set.py`. Derived data;
changes: joint centres reduced to 12 markers, turned, projected, normalised to one gait cycle.
"""


def real_clips(shared: Path) -> list[dict]:
    """The shippable clips: path, source, subject, label."""
    out = []
    for p in sorted((shared / "mocap" / "cmu-amc" / "07").glob("*.amc")):
        out.append({"path": p, "source": "cmu", "subject": "cmu07", "label": "walk"})
    for p in sorted((shared / "mocap" / "cmu-amc" / "09").glob("*.amc")):
        out.append({"path": p, "source": "cmu", "subject": "cmu09", "label": "run"})
    for p in sorted((shared / "gait" / "biomechzoo").glob("*_Straight_*.c3d")):
        out.append({"path": p, "source": "biomechzoo", "subject": p.name.split("_")[0].upper(), "label": "walk"})
    return out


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


def collect(shared: Path, subjects=None, directions=DIRECTIONS, elevations=ELEVATIONS) -> list:
    """Every clip of ``subjects`` (None = all) at every direction: a subject with one clip at every elevation, one with
    several at one elevation per direction, cycled, so that every subject gives about as many patterns."""
    from vision_motion.errors import VisionMotionError

    ref = prototype_reference()
    clips = [c for c in real_clips(shared) if subjects is None or c["subject"] in subjects]
    n_clips = {s: sum(c["subject"] == s for c in clips) for s in {c["subject"] for c in clips}}
    out = []
    for i, c in enumerate(clips):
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
    ap.add_argument("--notice", action="store_true", help="append the credit of this file to data/NOTICE.md if missing")
    a = ap.parse_args(argv)
    if not (a.shared / "mocap").is_dir() or not (a.shared / "gait").is_dir():
        print(f"error: {a.shared} holds no mocap/ and gait/ folders (use --shared)", file=sys.stderr)
        return 2
    from vision_motion.model import REAL_TRAINING_SUBJECTS

    pats = collect(a.shared, None if a.all_subjects else REAL_TRAINING_SUBJECTS)
    write(a.out, pats, np.float32 if a.float32 else np.float16)
    if a.notice:
        notice = a.out.parent / "NOTICE.md"
        text = notice.read_text() if notice.is_file() else ""
        if "training_real.npz" not in text:
            notice.write_text(text.rstrip("\n") + "\n" + NOTICE_ENTRY)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
