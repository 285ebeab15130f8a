"""Marker video of a moving body: an anti-aliased numpy renderer with ground truth.

The body is drawn like a real recording of a person wearing the 12 coloured
markers of the marker protocol (:mod:`vision_motion.markers`): limbs are filled
capsules, the trunk a rounded quadrilateral, the head a disc, painted far to
near (painter's order by depth), so body parts on the far side are hidden at
times. Each marker is a saturated disc drawn on top of its own limb; only
*nearer* body parts (and nearer markers) can cover it. Everything else is grey
or skin-toned with low saturation, so only the markers carry strong colour. An
optional smooth background texture and Gaussian sensor noise make the clip
look like camera footage.

Two layers:

- :func:`render_motion` -- pure: 3-D joints ``(n, N_MARKERS, 3)`` in metres
  (any source: the synthetic walker, motion capture) -> lazy frames + truth
  (:class:`RenderTruth`: true marker centres in pixels, visibility).
- :func:`render_clip` -- simulates the walker (:mod:`vision_motion.walker`),
  renders it and writes ``clip.mp4``, ``clip.json`` (every parameter, the
  label, the software version) and ``clip.truth.npz``, atomically.

Conventions
-----------
Pixel coordinates: ``x`` = column (right), ``y`` = row (down); the centre of the
top-left pixel is ``(0, 0)`` (the OpenCV convention, so moments or centroids
computed on pixel indices are directly comparable with the truth).

Anti-aliasing: every primitive has a signed distance ``d`` (pixels, negative
inside) evaluated at pixel centres inside its bounding box; its coverage of
the pixel is ``clip(0.5 - d, 0, 1)``. For a disc of radius ``R`` the summed
coverage is ``pi R^2 + pi / 12`` (a bias of 0.26 px^2) and its centroid is
exact by symmetry.

Visibility: ``visible_fraction`` of a marker is the share of its disc (coverage
weighted, the part outside the frame counting as hidden) not covered by
anything drawn after it; ``visible = visible_fraction >= VISIBLE_THRESHOLD``.
Limbs and nearer markers hide markers; the trunk, neck and head never do
(:data:`SEE_THROUGH_PARTS`: seen from the side a real torso would hide the far
shoulder and elbow for the whole cycle). Seen exactly from the side at eye
level (azimuth 0, elevation 0) the far shoulder is still behind the near one
all the time, which :func:`write_clip` warns about; a camera about 10 degrees
above separates them.
"""
from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from ._io import atomic_path, load_npz, save_npz
from ._log import get_logger, progress as _progress
from ._validation import check_array, check_choice, check_number, check_output_path, fail
from .markers import MARKER_COLORS_BGR, MARKER_INDEX, MARKER_NAMES, N_MARKERS

log = get_logger(__name__)

# --------------------------------------------------------------------------- constants

VISIBLE_THRESHOLD: float = 0.95
"""A marker counts as visible when at least this fraction of its disc is seen."""

MARKER_RADIUS_PX: float = 4.0
"""Marker disc radius in pixels for a 480-pixel-high frame (scaled with the height;
in perspective also with the subject's distance, relative to the clip's median)."""

PROJECTIONS: tuple[str, ...] = ("parallel", "perspective")
"""Projection models of :func:`render_clip`."""

AZIMUTH_RANGE_DEG: tuple[float, float] = (-45.0, 45.0)
"""Supported camera azimuth (parallel projection), degrees."""

ELEVATION_RANGE_DEG: tuple[float, float] = (-30.0, 30.0)
"""Supported camera elevation, degrees (positive = camera above, looking down)."""

DIRECTION_RANGE_DEG: tuple[float, float] = (-60.0, 60.0)
"""Supported walking direction (perspective), degrees (0 = across the view, + = toward the camera)."""

FPS_RANGE: tuple[float, float] = (1.0, 240.0)
CYCLES_RANGE: tuple[float, float] = (0.25, 30.0)
SIZE_RANGE: tuple[int, int] = (32, 4096)
NOISE_MAX: float = 50.0
PARALLEL_FILL: float = 0.8
"""Parallel projection: the walker's bounding box over the clip fills this share of the frame."""
PERSPECTIVE_FILL: float = 0.6
"""Perspective projection: ``fill`` passed to :func:`vision_motion.camera.frame_camera`."""

# Body dimensions (metres). Radii of the drawn solids around the stick figure.
HEAD_RADIUS_M = 0.11
NECK_RADIUS_M = 0.05
TRUNK_RADIUS_M = 0.10
PELVIS_TO_SHOULDER_WIDTH = 0.85
LIMB_RADII_M: dict[str, float] = {"upper_arm": 0.045, "forearm": 0.038, "thigh": 0.075, "shank": 0.055}

# Low-saturation body colours (BGR, 0..255). Far-side limbs are drawn darker.
SKIN_BGR = (150.0, 165.0, 190.0)
SHIRT_BGR = (128.0, 118.0, 108.0)
TROUSERS_BGR = (88.0, 86.0, 84.0)
FAR_SIDE_SHADE = 0.78
BACKGROUND_BGR = (118.0, 122.0, 126.0)
PLAIN_BACKGROUND_BGR = (120.0, 120.0, 120.0)

_I = MARKER_INDEX
_SIDES = ("left", "right")
# Extra drawing points appended after the markers: trunk corners and neck.
_EXTRA = ("neck", "trunk_ls", "trunk_rs", "trunk_rh", "trunk_lh")
_X = {name: N_MARKERS + k for k, name in enumerate(_EXTRA)}
N_DRAW_POINTS = N_MARKERS + len(_EXTRA)


