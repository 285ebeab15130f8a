"""Marker detection and tracking on small synthetic clips written through real mp4 compression."""
from __future__ import annotations

import json
import os

import _reference_tracking as reference
import cv2
import numpy as np
import pytest

from vision_motion import containers
from vision_motion.cli import main
from vision_motion.errors import InputError
from vision_motion.gaps import fill_gaps
from vision_motion.markers import MARKER_COLORS_BGR, MARKER_NAMES, N_MARKERS
from vision_motion.tracking import detect, tracker, video
from vision_motion.tracking import track_video

W, H = 320, 240
RADIUS = 4.0


def _layout(rng: np.random.Generator) -> np.ndarray:
    """Marker centres on a jittered grid (no two discs closer than 4 radii), shape (N_MARKERS, 2)."""
    cols, rows = 4, 3
    gx = (np.arange(cols) + 0.5) * W / cols
    gy = (np.arange(rows) + 0.5) * H / rows
    grid = np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)[:N_MARKERS]
    return grid + rng.uniform(-6, 6, grid.shape)


def _paths(n: int, seed: int) -> np.ndarray:
    """Smooth sub-pixel paths (n, N_MARKERS, 2): ellipses of 10-25 px at 0.02-0.05 cycles/frame."""
    rng = np.random.default_rng(seed)
    c = _layout(rng)
    amp = rng.uniform(10, 25, (N_MARKERS, 2))
    f = rng.uniform(0.02, 0.05, N_MARKERS)
    ph = rng.uniform(0, 2 * np.pi, N_MARKERS)
    t = np.arange(n)[:, None]
    return np.stack([c[:, 0] + amp[:, 0] * np.sin(2 * np.pi * f * t + ph), c[:, 1] + amp[:, 1] * np.cos(2 * np.pi * f * t + ph)], axis=-1)


_NOISE: dict[int, np.ndarray] = {}


def _noise(rng: np.random.Generator) -> np.ndarray:
    """A (H, W, 3) slice of a fixed random field at a random offset (fresh noise per frame, cheaply)."""
    if "field" not in _NOISE:
        _NOISE["field"] = np.random.default_rng(99).standard_normal((H + 32, W + 32, 3), dtype=np.float32)
    dy, dx = rng.integers(0, 32, 2)
    return _NOISE["field"][dy:dy + H, dx:dx + W]


def _frame(points: np.ndarray, visible: np.ndarray, rng: np.random.Generator, noise: float = 3.0,
           radius: float = RADIUS) -> np.ndarray:
    """Anti-aliased discs (coverage clip(R + 0.5 - d, 0, 1)) on a noisy grey background."""
    img = np.full((H, W, 3), 118.0, np.float32)
    for m in np.flatnonzero(visible):
        x, y = points[m]
        x0, x1 = int(max(0, x - radius - 2)), int(min(W, x + radius + 3))
        y0, y1 = int(max(0, y - radius - 2)), int(min(H, y + radius + 3))
        yy, xx = np.mgrid[y0:y1, x0:x1]
        cov = np.clip(radius + 0.5 - np.hypot(xx - x, yy - y), 0, 1)[..., None]
        img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - cov) + np.asarray(MARKER_COLORS_BGR[m], float) * cov
    img += noise * _noise(rng)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _clip(path, points: np.ndarray, visible: np.ndarray | None = None, seed: int = 0, fps: float = 30.0):
    rng = np.random.default_rng(seed)
    vis = np.ones(points.shape[:2], bool) if visible is None else visible
    video.write_video(path, (_frame(p, v, rng) for p, v in zip(points, vis)), fps)
    return path


@pytest.fixture(scope="module")
def moving(tmp_path_factory):
    """40 frames of 12 moving markers; right_wrist hidden in frames 15..22 (8 frames)."""
    n = 40
    pts = _paths(n, seed=7)
    vis = np.ones((n, N_MARKERS), bool)
    vis[15:23, MARKER_NAMES.index("right_wrist")] = False
    path = _clip(tmp_path_factory.mktemp("clip") / "moving.mp4", pts, vis, seed=1)
    return path, pts, vis, track_video(path)


