from pathlib import Path

import numpy as np
import pytest

import vision_motion as vm
from vision_motion import pipeline
from vision_motion.errors import InputError

CLIPS = Path(__file__).resolve().parents[1] / "synthetic_videos"
WALK = CLIPS / "02_walk_par_azp25_elp00.mp4"  # walk, parallel projection, azimuth 25, elevation 0, canonical walker


@pytest.fixture(scope="module")
def model():
    return vm.default_model()


def test_input_kinds(tmp_path):
    pat = vm.save(tmp_path / "a.pattern.npz", vm.walker_pattern("walk"))
    traj = vm.save(tmp_path / "a.tracks.npz", vm.Trajectories(points=np.zeros((3, vm.N_MARKERS, 2)), visible=np.ones((3, vm.N_MARKERS), bool), fps=25))
    assert pipeline.input_kind(WALK) == "video"
    assert pipeline.input_kind(pat) == "pattern"
    assert pipeline.input_kind(traj) == "trajectories"


@pytest.mark.parametrize("name, content, pattern", [
    ("x.txt", b"hello", r"input: expected a video \(.mp4.*\), a .tracks.npz or a .pattern.npz, got .*x\.txt"),
    ("x.npz", b"garbage", r"input: expected a valid NPZ file without pickled objects, got .*BadZipFile.*write it again"),
    ("x.mp4", b"", r"input: expected a non-empty video file"),
])
def test_input_kind_errors(tmp_path, name, content, pattern):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(InputError, match=pattern):
        pipeline.input_kind(p)


def test_pattern_file_has_no_frames(tmp_path):
    pat = vm.save(tmp_path / "a.pattern.npz", vm.walker_pattern("walk"))
    with pytest.raises(InputError, match=r"input: expected a video or a .tracks.npz, got a pattern file"):
        pipeline.load_trajectories(pat)


def test_video_to_pattern_matches_generator():
    pattern = pipeline.load_pattern(WALK)
    truth = vm.walker_pattern("walk", azimuth=25.0)
    rms = np.sqrt(((pattern.points - truth.points) ** 2).sum(-1).mean())
    assert rms < 0.05
    assert pattern.meta["source"] == str(WALK)


def test_tracks_file_equals_video_path(tmp_path):
    traj = pipeline.load_trajectories(WALK)
    p = vm.save(tmp_path / "w.tracks.npz", traj)
    np.testing.assert_allclose(pipeline.load_pattern(p).points, pipeline.load_pattern(WALK).points, atol=1e-9)