def _limb_specs() -> list[tuple[str, int, int, float, tuple[float, float, float], str]]:
    """(name, from point, to point, radius m, colour, side) of every limb capsule."""
    specs = []
    for side in _SIDES:
        s = side
        specs += [
            (f"{s}_upper_arm", _I[f"{s}_shoulder"], _I[f"{s}_elbow"], LIMB_RADII_M["upper_arm"], SHIRT_BGR, s),
            (f"{s}_forearm", _I[f"{s}_elbow"], _I[f"{s}_wrist"], LIMB_RADII_M["forearm"], SKIN_BGR, s),
            (f"{s}_thigh", _I["hip"], _I[f"{s}_knee"], LIMB_RADII_M["thigh"], TROUSERS_BGR, s),
            (f"{s}_shank", _I[f"{s}_knee"], _I[f"{s}_ankle"], LIMB_RADII_M["shank"], TROUSERS_BGR, s),
        ]
    return specs


def _owners() -> dict[int, tuple[str, ...]]:
    """Body parts each marker is attached to (they never hide it; it is drawn on them)."""
    own: dict[int, list[str]] = {_I["head"]: ["head", "neck"], _I["hip"]: ["trunk", "left_thigh", "right_thigh"]}
    for s in _SIDES:
        own[_I[f"{s}_shoulder"]] = [f"{s}_upper_arm"]
        own[_I[f"{s}_elbow"]] = [f"{s}_upper_arm", f"{s}_forearm"]
        own[_I[f"{s}_wrist"]] = [f"{s}_forearm"]
        own[_I[f"{s}_knee"]] = [f"{s}_thigh", f"{s}_shank"]
        own[_I[f"{s}_ankle"]] = [f"{s}_shank"]
    return {k: tuple(v) for k, v in own.items()}


LIMBS = _limb_specs()
MARKER_OWNERS = _owners()
SEE_THROUGH_PARTS: tuple[str, ...] = ("head", "neck", "trunk")
"""Body parts that never hide a marker (markers are drawn over them). Seen from the
side, a real torso hides the far shoulder and elbow for the whole cycle, which no
tracker could recover; limbs and nearer markers still hide markers, at times."""
PART_RADII_M: dict[str, float] = {"head": HEAD_RADIUS_M, "neck": NECK_RADIUS_M, "trunk": TRUNK_RADIUS_M,
                                  **{name: r for name, _, _, r, _, _ in LIMBS}}
# A marker sits on the side of its limb facing the camera: its depth is the joint's minus this radius.
_MARKER_SURFACE_M = tuple(max(PART_RADII_M[n] for n in MARKER_OWNERS[m]) for m in range(N_MARKERS))


# --------------------------------------------------------------------------- rasteriser

@dataclass(frozen=True, eq=False)
class Primitive:
    """One filled shape: a convex polygon (1 point = disc, 2 = capsule) grown by a radius.

    Attributes
    ----------
    points : ndarray, shape (k, 2)
        Core polygon vertices in pixels (x right, y down), ``k >= 1``.
    radius : float
        Pixels added around the core (the disc / capsule radius).
    color : tuple of float
        BGR colour, 0..255.
    depth : float
        Distance from the camera (larger = farther), used for painter's order.
    shaded : bool
        Darken toward the rim (a round limb) instead of a flat colour.
    name : str
        Body part (``"left_thigh"``, ``"marker:hip"`` ...).
    """

    points: np.ndarray
    radius: float
    color: tuple[float, float, float]
    depth: float
    shaded: bool = True
    name: str = ""

    def bbox(self, width: int, height: int, *, clip: bool = True) -> tuple[int, int, int, int]:
        """Pixel window ``(x0, x1, y0, y1)`` (half-open) containing every covered pixel."""
        pad = self.radius + 1.0
        x0 = math.floor(self.points[:, 0].min() - pad)
        x1 = math.ceil(self.points[:, 0].max() + pad) + 1
        y0 = math.floor(self.points[:, 1].min() - pad)
        y1 = math.ceil(self.points[:, 1].max() + pad) + 1
        if clip:
            x0, x1 = max(x0, 0), min(x1, width)
            y0, y1 = max(y0, 0), min(y1, height)
        return x0, x1, y0, y1