# ----------------------------------------------------------------------------- detection


@pytest.mark.parametrize("noise_seed", [0, 1])
def test_window_detection_is_subpixel_through_mp4(tmp_path, noise_seed):
    rng = np.random.default_rng(noise_seed)
    pts = np.stack([_layout(rng) for _ in range(6)])
    path = _clip(tmp_path / "still.mp4", pts, seed=noise_seed)
    frames = list(video.iter_frames(path))
    model = detect.estimate_color_model(frames[0])
    err = []
    for f, p in zip(frames, pts):
        guess = p + rng.uniform(-3, 3, p.shape)        # windows off-centre, as a prediction would be
        res = detect.detect_in_windows(f, guess, np.arange(N_MARKERS), 12, model)
        err.append(np.hypot(*(res.centers - p).T))
        # area: the sum of coverage of a disc is pi R^2 (+ pi/12); the floor trims the rim a little
        assert np.all((res.area > 0.7 * np.pi * RADIUS**2) & (res.area < 1.2 * np.pi * RADIUS**2))
    err = np.concatenate(err)
    assert np.median(err) < 0.15 and err.max() < 0.5


@pytest.mark.parametrize("half, step", [(12, 1), (90, 3), (7, 3), (40, 6)])
def test_compiled_window_measurement_matches_reference(tmp_path, half, step):
    # the numba kernel and the naive reference (tests/_reference_tracking.py), on real mp4 frames, windows
    # partly outside the frame and empty (NaN centres, windows away from every marker)
    rng = np.random.default_rng(half)
    pts = np.stack([_layout(rng) for _ in range(3)])
    frames = list(video.iter_frames(_clip(tmp_path / "still.mp4", pts, seed=half)))
    model = detect.estimate_color_model(frames[0])
    for f, p in zip(frames, pts):
        centres = np.concatenate([p + rng.uniform(-3, 3, p.shape), rng.uniform(-15, [W + 15, H + 15], (6, 2)), [[np.nan, 5.0]]])
        markers = np.concatenate([np.arange(N_MARKERS), rng.integers(0, N_MARKERS, 7)])
        a = detect.detect_in_windows(f, centres, markers, half, model, step=step)
        b = reference.detect_in_windows(f, centres, markers, half, model, step=step)
        np.testing.assert_array_equal(np.isnan(a.centers), np.isnan(b.centers))
        np.testing.assert_array_equal(a.clipped, b.clipped)
        np.testing.assert_allclose(a.centers, b.centers, rtol=0, atol=1e-4)
        np.testing.assert_allclose(a.area, b.area, rtol=1e-5, atol=1e-6)
        assert np.isfinite(a.centers[:N_MARKERS]).all() and np.isnan(a.centers[-1]).all()


