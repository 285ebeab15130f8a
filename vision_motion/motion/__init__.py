"""3-D motion input: motion-capture files of every supported format -> the 12 marker points in metres.

:func:`read_motion` reads any of them (format and skeleton detected,
overridable) into a :class:`Motion3D`: BVH (:func:`read_bvh`), CMU/Acclaim
ASF+AMC (:func:`read_amc`), C3D gait-lab markers with their gait events
(:func:`read_c3d`), and tables of 3-D joints (:func:`read_table`, with the
Kinect v2 preset). :func:`save_motion3d` / :func:`load_motion3d` store the
result; :func:`estimate_heading`, :func:`rotate_yaw` and :func:`motion_summary`
describe and turn a clip.

Frame: the project's world frame, metres, y up, right-handed; for a walker
heading +x its left side is -z. Yaw angles are about +y in degrees,
counter-clockwise from above, 0 = +x, + = toward the performer's left.
"""
from __future__ import annotations

from ._asf import CMU_AMC_FPS, AsfBone, AsfSkeleton, asf_forward_kinematics, find_asf, parse_amc, parse_asf, read_amc
from ._bvh import (
    FRAME_TIME_RANGE_S,
    MAX_NESTING,
    BvhData,
    BvhJoint,
    axis_rotation,
    forward_kinematics,
    local_transforms,
    motion_from_bvh,
    parse_bvh,
    read_bvh,
    rest_pose_first_frame,
)
from ._c3d import check_c3d_file, gait_events, read_c3d
from ._container import MOTION3D_KIND, MOTION3D_SCHEMA_VERSION, Motion3D, load_motion3d, save_motion3d, to_world
from ._heading import HeadingEstimate, estimate_heading, motion_summary, rotate_yaw
from ._read import FORMATS, detect_format, read_motion
from ._skeletons import (
    ASF_SKELETONS,
    BN,
    C3D_SKELETONS,
    CMU_ASF,
    CMU_MAX,
    CMU_MB,
    CMU_UNIT_M,
    KINECT_V2,
    KINECT_V2_JOINTS,
    PIG,
    SKELETON_CREDITS,
    SKELETON_UNITS,
    SKELETONS,
    TABLE_DEFAULT_FPS,
    TABLE_LAYOUTS,
    detect_skeleton,
    infer_unit,
)
from ._table import MARKERS_LAYOUT, header_triples, read_table

__all__ = [
    "ASF_SKELETONS",
    "BN",
    "C3D_SKELETONS",
    "CMU_AMC_FPS",
    "CMU_ASF",
    "CMU_MAX",
    "CMU_MB",
    "CMU_UNIT_M",
    "FORMATS",
    "FRAME_TIME_RANGE_S",
    "KINECT_V2",
    "KINECT_V2_JOINTS",
    "MARKERS_LAYOUT",
    "MAX_NESTING",
    "MOTION3D_KIND",
    "MOTION3D_SCHEMA_VERSION",
    "PIG",
    "SKELETONS",
    "SKELETON_CREDITS",
    "SKELETON_UNITS",
    "TABLE_DEFAULT_FPS",
    "TABLE_LAYOUTS",
    "AsfBone",
    "AsfSkeleton",
    "BvhData",
    "BvhJoint",
    "HeadingEstimate",
    "Motion3D",
    "asf_forward_kinematics",
    "axis_rotation",
    "check_c3d_file",
    "detect_format",
    "detect_skeleton",
    "estimate_heading",
    "find_asf",
    "forward_kinematics",
    "gait_events",
    "header_triples",
    "infer_unit",
    "load_motion3d",
    "local_transforms",
    "motion_from_bvh",
    "motion_summary",
    "parse_amc",
    "parse_asf",
    "parse_bvh",
    "read_amc",
    "read_bvh",
    "read_c3d",
    "read_motion",
    "read_table",
    "rest_pose_first_frame",
    "rotate_yaw",
    "save_motion3d",
    "to_world",
]
