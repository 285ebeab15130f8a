"""Tests of vision_motion.preprocess against the synthetic walker's ground truth."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import SHARED_MOCAP

from vision_motion import periodic
from vision_motion import preprocess as pp
from vision_motion.camera import frame_camera, parallel_project
from vision_motion.containers import N_STEPS, Pattern, Trajectories, load, save
from vision_motion.errors import InputError
from vision_motion.markers import HEAD, HIP, LEFT_ANKLE, MARKER_INDEX, MIRROR_INDEX, N_MARKERS, RIGHT_ANKLE
from vision_motion.bvh import rotate_yaw
from vision_motion.walker import simulate_walker, walker_pattern

FPS = 30.0
PX_PER_M = 200.0


def walker_tracks(style="walk", *, cycles=2.5, start_phase=0.0, seed=3, direction=0.0, elevation=0.0, reverse=False,
                  translate=True, perspective=False, noise=0.2, march=0.0, rng=0, fps=FPS):
    """Trajectories (pixels, y down, noisy) of the walker; returns (traj, motion).

    ``direction`` turns the walker toward the camera (for the parallel camera the
    same as azimuth); ``reverse`` makes it walk right to left at that angle.
    """
    mo = simulate_walker(style, cycles=cycles, fps=fps, start_phase=start_phase, random_state=seed,
                         march_degree=march, translate=translate)
    joints = rotate_yaw(mo.joints3d, direction - 180.0 if reverse else -direction)
    if perspective:
        px, _ = frame_camera(joints, 640, 480, elevation=elevation).project(joints)
    else:
        p2 = parallel_project(joints, elevation=elevation)
        px = np.stack([320.0 + PX_PER_M * p2[..., 0], 420.0 - PX_PER_M * p2[..., 1]], axis=-1)
    px = px + np.random.default_rng(rng).normal(0.0, noise, px.shape)
    return Trajectories(px, np.ones(px.shape[:2], bool), fps, frame_size=(640, 480)), mo


def rms(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def circ(a: float, b: float) -> float:
    """Circular distance of two phases (cycles)."""
    d = (a - b) % 1.0
    return min(d, 1.0 - d)


# ----------------------------------------------------------------------------- steps 1-3


def test_to_y_up_and_hip_centre(rng):
    pts = rng.normal(size=(7, N_MARKERS, 2)) * 50 + 100
    up = pp.to_y_up(pts)
    np.testing.assert_array_equal(up[..., 0], pts[..., 0])
    np.testing.assert_array_equal(up[..., 1], -pts[..., 1])
    centred, hip = pp.hip_centre(up)
    np.testing.assert_array_equal(centred[:, HIP], 0.0)
    np.testing.assert_allclose(centred + hip[:, None, :], up)
    np.testing.assert_array_equal(hip, up[:, HIP])


def test_mirror_swaps_sides_and_negates_x(rng):
    pts = rng.normal(size=(5, N_MARKERS, 2))
    m = pp.mirror(pts)
    li, ri = MARKER_INDEX["left_knee"], MARKER_INDEX["right_knee"]
    np.testing.assert_array_equal(m[:, li, 0], -pts[:, ri, 0])
    np.testing.assert_array_equal(m[:, li, 1], pts[:, ri, 1])
    np.testing.assert_array_equal(m[:, HEAD], pts[:, HEAD] * [-1, 1])
    np.testing.assert_array_equal(pp.mirror(m), pts)
    np.testing.assert_array_equal(m[..., list(MIRROR_INDEX), :] * [-1, 1], pts)


# ----------------------------------------------------------------------------- period


@pytest.mark.parametrize("style", ["walk", "run", "limp"])
@pytest.mark.parametrize("start_phase", [0.0, 0.63])
def test_estimate_period_any_start_frame(style, start_phase):
    traj, mo = walker_tracks(style, start_phase=start_phase, direction=20.0, elevation=10.0)
    est = pp.estimate_period(traj)
    assert abs(est / mo.period_frames - 1) <= 0.005
    coarse = pp.estimate_period(traj.points, traj.fps, refine=False)  # parabolic NSDF peak alone
    assert abs(coarse / mo.period_frames - 1) <= 0.02


def test_period_is_the_full_cycle_not_one_step():
    """The ankle-to-ankle distance repeats every step; the estimate must still be left + right step."""
    traj, mo = walker_tracks("walk", cycles=3.0, noise=0.0)
    d = np.linalg.norm(traj.points[:, LEFT_ANKLE] - traj.points[:, RIGHT_ANKLE], axis=1)
    d = d - d.mean()
    half = int(round(mo.period_frames / 2))
    r_half = np.dot(d[:-half], d[half:]) / np.sqrt(np.dot(d[:-half], d[:-half]) * np.dot(d[half:], d[half:]))
    assert r_half > 0.8  # the trap exists: one step looks like a period of the ankle distance
    assert abs(pp.estimate_period(traj) / mo.period_frames - 1) <= 0.005


def test_estimate_period_from_array_equals_trajectories():
    traj, _ = walker_tracks("run")
    assert pp.estimate_period(traj.points, FPS) == pytest.approx(pp.estimate_period(traj), abs=1e-9)


# ----------------------------------------------------------------------------- scale and Fourier fit


def test_fit_scale_recovers_linear_trend_under_periodic_bob():
    n, period = 90, 30.0
    t = np.arange(n, dtype=float)
    a_true, b_true = 80.0, 0.3
    d = (a_true + b_true * (t - t.mean())) * (1 + 0.05 * np.cos(2 * np.pi * t / period) + 0.02 * np.sin(4 * np.pi * t / period))
    pts = np.zeros((n, N_MARKERS, 2))
    pts[:, HEAD, 1] = d
    scale, a, b = pp.fit_scale(pts, period)
    assert a == pytest.approx(a_true, rel=1e-3)
    assert b == pytest.approx(b_true, rel=1e-2)
    np.testing.assert_allclose(scale, a + b * (t - t.mean()))


def test_scale_normalisation_walker_approaching_camera(monkeypatch):
    """Walking toward the camera the image grows; the pattern keeps a mean hip-head distance of 1."""
    from vision_motion import camera

    monkeypatch.setattr(camera, "DISTANCE_PER_EXTENT", 2.5)   # a near camera: the figure grows by > 10 %
    traj, mo = walker_tracks("walk", cycles=3.0, direction=45.0, perspective=True, noise=0.1)
    d = np.linalg.norm(traj.points[:, HEAD] - traj.points[:, HIP], axis=1)
    n = int(mo.period_frames)
    assert d[-n:].mean() / d[:n].mean() > 1.1  # the subject really approaches
    pat = pp.make_pattern(traj)
    assert pat.meta["scale_change"] > 0.1
    hh = np.linalg.norm(pat.points[:-1, HEAD], axis=1)
    assert hh.mean() == pytest.approx(1.0, abs=0.01)
    truth = walker_pattern("walk", azimuth=45.0, random_state=3)
    assert rms(pat.points, truth.points) <= 0.02


def test_fit_fourier_recovers_known_series(rng):
    n, period, order = 75, 23.7, 3
    t = np.arange(n, dtype=float)
    coef = rng.normal(size=(2 * order + 1, N_MARKERS, 2))
    drift = rng.normal(size=(N_MARKERS, 2)) * 0.01
    clean = np.tensordot(periodic.fourier_basis(t / period, order), coef, axes=(1, 0)) + (t - t.mean())[:, None, None] * drift
    fit = pp.fit_fourier(clean, period, order)
    np.testing.assert_allclose(fit.coef, coef, atol=1e-9)
    np.testing.assert_allclose(fit.drift, drift, atol=1e-11)
    np.testing.assert_allclose(fit.at_frames(t), clean, atol=1e-9)
    assert fit.residual < 1e-9
    sigma = 0.05
    noisy = pp.fit_fourier(clean + rng.normal(0, sigma, clean.shape), period, order)
    dof = np.sqrt((n - (2 * order + 2)) / n)
    assert noisy.residual == pytest.approx(sigma * dof, rel=0.1)


def test_fit_fourier_weights_discount_bad_samples(rng):
    n, period, order = 80, 26.0, 3
    t = np.arange(n, dtype=float)
    coef = rng.normal(size=(2 * order + 1, N_MARKERS, 2))
    clean = np.tensordot(periodic.fourier_basis(t / period, order), coef, axes=(1, 0))
    bad = clean.copy()
    bad[30:40, 3] += 5.0  # a badly interpolated gap of one marker
    w = np.ones((n, N_MARKERS))
    w[30:40, 3] = 1e-6
    np.testing.assert_allclose(pp.fit_fourier(bad, period, order, weights=w, drift=False).coef, coef, atol=1e-4)
    assert np.abs(pp.fit_fourier(bad, period, order, drift=False).coef[:, 3] - coef[:, 3]).max() > 0.1
    np.testing.assert_allclose(pp.fit_fourier(clean, period, order, weights=w).coef,
                               pp.fit_fourier(clean, period, order).coef, atol=1e-9)
    with pytest.raises(InputError, match=rf"weights: expected positive weights, got {N_MARKERS} weights <= 0\. Give hidden samples a small positive weight\."):
        pp.fit_fourier(clean, period, order, weights=np.where(np.arange(n)[:, None] == 0, 0.0, w))


@pytest.mark.parametrize("order", [2, 6])
def test_fit_fourier_matches_lstsq(order, rng):
    x = rng.normal(size=(40, N_MARKERS, 2))
    fit = pp.fit_fourier(x, 17.0, order, drift=False)
    t = np.arange(40.0)
    cols = [np.ones(40)] + [np.cos(2 * np.pi * k * t / 17) for k in range(1, order + 1)] + \
        [np.sin(2 * np.pi * k * t / 17) for k in range(1, order + 1)]
    coef, *_ = np.linalg.lstsq(np.stack(cols, 1), x.reshape(40, -1), rcond=None)
    np.testing.assert_allclose(fit.coef.reshape(len(cols), -1), coef, atol=1e-10)
    np.testing.assert_array_equal(fit.drift, 0.0)


# ----------------------------------------------------------------------------- walking sense


@pytest.mark.parametrize("translate", [True, False])
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("style", ["walk", "run"])
def test_walking_sense_from_travel_or_body(style, translate, reverse):
    traj, _ = walker_tracks(style, translate=translate, reverse=reverse, direction=25.0, elevation=10.0)
    pat = pp.make_pattern(traj)
    assert pat.meta["mirrored"] is reverse
    assert pat.meta["facing_source"] == ("travel" if translate else "body")
    assert np.sign(pat.meta["body_facing"]) == (-1 if reverse else 1)


# ----------------------------------------------------------------------------- whole chain vs the generator


@pytest.mark.parametrize("style,march", [("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.45), ("march", 1.0)])
@pytest.mark.parametrize("direction,elevation", [(0.0, 0.0), (45.0, -25.0), (-45.0, 25.0)])
def test_pattern_matches_walker_pattern(style, march, direction, elevation):
    traj, _ = walker_tracks(style, march=march, direction=direction, elevation=elevation, start_phase=0.2)
    pat = pp.make_pattern(traj)
    truth = walker_pattern(style, march_degree=march, azimuth=direction, elevation=elevation, random_state=3)
    assert pat.points.shape == (N_STEPS, N_MARKERS, 2)
    assert rms(pat.points, truth.points) <= 0.02
    assert circ(pat.meta["start_phase"], -0.2) <= 0.01  # phase 0 of the walker, limp and march included
    np.testing.assert_array_equal(pat.points[-1], pat.points[0])
    np.testing.assert_array_equal(pat.points[:, HIP], 0.0)


def test_perspective_clip_matches_parallel_pattern():
    traj, _ = walker_tracks("walk", direction=30.0, elevation=10.0, perspective=True, cycles=3.0)
    pat = pp.make_pattern(traj)
    truth = walker_pattern("walk", azimuth=30.0, elevation=10.0, random_state=3)
    assert rms(pat.points, truth.points) <= 0.02


@pytest.mark.parametrize("style", ["walk", "limp", "march"])
def test_start_frame_invariance(style):
    march = 0.7 if style == "march" else 0.0
    pats = [pp.make_pattern(walker_tracks(style, march=march, start_phase=s, direction=15.0, rng=i)[0])
            for i, s in enumerate((0.0, 0.37, 0.81))]
    for p in pats[1:]:
        assert rms(p.points, pats[0].points) <= 0.02
    for p, s in zip(pats, (0.0, 0.37, 0.81)):
        assert circ(p.meta["start_phase"], -s) <= 0.01


@pytest.mark.parametrize("style", ["walk", "run", "march"])
@pytest.mark.parametrize("direction,elevation", [(0.0, 0.0), (30.0, 15.0)])
def test_mirror_invariance(style, direction, elevation):
    march = 0.5 if style == "march" else 0.0
    kw = dict(march=march, direction=direction, elevation=elevation)
    fwd = pp.make_pattern(walker_tracks(style, **kw)[0])
    back = pp.make_pattern(walker_tracks(style, reverse=True, rng=1, **kw)[0])
    assert not fwd.meta["mirrored"] and back.meta["mirrored"]
    assert rms(fwd.points, back.points) <= 0.02


def test_metadata_and_fourier_residual():
    traj, mo = walker_tracks("walk", cycles=3.0, noise=0.5)
    pat = pp.make_pattern(traj)
    m = pat.meta
    assert pat.period_s == pytest.approx(m["period_frames"] / FPS)
    assert m["fps"] == FPS and m["fourier_order"] == pp.DEFAULT_ORDER
    hh_px = PX_PER_M * np.linalg.norm(mo.joints3d[:, HEAD, :2] - mo.joints3d[:, HIP, :2], axis=1).mean()
    # the residual is the noise of (marker - hip): sqrt(2) x 0.5 px, in hip-head units, less the fitted dof
    dof = np.sqrt((traj.n_frames - (2 * pp.DEFAULT_ORDER + 2)) / traj.n_frames)
    assert m["fourier_residual"] == pytest.approx(np.sqrt(2) * 0.5 / hh_px * dof, rel=0.1)
    assert m["scale_px"] == pytest.approx(hh_px, rel=0.01)
    assert m["frames_used"] == [0, traj.n_frames - 1] and m["cycles_used"] == 3
    assert m["frames_used"][0] <= m["start_frame"] < m["frames_used"][0] + m["period_frames"]
    cycles_before = m["start_frame"] / m["period_frames"] - m["start_phase"]
    assert cycles_before == pytest.approx(round(cycles_before), abs=1e-9)
    json.dumps(m)


# ----------------------------------------------------------------------------- cycle selection


def test_auto_cycles_skip_a_start_up_phase():
    """Frames standing still before the walk fit no periodic motion and are left out."""
    traj, mo = walker_tracks("walk", cycles=3.0)
    n_still = 25
    still = np.repeat(traj.points[:1], n_still, axis=0) + np.random.default_rng(5).normal(0, 0.2, (n_still, N_MARKERS, 2))
    pts = np.concatenate([still, traj.points])
    padded = Trajectories(pts, np.ones(pts.shape[:2], bool), FPS)
    pat = pp.make_pattern(padded)
    first, last = pat.meta["frames_used"]
    assert first >= n_still - 2
    assert last - first >= 2 * mo.period_frames - 1
    assert rms(pat.points, walker_pattern("walk", random_state=3).points) <= 0.02


def test_cycles_int_and_all():
    traj, mo = walker_tracks("walk", cycles=2.5)
    one = pp.make_pattern(traj, cycles=1)
    first, last = one.meta["frames_used"]
    assert one.meta["cycles_used"] == 1 and abs(last - first - mo.period_frames) <= 1
    every = pp.make_pattern(traj, cycles="all")
    assert every.meta["frames_used"] == [0, traj.n_frames - 1]
    assert rms(one.points, every.points) <= 0.02


def _cycle_body(traj, order=pp.DEFAULT_ORDER):
    """What fit_cycle hands to select_cycles: the y-up, hip-centred, scale-normalised points and the period."""
    up = pp.to_y_up(traj.points)
    centred, _ = pp.hip_centre(up)
    period = pp.estimate_period(traj.points, traj.fps)
    scale, _, _ = pp.fit_scale(centred, period, order=order)
    return centred / scale[:, None, None], period


@pytest.mark.parametrize("cycles, style, noise", [(3.0, "walk", 0.0), (4.5, "limp", 0.3), (6.0, "run", 1.0), (8.0, "walk", 0.3),
                                                  (10.0, "run", 0.0)])
def test_select_cycles_equals_the_naive_reference(cycles, style, noise):
    """The running-sum screen with exact refits chooses the frames of refitting every window, weighted or not."""
    from _reference_preprocess import select_cycles_naive

    traj, _ = walker_tracks(style, cycles=cycles, noise=noise, seed=int(cycles) % 5)
    n_still = int(cycles) * 3  # a few frames standing still before the walk: the choice is not trivial
    still = np.repeat(traj.points[:1], n_still, axis=0) + np.random.default_rng(1).normal(0, 0.3, (n_still, N_MARKERS, 2))
    traj = Trajectories(np.concatenate([still, traj.points]), np.ones((traj.n_frames + n_still, N_MARKERS), bool), FPS)
    body, period = _cycle_body(traj)
    weights = np.where(np.random.default_rng(int(cycles * 2)).random(body.shape[:2]) < 0.1, pp.FILLED_WEIGHT, 1.0)
    for w in (None, weights):
        for max_cycles in (None, 4):
            got = pp.select_cycles(body, period, weights=w, max_cycles=max_cycles)
            assert got == select_cycles_naive(body, period, weights=w, max_cycles=max_cycles), (w is None, max_cycles)
        assert pp.select_cycles(body, period, 2, weights=w) == select_cycles_naive(body, period, 2, weights=w)


def test_window_scores_match_the_exact_fits(rng):
    """The screen's scores lie within their stated bound of the exact residuals."""
    traj, _ = walker_tracks("walk", cycles=6.0, noise=0.5)
    body, period = _cycle_body(traj)
    n = body.shape[0]
    starts = rng.integers(0, n - 70, 40)
    lengths = rng.integers(40, 70, 40)
    weights = np.where(rng.random(body.shape[:2]) < 0.2, pp.FILLED_WEIGHT, 1.0)
    for w in (None, weights):
        score, bound = pp.window_scores(body, period, pp.DEFAULT_ORDER, starts, lengths, w)
        exact = [periodic.fit_residual(body[s : s + m + 1], np.arange(s, s + m + 1, dtype=float), period, pp.DEFAULT_ORDER,
                                       None if w is None else w[s : s + m + 1]) for s, m in zip(starts, lengths)]
        assert np.all(np.abs(score - exact) <= 1e-3 * bound)  # the bound is far from tight


