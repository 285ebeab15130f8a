import numpy as np
import pytest

from vision_motion.errors import InputError
from vision_motion.tracking import video


def _frames(n=8, w=64, h=48):
    for i in range(n):
        f = np.full((h, w, 3), 40, np.uint8)
        f[10:20, 5 + 3 * i : 15 + 3 * i] = (0, 0, 255)
        yield f


def test_write_read_roundtrip(tmp_path):
    p = tmp_path / "c.mp4"
    assert video.write_video(p, _frames(), fps=25) == 8
    info = video.read_video_info(p)
    assert (info.width, info.height, info.n_frames) == (64, 48, 8)
    assert info.fps == pytest.approx(25)
    frames = list(video.iter_frames(p))
    assert len(frames) == 8 and frames[0].shape == (48, 64, 3)
    # the red block survives compression where it was drawn
    assert frames[0][15, 10, 2] > 150 and frames[0][15, 10, 0] < 100
    assert [q.name for q in tmp_path.iterdir()] == ["c.mp4"]


def test_write_failure_leaves_nothing(tmp_path):
    def bad():
        yield np.zeros((48, 64, 3), np.uint8)
        yield np.zeros((40, 64, 3), np.uint8)

    with pytest.raises(InputError, match=r"frames: expected all frames of size 64x48"):
        video.write_video(tmp_path / "c.mp4", bad(), fps=25)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content, pattern", [
    (b"\x00\x01garbage" * 100, r"expected a video file OpenCV can decode"),
    (b"", r"expected a non-empty video file"),
])
def test_bad_files(tmp_path, content, pattern):
    p = tmp_path / "x.mp4"
    p.write_bytes(content)
    with pytest.raises(InputError, match=pattern):
        video.read_video_info(p)


def test_truncated_file(tmp_path):
    p = tmp_path / "c.mp4"
    video.write_video(p, _frames(30), fps=25)
    t = tmp_path / "t.mp4"
    t.write_bytes(p.read_bytes()[:200])
    with pytest.raises(InputError, match=r"video: expected a video"):
        video.read_video_info(t)


def test_bad_output_name(tmp_path):
    with pytest.raises(InputError, match=r"output: expected a video file name ending in \.mp4"):
        video.write_video(tmp_path / "c.txt", _frames(), fps=25)
