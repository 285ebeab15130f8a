"""Synthetic walker: a 3-D articulated stick figure (paper section 5.1).

Every joint angle (hip flexion and adduction, knee flexion, shoulder flexion
and abduction, elbow flexion, trunk lean, pelvis and thorax rotation about the
vertical axis) and the lateral sway of the pelvis is a second-order Fourier
series in the gait phase ``p``::

    q(p) = a0 + a1 cos(2 pi p) + b1 sin(2 pi p) + a2 cos(4 pi p) + b2 sin(4 pi p)

with hand-tuned coefficients (:data:`COEFFICIENTS`, see
``scripts/plot_walker.py`` for snapshots and gait figures). The right limbs
follow the left limbs half a cycle later. Phase 0 is the heel strike of the
left foot. The vertical bounce and forward surge of the pelvis are
second-order series too, fitted to the legs so that the foot on the ground
stays planted (:func:`pelvis_path`).

Styles (:data:`STYLES`):

- ``"walk"`` -- normal walking, 0.9 cycles/s (108 steps/min), about 1.35 m/s.
- ``"run"`` -- jogging with a flight phase, forward lean and bent elbows,
  1.4 cycles/s, about 2.1 m/s; ``WalkerParams.run_blend`` blends its joint
  curves toward ``run_real``, fitted to a real runner (CMU subject 09).
- ``"limp"`` -- exactly ``walk`` time-warped by the paper's footnote 3
  (:func:`limp_warp`): ``limp(p) = walk(limp_warp(p))``, posture and pelvis
  path alike. The cycle time is unchanged; the limp runs through the first
  part of the walking cycle faster (warp slope 2.26 at p = 0) and through the
  second part slower (slope 0.29 at p = 0.58).
- ``"march"`` -- marching, 0.85 cycles/s, with a continuous degree ``m`` in
  [0, 1]: 0 is walking, 0.5 a medium march (high knees, large arm swing,
  upright trunk), 1 a goose-step (straight leg swung up to ~70 deg, large
  straight-arm swing). The coefficients are interpolated piecewise linearly
  through these three anchors, so every joint angle at an intermediate ``m``
  lies between those of the neighbouring anchors. A non-zero degree for
  another style is an error (not silently ignored).

Frames and units
----------------
Lengths are in metres, angles in degrees, time in seconds, cadence in cycles
per second. World frame: ``x`` = walking direction, ``y`` = up, ``z`` = toward
the camera at azimuth 0 (the camera on the +z side sees the walker's RIGHT
side; the walker's left is -z). The ground is the plane ``y = 0``. The body
frame of :func:`body_joints` has the same axes with the pelvis centre (the
``hip`` marker) at the origin.

The 12 points are those of :data:`vision_motion.markers.MARKER_NAMES`: head
(head centre), shoulders, elbows, wrists, hip (pelvis centre), knees and
ankles. The two hip joints the thighs hang from are offset laterally from the
pelvis centre by ``pelvis_half_width``. All segments are rigid: every segment
of :data:`~vision_motion.markers.SKELETON_SEGMENTS` (and
:func:`bone_lengths`) keeps its length over time.
"""
from __future__ import annotations

__all__ = [
    "STYLES",
    "JOINTS",
    "COEFFICIENTS",
    "WalkerParams",
    "WalkerMotion",
    "PelvisPath",
    "pelvis_path",
    "limp_warp",
    "sample_params",
    "joint_angles",
    "body_joints",
    "simulate_walker",
    "walker_pattern",
    "projected_pattern",
    "bone_lengths",
    "RIGID_PAIRS",
]

from ._body import RIGID_PAIRS, PelvisPath, body_joints, bone_lengths, pelvis_path
from ._gait import (ARM_AMPLITUDE_RANGE, BODY_VARIATION, CADENCE_VARIATION, COEFFICIENTS, DUTY_FACTOR, FLAT_FOOT_SHARE,
                    FLIGHT_CLEARANCE_M, FLIGHT_WEIGHT, JOINTS, LEG_AMPLITUDE_RANGE, NO_SLIP_SHARE, STYLES, TRUNK_LEAN_RANGE_DEG,
                    WalkerMotion, WalkerParams, joint_angles, limp_warp)
from ._simulate import projected_pattern, sample_params, simulate_walker, walker_pattern
