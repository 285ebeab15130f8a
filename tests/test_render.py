"""Tests of the marker-video renderer (vision_motion.render), its CLI, the clip set and the demo stage 1."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from conftest import ROOT, SYNTHETIC_VIDEOS
from vision_motion import camera, cli, render
from vision_motion.errors import InputError
from vision_motion.markers import MARKER_COLORS_BGR, MARKER_HUES_DEG, MARKER_INDEX, MARKER_NAMES, N_MARKERS
from vision_motion.render import Primitive

I = MARKER_INDEX


# --------------------------------------------------------------------------- helpers

def _supersampled(prim: Primitive, x0: int, x1: int, y0: int, y1: int, k: int = 24) -> np.ndarray:
    """Exact-ish pixel coverage by k x k point samples per pixel (brute force)."""
    off = (np.arange(k) + 0.5) / k - 0.5
    px = (np.arange(x0, x1)[:, None] + off[None, :]).ravel()[None, :]
    py = (np.arange(y0, y1)[:, None] + off[None, :]).ravel()[:, None]
    inside = render.signed_distance(prim, px, py)[0] <= 0
    return inside.reshape(y1 - y0, k, x1 - x0, k).mean(axis=(1, 3))


def _grid(x0, x1, y0, y1):
    return np.arange(x0, x1, dtype=float)[None, :], np.arange(y0, y1, dtype=float)[:, None]


def _hsv(frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (deg), saturation, value of a BGR uint8 image, in numpy (independent of OpenCV)."""
    f = frame.astype(float) / 255.0
    b, g, r = f[..., 0], f[..., 1], f[..., 2]
    mx, mn = f.max(-1), f.min(-1)
    c = mx - mn
    safe = np.where(c > 0, c, 1.0)
    h = np.where(mx == r, ((g - b) / safe) % 6, np.where(mx == g, (b - r) / safe + 2, (r - g) / safe + 4)) * 60.0
    s = np.where(mx > 0, c / np.where(mx > 0, mx, 1.0), 0.0)
    return np.where(c > 0, h, 0.0), s, mx


def _hue_centroid(frame: np.ndarray, centre: np.ndarray, hue: float, radius: float) -> np.ndarray:
    """Intensity-weighted centroid of the marker's colour in a window around ``centre``."""
    half = int(math.ceil(2.5 * radius))
    cx, cy = int(round(centre[0])), int(round(centre[1]))
    win = frame[cy - half: cy + half + 1, cx - half: cx + half + 1]
    h, s, v = _hsv(win)
    dh = np.abs((h - hue + 180.0) % 360.0 - 180.0)
    w = np.clip(s - 0.35, 0, None) * v * (dh < 20.0)
    ys, xs = np.mgrid[cy - half: cy + half + 1, cx - half: cx + half + 1]
    return np.array([(w * xs).sum() / w.sum(), (w * ys).sum() / w.sum()])


# --------------------------------------------------------------------------- rasteriser

@pytest.mark.parametrize("radius", [2.0, 4.0, 7.25])
def test_disc_coverage_area_and_centroid(radius):
    rng = np.random.default_rng(int(radius * 100))
    px, py = _grid(0, 32, 0, 32)
    excess = []
    for centre in 16.0 + rng.uniform(-0.5, 0.5, size=(40, 2)):
        prim = Primitive(centre[None, :], radius, (0, 0, 255), 0.0, False, "disc")
        cov = render.coverage(prim, px, py)
        excess.append(cov.sum() - math.pi * radius**2)
        centroid = np.array([(cov * px).sum(), (cov * py).sum()]) / cov.sum()
        np.testing.assert_allclose(centroid, centre, atol=0.03)
    # the linear ramp's analytic area is pi R^2 + pi / 12 (documented bias); lattice error on top
    assert np.mean(excess) == pytest.approx(math.pi / 12, abs=0.05)
    assert np.max(np.abs(excess)) < 0.7
    exact = _supersampled(prim, 0, 32, 0, 32)
    assert exact.sum() == pytest.approx(math.pi * radius**2, rel=0.01)
    assert np.abs(cov - exact).max() < 0.1


@pytest.mark.parametrize("pts, r, area", [
    ([[5.0, 6.0], [25.0, 13.0]], 3.0, 2 * 3.0 * math.hypot(20, 7) + math.pi * 9),             # capsule
    ([[6.0, 6.0], [22.0, 6.0], [22.0, 18.0], [6.0, 18.0]], 2.5, 16 * 12 + 2 * 2.5 * 28 + math.pi * 2.5**2),  # rounded rect
])
def test_capsule_and_polygon_area(pts, r, area):
    hull = render.convex_hull(np.array(pts))
    prim = Primitive(hull, r, (90, 90, 90), 0.0, True, "shape")
    px, py = _grid(0, 32, 0, 32)
    cov = render.coverage(prim, px, py)
    assert cov.sum() == pytest.approx(area, rel=0.01)
    assert np.abs(cov - _supersampled(prim, 0, 32, 0, 32)).max() < 0.1


def test_convex_hull_drops_inner_points_and_is_ccw_in_image():
    pts = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [5, 5], [2, 3]], float)
    hull = render.convex_hull(pts)
    assert len(hull) == 4 and {tuple(p) for p in hull} == {(0, 0), (10, 0), (10, 10), (0, 10)}
    # the interior test of signed_distance relies on this orientation
    prim = Primitive(hull, 0.0, (0, 0, 0), 0.0)
    assert render.signed_distance(prim, np.array([[5.0]]), np.array([[5.0]]))[0][0, 0] == pytest.approx(-5.0)
    assert render.convex_hull(np.array([[1, 1], [2, 2], [3, 3]], float)).shape == (2, 2)


