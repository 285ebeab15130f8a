import json
from pathlib import Path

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


# ---------------------------------------------------------------------------- damaged and hostile NPZ

def _npz(tmp_path, name="a.npz", **arrays):
    return _io.save_npz(tmp_path / name, arrays or {"x": np.arange(1000.0), "header_json": np.array('{"kind": "x"}')})


def test_npz_zip_damage_is_one_input_error(tmp_path):
    """A truncated zip, or any flipped byte: an InputError (never zipfile.BadZipFile, zlib.error ...), or intact arrays.

    (A flip in the zip directory can hide a member; readers name the arrays they require.)
    """
    p = _npz(tmp_path, x=np.arange(8.0), header_json=np.array('{"kind": "x"}'))
    raw = p.read_bytes()
    good = _io.load_npz(p)
    bad = tmp_path / "bad.npz"
    for i in range(0, len(raw), 3):  # every third byte: each zip and .npy structure is hit
        for data in (raw[:i], raw[:i] + bytes([raw[i] ^ 0xA5]) + raw[i + 1:]):
            if not data:
                continue
            bad.write_bytes(data)
            try:
                out = _io.load_npz(bad)
            except InputError as exc:
                assert "expected a valid NPZ file" in str(exc) or "expected an NPZ of at most" in str(exc), exc
            else:
                assert out and all(np.array_equal(out[k], good[k]) for k in out), i


def test_npz_declared_sizes_are_checked_before_reading(tmp_path, monkeypatch):
    import io
    import time
    import zipfile

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10**6, 10**6)})
    huge = tmp_path / "huge.npz"
    with zipfile.ZipFile(huge, "w") as z:
        z.writestr("points.npy", buf.getvalue() + b"\0" * 64)
    with pytest.raises(InputError, match=r"array 'points\.npy' declares 8000000000000 bytes of data in a \d+-byte member"):
        _io.load_npz(huge)
    # a zip bomb: a small file that declares more than the limit unpacked is refused without inflating it
    monkeypatch.setattr(_io, "NPZ_MAX_BYTES", 1 << 20)
    bomb = _io.save_npz(tmp_path / "bomb.npz", {"x": np.zeros(1 << 18)})
    assert bomb.stat().st_size < 10_000
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"expected an NPZ of at most 1048576 bytes unpacked, got .*bomb\.npz \(declares 2097\d+ bytes\)"):
        _io.load_npz(bomb)
    assert time.perf_counter() - t0 < 1.0


def test_npz_not_a_zip_and_foreign_members(tmp_path):
    import zipfile

    plain = tmp_path / "plain.npz"
    np.save(tmp_path / "plain.npy", np.zeros(3))
    plain.write_bytes((tmp_path / "plain.npy").read_bytes())
    with pytest.raises(InputError, match=r"expected a valid NPZ file .*File is not a zip file"):
        _io.load_npz(plain)
    odd = tmp_path / "odd.npz"
    with zipfile.ZipFile(odd, "w") as z:
        z.writestr("notes.txt", b"hello")
    with pytest.raises(InputError, match=r"member 'notes\.txt' is not a \.npy array"):
        _io.load_npz(odd)


def test_npz_header_and_keys(tmp_path):
    p = _npz(tmp_path)
    assert _io.load_npz_header(p) == {"kind": "x"}
    assert list(_io.load_npz(p, keys=("header_json",))) == ["header_json"]
    deep = _npz(tmp_path, "deep.npz", header_json=np.array("[" * 100_000 + "]" * 100_000))
    with pytest.raises(InputError, match=r"expected JSON nested at most 64 levels deep, got .*deep\.npz header_json"):
        _io.load_npz_header(deep)
    for value, what in ((np.zeros(3), "not a string"), (np.array("[1]"), "a JSON list")):
        with pytest.raises(InputError, match=rf"expected a vision_motion NPZ with a valid header, got .*\(header_json is {what}"):
            _io.load_npz_header(_npz(tmp_path, "h.npz", header_json=value))


