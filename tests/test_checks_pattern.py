"""A pattern read from the user must be a normalised, moving gait cycle (vision_motion._checks_pattern)."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import SYNTHETIC_VIDEOS
from vision_motion import _checks_pattern as cp
from vision_motion.containers import Pattern, Trajectories
from vision_motion.errors import InputError
from vision_motion.markers import MARKER_INDEX
from vision_motion.walker import STYLES, projected_pattern, walker_pattern

WALK = walker_pattern("walk").points


def _noise():
    x = np.random.default_rng(0).normal(size=WALK.shape)
    x[-1] = x[0]
    return x


def _smooth_noise():
    """Noise made to pass every rule but smoothness: hip at 0, hip-head 1, head well above the hip, closed."""
    x = _noise() * 0.2
    x[:, MARKER_INDEX["hip"]] = 0.0
    x[:, MARKER_INDEX["head"]] = [0.0, 1.0]
    return x


BAD = {
    "zeros": (np.zeros_like(WALK), r"a mean hip-head distance of 0 \(expected 0.9..1.1\)"),
    "constant pose": (np.broadcast_to(WALK[3], WALK.shape), r"no motion \(RMS .* around the mean posture"),
    "random noise": (_noise(), r"the hip [\d.]+ hip-head units away from the origin"),
    "negated": (-WALK, r"the head -[\d.]+ hip-head units above the hip .*upside down"),
    "rough noise": (_smooth_noise(), r"\d+ % of the motion at harmonics 5 and above"),
    "open cycle": (np.concatenate([WALK[:-1], WALK[10:11]]), r"a last row [\d.]+ hip-head units away from the first"),
    "off centre": (WALK + [0.2, 0.0], r"the hip 0.2 hip-head units away"),
    "twice the size": (WALK * 2, r"a mean hip-head distance of 2"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_not_a_moving_cycle_is_refused(name):
    points, pattern = BAD[name]
    with pytest.raises(InputError, match=r"^x: expected a normalised moving gait cycle .*, got " + pattern):
        cp.check_moving_cycle(Pattern(points=points), "x")
    with pytest.raises(InputError, match=r"^patterns\[1\]: expected a normalised moving gait cycle"):
        cp.check_moving_cycles(np.stack([WALK, points, points]))


def test_the_file_is_named():
    with pytest.raises(InputError, match=r"got no motion .* in /some/where\.pattern\.npz\. Make patterns"):
        cp.check_moving_cycle(np.broadcast_to(WALK[0], WALK.shape), source="/some/where.pattern.npz")


def test_the_walker_population_passes_with_margins():
    """Every style, seeded bodies, views out to a walk straight toward the camera: far inside every limit."""
    rng = np.random.default_rng(7)
    pats = []
    for style in STYLES:
        for k in range(25):
            d, e = rng.uniform([-90, -30], [90, 30])
            pats.append(projected_pattern(style, float(d), float(e), float(rng.uniform(0, 1)) if style == "march" else 0.0, k))
    pts = np.stack([p.points for p in pats])
    cp.check_moving_cycles(pts)
    m = cp.cycle_measures(pts)
    assert m["hip_offset"].max() < cp.HIP_TOLERANCE / 100
    assert cp.SCALE_RANGE[0] + 0.09 < m["scale"].min() <= m["scale"].max() < cp.SCALE_RANGE[1] - 0.09
    assert m["head_above_hip"].min() > 1.8 * cp.HEAD_ABOVE_HIP
    assert m["closure"].max() < cp.CLOSURE_TOLERANCE / 100
    assert m["motion"].min() > 4 * cp.MOTION_FLOOR
    assert m["roughness"].max() < cp.ROUGHNESS_MAX / 5


def test_the_built_in_training_set_passes():
    from vision_motion.model import default_training_set

    cp.check_moving_cycles(np.stack([p.points for p in default_training_set()[0]]))


def test_patterns_of_the_clips_truth_pass():
    """The normalisation of every committed clip's true marker tracks (no tracking) gives a passing cycle."""
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import load_clip_truth

    clips = sorted(SYNTHETIC_VIDEOS.glob("*.mp4"))
    assert len(clips) >= 20
    for clip in clips:
        t = load_clip_truth(clip)
        traj = Trajectories(points=t["points2d"], visible=np.ones(t["visible"].shape, bool), fps=float(t["fps"]))
        cp.check_moving_cycle(make_pattern(traj), source=clip.name)


def _video_pattern(clip):
    from vision_motion.model import default_model
    from vision_motion.pipeline import alignment_reference, load_pattern

    return load_pattern(clip, reference=alignment_reference(default_model()))


def test_a_tracked_clip_passes():
    clip = sorted(SYNTHETIC_VIDEOS.glob("*.mp4"))[-1]
    cp.check_moving_cycle(_video_pattern(clip), source=clip.name)


@pytest.mark.slow
@pytest.mark.parametrize("clip", sorted(p.name for p in SYNTHETIC_VIDEOS.glob("*.mp4")))
def test_every_tracked_clip_passes(clip):
    cp.check_moving_cycle(_video_pattern(SYNTHETIC_VIDEOS / clip), source=clip)
