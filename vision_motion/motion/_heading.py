"""Heading and gait figures of a 3-D clip: travel direction and facing over time, yaw rotation, a summary.

Yaw angles here are rotations about +y in degrees, counter-clockwise seen from
above, 0 = +x: positive = toward the performer's LEFT (a left turn). The
camera's ``direction_deg`` (toward the camera at +z) is ``-yaw``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import find_peaks
from .._validation import check_array, check_number
from ..markers import HIP, MARKER_INDEX, N_MARKERS
from ._bvh import axis_rotation
from ._container import Motion3D


def _smooth(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average along axis 0 over ``width`` (odd) frames; shrinks to the available frames at the ends."""
    x = np.asarray(x, dtype=np.float64)
    n, half = x.shape[0], max(0, width // 2)
    csum = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    count = (hi - lo).reshape((n,) + (1,) * (x.ndim - 1))
    return (csum[hi] - csum[lo]) / count


def _yaw_of(vec_x: np.ndarray, vec_z: np.ndarray) -> np.ndarray:
    """Yaw in degrees (about +y, 0 = +x, + = counter-clockwise from above) of horizontal vectors."""
    return np.degrees(np.arctan2(-vec_z, vec_x))


@dataclass(frozen=True, eq=False)
class HeadingEstimate:
    """Travel direction and body facing over time (yaw in degrees, + = left turn, 0 = +x).

    Parameters
    ----------
    travel_deg : ndarray, shape (n_frames,)
        Direction of the smoothed hip velocity; NaN where the horizontal speed
        is below ``min_speed``. Unwrapped (continuous) where defined.
    facing_deg : ndarray, shape (n_frames,)
        Direction the trunk faces, ``up x (right - left shoulder)``, unwrapped,
        then smoothed over ``window`` frames.
    speed : ndarray, shape (n_frames,)
        Horizontal speed of the smoothed hip path, m/s.
    facing_raw_deg : ndarray, shape (n_frames,)
        The facing before smoothing (unwrapped), with the sway of the trunk.
    window : int
        Width of the moving average in frames. Near the ends of the clip the
        average shrinks to the available frames, so the first and last
        ``window // 2`` frames are less smooth.
    """

    travel_deg: np.ndarray
    facing_deg: np.ndarray
    speed: np.ndarray
    facing_raw_deg: np.ndarray
    window: int = 1

    @property
    def heading_change_deg(self) -> float:
        """Mean facing over the last ``window`` frames minus over the first (+ = turned left).

        Averaging over about one stride removes the trunk's sway within the
        cycle, largest in runs (``scripts/inspect_mocap.py`` compares the
        result with the data set's own figures).
        """
        k = max(1, min(self.window, self.facing_raw_deg.shape[0]))
        return float(self.facing_raw_deg[-k:].mean() - self.facing_raw_deg[:k].mean())

    def travel_vs_facing_deg(self, part: tuple[float, float] = (0.25, 0.75)) -> float:
        """Circular mean of travel minus facing over a part of the clip (0 forward, +90 to the left, 180 backward)."""
        n = self.facing_deg.shape[0]
        sl = slice(int(part[0] * n), max(int(part[1] * n), int(part[0] * n) + 1))
        d = np.radians(self.travel_deg[sl] - self.facing_deg[sl])
        d = d[np.isfinite(d)]
        if d.size == 0:
            return float("nan")
        return float(np.degrees(np.arctan2(np.sin(d).mean(), np.cos(d).mean())))

    def mean_travel_deg(self) -> float:
        """Circular mean of the travel direction over the frames where it is defined."""
        t = np.radians(self.travel_deg[np.isfinite(self.travel_deg)])
        if t.size == 0:
            return float("nan")
        return float(np.degrees(np.arctan2(np.sin(t).mean(), np.cos(t).mean())))


def _unwrap_deg(a: np.ndarray) -> np.ndarray:
    out = np.full_like(a, np.nan)
    ok = np.isfinite(a)
    if ok.any():
        out[ok] = np.degrees(np.unwrap(np.radians(a[ok])))
    return out


def estimate_heading(
    joints3d: np.ndarray | Motion3D,
    fps: float | None = None,
    *,
    smooth_s: float = 1.0,
    min_speed: float = 0.1,
) -> HeadingEstimate:
    """Estimate the heading of travel and the facing of the body over time.

    Parameters
    ----------
    joints3d : ndarray, shape (n_frames, N_MARKERS, 3), or Motion3D
        Marker points in metres, project frame (y up).
    fps : float, optional
        Frames per second (taken from the Motion3D when given one).
    smooth_s : float, default 1.0
        Width of the moving average in seconds (about one stride), which
        removes the sway within the gait cycle.
    min_speed : float, default 0.1
        Below this horizontal speed (m/s) the travel direction is NaN.

    Returns
    -------
    HeadingEstimate
    """
    if isinstance(joints3d, Motion3D):
        fps = joints3d.fps if fps is None else fps
        joints3d = joints3d.joints3d
    pts = check_array(joints3d, "joints3d", (None, N_MARKERS, 3))
    fps = check_number(fps, "fps", low=0, low_inclusive=False, fix="Pass the frame rate of the clip.")
    smooth_s = check_number(smooth_s, "smooth_s", low=0)
    width = 2 * int(round(smooth_s * fps / 2)) + 1  # odd, so the average is centred
    hip = _smooth(pts[:, HIP, :], width)
    vel = np.gradient(hip, axis=0) * fps if pts.shape[0] > 1 else np.zeros_like(hip)
    speed = np.hypot(vel[:, 0], vel[:, 2])
    travel = np.where(speed >= min_speed, _yaw_of(vel[:, 0], vel[:, 2]), np.nan)
    lr = pts[:, MARKER_INDEX["right_shoulder"]] - pts[:, MARKER_INDEX["left_shoulder"]]
    # forward = up x (right - left) = (lr_z, 0, -lr_x)
    f = np.stack([lr[:, 2], -lr[:, 0]], axis=1)
    raw = _unwrap_deg(_yaw_of(f[:, 0], f[:, 1]))
    facing = _smooth(raw, width)  # unwrapped angles average without wrap-around trouble
    travel = _unwrap_deg(travel)
    return HeadingEstimate(travel_deg=travel, facing_deg=facing, speed=speed, facing_raw_deg=raw, window=width)


def rotate_yaw(joints3d: np.ndarray, yaw_deg: float, *, about: np.ndarray | None = None) -> np.ndarray:
    """Rotate points about the vertical axis (+y) by ``yaw_deg`` (+ = counter-clockwise from above).

    Parameters
    ----------
    joints3d : ndarray, shape (..., 3)
    yaw_deg : float
    about : ndarray, shape (3,), optional
        A point on the rotation axis (default the origin).

    Returns
    -------
    ndarray, shape (..., 3)
    """
    r = axis_rotation("Y", np.array([check_number(yaw_deg, "yaw_deg")]))[0]
    pts = np.asarray(joints3d, dtype=np.float64)
    c = np.zeros(3) if about is None else np.asarray(about, dtype=np.float64)
    return (pts - c) @ r.T + c


def _cadence_steps_per_min(pts: np.ndarray, fps: float) -> float:
    d = pts[:, MARKER_INDEX["left_ankle"]] - pts[:, MARKER_INDEX["right_ankle"]]
    dist = np.hypot(d[:, 0], d[:, 2])
    if dist.size < 3:
        return float("nan")
    prominence = 0.3 * (np.percentile(dist, 95) - np.percentile(dist, 5))
    peaks = find_peaks(dist, distance=max(1, int(0.2 * fps)), prominence=max(prominence, 1e-6))
    if peaks.size < 2:
        return float("nan")
    return float(60.0 * fps / np.median(np.diff(peaks)))


def motion_summary(motion: Motion3D) -> dict[str, Any]:
    """Figures of a clip: frames, fps, duration, speed, heading change, travel vs facing, cadence.

    ``speed_mps`` is the hip path length (horizontal) over the duration;
    ``heading_change_deg`` the change of the shoulder-line facing (+ = left);
    ``travel_vs_facing_deg`` over the middle half (0 forward, +90 to the left,
    180 backward); ``cadence_steps_per_min`` from the peaks of the horizontal
    ankle-to-ankle distance (rough). Also the mean hip height and hip-head distance.
    """
    pts = motion.joints3d
    hip = pts[:, HIP]
    step = np.diff(hip[:, [0, 2]], axis=0)
    path = float(np.linalg.norm(step, axis=1).sum())
    dur = motion.duration
    h = estimate_heading(motion)
    return {
        "frames": motion.n_frames,
        "fps": motion.fps,
        "duration_s": dur,
        "skeleton": motion.skeleton,
        "speed_mps": path / dur if dur > 0 else float("nan"),
        "net_displacement_m": float(np.hypot(*(hip[-1, [0, 2]] - hip[0, [0, 2]]))),
        "heading_change_deg": h.heading_change_deg,
        "mean_travel_deg": h.mean_travel_deg(),
        "start_facing_deg": float(h.facing_deg[0]),
        "travel_vs_facing_deg": h.travel_vs_facing_deg(),
        "cadence_steps_per_min": _cadence_steps_per_min(pts, motion.fps),
        "hip_height_m": float(np.median(hip[:, 1])),
        "hip_head_m": float(np.median(np.linalg.norm(pts[:, MARKER_INDEX["head"]] - hip, axis=1))),
    }
