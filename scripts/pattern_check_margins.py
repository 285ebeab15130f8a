"""The distribution behind the limits of :mod:`vision_motion._checks_pattern` (issue 14), and their margins.

For every measure of :func:`vision_motion._checks_pattern.cycle_measures` it
prints the range over each source of real patterns and the margin to its limit:

- ``population``: the walker population, every style, seeded bodies, views out
  to a walk straight toward the camera (directions -90..90, elevations -30..30);
- ``training``: the built-in model's training set;
- ``truth``: the committed clips' true marker tracks, normalised (no tracking);
- ``videos`` (``--videos``): the committed clips tracked and normalised, as
  ``classify`` sees them;
- ``mocap`` (``--mocap``): the real motion capture of ``../shared/mocap``
  projected at directions recorded / 0 / 30 and normalised;
- ``morphs``: morphs of the built-in model, blends and extrapolations.

And the same measures for the refused inputs of the fuzzing (zeros, a constant
pose, random noise, a negated walk).

Usage::

    .venv/bin/python scripts/pattern_check_margins.py [--videos] [--mocap]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from vision_motion import _checks_pattern as cp
from vision_motion.containers import Trajectories
from vision_motion.walker import STYLES, projected_pattern, walker_pattern

ROOT = Path(__file__).resolve().parents[1]
MOCAP = ROOT.parent / "shared" / "mocap"
LIMITS = {"hip_offset": (None, cp.HIP_TOLERANCE), "scale": cp.SCALE_RANGE, "head_above_hip": (cp.HEAD_ABOVE_HIP, None),
          "closure": (None, cp.CLOSURE_TOLERANCE), "motion": (cp.MOTION_FLOOR, None), "roughness": (None, cp.ROUGHNESS_MAX)}


def population() -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    out = []
    for style in STYLES:
        for k in range(60):
            d, e = rng.uniform([-90, -30], [90, 30])
            m = float(rng.uniform(0, 1)) if style == "march" else 0.0
            out.append(projected_pattern(style, float(d), float(e), m, 1000 + k).points)
    return out


def training() -> list[np.ndarray]:
    from vision_motion.model import default_training_set

    return [p.points for p in default_training_set()[0]]


def truth() -> list[np.ndarray]:
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import load_clip_truth

    out = []
    for clip in sorted((ROOT / "synthetic_videos").glob("*.mp4")):
        t = load_clip_truth(clip)
        traj = Trajectories(points=t["points2d"], visible=np.ones(t["visible"].shape, bool), fps=float(t["fps"]))
        out.append(make_pattern(traj).points)
    return out


def videos() -> list[np.ndarray]:
    from vision_motion.model import default_model
    from vision_motion.pipeline import alignment_reference, load_pattern

    ref = alignment_reference(default_model())
    return [load_pattern(clip, reference=ref).points for clip in sorted((ROOT / "synthetic_videos").glob("*.mp4"))]


def mocap() -> list[np.ndarray]:
    from vision_motion.bvh import read_bvh
    from vision_motion.errors import InputError
    from vision_motion.motion import read_amc
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import plan_motion_clip

    out = []
    files = sorted((MOCAP / "other").glob("*.bvh")) + sorted((MOCAP / "cmu-amc").rglob("*.amc"))
    for f in files:
        motion = read_bvh(f) if f.suffix == ".bvh" else read_amc(f)
        for direction in (None, 0.0, 30.0):
            try:
                clip = plan_motion_clip(motion, direction=direction, elevation=10.0, size=(640, 480))
                px, _ = clip.camera.project(np.asarray(clip.motion.joints3d))
                traj = Trajectories(points=px, visible=np.ones(px.shape[:2], bool), fps=float(motion.fps))
                out.append(make_pattern(traj).points)
            except InputError:   # not a steady gait (turns, standing): the pipeline refuses it already
                continue
    return out


def morphs() -> list[np.ndarray]:
    from vision_motion.model import default_model
    from vision_motion.morph import morph

    model = default_model()
    weights = ({"walk": 0.5, "run": 0.5}, {"walk": 2, "run": -1}, {"run": 3, "walk": -2}, {"march": 1.5, "walk": -0.5},
               {"limp": 1}, {"walk": 1, "limp": 1, "run": -1})
    return [morph(model, w).pattern.points for w in weights]


def refused() -> list[np.ndarray]:
    walk = walker_pattern("walk").points
    noise = np.random.default_rng(0).normal(size=walk.shape)
    noise[-1] = noise[0]
    return [np.zeros_like(walk), np.broadcast_to(walk[5], walk.shape), noise, -walk]


def report(name: str, pats: list[np.ndarray], margins: bool = True) -> None:
    if not pats:
        print(f"{name}: none")
        return
    m = cp.cycle_measures(np.stack(pats))
    print(f"{name} ({len(pats)} patterns)")
    for key, (lo, hi) in LIMITS.items():
        a = m[key]
        line = f"  {key:15s} {a.min():10.4g} .. {a.max():<10.4g}"
        if margins:
            if lo is not None:
                line += f"  min - limit {a.min() - lo:+.3g}"
            if hi is not None:
                line += f"  limit - max {hi - a.max():+.3g}"
        print(line)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--videos", action="store_true", help="also track the committed clips (about a minute)")
    ap.add_argument("--mocap", action="store_true", help="also the real motion capture of ../shared/mocap")
    args = ap.parse_args()
    for name, make in (("population", population), ("training", training), ("truth", truth), ("morphs", morphs)):
        report(name, make())
    if args.videos:
        report("videos", videos())
    if args.mocap:
        report("mocap", mocap() if MOCAP.is_dir() else [])
    for name, p in zip(("zeros", "constant pose", "random noise", "negated walk"), refused()):
        report(f"refused: {name}", [p], margins=False)


if __name__ == "__main__":
    main()
