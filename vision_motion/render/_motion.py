"""The pure core: 3-D joint motion -> lazy marker-video frames and their ground truth.

Visibility: ``visible_fraction`` of a marker is the share of its disc (coverage
weighted, the part outside the frame counting as hidden) not covered by
anything drawn after it; ``visible = visible_fraction >= VISIBLE_THRESHOLD``.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._log import progress as _progress
from .._validation import check_array, check_number, fail
from ..markers import N_MARKERS
from ._raster import draw, draw_order, marker_visibility
from ._scene import _frame_primitives, _layout, _Layout
from ._sensor import _add_noise, background_image

VISIBLE_THRESHOLD: float = 0.95
"""A marker counts as visible when at least this fraction of its disc is seen."""

AZIMUTH_RANGE_DEG: tuple[float, float] = (-45.0, 45.0)
"""Supported camera azimuth (parallel projection), degrees."""

ELEVATION_RANGE_DEG: tuple[float, float] = (-30.0, 30.0)
"""Supported camera elevation, degrees (positive = camera above, looking down)."""

SIZE_RANGE: tuple[int, int] = (32, 4096)
NOISE_MAX: float = 50.0


@dataclass(frozen=True, eq=False)
class RenderTruth:
    """Ground truth of a rendered motion.

    Attributes
    ----------
    points2d : ndarray, shape (n_frames, N_MARKERS, 2)
        True marker centres in pixels (x right, y down, top-left pixel centre at 0, 0).
    visible : ndarray, shape (n_frames, N_MARKERS), bool
        ``visible_fraction >= VISIBLE_THRESHOLD``.
    visible_fraction : ndarray, shape (n_frames, N_MARKERS)
        Share of the marker disc seen (in the frame and not covered by nearer parts).
    depth : ndarray, shape (n_frames, N_MARKERS)
        Distance of each joint from the camera in metres (larger = farther;
        parallel: along the viewing axis, relative to the world origin).
    marker_radius_px : ndarray, shape (n_frames, N_MARKERS)
        Radius of each drawn marker disc.
    fps : float
    frame_size : tuple of int
        ``(width, height)``.
    projection : dict
        How 3-D world points map to pixels (JSON-able): parallel (azimuth,
        elevation, ``scale_px_per_m``, ``origin_m``, ``origin_px``, see
        :func:`parallel_to_pixels`) or perspective (camera focal length,
        rotation, position).
    """

    points2d: np.ndarray
    visible: np.ndarray
    visible_fraction: np.ndarray
    depth: np.ndarray
    marker_radius_px: np.ndarray
    fps: float
    frame_size: tuple[int, int]
    projection: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.points2d.shape[0])


def _check_size(size: Any, param: str = "size") -> tuple[int, int]:
    try:
        w, h = size
    except (TypeError, ValueError):
        raise fail(param, "a (width, height) pair of pixels", repr(size), "Pass e.g. (640, 480).") from None
    lo, hi = SIZE_RANGE
    w = check_number(w, f"{param} width", low=lo, high=hi, integer=True, fix=f"Use a width of {lo} to {hi} pixels.")
    h = check_number(h, f"{param} height", low=lo, high=hi, integer=True, fix=f"Use a height of {lo} to {hi} pixels.")
    return w, h


def render_motion(joints3d: Any, fps: float, *, camera: Any = None, azimuth: float = 0.0, elevation: float = 0.0,
                  size: tuple[int, int] = (640, 480), noise: float = 0.0, background: bool = True, seed: int = 0,
                  scale: float | None = None, progress: bool = False) -> tuple[Iterator[np.ndarray], RenderTruth]:
    """Render 3-D joint motion as a marker video (pure; frames are produced lazily).

    Parameters
    ----------
    joints3d : array_like, shape (n_frames, N_MARKERS, 3)
        World joint positions in metres (x = walking direction, y = up, z
        toward the camera at azimuth 0), in protocol order.
    fps : float
        Frame rate (recorded in the truth).
    camera : PerspectiveCamera or None
        ``None`` = parallel projection (:func:`vision_motion.camera.parallel_project`)
        at ``azimuth`` / ``elevation``, scaled so the whole clip fills
        :data:`PARALLEL_FILL` of the frame (or at ``scale`` px per metre).
        A camera: perspective; its ``width``/``height`` should equal ``size``.
    azimuth, elevation : float
        Parallel view angles in degrees (must be 0 with a camera).
    size : (int, int)
        Frame ``(width, height)`` in pixels.
    noise : float
        Standard deviation of Gaussian sensor noise in 8-bit levels.
    background : bool
        Smooth textured background (else plain grey).
    seed : int
        Seeds the background texture and the noise.
    scale : float, optional
        Parallel image scale in pixels per metre (default: fit the clip).
    progress : bool
        Show a progress bar while frames are produced.

    Returns
    -------
    frames : iterator of ndarray, shape (height, width, 3), uint8 BGR
    truth : RenderTruth
    """
    joints3d = check_array(joints3d, "joints3d", (None, N_MARKERS, 3))
    if joints3d.shape[0] == 0:
        raise fail("joints3d", "at least one frame", "0 frames")
    fps = check_number(fps, "fps", low=0, low_inclusive=False, fix="Give the frame rate in frames per second.")
    width, height = _check_size(size)
    noise = check_number(noise, "noise", low=0, high=NOISE_MAX)
    seed = check_number(seed, "seed", low=0, integer=True, fix="Use a non-negative whole number.")
    if camera is None:
        azimuth = check_number(azimuth, "azimuth", low=AZIMUTH_RANGE_DEG[0], high=AZIMUTH_RANGE_DEG[1])
        elevation = check_number(elevation, "elevation", low=ELEVATION_RANGE_DEG[0], high=ELEVATION_RANGE_DEG[1])
        if scale is not None:
            scale = check_number(scale, "scale", low=0, low_inclusive=False)
    elif azimuth != 0 or elevation != 0:
        raise fail("azimuth/elevation", "0 with a perspective camera", f"{azimuth}/{elevation}",
                   "The camera's rotation sets the view; build it with vision_motion.camera.frame_camera(..., elevation=E).")
    elif (int(camera.width), int(camera.height)) != (width, height):
        raise fail("size", f"the camera's image size {camera.width}x{camera.height}", f"{width}x{height}",
                   "Build the camera for the frame size, e.g. frame_camera(joints3d, width, height).")
    lay = _layout(joints3d, camera, azimuth, elevation, width, height, scale)
    n = joints3d.shape[0]
    frac = np.empty((n, N_MARKERS))
    for i in range(n):
        prims, markers = _frame_primitives(lay, i)
        order = draw_order(prims, markers)
        for m, mp in markers.items():
            frac[i, m] = marker_visibility(order, mp, width, height)
    truth = RenderTruth(points2d=lay.pixels[:, :N_MARKERS].copy(), visible=frac >= VISIBLE_THRESHOLD,
                        visible_fraction=frac, depth=lay.depth[:, :N_MARKERS].copy(),
                        marker_radius_px=lay.marker_radius.copy(), fps=fps, frame_size=(width, height),
                        projection=lay.projection)
    return _frames(lay, noise, background, seed, progress), truth


def _frames(lay: _Layout, noise: float, background: bool, seed: int, progress: bool) -> Iterator[np.ndarray]:
    base = background_image(lay.width, lay.height, seed=seed, textured=background).astype(np.float32)
    rng = np.random.default_rng([int(seed), 11])
    for i in _progress(range(lay.pixels.shape[0]), enabled=progress, desc="render", unit="frame"):
        img = base.copy()
        prims, markers = _frame_primitives(lay, i)
        for prim in draw_order(prims, markers):
            draw(img, prim)
        yield _add_noise(img, noise, rng)