def test_window_measurement_follows_the_model_when_it_changes(tmp_path):
    # detect_in_windows keeps the kernel bound to the last model's arrays: alternating models (another noise
    # floor and hue band) must give each model's own measurement, as the naive reference computes it
    rng = np.random.default_rng(7)
    pts = _layout(rng)[None]
    f = next(iter(video.iter_frames(_clip(tmp_path / "still.mp4", pts, seed=7))))
    base = detect.estimate_color_model(f)
    other = detect.ColorModel(floor=base.floor + 25.0, hue_tol_deg=base.hue_tol_deg / 2)
    centres, markers = pts[0] + rng.uniform(-2, 2, pts[0].shape), np.arange(N_MARKERS)
    areas = {}
    for model in (base, other, base, other):
        a = detect.detect_in_windows(f, centres, markers, 12, model)
        b = reference.detect_in_windows(f, centres, markers, 12, model)
        np.testing.assert_allclose(a.area, b.area, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(a.centers, b.centers, rtol=0, atol=1e-4)
        areas.setdefault(id(model), []).append(a.area)
    assert not np.allclose(areas[id(base)][0], areas[id(other)][0])   # the two models do measure differently
    np.testing.assert_array_equal(areas[id(base)][0], areas[id(base)][1])


@pytest.mark.parametrize("step", [1, 3])
def test_compiled_coarse_peaks_match_reference(tmp_path, step):
    rng = np.random.default_rng(step)
    pts = np.stack([_layout(rng) for _ in range(2)])
    frames = list(video.iter_frames(_clip(tmp_path / "still.mp4", pts, seed=step)))
    model = detect.estimate_color_model(frames[0])
    for f, p in zip(frames, pts):
        for region in (None, (40, 30, 200, 180)):
            ca, sa = detect.coarse_peaks(f, np.arange(N_MARKERS), model, step=step, region=region)
            cb, sb = reference.coarse_peaks(f, np.arange(N_MARKERS), model, step=step, region=region)
            np.testing.assert_array_equal(ca, cb)
            np.testing.assert_allclose(sa, sb, rtol=1e-5)
            # whole frame: every marker's peak lies on its disc
            if region is None:
                assert np.all(np.hypot(*(ca - p).T) <= RADIUS + step)


def test_full_frame_search_finds_every_marker_by_colour(tmp_path, rng):
    pts = _layout(rng)[None]
    f = list(video.iter_frames(_clip(tmp_path / "one.mp4", pts)))[0]
    model = detect.estimate_color_model(f)
    for stride in (1, 2):
        blobs = detect.detect_full_frame(f, range(N_MARKERS), model, stride=stride)
        for m in range(N_MARKERS):
            # the marker is the largest blob of its hue; compression leaves at most specks beside others
            assert blobs[m] and all(b.area < 0.1 * blobs[m][0].area for b in blobs[m][1:])
            assert np.hypot(*(np.array(blobs[m][0].center) - pts[0, m])) < 1.0 + stride


def test_projection_matches_hsv_hue():
    # the chroma angle used for the weights is the HSV hue at the marker colours
    bgr = np.asarray(MARKER_COLORS_BGR, np.uint8)[None]
    hue = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)[0, :, 0].astype(float) * 2
    # each colour weighs only for its own marker: a 5 x 5 patch of every pure colour on grey (no chroma),
    # measured for every marker in a window covering just that patch
    strip = np.full((7, 7 * N_MARKERS, 3), 118, np.uint8)
    for k in range(N_MARKERS):
        strip[1:6, 7 * k + 1:7 * k + 6] = bgr[0, k]
    colour, marker = np.divmod(np.arange(N_MARKERS * N_MARKERS), N_MARKERS)
    centres = np.stack([7.0 * colour + 3, np.full(colour.size, 3.0)], axis=1)
    res = detect.detect_in_windows(strip, centres, marker, 2, detect.ColorModel())
    assert np.all((res.area > 0).reshape(N_MARKERS, N_MARKERS) == np.eye(N_MARKERS, dtype=bool))
    from vision_motion.markers import MARKER_HUES_DEG

    assert np.allclose(np.minimum(np.abs(hue - MARKER_HUES_DEG), 360 - np.abs(hue - MARKER_HUES_DEG)), 0, atol=2)


# ----------------------------------------------------------------------------- tracking


def test_tracking_error_bounds_and_identity(moving):
    _, pts, vis, traj = moving
    assert traj.points.shape == pts.shape and traj.frame_size == (W, H) and traj.fps == pytest.approx(30)
    both = traj.visible & vis
    assert both.sum() >= 0.97 * vis.sum()
    err = np.hypot(*(traj.points - pts).transpose(2, 0, 1))
    assert np.median(err[both]) < 0.2 and np.percentile(err[both], 99) < 0.6
    # identity: every tracked marker is nearest to its own true position
    d = np.linalg.norm(traj.points[:, :, None, :] - pts[:, None, :, :], axis=-1)
    nearest = np.nanargmin(np.where(traj.visible[:, :, None], d, np.inf), axis=2)
    assert np.all(nearest[traj.visible] == np.nonzero(traj.visible)[1])
    assert np.isnan(traj.points[~traj.visible]).all()


