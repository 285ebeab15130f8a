"""Tests of the synthetic walker (vision_motion.walker)."""
from __future__ import annotations

import numpy as np
import pytest

from vision_motion import InputError, limp_warp, simulate_walker, walker_pattern
from vision_motion import walker as W
from vision_motion.containers import N_STEPS, step_phases
from vision_motion.markers import HEAD, HIP, MARKER_INDEX, N_MARKERS, SKELETON_SEGMENTS

CASES = [("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 0.0), ("march", 0.3), ("march", 0.5), ("march", 0.8), ("march", 1.0)]
PHASES = np.linspace(-1.3, 2.7, 57)


@pytest.mark.parametrize("style,m", CASES)
@pytest.mark.parametrize("seed", [None, 3])
def test_body_joints_periodic(style, m, seed):
    params = W.sample_params(style, seed)
    a = W.body_joints(style, PHASES, march_degree=m, params=params)
    b = W.body_joints(style, PHASES + 1.0, march_degree=m, params=params)
    assert a.shape == (PHASES.size, N_MARKERS, 3)
    np.testing.assert_allclose(a, b, atol=1e-12)
    np.testing.assert_array_equal(a[:, HIP], 0.0)


@pytest.mark.parametrize("style,m", CASES)
@pytest.mark.parametrize("seed", [None, 1, 2])
def test_bone_lengths_constant(style, m, seed):
    mot = simulate_walker(style, march_degree=m, cycles=1.5, fps=40.0, random_state=seed)
    lengths = W.bone_lengths(mot.joints3d)
    np.testing.assert_allclose(lengths, np.broadcast_to(lengths[0], lengths.shape), atol=1e-12)
    p = mot.params
    i = MARKER_INDEX
    np.testing.assert_allclose(np.linalg.norm(mot.joints3d[:, i["left_knee"]] - mot.joints3d[:, i["left_ankle"]], axis=-1), p.shank)
    np.testing.assert_allclose(np.linalg.norm(mot.joints3d[:, i["head"]] - mot.joints3d[:, i["hip"]], axis=-1), p.trunk + p.neck_head)
    np.testing.assert_allclose(np.linalg.norm(mot.joints3d[:, i["right_elbow"]] - mot.joints3d[:, i["right_wrist"]], axis=-1), p.forearm)
    np.testing.assert_allclose(np.linalg.norm(mot.joints3d[:, i["hip"]] - mot.joints3d[:, i["left_knee"]], axis=-1), np.hypot(p.thigh, p.pelvis_half_width))
    for a, b in SKELETON_SEGMENTS:  # every drawn segment is rigid
        d = np.linalg.norm(mot.joints3d[:, a] - mot.joints3d[:, b], axis=-1)
        np.testing.assert_allclose(d, d[0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mot.joints3d[:, i["left_shoulder"]] - mot.joints3d[:, i["right_shoulder"]], axis=-1), 2 * p.shoulder_half_width)


def test_limp_warp_matches_footnote_3_on_the_grid():
    t_prime = np.arange(1, N_STEPS + 1, dtype=float)
    t = t_prime + 4 * np.sin((t_prime - 1) * np.pi / 20) + 2 * np.sin((t_prime - 1) * np.pi / 10)
    np.testing.assert_allclose(limp_warp(step_phases()) * (N_STEPS - 1) + 1, t, atol=1e-12)


def test_limp_warp_fixed_points_monotone_and_cyclic():
    p = np.linspace(-2, 3, 5001)
    w = limp_warp(p)
    assert np.all(np.diff(w) > 0)
    np.testing.assert_allclose(limp_warp(np.arange(-2.0, 4.0)), np.arange(-2.0, 4.0), atol=1e-15)
    np.testing.assert_allclose(limp_warp(p + 1.0), w + 1.0, atol=1e-12)
    assert limp_warp(0.25) > 0.25  # first part slowed down: the walk posture is reached early


@pytest.mark.parametrize("seed", [None, 7])
def test_limp_is_walk_at_warped_phase(seed):
    p = np.linspace(0, 1, 101)
    params = W.sample_params("walk", seed)
    np.testing.assert_allclose(
        W.body_joints("limp", p, params=params), W.body_joints("walk", limp_warp(p), params=params), atol=1e-12
    )
    limp = simulate_walker("limp", random_state=seed, fps=25.0)
    walk = simulate_walker("walk", random_state=seed, fps=25.0)
    assert limp.params == walk.params
    # world motion: limp frame at phase p == walk at warped phase (same path, planted feet)
    np.testing.assert_allclose(limp.phase, walk.phase)
    again = W.body_joints("walk", limp_warp(limp.phase), params=walk.params)
    np.testing.assert_allclose(limp.joints3d - limp.joints3d[:, HIP : HIP + 1], again, atol=1e-12)


def test_march_degree_zero_is_walk_and_intermediate_between_anchors():
    p = np.linspace(0, 1, 61)
    params = W.sample_params("walk")
    np.testing.assert_allclose(W.body_joints("march", p, march_degree=0.0, params=params), W.body_joints("walk", p, params=params))
    for lo, mid, hi in ((0.0, 0.2, 0.5), (0.5, 0.9, 1.0)):
        a, b, c = (W.joint_angles("march", p, march_degree=d, params=params) for d in (lo, mid, hi))
        for name in a:
            low = np.minimum(a[name], c[name]) - 1e-12
            high = np.maximum(a[name], c[name]) + 1e-12
            assert np.all((b[name] >= low) & (b[name] <= high)), name


def test_goose_step_raises_the_leg_high():
    ang = W.joint_angles("march", np.linspace(0, 1, 201), march_degree=1.0)
    walk = W.joint_angles("walk", np.linspace(0, 1, 201))
    assert 65 <= ang["hip_flexion"].max() <= 95
    assert ang["hip_flexion"].max() > walk["hip_flexion"].max() + 30
    assert np.ptp(ang["shoulder_flexion"]) > 2 * np.ptp(walk["shoulder_flexion"])


@pytest.mark.parametrize("style", W.STYLES)
def test_sample_params_reproducible_and_in_range(style):
    base = W.sample_params(style)
    assert W.sample_params(style) == base
    assert W.sample_params(style, 11) == W.sample_params(style, 11)
    members = [W.sample_params(style, s) for s in range(30)]
    assert len({(m.thigh, m.cadence_hz) for m in members}) == 30
    for m in members:
        for name in ("thigh", "shank", "trunk", "neck_head", "upper_arm", "forearm", "shoulder_half_width", "pelvis_half_width"):
            assert abs(getattr(m, name) / getattr(base, name) - 1) <= W.BODY_VARIATION + 1e-12
        assert abs(m.cadence_hz / base.cadence_hz - 1) <= W.CADENCE_VARIATION + 1e-12
        assert W.LEG_AMPLITUDE_RANGE[0] <= m.leg_amplitude <= W.LEG_AMPLITUDE_RANGE[1]
        assert W.ARM_AMPLITUDE_RANGE[0] <= m.arm_amplitude <= W.ARM_AMPLITUDE_RANGE[1]
        assert W.TRUNK_LEAN_RANGE_DEG[0] <= m.trunk_lean_offset <= W.TRUNK_LEAN_RANGE_DEG[1]
        assert abs(m.ankle_height / base.ankle_height - 1) <= W.BODY_VARIATION
        # the stride is the no-slip stride of this body
        assert m.stride_m == pytest.approx(W.pelvis_path(style, march_degree=0.5 if style == "march" else 0.0, params=m).stride)
    # the population spreads over most of the stated ranges
    cad = np.array([m.cadence_hz / base.cadence_hz for m in members])
    assert cad.min() < 0.96 and cad.max() > 1.04
    thigh = np.array([m.thigh / base.thigh for m in members])
    assert thigh.min() < 0.97 and thigh.max() > 1.03


@pytest.mark.parametrize("style", W.STYLES)
def test_sample_params_hip_amplitude_drawn_last_from_its_range(style):
    low, high = 1.0, 1.5
    plain = [W.sample_params(style, s) for s in range(30)]
    wide = [W.sample_params(style, s, hip_amplitude=(low, high)) for s in range(30)]
    assert all(m.hip_amplitude == 1.0 for m in plain)  # default: the canonical thigh sweep
    assert W.sample_params(style).hip_amplitude == 1.0
    hip = np.array([m.hip_amplitude for m in wide])
    assert np.all((hip >= low) & (hip <= high))
    assert hip.min() < low + 0.1 * (high - low) and hip.max() > high - 0.1 * (high - low)
    assert W.sample_params(style, 5, hip_amplitude=(low, high)) == wide[5]  # seeded
    # drawn after every other draw: the rest of the walker is that of the same seed without it
    for a, b in zip(plain, wide):
        assert b.replace(hip_amplitude=1.0, stride_m=a.stride_m) == a
    # a value sets it; for the canonical walker too
    assert W.sample_params(style, 3, hip_amplitude=1.2).hip_amplitude == 1.2
    assert W.sample_params(style, hip_amplitude=1.2) == W.sample_params(style, hip_amplitude=1.2)
    # the no-slip stride follows the thigh sweep (per leg length)
    stride = np.array([m.stride_m / (m.thigh + m.shank) for m in wide])
    assert np.corrcoef(hip, stride)[0, 1] > 0.9
    canon, canon_wide = W.sample_params(style), W.sample_params(style, hip_amplitude=high)
    assert canon_wide.stride_m > 1.25 * canon.stride_m


def test_hip_amplitude_scales_the_hip_sweep_alone():
    base = W.sample_params("run")
    wide = base.replace(hip_amplitude=1.5)
    ph = np.arange(200) / 200  # one whole cycle: the mean is the constant Fourier term
    a0, a1 = W.joint_angles("run", ph, params=base), W.joint_angles("run", ph, params=wide)
    for name in W.JOINTS:
        if name != "hip_flexion":
            np.testing.assert_allclose(a1[name], a0[name], err_msg=name)
    np.testing.assert_allclose(a1["hip_flexion"].mean(), a0["hip_flexion"].mean(), atol=1e-9)
    np.testing.assert_allclose(a1["hip_flexion"] - a1["hip_flexion"].mean(), 1.5 * (a0["hip_flexion"] - a0["hip_flexion"].mean()), atol=1e-9)


def test_sample_params_hip_amplitude_errors():
    with pytest.raises(InputError, match="hip_amplitude"):
        W.sample_params("run", hip_amplitude=(1.0, 1.5))  # a range needs a seed
    with pytest.raises(InputError, match="hip_amplitude"):
        W.sample_params("run", 1, hip_amplitude=(1.0, 1.2, 1.5))
    with pytest.raises(InputError, match="hip_amplitude"):
        W.sample_params("run", 1, hip_amplitude=(1.5, 1.0))
    with pytest.raises(InputError, match="hip_amplitude"):
        W.sample_params("run", 1, hip_amplitude=0.0)


def test_default_cadences():
    c = {s: W.sample_params(s).cadence_hz for s in W.STYLES}
    assert 0.85 <= c["walk"] <= 0.95 and 1.3 <= c["run"] <= 1.5
    assert c["march"] < c["walk"] and c["limp"] == c["walk"]


@pytest.mark.parametrize("style,m", CASES)
def test_simulate_walker_world_motion(style, m):
    cadence = W.sample_params(style).cadence_hz
    per = 40
    mot = simulate_walker(style, march_degree=m, cycles=2.0, fps=cadence * per)
    p = mot.params
    assert mot.joints3d.shape == (2 * per, N_MARKERS, 3)
    assert mot.period_frames == pytest.approx(per)
    assert np.all((mot.phase >= 0) & (mot.phase < 1))
    np.testing.assert_allclose(mot.phase[:per], np.arange(per) / per, atol=1e-12)
    ankles = mot.joints3d[:, [MARKER_INDEX["left_ankle"], MARKER_INDEX["right_ankle"]], 1]
    assert p.ankle_height - 0.02 <= ankles.min() <= p.ankle_height + 0.005  # roughly above the ground (y = 0)
    # one whole cycle moves the pelvis by the stride: mean speed = stride x cadence
    dx = mot.joints3d[per:, HIP, 0] - mot.joints3d[:per, HIP, 0]
    np.testing.assert_allclose(dx, mot.stride_m, rtol=1e-9)
    if style != "march" or m == 0.5:
        assert mot.stride_m == pytest.approx(p.stride_m)
    still = simulate_walker(style, march_degree=m, cycles=2.0, fps=cadence * per, translate=False)
    rel = lambda mo: mo.joints3d - mo.joints3d[:, HIP : HIP + 1]  # noqa: E731
    np.testing.assert_allclose(rel(still), rel(mot), atol=1e-12)
    np.testing.assert_array_equal(still.joints3d[:, HIP, 0], 0.0)
    np.testing.assert_allclose(still.joints3d[:, HIP, 1:], mot.joints3d[:, HIP, 1:])


STRIDE_RANGES = {"walk": (1.1, 1.8), "limp": (1.1, 1.8), "run": (1.3, 2.6), "march": (1.1, 2.0)}


@pytest.mark.parametrize("style,m", CASES)
@pytest.mark.parametrize("seed", [None, 4])
def test_stance_foot_planted(style, m, seed):
    """While a foot is flat on the ground its ankle stays near ankle height and barely moves."""
    per = 200
    params = W.sample_params(style, seed)
    mot = simulate_walker(style, march_degree=m, cycles=1.0, fps=params.cadence_hz * per, random_state=seed)
    path = W.pelvis_path(style, march_degree=m, params=params)
    body_phase = np.mod(limp_warp(mot.phase), 1.0) if style == "limp" else mot.phase
    lo, hi = STRIDE_RANGES[style]
    assert lo <= mot.stride_m <= hi
    for name, start in (("left_ankle", 0.0), ("right_ankle", 0.5)):
        rel = np.mod(body_phase - start, 1.0)
        flat = rel <= W.FLAT_FOOT_SHARE * path.duty
        ankle = mot.joints3d[flat, MARKER_INDEX[name]]
        assert np.abs(ankle[:, 1] - params.ankle_height).max() < 0.045  # heel strike: ankle a little higher
        assert np.ptp(ankle[:, 0]) < 0.1 * mot.stride_m
        swing = (rel > path.duty + 0.05) & (rel < 0.95)
        assert mot.joints3d[swing, MARKER_INDEX[name], 1].min() > params.ankle_height  # the swing foot clears the ground


def test_run_has_a_flight_phase():
    per = 200
    params = W.sample_params("run")
    mot = simulate_walker("run", cycles=1.0, fps=params.cadence_hz * per)
    ankles = mot.joints3d[:, [MARKER_INDEX["left_ankle"], MARKER_INDEX["right_ankle"]], 1]
    airborne = (ankles > params.ankle_height + 0.02).all(1)
    assert 0.15 < airborne.mean() < 0.5
    walk = simulate_walker("walk", cycles=1.0, fps=W.sample_params("walk").cadence_hz * per)
    assert (walk.joints3d[:, [MARKER_INDEX["left_ankle"], MARKER_INDEX["right_ankle"]], 1] < params.ankle_height + 0.02).any(1).mean() > 0.85


@pytest.mark.parametrize("style,m", CASES)
@pytest.mark.parametrize("az,el", [(0, 0), (25, -10), (-45, 45)])
def test_walker_pattern_normalised(style, m, az, el):
    pat = walker_pattern(style, march_degree=m, azimuth=az, elevation=el)
    assert pat.points.shape == (N_STEPS, N_MARKERS, 2)
    np.testing.assert_array_equal(pat.points[:, HIP], 0.0)
    assert np.linalg.norm(pat.points[:, HEAD], axis=-1).mean() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(pat.points[-1], pat.points[0], atol=1e-12)
    assert pat.label == style
    assert pat.params == {"azimuth_deg": az, "elevation_deg": el, "march_degree": m}


def test_walker_pattern_is_the_projected_model():
    from scipy.spatial.transform import Rotation

    j = W.body_joints("run", step_phases(), params=W.sample_params("run", 5))
    rot = Rotation.from_euler("yx", [-20.0, 15.0], degrees=True).as_matrix()
    xy = (j @ rot.T)[..., :2]
    xy /= np.linalg.norm(xy[:, HEAD], axis=-1).mean()
    np.testing.assert_allclose(walker_pattern("run", azimuth=20, elevation=15, random_state=5).points, xy, atol=1e-12)


def test_walker_walks_toward_plus_x_and_faces_it():
    pat = walker_pattern("walk").points
    # left ankle ahead of the hip at left heel strike (phase 0)
    assert pat[0, MARKER_INDEX["left_ankle"], 0] > 0.2
    assert pat[0, MARKER_INDEX["right_ankle"], 0] < -0.1
    j = W.body_joints("walk", [0.0])[0]
    assert j[MARKER_INDEX["left_shoulder"], 2] < 0 < j[MARKER_INDEX["right_shoulder"], 2]


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(style="skip"), r"style: expected one of 'walk', 'run', 'limp', 'march', got 'skip'"),
        (dict(style="march", march_degree=1.5), r"march_degree: expected a value in \[0, 1\], got 1.5"),
        (dict(style="march", march_degree=-0.1), r"march_degree: expected a value in \[0, 1\], got -0.1"),
        (dict(style="walk", march_degree=0.5), r"march_degree: expected 0 for style 'walk' \(only 'march' has a degree\), got 0.5"),
        (dict(style="walk", azimuth=50), r"azimuth: expected a value in \[-45, 45\], got 50"),
        (dict(style="walk", elevation=-46), r"elevation: expected a value in \[-45, 45\], got -46"),
    ],
)
def test_walker_pattern_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        walker_pattern(**kwargs)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(cycles=0), r"cycles: expected a value in \(0, inf\], got 0"),
        (dict(fps=-5), r"fps: expected a value in \(0, inf\], got -5"),
        (dict(march_degree=0.2), r"march_degree: expected 0 for style 'run'"),
        (dict(params="tall"), r"params: expected a WalkerParams or None, got str"),
    ],
)
def test_simulate_walker_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        simulate_walker("run", **kwargs)


