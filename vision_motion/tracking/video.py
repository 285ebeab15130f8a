"""Reading and writing video files with OpenCV, with clear errors for bad files.

Frames are ``uint8`` BGR arrays of shape ``(height, width, 3)``.
"""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .._io import VIDEO_EXTENSIONS, atomic_path
from .._validation import check_input_file, check_number, fail

__all__ = ["VIDEO_EXTENSIONS", "VideoInfo", "read_video_info", "iter_frames", "write_video", "open_video"]

MAX_FRAME_PIXELS: int = 4096 * 4096
"""Largest frame (width x height) accepted, to refuse absurd headers early."""

WRITE_FOURCC: str = "mp4v"
"""Codec used for writing .mp4 files (available in the opencv-python builds)."""


@dataclass(frozen=True)
class VideoInfo:
    """What the container header says about a video.

    Attributes
    ----------
    path : Path
    width, height : int
        Frame size in pixels.
    fps : float
        Frames per second.
    n_frames : int
        Frame count from the header (may be approximate; decoding is the truth).
    """

    path: Path
    width: int
    height: int
    fps: float
    n_frames: int


def _open(path: Path, param: str, threads: int | None = None) -> cv2.VideoCapture:
    cap = None
    if threads is not None:
        # FFmpeg with a fixed number of decoding threads (falls back to the default backend)
        cap = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG, [cv2.CAP_PROP_N_THREADS, int(threads)])
        if not cap.isOpened():
            cap.release()
            cap = None
    if cap is None:
        cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise fail(param, "a video file OpenCV can decode (e.g. H.264 or MPEG-4 in .mp4/.avi)", str(path),
                   "The file is not a video or is damaged; re-encode it, e.g. with ffmpeg -i in.mov -c:v libx264 out.mp4.")
    return cap


def _probe(cap: cv2.VideoCapture, p: Path, param: str) -> tuple[VideoInfo, np.ndarray]:
    """Check the header of an open capture and decode its first frame."""
    w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
    h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    fps = float(cap.get(cv2.CAP_PROP_FPS))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    if w * h > MAX_FRAME_PIXELS:
        raise fail(param, f"frames of at most {MAX_FRAME_PIXELS} pixels", f"{w}x{h} in {p}", "Downscale the video first.")
    ok, frame = cap.read()
    if not ok or frame is None:
        raise fail(param, "a video with at least one decodable frame", f"{p} (no frame could be decoded)",
                   "The file is truncated or not a video; record or copy it again.")
    h, w = frame.shape[:2]
    if w * h > MAX_FRAME_PIXELS:
        raise fail(param, f"frames of at most {MAX_FRAME_PIXELS} pixels", f"{w}x{h} in {p}", "Downscale the video first.")
    if not (fps > 0 and np.isfinite(fps)):
        raise fail(param, "a video whose header gives a positive frame rate", f"fps={fps} in {p}",
                   "Re-encode the video with a frame rate (ffmpeg -r 30).")
    return VideoInfo(path=p, width=w, height=h, fps=fps, n_frames=max(n, 1)), frame


def read_video_info(path: str | os.PathLike, param: str = "video") -> VideoInfo:
    """Open a video, check its header and return its size, fps and frame count.

    Raises
    ------
    InputError
        Missing, empty or undecodable file, zero frames, absurd frame size or fps.
    """
    p = check_input_file(path, param, what="video file")
    cap = _open(p, param)
    try:
        info, _ = _probe(cap, p, param)
    finally:
        cap.release()
    return info


def iter_frames(path: str | os.PathLike, param: str = "video", *, gray: bool = False) -> Iterator[np.ndarray]:
    """Yield the decoded frames of a video in order (BGR, or gray when ``gray``).

    The caller should compare the count it receives with
    :attr:`VideoInfo.n_frames` to notice truncation.
    """
    p = check_input_file(path, param, what="video file")
    with contextlib.closing(_sequential(_open(p, param))) as frames:
        for frame in frames:
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if gray else frame


def write_video(path: str | os.PathLike, frames: Iterable[np.ndarray], fps: float, param: str = "output") -> int:
    """Write BGR uint8 frames to ``path`` atomically; return the number of frames.

    The codec is :data:`WRITE_FOURCC` (MPEG-4 part 2 in an .mp4 container). All
    frames must have the same size. Nothing is left at ``path`` unless every
    frame was written.
    """
    fps = check_number(fps, "fps", low=0, low_inclusive=False)
    target = Path(os.fspath(path))
    if target.suffix.lower() not in (".mp4", ".avi", ".m4v", ".mov"):
        raise fail(param, "a video file name ending in .mp4", str(target), "Name the output e.g. clip.mp4.")
    count = 0
    with atomic_path(target, param) as tmp:
        writer = None
        try:
            for frame in frames:
                frame = np.asarray(frame)
                if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
                    raise fail("frames", "uint8 BGR arrays of shape (height, width, 3)", f"{frame.dtype} {frame.shape}")
                if writer is None:
                    h, w = frame.shape[:2]
                    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*WRITE_FOURCC), fps, (w, h))
                    if not writer.isOpened():
                        raise fail(param, f"a writable video path for codec {WRITE_FOURCC}", str(target), "Check the folder and the file name ending.")
                elif frame.shape[:2] != (h, w):
                    raise fail("frames", f"all frames of size {w}x{h}", f"a frame of {frame.shape[1]}x{frame.shape[0]}")
                writer.write(frame)
                count += 1
        finally:
            if writer is not None:
                writer.release()
        if count == 0:
            raise fail("frames", "at least one frame", "none")
    return count


def _sequential(cap: cv2.VideoCapture, first: np.ndarray | None = None) -> Iterator[np.ndarray]:
    """Yield ``first`` (if given) then the frames of ``cap``; release ``cap`` at the end (or when closed early)."""
    try:
        if first is not None:
            yield first
        while True:
            ok, frame = cap.read()
            if not ok:
                return
            yield frame
    finally:
        cap.release()


def open_video(path: str | os.PathLike, param: str = "video", *,
               decoder_threads: int | None = None) -> tuple[VideoInfo, Iterator[np.ndarray]]:
    """Open a video once: check it like :func:`read_video_info` and decode its frames in the calling thread.

    FFmpeg decodes ahead in its own threads (``decoder_threads``; None = its
    default, one per core), which overlaps decoding with the caller's work
    without a Python thread: no hand-over of frames, no contention for the
    interpreter lock (:func:`vision_motion.tracking.track_video` reads this
    way; its speed is measured by scripts/bench_tracking.py).

    Returns
    -------
    (VideoInfo, iterator of ndarray)
        The header information and every frame (BGR, the first one included);
        close the iterator to stop early.
    """
    p = check_input_file(path, param, what="video file")
    cap = _open(p, param, decoder_threads)
    try:
        info, first = _probe(cap, p, param)
    except BaseException:
        cap.release()
        raise
    return info, _sequential(cap, first)