def test_occlusion_is_not_visible_and_filled_within_bounds(moving):
    _, pts, vis, traj = moving
    m = MARKER_NAMES.index("right_wrist")
    assert not traj.visible[15:23, m].any()
    assert traj.visible[:15, m].all() and traj.visible[23:, m].all()
    filled = fill_gaps(traj)
    assert filled.filled[15:23, m].all() and filled.filled.sum() == (~traj.visible).sum()
    rms = np.sqrt(np.mean(np.sum((filled.points[15:23, m] - pts[15:23, m]) ** 2, axis=-1)))
    assert rms < 1.0
    np.testing.assert_array_equal(filled.visible, traj.visible)


def test_reacquires_a_marker_that_reappears_elsewhere(tmp_path):
    n = 45
    pts = _paths(n, seed=3)
    m = MARKER_NAMES.index("left_knee")
    pts[25:, m] += (30.0, -20.0)                    # comes back at a new place
    vis = np.ones((n, N_MARKERS), bool)
    vis[12:25, m] = False                           # longer than coast_frames: the track is lost
    traj = track_video(_clip(tmp_path / "re.mp4", pts, vis, seed=2))
    assert not traj.visible[12:25, m].any()
    every = tracker.TrackerOptions().reacquire_every
    assert traj.visible[25 + every:, m].all()
    err = np.hypot(*(traj.points[traj.visible[:, m], m] - pts[traj.visible[:, m], m]).T)
    assert err.max() < 0.6
    assert traj.meta["markers"]["left_knee"]["reacquired"] >= 1


def test_marker_absent_in_first_frame_is_found_later(tmp_path):
    n = 30
    pts = _paths(n, seed=4)
    vis = np.ones((n, N_MARKERS), bool)
    vis[:6, 0] = False
    traj = track_video(_clip(tmp_path / "late.mp4", pts, vis, seed=3))
    every = tracker.TrackerOptions().reacquire_every
    assert not traj.visible[:6, 0].any() and traj.visible[6 + every:, 0].all()


def test_lucas_kanade_bridges_a_partly_covered_marker(tmp_path):
    n = 30
    pts = _paths(n, seed=5)
    rng = np.random.default_rng(0)
    frames = [_frame(p, np.ones(N_MARKERS, bool), rng) for p in pts]
    m = 4
    x, y = np.rint(pts[14, m]).astype(int)
    frames[14][y - 6:y + 7, x + 2:x + 7] = 118   # cover the right part of the disc (grey patch)
    path = tmp_path / "lk.mp4"
    video.write_video(path, frames, 30)
    without = track_video(path)
    assert not without.visible[14, m] and np.isnan(without.points[14, m]).all()
    with_lk = track_video(path, use_lk=True)
    # bridged: a position, flagged as filled, not visible; everything else as without LK
    assert not with_lk.visible[14, m] and with_lk.filled[14, m] and with_lk.filled.sum() == 1
    assert with_lk.meta["markers"][MARKER_NAMES[m]]["lk_frames"] == 1
    assert np.hypot(*(with_lk.points[14, m] - pts[14, m])) < 2.0
    np.testing.assert_array_equal(with_lk.visible, without.visible)


