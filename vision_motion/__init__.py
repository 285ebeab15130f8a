"""vision_motion: morphable models of complex motion (Giese & Poggio, IJCV 2000).

Video of a moving person -> 12 tracked body points -> a normalised 21-step gait
cycle -> spatio-temporal correspondence with stored prototypes -> weights of a
linear combination -> locomotion style and continuous parameters; and back:
synthesis of new movements by morphing between prototypes.

Public names are imported lazily, so ``import vision_motion`` and
``vision-motion --help`` stay fast.
"""
from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # marker protocol and containers
    "MARKER_NAMES": "markers",
    "MARKER_COLORS_BGR": "markers",
    "N_MARKERS": "markers",
    "N_STEPS": "containers",
    "Trajectories": "containers",
    "Pattern": "containers",
    "Correspondence": "containers",
    "save": "containers",
    "load": "containers",
    # errors
    "VisionMotionError": "errors",
    "InputError": "errors",
    # synthetic walker and camera
    "STYLES": "walker",
    "simulate_walker": "walker",
    "walker_pattern": "walker",
    "limp_warp": "walker",
    # rendering
    "render_clip": "render",
    # tracking and preprocessing
    "track_video": "tracking",
    "make_pattern": "preprocess",
    # correspondence and synthesis
    "correspond": "correspondence",
    "correspond_batch": "correspondence",
    "warp": "correspondence",
    "synthesize": "correspondence",
    "centroid_reference": "correspondence",
    # recognition
    "MorphableModel": "model",
    "load_model": "model",
    "default_model": "model",
    # motion capture
    "read_bvh": "bvh",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vision_motion' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