def test_body_joints_bad_phase():
    with pytest.raises(InputError, match=r"phase: expected an array of shape \(n,\), got shape \(2, 2\)"):
        W.body_joints("walk", np.zeros((2, 2)))
    with pytest.raises(InputError, match=r"phase: expected no NaN values"):
        W.joint_angles("walk", [0.0, float("nan")])


def test_body_joints_bad_style():
    with pytest.raises(InputError, match=r"style: expected one of"):
        W.body_joints("hop", [0.0])


@pytest.mark.parametrize("style,m", CASES)
@pytest.mark.parametrize("seed", [None, 0, 9])
def test_no_hyperextension(style, m, seed):
    ang = W.joint_angles(style, np.linspace(0, 1, 401), march_degree=m, params=W.sample_params(style, seed))
    for name in ("knee_flexion", "elbow_flexion", "right_knee_flexion", "right_elbow_flexion"):
        assert ang[name].min() >= 0.0, name


@pytest.mark.parametrize("style,m", CASES)
def test_right_side_is_left_half_a_cycle_later(style, m):
    p = np.linspace(0, 1, 41)
    a = W.joint_angles(style, p, march_degree=m)
    later = W.joint_angles(style, p + 0.5, march_degree=m)
    for name in ("hip_flexion", "knee_flexion", "shoulder_flexion", "elbow_flexion"):
        if style == "limp":  # the warp is applied to the phase first: right = walk(w(p) + 1/2)
            walk = W.joint_angles("walk", limp_warp(p) + 0.5)
            np.testing.assert_allclose(a["right_" + name], walk[name], atol=1e-12)
        else:
            np.testing.assert_allclose(a["right_" + name], later[name], atol=1e-12)
    j = W.body_joints(style, p, march_degree=m)
    if style != "limp":  # mirrored posture half a cycle later, up to the (anti-symmetric) sway-free body frame
        from vision_motion.markers import MIRROR_INDEX

        k = W.body_joints(style, p + 0.5, march_degree=m)[:, list(MIRROR_INDEX)]
        k[..., 2] *= -1.0
        np.testing.assert_allclose(k, j, atol=1e-12)