def test_small_markers_are_tracked(tmp_path):
    # 2-pixel markers: their measured area is noisy after chroma subsampling, the size test widens
    n = 25
    pts = _paths(n, seed=8)
    rng = np.random.default_rng(2)
    path = tmp_path / "small.mp4"
    video.write_video(path, (_frame(p, np.ones(N_MARKERS, bool), rng, radius=2.0) for p in pts), 30)
    traj = track_video(path)
    assert traj.visible.mean() > 0.97
    err = np.hypot(*(traj.points - pts).transpose(2, 0, 1))[traj.visible]
    assert np.median(err) < 0.3 and err.max() < 1.0


def test_compiled_tracker_matches_reference(moving, monkeypatch):
    # the compiled window measurement, region search and per-frame update against the naive reference
    # (tests/_reference_tracking.py), on a clip with a hidden marker (search, loss and re-acquisition)
    path, _, _, compiled = moving
    calls = {"detect_in_windows": 0, "coarse_peaks": 0, "judge_and_update": 0}

    def counted(name):
        def run(*args, **kwargs):
            calls[name] += 1
            return getattr(reference, name)(*args, **kwargs)
        return run

    monkeypatch.setattr(detect, "detect_in_windows", counted("detect_in_windows"))
    monkeypatch.setattr(detect, "coarse_peaks", counted("coarse_peaks"))
    monkeypatch.setattr(tracker, "_update_kernel", lambda: counted("judge_and_update"))
    reference_run = track_video(path)
    assert min(calls.values()) > 0, calls          # every hot loop ran on the reference
    np.testing.assert_array_equal(compiled.visible, reference_run.visible)
    np.testing.assert_allclose(compiled.points, reference_run.points, rtol=0, atol=1e-4)
    assert compiled.meta["markers"] == reference_run.meta["markers"]


def test_compiled_update_matches_reference():
    # the per-frame judging and update on random states: some markers lost, some missed for a few frames,
    # some measured areas implausible
    rng = np.random.default_rng(11)
    n = N_MARKERS
    for trial in range(20):
        state, idx, cen, area, typical = reference.random_update_inputs(rng, n)
        results = []
        for update in (tracker._update_kernel(), reference.judge_and_update):
            st = tracker._State(*(a.copy() for a in state))
            reacquired = np.zeros(n, np.int64)
            out = np.full((n, 2), np.nan)
            vis = np.zeros(n, bool)
            ratio, good, back = update(st, idx, cen, area, typical, 0.85, 1.25, 0.1, reacquired, out, vis)
            results.append((ratio, good, back, st, reacquired, out, vis))
        (ra, ga, ba, sa, qa, oa, va), (rb, gb, bb, sb, qb, ob, vb) = results
        np.testing.assert_allclose(ra, rb, rtol=1e-12)
        np.testing.assert_array_equal(ga, gb)
        assert ba == bb and np.array_equal(qa, qb) and np.array_equal(va, vb)
        np.testing.assert_allclose(oa, ob, rtol=1e-12)
        for name, x, y in zip(tracker._State._fields, sa, sb):
            np.testing.assert_allclose(x, y, rtol=1e-12, err_msg=name)


@pytest.mark.parametrize("threads", [None, 1])
def test_open_video_matches_plain_reader(moving, threads):
    path = moving[0]
    a = list(video.iter_frames(path))
    info, frames = video.open_video(path, decoder_threads=threads)
    b = list(frames)
    assert len(a) == len(b) == info.n_frames and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert (info.width, info.height) == (W, H) and info.fps == pytest.approx(30)
    _, gen = video.open_video(path)
    next(gen)
    gen.close()                                    # stopping early releases the capture


# ----------------------------------------------------------------------------- bad input


def _write(path, data: bytes):
    path.write_bytes(data)
    return path


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"video: expected an existing video file, got .*nope\.mp4"):
        track_video(tmp_path / "nope.mp4")


def test_empty_file(tmp_path):
    with pytest.raises(InputError, match=r"video: expected a non-empty video file, got .*\(0 bytes\)"):
        track_video(_write(tmp_path / "e.mp4", b""))