def _segment_distance(px: np.ndarray, py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of pixel centres (px row vector, py column vector) to segment a-b."""
    dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
    ax, ay = px - a[0], py - a[1]
    length2 = dx * dx + dy * dy
    if length2 < 1e-12:
        return np.hypot(ax, ay)
    t = np.clip((ax * dx + ay * dy) / length2, 0.0, 1.0)
    return np.hypot(ax - t * dx, ay - t * dy)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of a few 2-D points, counter-clockwise in (x right, y down) pixels.

    Parameters
    ----------
    points : ndarray, shape (k, 2)

    Returns
    -------
    ndarray, shape (m, 2)
        Hull vertices (``m = 1`` or ``2`` when the points are coincident or collinear).
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, float)})
    if len(pts) <= 2:
        return np.array(pts, float).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-9:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-9:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    return np.array(hull, float).reshape(-1, 2)


def signed_distance(prim: Primitive, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (pixels, negative inside) of pixel centres to a primitive.

    Parameters
    ----------
    prim : Primitive
    px : ndarray, shape (1, w)
        Pixel-centre x coordinates (columns).
    py : ndarray, shape (h, 1)
        Pixel-centre y coordinates (rows).

    Returns
    -------
    sdf : ndarray, shape (h, w)
        Signed distance to the grown shape.
    core : ndarray, shape (h, w)
        Signed distance to the core polygon (for shading).
    """
    pts = prim.points
    if len(pts) == 1:
        core = np.hypot(px - pts[0, 0], py - pts[0, 1])
    elif len(pts) == 2:
        core = _segment_distance(px, py, pts[0], pts[1])
    else:
        nxt = np.roll(pts, -1, axis=0)
        dist = None
        inside = None
        for a, b in zip(pts, nxt):
            d = _segment_distance(px, py, a, b)
            dist = d if dist is None else np.minimum(dist, d)
            # counter-clockwise in a y-down frame: interior on the side where cross >= 0
            c = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
            inside = (c >= 0) if inside is None else inside & (c >= 0)
        core = np.where(inside, -dist, dist)
    return core - prim.radius, core


def coverage(prim: Primitive, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Anti-aliased coverage in [0, 1] of pixels by a primitive, shape (h, w)."""
    sdf, _ = signed_distance(prim, px, py)
    return np.clip(0.5 - sdf, 0.0, 1.0)


def _grid(x0: int, x1: int, y0: int, y1: int) -> tuple[np.ndarray, np.ndarray]:
    return np.arange(x0, x1, dtype=np.float64)[None, :], np.arange(y0, y1, dtype=np.float64)[:, None]


def draw(image: np.ndarray, prim: Primitive) -> None:
    """Composite ``prim`` onto a float BGR image (h, w, 3) in place (over operator)."""
    h, w = image.shape[:2]
    x0, x1, y0, y1 = prim.bbox(w, h)
    if x0 >= x1 or y0 >= y1:
        return
    px, py = _grid(x0, x1, y0, y1)
    sdf, core = signed_distance(prim, px, py)
    cov = np.clip(0.5 - sdf, 0.0, 1.0)
    if not cov.any():
        return
    color = np.asarray(prim.color, np.float64)
    if prim.shaded and prim.radius > 0:
        rel = np.clip(np.maximum(core, 0.0) / prim.radius, 0.0, 1.0)
        shade = 0.8 + 0.2 * np.sqrt(1.0 - rel * rel)
        src = shade[..., None] * color
    else:
        src = color
    region = image[y0:y1, x0:x1]
    region += cov[..., None] * (src - region)


def draw_order(prims: Sequence[Primitive], marker_prims: Mapping[int, Primitive]) -> list[Primitive]:
    """Painter's order (far first) of body parts with every marker placed on its own limb.

    A marker comes after each body part it is attached to (:data:`MARKER_OWNERS`),
    after the :data:`SEE_THROUGH_PARTS` and after every part farther than the
    marker itself, so only nearer limbs that are not its own (and nearer
    markers) are drawn over it.
    """
    body = sorted(prims, key=lambda p: -p.depth)
    position = {p.name: k for k, p in enumerate(body)}
    depths = np.array([p.depth for p in body])
    slots: list[tuple[int, float, int, Primitive]] = []
    for m, mp in marker_prims.items():
        farther = int(np.sum(depths > mp.depth))
        after_own = 1 + max((position[n] for n in (*MARKER_OWNERS[m], *SEE_THROUGH_PARTS) if n in position), default=-1)
        slots.append((max(farther, after_own), -mp.depth, m, mp))
    slots.sort(key=lambda s: (s[0], s[1], s[2]))
    out: list[Primitive] = []
    k = 0
    for pos, _, _, mp in slots:
        out.extend(body[k:pos])
        k = max(k, pos)
        out.append(mp)
    out.extend(body[k:])
    return out


def marker_visibility(order: Sequence[Primitive], marker: Primitive, width: int, height: int) -> float:
    """Fraction of ``marker``'s disc inside the frame and not covered by what follows it in ``order``."""
    x0, x1, y0, y1 = marker.bbox(width, height, clip=False)
    px, py = _grid(x0, x1, y0, y1)
    disc = coverage(marker, px, py)
    total = float(disc.sum())
    if total <= 0:
        return 0.0
    inside = ((px >= 0) & (px < width)) & ((py >= 0) & (py < height))
    seen = disc * inside
    after = False
    for prim in order:
        if prim is marker:
            after = True
            continue
        if not after:
            continue
        bx0, bx1, by0, by1 = prim.bbox(width, height, clip=False)
        if bx1 <= x0 or bx0 >= x1 or by1 <= y0 or by0 >= y1:
            continue
        seen = seen * (1.0 - coverage(prim, px, py))
    return float(min(seen.sum() / total, 1.0))


# --------------------------------------------------------------------------- scene layout

def _extended_points(joints3d: np.ndarray) -> np.ndarray:
    """Append neck and trunk corners to the joints: (n, N_MARKERS, 3) -> (n, N_DRAW_POINTS, 3)."""
    ls, rs, hip = joints3d[:, _I["left_shoulder"]], joints3d[:, _I["right_shoulder"]], joints3d[:, _I["hip"]]
    neck = 0.5 * (ls + rs)
    across = ls - rs
    half = 0.5 * np.linalg.norm(across, axis=-1, keepdims=True)
    u = across / np.maximum(2 * half, 1e-9)
    sh_in = np.maximum(half - TRUNK_RADIUS_M, 0.2 * half)
    pel_in = np.maximum(PELVIS_TO_SHOULDER_WIDTH * half - TRUNK_RADIUS_M, 0.2 * half)
    extra = np.stack([neck, neck + u * sh_in, neck - u * sh_in, hip - u * pel_in, hip + u * pel_in], axis=1)
    return np.concatenate([joints3d, extra], axis=1)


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
    from . import camera as cam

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


# --------------------------------------------------------------------------- background and noise

def background_image(width: int, height: int, *, seed: int = 0, textured: bool = True) -> np.ndarray:
    """A smooth, low-saturation, deterministic background, float BGR (height, width, 3).

    The texture is a sum of a few long-wavelength plane waves (grey, with a
    faint colour tint), a floor band slightly darker than the wall.
    """
    if not textured:
        return np.broadcast_to(np.asarray(PLAIN_BACKGROUND_BGR), (height, width, 3)).astype(np.float64)
    rng = np.random.default_rng([int(seed), 7])
    x = np.arange(width, dtype=np.float64)[None, :] / height
    y = np.arange(height, dtype=np.float64)[:, None] / height
    grey = np.zeros((height, width))
    tint = np.zeros((height, width, 3))
    for _ in range(6):
        k = rng.uniform(1.5, 6.0) * 2 * np.pi
        a = rng.uniform(0, 2 * np.pi)
        wave = np.cos(k * (np.cos(a) * x + np.sin(a) * y) + rng.uniform(0, 2 * np.pi))
        grey += rng.uniform(3.0, 7.0) * wave
        tint += rng.uniform(-1.5, 1.5, size=3) * wave[..., None]
    floor = 1.0 / (1.0 + np.exp(-(y - 0.82) * 40.0))
    img = np.asarray(BACKGROUND_BGR)[None, None, :] + grey[..., None] + tint - 14.0 * floor[..., None]
    return np.clip(img, 0, 255)


_NOISE_LEVELS = 1 << 16
_NOISE_TABLE: list[np.ndarray] = []


def _normal_table() -> np.ndarray:
    """Standard normal quantiles at ``(k + 0.5) / 65536``: one uint16 draw -> one Gaussian sample.

    Four times faster than ``Generator.standard_normal`` for a 640x480x3 frame;
    the tails are cut at 4.3 sigma, far beyond what 8-bit noise can show.
    """
    if not _NOISE_TABLE:
        from statistics import NormalDist

        inv = NormalDist().inv_cdf
        _NOISE_TABLE.append(np.array([inv((k + 0.5) / _NOISE_LEVELS) for k in range(_NOISE_LEVELS)], np.float32))
    return _NOISE_TABLE[0]


def _add_noise(image: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Add Gaussian noise of ``sigma`` levels (in place, float32) and quantise to uint8 (round half up)."""
    if sigma > 0:
        noise = np.take(_normal_table(), rng.integers(0, _NOISE_LEVELS, size=image.shape, dtype=np.uint16))
        noise *= np.float32(sigma)
        image += noise
    np.clip(image, 0.0, 255.0, out=image)
    image += np.float32(0.5)
    return image.astype(np.uint8)


# --------------------------------------------------------------------------- the pure core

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


# --------------------------------------------------------------------------- clips of the synthetic walker

def _round(x: float) -> float:
    """Round a derived float to 10 significant digits so sidecars are stable across platforms."""
    return float(f"{float(x):.10g}")


def _stable(obj: Any) -> Any:
    """Recursively sort mapping keys and round floats (stable, byte-identical JSON)."""
    if is_dataclass(obj) and not isinstance(obj, type):
        obj = asdict(obj)
    if isinstance(obj, Mapping):
        return {str(k): _stable(obj[k]) for k in sorted(obj, key=str)}
    if isinstance(obj, (list, tuple)):
        return [_stable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _stable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _round(obj)
    return obj


def sidecar_text(sidecar: Mapping[str, Any]) -> str:
    """The exact text of a clip sidecar: sorted keys, 2-space indent, newline-terminated."""
    return json.dumps(_stable(sidecar), indent=2, sort_keys=True, allow_nan=False) + "\n"


def clip_paths(path: str | os.PathLike) -> dict[str, Path]:
    """The three files of a clip: ``{"video": x.mp4, "sidecar": x.json, "truth": x.truth.npz}``."""
    p = Path(os.fspath(path))
    stem = p.with_suffix("")
    return {"video": p, "sidecar": stem.with_name(stem.name + ".json"), "truth": stem.with_name(stem.name + ".truth.npz")}


def _param_name(names: Mapping[str, str] | None, key: str) -> str:
    return (names or {}).get(key, key)


def check_clip_params(style: Any, *, march_degree: Any = None, direction: Any = 0.0, azimuth: Any = 0.0,
                      elevation: Any = 0.0, projection: Any = "parallel", cycles: Any = 3.0, fps: Any = 30.0,
                      size: Any = (640, 480), noise: Any = 0.0, seed: Any = 0, background: Any = True,
                      walker_seed: Any = None, start_phase: Any = 0.0,
                      names: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Validate the parameters of :func:`render_clip` and return them normalised.

    ``names`` maps parameter names to the names shown in messages (the CLI
    passes its option names, e.g. ``{"march_degree": "--march-degree"}``).
    ``march_degree=None`` means 1.0 for ``"march"`` and 0.0 otherwise.

    Raises
    ------
    InputError
        Unknown style or projection, march degree outside [0, 1] or given for
        another style, angles outside the supported ranges (or an angle that
        the projection does not use), non-positive fps, size, cycles.
    """
    from .walker import STYLES

    n = lambda k: _param_name(names, k)  # noqa: E731
    style = check_choice(style, n("style"), STYLES)
    projection = check_choice(projection, n("projection"), PROJECTIONS)
    if march_degree is None:
        march_degree = 1.0 if style == "march" else 0.0
    elif style != "march":
        if march_degree != 0:
            raise fail(n("march_degree"), "no march degree for style " + repr(style), march_degree,
                       "The march degree applies to style 'march' only; drop it or use style 'march'.")
    march_degree = check_number(march_degree, n("march_degree"), low=0.0, high=1.0,
                                fix="0 is walking, 0.5 medium marching, 1 a goose-step.")
    direction = check_number(direction, n("direction"), low=DIRECTION_RANGE_DEG[0], high=DIRECTION_RANGE_DEG[1])
    azimuth = check_number(azimuth, n("azimuth"), low=AZIMUTH_RANGE_DEG[0], high=AZIMUTH_RANGE_DEG[1])
    elevation = check_number(elevation, n("elevation"), low=ELEVATION_RANGE_DEG[0], high=ELEVATION_RANGE_DEG[1])
    if projection == "parallel" and direction != 0:
        raise fail(n("direction"), "0 with the parallel projection (the walker walks on the spot)", direction,
                   f"Use {n('azimuth')} to turn a parallel view, or {n('projection')} perspective to walk along a direction.")
    if projection == "perspective" and azimuth != 0:
        raise fail(n("azimuth"), "0 with the perspective projection", azimuth,
                   f"Use {n('direction')} to turn the walk toward the camera.")
    cycles = check_number(cycles, n("cycles"), low=CYCLES_RANGE[0], high=CYCLES_RANGE[1])
    fps = check_number(fps, n("fps"), low=FPS_RANGE[0], high=FPS_RANGE[1], fix="Use a frame rate such as 25 or 30.")
    size = _check_even_size(_check_size(size, n("size")), n("size"))
    noise = check_number(noise, n("noise"), low=0.0, high=NOISE_MAX, fix="Give the noise sigma in 8-bit levels, e.g. 2.")
    seed = check_number(seed, n("seed"), low=0, integer=True, fix="Use a non-negative whole number.")
    if walker_seed is not None:
        walker_seed = check_number(walker_seed, n("walker_seed"), low=0, integer=True,
                                   fix="Use a non-negative whole number, or None for the canonical walker.")
    start_phase = check_number(start_phase, n("start_phase"), low=0.0, high=1.0, high_inclusive=False)
    if not isinstance(background, (bool, np.bool_)):
        raise fail(n("background"), "True or False", repr(background))
    return {"style": style, "march_degree": march_degree, "direction": direction, "azimuth": azimuth,
            "elevation": elevation, "projection": projection, "cycles": cycles, "fps": fps, "size": size,
            "noise": noise, "seed": seed, "background": bool(background), "walker_seed": walker_seed,
            "start_phase": start_phase}


def _check_even_size(size: tuple[int, int], param: str) -> tuple[int, int]:
    """MPEG-4 video needs an even width and height (the codec would crop a pixel silently)."""
    w, h = size
    if w % 2 or h % 2:
        raise fail(param, "an even width and height for mp4 video", f"{w}x{h}", f"Use e.g. {w + w % 2}x{h + h % 2}.")
    return size


def check_clip_path(path: Any, param: str = "output") -> Path:
    """Check a clip output path: an ``.mp4`` file name in an existing folder."""
    p = Path(os.fspath(path))
    if p.suffix.lower() != ".mp4":
        raise fail(param, "a video file name ending in .mp4", str(p), "Name the output e.g. clip.mp4.")
    return check_output_path(p, param)


@dataclass(frozen=True, eq=False)
class ClipPlan:
    """A validated, simulated clip of the synthetic walker, ready to render (no I/O yet).

    Attributes
    ----------
    params : dict
        The normalised parameters (:func:`check_clip_params`).
    motion : WalkerMotion or Motion3D
        The simulated walker (3-D joints in world metres, phase per frame), or
        motion capture (:func:`plan_bvh_clip`); ``motion.joints3d`` is what is
        rendered (turned to the heading for perspective clips).
    camera : PerspectiveCamera or None
        The perspective camera (``None`` for parallel projection).
    info : dict
        Extra sidecar entries (motion capture: the source file and how it was turned).
    """

    params: dict[str, Any]
    motion: Any
    camera: Any
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.motion.joints3d.shape[0])

    def projection(self) -> dict[str, Any]:
        """The image mapping (as recorded in the sidecar), computed without drawing."""
        p = self.params
        w, h = p["size"]
        return _layout(np.asarray(self.motion.joints3d), self.camera, p["azimuth"] if self.camera is None else 0.0,
                       p["elevation"] if self.camera is None else 0.0, w, h, None).projection

    def sidecar(self, video_name: str) -> dict[str, Any]:
        """The JSON sidecar of this clip written as ``video_name`` (stable, sorted, rounded)."""
        p = self.params
        files = {k: v.name for k, v in clip_paths(video_name).items()}
        mo = self.motion
        if p.get("source") == "bvh":
            return _stable(self._motion_sidecar(files))
        doc = {
            "format": "vision_motion.clip",
            "software": "vision_motion",
            "version": __version__,
            "label": p["style"],
            "style": p["style"],
            "march_degree": p["march_degree"],
            "direction_deg": p["direction"],
            "azimuth_deg": p["azimuth"],
            "elevation_deg": p["elevation"],
            "projection": p["projection"],
            "cycles": p["cycles"],
            "fps": p["fps"],
            "width": p["size"][0],
            "height": p["size"][1],
            "n_frames": self.n_frames,
            "noise_sigma": p["noise"],
            "background": p["background"],
            "seed": p["seed"],
            "walker_seed": p["walker_seed"],
            "start_phase": p["start_phase"],
            "period_frames": float(mo.period_frames),
            "walker_params": mo.params,
            "image_mapping": self.projection(),
            "marker_names": list(MARKER_NAMES),
            "marker_colors_bgr": [list(c) for c in MARKER_COLORS_BGR],
            "marker_radius_px_at_480": MARKER_RADIUS_PX,
            "visible_threshold": VISIBLE_THRESHOLD,
            "files": files,
        }
        return _stable(doc)

    def _motion_sidecar(self, files: dict[str, str]) -> dict[str, Any]:
        p = self.params
        return {
            "format": "vision_motion.clip", "software": "vision_motion", "version": __version__,
            "label": p["style"], "style": p["style"], "source": self.info,
            "direction_deg": p["direction"], "azimuth_deg": 0.0, "elevation_deg": p["elevation"],
            "projection": p["projection"], "fps": p["fps"], "width": p["size"][0], "height": p["size"][1],
            "n_frames": self.n_frames, "noise_sigma": p["noise"], "background": p["background"], "seed": p["seed"],
            "image_mapping": self.projection(), "marker_names": list(MARKER_NAMES),
            "marker_colors_bgr": [list(c) for c in MARKER_COLORS_BGR], "marker_radius_px_at_480": MARKER_RADIUS_PX,
            "visible_threshold": VISIBLE_THRESHOLD, "files": files,
        }

    def render(self, *, progress: bool = False) -> tuple[Iterator[np.ndarray], RenderTruth]:
        """Render the frames (lazily) and the truth (:func:`render_motion`)."""
        p = self.params
        persp = self.camera is not None
        return render_motion(self.motion.joints3d, p["fps"], camera=self.camera,
                             azimuth=0.0 if persp else p["azimuth"], elevation=0.0 if persp else p["elevation"],
                             size=p["size"], noise=p["noise"], background=p["background"], seed=p["seed"],
                             progress=progress)


def plan_clip(style: Any, *, march_degree: Any = None, direction: Any = 0.0, azimuth: Any = 0.0, elevation: Any = 0.0,
              projection: Any = "parallel", cycles: Any = 3.0, fps: Any = 30.0, size: Any = (640, 480),
              noise: Any = 0.0, seed: Any = 0, background: Any = True, walker_seed: Any = None,
              start_phase: Any = 0.0, names: Mapping[str, str] | None = None) -> ClipPlan:
    """Validate the parameters and simulate the walker of a clip (pure, no drawing, no I/O).

    Parallel projection: the walker walks on the spot (``translate=False``) and
    is seen at ``azimuth`` / ``elevation``. Perspective: it walks along heading
    ``direction`` (:func:`vision_motion.camera.heading_rotation`) and the camera
    comes from :func:`vision_motion.camera.frame_camera` at ``elevation``.
    Parameters as in :func:`render_clip`.
    """
    p = check_clip_params(style, march_degree=march_degree, direction=direction, azimuth=azimuth, elevation=elevation,
                          projection=projection, cycles=cycles, fps=fps, size=size, noise=noise, seed=seed,
                          background=background, walker_seed=walker_seed, start_phase=start_phase, names=names)
    from . import camera as cam
    from .walker import simulate_walker

    persp = p["projection"] == "perspective"
    motion = simulate_walker(p["style"], cycles=p["cycles"], fps=p["fps"], march_degree=p["march_degree"],
                             start_phase=p["start_phase"], translate=persp, random_state=p["walker_seed"])
    camera = None
    if persp:
        rot = np.asarray(cam.heading_rotation(p["direction"]), float)
        joints = np.asarray(motion.joints3d, float) @ rot.T
        motion = _replace_joints(motion, joints)
        w, h = p["size"]
        camera = cam.frame_camera(joints, w, h, elevation=p["elevation"], fill=PERSPECTIVE_FILL)
    return ClipPlan(params=p, motion=motion, camera=camera)


def _replace_joints(motion: Any, joints: np.ndarray) -> Any:
    import dataclasses

    return dataclasses.replace(motion, joints3d=joints)


def _path_centre(joints3d: np.ndarray) -> np.ndarray:
    flat = joints3d.reshape(-1, 3)
    return 0.5 * (flat.min(0) + flat.max(0))


def plan_motion_clip(motion: Any, *, label: str | None = None, direction: Any = None, elevation: Any = 0.0,
                     size: Any = (640, 480), noise: Any = 0.0, seed: Any = 0, background: Any = True,
                     info: Mapping[str, Any] | None = None, names: Mapping[str, str] | None = None) -> ClipPlan:
    """Plan a perspective clip of recorded 3-D motion (e.g. motion capture), translating as recorded.

    Parameters
    ----------
    motion : Motion3D or object with ``joints3d (n, N_MARKERS, 3)`` metres (y up) and ``fps``
    label : str, optional
        Locomotion style written as the clip's label (one of the walker styles), if known.
    direction : float, optional
        ``None`` keeps the recorded heading (camera on the +z side of the
        recorded world). A value turns the whole clip about the vertical axis
        so that its mean travel direction heads toward the camera by
        ``direction`` degrees (0 = across the view); turns within the clip are kept.
    elevation, size, noise, seed, background
        As in :func:`render_clip`.
    info : dict, optional
        Provenance written to the sidecar's ``source`` entry.
    """
    from . import camera as cam
    from .walker import STYLES

    n = lambda k: _param_name(names, k)  # noqa: E731
    joints = check_array(getattr(motion, "joints3d", None), "joints3d", (None, N_MARKERS, 3))
    if joints.shape[0] < 2:
        raise fail("joints3d", "at least 2 frames", f"{joints.shape[0]} frames")
    fps = check_number(getattr(motion, "fps", None), "fps", low=0, low_inclusive=False)
    if label is not None:
        label = check_choice(label, n("style"), STYLES)
    if direction is not None:
        direction = check_number(direction, n("direction"), low=DIRECTION_RANGE_DEG[0], high=DIRECTION_RANGE_DEG[1])
    elevation = check_number(elevation, n("elevation"), low=ELEVATION_RANGE_DEG[0], high=ELEVATION_RANGE_DEG[1])
    size = _check_even_size(_check_size(size, n("size")), n("size"))
    noise = check_number(noise, n("noise"), low=0.0, high=NOISE_MAX, fix="Give the noise sigma in 8-bit levels, e.g. 2.")
    seed = check_number(seed, n("seed"), low=0, integer=True, fix="Use a non-negative whole number.")
    if not isinstance(background, (bool, np.bool_)):
        raise fail(n("background"), "True or False", repr(background))
    meta = dict(info or {})
    if direction is not None:
        hip = joints[:, _I["hip"]]
        travel = hip[-1] - hip[0]
        if math.hypot(travel[0], travel[2]) < 0.2:
            raise fail(n("direction"), "a clip that travels (at least 0.2 m) to turn it to a direction",
                       f"{math.hypot(travel[0], travel[2]):.2f} m of travel", "Leave the direction out to keep the recorded view.")
        # world yaw of the travel and of the wanted heading (heading_rotation(d) @ +x), about +y
        have = math.atan2(-travel[2], travel[0])
        want_vec = np.asarray(cam.heading_rotation(direction), float) @ np.array([1.0, 0.0, 0.0])
        want = math.atan2(-want_vec[2], want_vec[0])
        turn = want - have
        c, s_ = math.cos(turn), math.sin(turn)
        rot = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
        centre = _path_centre(joints)
        joints = (joints - centre) @ rot.T + centre
        meta.update(recorded_travel_yaw_deg=math.degrees(have), turned_by_deg=math.degrees(turn))
    import dataclasses

    moved = dataclasses.replace(motion, joints3d=joints) if dataclasses.is_dataclass(motion) else _Motion(joints, fps)
    w, h = size
    camera = cam.frame_camera(joints, w, h, elevation=elevation, fill=PERSPECTIVE_FILL)
    params = {"source": "bvh", "style": label, "direction": direction, "azimuth": 0.0, "elevation": elevation,
              "projection": "perspective", "fps": fps, "size": size, "noise": noise, "seed": seed,
              "background": bool(background)}
    return ClipPlan(params=params, motion=moved, camera=camera, info=meta)


@dataclass(frozen=True, eq=False)
class _Motion:
    joints3d: np.ndarray
    fps: float


def plan_bvh_clip(bvh_path: str | os.PathLike, *, label: str | None = None, direction: Any = None,
                  elevation: Any = 0.0, size: Any = (640, 480), noise: Any = 0.0, seed: Any = 0,
                  background: Any = True, names: Mapping[str, str] | None = None, **read_kwargs: Any) -> ClipPlan:
    """Read a BVH file (:func:`vision_motion.bvh.read_bvh`) and plan its perspective clip (:func:`plan_motion_clip`)."""
    from .bvh import read_bvh

    motion = read_bvh(bvh_path, **read_kwargs)
    info = {"kind": "bvh", "file": Path(os.fspath(bvh_path)).name, "skeleton": motion.skeleton,
            "credit": motion.meta.get("credit", ""), "n_frames_in_file": motion.n_frames,
            "head_offset_m": float(read_kwargs.get("head_offset_m", 0.0))}
    return plan_motion_clip(motion, label=label, direction=direction, elevation=elevation, size=size, noise=noise,
                            seed=seed, background=background, info=info, names=names)


def truth_arrays(plan: ClipPlan, truth: RenderTruth) -> dict[str, np.ndarray]:
    """The arrays stored in ``clip.truth.npz`` (``phase`` only for the synthetic walker)."""
    mo = plan.motion
    return {
        "points2d": truth.points2d,
        "visible": truth.visible,
        "visible_fraction": truth.visible_fraction,
        "depth": truth.depth,
        "marker_radius_px": truth.marker_radius_px,
        "joints3d": np.asarray(mo.joints3d, float),
        **({"phase": np.asarray(mo.phase, float)} if getattr(mo, "phase", None) is not None else {}),
        "fps": np.float64(truth.fps),
        "frame_size": np.asarray(truth.frame_size, np.int64),
        "marker_names": np.asarray(MARKER_NAMES),
    }


TRACKABLE_FRACTION: float = 0.5
"""A marker seen in fewer frames than this share cannot be tracked reliably (a warning is logged)."""


def _warn_hidden(truth: RenderTruth) -> None:
    seen = truth.visible.mean(axis=0)
    low = [f"{MARKER_NAMES[m]} ({100 * seen[m]:.0f} %)" for m in range(N_MARKERS) if seen[m] < TRACKABLE_FRACTION]
    if low:
        log.warning("markers visible in fewer than %d %% of the frames: %s; a tracker cannot follow them. Seen exactly "
                    "from the side at eye level the far shoulder stays behind the near one: raise the camera "
                    "(elevation 10) or turn it (azimuth 15).", int(100 * TRACKABLE_FRACTION), ", ".join(low))


def write_clip(path: str | os.PathLike, plan: ClipPlan, *, progress: bool = False) -> dict[str, Any]:
    """Render ``plan`` and write the video, truth and sidecar; return the sidecar.

    The three files appear only when all are complete: each is written
    atomically and the ones already written are removed if a later one fails.
    """
    paths = clip_paths(check_clip_path(path))
    sidecar = plan.sidecar(paths["video"].name)
    frames, truth = plan.render(progress=progress)
    _warn_hidden(truth)
    from .tracking.video import write_video

    done: list[Path] = []
    try:
        write_video(paths["video"], frames, plan.params["fps"])
        done.append(paths["video"])
        save_npz(paths["truth"], truth_arrays(plan, truth))
        done.append(paths["truth"])
        with atomic_path(paths["sidecar"]) as tmp:
            tmp.write_text(sidecar_text(sidecar), encoding="utf-8")
        done.append(paths["sidecar"])
    except BaseException:
        for p in done:
            p.unlink(missing_ok=True)
        raise
    log.info("wrote %s (%d frames), %s, %s", paths["video"], plan.n_frames, paths["truth"].name, paths["sidecar"].name)
    return sidecar


def render_clip(path: str | os.PathLike, style: str, *, march_degree: float | None = None, direction: float = 0.0,
                azimuth: float = 0.0, elevation: float = 0.0, projection: str = "parallel", cycles: float = 3.0,
                fps: float = 30.0, size: tuple[int, int] = (640, 480), noise: float = 0.0, seed: int = 0,
                background: bool = True, walker_seed: int | None = None, start_phase: float = 0.0,
                progress: bool = False) -> dict[str, Any]:
    """Simulate the walker, render it and write ``clip.mp4``, ``clip.json`` and ``clip.truth.npz``.

    Parameters
    ----------
    path : path-like
        Output video, ending in ``.mp4``, in an existing folder. The sidecar
        and truth file are written beside it (:func:`clip_paths`).
    style : {"walk", "run", "limp", "march"}
    march_degree : float in [0, 1], optional
        Style ``"march"`` only (default 1.0, a goose-step; 0 is walking).
    direction : float
        Heading in degrees, perspective only (0 = across the view, + = toward
        the camera), within :data:`DIRECTION_RANGE_DEG`.
    azimuth : float
        Camera turned to see the walker partly from the front (degrees),
        parallel only, within :data:`AZIMUTH_RANGE_DEG`.
    elevation : float
        Camera above (+) or below (-), degrees, within :data:`ELEVATION_RANGE_DEG`.
    projection : {"parallel", "perspective"}
        ``"parallel"``: the paper's simulated data, walking on the spot at a
        fixed image scale. ``"perspective"``: walking along ``direction``, so
        the image size changes over time.
    cycles : float
        Gait cycles in the clip.
    fps : float
        Frames per second.
    size : (int, int)
        Frame ``(width, height)`` in pixels.
    noise : float
        Gaussian sensor noise sigma in 8-bit levels.
    seed : int
        Seeds the background texture and the noise.
    background : bool
        Textured background (else plain grey).
    walker_seed : int, optional
        A seeded member of the walker population (body proportions, cadence,
        stride); ``None`` = the canonical walker.
    start_phase : float in [0, 1)
        Gait phase of the first frame.
    progress : bool
        Show a progress bar.

    Returns
    -------
    dict
        The sidecar as written to ``clip.json``.

    Raises
    ------
    InputError
        Bad parameters or output path (nothing is written).
    """
    check_clip_path(path)
    plan = plan_clip(style, march_degree=march_degree, direction=direction, azimuth=azimuth, elevation=elevation,
                     projection=projection, cycles=cycles, fps=fps, size=size, noise=noise, seed=seed,
                     background=background, walker_seed=walker_seed, start_phase=start_phase)
    return write_clip(path, plan, progress=progress)


TRUTH_KEYS: tuple[str, ...] = ("points2d", "visible", "visible_fraction", "depth", "marker_radius_px", "joints3d",
                               "fps", "frame_size")
"""Arrays every ``clip.truth.npz`` has (walker clips also have ``phase``)."""


def load_clip_truth(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a ``clip.truth.npz`` (or the truth of ``clip.mp4``) with its arrays checked."""
    p = Path(os.fspath(path))
    if p.suffix.lower() == ".mp4":
        p = clip_paths(p)["truth"]
    return load_npz(p, "truth", required=TRUTH_KEYS)


def parse_size(text: str, param: str = "--size") -> tuple[int, int]:
    """Parse ``"WIDTHxHEIGHT"`` (e.g. ``"640x480"``) into a checked ``(width, height)``."""
    m = re.fullmatch(r"\s*(-?\d+)\s*[xX]\s*(-?\d+)\s*", str(text))
    if not m:
        raise fail(param, "WIDTHxHEIGHT in pixels, e.g. 640x480", repr(text))
    return _check_size((int(m.group(1)), int(m.group(2))), param)