def test_march_stride_nearly_constant_over_degrees():
    params = W.sample_params("march")
    strides = [simulate_walker("march", march_degree=d, cycles=0.5, params=params).stride_m for d in np.linspace(0, 1, 6)]
    assert max(strides) / min(strides) < 1.2  # from walking to goose-step the stride grows by < 20 %


def test_arms_swing_opposite_to_legs():
    ang = W.joint_angles("walk", np.linspace(0, 1, 200, endpoint=False))
    # left arm forward when the left leg is back: negative correlation
    assert np.corrcoef(ang["hip_flexion"], ang["shoulder_flexion"])[0, 1] < -0.8


def test_walker_pattern_population():
    a = walker_pattern("walk", random_state=1)
    assert np.array_equal(a.points, walker_pattern("walk", random_state=1).points)
    b = walker_pattern("walk", random_state=2)
    diff = np.abs(a.points - b.points).max()
    assert 0.01 < diff < 0.3  # different walkers, same gait
    assert a.meta["seed"] == 1


def test_scalar_inputs():
    assert W.body_joints("walk", 0.25).shape == (1, N_MARKERS, 3)
    assert float(limp_warp(0.5)) == pytest.approx(0.5 + 4 / 20)
    assert limp_warp(np.zeros((2, 3))).shape == (2, 3)


