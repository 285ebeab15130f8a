"""Tests of vision_motion.experimental.symmetry: the hip rules kept out of the product."""
from __future__ import annotations

import numpy as np
import pytest
from test_symmetry import affine_hip, gait, hide, hip_with_two_gaps

from vision_motion import pipeline, symmetry
from vision_motion.errors import InputError
from vision_motion.experimental import symmetry as experimental
from vision_motion.markers import HIP


@pytest.mark.parametrize("affine", [True, False])
def test_the_two_other_rules(affine):
    """There to repeat the comparison: always regress, never regress a mostly-seen hip."""
    _, gappy = hip_with_two_gaps(affine)
    out = symmetry.fill_hip(gappy)
    np.testing.assert_array_equal(experimental.fill_hip(gappy, rule="validate").points, out.points)
    assert experimental.fill_hip(gappy, rule="interpolate") is gappy
    forced = experimental.fill_hip(gappy, rule="regress")
    assert forced.filled[20:32, HIP].all() and forced.filled[70:82, HIP].all()
    if affine:
        np.testing.assert_allclose(forced.points, out.points)


def test_fill_hip_regresses_a_rarely_seen_hip_under_every_rule():
    """The rule is about a hip seen in most frames; one seen in few frames has no interpolation to fall back on."""
    truth = affine_hip(gait(n=120), symmetry.HIP_PRIOR)
    seen = np.zeros(truth.n_frames, bool)
    seen[::4] = True
    gappy = hide(truth, HIP, ~seen)
    filled = [experimental.fill_hip(gappy, rule=r) for r in experimental.HIP_RULES]
    for out in filled:
        assert out.filled[~seen, HIP].all()
        np.testing.assert_allclose(out.points, filled[0].points)


def test_fill_hip_rejects_an_unknown_rule():
    with pytest.raises(InputError, match=r"rule.*validate.*regress.*interpolate"):
        experimental.fill_hip(gait(), rule="always")


@pytest.mark.parametrize("rule", ["regress", "interpolate"])
def test_rebuild_hidden_passes_the_hip_rule_to_fill_hip(rule):
    """A 14-frame gap of a hip seen in the other frames: interpolate leaves it to fill_gaps, regress fills it."""
    from test_pipeline import WALK

    full = pipeline.load_trajectories(WALK)
    gap = slice(20, 20 + symmetry.INTERPOLATE_MAX_FRAMES + 4)
    pts, vis = np.array(full.points), np.ones(full.visible.shape, bool)
    pts[gap, HIP], vis[gap, HIP] = np.nan, False
    traj = full.replace(points=pts, visible=vis, filled=np.zeros(vis.shape, bool))
    out = experimental.rebuild_hidden(traj, hip_rule=rule)
    direct = experimental.fill_hip(traj, rule=rule)
    np.testing.assert_array_equal(out.points[:, HIP], direct.points[:, HIP])
    assert out.filled[gap, HIP].all() == (rule == "regress")
    assert np.isnan(out.points[gap, HIP]).all() == (rule == "interpolate")


def test_rebuild_hidden_validate_is_the_product():
    from test_pipeline import WALK

    raw = pipeline.load_trajectories(WALK, fill=False)
    np.testing.assert_array_equal(experimental.rebuild_hidden(raw).points, pipeline.rebuild_hidden(raw).points)
