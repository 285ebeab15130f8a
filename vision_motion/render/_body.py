"""Body appearance: the solids drawn around the stick figure, their colours and which markers they carry.

The body is drawn like a person wearing the markers of the marker protocol
(:mod:`vision_motion.markers`): limbs are capsules, the trunk a rounded
quadrilateral, the head a disc. Everything is grey or skin-toned with low
saturation, so only the markers carry strong colour.
"""
from __future__ import annotations

import numpy as np

from ..markers import MARKER_INDEX, N_MARKERS

# Body dimensions (metres). Radii of the drawn solids around the stick figure.
HEAD_RADIUS_M = 0.11
NECK_RADIUS_M = 0.05
TRUNK_RADIUS_M = 0.10
PELVIS_TO_SHOULDER_WIDTH = 0.85
LIMB_RADII_M: dict[str, float] = {"upper_arm": 0.045, "forearm": 0.038, "thigh": 0.075, "shank": 0.055}

# Low-saturation body colours (BGR, 0..255). Far-side limbs are drawn darker.
SKIN_BGR = (150.0, 165.0, 190.0)
SHIRT_BGR = (128.0, 118.0, 108.0)
TROUSERS_BGR = (88.0, 86.0, 84.0)
FAR_SIDE_SHADE = 0.78
BACKGROUND_BGR = (118.0, 122.0, 126.0)
PLAIN_BACKGROUND_BGR = (120.0, 120.0, 120.0)

_I = MARKER_INDEX
_SIDES = ("left", "right")
# Extra drawing points appended after the markers: trunk corners and neck.
_EXTRA = ("neck", "trunk_ls", "trunk_rs", "trunk_rh", "trunk_lh")
_X = {name: N_MARKERS + k for k, name in enumerate(_EXTRA)}
N_DRAW_POINTS = N_MARKERS + len(_EXTRA)


def _limb_specs() -> list[tuple[str, int, int, float, tuple[float, float, float], str]]:
    """(name, from point, to point, radius m, colour, side) of every limb capsule."""
    specs = []
    for side in _SIDES:
        s = side
        specs += [
            (f"{s}_upper_arm", _I[f"{s}_shoulder"], _I[f"{s}_elbow"], LIMB_RADII_M["upper_arm"], SHIRT_BGR, s),
            (f"{s}_forearm", _I[f"{s}_elbow"], _I[f"{s}_wrist"], LIMB_RADII_M["forearm"], SKIN_BGR, s),
            (f"{s}_thigh", _I["hip"], _I[f"{s}_knee"], LIMB_RADII_M["thigh"], TROUSERS_BGR, s),
            (f"{s}_shank", _I[f"{s}_knee"], _I[f"{s}_ankle"], LIMB_RADII_M["shank"], TROUSERS_BGR, s),
        ]
    return specs


def _owners() -> dict[int, tuple[str, ...]]:
    """Body parts each marker is attached to (they never hide it; it is drawn on them)."""
    own: dict[int, list[str]] = {_I["head"]: ["head", "neck"], _I["hip"]: ["trunk", "left_thigh", "right_thigh"]}
    for s in _SIDES:
        own[_I[f"{s}_shoulder"]] = [f"{s}_upper_arm"]
        own[_I[f"{s}_elbow"]] = [f"{s}_upper_arm", f"{s}_forearm"]
        own[_I[f"{s}_wrist"]] = [f"{s}_forearm"]
        own[_I[f"{s}_knee"]] = [f"{s}_thigh", f"{s}_shank"]
        own[_I[f"{s}_ankle"]] = [f"{s}_shank"]
    return {k: tuple(v) for k, v in own.items()}


LIMBS = _limb_specs()
MARKER_OWNERS = _owners()
SEE_THROUGH_PARTS: tuple[str, ...] = ("head", "neck", "trunk")
"""Body parts that never hide a marker (markers are drawn over them). Seen from the
side, a real torso hides the far shoulder and elbow for the whole cycle, which no
tracker could recover; limbs and nearer markers still hide markers, at times."""
PART_RADII_M: dict[str, float] = {"head": HEAD_RADIUS_M, "neck": NECK_RADIUS_M, "trunk": TRUNK_RADIUS_M,
                                  **{name: r for name, _, _, r, _, _ in LIMBS}}
# A marker sits on the side of its limb facing the camera: its depth is the joint's minus this radius.
_MARKER_SURFACE_M = tuple(max(PART_RADII_M[n] for n in MARKER_OWNERS[m]) for m in range(N_MARKERS))


def _extended_points(joints3d: np.ndarray) -> np.ndarray:
    """Append neck and trunk corners to the joints: (n, N_MARKERS, 3) -> (n, N_DRAW_POINTS, 3)."""
    ls, rs, hip = joints3d[:, _I["left_shoulder"]], joints3d[:, _I["right_shoulder"]], joints3d[:, _I["hip"]]
    neck = 0.5 * (ls + rs)
    across = ls - rs
    half = 0.5 * np.linalg.norm(across, axis=-1, keepdims=True)
    u = across / np.maximum(2 * half, 1e-9)
    sh_in = np.maximum(half - TRUNK_RADIUS_M, 0.2 * half)
    pel_in = np.maximum(PELVIS_TO_SHOULDER_WIDTH * half - TRUNK_RADIUS_M, 0.2 * half)
    extra = np.stack([neck, neck + u * sh_in, neck - u * sh_in, hip - u * pel_in, hip + u * pel_in], axis=1)
    return np.concatenate([joints3d, extra], axis=1)
