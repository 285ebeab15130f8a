import re

import numpy as np
import pytest

import vision_motion as vm
from vision_motion import cli, morph
from vision_motion.errors import InputError
from vision_motion.markers import MARKER_INDEX


@pytest.fixture(scope="module")
def model():
    return vm.default_model()


def _knee_range(points):
    """Peak-to-peak of the knee angle proxy: hip-ankle distance of the left leg over the cycle."""
    d = np.linalg.norm(points[:, MARKER_INDEX["left_ankle"]] - points[:, MARKER_INDEX["hip"]], axis=-1)
    return np.ptp(d)


def test_one_hot_returns_the_prototype(model):
    name = model.names_[0]
    m = morph.morph(model, {name: 1.0})
    np.testing.assert_allclose(m.pattern.points, model.prototype_points_[0], atol=1e-6)
    assert m.weights == {name: 1.0}


def test_walk_run_blend_lies_between(model):
    walk = morph.morph(model, {"walk": 1.0}).pattern.points
    run = morph.morph(model, {"run": 1.0}).pattern.points
    mix = morph.morph(model, {"walk": 0.5, "run": 0.5})
    lo, hi = sorted([_knee_range(walk), _knee_range(run)])
    assert lo < _knee_range(mix.pattern.points) < hi
    assert mix.naturalness["natural"] is True


def test_pattern_to_joints_reproduces_the_cycle(model):
    pts = model.prototype_points_[0]
    j = morph.pattern_to_joints(pts, n_frames=vm.N_STEPS, period_frames=vm.N_STEPS - 1)
    np.testing.assert_allclose(j[:, :, :2] / morph.HIP_HEAD_M - [0, 1 / morph.HIP_HEAD_M], pts, atol=1e-9)
    left = [i for i, n in enumerate(vm.MARKER_NAMES) if n.startswith("left")]
    assert (j[:, left, 2] < 0).all()


def test_write_morph_files(tmp_path, model):
    doc = morph.write_morph(tmp_path / "m.mp4", model, {"walk": 0.5, "run": 0.5}, cycles=0.5, size=(160, 160), fps=20)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.mp4", "m.pattern.npz"]
    back = vm.load(doc["pattern"], "pattern")
    assert back.meta["weights_by_name"] == doc["weights"]
    from vision_motion.tracking.video import read_video_info

    assert read_video_info(doc["video"]).n_frames == doc["n_frames"] == 11


@pytest.mark.parametrize("weights, pattern", [
    ({"swim": 1.0}, r"weights: expected prototype names or styles of the model, got 'swim'"),
    ({"walk": float("nan")}, r"weights\['walk'\]: expected a finite number"),
])
def test_bad_weights(model, weights, pattern):
    with pytest.raises(InputError, match=pattern):
        morph.morph(model, weights)


def test_bad_output_writes_nothing(tmp_path, model):
    with pytest.raises(InputError, match=r"output: expected a video file name ending in \.mp4"):
        morph.write_morph(tmp_path / "m.avi", model, {"walk": 1.0})
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, pattern", [
    (["--size", "64by64"], r"error: --size: expected WIDTHxHEIGHT in pixels"),
    (["--size", "16x64"], r"error: --size width: expected a value in \[32, 4096\], got 16"),
    (["--cycles", "99"], r"error: --cycles: expected a value in \[0.25, 30\], got 99.0. Choose --cycles within"),
])
def test_cli_morph_names_its_options(tmp_path, capsys, args, pattern):
    assert cli.main(["morph", "--weights", "walk=1", *args, "-o", str(tmp_path / "m.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(pattern, err[0])
    assert list(tmp_path.iterdir()) == []


def test_a_blocked_pattern_path_keeps_the_old_video(tmp_path, model):
    morph.write_morph(tmp_path / "m.mp4", model, {"walk": 1.0}, cycles=0.5, size=(160, 160), fps=20)
    old_video = (tmp_path / "m.mp4").read_bytes()
    (tmp_path / "m.pattern.npz").unlink()
    (tmp_path / "m.pattern.npz").mkdir()
    with pytest.raises(InputError, match=r"for the pattern, got .*m\.pattern\.npz \(a folder\)"):
        morph.write_morph(tmp_path / "m.mp4", model, {"run": 1.0}, cycles=0.5, size=(160, 160), fps=20)
    assert (tmp_path / "m.mp4").read_bytes() == old_video
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.mp4", "m.pattern.npz"]


def test_a_failed_pattern_keeps_the_old_morph(tmp_path, model, monkeypatch):
    morph.write_morph(tmp_path / "m.mp4", model, {"walk": 1.0}, cycles=0.5, size=(160, 160), fps=20)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="No space left"):
        morph.write_morph(tmp_path / "m.mp4", model, {"run": 1.0}, cycles=0.5, size=(160, 160), fps=20)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_odd_sizes_are_refused_like_render(tmp_path, model):
    with pytest.raises(InputError, match=r"size: expected an even width and height for mp4 video, got 481x481. Use e.g. 482x482"):
        morph.write_morph(tmp_path / "m.mp4", model, {"walk": 1.0}, size=(481, 481))
    assert list(tmp_path.iterdir()) == []
    assert cli.main(["morph", "--weights", "walk=1", "--size", "481x481", "-o", str(tmp_path / "m.mp4")]) == 2
    assert list(tmp_path.iterdir()) == []