def test_random_bytes(tmp_path):
    data = np.random.default_rng(0).integers(0, 256, 5000, dtype=np.uint8).tobytes()
    with pytest.raises(InputError, match=r"video: expected a video file OpenCV can decode"):
        track_video(_write(tmp_path / "r.mp4", data))


def test_image_renamed_mp4(tmp_path):
    ok, png = cv2.imencode(".png", np.zeros((40, 50, 3), np.uint8))
    with pytest.raises(InputError, match=r"video: expected a video file, got a PNG image"):
        track_video(_write(tmp_path / "i.mp4", png.tobytes()))


def _mdat_span(data: bytes) -> tuple[int, int]:
    i, j = data.find(b"mdat"), data.find(b"moov")
    assert 0 < i < j
    return i + 4, j - 8


def test_zero_frames(tmp_path, moving):
    data = bytearray(moving[0].read_bytes())
    a, b = _mdat_span(data)
    data[a:b] = bytes(b - a)                       # header intact, no decodable frame
    with pytest.raises(InputError, match=r"video: expected a video with at least one decodable frame"):
        track_video(_write(tmp_path / "z.mp4", bytes(data)))


def test_truncated_video_says_how_many_frames(tmp_path, moving):
    data = bytearray(moving[0].read_bytes())
    a, b = _mdat_span(data)
    cut = a + (b - a) // 2
    data[cut:b] = bytes(b - cut)                   # second half of the frames destroyed
    with pytest.raises(InputError, match=r"video: expected 40 frames \(as its header says\), got \d+ decodable frames"):
        track_video(_write(tmp_path / "t.mp4", bytes(data)))


def test_fewer_than_all_markers_names_the_missing(tmp_path):
    n = 12
    vis = np.ones((n, N_MARKERS), bool)
    vis[:, [3, 9]] = False
    path = _clip(tmp_path / "m.mp4", _paths(n, 1), vis)
    with pytest.raises(InputError, match=rf"video: expected all {N_MARKERS} coloured markers of the protocol, got {N_MARKERS - 2} "
                                         rf".*missing in all {n} frames: left_elbow, right_knee\."):
        track_video(path)
    # accepted on request, the missing markers stay NaN
    traj = track_video(path, min_fraction_visible=0)
    assert np.isnan(traj.points[:, [3, 9]]).all() and traj.visible[:, [0, 1, 2]].all()


def test_marker_missing_in_most_frames(tmp_path):
    n = 20
    vis = np.ones((n, N_MARKERS), bool)
    vis[3:15, 5] = False
    with pytest.raises(InputError, match=r"video: expected every marker visible in at least 50% of the frames, "
                                         rf"got left_wrist missing in 12 of {n} frames"):
        track_video(_clip(tmp_path / "h.mp4", _paths(n, 2), vis))


def test_absurd_frame_size(tmp_path, moving, monkeypatch):
    monkeypatch.setattr(video, "MAX_FRAME_PIXELS", 100 * 100)
    with pytest.raises(InputError, match=r"video: expected frames of at most 10000 pixels, got 320x240"):
        track_video(moving[0])


@pytest.mark.parametrize("options, pattern", [
    ({"windw": 3}, r"options: expected keyword options among window, .*got 'windw'"),
    ({"visible_area": (1.2, 1.5)}, r"visible_area: expected a range \(low, high\) with low < 1 < high"),
    ({"reacquire_every": 0}, r"reacquire_every: expected a value in \[1, inf\]"),
])
def test_bad_options(moving, options, pattern):
    with pytest.raises(InputError, match=pattern):
        track_video(moving[0], **options)


# ----------------------------------------------------------------------------- CLI


