"""Forward kinematics of the synthetic walker: skeleton, rigid segments and the planted-foot pelvis path."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..markers import HEAD, HIP, MARKER_INDEX, N_MARKERS
from ._gait import (DUTY_FACTOR, FLAT_FOOT_SHARE, FLIGHT_CLEARANCE_M, FLIGHT_WEIGHT, NO_SLIP_SHARE, WalkerParams,
                    _anchors, _angles, _as_phase, _check_march, _check_params, _check_style)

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


def _duty(style: str, m: float, run_blend: float = 0.0) -> float:
    return float(sum(w * DUTY_FACTOR[name] for w, name in _anchors(style, m, run_blend)))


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
    duty = _duty(style_k, m, params.run_blend)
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
