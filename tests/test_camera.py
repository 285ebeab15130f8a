"""Tests of the cameras (vision_motion.camera)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vision_motion import InputError, simulate_walker
from vision_motion import camera as C


@pytest.mark.parametrize("az,el", [(0, 0), (25, 0), (-25, 10), (13, -25), (45, 45), (-90, 30)])
def test_parallel_projection_matches_scipy_rotation(az, el, rng):
    pts = rng.normal(size=(7, 5, 3))
    rot = Rotation.from_euler("yx", [-az, el], degrees=True).as_matrix()  # extrinsic: y first, then x
    cam = pts @ rot.T
    np.testing.assert_allclose(C.parallel_project(pts, azimuth=az, elevation=el), cam[..., :2], atol=1e-12)
    np.testing.assert_allclose(C.parallel_depth(pts, azimuth=az, elevation=el), -cam[..., 2], atol=1e-12)


def test_parallel_identity_view():
    pts = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(C.parallel_project(pts), [[1.0, 2.0]])
    assert C.parallel_depth(pts)[0] == -3.0  # +z is toward the camera: nearer = smaller depth


@pytest.mark.parametrize("az", [5.0, 25.0, 45.0])
def test_positive_azimuth_shows_the_front(az):
    forward = np.array([1.0, 0.0, 0.0])
    # the walker's facing direction points toward the camera: negative depth
    assert C.parallel_depth(forward, azimuth=az) < 0 < C.parallel_depth(forward, azimuth=-az)
    # parallel view at azimuth a == walker turned toward the camera by a, seen at azimuth 0
    pts = np.random.default_rng(1).normal(size=(10, 3))
    turned = pts @ C.heading_rotation(az).T
    np.testing.assert_allclose(C.parallel_project(pts, azimuth=az), C.parallel_project(turned), atol=1e-12)


@pytest.mark.parametrize("el", [10.0, 25.0])
def test_positive_elevation_looks_down(el):
    # from above, a point on the near side (+z) appears lower in the image than one on the far side
    near, far = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])
    assert C.parallel_project(near, elevation=el)[1] < C.parallel_project(far, elevation=el)[1]
    up = np.array([0.0, 1.0, 0.0])
    assert C.parallel_depth(up, elevation=el) < 0  # the top of the head is nearer to a camera above


@pytest.mark.parametrize("d", [-45.0, 0.0, 30.0, 90.0])
def test_heading_rotation(d):
    r = C.heading_rotation(d)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0)
    t = np.radians(d)
    np.testing.assert_allclose(r @ [1.0, 0.0, 0.0], [np.cos(t), 0.0, np.sin(t)], atol=1e-15)
    np.testing.assert_allclose(r @ [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


def test_pinhole_hand_computed():
    # camera at (0, 1, 10) looking along -z: right = +x, down = -y, forward = -z
    rot = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    cam = C.PerspectiveCamera(width=641, height=481, focal_px=800.0, rotation=rot, position=np.array([0.0, 1.0, 10.0]))
    pts = np.array([[0.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.5, 0.0, 5.0], [0.0, 0.0, 12.0]])
    px, depth = cam.project(pts)
    np.testing.assert_allclose(depth, [10.0, 10.0, 5.0, -2.0])
    np.testing.assert_allclose(px[0], [320.0, 240.0])
    np.testing.assert_allclose(px[1], [320.0 + 80.0, 240.0 - 80.0])
    np.testing.assert_allclose(px[2], [320.0 + 800 * 0.5 / 5, 240.0 + 800 * 1.0 / 5])
    assert np.isnan(px[3]).all()


@pytest.mark.parametrize("az,el", [(0, 0), (20, -15), (-35, 25)])
def test_distant_pinhole_approaches_parallel_view(az, el, rng):
    """A pinhole camera far along the parallel view's axis sees the parallel projection (y flipped)."""
    rot_par = C.parallel_rotation(azimuth=az, elevation=el)
    distance, f = 1e5, 1e5
    cam = C.PerspectiveCamera(width=101, height=81, focal_px=f, rotation=np.diag([1.0, -1.0, -1.0]) @ rot_par,
                              position=distance * rot_par[2])
    pts = rng.uniform(-1, 1, size=(20, 3))
    px, depth = cam.project(pts)
    par = C.parallel_project(pts, azimuth=az, elevation=el)
    np.testing.assert_allclose(px[:, 0], 50.0 + par[:, 0], atol=1e-4)
    np.testing.assert_allclose(px[:, 1], 40.0 - par[:, 1], atol=1e-4)
    np.testing.assert_allclose(depth - distance, C.parallel_depth(pts, azimuth=az, elevation=el), atol=1e-9)


def test_pinhole_rejects_non_rotation():
    with pytest.raises(InputError, match=r"rotation: expected a proper rotation matrix"):
        C.PerspectiveCamera(width=10, height=10, focal_px=5.0, rotation=np.diag([1.0, 1.0, -1.0]), position=np.zeros(3))