def test_draw_is_bounded_to_the_bbox_and_blends():
    img = np.full((40, 50, 3), 100.0)
    prim = Primitive(np.array([[20.0, 15.0]]), 5.0, (0.0, 0.0, 200.0), 0.0, False, "m")
    render.draw(img, prim)
    px, py = _grid(0, 50, 0, 40)
    cov = render.coverage(prim, px, py)
    expected = 100.0 + cov[..., None] * (np.array([0.0, 0.0, 200.0]) - 100.0)
    np.testing.assert_allclose(img, expected, atol=1e-9)


# --------------------------------------------------------------------------- depth order and visibility

def _limb(name, a, b, r, depth):
    return Primitive(np.array([a, b], float), r, (90.0, 90.0, 90.0), depth, True, name)


def _marker(m, xy, depth, r=4.0):
    return Primitive(np.array([xy], float), r, tuple(map(float, MARKER_COLORS_BGR[m])), depth, False, f"marker:{MARKER_NAMES[m]}")


@pytest.mark.parametrize("limb_depth, hidden", [(-1.0, True), (1.0, False)])
def test_near_limb_hides_far_marker(limb_depth, hidden):
    knee = I["left_knee"]
    own = [_limb("left_thigh", (30, 10), (30, 30), 6, 0.0), _limb("left_shank", (30, 30), (30, 50), 5, 0.0)]
    crossing = _limb("right_forearm", (10, 30), (50, 30), 5, limb_depth)   # passes over the knee marker
    markers = {knee: _marker(knee, (30, 30), -0.05)}
    order = render.draw_order(own + [crossing], markers)
    assert (order.index(crossing) > order.index(markers[knee])) == hidden
    frac = render.marker_visibility(order, markers[knee], 64, 64)
    assert frac == (pytest.approx(0.0) if hidden else pytest.approx(1.0))
    img = np.full((64, 64, 3), 120.0)
    for p in order:
        render.draw(img, p)
    centre = img[30, 30]
    assert bool(np.ptp(centre) < 1.0) is hidden         # grey limb on top, or the saturated marker
    # the marker's own limb is never drawn over it, however near
    own_near = [_limb("left_thigh", (30, 10), (30, 30), 6, -5.0), own[1]]
    order = render.draw_order(own_near, markers)
    assert order.index(markers[knee]) > order.index(own_near[0])
    assert render.marker_visibility(order, markers[knee], 64, 64) == pytest.approx(1.0)


def test_partial_cover_and_frame_border_fraction():
    m = I["left_wrist"]
    marker = _marker(m, (20.0, 20.0), 0.0, r=4.0)
    # a half-plane-like box covering x >= 20 exactly halves the disc
    box = Primitive(np.array([[20.0, 0.0], [40.0, 0.0], [40.0, 40.0], [20.0, 40.0]]), 0.0, (90, 90, 90), -1.0, True, "right_thigh")
    order = render.draw_order([box], {m: marker})
    assert render.marker_visibility(order, marker, 64, 64) == pytest.approx(0.5, abs=0.01)
    # half outside the frame (whose edge is at x = -0.5: pixel centres are integers)
    edge = _marker(m, (-0.5, 20.0), 0.0, r=4.0)
    assert render.marker_visibility([edge], edge, 64, 64) == pytest.approx(0.5, abs=0.02)


def _standing_body(n=1):
    """A made-up upright figure (metres) with the right (near, +z) forearm held across the left knee."""
    J = np.zeros((n, N_MARKERS, 3))
    J[:, I["head"]] = (0.0, 1.6, 0.0)
    J[:, I["hip"]] = (0.0, 0.95, 0.0)
    for side, z in (("left", -0.18), ("right", 0.18)):
        J[:, I[f"{side}_shoulder"]] = (0.0, 1.4, z)
        J[:, I[f"{side}_elbow"]] = (0.05, 1.12, z)
        J[:, I[f"{side}_wrist"]] = (0.1, 0.86, z)
        J[:, I[f"{side}_knee"]] = (0.25 if side == "left" else -0.05, 0.52, z / 2)
        J[:, I[f"{side}_ankle"]] = (0.3 if side == "left" else -0.1, 0.1, z / 2)
    return J


@pytest.mark.parametrize("arm_z, hidden", [(0.35, True), (-0.5, False)])
def test_render_motion_visibility_matches_pixels(arm_z, hidden):
    J = _standing_body()
    knee = J[0, I["left_knee"]]
    # right forearm from beside the knee to across it, nearer (+z) or farther than the knee
    J[0, I["right_elbow"]] = knee + (-0.2, 0.0, 0.0)
    J[0, I["right_elbow"], 2] = arm_z
    J[0, I["right_wrist"]] = knee + (0.2, 0.0, 0.0)
    J[0, I["right_wrist"], 2] = arm_z
    frames, truth = render.render_motion(J, 25.0, size=(160, 120), background=False)
    frame = next(frames)
    m = I["left_knee"]
    assert bool(truth.visible[0, m]) is (not hidden)
    x, y = np.rint(truth.points2d[0, m]).astype(int)
    _, s, _ = _hsv(frame[y:y + 1, x:x + 1])
    assert bool(s[0, 0] > 0.8) is (not hidden)


# --------------------------------------------------------------------------- render_motion and the walker

