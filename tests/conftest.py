"""Shared fixtures."""
from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

# A runner started in the background by a non-interactive shell inherits SIGINT ignored, and so would every
# child process the signal tests start (an ignored SIGINT survives exec); give them Python's Ctrl-C as a user has it.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
SHARED_MOCAP = ROOT.parent / "shared" / "mocap"
SYNTHETIC_VIDEOS = ROOT / "synthetic_videos"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True, scope="session")
def _isolated_model_cache(tmp_path_factory):
    """The built-in model's disk cache goes to a per-session temp folder, never the user's home."""
    import os

    from vision_motion.model import CACHE_ENV

    old = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(tmp_path_factory.mktemp("model_cache"))
    yield
    if old is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = old