@pytest.mark.parametrize(
    "change,match",
    [
        (dict(thigh=0.0), r"thigh: expected a value in \(0, inf\], got 0.0"),
        (dict(cadence_hz=-1.0), r"cadence_hz: expected a value in \(0, inf\], got -1.0"),
        (dict(stride_m=float("nan")), r"stride_m: expected a finite number, got nan"),
        (dict(trunk_lean_offset=45.0), r"trunk_lean_offset: expected a value in \[-30, 30\], got 45.0"),
    ],
)
def test_walker_params_validated(change, match):
    with pytest.raises(InputError, match=match):
        W.sample_params("walk").replace(**change)


def test_limp_warp_bad_input():
    with pytest.raises(InputError, match=r"phase: expected no NaN values"):
        limp_warp([0.1, float("nan")])


@pytest.mark.parametrize("style", W.STYLES)
@pytest.mark.parametrize("start", [0.0, 0.3, 1.75])
def test_start_phase(style, start):
    m = 0.5 if style == "march" else 0.0
    fps = W.sample_params(style).cadence_hz * 20  # 20 frames per cycle
    mot = simulate_walker(style, march_degree=m, cycles=1.0, fps=fps, start_phase=start)
    np.testing.assert_allclose(mot.phase[0], start % 1.0)
    assert mot.joints3d[0, HIP, 0] == 0.0
    assert mot.joints3d[0, HIP, 2] == pytest.approx(W.joint_angles(style, [start], march_degree=m)["sway"][0])
    np.testing.assert_allclose(mot.joints3d - mot.joints3d[:, HIP : HIP + 1], W.body_joints(style, mot.phase, march_degree=m), atol=1e-12)
    # the same world path as a clip from phase 0, shifted to start at x = 0
    k = int(round(start * 20))
    ref = simulate_walker(style, march_degree=m, cycles=3.0, fps=fps)
    shift = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(mot.joints3d - mot.joints3d[0, HIP] * shift, ref.joints3d[k : k + 20] - ref.joints3d[k, HIP] * shift, atol=1e-9)