def test_parallel_truth_is_parallel_projection_under_the_image_mapping():
    plan = render.plan_clip("run", azimuth=20.0, elevation=-15.0, cycles=1.0, size=(320, 240))
    frames, truth = plan.render()
    xy = camera.parallel_project(plan.motion.joints3d, azimuth=20.0, elevation=-15.0)
    p = truth.projection
    s, (x0, y0), (u0, v0) = p["scale_px_per_m"], p["origin_m"], p["origin_px"]
    expected = np.stack([u0 + s * (xy[..., 0] - x0), v0 - s * (xy[..., 1] - y0)], -1)
    np.testing.assert_allclose(truth.points2d, expected, atol=1e-9)
    assert (u0, v0) == (159.5, 119.5)
    # the whole clip is in the frame, at one scale
    assert truth.points2d[..., 0].min() > 0 and truth.points2d[..., 0].max() < 319
    assert truth.points2d[..., 1].min() > 0 and truth.points2d[..., 1].max() < 239
    assert np.all(truth.marker_radius_px == pytest.approx(render.MARKER_RADIUS_PX * 240 / 480))
    # walking on the spot: the hip stays within a few centimetres horizontally
    assert np.ptp(plan.motion.joints3d[:, I["hip"], 0]) < 0.01


def test_perspective_truth_is_the_camera_projection_and_walks_along_the_direction():
    plan = render.plan_clip("walk", projection="perspective", direction=30.0, elevation=10.0, cycles=1.5, size=(320, 240))
    _, truth = plan.render()
    px, depth = plan.camera.project(plan.motion.joints3d)
    np.testing.assert_allclose(truth.points2d, px, atol=1e-9)
    np.testing.assert_allclose(truth.depth, depth, atol=1e-9)
    hip = plan.motion.joints3d[:, I["hip"]]
    travel = hip[-1] - hip[0]
    # toward the camera (+z) by 30 degrees while moving along +x
    assert math.degrees(math.atan2(travel[2], travel[0])) == pytest.approx(30.0, abs=2.0)
    # approaching: the image gets bigger
    hip_head = np.linalg.norm(truth.points2d[:, I["head"]] - truth.points2d[:, I["hip"]], axis=-1)
    assert hip_head[-1] > hip_head[0] * 1.02
    assert plan.camera.width == 320 and plan.camera.height == 240


def test_only_markers_are_saturated():
    plan = render.plan_clip("walk", azimuth=10.0, cycles=0.5, size=(320, 240))
    frames, truth = plan.render()
    for i, frame in enumerate(frames):
        _, s, _ = _hsv(frame)
        ys, xs = np.nonzero(s > 0.4)
        d = np.hypot(xs[:, None] - truth.points2d[i, :, 0], ys[:, None] - truth.points2d[i, :, 1])
        assert np.all(d.min(axis=1) <= truth.marker_radius_px[i].max() + 1.0)
        if i >= 3:
            break


def test_frames_are_deterministic_and_seeded():
    J = _standing_body(2)
    a = list(render.render_motion(J, 25.0, size=(96, 72), noise=2.0, seed=3)[0])
    b = list(render.render_motion(J, 25.0, size=(96, 72), noise=2.0, seed=3)[0])
    c = list(render.render_motion(J, 25.0, size=(96, 72), noise=2.0, seed=4)[0])
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])
    clean = next(render.render_motion(J, 25.0, size=(96, 72), noise=0.0, seed=3)[0]).astype(float)
    assert np.std(a[0].astype(float) - clean) == pytest.approx(2.0, rel=0.1)


def test_render_motion_bad_input():
    J = _standing_body(2)
    with pytest.raises(InputError, match=r"joints3d: expected an array of shape \(n, 12, 3\)"):
        render.render_motion(J[:, :5], 25.0)
    with pytest.raises(InputError, match=r"fps: expected a value in \(0, inf\]"):
        render.render_motion(J, 0.0)
    with pytest.raises(InputError, match=r"azimuth: expected a value in \[-45, 45\]"):
        render.render_motion(J, 25.0, azimuth=50.0)
    cam = camera.frame_camera(J, 160, 120)
    with pytest.raises(InputError, match=r"azimuth/elevation: expected 0 with a perspective camera"):
        render.render_motion(J, 25.0, camera=cam, elevation=10.0, size=(160, 120))
    with pytest.raises(InputError, match=r"size width: expected a value in \[32, 4096\]"):
        render.render_motion(J, 25.0, size=(0, 120))
    with pytest.raises(InputError, match=r"size: expected the camera's image size 160x120, got 320x240"):
        render.render_motion(J, 25.0, camera=cam, size=(320, 240))
    inside = camera.PerspectiveCamera(160, 120, 200.0, np.eye(3), J[0, I["hip"]] + (0.0, 0.0, 0.0))
    with pytest.raises(InputError, match=r"camera: expected every body point in front of the camera, got points behind it in 2 frames"):
        render.render_motion(J, 25.0, camera=inside, size=(160, 120))


# --------------------------------------------------------------------------- read back from the mp4

@pytest.mark.parametrize("kw", [
    {"style": "walk", "azimuth": 15.0, "elevation": 10.0},
    {"style": "run", "projection": "perspective", "direction": -30.0, "elevation": 5.0},
])
def test_marker_centroid_in_mp4_within_half_pixel(tmp_path, kw):
    from vision_motion.tracking.video import iter_frames

    video = tmp_path / "clip.mp4"
    render.render_clip(video, cycles=0.35, noise=2.0, seed=5, **kw)
    truth = render.load_clip_truth(video)
    frames = list(iter_frames(video))
    assert len(frames) == truth["points2d"].shape[0] and frames[0].shape == (480, 640, 3)
    errors = []
    for i in range(0, len(frames), 2):
        for m in range(N_MARKERS):
            if not truth["visible"][i, m]:
                continue
            # a marker of a near-by hue overlapping the window would bias any colour centroid
            others = np.delete(np.arange(N_MARKERS), m)
            dist = np.linalg.norm(truth["points2d"][i, others] - truth["points2d"][i, m], axis=-1)
            if np.any(dist < 3 * truth["marker_radius_px"][i, m]):
                continue
            est = _hue_centroid(frames[i], truth["points2d"][i, m], MARKER_HUES_DEG[m], truth["marker_radius_px"][i, m])
            errors.append(np.linalg.norm(est - truth["points2d"][i, m]))
    errors = np.array(errors)
    assert len(errors) > 6 * len(frames) // 2
    assert errors.max() < 0.5, f"max error {errors.max():.3f} px"


