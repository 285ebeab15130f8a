import json

import numpy as np
import pytest

from vision_motion import _io
from vision_motion.errors import InputError


def test_atomic_path_keeps_old_file_on_failure(tmp_path):
    target = tmp_path / "result.json"
    target.write_text("good")
    with pytest.raises(RuntimeError):
        with _io.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_atomic_path_keeps_suffix_and_replaces(tmp_path):
    target = tmp_path / "a.npz"
    with _io.atomic_path(target) as tmp:
        assert tmp.suffix == ".npz" and tmp.parent == tmp_path
        np.savez(tmp, x=np.arange(3))
    assert np.array_equal(_io.load_npz(target)["x"], np.arange(3))


def test_json_roundtrip_numpy_types(tmp_path):
    obj = {"a": np.float64(1.5), "b": np.arange(3), "c": (1, 2), "d": float("nan")}
    p = _io.save_json(tmp_path / "x.json", obj)
    assert json.loads(p.read_text()) == {"a": 1.5, "b": [0, 1, 2], "c": [1, 2], "d": None}


def test_corrupt_json_and_npz(tmp_path):
    bad = tmp_path / "m.json"; bad.write_text("{not json")
    with pytest.raises(InputError, match=r"model: expected a valid JSON file, got .*The file is corrupt"):
        _io.load_json(bad, "model")
    badz = tmp_path / "m.npz"; badz.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(InputError, match=r"expected a valid NPZ file without pickled objects"):
        _io.load_npz(badz)


def test_npz_refuses_pickle_and_object_arrays(tmp_path):
    p = tmp_path / "obj.npz"
    np.savez(p, x=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InputError, match=r"without pickled objects"):
        _io.load_npz(p)
    with pytest.raises(InputError, match=r"expected a numeric or string array, got an object array"):
        _io.save_npz(tmp_path / "y.npz", {"x": np.array([None], dtype=object)})


def test_npz_required_keys(tmp_path):
    p = _io.save_npz(tmp_path / "z.npz", {"a": np.zeros(2)})
    with pytest.raises(InputError, match=r"expected an NPZ with arrays a, b, got .* without b"):
        _io.load_npz(p, required=("a", "b"))
