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
  1.4 cycles/s, about 2.1 m/s.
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

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ._validation import as_rng, check_array, check_choice, check_number, fail
from .containers import Pattern, step_phases
from .markers import HEAD, HIP, MARKER_INDEX, N_MARKERS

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

STYLES: tuple[str, ...] = ("walk", "run", "limp", "march")
"""Locomotion styles of the synthetic walker."""

JOINTS: tuple[str, ...] = (
    "hip_flexion",  # left thigh forward of vertical (deg); right = shifted by half a cycle
    "knee_flexion",  # left knee (deg, 0 = straight)
    "shoulder_flexion",  # left upper arm forward of the trunk axis (deg)
    "elbow_flexion",  # left elbow (deg, 0 = straight)
    "shoulder_abduction",  # both upper arms away from the body (deg)
    "hip_adduction",  # both legs toward the midline, so the feet land close to it (deg)
    "trunk_lean",  # trunk forward of vertical (deg)
    "pelvis_rotation",  # about the vertical axis, + = left hip forward (deg)
    "thorax_rotation",  # about the vertical axis, + = left shoulder forward (deg)
    "sway",  # lateral pelvis displacement, + = toward the walker's right (+z) (m)
)
"""Names of the hand-tuned Fourier-driven degrees of freedom, in coefficient order.

The vertical bounce and the forward surge of the pelvis are second-order
Fourier series too, but not free: :func:`pelvis_path` fits them to the leg
kinematics so that the foot in contact stays on the ground and does not slide."""

_LIMB_JOINTS = ("hip_flexion", "knee_flexion", "shoulder_flexion", "elbow_flexion")

# (a0, a1, b1, a2, b2) per degree of freedom, for each anchor style. Degrees,
# except sway (metres). Hand-tuned against typical gait-lab curves
# (phase 0 = left heel strike) and checked visually with scripts/plot_walker.py.
_COEFFICIENTS: dict[str, dict[str, tuple[float, float, float, float, float]]] = {
    "walk": {
        "hip_flexion": (9.7, 19.7, -2.8, -3.5, -1.2),
        "knee_flexion": (25.5, -14.2, -23.7, -7.6, 11.3),
        "shoulder_flexion": (-2.0, -16.0, -3.0, 0.0, 0.0),
        "elbow_flexion": (20.0, -8.0, -2.0, 0.0, 0.0),
        "shoulder_abduction": (6.0, 0.0, 0.0, 0.0, 0.0),
        "hip_adduction": (3.0, 0.0, 0.0, 0.0, 0.0),
        "trunk_lean": (4.0, 0.0, 0.0, 1.0, 0.0),
        "pelvis_rotation": (0.0, 5.0, 0.0, 0.0, 0.0),
        "thorax_rotation": (0.0, -4.0, 0.0, 0.0, 0.0),
        "sway": (0.0, 0.0, -0.02, 0.0, 0.0),
    },
    "run": {
        "hip_flexion": (14.8, 17.6, -20.8, -4.4, 3.0),
        "knee_flexion": (52.9, -15.6, -32.3, -11.3, 17.7),
        "shoulder_flexion": (-5.0, -30.0, -8.0, 0.0, 0.0),
        "elbow_flexion": (85.0, -15.0, -5.0, 0.0, 0.0),
        "shoulder_abduction": (10.0, 0.0, 0.0, 0.0, 0.0),
        "hip_adduction": (4.0, 0.0, 0.0, 0.0, 0.0),
        "trunk_lean": (10.0, 0.0, 0.0, 1.5, 0.0),
        "pelvis_rotation": (0.0, 6.0, 0.0, 0.0, 0.0),
        "thorax_rotation": (0.0, -7.0, 0.0, 0.0, 0.0),
        "sway": (0.0, 0.0, -0.015, 0.0, 0.0),
    },
    "march_medium": {
        "hip_flexion": (13.8, 21.6, -11.3, -7.7, -3.6),
        "knee_flexion": (29.9, -14.9, -32.7, -12.5, 11.6),
        "shoulder_flexion": (5.0, -30.4, 9.9, 0.0, 0.0),
        "elbow_flexion": (15.0, -4.8, 1.5, 0.0, 0.0),
        "shoulder_abduction": (6.0, 0.0, 0.0, 0.0, 0.0),
        "hip_adduction": (3.0, 0.0, 0.0, 0.0, 0.0),
        "trunk_lean": (1.0, 0.0, 0.0, 0.5, 0.0),
        "pelvis_rotation": (0.0, 6.0, 0.0, 0.0, 0.0),
        "thorax_rotation": (0.0, -3.0, 0.0, 0.0, 0.0),
        "sway": (0.0, 0.0, -0.02, 0.0, 0.0),
    },
    "goose": {
        "hip_flexion": (21.3, 23.5, -27.8, -16.8, -3.8),
        "knee_flexion": (17.0, -18.6, -7.4, 3.6, 3.4),
        "shoulder_flexion": (15.0, -40.5, 29.4, 0.0, 0.0),
        "elbow_flexion": (4.0, -1.6, 1.2, 0.0, 0.0),
        "shoulder_abduction": (5.0, 0.0, 0.0, 0.0, 0.0),
        "hip_adduction": (2.0, 0.0, 0.0, 0.0, 0.0),
        "trunk_lean": (0.0, 0.0, 0.0, 0.5, 0.0),
        "pelvis_rotation": (0.0, 8.0, 0.0, 0.0, 0.0),
        "thorax_rotation": (0.0, -2.0, 0.0, 0.0, 0.0),
        "sway": (0.0, 0.0, -0.02, 0.0, 0.0),
    },
}
COEFFICIENTS: Mapping[str, Mapping[str, tuple[float, float, float, float, float]]] = MappingProxyType(
    {name: MappingProxyType(table) for name, table in _COEFFICIENTS.items()}
)
"""Hand-tuned Fourier coefficients ``(a0, a1, b1, a2, b2)`` of every degree of
freedom (:data:`JOINTS`) for the anchors ``walk``, ``run``, ``march_medium``
(march degree 0.5) and ``goose`` (march degree 1); march degree 0 is ``walk``.
Read-only."""

