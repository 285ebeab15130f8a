import colorsys

import numpy as np
import pytest

import vision_motion as vm
from vision_motion import markers


def test_protocol_order_and_exports():
    assert vm.MARKER_NAMES == (
        "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist",
        "right_wrist", "hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    )
    assert vm.N_MARKERS == len(vm.MARKER_NAMES)
    assert len(vm.MARKER_COLORS_BGR) == vm.N_MARKERS


def test_colours_are_distinct_hues_far_apart():
    hues = []
    for b, g, r in vm.MARKER_COLORS_BGR:
        h, s, v = colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)
        assert s > 0.99 and v > 0.99
        hues.append(h * 360)
    d = np.abs(np.subtract.outer(hues, hues))
    d = np.minimum(d, 360 - d)
    np.fill_diagonal(d, 360)
    assert d.min() >= 29.0


@pytest.mark.parametrize("name", ["shoulder", "elbow", "wrist", "knee", "ankle"])
def test_mirror_swaps_left_and_right(name):
    li, ri = markers.MARKER_INDEX[f"left_{name}"], markers.MARKER_INDEX[f"right_{name}"]
    assert markers.MIRROR_INDEX[li] == ri and markers.MIRROR_INDEX[ri] == li
    b = [c for c in vm.MARKER_COLORS_BGR]
    # left/right partners have opposite hues (180 degrees apart)
    assert abs(markers.MARKER_HUES_DEG[li] - markers.MARKER_HUES_DEG[ri]) == 180
    assert b[li] != b[ri]


def test_mirror_is_an_involution_fixing_midline():
    m = np.array(markers.MIRROR_INDEX)
    assert np.array_equal(m[m], np.arange(vm.N_MARKERS))
    assert m[markers.HEAD] == markers.HEAD and m[markers.HIP] == markers.HIP


def test_skeleton_connects_every_point():
    seen = {i for seg in markers.SKELETON_SEGMENTS for i in seg}
    assert seen == set(range(vm.N_MARKERS))