def test_projected_pattern_arm_amplitude_scales_the_arm_swing_alone():
    """The built-in model's wide-arm prototypes: ``arm_amplitude`` widens the elbow and wrist swing, nothing else moves."""
    base = W.projected_pattern("walk", 20.0, 5.0, 0.0, None)
    np.testing.assert_array_equal(W.projected_pattern("walk", 20.0, 5.0, 0.0, None, arm_amplitude=1.0).points, base.points)
    wide = W.projected_pattern("walk", 20.0, 5.0, 0.0, None, arm_amplitude=1.8)
    arms = [MARKER_INDEX[f"{s}_{j}"] for s in ("left", "right") for j in ("elbow", "wrist")]
    rest = [i for i in range(N_MARKERS) if i not in arms]
    np.testing.assert_allclose(wide.points[:, rest], base.points[:, rest], atol=1e-12)
    wrist, shoulder = MARKER_INDEX["left_wrist"], MARKER_INDEX["left_shoulder"]
    swing = [np.ptp(p.points[:, wrist, 0] - p.points[:, shoulder, 0]) for p in (base, wide)]
    assert 1.5 * swing[0] < swing[1] < 2.1 * swing[0]
    seeded = W.projected_pattern("run", -10.0, 0.0, 0.0, 7, 1.2, arm_amplitude=0.5)
    want = W.sample_params("run", 7, hip_amplitude=1.2)
    assert seeded.meta["stride_m"] == pytest.approx(want.stride_m)  # the arms do not change the stride


