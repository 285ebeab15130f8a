"""Cameras for the synthetic walker: parallel projection and a pinhole camera.

World frame (metres, see :mod:`vision_motion.walker`): ``x`` = walking
direction, ``y`` = up, ``z`` = toward the camera at azimuth 0.

Parallel projection
-------------------
The viewing direction (from the subject toward the camera) is
``c = (sin a cos e, sin e, cos a cos e)`` for azimuth ``a`` and elevation ``e``;
the image axes are ``right = (cos a, 0, -sin a)`` and
``up = (-sin a sin e, cos e, -cos a sin e)``. Equivalently, world -> camera
coordinates are ``R = R_x(e) @ R_y(-a)`` (first rotate about the vertical axis
by ``-a``, then about the camera's x axis by ``+e``, with the right-handed
elementary rotations ``R_y(t) = [[cos t, 0, sin t], [0, 1, 0], [-sin t, 0, cos t]]``
and ``R_x(t) = [[1, 0, 0], [0, cos t, -sin t], [0, sin t, cos t]]``); the parallel
projection keeps the first two camera coordinates (x right, y UP) and drops
the third, whose negative is the depth (larger = farther).

Positive azimuth shows the walker partly from the FRONT (as if it were
heading toward the camera by that angle; identical to
``heading_rotation(a)`` seen at azimuth 0); positive elevation puts the camera
above, looking down.

Perspective camera
------------------
:class:`PerspectiveCamera` is a pinhole camera with OpenCV conventions: its
``rotation`` maps world to camera coordinates whose axes are x right, y DOWN,
z forward (along the optical axis); pixels are ``u = cx + f X/Z``,
``v = cy + f Y/Z`` with the principal point at the image centre
``((width - 1) / 2, (height - 1) / 2)`` (integer pixel coordinates are pixel
centres).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import check_array, check_number, fail

__all__ = [
    "MAX_VIEW_ANGLE",
    "MIN_DISTANCE_M",
    "DISTANCE_PER_EXTENT",
    "parallel_rotation",
    "parallel_project",
    "parallel_depth",
    "heading_rotation",
    "PerspectiveCamera",
    "frame_camera",
]

MAX_VIEW_ANGLE: float = 90.0
"""Largest |azimuth|, |elevation| or |direction| (degrees) the camera functions accept."""

MIN_DISTANCE_M: float = 8.0
"""Smallest camera distance (m) chosen by :func:`frame_camera` (a long lens keeps
perspective distortion modest)."""

DISTANCE_PER_EXTENT: float = 6.0
"""Camera distance chosen by :func:`frame_camera`, in diagonals of the bounding box of the clip's
points: every point is seen within ``asin(1 / (2 * 6))`` = 4.8 degrees of the direction to the box centre
(a long lens, as gait labs use). The figure's size in the image does not depend on it (the focal length
scales with the distance); the perspective error of the patterns does (its part due to perspective
alone is measured by ``perspective_oracle`` of ``scripts/bench_patterns.py``)."""


def _angle(value: Any, name: str, limit: float = MAX_VIEW_ANGLE) -> float:
    return check_number(value, name, low=-limit, high=limit)


def _points(points3d: Any, name: str = "points3d") -> np.ndarray:
    arr = np.asarray(points3d, dtype=float) if not isinstance(points3d, np.ndarray) else points3d
    if arr.ndim < 1 or arr.shape[-1] != 3:
        raise fail(name, "an array of shape (..., 3)", f"shape {np.shape(points3d)}", "Pass 3-D points (x, y, z) in the last axis.")
    return check_array(arr, name, [None] * arr.ndim)


def _ry(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def parallel_rotation(*, azimuth: float = 0.0, elevation: float = 0.0) -> np.ndarray:
    """World -> camera rotation of the parallel view, ``R_x(e) @ R_y(-a)``, (3, 3).

    Rows are the image right axis, the image up axis and the viewing direction
    toward the camera (see the module docstring). Angles in degrees.
    """
    a = np.radians(_angle(azimuth, "azimuth"))
    e = np.radians(_angle(elevation, "elevation"))
    return _rx(e) @ _ry(-a)


def parallel_project(points3d: Any, *, azimuth: float = 0.0, elevation: float = 0.0) -> np.ndarray:
    """Parallel (orthographic) projection.

    Parameters
    ----------
    points3d : array_like, shape (..., 3)
        World points (any unit).
    azimuth, elevation : float in [-90, 90]
        Camera angles in degrees (positive azimuth: seen partly from the front;
        positive elevation: camera above, looking down).

    Returns
    -------
    ndarray, shape (..., 2)
        x = image right (= walking direction at azimuth 0), y = UP, same units.
    """
    pts = _points(points3d)
    rot = parallel_rotation(azimuth=azimuth, elevation=elevation)
    return pts @ rot[:2].T


def parallel_depth(points3d: Any, *, azimuth: float = 0.0, elevation: float = 0.0) -> np.ndarray:
    """Signed distance along the viewing axis of the parallel view, shape (...,).

    Larger = farther from the camera (0 for the world origin); same units as
    the points.
    """
    pts = _points(points3d)
    rot = parallel_rotation(azimuth=azimuth, elevation=elevation)
    return -(pts @ rot[2])


def heading_rotation(direction_deg: float) -> np.ndarray:
    """Rotation about the vertical axis turning a walk along +x toward the camera.

    ``heading_rotation(d) @ (1, 0, 0) = (cos d, 0, sin d)``: 0 = across the
    view, positive = toward the camera (+z). Equals ``R_y(-d)``.

    Parameters
    ----------
    direction_deg : float in [-90, 90]

    Returns
    -------
    ndarray, shape (3, 3)
    """
    d = np.radians(_angle(direction_deg, "direction"))
    return _ry(-d)


@dataclass(frozen=True, eq=False)
class PerspectiveCamera:
    """A pinhole camera (OpenCV conventions: camera x right, y down, z forward).

    Attributes
    ----------
    width, height : int
        Image size in pixels.
    focal_px : float
        Focal length in pixels.
    rotation : ndarray, shape (3, 3)
        World -> camera rotation (rows: image right, image down, optical axis).
    position : ndarray, shape (3,)
        Camera centre in world metres.
    """

    width: int
    height: int
    focal_px: float
    rotation: np.ndarray
    position: np.ndarray

    def __post_init__(self) -> None:
        w = check_number(self.width, "width", low=1, integer=True)
        h = check_number(self.height, "height", low=1, integer=True)
        f = check_number(self.focal_px, "focal_px", low=0.0, low_inclusive=False)
        rot = check_array(self.rotation, "rotation", (3, 3))
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
            raise fail("rotation", "a proper rotation matrix (orthonormal, det +1)", "another matrix")
        pos = check_array(self.position, "position", (3,))
        for name, value in (("width", w), ("height", h), ("focal_px", f), ("rotation", rot), ("position", pos)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def principal_point(self) -> tuple[float, float]:
        """Image centre ``((width - 1) / 2, (height - 1) / 2)`` in pixels."""
        return ((self.width - 1) / 2.0, (self.height - 1) / 2.0)

    def project(self, points3d: Any) -> tuple[np.ndarray, np.ndarray]:
        """Project world points.

        Parameters
        ----------
        points3d : array_like, shape (..., 3)
            World points in metres.

        Returns
        -------
        pixels : ndarray, shape (..., 2)
            x right, y DOWN, in pixels; NaN for points not in front of the camera.
        depth : ndarray, shape (...,)
            Distance along the optical axis in metres (positive in front).
        """
        pts = _points(points3d)
        cam = (pts - self.position) @ self.rotation.T
        depth = cam[..., 2]
        cx, cy = self.principal_point
        ok = depth > 0
        safe = np.where(ok, depth, 1.0)
        u = np.where(ok, cx + self.focal_px * cam[..., 0] / safe, np.nan)
        v = np.where(ok, cy + self.focal_px * cam[..., 1] / safe, np.nan)
        return np.stack([u, v], -1), depth


def _look_at(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    forward = target - position
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right = right / np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward])


def frame_camera(
    points3d_world: Any,
    width: int,
    height: int,
    *,
    elevation: float = 0.0,
    fill: float = 0.6,
    margin: float = 0.05,
) -> PerspectiveCamera:
    """A camera on the +z side aimed at the centre of a clip's path.

    The camera stands at ``max(MIN_DISTANCE_M, DISTANCE_PER_EXTENT * path extent)``
    metres (the extent is the diagonal of the bounding box of all points) from
    the centre of that box, on the +z side, raised by
    ``elevation`` degrees (looking down), with a level horizon (no roll), and
    is turned so that the image of the whole clip is centred. The focal length
    makes a figure as tall as the median per-frame extent about ``fill`` of
    the image height, reduced where needed so that every point of every frame
    stays inside the image with ``margin`` (fraction of each image side) to
    spare -- a long walk across the view is therefore smaller than ``fill``.

    Parameters
    ----------
    points3d_world : array_like, shape (n_frames, P, 3)
        The clip's world points (metres), e.g. ``WalkerMotion.joints3d``.
    width, height : int >= 16
        Image size in pixels.
    elevation : float in [-45, 45]
        Camera elevation in degrees (positive = above, looking down).
    fill : float in (0, 1]
        Target figure height as a fraction of the image height.
    margin : float in [0, 0.4]
        Border kept free on each side, as a fraction of the image size.

    Returns
    -------
    PerspectiveCamera
    """
    pts = check_array(points3d_world, "points3d_world", (None, None, 3))
    if pts.shape[0] == 0 or pts.shape[1] == 0:
        raise fail("points3d_world", "at least one frame and one point", f"shape {pts.shape}")
    w = check_number(width, "width", low=16, integer=True)
    h = check_number(height, "height", low=16, integer=True)
    e = np.radians(check_number(elevation, "elevation", low=-45.0, high=45.0))
    fill = check_number(fill, "fill", low=0.0, high=1.0, low_inclusive=False)
    margin = check_number(margin, "margin", low=0.0, high=0.4)
    flat = pts.reshape(-1, 3)
    lo, hi = flat.min(0), flat.max(0)
    target = (lo + hi) / 2.0
    extent = float(np.linalg.norm(hi - lo))
    distance = max(MIN_DISTANCE_M, DISTANCE_PER_EXTENT * extent)
    position = target + distance * np.array([0.0, np.sin(e), np.cos(e)])
    rot = _look_at(position, target)
    for _ in range(4):  # turn the camera so that the image bounding box is centred
        cam = (flat - position) @ rot.T
        xn, yn = cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2]
        dx, dy = (xn.max() + xn.min()) / 2.0, (yn.max() + yn.min()) / 2.0
        rot = _look_at(position, position + rot[2] + dx * rot[0] + dy * rot[1])
    cam = (flat - position) @ rot.T
    if np.any(cam[:, 2] <= 0.1):  # pragma: no cover (distance >= DISTANCE_PER_EXTENT extents)
        raise fail("points3d_world", "points in front of the camera", "points behind it")
    figure_h = float(np.median(pts[..., 1].max(1) - pts[..., 1].min(1)))
    f_fill = fill * h * distance / max(figure_h, 1e-6)
    xn, yn = np.abs(cam[:, 0] / cam[:, 2]).max(), np.abs(cam[:, 1] / cam[:, 2]).max()
    half_w, half_h = (w - 1) / 2.0 * (1 - 2 * margin), (h - 1) / 2.0 * (1 - 2 * margin)
    f_fit = min(half_w / max(xn, 1e-12), half_h / max(yn, 1e-12))
    return PerspectiveCamera(width=w, height=h, focal_px=float(min(f_fill, f_fit)), rotation=rot, position=position)
