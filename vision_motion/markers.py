"""The marker protocol: the 12 body points, their order, colours and skeleton.

This module names the number of points (:data:`N_MARKERS`); every other module
refers to it instead of a literal.

The points, in this order (indices are stable and part of the public protocol):

===  ==============  ==========  ==================
idx  name            hue (deg)   BGR
===  ==============  ==========  ==================
0    head            0           (0, 0, 255)
1    left_shoulder   30          (0, 128, 255)
2    right_shoulder  210         (255, 128, 0)
3    left_elbow      150         (128, 255, 0)
4    right_elbow     330         (128, 0, 255)
5    left_wrist      90          (0, 255, 128)
6    right_wrist     270         (255, 0, 128)
7    hip             180         (255, 255, 0)
8    left_knee       60          (0, 255, 255)
9    right_knee      240         (255, 0, 0)
10   left_ankle      120         (0, 255, 0)
11   right_ankle     300         (255, 0, 255)
===  ==============  ==========  ==================

The twelve hues are 30 degrees apart at full saturation and value, so they stay
apart after chroma subsampling and compression; left/right partners are 180
degrees apart because they cross each other in the image most often.
"""
from __future__ import annotations

import colorsys

MARKER_NAMES: tuple[str, ...] = (
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
)
"""Names of the body points, in protocol order."""

N_MARKERS: int = len(MARKER_NAMES)
"""Number of body points (12)."""

MARKER_INDEX: dict[str, int] = {name: i for i, name in enumerate(MARKER_NAMES)}
"""Map from point name to its index."""

HEAD: int = MARKER_INDEX["head"]
HIP: int = MARKER_INDEX["hip"]
LEFT_ANKLE: int = MARKER_INDEX["left_ankle"]
RIGHT_ANKLE: int = MARKER_INDEX["right_ankle"]

MARKER_HUES_DEG: tuple[int, ...] = (0, 30, 210, 150, 330, 90, 270, 180, 60, 240, 120, 300)
"""Hue of each marker colour in degrees (HSV, full saturation and value)."""


def _hue_to_bgr(hue_deg: float) -> tuple[int, int, int]:
    r, g, b = colorsys.hsv_to_rgb((hue_deg % 360) / 360.0, 1.0, 1.0)
    return (round(b * 255), round(g * 255), round(r * 255))


MARKER_COLORS_BGR: tuple[tuple[int, int, int], ...] = tuple(_hue_to_bgr(h) for h in MARKER_HUES_DEG)
"""Marker colours as (blue, green, red) 8-bit tuples, in protocol order."""

MIRROR_INDEX: tuple[int, ...] = tuple(
    MARKER_INDEX[n.replace("left_", "\0").replace("right_", "left_").replace("\0", "right_")]
    for n in MARKER_NAMES
)
"""Permutation that swaps every left point with its right partner."""

SKELETON_SEGMENTS: tuple[tuple[int, int], ...] = tuple(
    (MARKER_INDEX[a], MARKER_INDEX[b])
    for a, b in (
        ("head", "hip"),
        ("left_shoulder", "right_shoulder"),
        ("left_shoulder", "left_elbow"),
        ("left_elbow", "left_wrist"),
        ("right_shoulder", "right_elbow"),
        ("right_elbow", "right_wrist"),
        ("hip", "left_knee"),
        ("left_knee", "left_ankle"),
        ("hip", "right_knee"),
        ("right_knee", "right_ankle"),
    )
)
"""Pairs of point indices joined by a drawn segment (stick figure)."""

LATERAL_HALF_WIDTHS: tuple[float, ...] = (
    1.0842021724855044e-19,  # head
    0.18976856127316227,  # left_shoulder
    0.18976856127316225,  # right_shoulder
    0.22331617342498777,  # left_elbow
    0.22331617342498772,  # right_elbow
    0.2515742366339623,  # left_wrist
    0.2515742366339622,  # right_wrist
    0.0,  # hip
    0.07382890199048565,  # left_knee
    0.07382890199048564,  # right_knee
    0.06476701763145255,  # left_ankle
    0.06476701763145255,  # right_ankle
)
"""Distance of every marker from the body's midline (metres), in protocol order: the mean ``|z|`` of the
canonical walker's ``body_joints("walk", 40 phases)``, written out so that the analysis stages
(:mod:`vision_motion.symmetry`) need not import the simulator; a test checks them against the walker."""
