"""Video input/output and marker tracking. The only package of vision_motion that imports OpenCV (cv2)."""
from __future__ import annotations

import importlib
import os
from typing import Any

# FFmpeg's own log lines ("moov atom not found" ...) would otherwise appear beside
# our one-line error messages; set OPENCV_FFMPEG_LOGLEVEL yourself to see them.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

_EXPORTS = {
    "read_video_info": "video",
    "iter_frames": "video",
    "VideoInfo": "video",
    "write_video": "video",
    "track_video": "tracker",
    "TrackerOptions": "tracker",
    "open_video": "video",
    "load_kernels": "tracker",
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vision_motion.tracking' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)
