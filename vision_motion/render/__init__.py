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
- :func:`render_clip` -- simulates the walker (:mod:`vision_motion.walker`)
  for a :class:`ClipParams`, renders it and writes ``clip.mp4``, ``clip.json``
  (every parameter, the label, the software version) and ``clip.truth.npz``,
  atomically; :func:`plan_motion_clip` does the same for recorded motion
  (:func:`plan_motion_file_clip`: for a motion file of any format).

Conventions
-----------
Pixel coordinates: ``x`` = column (right), ``y`` = row (down); the centre of the
top-left pixel is ``(0, 0)`` (the OpenCV convention, so moments or centroids
computed on pixel indices are directly comparable with the truth).

Anti-aliasing: every primitive has a signed distance ``d`` (pixels, negative
inside) evaluated at pixel centres inside its bounding box; its coverage of
the pixel is ``clip(0.5 - d, 0, 1)``.

Visibility: ``visible_fraction`` of a marker is the share of its disc (coverage
weighted, the part outside the frame counting as hidden) not covered by
anything drawn after it; ``visible = visible_fraction >= VISIBLE_THRESHOLD``.
Limbs and nearer markers hide markers; the trunk, neck and head never do
(:data:`SEE_THROUGH_PARTS`: seen from the side a real torso would hide the far
shoulder and elbow for the whole cycle). Seen exactly from the side at eye
level (azimuth 0, elevation 0) the far shoulder is still behind the near one
all the time, which :func:`write_clip` warns about; a camera about 10 degrees
above separates them.

Modules: ``_raster`` (primitives, coverage, painter's order, visibility),
``_body`` (the body's solids and colours), ``_scene`` (pixel mapping),
``_sensor`` (background, noise), ``_motion`` (:func:`render_motion`),
``_clip`` (parameters, plans, sidecars, files), ``_clip_set`` (the committed
clip set ``synthetic_videos/``).
"""
from __future__ import annotations

from ._body import (BACKGROUND_BGR, FAR_SIDE_SHADE, HEAD_RADIUS_M, LIMB_RADII_M, LIMBS, MARKER_OWNERS,
                    N_DRAW_POINTS, NECK_RADIUS_M, PART_RADII_M, PELVIS_TO_SHOULDER_WIDTH, PLAIN_BACKGROUND_BGR,
                    SEE_THROUGH_PARTS, SHIRT_BGR, SKIN_BGR, TROUSERS_BGR, TRUNK_RADIUS_M)
from ._clip import (CYCLES_RANGE, DIRECTION_RANGE_DEG, FPS_RANGE, PERSPECTIVE_FILL, PROJECTIONS, TRACKABLE_FRACTION,
                    TRUTH_KEYS, WALKER_ONLY, ClipParams, ClipPlan, check_clip_params, check_clip_path, check_video_size, clip_paths,
                    load_clip_truth, parse_size, plan_bvh_clip, plan_clip, plan_motion_clip, plan_motion_file_clip,
                    render_clip, sidecar_text, truth_arrays, write_clip)
from ._clip_set import (CLIP_SET_COLUMNS, CLIP_SET_MANIFEST, check_clip_set, clip_set_labels, clip_set_specs,
                        plan_clip_spec, write_clip_set)
from ._motion import (AZIMUTH_RANGE_DEG, ELEVATION_RANGE_DEG, NOISE_MAX, SIZE_RANGE, VISIBLE_THRESHOLD, RenderTruth,
                      render_motion)
from ._raster import Primitive, convex_hull, coverage, draw, draw_order, marker_visibility, signed_distance
from ._scene import MARKER_RADIUS_PX, PARALLEL_FILL, parallel_to_pixels
from ._sensor import background_image

__all__ = [
    # rendering motion
    "render_motion", "RenderTruth", "VISIBLE_THRESHOLD", "MARKER_RADIUS_PX", "parallel_to_pixels", "background_image",
    "AZIMUTH_RANGE_DEG", "ELEVATION_RANGE_DEG", "SIZE_RANGE", "NOISE_MAX", "PARALLEL_FILL",
    # clips
    "ClipParams", "ClipPlan", "check_clip_params", "check_clip_path", "check_video_size", "plan_clip", "plan_motion_clip", "plan_bvh_clip",
    "plan_motion_file_clip",
    "write_clip", "render_clip", "load_clip_truth", "truth_arrays", "sidecar_text", "clip_paths", "parse_size",
    "PROJECTIONS", "DIRECTION_RANGE_DEG", "FPS_RANGE", "CYCLES_RANGE", "PERSPECTIVE_FILL", "TRACKABLE_FRACTION",
    "TRUTH_KEYS", "WALKER_ONLY",
    # the committed clip set
    "clip_set_specs", "plan_clip_spec", "clip_set_labels", "write_clip_set", "check_clip_set", "CLIP_SET_MANIFEST",
    "CLIP_SET_COLUMNS",
    # rasteriser
    "Primitive", "signed_distance", "coverage", "convex_hull", "draw", "draw_order", "marker_visibility",
    # body appearance
    "LIMBS", "MARKER_OWNERS", "SEE_THROUGH_PARTS", "PART_RADII_M", "N_DRAW_POINTS", "HEAD_RADIUS_M", "NECK_RADIUS_M",
    "TRUNK_RADIUS_M", "PELVIS_TO_SHOULDER_WIDTH", "LIMB_RADII_M", "SKIN_BGR", "SHIRT_BGR", "TROUSERS_BGR",
    "FAR_SIDE_SHADE", "BACKGROUND_BGR", "PLAIN_BACKGROUND_BGR",
]
