"""Pixel mapping of a motion: projected drawing points per frame and the primitives of each frame.

Parallel projection: the clip's bounding box fills :data:`PARALLEL_FILL` of the
frame (or a given scale); perspective: a pinhole camera, with the marker radius
scaled by the subject's distance relative to the clip's median.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import fail
from ..markers import MARKER_COLORS_BGR, MARKER_NAMES, N_MARKERS
from ._body import (_I, _MARKER_SURFACE_M, _X, FAR_SIDE_SHADE, HEAD_RADIUS_M, LIMBS, NECK_RADIUS_M, SHIRT_BGR,
                    SKIN_BGR, TRUNK_RADIUS_M, _extended_points)
from ._raster import Primitive, convex_hull

MARKER_RADIUS_PX: float = 4.0
"""Marker disc radius in pixels for a 480-pixel-high frame (scaled with the height;
in perspective also with the subject's distance, relative to the clip's median)."""

PARALLEL_FILL: float = 0.8
"""Parallel projection: the walker's bounding box over the clip fills this share of the frame."""


@dataclass(frozen=True)
class _Layout:
    """Projected drawing points of every frame."""

    pixels: np.ndarray      # (n, N_DRAW_POINTS, 2) x right, y down
    depth: np.ndarray       # (n, N_DRAW_POINTS) metres, larger = farther
    px_per_m: np.ndarray    # (n, N_DRAW_POINTS) local image scale
    marker_radius: np.ndarray  # (n, N_MARKERS) pixels
    width: int
    height: int
    projection: dict[str, Any]


def _parallel_mapping(xy: np.ndarray, width: int, height: int, fill: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Scale and origins mapping parallel-projected metres (x right, y up) into the frame."""
    pad = HEAD_RADIUS_M
    lo = xy.reshape(-1, 2).min(axis=0) - pad
    hi = xy.reshape(-1, 2).max(axis=0) + pad
    ext = np.maximum(hi - lo, 1e-6)
    scale = fill * min(width / ext[0], height / ext[1])
    origin_m = 0.5 * (lo + hi)
    origin_px = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    return float(scale), origin_m, origin_px


def parallel_to_pixels(xy: np.ndarray, projection: Mapping[str, Any]) -> np.ndarray:
    """Image mapping of the parallel projection: metres (x right, y up) -> pixels (x right, y down).

    ``pixel = origin_px + scale_px_per_m * (x - x0, -(y - y0))`` with the values
    stored in ``projection`` (the ``"projection"`` entry of a clip sidecar or
    :attr:`RenderTruth.projection`).
    """
    xy = np.asarray(xy, float)
    s = float(projection["scale_px_per_m"])
    o_m = np.asarray(projection["origin_m"], float)
    o_px = np.asarray(projection["origin_px"], float)
    out = np.empty_like(xy)
    out[..., 0] = o_px[0] + s * (xy[..., 0] - o_m[0])
    out[..., 1] = o_px[1] - s * (xy[..., 1] - o_m[1])
    return out


def _layout(joints3d: np.ndarray, camera: Any, azimuth: float, elevation: float, width: int, height: int,
            scale: float | None) -> _Layout:
    from .. import camera as cam

    pts = _extended_points(joints3d)
    if camera is None:
        xy = cam.parallel_project(pts, azimuth=azimuth, elevation=elevation)
        depth = cam.parallel_depth(pts, azimuth=azimuth, elevation=elevation)
        fit_scale, origin_m, origin_px = _parallel_mapping(xy, width, height, PARALLEL_FILL)
        s = fit_scale if scale is None else float(scale)
        projection = {"kind": "parallel", "azimuth_deg": float(azimuth), "elevation_deg": float(elevation),
                      "scale_px_per_m": s, "origin_m": origin_m.tolist(), "origin_px": origin_px.tolist()}
        pixels = parallel_to_pixels(xy, projection)
        px_per_m = np.full(depth.shape, s)
        rel = np.ones(joints3d.shape[:2])
    else:
        pixels, depth = camera.project(pts)
        pixels, depth = np.asarray(pixels, float), np.asarray(depth, float)
        if not np.all(np.isfinite(pixels)) or np.any(depth <= 0):
            bad = int(np.sum(np.any(~np.isfinite(pixels).all(-1) | (depth <= 0), axis=1)))
            raise fail("camera", "every body point in front of the camera", f"points behind it in {bad} frames",
                       "Move the camera back, e.g. build it with vision_motion.camera.frame_camera(joints3d, w, h).")
        px_per_m = float(camera.focal_px) / np.maximum(depth, 1e-6)
        ref = float(np.median(px_per_m[:, _I["hip"]]))
        rel = px_per_m[:, :N_MARKERS] / ref
        projection = {"kind": "perspective", "focal_px": float(camera.focal_px),
                      "rotation": np.asarray(camera.rotation, float).tolist(),
                      "position": np.asarray(camera.position, float).tolist(),
                      "camera_width": int(camera.width), "camera_height": int(camera.height)}
    marker_radius = MARKER_RADIUS_PX * (height / 480.0) * rel
    return _Layout(pixels, depth, px_per_m, marker_radius, width, height, projection)


def _frame_primitives(lay: _Layout, i: int) -> tuple[list[Primitive], dict[int, Primitive]]:
    """Body parts and marker discs of frame ``i``."""
    P, D, S = lay.pixels[i], lay.depth[i], lay.px_per_m[i]

    def part(name, idx, radius_m, color, shaded=True):
        idx = list(idx)
        r = radius_m * float(S[idx].mean())
        return Primitive(P[idx], r, color, float(D[idx].mean()), shaded, name)

    # which side is nearer decides the darker colour of the far limbs
    near_left = D[_I["left_shoulder"]] + D[_I["left_knee"]] < D[_I["right_shoulder"]] + D[_I["right_knee"]]
    head = part("head", [_I["head"]], HEAD_RADIUS_M, SKIN_BGR)
    # the neck reaches halfway up to the head centre and is always drawn just behind the head
    neck_pts = np.stack([P[_X["neck"]], 0.5 * (P[_X["neck"]] + P[_I["head"]])])
    neck = Primitive(neck_pts, NECK_RADIUS_M * float(S[[_X["neck"], _I["head"]]].mean()), SKIN_BGR,
                     max(float(D[[_X["neck"], _I["head"]]].mean()), head.depth + 1e-6), True, "neck")
    prims = [head, neck]
    trunk_idx = [_X["trunk_ls"], _X["trunk_rs"], _X["trunk_rh"], _X["trunk_lh"]]
    hull = convex_hull(P[trunk_idx])
    r_trunk = TRUNK_RADIUS_M * float(S[trunk_idx].mean())
    prims.append(Primitive(hull, r_trunk, SHIRT_BGR, float(D[trunk_idx].mean()), True, "trunk"))
    for name, a, b, r, color, side in LIMBS:
        far = (side == "left") != bool(near_left)
        c = tuple(FAR_SIDE_SHADE * v for v in color) if far else color
        prims.append(part(name, [a, b], r, c))
    markers = {}
    for m in range(N_MARKERS):
        surface_depth = float(D[m]) - _MARKER_SURFACE_M[m]
        markers[m] = Primitive(P[m:m + 1], float(lay.marker_radius[i, m]), tuple(map(float, MARKER_COLORS_BGR[m])),
                               surface_depth, False, f"marker:{MARKER_NAMES[m]}")
    return prims, markers