# --------------------------------------------------------------------------- clips, sidecars

def test_render_clip_writes_three_files_that_round_trip(tmp_path):
    video = tmp_path / "c.mp4"
    sidecar = render.render_clip(video, "march", march_degree=0.5, azimuth=-10.0, cycles=0.5, size=(160, 120),
                                 noise=1.0, seed=2, walker_seed=3, start_phase=0.25)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.json", "c.mp4", "c.truth.npz"]
    text = (tmp_path / "c.json").read_text()
    assert json.loads(text) == sidecar
    assert text == render.sidecar_text(sidecar)
    assert list(json.loads(text)) == sorted(json.loads(text))
    assert sidecar["label"] == "march" and sidecar["march_degree"] == 0.5 and sidecar["walker_seed"] == 3
    assert sidecar["files"] == {"video": "c.mp4", "sidecar": "c.json", "truth": "c.truth.npz"}
    import vision_motion

    assert sidecar["version"] == vision_motion.__version__
    plan = render.plan_clip("march", march_degree=0.5, azimuth=-10.0, cycles=0.5, size=(160, 120), noise=1.0,
                            seed=2, walker_seed=3, start_phase=0.25)
    _, truth = plan.render()
    expected = render.truth_arrays(plan, truth)
    loaded = render.load_clip_truth(video)
    assert set(loaded) == set(expected)
    for key, value in expected.items():
        np.testing.assert_array_equal(loaded[key], value, err_msg=key)
    assert sidecar["n_frames"] == loaded["points2d"].shape[0] == loaded["phase"].shape[0]
    assert sidecar["walker_params"]["thigh"] == pytest.approx(plan.motion.params.thigh)
    # the sidecar can be made again without rendering, identically
    assert render.sidecar_text(plan.sidecar("c.mp4")) == text


def test_render_clip_march_default_degree_and_mp4_info(tmp_path):
    from vision_motion.tracking.video import read_video_info

    sidecar = render.render_clip(tmp_path / "m.mp4", "march", cycles=0.3, size=(96, 72), fps=24.0)
    assert sidecar["march_degree"] == 1.0
    info = read_video_info(tmp_path / "m.mp4")
    assert (info.width, info.height) == (96, 72) and info.fps == pytest.approx(24.0)
    assert info.n_frames == sidecar["n_frames"]


@pytest.mark.parametrize("kwargs, pattern", [
    ({"style": "skip"}, r"style: expected one of 'walk', 'run', 'limp', 'march', got 'skip'"),
    ({"style": "march", "march_degree": 1.5}, r"march_degree: expected a value in \[0, 1\], got 1.5"),
    ({"style": "walk", "march_degree": 0.5}, r"march_degree: expected no march degree for style 'walk'"),
    ({"style": "walk", "azimuth": 46.0}, r"azimuth: expected a value in \[-45, 45\], got 46"),
    ({"style": "walk", "elevation": -31.0}, r"elevation: expected a value in \[-30, 30\], got -31"),
    ({"style": "walk", "projection": "perspective", "direction": 61.0}, r"direction: expected a value in \[-60, 60\]"),
    ({"style": "walk", "direction": 10.0}, r"direction: expected 0 with the parallel projection"),
    ({"style": "walk", "projection": "perspective", "azimuth": 10.0}, r"azimuth: expected 0 with the perspective projection"),
    ({"style": "walk", "projection": "fisheye"}, r"projection: expected one of 'parallel', 'perspective'"),
    ({"style": "walk", "fps": 0.0}, r"fps: expected a value in \[1, 240\], got 0"),
    ({"style": "walk", "cycles": 0.0}, r"cycles: expected a value in \[0.25, 30\], got 0"),
    ({"style": "walk", "size": (640, 0)}, r"size height: expected a value in \[32, 4096\], got 0"),
    ({"style": "walk", "size": 640}, r"size: expected a \(width, height\) pair of pixels"),
    ({"style": "walk", "size": (161, 120)}, r"size: expected an even width and height for mp4 video, got 161x120. Use e.g. 162x120"),
    ({"style": "walk", "noise": -1.0}, r"noise: expected a value in \[0, 50\], got -1"),
    ({"style": "walk", "seed": -3}, r"seed: expected a value in \[0, inf\], got -3"),
    ({"style": "walk", "start_phase": 1.0}, r"start_phase: expected a value in \[0, 1\), got 1"),
])
def test_render_clip_bad_input_writes_nothing(tmp_path, kwargs, pattern):
    with pytest.raises(InputError, match=pattern):
        render.render_clip(tmp_path / "c.mp4", **kwargs)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name, pattern", [
    ("missing/c.mp4", r"output: expected a path in an existing folder"),
    ("c.avi", r"output: expected a video file name ending in \.mp4"),
])
def test_render_clip_bad_path(tmp_path, name, pattern):
    with pytest.raises(InputError, match=pattern):
        render.render_clip(tmp_path / name, "walk")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- CLI