# --------------------------------------------------------------------------- run_blend (a real runner's joint curves)


def test_run_blend_interpolates_the_run_and_run_real_anchors():
    ph = np.arange(200) / 200
    base = W.sample_params("run")
    assert base.run_blend == 0.0
    ang = {b: W.joint_angles("run", ph, params=base.replace(run_blend=b)) for b in (0.0, 0.4, 1.0)}
    w = 2 * np.pi * ph
    for name in W.JOINTS:
        for b, anchor in ((0.0, "run"), (1.0, "run_real")):
            a0, a1, b1, a2, b2 = W.COEFFICIENTS[anchor][name]
            want = a0 + a1 * np.cos(w) + b1 * np.sin(w) + a2 * np.cos(2 * w) + b2 * np.sin(2 * w)
            if name == "sway":
                want = want * base.pelvis_half_width / W.WalkerParams().pelvis_half_width
            np.testing.assert_allclose(ang[b][name], want, atol=1e-9, err_msg=f"{name} at blend {b}")
        np.testing.assert_allclose(ang[0.4][name], 0.6 * ang[0.0][name] + 0.4 * ang[1.0][name], atol=1e-9, err_msg=name)
    # the real runner's push-off: the thigh further back, the knee straighter at toe-off, the elbows bent more
    assert ang[1.0]["hip_flexion"].min() < ang[0.0]["hip_flexion"].min() - 5
    assert ang[1.0]["knee_flexion"].min() < ang[0.0]["knee_flexion"].min() - 5
    assert ang[1.0]["elbow_flexion"].mean() > ang[0.0]["elbow_flexion"].mean() + 10