def test_analyse_end_to_end(model):
    out = pipeline.analyse(WALK, model=model)
    assert out["label"] == "walk"
    assert out["scores"]["walk"] > 0.5
    assert abs(out["azimuth_deg"] - 25.0) < 3.0
    assert set(out) >= {"file", "label", "scores", "weights", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", "period_s", "seconds"}
    assert out["period_s"] == pytest.approx(1 / vm.walker.sample_params("walk").cadence_hz, rel=0.02)


def test_fill_trajectories_is_the_chain_of_load_trajectories(tmp_path):
    """load_trajectories on saved tracks equals fill_trajectories on them; rebuild_hidden leaves short gaps."""
    from vision_motion import containers, symmetry
    from vision_motion.gaps import fill_gaps
    from vision_motion.pipeline import FILL_METHOD, fill_trajectories, rebuild_hidden

    from vision_motion.markers import MARKER_INDEX

    raw = pipeline.load_trajectories(WALK, fill=False)
    pts, vis = np.array(raw.points), np.array(raw.visible)
    for name, frames in (("left_knee", slice(10, 10 + symmetry.INTERPOLATE_MAX_FRAMES + 20)), ("right_wrist", slice(50, 53))):
        pts[frames, MARKER_INDEX[name]] = np.nan
        vis[frames, MARKER_INDEX[name]] = False
    traj = raw.replace(points=pts, visible=vis)
    path = containers.save(tmp_path / "clip.tracks.npz", traj)
    np.testing.assert_array_equal(pipeline.load_trajectories(path).points, fill_trajectories(traj).points)
    period = pipeline.clip_period(traj)
    rebuilt = rebuild_hidden(traj, period_frames=period)
    short = np.isnan(traj.points).any(-1) & ~rebuilt.filled
    assert short.any() and np.isnan(rebuilt.points[short]).all()
    assert rebuilt.filled[10:40, MARKER_INDEX["left_knee"]].all()   # the long gap, from the partner
    assert np.isnan(rebuilt.points[50:53, MARKER_INDEX["right_wrist"]]).all()   # the short one, left to fill_gaps
    np.testing.assert_array_equal(fill_trajectories(traj).points, fill_gaps(rebuilt, method=FILL_METHOD, period=period).points)


def _count_estimates(monkeypatch):
    """Wrap the period estimator of vision_motion.periodic; returns the list of the points it was given."""
    from vision_motion import periodic

    seen = []
    orig = periodic.estimate_period

    def counted(points, *args, **kwargs):
        seen.append(np.array(getattr(points, "points", points)))
        return orig(points, *args, **kwargs)

    monkeypatch.setattr(periodic, "estimate_period", counted)
    return seen


def test_the_filling_chain_estimates_the_period_once(monkeypatch):
    """fill_trajectories estimates the gait period once (pipeline.clip_period of the raw tracks) for all its
    stages (hip, partner, periodic gap filling); given a period, it estimates none."""
    raw = pipeline.load_trajectories(WALK, fill=False)
    assert np.isnan(raw.points).any()
    seen = _count_estimates(monkeypatch)
    default = pipeline.fill_trajectories(raw)
    assert len(seen) == 1
    seen.clear()
    given = pipeline.fill_trajectories(raw, period_frames=pipeline.clip_period(raw))
    assert len(seen) == 1  # the clip_period call itself
    np.testing.assert_array_equal(default.points, given.points)


@pytest.mark.parametrize("given", [False, True])
def test_load_pattern_estimates_the_period_once_per_clip(monkeypatch, tmp_path, given):
    """The product path (every command that takes a clip) estimates the gait period once per clip and passes
    it to every filling stage and to the normalisation; a given period is used as it is."""
    from vision_motion import containers

    path = tmp_path / "walk.tracks.npz"
    raw = pipeline.load_trajectories(WALK, fill=False)
    containers.save(path, raw)
    period = pipeline.clip_period(raw)
    assert pipeline.load_trajectories(WALK).meta["period_frames"] == period
    seen = _count_estimates(monkeypatch)
    pat = pipeline.load_pattern(path, period_frames=period if given else None)
    assert len(seen) == (0 if given else 1)
    once = make_pattern_from(raw, period)
    np.testing.assert_array_equal(pat.points, once.points)
    seen.clear()
    np.testing.assert_array_equal(pipeline.load_pattern(path).points, pipeline.load_pattern(WALK).points)


def make_pattern_from(raw, period):
    """The chain by hand with one period for every stage."""
    from vision_motion.preprocess import make_pattern

    return make_pattern(pipeline.fill_trajectories(raw, period_frames=period), period_frames=period)


def test_max_cycles_reaches_the_normalisation(tmp_path, monkeypatch):
    """load_pattern and analyse hand max_cycles to make_pattern (None = no bound); a pattern file ignores it."""
    from vision_motion import preprocess

    seen = []
    real = preprocess.make_pattern

    def spy(traj, **kw):
        seen.append(kw.get("max_cycles"))
        return real(traj, **kw)

    monkeypatch.setattr(preprocess, "make_pattern", spy)
    path = tmp_path / "walk.tracks.npz"
    vm.save(path, pipeline.load_trajectories(WALK))
    full = pipeline.load_pattern(path)
    assert pipeline.load_pattern(path, max_cycles=1).meta["cycles_used"] == 1 < full.meta["cycles_used"]
    pipeline.load_pattern(path, max_cycles=None)
    assert seen == [preprocess.MAX_CYCLES, 1, None]
    with pytest.raises(InputError, match="^max_cycles: "):
        pipeline.load_pattern(path, max_cycles=0)


# ---------------------------------------------------------------------------- tracker options

@pytest.mark.parametrize("field, ok, bad", [
    ("hue_tol_deg", (1, 15), (0.5, 15.5)),
    ("window", (2, 512), (1, 513)),
])
def test_tracking_options_bounds_are_the_trackers(tmp_path, field, ok, bad):
    """TrackingOptions accepts exactly what track_video accepts (it checks its options before opening the file)."""
    from vision_motion.tracking import track_video

    missing = tmp_path / "none.mp4"
    for v in ok:
        assert getattr(pipeline.TrackingOptions(**{field: v}), field) == v
        with pytest.raises(InputError, match=r"^video: expected an existing video file"):
            track_video(missing, **{field: v})
    for v in bad:
        with pytest.raises(InputError, match=rf"^{field}: expected a value in"):
            pipeline.TrackingOptions(**{field: v})
        with pytest.raises(InputError, match=rf"^{field}: expected a value in"):
            track_video(missing, **{field: v})


@pytest.mark.parametrize("options, pattern", [
    ({"min_fraction_visible": 2}, r"^min_fraction_visible: expected a value in \[0, 1\], got 2\.0\. Choose min_fraction_visible within \[0, 1\]"),
    ({"min_fraction_visible": "half"}, r"^min_fraction_visible: expected a finite number, got 'half'"),
    ({"window": 10.5}, r"^window: expected a whole number, got 10\.5"),
    ({"hue_tol_deg": True}, r"^hue_tol_deg: expected a finite number, got True"),
    ({"hue": 10}, r"^tracker_options: expected settings among hue_tol_deg, min_fraction_visible, window, got 'hue'\. See help"),
    ([("window", 10)], r"^tracker_options: expected a TrackingOptions, a mapping of its fields or None, got list"),
])
def test_tracking_options_are_checked_before_tracking(monkeypatch, options, pattern):
    from vision_motion import tracking

    monkeypatch.setattr(tracking, "track_video", lambda *a, **k: pytest.fail("tracked with bad options"))
    for load in (pipeline.load_trajectories, pipeline.load_pattern):
        with pytest.raises(InputError, match=pattern):
            load(WALK, tracker_options=options)


def test_tracking_options_change_the_tracking():
    """The options are the tracker's: a narrower search window and hue band give other tracks of the same clip."""
    default = pipeline.load_trajectories(WALK, fill=False)
    narrow = pipeline.load_trajectories(WALK, fill=False, tracker_options=pipeline.TrackingOptions(hue_tol_deg=6, window=8))
    assert narrow.meta["tracker"]["hue_tol_deg"] == 6 and narrow.meta["tracker"]["window"] == 8
    assert default.meta["tracker"]["window"] is None
    assert not np.array_equal(narrow.points, default.points, equal_nan=True)
    assert narrow.visible.sum() < default.visible.sum()  # on this clip the narrower band sees the markers in fewer frames
    assert pipeline.TrackingOptions().tracker_kwargs() == {}
