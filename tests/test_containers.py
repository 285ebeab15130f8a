import numpy as np
import pytest

import vision_motion as vm
from vision_motion import containers
from vision_motion.errors import InputError

P, S = vm.N_MARKERS, vm.N_STEPS


def _traj(rng, n=30):
    pts = rng.normal(size=(n, P, 2))
    vis = rng.random((n, P)) > 0.2
    pts[~vis] = np.nan
    return vm.Trajectories(points=pts, visible=vis, fps=25.0, frame_size=(640, 480), meta={"source": "x.mp4"})


def test_trajectories_are_frozen_copies(rng):
    pts = rng.normal(size=(4, P, 2))
    t = vm.Trajectories(points=pts, visible=np.ones((4, P), bool), fps=30)
    pts[0, 0, 0] = 99.0
    assert t.points[0, 0, 0] != 99.0
    with pytest.raises(ValueError):
        t.points[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        t.fps = 3  # type: ignore[misc]
    assert t.filled.shape == (4, P) and not t.filled.any()
    assert t.n_frames == 4


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(points=np.zeros((5, P, 3)), visible=np.ones((5, P), bool), fps=25), r"points: expected an array of shape \(n, 12, 2\)"),
        (dict(points=np.zeros((5, P, 2)), visible=np.ones((4, P), bool), fps=25), r"visible: expected an array of shape \(5, 12\)"),
        (dict(points=np.zeros((5, P, 2)), visible=np.ones((5, P), bool), fps=0), r"fps: expected a value in \(0, inf\]"),
    ],
)
def test_trajectories_validation(kwargs, pattern):
    with pytest.raises(InputError, match=pattern):
        vm.Trajectories(**kwargs)


def test_pattern_rejects_nan_and_bad_shape(rng):
    pts = rng.normal(size=(S, P, 2))
    pts[3, 4, 1] = np.nan
    with pytest.raises(InputError, match=r"points: expected no NaN values, got 1 NaN entries"):
        vm.Pattern(points=pts)
    with pytest.raises(InputError, match=r"points: expected an array of shape \(21, 12, 2\), got shape \(20, 12, 2\)"):
        vm.Pattern(points=np.zeros((S - 1, P, 2)))
    with pytest.raises(InputError, match=r"params\['direction_deg'\]: expected a finite number"):
        vm.Pattern(points=np.zeros((S, P, 2)), params={"direction_deg": "north"})


@pytest.mark.parametrize("kind", ["trajectories", "pattern", "correspondence"])
def test_save_load_roundtrip(tmp_path, rng, kind):
    if kind == "trajectories":
        obj = _traj(rng)
    elif kind == "pattern":
        obj = vm.Pattern(points=rng.normal(size=(S, P, 2)), label="walk", params={"direction_deg": 22.5}, meta={"period_frames": 31.2})
    else:
        obj = vm.Correspondence(tau=rng.normal(size=S), xi=rng.normal(size=(S, P, 2)), cost=1.25, path=np.arange(S), lam=0.01)
    path = containers.save(tmp_path / f"{kind}.npz", obj)
    back = containers.load(path, kind)
    for f in ("points", "visible", "filled", "tau", "xi", "path"):
        if hasattr(obj, f):
            np.testing.assert_array_equal(getattr(back, f), getattr(obj, f))
    for f in ("fps", "frame_size", "label", "params", "meta", "cost", "lam"):
        if hasattr(obj, f):
            assert getattr(back, f) == getattr(obj, f)


def test_load_wrong_kind(tmp_path, rng):
    path = containers.save(tmp_path / "p.npz", vm.Pattern(points=rng.normal(size=(S, P, 2))))
    with pytest.raises(InputError, match=r"input: expected a trajectories file, got a pattern file"):
        containers.load(path, "trajectories")


def test_load_foreign_npz(tmp_path):
    p = tmp_path / "foreign.npz"
    np.savez(p, x=np.zeros(3))
    with pytest.raises(InputError, match=r"expected an NPZ with arrays header_json"):
        containers.load(p)


def test_cycle_at_exact_on_grid_and_periodic(rng):
    from vision_motion.containers import cycle_at, step_phases

    t = step_phases()[:, None, None]
    pts = 0.3 * np.sin(2 * np.pi * t + rng.normal(size=(1, P, 2))) + 0.1 * np.cos(6 * np.pi * t)
    np.testing.assert_allclose(cycle_at(pts, step_phases()), pts, atol=1e-12)
    ph = rng.random(7)
    np.testing.assert_allclose(cycle_at(pts, ph), cycle_at(pts, ph + 3.0), atol=1e-12)
    # a band-limited signal is reproduced between the grid points too
    sig = lambda p: np.sin(2 * np.pi * p) + 0.5 * np.cos(4 * np.pi * p)  # noqa: E731
    grid = sig(step_phases())
    np.testing.assert_allclose(cycle_at(grid, ph), sig(ph), atol=1e-12)
