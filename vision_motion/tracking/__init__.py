"""Video input/output and marker tracking. The only package of vision_motion that imports OpenCV (cv2)."""
from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "read_video_info": "video",
    "iter_frames": "video",
    "VideoInfo": "video",
    "write_video": "video",
    "track_video": "tracker",
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vision_motion.tracking' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)
