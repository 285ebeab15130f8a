import numpy as np
import pytest

from vision_motion import _validation as v
from vision_motion.errors import InputError


def test_check_choice_message():
    with pytest.raises(InputError, match=r"style: expected one of 'walk', 'run', got 'swim'\. Use one of"):
        v.check_choice("swim", "style", ["walk", "run"])
    assert v.check_choice("run", "style", ["walk", "run"]) == "run"


@pytest.mark.parametrize(
    "value, kwargs, pattern",
    [
        (1.5, dict(low=0, high=1), r"march_degree: expected a value in \[0, 1\], got 1\.5"),
        (0.0, dict(low=0, low_inclusive=False), r"expected a value in \(0, inf\]"),
        (float("nan"), {}, r"expected a finite number, got nan"),
        ("3", {}, r"expected a finite number, got '3'"),
        (True, {}, r"expected a finite number, got True"),
        (2.5, dict(integer=True), r"expected a whole number, got 2\.5"),
    ],
)
def test_check_number_rejects(value, kwargs, pattern):
    with pytest.raises(InputError, match=pattern):
        v.check_number(value, "march_degree", **kwargs)


def test_check_number_accepts_numpy_and_int():
    assert v.check_number(np.float32(0.5), "x", low=0, high=1) == 0.5
    out = v.check_number(np.int64(4), "n", integer=True)
    assert out == 4 and isinstance(out, int)


def test_check_array_shape_nan_inf():
    with pytest.raises(InputError, match=r"points: expected an array of shape \(n, 12, 2\), got shape \(5, 11, 2\)"):
        v.check_array(np.zeros((5, 11, 2)), "points", (None, 12, 2))
    with pytest.raises(InputError, match=r"points: expected no NaN values, got 1 NaN entries"):
        a = np.zeros((3, 2)); a[1, 1] = np.nan
        v.check_array(a, "points", (3, 2))
    with pytest.raises(InputError, match=r"expected finite values, got infinite values"):
        v.check_array([np.inf], "x", (1,), allow_nan=True)
    with pytest.raises(InputError, match=r"expected a numeric array"):
        v.check_array("abc", "x", (None,))
    a = np.zeros((3, 2), np.float32)
    out = v.check_array(a, "x", (3, None))
    assert out.dtype == np.float64 and out is not a


def test_as_rng():
    assert v.as_rng(3).integers(1000) == np.random.default_rng(3).integers(1000)
    g = np.random.default_rng(0)
    assert v.as_rng(g) is g
    with pytest.raises(InputError, match="random_state: expected None, an int seed or a numpy Generator"):
        v.as_rng("seed")


def test_input_file_checks(tmp_path):
    with pytest.raises(InputError, match=r"clip: expected an existing video file, got .*nope\.mp4'?\. Check the path"):
        v.check_input_file(tmp_path / "nope.mp4", "clip", what="video file")
    with pytest.raises(InputError, match=r"expected a video file, not a folder"):
        v.check_input_file(tmp_path, "clip", what="video file")
    empty = tmp_path / "e.mp4"; empty.write_bytes(b"")
    with pytest.raises(InputError, match=r"expected a non-empty video file, got .*\(0 bytes\)"):
        v.check_input_file(empty, "clip", what="video file")


def test_output_path_checks(tmp_path):
    with pytest.raises(InputError, match=r"-o: expected a path in an existing folder.*mkdir -p"):
        v.check_output_path(tmp_path / "missing" / "x.npz", "-o")
    with pytest.raises(InputError, match=r"expected a file path, not a folder"):
        v.check_output_path(tmp_path, "-o")
    assert v.check_output_path(tmp_path / "x.npz").name == "x.npz"


def test_numbers_in_messages_are_short():
    with pytest.raises(InputError, match=r"^fps: expected a value in \(0, 240\], got 1e\+300\. Choose fps"):
        v.check_number(1e300, "fps", low=0, high=240, low_inclusive=False)
    with pytest.raises(InputError, match=r"^n: expected a value in \[1, 1000\], got 1e\+300\."):
        v.check_number(1e300, "n", low=1, high=1000, integer=True)
    with pytest.raises(InputError, match=r"got 0\.333333\. "):
        v.check_number(1 / 3, "x", low=1)
    assert str(v.fail("n", "fewer", 123456789)) == "n: expected fewer, got 123456789."
    with pytest.raises(InputError) as exc:
        v.check_number("x" * 500, "s")
    assert len(str(exc.value)) < 160


def test_nul_byte_in_a_path():
    for check in (v.check_input_file, v.check_output_path):
        with pytest.raises(InputError, match=r"^clip: expected a path without NUL bytes, got 'a\\x00b\.mp4'\. Remove"):
            check("a\0b.mp4", "clip")


def test_output_path_refuses_pipes_and_devices(tmp_path):
    import os

    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"^-o: expected a new or regular file, got .*fifo\.npz \(a named pipe\)"):
        v.check_output_path(fifo, "-o")
    with pytest.raises(InputError, match=r"\(a character device\)"):
        v.check_output_path("/dev/null", "-o")
    (tmp_path / "old.npz").write_bytes(b"x")
    assert v.check_output_path(tmp_path / "old.npz").name == "old.npz"


def test_output_is_not_an_input(tmp_path):
    import os

    src = tmp_path / "x.tracks.npz"
    src.write_bytes(b"x")
    for same in (src, tmp_path / "." / "x.tracks.npz", tmp_path / "sub" / ".." / "x.tracks.npz"):
        (tmp_path / "sub").mkdir(exist_ok=True)
        with pytest.raises(InputError, match=r"^output: expected a path other than the input, got .*x\.tracks\.npz \(the input"):
            v.check_not_input(same, [None, tmp_path / "other.npz", src])
    os.link(src, tmp_path / "hard.npz")
    with pytest.raises(InputError, match=r"other than the input"):
        v.check_not_input(tmp_path / "hard.npz", [src])
    v.check_not_input(tmp_path / "new.npz", [src, None])
