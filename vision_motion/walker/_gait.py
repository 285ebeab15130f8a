"""Gait of the synthetic walker: styles, Fourier coefficients, body parameters, phase warps and joint angles."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from .._validation import check_array, check_choice, check_number, fail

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
    "run_real": {  # fitted to CMU subject 09's run (scripts/measure_run_kinematics.py --fit); the rest as "run"
        "hip_flexion": (9.5, 24.0, -15.5, -7.1, 3.7),
        "knee_flexion": (52.0, -9.8, -36.6, -20.3, 16.3),
        "shoulder_flexion": (-12.6, -17.7, 17.7, -3.6, 0.2),
        "elbow_flexion": (101.4, -10.2, 8.6, 0.6, -3.6),
        "shoulder_abduction": (10.0, 0.0, 0.0, 0.0, 0.0),
        "hip_adduction": (4.0, 0.0, 0.0, 0.0, 0.0),
        "trunk_lean": (9.8, 0.0, 0.0, -1.8, 0.6),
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
"""Fourier coefficients ``(a0, a1, b1, a2, b2)`` of every degree of freedom
(:data:`JOINTS`) for the anchors ``walk``, ``run``, ``march_medium`` (march
degree 0.5) and ``goose`` (march degree 1), hand-tuned; march degree 0 is
``walk``. ``run_real``: the limb and trunk curves fitted to a real runner (CMU
subject 09, mocap.cs.cmu.edu), the end of :attr:`WalkerParams.run_blend`: a
longer push-off (thigh further back, knee straighter at toe-off), the arms
swinging earlier and the elbows bent more than the hand-tuned ``run``
(``scripts/measure_run_kinematics.py``). Read-only."""

_MARCH_ANCHORS = ((0.0, "walk"), (0.5, "march_medium"), (1.0, "goose"))

DUTY_FACTOR: dict[str, float] = {"walk": 0.62, "run": 0.38, "run_real": 0.38, "march_medium": 0.6, "goose": 0.6}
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
    hip_amplitude : float
        Further scale of the oscillating part of the hip flexion alone (1 =
        canonical): a longer stride without more knee flexion, as real runners
        sweep the thigh further than the canonical run does.
    trunk_lean_offset : float
        Added to the trunk lean (degrees).
    run_blend : float in [0, 1]
        Running only (0 for the other styles): the joint curves blend the
        hand-tuned ``run`` anchor (0) linearly with ``run_real`` (1), a real
        runner's (:data:`COEFFICIENTS`).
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
    hip_amplitude: float = 1.0
    trunk_lean_offset: float = 0.0
    run_blend: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "trunk_lean_offset":
                v = check_number(value, f.name, low=-30.0, high=30.0)
            elif f.name == "run_blend":
                v = check_number(value, f.name, low=0.0, high=1.0)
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
        from ._simulate import sample_params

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


def _anchors(style: str, march_degree: float, run_blend: float = 0.0) -> tuple[tuple[float, str], ...]:
    if style == "march":
        return _march_blend(march_degree)
    if style == "run":
        return ((1.0 - run_blend, "run"), (run_blend, "run_real")) if run_blend else ((1.0, "run"),)
    return ((1.0, "walk"),)


def _check_run_blend(style: str, params: WalkerParams) -> float:
    if params.run_blend and style != "run":
        raise fail("run_blend", f"0 for style {style!r} (only 'run' blends toward a real runner)", params.run_blend,
                   "Use style='run' or leave run_blend at 0.")
    return params.run_blend


def _anchor_coefficients(style: str, march_degree: float, run_blend: float = 0.0) -> np.ndarray:
    """Coefficient table (len(JOINTS), 5) of a style, interpolated for march (and for ``run_blend``)."""
    return sum(w * np.array([COEFFICIENTS[name][j] for j in JOINTS], dtype=float) for w, name in _anchors(style, march_degree, run_blend))


def _fourier(coef: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Evaluate series ``coef (J, 5)`` at ``phase (n,)`` -> (n, J)."""
    w = 2.0 * np.pi * np.mod(phase, 1.0)[:, None]
    return coef[:, 0] + coef[:, 1] * np.cos(w) + coef[:, 2] * np.sin(w) + coef[:, 3] * np.cos(2 * w) + coef[:, 4] * np.sin(2 * w)


def _scaled_coefficients(style: str, march_degree: float, params: WalkerParams) -> np.ndarray:
    coef = _anchor_coefficients(style, march_degree, _check_run_blend(style, params)).copy()
    j = {name: i for i, name in enumerate(JOINTS)}
    for name in ("hip_flexion", "shoulder_flexion"):
        amp = params.leg_amplitude * params.hip_amplitude if name == "hip_flexion" else params.arm_amplitude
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