_MARCH_ANCHORS = ((0.0, "walk"), (0.5, "march_medium"), (1.0, "goose"))

DUTY_FACTOR: dict[str, float] = {"walk": 0.62, "run": 0.38, "march_medium": 0.6, "goose": 0.6}
"""Fraction of the cycle each foot is on the ground, per anchor (interpolated for march)."""

FLAT_FOOT_SHARE: float = 0.62
"""Share of the ground contact with the foot flat (before the heel rises)."""

NO_SLIP_SHARE: float = 0.85
"""Share of the ground contact over which the ankle should not move forward or backward."""

FLIGHT_CLEARANCE_M: float = 0.06
"""Running: height of the lower ankle above its ground-contact height in mid-flight (m)."""
FLIGHT_WEIGHT: float = 3.0
"""Least-squares weight of the mid-flight clearance against the flat-foot samples."""


@dataclass(frozen=True)
class WalkerParams:
    """Body and gait parameters of one walker (lengths in metres).

    Attributes
    ----------
    thigh, shank : float
        Hip joint to knee, knee to ankle marker.
    ankle_height : float
        Height of the ankle marker above the ground with the foot flat.
    pelvis_half_width : float
        Lateral offset of each hip joint from the pelvis centre.
    trunk : float
        Pelvis centre to the centre of the shoulder line.
    neck_head : float
        Shoulder-line centre to the head marker (head centre).
    shoulder_half_width : float
        Lateral offset of each shoulder from the shoulder-line centre.
    upper_arm, forearm : float
        Shoulder to elbow, elbow to wrist.
    cadence_hz : float
        Gait cycles (double steps) per second.
    stride_m : float
        Forward translation per cycle (m); the speed is ``stride_m * cadence_hz``.
        :func:`sample_params` sets it so that the stance foot does not slide.
    leg_amplitude, arm_amplitude : float
        Scales of the oscillating part of the leg / arm angles (1 = canonical).
    trunk_lean_offset : float
        Added to the trunk lean (degrees).
    """

    thigh: float = 0.45
    shank: float = 0.43
    ankle_height: float = 0.08
    pelvis_half_width: float = 0.09
    trunk: float = 0.50
    neck_head: float = 0.20
    shoulder_half_width: float = 0.19
    upper_arm: float = 0.30
    forearm: float = 0.26
    cadence_hz: float = 0.9
    stride_m: float = 1.4
    leg_amplitude: float = 1.0
    arm_amplitude: float = 1.0
    trunk_lean_offset: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "trunk_lean_offset":
                v = check_number(value, f.name, low=-30.0, high=30.0)
            else:
                v = check_number(value, f.name, low=0.0, low_inclusive=False)
            object.__setattr__(self, f.name, v)

    def replace(self, **changes: Any) -> WalkerParams:
        """Return a copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


_SEGMENTS = ("thigh", "shank", "pelvis_half_width", "trunk", "neck_head", "shoulder_half_width", "upper_arm", "forearm")
_DEFAULT_CADENCE = {"walk": 0.9, "run": 1.4, "limp": 0.9, "march": 0.85}
_DEFAULT_SEGMENTS = {name: getattr(WalkerParams(), name) for name in _SEGMENTS}

BODY_VARIATION: float = 0.08
"""Maximum relative deviation of each segment length in a sampled population."""
CADENCE_VARIATION: float = 0.10
"""Maximum relative deviation of the cadence in a sampled population."""
LEG_AMPLITUDE_RANGE: tuple[float, float] = (0.9, 1.1)
ARM_AMPLITUDE_RANGE: tuple[float, float] = (0.8, 1.2)
TRUNK_LEAN_RANGE_DEG: tuple[float, float] = (-2.0, 2.0)


@dataclass(frozen=True)
class WalkerMotion:
    """A simulated clip: 3-D joints in the world frame and the phase of every frame.

    Attributes
    ----------
    joints3d : ndarray, shape (n_frames, N_MARKERS, 3)
        World coordinates in metres (x walking direction, y up, z toward the camera).
    phase : ndarray, shape (n_frames,)
        Gait phase of every frame in [0, 1) (for ``limp``: the phase before the
        footnote-3 warp, i.e. ``joints = walk(limp_warp(phase))``).
    fps : float
        Frames per second.
    style : str
        Locomotion style.
    march_degree : float
        March degree (0 unless ``style == "march"``).
    params : WalkerParams
        The walker.
    period_frames : float
        Frames per gait cycle (``fps / params.cadence_hz``).
    stride_m : float
        Forward translation per cycle actually used (m); the mean speed is
        ``stride_m * params.cadence_hz`` (see :func:`pelvis_path`).
    """

    joints3d: np.ndarray
    phase: np.ndarray
    fps: float
    style: str
    march_degree: float
    params: WalkerParams
    period_frames: float
    stride_m: float = float("nan")

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.joints3d.shape[0])


# --------------------------------------------------------------------------- validation


def _check_style(style: Any) -> str:
    return check_choice(style, "style", STYLES)


def _check_march(style: str, march_degree: Any) -> float:
    m = check_number(march_degree, "march_degree", low=0.0, high=1.0)
    if style != "march" and m != 0.0:
        raise fail("march_degree", f"0 for style {style!r} (only 'march' has a degree)", m, "Use style='march' or leave march_degree at 0.")
    return m


def _check_params(params: Any, style: str) -> WalkerParams:
    if params is None:
        return sample_params(style)
    if not isinstance(params, WalkerParams):
        raise fail("params", "a WalkerParams or None", type(params).__name__, "Build one with vision_motion.walker.sample_params().")
    return params


# --------------------------------------------------------------------------- phase and coefficients


def limp_warp(phase: Any) -> np.ndarray:
    """Footnote-3 time warp of the paper on continuous phase.

    ``w(p) = p + (4 sin(pi p) + 2 sin(2 pi p)) / 20`` on [0, 1], extended
    cycle by cycle as ``floor(p) + w(frac(p))``. On the 21-step grid
    (``p = (t' - 1) / 20``) this is ``t = t' + 4 sin((t'-1) pi/20) + 2 sin((t'-1) pi/10)``.
    The warp is strictly increasing with fixed points at every integer.

    Parameters
    ----------
    phase : array_like
        Phase in cycles (any real values).

    Returns
    -------
    ndarray
        Warped phase, same shape as ``phase``.
    """
    p = check_array(phase, "phase", [None] * np.ndim(phase)).reshape(np.shape(phase))
    whole = np.floor(p)
    f = p - whole
    return whole + f + (4.0 * np.sin(np.pi * f) + 2.0 * np.sin(2.0 * np.pi * f)) / 20.0


def _march_blend(march_degree: float) -> tuple[tuple[float, str], tuple[float, str]]:
    """The two march anchors bracketing ``march_degree`` with their weights (piecewise linear)."""
    for (m0, a), (m1, b) in zip(_MARCH_ANCHORS[:-1], _MARCH_ANCHORS[1:]):
        if march_degree <= m1:
            t = (march_degree - m0) / (m1 - m0)
            return (1.0 - t, a), (t, b)
    return (0.0, _MARCH_ANCHORS[-2][1]), (1.0, _MARCH_ANCHORS[-1][1])


def _anchors(style: str, march_degree: float) -> tuple[tuple[float, str], ...]:
    if style == "march":
        return _march_blend(march_degree)
    return ((1.0, "run" if style == "run" else "walk"),)


def _anchor_coefficients(style: str, march_degree: float) -> np.ndarray:
    """Coefficient table (len(JOINTS), 5) of a style, interpolated for march."""
    return sum(w * np.array([COEFFICIENTS[name][j] for j in JOINTS], dtype=float) for w, name in _anchors(style, march_degree))


def _fourier(coef: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Evaluate series ``coef (J, 5)`` at ``phase (n,)`` -> (n, J)."""
    w = 2.0 * np.pi * np.mod(phase, 1.0)[:, None]
    return coef[:, 0] + coef[:, 1] * np.cos(w) + coef[:, 2] * np.sin(w) + coef[:, 3] * np.cos(2 * w) + coef[:, 4] * np.sin(2 * w)


def _scaled_coefficients(style: str, march_degree: float, params: WalkerParams) -> np.ndarray:
    coef = _anchor_coefficients(style, march_degree).copy()
    j = {name: i for i, name in enumerate(JOINTS)}
    for name in ("hip_flexion", "shoulder_flexion"):
        amp = params.leg_amplitude if name == "hip_flexion" else params.arm_amplitude
        coef[j[name], 1:] *= amp
    coef[j["knee_flexion"]] *= params.leg_amplitude
    coef[j["elbow_flexion"], 1:] *= params.arm_amplitude
    coef[j["trunk_lean"], 0] += params.trunk_lean_offset
    coef[j["sway"]] *= params.pelvis_half_width / _DEFAULT_SEGMENTS["pelvis_half_width"]
    return coef


def _as_phase(phase: Any) -> np.ndarray:
    """A scalar or 1-D phase as a new 1-D float array (validated)."""
    return check_array(phase, "phase", (None,) if np.ndim(phase) else ()).reshape(-1)


def joint_angles(style: str, phase: Any, *, march_degree: float = 0.0, params: WalkerParams | None = None) -> dict[str, np.ndarray]:
    """All Fourier-driven degrees of freedom at the given phases.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    phase : array_like, shape (n,) or scalar
        Gait phase in cycles (period 1; 0 = left heel strike).
    march_degree : float in [0, 1]
        Only for ``style="march"``; must be 0 otherwise.
    params : WalkerParams, optional
        The walker (default: the canonical walker of the style).

    Returns
    -------
    dict of str to ndarray
        For every name in :data:`JOINTS` the left-side value, shape (n,), and for
        the limb joints also ``"right_<name>"`` (the left curve half a cycle
        later; for ``limp`` half a cycle later in the warped phase).
        Degrees, except ``sway`` (metres).
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    params = _check_params(params, style)
    return _angles(style, _as_phase(phase), m, params)


def _angles(style: str, phase: np.ndarray, m: float, params: WalkerParams) -> dict[str, np.ndarray]:
    if style == "limp":
        phase = limp_warp(phase)
    coef = _scaled_coefficients(style, m, params)
    left = _fourier(coef, phase)
    right = _fourier(coef, phase + 0.5)
    out = {name: left[:, i] for i, name in enumerate(JOINTS)}
    for name in _LIMB_JOINTS:
        out["right_" + name] = right[:, JOINTS.index(name)]
    return out


# --------------------------------------------------------------------------- kinematics


def _rot_y(angle_rad: np.ndarray) -> np.ndarray:
    """Rotations about the vertical axis, (n, 3, 3); + turns +x toward -z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rot_z(angle_rad: np.ndarray) -> np.ndarray:
    """Rotations about the lateral axis, (n, 3, 3); + turns +x toward +y."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _sagittal(angle_deg: np.ndarray, length: float) -> np.ndarray:
    """Vector of ``length`` hanging down, swung forward by ``angle_deg``, (n, 3)."""
    a = np.radians(angle_deg)
    return length * np.stack([np.sin(a), -np.cos(a), np.zeros_like(a)], -1)


def _apply(rot: np.ndarray, vec: np.ndarray) -> np.ndarray:
    return np.einsum("nij,nj->ni", rot, vec)


def _skeleton(ang: Mapping[str, np.ndarray], params: WalkerParams) -> np.ndarray:
    """Forward kinematics -> (n, N_MARKERS, 3), pelvis centre at the origin."""
    n = ang["hip_flexion"].shape[0]
    out = np.zeros((n, N_MARKERS, 3))
    # left = -z, right = +z; "+ rotation = left side forward" means R_y(+angle)
    # moves the -z side toward +x.
    pelvis = _rot_y(np.radians(ang["pelvis_rotation"]))
    thorax = np.einsum("nij,njk->nik", _rot_y(np.radians(ang["thorax_rotation"])), _rot_z(-np.radians(ang["trunk_lean"])))
    up = np.array([0.0, 1.0, 0.0])
    shoulder_centre = _apply(thorax, np.broadcast_to(up * params.trunk, (n, 3)))
    out[:, HEAD] = _apply(thorax, np.broadcast_to(up * (params.trunk + params.neck_head), (n, 3)))
    abd = np.radians(ang["shoulder_abduction"])
    for side, sign in (("left", -1.0), ("right", 1.0)):
        pre = "" if side == "left" else "right_"
        hip_a = ang[pre + "hip_flexion"]
        # the leg (hip joint, thigh, shank) swings in its sagittal plane; the whole
        # leg is tilted toward the midline by the adduction about the pelvis
        # centre, so the pelvis-centre-to-knee distance stays constant too
        leg = np.einsum("nij,njk->nik", pelvis, _rot_x(sign * np.radians(ang["hip_adduction"])))
        hip_joint = np.broadcast_to([0.0, 0.0, sign * params.pelvis_half_width], (n, 3))
        knee = _apply(leg, hip_joint + _sagittal(hip_a, params.thigh))
        ankle = knee + _apply(leg, _sagittal(hip_a - ang[pre + "knee_flexion"], params.shank))
        shoulder = shoulder_centre + _apply(thorax, np.broadcast_to([0.0, 0.0, sign * params.shoulder_half_width], (n, 3)))
        sh_a = ang[pre + "shoulder_flexion"]
        # upper arm: swung in the sagittal plane, then abducted outward (rigid rotation)
        ua = _sagittal(sh_a, params.upper_arm)
        fa = _sagittal(sh_a + ang[pre + "elbow_flexion"], params.forearm)
        abduct = _rot_x(-sign * abd)
        elbow = shoulder + _apply(thorax, _apply(abduct, ua))
        wrist = elbow + _apply(thorax, _apply(abduct, fa))
        out[:, MARKER_INDEX[f"{side}_shoulder"]] = shoulder
        out[:, MARKER_INDEX[f"{side}_elbow"]] = elbow
        out[:, MARKER_INDEX[f"{side}_wrist"]] = wrist
        out[:, MARKER_INDEX[f"{side}_knee"]] = knee
        out[:, MARKER_INDEX[f"{side}_ankle"]] = ankle
    out[:, HIP] = 0.0
    return out


def _rot_x(angle_rad: np.ndarray) -> np.ndarray:
    """Rotations about the forward axis, (n, 3, 3); + turns +y toward +z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def body_joints(style: str, phase: Any, *, march_degree: float = 0.0, params: WalkerParams | None = None) -> np.ndarray:
    """3-D positions of the 12 points relative to the pelvis centre.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    phase : array_like, shape (n,) or scalar
        Gait phase in cycles (period 1; 0 = left heel strike). For ``limp`` the
        phase is warped first: ``body_joints("limp", p) == body_joints("walk", limp_warp(p))``.
    march_degree : float in [0, 1]
        Only for ``style="march"``; a non-zero degree for another style raises
        :class:`~vision_motion.errors.InputError`.
    params : WalkerParams, optional
        The walker (default: ``sample_params(style)``).

    Returns
    -------
    ndarray, shape (n, N_MARKERS, 3)
        Metres, body frame (x forward, y up, z = walker's right), hip marker at
        the origin. Pure: no translation, bounce or sway.
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    params = _check_params(params, style)
    return _skeleton(_angles(style, _as_phase(phase), m, params), params)


RIGID_PAIRS: tuple[tuple[str, str], ...] = (
    ("head", "left_shoulder"), ("head", "right_shoulder"), ("left_shoulder", "right_shoulder"),
    ("hip", "head"), ("hip", "left_shoulder"), ("hip", "right_shoulder"),
    ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("hip", "left_knee"), ("left_knee", "left_ankle"), ("hip", "right_knee"), ("right_knee", "right_ankle"),
)
"""Point pairs whose distance the walker keeps constant: every segment of
:data:`~vision_motion.markers.SKELETON_SEGMENTS` plus the rigid trunk pairs."""


def bone_lengths(joints: Any) -> np.ndarray:
    """Distances of the :data:`RIGID_PAIRS` in a skeleton.

    Parameters
    ----------
    joints : array_like, shape (..., N_MARKERS, 3)

    Returns
    -------
    ndarray, shape (..., len(RIGID_PAIRS))
        Constant over any motion of the walker (same units as ``joints``).
    """
    j = np.asarray(joints, dtype=float)
    idx = MARKER_INDEX
    return np.stack([np.linalg.norm(j[..., idx[a], :] - j[..., idx[b], :], axis=-1) for a, b in RIGID_PAIRS], -1)


# --------------------------------------------------------------------------- population


def _dense_phase(n: int = 400) -> np.ndarray:
    return np.arange(n) / n


def _duty(style: str, m: float) -> float:
    return float(sum(w * DUTY_FACTOR[name] for w, name in _anchors(style, m)))


def _harmonic2(p: np.ndarray) -> np.ndarray:
    """Basis (cos 4 pi p, sin 4 pi p), (n, 2): the half-cycle-periodic second harmonic."""
    w = 4.0 * np.pi * p
    return np.stack([np.cos(w), np.sin(w)], -1)


@dataclass(frozen=True)
class PelvisPath:
    """Fitted pelvis motion of one walker and style (see :func:`pelvis_path`).

    Attributes
    ----------
    height : float
        Mean pelvis height above the ground (m).
    bounce : tuple of float
        ``(a2, b2)``: vertical pelvis displacement ``a2 cos 4 pi p + b2 sin 4 pi p`` (m).
    stride : float
        Forward translation per cycle (m) at which the flat foot does not slide
        on average.
    surge : tuple of float
        ``(a2, b2)``: forward displacement about the uniform motion (m).
    duty : float
        Fraction of the cycle each foot is on the ground.
    """

    height: float
    bounce: tuple[float, float]
    stride: float
    surge: tuple[float, float]
    duty: float


def _fit_pelvis(style: str, m: float, params: WalkerParams, stride: float | None = None) -> PelvisPath:
    style_k = "walk" if style == "limp" else style  # limp = warped walk: same path
    p = _dense_phase()
    joints = _skeleton(_angles(style_k, p, m, params), params)
    duty = _duty(style_k, m)
    basis = _harmonic2(p)
    dbasis = 4.0 * np.pi * np.stack([-basis[:, 1], basis[:, 0]], -1)  # d/dp
    rows_y, rhs_y, rows_x, rhs_x = [], [], [], []
    for name, start in (("left_ankle", 0.0), ("right_ankle", 0.5)):
        # the flat-foot part of the contact, before the heel rises
        flat = np.mod(p - start, 1.0) <= FLAT_FOOT_SHARE * duty
        planted = np.mod(p - start, 1.0) <= NO_SLIP_SHARE * duty
        ank = joints[:, MARKER_INDEX[name]]
        vx = (np.roll(ank[:, 0], -1) - np.roll(ank[:, 0], 1)) * (p.size / 2.0)
        rows_y.append(np.column_stack([np.ones(flat.sum()), basis[flat]]))
        rhs_y.append(params.ankle_height - ank[flat, 1])
        rows_x.append(np.column_stack([np.ones(planted.sum()), dbasis[planted]]))
        rhs_x.append(-vx[planted])
    if duty < 0.5:  # running: lift the pelvis so that both feet clear the ground in mid-flight
        for name, start in (("left_ankle", 0.0), ("right_ankle", 0.5)):
            mid = np.isclose(np.mod(p - start - (0.5 + duty) / 2.0, 1.0), 0.0, atol=0.6 / p.size)
            ank = joints[mid, MARKER_INDEX[name]]
            other = joints[mid, MARKER_INDEX["right_ankle" if name == "left_ankle" else "left_ankle"]]
            low = np.minimum(ank[:, 1], other[:, 1])
            rows_y.append(FLIGHT_WEIGHT * np.column_stack([np.ones(mid.sum()), basis[mid]]))
            rhs_y.append(FLIGHT_WEIGHT * (params.ankle_height + FLIGHT_CLEARANCE_M * params.leg_amplitude - low))
    (h, b2c, b2s), *_ = np.linalg.lstsq(np.vstack(rows_y), np.concatenate(rhs_y), rcond=None)
    ax, bx = np.vstack(rows_x), np.concatenate(rhs_x)
    if stride is None:
        (stride, s2c, s2s), *_ = np.linalg.lstsq(ax, bx, rcond=None)
    else:
        (s2c, s2s), *_ = np.linalg.lstsq(ax[:, 1:], bx - stride, rcond=None)
    return PelvisPath(height=float(h), bounce=(float(b2c), float(b2s)), stride=float(stride), surge=(float(s2c), float(s2s)), duty=float(duty))


def _reference_degree(style: str) -> float:
    return 0.5 if style == "march" else 0.0


def pelvis_path(style: str, *, march_degree: float = 0.0, params: WalkerParams | None = None) -> PelvisPath:
    """The pelvis motion that keeps the feet planted.

    Height, vertical bounce and forward surge of the pelvis are fitted by least
    squares (second-order Fourier series, half-cycle periodic) so that each
    ankle stays at ``ankle_height`` and does not move forward or backward while
    its foot is flat on the ground (the first ``FLAT_FOOT_SHARE`` of the
    contact, :data:`DUTY_FACTOR`). The stride used is ``params.stride_m`` scaled
    by the kinematic stride at ``march_degree`` over that at the reference
    degree of :func:`sample_params` (0.5 for march; equal for the other styles).

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    march_degree : float in [0, 1]
    params : WalkerParams, optional

    Returns
    -------
    PelvisPath
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    params = _check_params(params, style)
    return _pelvis(style, m, params)


def _pelvis(style: str, m: float, params: WalkerParams) -> PelvisPath:
    ref = _reference_degree(style)
    stride = params.stride_m
    if m != ref:
        stride *= _fit_pelvis(style, m, params).stride / _fit_pelvis(style, ref, params).stride
    return _fit_pelvis(style, m, params, stride=stride)


def sample_params(style: str, random_state: Any = None) -> WalkerParams:
    """Body and gait parameters of one walker.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
        Sets the typical cadence (walk and limp 0.9, run 1.4, march 0.85
        cycles/s) and the stride.
    random_state : None, int or numpy Generator
        ``None`` = the canonical walker of the style (deterministic). A seed or
        generator draws a member of a natural population: every segment length
        (and the ankle height) within +-8 % of the canonical -- a common body
        scale in [0.95, 1.05] times a per-segment factor in [0.972, 1.028];
        cadence within +-10 % -- the pendulum scaling ``scale ** -0.5`` times a
        factor in [0.93, 1.07], so taller walkers step a little slower; leg
        amplitude in [0.9, 1.1] and arm amplitude in [0.8, 1.2] (scales of the
        joint oscillations); trunk lean offset in [-2, 2] degrees. The stride
        follows from legs and amplitude. The same seed gives the same walker.

    Returns
    -------
    WalkerParams
        With ``stride_m`` set so that the stance foot does not slide (for
        ``march``: at the medium degree 0.5; :func:`simulate_walker` rescales it
        for other degrees).
    """
    style = _check_style(style)
    if random_state is None:
        return _canonical_params(style)
    rng = as_rng(random_state)
    scale = rng.uniform(0.95, 1.05)
    seg = {name: float(_DEFAULT_SEGMENTS[name] * scale * rng.uniform(0.972, 1.028)) for name in _SEGMENTS}
    base = WalkerParams(
        **seg,
        ankle_height=float(WalkerParams.ankle_height * scale),
        cadence_hz=float(_DEFAULT_CADENCE[style] * scale**-0.5 * rng.uniform(0.93, 1.07)),
        leg_amplitude=float(rng.uniform(*LEG_AMPLITUDE_RANGE)),
        arm_amplitude=float(rng.uniform(*ARM_AMPLITUDE_RANGE)),
        trunk_lean_offset=float(rng.uniform(*TRUNK_LEAN_RANGE_DEG)),
    )
    return _with_stride(style, base)


def _with_stride(style: str, base: WalkerParams) -> WalkerParams:
    return base.replace(stride_m=_fit_pelvis(style, _reference_degree(style), base).stride)


@functools.lru_cache(maxsize=None)
def _canonical_params(style: str) -> WalkerParams:
    return _with_stride(style, WalkerParams(cadence_hz=_DEFAULT_CADENCE[style]))


# --------------------------------------------------------------------------- clips and patterns


def simulate_walker(
    style: str,
    *,
    cycles: float = 3.0,
    fps: float = 30.0,
    march_degree: float = 0.0,
    start_phase: float = 0.0,
    translate: bool = True,
    random_state: Any = None,
    params: WalkerParams | None = None,
) -> WalkerMotion:
    """Simulate a walker in the world frame.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    cycles : float > 0
        Duration in gait cycles; ``round(cycles * fps / cadence)`` frames.
    fps : float > 0
        Frames per second.
    march_degree : float in [0, 1]
        Only for ``style="march"``.
    start_phase : float
        Phase of the first frame (cycles).
    translate : bool
        True: the pelvis moves toward +x at ``stride_m * cadence_hz`` m/s (for
        ``limp`` the whole world motion, translation included, is the walk's at
        the warped phase, so the feet stay planted exactly as in ``walk``).
        False: walking on the spot (vertical bounce and lateral sway kept).
    random_state : None, int or Generator
        Walker from :func:`sample_params` (ignored when ``params`` is given).
    params : WalkerParams, optional
        An explicit walker.

    Returns
    -------
    WalkerMotion
        Frame ``i`` is at time ``i / fps``. The pelvis starts at x = 0, z = 0;
        the ground is y = 0 (the lowest ankle of the cycle at ``ankle_height``).
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    cycles = check_number(cycles, "cycles", low=0.0, low_inclusive=False)
    fps = check_number(fps, "fps", low=0.0, low_inclusive=False)
    start_phase = check_number(start_phase, "start_phase")
    if params is None:
        params = sample_params(style, random_state)
    params = _check_params(params, style)
    period = fps / params.cadence_hz
    n = max(1, int(round(cycles * period)))
    p_total = start_phase + np.arange(n) / period
    # limp: the whole walk (posture and pelvis path) at the warped phase
    p_body = limp_warp(p_total) if style == "limp" else p_total
    body_style = "walk" if style == "limp" else style
    ang = _angles(body_style, p_body, m, params)
    joints = _skeleton(ang, params)
    path = _pelvis(style, m, params)
    h2 = _harmonic2(p_body)
    p0 = p_body[0]
    h20 = _harmonic2(np.array([p0]))[0]
    x = path.stride * (p_body - p0) + (h2 - h20) @ np.array(path.surge)
    y = path.height + h2 @ np.array(path.bounce)
    offset = np.stack([x if translate else np.zeros(n), y, ang["sway"]], -1)
    joints = joints + offset[:, None, :]
    return WalkerMotion(
        joints3d=joints,
        phase=np.mod(p_total, 1.0),
        fps=fps,
        style=style,
        march_degree=m,
        params=params,
        period_frames=float(period),
        stride_m=path.stride,
    )


def walker_pattern(
    style: str,
    *,
    march_degree: float = 0.0,
    azimuth: float = 0.0,
    elevation: float = 0.0,
    random_state: Any = None,
) -> Pattern:
    """The normalised 21-step cycle straight from the model.

    Parallel projection (:func:`vision_motion.camera.parallel_project`) of the
    body joints at :func:`~vision_motion.containers.step_phases` (phase 0 = left
    heel strike, the fixed point of the footnote-3 warp; the last row repeats
    the first posture), hip at the origin, divided by the mean projected
    hip-head distance over the cycle (so that mean is exactly 1).

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    march_degree : float in [0, 1]
        Only for ``style="march"``.
    azimuth, elevation : float in [-45, 45]
        Camera angles in degrees (see :func:`vision_motion.camera.parallel_project`).
    random_state : None, int or Generator
        Walker from :func:`sample_params`.

    Returns
    -------
    Pattern
        ``points (N_STEPS, N_MARKERS, 2)`` (x = walking direction at azimuth 0,
        y up), ``label=style``, ``params={"azimuth_deg", "elevation_deg", "march_degree"}``,
        ``period_s = 1 / cadence_hz`` (the gait period, as patterns made from clips carry it).
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    azimuth = check_number(azimuth, "azimuth", low=-45.0, high=45.0)
    elevation = check_number(elevation, "elevation", low=-45.0, high=45.0)
    return projected_pattern(style, azimuth, elevation, m, random_state)


def projected_pattern(style: str, azimuth: float, elevation: float, m: float, random_state: Any) -> Pattern:
    """:func:`walker_pattern` for checked arguments, at any view angle :func:`~vision_motion.camera.parallel_project` takes."""
    from .camera import parallel_project

    params = sample_params(style, random_state)
    joints = _skeleton(_angles(style, step_phases(), m, params), params)
    pts = parallel_project(joints, azimuth=azimuth, elevation=elevation)
    pts = pts - pts[:, HIP : HIP + 1]
    scale = float(np.linalg.norm(pts[:, HEAD] - pts[:, HIP], axis=-1).mean())
    return Pattern(
        points=pts / scale,
        label=style,
        params={"azimuth_deg": azimuth, "elevation_deg": elevation, "march_degree": m},
        meta={"source": "vision_motion.walker", "seed": int(random_state) if isinstance(random_state, (int, np.integer)) else None,
              "cadence_hz": params.cadence_hz, "stride_m": params.stride_m},
        period_s=1.0 / params.cadence_hz,
    )
