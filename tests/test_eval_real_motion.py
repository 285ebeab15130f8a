"""scripts/eval_real_motion.py: the footnote-3 limp of a real walk and the rendering list.

Uses the motion-capture clips of ../shared/mocap. Data credits: Bandai-Namco Research Motion Dataset (CC BY-NC 4.0;
Kobayashi et al., arXiv:2306.08861, 2023). CMU Graphics Lab Motion Capture Database: "The data used in this project
was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MOCAP = ROOT.parent / "shared" / "mocap"
pytestmark = [pytest.mark.mocap,
              pytest.mark.skipif(not MOCAP.is_dir(), reason=f"motion-capture clips not found at {MOCAP} (read-only shared data, absent outside the project machine)")]


@pytest.fixture(scope="module")
def erm():
    spec = importlib.util.spec_from_file_location("eval_real_motion", ROOT / "scripts" / "eval_real_motion.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("clip", ["walk/dataset-2_walk_normal_001.bvh", "walk/dataset-1_walk_tired_001.bvh"])
def test_limp_motion_is_the_footnote3_resampling_of_the_walk(erm, clip):
    from vision_motion import read_bvh
    from vision_motion.walker import limp_warp

    args = erm.parse_args(["--quick", "--mocap", str(MOCAP)])
    motion = read_bvh(MOCAP / clip, head_offset_m=args.head_offset)
    limp, info = erm.limp_motion(motion, args)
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


def test_quick_items_keep_the_morph_clips_and_cover_every_section(erm):
    args = erm.parse_args(["--quick", "--mocap", str(MOCAP)])
    its = erm.items(args)
    clips = {it["clip"] for it in its}
    assert set(erm.MORPH_CLIPS) <= clips
    assert {it["kind"] for it in its} == {"straight", "limp", "other"}
    straight = [it for it in its if it["kind"] == "straight"]
    assert {it["direction"] for it in straight} == set(args.directions)
    assert all((MOCAP / c).is_file() for c in clips)


def test_heading_diagnostic_options(erm):
    args = erm.parse_args(["--quick", "--mocap", str(MOCAP), "--diag-population", "60", "--example-directions"])
    assert args.diag_population == [60] and args.example_directions == []
    assert erm.parse_args(["--mocap", str(MOCAP)]).diag_population == [140]
