"""vision_motion.evaluation (real motion, used by scripts/eval_real_motion.py): the footnote-3 limp of a real walk,
the rendering list and the statistics over clips.

Uses the motion-capture clips of ../shared/mocap. Data credits: Bandai-Namco Research Motion Dataset (CC BY-NC 4.0;
Kobayashi et al., arXiv:2306.08861, 2023). CMU Graphics Lab Motion Capture Database: "The data used in this project
was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vision_motion.evaluation import (
    REAL_MORPH_CLIPS,
    clip_bootstrap_ci,
    heading_floor,
    limp_motion,
    real_motion_args,
    real_motion_items,
    shippable_clips,
)

ROOT = Path(__file__).resolve().parents[1]
MOCAP = ROOT.parent / "shared" / "mocap"
needs_mocap = [pytest.mark.mocap,
               pytest.mark.skipif(not MOCAP.is_dir(), reason=f"motion-capture clips not found at {MOCAP} (read-only shared data, absent outside the project machine)")]


def _mocap(test):
    for mark in needs_mocap:
        test = mark(test)
    return test


@_mocap
@pytest.mark.parametrize("clip", ["walk/dataset-2_walk_normal_001.bvh", "walk/dataset-1_walk_tired_001.bvh"])
def test_limp_motion_is_the_footnote3_resampling_of_the_walk(clip):
    from vision_motion import read_bvh
    from vision_motion.walker import limp_warp

    args = real_motion_args(["--quick", "--mocap", str(MOCAP)])
    motion = read_bvh(MOCAP / clip, head_offset_m=args.head_offset)
    limp, info = limp_motion(motion, args)
    period, start = info["limp_period_frames"], info["limp_start_frame"]
    j = np.asarray(motion.joints3d)
    t = np.arange(motion.n_frames, dtype=float)
    src = np.clip(start + period * limp_warp((t - start) / period), 0, motion.n_frames - 1)
    brute = np.stack([[np.interp(src, t, j[:, m, c]) for c in range(3)] for m in range(j.shape[1])]).transpose(2, 0, 1)
    np.testing.assert_allclose(limp.joints3d, brute, atol=1e-12)
    assert 0.6 * motion.fps < period < 1.8 * motion.fps  # a walking cycle (0.6-1.8 s)
    # the warp moves frames within a cycle (its fixed points are the cycle starts), never by a whole cycle
    inside = (src > 0) & (src < motion.n_frames - 1)
    shift = np.abs(src - t)[inside]
    assert 0.05 * period < shift.max() < 0.5 * period


@_mocap
def test_quick_items_keep_the_morph_clips_and_cover_every_section():
    args = real_motion_args(["--quick", "--mocap", str(MOCAP)])
    its = real_motion_items(args)
    clips = {it["clip"] for it in its}
    assert set(REAL_MORPH_CLIPS) <= clips
    assert {it["kind"] for it in its} == {"straight", "limp", "other"}
    straight = [it for it in its if it["kind"] == "straight"]
    assert {it["direction"] for it in straight} == set(args.directions)
    assert all((MOCAP / c).is_file() for c in clips)


@_mocap
def test_heading_diagnostic_options():
    args = real_motion_args(["--quick", "--mocap", str(MOCAP), "--diag-population", "60", "--example-directions"])
    assert args.diag_population == [60] and args.example_directions == []
    assert real_motion_args(["--mocap", str(MOCAP)]).diag_population == [140]


def _rows(hits_per_clip):
    return [{"clip": f"c{k}", "pred": "walk" if hit else "run", "true": "walk"} for k, hits in enumerate(hits_per_clip) for hit in hits]


@pytest.mark.parametrize("hits, expected", [([[True] * 3, [True] * 3], [1.0, 1.0]), ([[True] * 2, [False] * 2], [0.0, 1.0])])
def test_clip_bootstrap_resamples_whole_clips(hits, expected):
    """All renderings right: the interval is the point; one clip right, one wrong: resampled clips span 0..1."""
    assert clip_bootstrap_ci(_rows(hits)) == pytest.approx(expected)


def test_heading_floor_recovers_per_clip_lines_and_removes_per_direction_errors():
    """est = gain_c * true + offset_c per clip: the per-clip lines come back exactly; a purely per-direction error
    (shrinkage shared by every clip) leaves nothing once removed, and the leave-one-clip-out recalibration undoes it."""
    dirs = np.array([-45.0, -15.0, 15.0, 45.0])
    lines = {"a": (0.8, 2.0), "b": (1.1, -1.0), "c": (0.95, 0.5)}
    pairs = [({"clip": c, "direction": d}, {"direction_deg": g * d + o}) for c, (g, o) in lines.items() for d in dirs]
    out = heading_floor(pairs)
    for c, (g, o) in lines.items():
        assert out["clips"][c]["gain"] == pytest.approx(g) and out["clips"][c]["offset_deg"] == pytest.approx(o, abs=1e-9)
    shared = [({"clip": c, "direction": d}, {"direction_deg": 0.85 * d + 1.0}) for c in "abc" for d in dirs]
    flat = heading_floor(shared)
    assert flat["rms_deg"] > 3.0
    assert flat["per_direction_bias_removed_rms_deg"] == pytest.approx(0.0, abs=1e-9)
    assert flat["affine_recalibration_loo_rms_deg"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.skipif(not (MOCAP.parent / "gait" / "biomechzoo").is_dir(), reason="shared gait data not found")
def test_shippable_clips_list_only_the_licensed_sources():
    clips = shippable_clips(MOCAP.parent)
    assert {c["source"] for c in clips} == {"cmu", "biomechzoo"}
    assert all(c["path"].is_file() for c in clips)
    assert {c["subject"] for c in clips if c["source"] == "cmu"} == {"cmu07", "cmu09"}
    assert all(c["label"] == ("run" if c["subject"] == "cmu09" else "walk") for c in clips)
    assert all(c["subject"] == c["path"].name.split("_")[0].upper() for c in clips if c["source"] == "biomechzoo")
    assert shippable_clips(MOCAP.parent / "absent") == []