def test_max_cycles_bounds_the_auto_choice():
    traj, _ = walker_tracks("walk", cycles=6.0)
    assert pp.make_pattern(traj).meta["cycles_used"] == 6  # the default bound is above the clip
    pat = pp.make_pattern(traj, max_cycles=3)
    assert pat.meta["cycles_used"] == 3 and pp.make_pattern(traj, cycles=5, max_cycles=3).meta["cycles_used"] == 5
    assert pp.make_pattern(traj, max_cycles=None).meta == pp.make_pattern(traj).meta
    with pytest.raises(InputError, match="max_cycles"):
        pp.make_pattern(traj, max_cycles=0)


def test_fourier_order_parameter_and_low_order_bias():
    traj, _ = walker_tracks("limp", cycles=3.0, noise=0.0)
    truth = walker_pattern("limp", random_state=3).points
    err = {k: rms(pp.make_pattern(traj, order=k).points, truth) for k in (2, pp.DEFAULT_ORDER)}
    assert err[pp.DEFAULT_ORDER] < err[2] / 3  # the paper's order 2 misses the limp's kink
    assert pp.make_pattern(traj, order=3).meta["fourier_order"] == 3


def test_low_frame_rate_caps_the_order():
    traj, mo = walker_tracks("walk", cycles=4.0, fps=8.0)  # 9.2 frames per cycle carry at most 4 harmonics
    pat = pp.make_pattern(traj)
    assert pat.meta["fourier_order"] == int((mo.period_frames - 1) // 2) == 4
    assert abs(pat.meta["period_frames"] / mo.period_frames - 1) <= 0.005
    assert rms(pat.points, walker_pattern("walk", random_state=3).points) <= 0.02


# ----------------------------------------------------------------------------- phase alignment


def test_align_phase_with_own_reference():
    traj, _ = walker_tracks("walk", start_phase=0.3)
    ref = walker_pattern("walk", random_state=3)
    pat = pp.make_pattern(traj, reference=ref)
    assert pat.meta["alignment"] == "l2" and pat.meta["alignment_reference"] == 0
    assert circ(pat.meta["start_phase"], -0.3) <= 0.01
    assert rms(pat.points, ref.points) <= 0.02
    several = pp.make_pattern(traj, reference=[walker_pattern("run"), ref])
    assert several.meta["alignment_reference"] == 1


def test_align_phase_and_resample_on_a_fit():
    traj, _ = walker_tracks("run", noise=0.0, start_phase=0.6)
    body, _, _ = periodic.normalised_body(traj.points)
    fit = pp.fit_fourier(body, pp.estimate_period(traj), 6)
    res = pp.align_phase(fit, walker_pattern("run", random_state=3))
    assert circ(res.start_phase, -0.6) <= 0.01
    grid = pp.resample(fit, res.start_phase)
    direct = fit.at_phase(res.start_phase + np.linspace(0.0, 1.0, N_STEPS))
    keep = np.arange(N_MARKERS) != HIP
    np.testing.assert_allclose(grid[:, keep], direct[:, keep], atol=1e-12)
    np.testing.assert_array_equal(grid[-1], grid[0])


# ----------------------------------------------------------------------------- bad input


def test_short_clip_error():
    traj, mo = walker_tracks("walk", cycles=1.0)
    cycles = re.escape(f"{pp.MIN_CYCLES:g}")
    lo, hi = int(pp.PERIOD_RANGE_S[0] * FPS), int(pp.PERIOD_RANGE_S[1] * FPS)
    with pytest.raises(InputError, match=rf"traj: expected a clip of at least {cycles} gait cycles, got \d+ frames \(1\.\d\d s at 30 fps\).*Record at least 2 full gait cycles"):
        pp.make_pattern(traj)
    tiny = Trajectories(traj.points[:8], np.ones((8, N_MARKERS), bool), FPS)
    with pytest.raises(InputError, match=rf"got 8 frames \(0\.27 s at 30 fps\); periods of {lo}\.\.{hi} frames cannot be measured"):
        pp.estimate_period(tiny)


def test_non_periodic_clip_error():
    traj, _ = walker_tracks("walk", cycles=5.0)
    jitter = traj.points[:1] + np.random.default_rng(2).normal(0, 5.0, traj.points.shape)  # markers jitter, no gait
    lo, hi = int(pp.PERIOD_RANGE_S[0] * FPS), int(pp.PERIOD_RANGE_S[1] * FPS)
    with pytest.raises(InputError, match=rf"traj: expected a repeating gait cycle of {lo}\.\.{hi} frames \({pp.PERIOD_RANGE_S[0]:.2f}\.\.{pp.PERIOD_RANGE_S[1]:.2f} s\), "
                                         r"got none in \d+ frames .*best correlation -?\d\.\d\d < 0\.3\)\. Check the tracks"):
        pp.estimate_period(traj.replace(points=jitter))


def test_nan_error_points_to_fill_gaps():
    traj, _ = walker_tracks("walk")
    pts = np.array(traj.points)
    pts[10:13, MARKER_INDEX["left_knee"]] = np.nan
    holes = traj.replace(points=pts)
    with pytest.raises(InputError, match=r"traj\.points: expected no NaN values \(unfilled gaps\), got NaN in left_knee \(3 frames\)\. "
                                         r"Fill the gaps first with vision_motion\.gaps\.fill_gaps\(traj\), or run 'vision-motion track' without --no-fill\."):
        pp.make_pattern(holes)


def test_wrong_input_errors():
    with pytest.raises(InputError, match=rf"points: expected an array of shape \(n, {N_MARKERS}, 2\), got shape \(50, {N_MARKERS - 1}, 2\)"):
        pp.estimate_period(np.zeros((50, N_MARKERS - 1, 2)), FPS)
    with pytest.raises(InputError, match=r"traj: expected a vision_motion Trajectories, got ndarray"):
        pp.make_pattern(np.zeros((50, N_MARKERS, 2)))
    with pytest.raises(InputError, match=r"fps: expected the frame rate of the clip, got None"):
        pp.estimate_period(np.zeros((50, N_MARKERS, 2)))
    still = Trajectories(np.tile(np.arange(2 * N_MARKERS, dtype=float).reshape(1, N_MARKERS, 2), (60, 1, 1)),
                         np.ones((60, N_MARKERS), bool), FPS)
    with pytest.raises(InputError, match=r"traj: expected a moving subject"):
        pp.estimate_period(still)


def test_bad_parameters():
    traj, _ = walker_tracks("walk", cycles=2.5)
    with pytest.raises(InputError, match=r"cycles: expected at most 2 whole cycles in this clip"):
        pp.make_pattern(traj, cycles=3)
    with pytest.raises(InputError, match=r"cycles: expected 'auto', 'all' or a positive whole number, got 'some'"):
        pp.make_pattern(traj, cycles="some")
    with pytest.raises(InputError, match=r"order: expected a value in \[1, 32\], got 0"):
        pp.make_pattern(traj, order=0)
    with pytest.raises(InputError, match=r"order: expected at most 14 harmonics for 30 frames"):
        pp.fit_fourier(np.zeros((30, N_MARKERS, 2)), 20.0, 20)
    with pytest.raises(InputError, match=rf"reference: expected an array of shape \(n, {N_STEPS}, {N_MARKERS}, 2\)"):
        pp.make_pattern(traj, reference=np.zeros((20, N_MARKERS, 2)))


# ----------------------------------------------------------------------------- CLI


def test_cli_pattern_from_tracks(tmp_path, capsys):
    from vision_motion import cli

    traj, mo = walker_tracks("walk", cycles=3.0)
    src, out = tmp_path / "clip.tracks.npz", tmp_path / "clip.pattern.npz"
    save(src, traj)
    assert cli.main(["pattern", str(src), "-o", str(out), "--json", "--quiet"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["period_frames"] == pytest.approx(mo.period_frames, rel=0.005)
    assert info["period_s"] == pytest.approx(mo.period_frames / FPS, rel=0.005)
    assert info["mirrored"] is False and info["frames_used"] == [0, traj.n_frames - 1]
    assert "fourier_residual" in info
    pat = load(out, "pattern")
    assert isinstance(pat, Pattern)
    assert rms(pat.points, walker_pattern("walk", random_state=3).points) <= 0.02


def test_cli_pattern_bad_input_writes_nothing(tmp_path, capsys):
    from vision_motion import cli

    traj, _ = walker_tracks("walk", cycles=1.0)
    src, out = tmp_path / "short.tracks.npz", tmp_path / "short.pattern.npz"
    save(src, traj)
    assert cli.main(["pattern", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: traj: expected a clip of at least {pp.MIN_CYCLES:g} gait cycles") and err.count("\n") == 1
    assert not out.exists() and list(tmp_path.iterdir()) == [src]
    assert cli.main(["pattern", str(tmp_path / "missing.tracks.npz"), "-o", str(out)]) == 2
    assert "expected an existing NPZ file" in capsys.readouterr().err


# ----------------------------------------------------------------------------- real motion capture (../shared/mocap)
# Bandai-Namco Research Motion Dataset (CC BY-NC 4.0), Kobayashi et al., arXiv:2306.08861 (2023).

needs_mocap = pytest.mark.skipif(not SHARED_MOCAP.is_dir(), reason=f"motion-capture clips not found at {SHARED_MOCAP} (outside the project's CI)")


def _mocap_side_view(path):
    """Side-view pixel tracks of a BVH clip (travel along +x) and the 3-D joints turned the same way."""
    from vision_motion.bvh import read_bvh

    mo = read_bvh(path, head_offset_m=0.1)
    joints = np.array(mo.joints3d)
    d = joints[-1, HIP] - joints[0, HIP]
    joints = rotate_yaw(joints, np.degrees(np.arctan2(d[2], d[0])))  # travel onto +x
    px = np.stack([320.0 + 150.0 * joints[..., 0], 420.0 - 150.0 * joints[..., 1]], axis=-1)
    return Trajectories(px, np.ones(px.shape[:2], bool), mo.fps), joints


@pytest.mark.mocap
@needs_mocap
@pytest.mark.parametrize("clip", ["walk/dataset-2_walk_normal_001.bvh", "walk/dataset-1_walk_proud_001.bvh",
                                  "run/dataset-1_run_old_001.bvh", "other/dataset-2_walk-turn-right_exhausted_001.bvh"])
def test_real_clip_period_and_steady_cycles(clip):
    """On real walks and runs (start-up steps, turns) the period matches the left foot's own rhythm in the frames used."""
    traj, joints = _mocap_side_view(SHARED_MOCAP / clip)
    pat = pp.make_pattern(traj)
    first, last = pat.meta["frames_used"]
    assert pat.meta["cycles_used"] >= 2 and not pat.meta["mirrored"]
    # independent measure: left ankle forward of the hip peaks once per cycle; median spacing of the peaks
    from scipy.signal import find_peaks

    fwd = joints[first : last + 1, LEFT_ANKLE, 0] - joints[first : last + 1, HIP, 0]
    peaks, _ = find_peaks(fwd, distance=0.6 * pat.meta["period_frames"])
    assert len(peaks) >= 2
    assert pat.meta["period_frames"] == pytest.approx(np.median(np.diff(peaks)), rel=0.05)
    assert pat.meta["fourier_residual"] < pp.RESIDUAL_WARNING