@pytest.mark.parametrize("style", ["walk", "run"])
@pytest.mark.parametrize("direction", [-45.0, 0.0, 45.0])
@pytest.mark.parametrize("el", [-25.0, 0.0, 25.0])
def test_frame_camera_keeps_the_walk_in_frame(style, direction, el):
    mot = simulate_walker(style, cycles=3.0, fps=15.0)
    pts = mot.joints3d @ C.heading_rotation(direction).T
    cam = C.frame_camera(pts, 640, 480, elevation=el, fill=0.6)
    px, depth = cam.project(pts)
    assert np.all(depth > 0)
    assert np.all((px[..., 0] >= 0) & (px[..., 0] <= 639) & (px[..., 1] >= 0) & (px[..., 1] <= 479))
    assert np.linalg.norm(cam.position - pts.reshape(-1, 3).mean(0)) >= C.MIN_DISTANCE_M - 1.0
    assert cam.position[2] > pts[..., 2].max()  # on the +z side
    # heads above ankles in the image (y down)
    assert np.all(px[:, 0, 1] < px[:, 10, 1])
    height_px = np.median(px[..., 1].max(1) - px[..., 1].min(1))
    assert 0.2 * 480 < height_px <= 0.6 * 480 * 1.05
    # the clip is centred, the horizon level and the camera raised by the elevation
    assert (px[..., 0].min() + px[..., 0].max()) / 2 == pytest.approx(319.5, abs=1.0)
    assert (px[..., 1].min() + px[..., 1].max()) / 2 == pytest.approx(239.5, abs=1.0)
    assert cam.rotation[0, 1] == pytest.approx(0.0, abs=1e-12)
    lo, hi = pts.reshape(-1, 3).min(0), pts.reshape(-1, 3).max(0)
    offset = cam.position - (lo + hi) / 2
    assert np.degrees(np.arcsin(offset[1] / np.linalg.norm(offset))) == pytest.approx(el, abs=1e-9)
    assert offset[0] == pytest.approx(0.0, abs=1e-12)


def test_frame_camera_fill_on_the_spot():
    mot = simulate_walker("walk", cycles=1.0, fps=15.0, translate=False)
    cam = C.frame_camera(mot.joints3d, 640, 480, fill=0.5)
    px, _ = cam.project(mot.joints3d)
    height_px = np.median(px[..., 1].max(1) - px[..., 1].min(1))
    assert height_px == pytest.approx(0.5 * 480, rel=0.03)


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: C.parallel_project(np.zeros((2, 3)), azimuth=91), r"azimuth: expected a value in \[-90, 90\], got 91"),
        (lambda: C.parallel_project(np.zeros((2, 2))), r"points3d: expected an array of shape \(\.\.\., 3\)"),
        (lambda: C.heading_rotation(120), r"direction: expected a value in \[-90, 90\], got 120"),
        (lambda: C.frame_camera(np.zeros((2, 3, 3)), 640, 480, elevation=50), r"elevation: expected a value in \[-45, 45\], got 50"),
        (lambda: C.frame_camera(np.zeros((2, 3, 3)), 0, 480), r"width: expected a value in \[16, inf\], got 0"),
        (lambda: C.frame_camera(np.zeros((2, 3, 3)), 640, 480, fill=0), r"fill: expected a value in \(0, 1\], got 0"),
    ],
)
def test_camera_bad_input(call, match):
    with pytest.raises(InputError, match=match):
        call()


@pytest.mark.parametrize("direction", [-45.0, 0.0, 45.0])
@pytest.mark.parametrize("el", [-25.0, 25.0])
def test_frame_camera_sees_the_path_through_a_long_lens(direction, el):
    # every point within asin(1 / (2 k)) of the direction to the box centre, k = DISTANCE_PER_EXTENT
    mot = simulate_walker("walk", cycles=3.0, fps=15.0)
    pts = mot.joints3d @ C.heading_rotation(direction).T
    cam = C.frame_camera(pts, 640, 480, elevation=el)
    flat = pts.reshape(-1, 3)
    centre = (flat.min(0) + flat.max(0)) / 2
    rays = flat - cam.position
    axis = centre - cam.position
    cos = rays @ axis / (np.linalg.norm(rays, axis=1) * np.linalg.norm(axis))
    worst = np.degrees(np.arccos(np.clip(cos, -1, 1))).max()
    assert worst <= np.degrees(np.arcsin(1 / (2 * C.DISTANCE_PER_EXTENT))) + 1e-9
    assert worst > 0.5 * np.degrees(np.arcsin(1 / (2 * C.DISTANCE_PER_EXTENT)))   # the walk does cross the view


def test_frame_camera_image_size_does_not_depend_on_the_distance(monkeypatch):
    mot = simulate_walker("run", cycles=3.0, fps=15.0)
    pts = mot.joints3d @ C.heading_rotation(30.0).T
    px = {}
    for k in (2.5, C.DISTANCE_PER_EXTENT):
        monkeypatch.setattr(C, "DISTANCE_PER_EXTENT", k)
        px[k] = C.frame_camera(pts, 640, 480, elevation=10.0).project(pts)[0]
    near, far = px[2.5], px[C.DISTANCE_PER_EXTENT]
    h_near, h_far = (np.median(p[..., 1].max(1) - p[..., 1].min(1)) for p in (near, far))
    assert h_far == pytest.approx(h_near, rel=0.1)
    # farther away, the figure changes its size less along the walk toward the camera
    spread = [np.ptp(p[..., 1].max(1) - p[..., 1].min(1)) / np.median(p[..., 1].max(1) - p[..., 1].min(1)) for p in (near, far)]
    assert spread[1] < spread[0]