def test_cli_track_round_trip(moving, tmp_path, capsys):
    path, pts, vis, traj = moving
    out = tmp_path / "moving.tracks.npz"
    assert main(["track", str(path), "-o", str(out), "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["frames"] == len(pts) and doc["frame_size"] == [W, H] and doc["fps"] == pytest.approx(30)
    assert set(doc["markers"]) == set(MARKER_NAMES)
    assert doc["markers"]["right_wrist"]["longest_gap"] == 8
    assert doc["markers"]["right_wrist"]["fraction_visible"] == pytest.approx(1 - 8 / len(pts))
    loaded = containers.load(out, "trajectories")
    expect = fill_gaps(traj)
    np.testing.assert_allclose(loaded.points, expect.points)
    np.testing.assert_array_equal(loaded.filled, expect.filled)
    np.testing.assert_array_equal(loaded.visible, traj.visible)
    assert not np.isnan(loaded.points).any()
    # --no-fill keeps the gaps
    out2 = tmp_path / "raw.tracks.npz"
    assert main(["track", str(path), "-o", str(out2), "--no-fill", "--quiet"]) == 0
    raw = containers.load(out2, "trajectories")
    assert np.isnan(raw.points[15:23, MARKER_NAMES.index("right_wrist")]).all() and not raw.filled.any()


def test_cli_default_output_and_bad_output_name(moving, tmp_path, capsys):
    import shutil

    clip = shutil.copy(moving[0], tmp_path / "walk.mp4")
    assert main(["track", str(clip), "--quiet"]) == 0
    assert (tmp_path / "walk.tracks.npz").is_file()
    assert main(["track", str(clip), "-o", str(tmp_path / "walk.txt")]) == 2
    assert "error: --output: expected a file name ending in .npz, got '" in capsys.readouterr().err
    assert not (tmp_path / "walk.txt").exists()


def test_lazy_top_level_export(moving):
    import vision_motion

    traj = vision_motion.track_video(moving[0])
    np.testing.assert_array_equal(traj.visible, moving[3].visible)


def test_cli_bad_input_exit_2_and_no_output(tmp_path, capsys):
    bad = _write(tmp_path / "bad.mp4", b"not a video at all" * 50)
    out = tmp_path / "bad.tracks.npz"
    assert main(["track", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: video: expected a video file OpenCV can decode") and err.count("\n") == 1
    assert sorted(os.listdir(tmp_path)) == ["bad.mp4"]


def test_track_cli_eye_level_side_view_reconstructs_far_shoulder(tmp_path):
    """At azimuth 0, elevation 0 the far (left) shoulder is never seen; track rebuilds it from its partner."""
    import vision_motion as vm
    from vision_motion import cli
    from vision_motion.markers import MARKER_INDEX

    clip = tmp_path / "side.mp4"
    vm.render_clip(clip, "walk", azimuth=0.0, elevation=0.0, cycles=2.5, size=(320, 240), seed=3)
    out = tmp_path / "side.tracks.npz"
    assert cli.main(["track", str(clip), "-o", str(out), "--quiet"]) == 0
    traj = vm.load(out, "trajectories")
    ls = MARKER_INDEX["left_shoulder"]
    assert not traj.visible[:, ls].any() and traj.filled[:, ls].all()
    truth = np.load(tmp_path / "side.truth.npz")["points2d"]
    err = np.linalg.norm(traj.points[:, ls] - truth[:, ls], axis=-1)
    assert np.sqrt((err**2).mean()) < 3.0  # px, at 320x240


def test_load_kernels_names_every_kernel_the_tracker_calls():
    """KERNELS (what batch.warm_up loads before forking) lists every compiled function the tracking code calls."""
    import re
    from pathlib import Path

    from vision_motion._compiled import compiled
    from vision_motion.tracking import detect

    src = "".join(p.read_text() for p in Path(detect.__file__).parent.glob("*.py"))
    called = set(re.findall(r'_kernel\("(\w+)"\)', src))
    assert called and called == set(detect.KERNELS)
    detect.load_kernels()
    assert all(callable(compiled("tracking._kernel", name)) for name in detect.KERNELS)
