"""Which joint, bone, marker or column plays each of the 12 marker points, per known layout.

Layouts (see ../shared/mocap/README.md and ../shared/gait/README.md):

- BVH: ``BN`` (Bandai-Namco), ``CMU-MAX`` (the CMU 3dsMax-friendly conversion of
  bvh11, ``LeftShoulder``/``LeftElbow``/``LeftKnee``), ``CMU-MB`` (the CMU
  MotionBuilder-style naming that most converted files use, ``LeftArm``/
  ``LeftForeArm``/``LeftUpLeg``/``LeftLeg``/``LeftFoot``/``LeftHand``, where
  ``LeftShoulder`` is the collarbone);
- ASF/AMC: ``CMU-ASF`` (each point is the start of an Acclaim bone);
- C3D: ``PiG`` (Vicon Plug-in Gait markers, some points the mean of several);
- joint tables: ``kinect_v2`` (the 18-joint Kinect v2 layout of the UCalgary set).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from .._validation import check_choice, fail
from ..markers import MARKER_NAMES

BN = "BN"
CMU_MAX = "CMU-MAX"
CMU_MB = "CMU-MB"
CMU_ASF = "CMU-ASF"
PIG = "PiG"
KINECT_V2 = "kinect_v2"
CUSTOM = "custom"

SKELETONS: dict[str, dict[str, str]] = {
    BN: {
        "head": "Head",
        "left_shoulder": "UpperArm_L",
        "right_shoulder": "UpperArm_R",
        "left_elbow": "LowerArm_L",
        "right_elbow": "LowerArm_R",
        "left_wrist": "Hand_L",
        "right_wrist": "Hand_R",
        "hip": "Hips",
        "left_knee": "LowerLeg_L",
        "right_knee": "LowerLeg_R",
        "left_ankle": "Foot_L",
        "right_ankle": "Foot_R",
    },
    CMU_MAX: {
        "head": "Head",
        "left_shoulder": "LeftShoulder",
        "right_shoulder": "RightShoulder",
        "left_elbow": "LeftElbow",
        "right_elbow": "RightElbow",
        "left_wrist": "LeftWrist",
        "right_wrist": "RightWrist",
        "hip": "Hips",
        "left_knee": "LeftKnee",
        "right_knee": "RightKnee",
        "left_ankle": "LeftAnkle",
        "right_ankle": "RightAnkle",
    },
    CMU_MB: {
        "head": "Head",
        "left_shoulder": "LeftArm",
        "right_shoulder": "RightArm",
        "left_elbow": "LeftForeArm",
        "right_elbow": "RightForeArm",
        "left_wrist": "LeftHand",
        "right_wrist": "RightHand",
        "hip": "Hips",
        "left_knee": "LeftLeg",
        "right_knee": "RightLeg",
        "left_ankle": "LeftFoot",
        "right_ankle": "RightFoot",
    },
}
"""BVH joint name of each marker point, per known BVH skeleton (detected in this order)."""

CMU_UNIT_M: float = 0.0254 / 0.45
"""One CMU unit in metres (1/0.45 inch, about 0.0564 m)."""

SKELETON_UNITS: dict[str, tuple[str, float]] = {BN: ("cm", 0.01), CMU_MAX: ("CMU units (1/0.45 inch)", CMU_UNIT_M)}
"""Unit name and metres per file unit of the BVH skeletons whose unit is fixed (CMU-MB files come in several: inferred)."""

UNIT_CANDIDATES: tuple[tuple[str, float], ...] = (
    ("m", 1.0),
    ("cm", 0.01),
    ("mm", 0.001),
    ("inch", 0.0254),
    ("CMU units (1/0.45 inch)", CMU_UNIT_M),
)
"""Units that :func:`infer_unit` chooses from."""

SHIN_LENGTH_M: float = 0.42
"""Typical adult knee-to-ankle length, the yardstick of :func:`infer_unit`."""

CMU_MB_SIGNATURE: tuple[str, ...] = ("LHipJoint", "RHipJoint")
"""Joints that only the CMU conversions have (from the ASF's ``lhipjoint``): a CMU-MB file with them gets the CMU credit."""

_CMU_CREDIT = {
    "licence": "CMU terms: free for research and commercial use; the data may not be resold",
    "credit": (
        "The data used in this project was obtained from mocap.cs.cmu.edu. "
        "The database was created with funding from NSF EIA-0196217."
    ),
}

SKELETON_CREDITS: dict[str, dict[str, str]] = {
    BN: {
        "source": "Bandai-Namco Research Motion Dataset (github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset)",
        "licence": "CC BY-NC 4.0 (attribution, non-commercial use)",
        "credit": (
            "Bandai-Namco Research Motion Dataset, CC BY-NC 4.0. Kobayashi et al., \"Motion Capture Dataset for "
            "Practical Use of AI-based Motion Editing and Stylization\", arXiv:2306.08861 (2023)."
        ),
    },
    CMU_MAX: {"source": "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu), 3dsMax-friendly BVH conversion", **_CMU_CREDIT},
    CMU_MB: {"source": "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu), MotionBuilder-friendly BVH conversion", **_CMU_CREDIT},
    CMU_ASF: {"source": "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu), native ASF/AMC", **_CMU_CREDIT},
}
"""Source, licence and credit line of each known skeleton's database (keep them wherever the files are used)."""

ASF_SKELETONS: dict[str, dict[str, str]] = {
    CMU_ASF: {
        "head": "head",
        "left_shoulder": "lhumerus",
        "right_shoulder": "rhumerus",
        "left_elbow": "lradius",
        "right_elbow": "rradius",
        "left_wrist": "lwrist",
        "right_wrist": "rwrist",
        "hip": "root",
        "left_knee": "ltibia",
        "right_knee": "rtibia",
        "left_ankle": "lfoot",
        "right_ankle": "rfoot",
    },
}
"""ASF bone whose START plays each marker point (``root``: the root position)."""

C3D_SKELETONS: dict[str, dict[str, tuple[dict[str, float], ...]]] = {
    PIG: {
        "head": ({"LFHD": 0.25, "RFHD": 0.25, "LBHD": 0.25, "RBHD": 0.25},),
        "left_shoulder": ({"LSHO": 1.0},),
        "right_shoulder": ({"RSHO": 1.0},),
        "left_elbow": ({"LELB": 1.0},),
        "right_elbow": ({"RELB": 1.0},),
        "left_wrist": ({"LWRA": 0.5, "LWRB": 0.5},),
        "right_wrist": ({"RWRA": 0.5, "RWRB": 0.5},),
        # the pelvis centre: mean of the four spine markers; SACR is the midpoint of LPSI and RPSI
        "hip": ({"LASI": 0.25, "RASI": 0.25, "LPSI": 0.25, "RPSI": 0.25}, {"LASI": 0.25, "RASI": 0.25, "SACR": 0.5}),
        "left_knee": ({"LKNE": 1.0},),
        "right_knee": ({"RKNE": 1.0},),
        "left_ankle": ({"LANK": 1.0},),
        "right_ankle": ({"RANK": 1.0},),
    },
}
"""C3D marker recipe of each point: alternatives (first complete one wins), each a weighted mean of labels."""

KINECT_V2_JOINTS: tuple[str, ...] = (
    "Foot Left", "Ankle Left", "Knee Left", "Hip Left", "Foot Right", "Ankle Right", "Knee Right", "Hip Right",
    "Spine Base", "Spine Mid", "Neck", "Head", "ShouldL", "ShouldR", "WristLeft", "WristRight", "ElbowLeft", "ElbowRight",
)
"""Joint triples of the Kinect v2 table (UCalgary gait set), in column order; further columns are ignored."""

TABLE_LAYOUTS: dict[str, dict[str, str]] = {
    KINECT_V2: {
        "head": "Head",
        "left_shoulder": "ShouldL",
        "right_shoulder": "ShouldR",
        "left_elbow": "ElbowLeft",
        "right_elbow": "ElbowRight",
        "left_wrist": "WristLeft",
        "right_wrist": "WristRight",
        "hip": "Spine Base",
        "left_knee": "Knee Left",
        "right_knee": "Knee Right",
        "left_ankle": "Ankle Left",
        "right_ankle": "Ankle Right",
    },
}
"""Joint (column triple) of each marker point, per table preset."""

TABLE_DEFAULT_FPS: dict[str, float] = {KINECT_V2: 30.0}
"""Frame rate of each preset when the file does not store one (Kinect v2: nominal 30 Hz)."""


def detect_skeleton(names: tuple[str, ...] | list[str], *, source: str = "BVH file") -> str:
    """Name of the known BVH skeleton whose 12 joints are all present (in the order of :data:`SKELETONS`).

    Raises
    ------
    InputError
        If no known skeleton matches; the message names each skeleton's missing joints.
    """
    have = set(names)
    missing = {}
    for sk, mapping in SKELETONS.items():
        miss = [j for j in mapping.values() if j not in have]
        if not miss:
            return sk
        missing[sk] = miss
    got = "; ".join(f"{sk} lacks {', '.join(m)}" for sk, m in missing.items())
    raise fail(
        f"{source} skeleton",
        f"the joints of a known skeleton ({', '.join(SKELETONS)})",
        f"a skeleton of which {got}",
        "Pass skeleton={marker point: joint name} (and scale=metres per unit) for other skeletons.",
    )


def check_mapping(skeleton: Mapping[str, object]) -> dict[str, object]:
    """A user's ``{marker point: name}`` mapping, checked to name every point exactly once."""
    mapping = {str(k): v for k, v in skeleton.items()}
    bad_keys = sorted(set(mapping) ^ set(MARKER_NAMES))
    if bad_keys:
        raise fail("skeleton", f"a mapping with exactly the keys {', '.join(MARKER_NAMES)}", f"a mapping with extra or missing keys {', '.join(bad_keys)}", "Map every marker point to one joint name.")
    return mapping


def resolve_mapping(
    skeleton: str | Mapping[str, str],
    names: Sequence[str],
    source: str,
    *,
    known: Mapping[str, Mapping[str, str]] | None = None,
    detect: bool = True,
) -> tuple[str, dict[str, str]]:
    """The layout name and ``{marker point: joint name}`` of ``skeleton`` (``"auto"`` detects it), all joints checked present.

    ``known`` are the named layouts of the format (default the BVH :data:`SKELETONS`).
    """
    known = SKELETONS if known is None else known
    if isinstance(skeleton, Mapping):
        mapping = {k: str(v) for k, v in check_mapping(skeleton).items()}
        name = CUSTOM
    else:
        check_choice(skeleton, "skeleton", ("auto", *known), f"Use 'auto', {', '.join(repr(k) for k in known)} or a dict {{marker point: joint name}}.")
        if skeleton == "auto":
            name = detect_skeleton(names, source=source) if known is SKELETONS else _detect_in(known, names, source)
        else:
            name = skeleton
        mapping = dict(known[name])
    missing = [v for v in mapping.values() if v not in set(names)]
    if missing:
        raise fail(f"{source} skeleton", f"the joints of the {name} skeleton", f"a file without {', '.join(missing)}", "Check the skeleton option or pass a joint mapping.")
    return name, mapping


def _detect_in(known: Mapping[str, Mapping[str, str]], names: Sequence[str], source: str) -> str:
    have = set(names)
    missing = {}
    for sk, mapping in known.items():
        miss = [j for j in mapping.values() if j not in have]
        if not miss:
            return sk
        missing[sk] = miss
    got = "; ".join(f"{sk} lacks {', '.join(m)}" for sk, m in missing.items())
    raise fail(f"{source} skeleton", f"the joints of a known layout ({', '.join(known)})", f"a file of which {got}", "Pass skeleton={marker point: joint name} for other layouts.")


def infer_unit(shin_length: float, source: str = "file") -> tuple[str, float]:
    """The unit of :data:`UNIT_CANDIDATES` that makes a knee-to-ankle length (file units) nearest to :data:`SHIN_LENGTH_M`.

    Candidates differ by a factor of 2.2 or more, so a shin of 0.28-0.63 m in any of them is recognised.
    """
    if not (math.isfinite(shin_length) and shin_length > 0):
        raise fail("scale", "a skeleton with a knee-to-ankle bone to infer its unit from", f"a bone of length {shin_length!r} in {source}", "Pass scale=metres per file unit.")
    return min(UNIT_CANDIDATES, key=lambda u: abs(math.log(shin_length * u[1] / SHIN_LENGTH_M)))