def test_cli_render_prints_the_three_paths(tmp_path, capsys):
    out = tmp_path / "w.mp4"
    assert cli.main(["render", "--style", "limp", "--cycles", "0.3", "--size", "96x72", "--noise", "1", "-o", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [str(out), str(tmp_path / "w.json"), str(tmp_path / "w.truth.npz")]
    assert json.loads((tmp_path / "w.json").read_text())["label"] == "limp"
    assert cli.main(["render", "--quiet", "--style", "walk", "--cycles", "0.3", "--size", "96x72", "-o", str(out)]) == 0
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("args, pattern", [
    (["--style", "skip"], r"error: --style: expected one of 'walk', 'run', 'limp', 'march', got 'skip'"),
    ([], r"error: --style: expected one of walk, run, limp, march, got nothing"),
    (["--style", "march", "--march-degree", "-0.1"], r"error: --march-degree: expected a value in \[0, 1\], got -0.1"),
    (["--style", "run", "--march-degree", "0"], r"error: --march-degree: expected no march degree for style 'run'"),
    (["--style", "walk", "--azimuth", "90"], r"error: --azimuth: expected a value in \[-45, 45\], got 90"),
    (["--style", "walk", "--elevation", "45"], r"error: --elevation: expected a value in \[-30, 30\], got 45"),
    (["--style", "walk", "--projection", "perspective", "--direction", "-75"], r"error: --direction: expected a value in \[-60, 60\]"),
    (["--style", "walk", "--direction", "20"], r"error: --direction: expected 0 with the parallel projection"),
    (["--style", "walk", "--fps", "-5"], r"error: --fps: expected a value in \[1, 240\], got -5"),
    (["--style", "walk", "--size", "0x480"], r"error: --size width: expected a value in \[32, 4096\], got 0"),
    (["--style", "walk", "--size", "321x240"], r"error: --size: expected an even width and height for mp4 video, got 321x240"),
    (["--style", "walk", "--size", "640by480"], r"error: --size: expected WIDTHxHEIGHT in pixels, e.g. 640x480, got '640by480'"),
    (["--style", "walk", "--cycles", "-1"], r"error: --cycles: expected a value in \[0.25, 30\], got -1"),
    (["--style", "walk", "--noise", "99"], r"error: --noise: expected a value in \[0, 50\], got 99"),
])
def test_cli_render_bad_input(tmp_path, capsys, args, pattern):
    assert cli.main(["render", *args, "-o", str(tmp_path / "c.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re_match(pattern, err[0])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name, pattern", [
    ("nowhere/c.mp4", r"error: --output: expected a path in an existing folder"),
    ("c.mov", r"error: --output: expected a video file name ending in \.mp4"),
])
def test_cli_render_bad_output(tmp_path, capsys, name, pattern):
    assert cli.main(["render", "--style", "walk", "-o", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re_match(pattern, err[0])
    assert list(tmp_path.iterdir()) == []


def re_match(pattern: str, text: str) -> bool:
    import re

    return re.match(pattern, text) is not None


# --------------------------------------------------------------------------- the committed clip set

def test_committed_labels_regenerate_byte_for_byte():
    specs = render.clip_set_specs()
    labels = render.clip_set_labels(specs)
    stale = [name for name, text in labels.items()
             if not (SYNTHETIC_VIDEOS / name).is_file() or (SYNTHETIC_VIDEOS / name).read_text(encoding="utf-8") != text]
    assert not stale, f"out of date: {stale}; run .venv/bin/python scripts/make_synthetic_videos.py"
    with open(SYNTHETIC_VIDEOS / "manifest.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["file"] for r in rows] == [s["file"] for s in specs]
    for row in rows:
        assert (SYNTHETIC_VIDEOS / row["file"]).is_file()
        assert (SYNTHETIC_VIDEOS / row["file"].replace(".mp4", ".truth.npz")).is_file()
    styles = {r["style"] for r in rows}
    assert styles == {"walk", "run", "limp", "march"}
    assert {float(r["march_degree"]) for r in rows if r["style"] == "march"} >= {0.0, 0.25, 0.5, 0.75, 1.0}
    persp = [float(r["direction"]) for r in rows if r["projection"] == "perspective"]
    assert min(persp) == -45 and max(persp) == 45
    elev = [float(r["elevation"]) for r in rows]
    assert min(elev) == -25 and max(elev) == 25
    assert 20 <= len(rows) <= 24
    total = sum(p.stat().st_size for p in SYNTHETIC_VIDEOS.iterdir())
    assert total < 6e6


def test_committed_truth_matches_the_script(tmp_path):
    """One committed truth file against a fresh render of its spec (catches a changed walker)."""
    spec = render.clip_set_specs()[0]
    cp = render.plan_clip_spec(spec)
    _, truth = cp.render()
    loaded = render.load_clip_truth(SYNTHETIC_VIDEOS / spec["file"])
    for key, value in render.truth_arrays(cp, truth).items():
        np.testing.assert_allclose(loaded[key], value, atol=1e-9, err_msg=key) if value.dtype.kind == "f" else \
            np.testing.assert_array_equal(loaded[key], value, err_msg=key)


def test_script_quick_set_writes_clips_and_manifest(tmp_path):
    specs = render.clip_set_specs(quick=True)[:1]
    render.write_clip_set(tmp_path, specs, progress=False)
    assert render.check_clip_set(tmp_path, specs) == []
    with open(tmp_path / "manifest.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["file"] == specs[0]["file"] and int(rows[0]["n_frames"]) > 0
    assert (tmp_path / specs[0]["file"]).stat().st_size > 0


# --------------------------------------------------------------------------- demo, stage 1

# --------------------------------------------------------------------------- recorded motion (--from-bvh)

MOCAP_WALK = sorted((ROOT.parent / "shared" / "mocap" / "walk").glob("*.bvh"))


@pytest.mark.parametrize("direction", [None, -40.0, 0.0, 25.0])
def test_plan_motion_clip_turns_the_recorded_path(direction):
    from vision_motion.walker import simulate_walker

    rec = simulate_walker("walk", cycles=1.5, fps=25.0)
    # pretend the recording heads somewhere else: turn it by 70 degrees about the vertical
    t = math.radians(70.0)
    rot = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    from types import SimpleNamespace

    recorded = SimpleNamespace(joints3d=rec.joints3d @ rot.T, fps=25.0)   # no phase: like motion capture
    plan = render.plan_motion_clip(recorded, label="walk", direction=direction, size=(160, 120))
    hip = plan.motion.joints3d[:, I["hip"]]
    travel = hip[-1] - hip[0]
    got = math.degrees(math.atan2(travel[2], travel[0]))
    rec_travel = recorded.joints3d[-1, I["hip"]] - recorded.joints3d[0, I["hip"]]
    want = math.degrees(math.atan2(rec_travel[2], rec_travel[0])) if direction is None else direction
    assert want == pytest.approx(-70.0, abs=1.0) or direction is not None
    assert got == pytest.approx(want, abs=1e-6)
    # a rigid turn: bone lengths and heights unchanged
    np.testing.assert_allclose(np.linalg.norm(np.diff(plan.motion.joints3d, axis=1), axis=-1),
                               np.linalg.norm(np.diff(recorded.joints3d, axis=1), axis=-1), atol=1e-12)
    np.testing.assert_allclose(plan.motion.joints3d[..., 1], recorded.joints3d[..., 1], atol=1e-12)
    _, truth = plan.render()
    np.testing.assert_allclose(truth.points2d, plan.camera.project(plan.motion.joints3d)[0], atol=1e-9)
    sc = plan.sidecar("x.mp4")
    assert sc["label"] == "walk" and sc["projection"] == "perspective" and sc["fps"] == 25.0
    assert "phase" not in render.truth_arrays(plan, truth)


def test_plan_motion_clip_bad_input():
    from vision_motion.walker import simulate_walker

    still = simulate_walker("walk", cycles=1.0, translate=False)
    with pytest.raises(InputError, match=r"direction: expected a clip that travels \(at least 0.2 m\)"):
        render.plan_motion_clip(still, direction=10.0)
    with pytest.raises(InputError, match=r"style: expected one of 'walk', 'run', 'limp', 'march', got 'hop'"):
        render.plan_motion_clip(still, label="hop")
    with pytest.raises(InputError, match=r"cycles: expected no cycles with recorded motion, got 2"):
        render.plan_motion_clip(still, cycles=2.0)
    with pytest.raises(InputError, match=r"projection: expected perspective with recorded motion"):
        render.plan_motion_clip(still, render.ClipParams(projection="parallel"))
    with pytest.raises(InputError, match=r"azimuth: expected 0 with recorded motion"):
        render.plan_motion_clip(still, azimuth=10.0)


def test_clip_params_or_keywords_give_the_same_plan():
    kw = {"march_degree": 0.5, "azimuth": -10.0, "cycles": 0.5, "size": (160, 120), "walker_seed": 3}
    a = render.plan_clip("march", **kw)
    b = render.plan_clip(render.ClipParams(style="march", **kw))
    assert a.params == b.params == render.check_clip_params(render.ClipParams(style="march", **kw))
    assert a.params.direction == 0.0 and a.params.projection == "parallel"
    assert render.sidecar_text(a.sidecar("c.mp4")) == render.sidecar_text(b.sidecar("c.mp4"))
    with pytest.raises(TypeError, match="not both"):
        render.plan_clip(render.ClipParams(style="walk"), cycles=1.0)
    with pytest.raises(TypeError):
        render.plan_clip("walk", no_such_field=1.0)


@pytest.mark.mocap
@pytest.mark.skipif(not MOCAP_WALK, reason="../shared/mocap is absent")
def test_cli_render_from_bvh(tmp_path, capsys):
    out = tmp_path / "real.mp4"
    assert cli.main(["render", "--quiet", "--from-bvh", str(MOCAP_WALK[0]), "--style", "walk", "--direction", "20",
                     "--size", "160x120", "-o", str(out)]) == 0
    sc = json.loads((tmp_path / "real.json").read_text())
    assert sc["source"]["kind"] == "bvh" and sc["source"]["file"] == MOCAP_WALK[0].name and sc["label"] == "walk"
    assert sc["source"]["head_offset_m"] == 0.1
    truth = render.load_clip_truth(out)
    hip = truth["joints3d"][:, I["hip"]]
    assert math.degrees(math.atan2(*(hip[-1] - hip[0])[[2, 0]])) == pytest.approx(20.0, abs=1e-6)
    from vision_motion.tracking.video import read_video_info

    assert read_video_info(out).n_frames == truth["points2d"].shape[0] == sc["n_frames"]


@pytest.mark.parametrize("extra, pattern", [
    (["--cycles", "2"], r"error: --cycles: expected no --cycles with --from-bvh"),
    (["--projection", "parallel"], r"error: --projection: expected perspective with --from-bvh"),
    (["--azimuth", "10"], r"error: --azimuth: expected 0 with --from-bvh"),
])
def test_cli_render_from_bvh_bad_options(tmp_path, capsys, extra, pattern):
    bvh = tmp_path / "x.bvh"
    bvh.write_text("HIERARCHY\n")
    assert cli.main(["render", "--from-bvh", str(bvh), *extra, "-o", str(tmp_path / "c.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re_match(pattern, err[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.bvh"]


def test_eye_level_side_view_warns_about_the_hidden_shoulder(tmp_path, caplog):
    with caplog.at_level("WARNING", logger="vision_motion"):
        render.render_clip(tmp_path / "side.mp4", "walk", cycles=1.0, size=(160, 120))
    assert "left_shoulder (0 %)" in caplog.text
    truth = render.load_clip_truth(tmp_path / "side.mp4")
    assert not truth["visible"][:, I["left_shoulder"]].any()
    caplog.clear()
    with caplog.at_level("WARNING", logger="vision_motion"):
        render.render_clip(tmp_path / "raised.mp4", "walk", cycles=1.0, size=(320, 240), elevation=10.0)
    assert caplog.text == ""
    truth = render.load_clip_truth(tmp_path / "raised.mp4")
    assert truth["visible"].mean(axis=0).min() > render.TRACKABLE_FRACTION


def test_failure_after_the_video_leaves_nothing(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", broken)   # the truth file, written after the video
    with pytest.raises(OSError, match="No space left"):
        render.render_clip(tmp_path / "c.mp4", "run", cycles=0.3, size=(96, 72))
    assert list(tmp_path.iterdir()) == []


def _clip_files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def old_clip(tmp_path):
    render.render_clip(tmp_path / "c.mp4", "walk", cycles=0.3, size=(96, 72), seed=1, elevation=10)
    return tmp_path, _clip_files(tmp_path)


def test_a_blocked_sidecar_keeps_the_old_clip(old_clip):
    folder, before = old_clip
    (folder / "c.json").unlink()
    (folder / "c.json").mkdir()
    del before["c.json"]
    with pytest.raises(InputError, match=r"output: expected a regular file or a new path for the sidecar, got .*c\.json \(a folder\)"):
        render.render_clip(folder / "c.mp4", "run", cycles=0.3, size=(96, 72), seed=2)
    (folder / "c.json").rmdir()
    assert _clip_files(folder) == before


def test_a_failed_truth_keeps_the_old_clip(old_clip, monkeypatch):
    folder, before = old_clip

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="No space left"):
        render.render_clip(folder / "c.mp4", "run", cycles=0.3, size=(96, 72), seed=2)
    assert _clip_files(folder) == before


def test_an_interruption_after_the_video_is_renamed_keeps_the_old_clip(old_clip, monkeypatch):
    from vision_motion import _outputs

    folder, before = old_clip

    def interrupt(target):
        if target.suffix == ".mp4":
            raise KeyboardInterrupt

    monkeypatch.setattr(_outputs, "_after_rename", interrupt)
    with pytest.raises(KeyboardInterrupt):
        render.render_clip(folder / "c.mp4", "run", cycles=0.3, size=(96, 72), seed=2)
    assert _clip_files(folder) == before


def test_sigint_after_the_video_is_renamed_gives_the_whole_new_clip(old_clip):
    import os
    import subprocess
    import sys
    import textwrap

    folder, before = old_clip
    code = textwrap.dedent(f"""
        import os, signal, sys
        from vision_motion import _outputs, cli
        _outputs._after_rename = lambda t: t.suffix == ".mp4" and os.kill(os.getpid(), signal.SIGINT)
        sys.exit(cli.main(["render", "--style", "run", "--cycles", "0.3", "--size", "96x72", "--seed", "2",
                           "-o", {str(folder / "c.mp4")!r}, "--quiet"]))
    """)
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 130, out.stderr
    after = _clip_files(folder)
    assert sorted(after) == sorted(before)
    assert all(after[k] != before[k] for k in before)          # every file is the new clip's ...
    assert json.loads(after["c.json"])["style"] == "run"          # ... and they belong together
    assert render.load_clip_truth(folder / "c.mp4")["points2d"].shape[0] == json.loads(after["c.json"])["n_frames"]


def test_render_refuses_outputs_that_name_its_recording(tmp_path, capsys):
    """render --from-bvh never writes over the recording it reads (the video, sidecar or truth path)."""
    from vision_motion import cli

    src = tmp_path / "clip.json"
    src.write_text("HIERARCHY")
    assert cli.main(["render", "--from-bvh", str(src), "-o", str(tmp_path / "clip.mp4")]) == 2
    assert capsys.readouterr().err.startswith("error: --output: expected a path other than the input")
    assert src.read_text() == "HIERARCHY"


# --------------------------------------------------------------------------- recorded motion of any format (--from-motion)

SHARED_GAIT = ROOT.parent / "shared" / "gait"


def _walker_table(path, fps=25.0, cycles=1.5):
    """A CSV table of the walker's 12 points (the ``markers`` layout), header ``head X, head Y, head Z, ...``."""
    from vision_motion.walker import simulate_walker

    j = simulate_walker("walk", cycles=cycles, fps=fps).joints3d
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"{n} {a}" for n in MARKER_NAMES for a in "XYZ"])
        w.writerows(j.reshape(len(j), -1).tolist())
    return path, j


def test_plan_motion_file_clip_reads_any_format(tmp_path):
    path, j = _walker_table(tmp_path / "w.csv")
    plan = render.plan_motion_file_clip(path, label="walk", direction=10.0, size=(160, 120), read_kwargs={"fps": 25.0})
    assert plan.info["kind"] == "table" and plan.info["skeleton"] == "markers" and plan.info["file"] == "w.csv"
    assert plan.info["n_frames_in_file"] == len(j) and plan.params.fps == 25.0 and plan.info["head_offset_m"] == 0.0
    # the same clip as planning the motion read by read_motion
    from vision_motion.motion import read_motion

    ref = render.plan_motion_clip(read_motion(path, fps=25.0), label="walk", direction=10.0, size=(160, 120))
    np.testing.assert_array_equal(plan.motion.joints3d, ref.motion.joints3d)
    # a frame rate given replaces the stored one and is recorded
    npz = tmp_path / "w.motion.npz"
    assert cli.main(["import-motion", str(path), "--fps", "25", "-o", str(npz), "--quiet"]) == 0
    p2 = render.plan_motion_file_clip(npz, read_kwargs={"fps": 50.0}, size=(160, 120))
    assert p2.params.fps == 50.0 and p2.info["fps_in_file"] == 25.0 and p2.info["kind"] == "motion3d"


def test_cli_render_from_motion_table_and_npz(tmp_path, capsys):
    path, j = _walker_table(tmp_path / "w.csv")
    out = tmp_path / "t.mp4"
    assert cli.main(["render", "--quiet", "--from-motion", str(path), "--fps", "25", "--style", "walk", "--direction", "-20",
                     "--size", "160x120", "-o", str(out)]) == 0
    sc = json.loads((tmp_path / "t.json").read_text())
    assert sc["source"]["kind"] == "table" and sc["source"]["skeleton"] == "markers" and sc["fps"] == 25.0
    assert sc["label"] == "walk" and sc["n_frames"] == len(j) and sc["source"]["head_offset_m"] == 0.0
    truth = render.load_clip_truth(out)
    hip = truth["joints3d"][:, I["hip"]]
    assert math.degrees(math.atan2(*(hip[-1] - hip[0])[[2, 0]])) == pytest.approx(-20.0, abs=1e-6)
    # --format and --skeleton override the detection: the same clip
    out2 = tmp_path / "t2.mp4"
    assert cli.main(["render", "--quiet", "--from-motion", str(path), "--format", "table", "--skeleton", "markers", "--fps", "25",
                     "--direction", "-20", "--size", "160x120", "-o", str(out2)]) == 0
    np.testing.assert_array_equal(render.load_clip_truth(out2)["points2d"], truth["points2d"])
    # an import-motion NPZ renders the same clip (its frame rate stored)
    npz = tmp_path / "w.motion.npz"
    assert cli.main(["import-motion", str(path), "--fps", "25", "-o", str(npz), "--quiet"]) == 0
    out3 = tmp_path / "t3.mp4"
    assert cli.main(["render", "--quiet", "--from-bvh", str(npz), "--direction", "-20", "--size", "160x120", "-o", str(out3)]) == 0
    np.testing.assert_allclose(render.load_clip_truth(out3)["points2d"], truth["points2d"], atol=1e-9)
    assert json.loads((tmp_path / "t3.json").read_text())["source"]["kind"] == "motion3d"


@pytest.mark.parametrize("extra, pattern", [
    (["--cycles", "2"], r"error: --cycles: expected no --cycles with --from-motion"),
    (["--azimuth", "10"], r"error: --azimuth: expected 0 with --from-motion"),
    (["--head-offset", "0.1"], r"error: --head-offset: expected a BVH or AMC file with --head-offset \(this --from-motion file is table\)"),
    (["--format", "fbx"], r"error: --format: expected one of 'bvh', 'amc', 'c3d', 'table', 'motion3d', got 'fbx'"),
    (["--skeleton", "BN"], r"error: --skeleton: expected one of 'auto', 'markers', 'kinect_v2', got 'BN'"),
])
def test_cli_render_from_motion_bad_options(tmp_path, capsys, extra, pattern):
    path, _ = _walker_table(tmp_path / "w.csv", cycles=0.5)
    assert cli.main(["render", "--from-motion", str(path), "--fps", "25", *extra, "-o", str(tmp_path / "c.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re_match(pattern, err[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.csv"]


def test_cli_render_motion_options_need_a_motion_file(tmp_path, capsys):
    assert cli.main(["render", "--style", "walk", "--skeleton", "BN", "-o", str(tmp_path / "c.mp4")]) == 2
    assert re_match(r"error: --skeleton: expected --skeleton with --from-motion only", capsys.readouterr().err)
    with pytest.raises(SystemExit):  # argparse: one source only
        cli.main(["render", "--from-bvh", "a.bvh", "--from-motion", "b.csv", "-o", str(tmp_path / "c.mp4")])


REAL_MOTION = [p for p in (ROOT.parent / "shared" / "mocap" / "cmu-amc" / "09" / "09_06.amc",
                           SHARED_GAIT / "biomechzoo" / "HC002D_Straight_HC002D06.c3d",
                           SHARED_GAIT / "ucalgary" / "subject10_Seq_3_Gen_M_GeometricPositions_AR.csv")]


@pytest.mark.mocap
@pytest.mark.parametrize("path, kind, skeleton, head", [
    (REAL_MOTION[0], "amc", "CMU-ASF", 0.1), (REAL_MOTION[1], "c3d", "PiG", 0.0), (REAL_MOTION[2], "table", "kinect_v2", 0.0)])
def test_cli_render_from_motion_real_files(tmp_path, capsys, path, kind, skeleton, head):
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    out = tmp_path / "real.mp4"
    assert cli.main(["render", "--quiet", "--from-motion", str(path), "--direction", "30", "--elevation", "10",
                     "--size", "160x120", "-o", str(out)]) == 0
    sc = json.loads((tmp_path / "real.json").read_text())
    assert (sc["source"]["kind"], sc["source"]["skeleton"], sc["source"]["head_offset_m"]) == (kind, skeleton, head)
    truth = render.load_clip_truth(out)
    hip = truth["joints3d"][:, I["hip"]]
    assert math.degrees(math.atan2(*(hip[-1] - hip[0])[[2, 0]])) == pytest.approx(30.0, abs=1e-6)
    assert truth["points2d"].shape[0] == sc["n_frames"] == sc["source"]["n_frames_in_file"]
