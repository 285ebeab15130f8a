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


# ---------------------------------------------------------------------------- headers and arrays of saved files

_TRAJ_FIELDS = {"fps": 25.0, "frame_size": [64, 48], "meta": {}}


def _saved(tmp_path, fields=None, arrays=None, header=None):
    import json

    arrays = {"points": np.zeros((40, P, 2)), "visible": np.ones((40, P), bool)} if arrays is None else arrays
    header = header or {"kind": "trajectories", "schema_version": 1, "fields": _TRAJ_FIELDS if fields is None else fields}
    p = tmp_path / "t.tracks.npz"
    np.savez(p, header_json=np.array(json.dumps(header)), **arrays)
    return p


@pytest.mark.parametrize("fields, arrays, pattern", [
    ({**_TRAJ_FIELDS, "evil": 1}, None, r"expected a trajectories file with only the header fields fps, frame_size, meta, got .* with 'evil'"),
    ({"meta": {}}, None, r"expected a trajectories file with the header fields fps, got .* without fps"),
    (None, {"visible": np.ones((40, P), bool)}, r"expected a trajectories file with the arrays points, visible, got .* without points"),
    (None, {"points": np.zeros((40, P, 2)), "visible": np.ones((40, P), bool), "x": np.zeros(2)}, r"only the arrays .* with 'x'"),
    ({**_TRAJ_FIELDS, "meta": [1, 2]}, None, r"expected a valid trajectories file, got .*t\.tracks\.npz, whose meta: expected a mapping"),
    ({**_TRAJ_FIELDS, "frame_size": "640x480"}, None, r"t\.tracks\.npz, whose frame_size: expected a pair \(width, height\)"),
    ({**_TRAJ_FIELDS, "frame_size": [640]}, None, r"whose frame_size: expected a pair"),
    ({**_TRAJ_FIELDS, "fps": "abc"}, None, r"whose fps: expected a finite number, got 'abc'"),
    (None, {"points": np.zeros((40, P, 3)), "visible": np.ones((40, P), bool)}, r"whose points: expected an array of shape"),
])
def test_load_refuses_bad_headers_naming_file_and_field(tmp_path, fields, arrays, pattern):
    with pytest.raises(InputError, match=r"^input: .*" + pattern):
        containers.load(_saved(tmp_path, fields, arrays))


@pytest.mark.parametrize("header, pattern", [
    ({"kind": "trajectories", "schema_version": "1", "fields": _TRAJ_FIELDS}, r"with a valid header \(kind, schema_version, fields\)"),
    ({"kind": "trajectories", "schema_version": 1, "fields": [1]}, r"with a valid header"),
    ({"kind": ["x"], "schema_version": 1, "fields": {}}, r"with a valid header"),
])
def test_load_refuses_malformed_headers(tmp_path, header, pattern):
    with pytest.raises(InputError, match=pattern):
        containers.load(_saved(tmp_path, header=header))


def test_load_deep_header_and_damaged_zip(tmp_path):
    p = tmp_path / "deep.npz"
    np.savez(p, header_json=np.array("[" * 100_000 + "]" * 100_000), points=np.zeros(3))
    with pytest.raises(InputError, match=r"expected JSON nested at most \d+ levels deep"):
        containers.load(p)
    good = containers.save(tmp_path / "g.tracks.npz", _traj(np.random.default_rng(0)))
    raw = good.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(InputError, match=r"expected a valid NPZ file .*BadZipFile"):
        containers.load(tmp_path / "cut.npz")


def test_constructors_refuse_non_mappings_and_bad_scalars():
    pts, vis = np.zeros((4, P, 2)), np.ones((4, P), bool)
    with pytest.raises(InputError, match=r"^frame_size: expected a pair \(width, height\) of pixel counts, or None, got 'ab'"):
        vm.Trajectories(points=pts, visible=vis, fps=25, frame_size="ab")
    with pytest.raises(InputError, match=r"^frame_size: expected a value in \[1, inf\], got 0"):
        vm.Trajectories(points=pts, visible=vis, fps=25, frame_size=(0, 480))
    assert vm.Trajectories(points=pts, visible=vis, fps=25, frame_size=(640.0, np.int64(480))).frame_size == (640, 480)
    with pytest.raises(InputError, match=r"^meta: expected a mapping \(dict\), got str"):
        vm.Trajectories(points=pts, visible=vis, fps=25, meta="x")
    with pytest.raises(InputError, match=r"^params: expected a mapping \(dict\), got list"):
        vm.Pattern(points=np.zeros((S, P, 2)), params=[("a", 1.0)])
    with pytest.raises(InputError, match=r"^cost: expected a number, got 'abc'"):
        vm.Correspondence(tau=np.zeros(S), xi=np.zeros((S, P, 2)), cost="abc")
    assert np.isnan(vm.Correspondence(tau=np.zeros(S), xi=np.zeros((S, P, 2)), lam=np.float64("nan")).lam)
