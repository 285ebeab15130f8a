"""Anti-aliased rasteriser: filled primitives, signed distance, coverage, painter's order, marker visibility.

Pixel coordinates: ``x`` = column (right), ``y`` = row (down); the centre of the
top-left pixel is ``(0, 0)`` (the OpenCV convention). Every primitive has a
signed distance ``d`` (pixels, negative inside) evaluated at pixel centres
inside its bounding box; its coverage of the pixel is ``clip(0.5 - d, 0, 1)``.
For a disc of radius ``R`` the summed coverage is ``pi R^2 + pi / 12`` and its
centroid is exact by symmetry.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ._body import MARKER_OWNERS, SEE_THROUGH_PARTS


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