# ---------------------------------------------------------------------------- JSON nesting

def test_json_nesting_limit(tmp_path):
    with pytest.raises(InputError, match=r"^model: expected JSON nested at most 64 levels deep, got .*m\.json \(deeper nesting\)"):
        p = tmp_path / "m.json"
        p.write_text('{"a": ' * 100_000 + "1" + "}" * 100_000)
        _io.load_json(p, "model")
    ok = "[" * 64 + "]" * 64
    assert _io.loads_json(ok) == eval(ok)
    with pytest.raises(InputError, match="nested at most 64"):
        _io.loads_json("[" + ok + "]")
    # brackets inside strings are text, escaped quotes do not end a string
    text = json.dumps({"s": "[[[{{{" * 100 + '\\" [[[', "t": ["]]]" * 50]})
    assert _io.loads_json(text) == json.loads(text)
    with pytest.raises(InputError, match=r"expected a valid JSON file, got JSONDecodeError"):
        _io.loads_json('["unterminated \\"' + "[" * 10)


# ---------------------------------------------------------------------------- writers

def test_npz_output_without_npz_suffix(tmp_path):
    """numpy appends .npz to a file name without it; the file must still be written under the name given."""
    p = _io.save_npz(tmp_path / "out.dat", {"x": np.arange(3)})
    assert sorted(q.name for q in tmp_path.iterdir()) == ["out.dat"]
    assert np.array_equal(_io.load_npz(p)["x"], np.arange(3))


def test_output_names_up_to_255_bytes(tmp_path):
    name = "a" * 251 + ".npz"
    _io.save_npz(tmp_path / name, {"x": np.arange(3)})
    _io.save_json(tmp_path / ("b" * 250 + ".json"), {"a": 1})
    assert sorted(len(q.name) for q in tmp_path.iterdir()) == [255, 255]


def test_temporary_names_are_short_and_recognisable(tmp_path):
    with _io.atomic_path(tmp_path / ("c" * 240 + ".mp4")) as tmp:
        assert tmp.name.startswith(_io.TEMP_PREFIX) and tmp.suffix == ".mp4" and len(tmp.name) < 60
        tmp.write_bytes(b"video")


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path):
    """A run killed during a write leaves its temporary file; the next write of that target removes it, no other."""
    import os
    import subprocess
    import sys

    target = tmp_path / "clip.npz"
    code = ("import sys, time; from vision_motion import _io\n"
            "with _io.atomic_path(sys.argv[1]) as tmp:\n"
            "    tmp.write_bytes(b'half'); print(tmp, flush=True); time.sleep(60)\n")
    child = subprocess.Popen([sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE, text=True,
                             env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        left = Path(child.stdout.readline().strip())
        assert left.is_file()
        other = tmp_path / (_io.TEMP_PREFIX + "0123456789ab-1-abcdef.npz")  # another target's temporary
        other.write_bytes(b"x")
        legacy = tmp_path / ".clip.partial-0a1b2c3d.npz"  # an earlier version's name
        legacy.write_bytes(b"x")
        fresh = subprocess.run([sys.executable, "-c", "import sys; from vision_motion import _io; "
                                "print(len(_io.clean_stale_temps(sys.argv[1])))", str(target)],
                               capture_output=True, text=True, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
        assert fresh.stdout.strip() == "0" and left.is_file()  # the writer is alive: its folder is held
    finally:
        child.kill()
        child.wait()
        child.stdout.close()
    assert left.is_file()
    os.utime(other, (0, 0)), os.utime(legacy, (0, 0))
    _io.save_npz(target, {"x": np.arange(2)})  # this process is older than the temporary: it stays ...
    assert left.is_file() and not legacy.exists()  # ... but the old one goes
    subprocess.run([sys.executable, "-c", "import sys; from vision_motion import _io; _io.save_npz(sys.argv[1], {'x': [1]})",
                    str(target)], check=True, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted(["clip.npz", other.name])