def test_run_blend_walker_is_rigid_and_planted():
    p = W.sample_params("run", 3, run_blend=1.0)
    mo = W.simulate_walker("run", cycles=2.0, fps=60.0, params=p)
    bl = W.bone_lengths(mo.joints3d)
    np.testing.assert_allclose(bl, np.broadcast_to(bl[0], bl.shape), atol=1e-9)
    assert mo.joints3d[..., 1].min() > 0.0  # above the ground
    assert mo.stride_m > 0.5 * W.sample_params("run").stride_m


@pytest.mark.parametrize("style", ("walk", "limp", "march"))
def test_run_blend_is_only_for_running(style):
    with pytest.raises(InputError, match="run_blend"):
        W.sample_params(style, run_blend=1.0)
    with pytest.raises(InputError, match="run_blend"):
        W.joint_angles(style, 0.3, params=W.sample_params(style).replace(run_blend=0.5))
    with pytest.raises(InputError, match="run_blend"):
        W.WalkerParams(run_blend=1.5)


def test_sample_params_run_blend_drawn_after_the_hip_amplitude():
    plain = [W.sample_params("run", s, hip_amplitude=(1.0, 1.5)) for s in range(20)]
    blended = [W.sample_params("run", s, hip_amplitude=(1.0, 1.5), run_blend=(0.0, 1.0)) for s in range(20)]
    b = np.array([m.run_blend for m in blended])
    assert np.all((b >= 0) & (b <= 1)) and b.min() < 0.2 and b.max() > 0.8
    for a, m in zip(plain, blended):
        assert m.replace(run_blend=0.0, stride_m=a.stride_m) == a
    assert W.sample_params("run", run_blend=0.5).run_blend == 0.5
    assert W.sample_params("run", 4, run_blend=0.25).run_blend == 0.25
    with pytest.raises(InputError, match="run_blend"):
        W.sample_params("run", run_blend=(0.0, 1.0))  # a range needs a seed
    with pytest.raises(InputError, match="run_blend"):
        W.sample_params("run", 1, run_blend=(0.8, 0.2))
