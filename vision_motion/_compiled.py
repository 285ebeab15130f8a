"""Lazy loading of the numba-compiled kernels.

The kernel modules (:mod:`vision_motion.correspondence._kernel`,
:mod:`vision_motion.tracking._kernel`) import numba at import time; the stage
modules load them through :func:`compiled` on first use, so importing the
package and ``vision-motion --help`` stay fast. numba is a dependency and the
kernels are the only engine of their stage (their naive references live in
the tests), so a stage without numba raises an ImportError on first use.

Compiled code is cached on disk (``cache=True`` on every kernel) in
:func:`numba_cache_dir` -- a user folder beside the built-in model's cache,
so that a read-only install (site-packages) is compiled once per user, not
once per process -- unless the user set ``NUMBA_CACHE_DIR``.
"""
from __future__ import annotations

import functools
import importlib
import os
import sys
from pathlib import Path
from typing import Any

from ._log import get_logger

log = get_logger(__name__)

CACHE_ENV: str = "VISION_MOTION_CACHE_DIR"
"""The package's cache folder (as :data:`vision_motion.model.CACHE_ENV`); ``off`` leaves numba's own default."""


def numba_cache_dir() -> Path | None:
    """Folder of the compiled kernels: ``<cache>/numba`` with the model's cache base, or None when it is ``off``.

    ``$VISION_MOTION_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/vision_motion``
    or ``~/.cache/vision_motion`` (the base of
    :func:`vision_motion.model.default_model_cache_dir`).
    """
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env) / "numba"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "vision_motion" / "numba"


def use_numba_cache_dir() -> None:
    """Point numba's disk cache at :func:`numba_cache_dir` before numba is first imported, unless ``NUMBA_CACHE_DIR`` is set.

    numba reads the variable once, when it is imported; afterwards (numba
    imported by the caller) its configuration is left alone.
    """
    if "numba" in sys.modules or os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = numba_cache_dir()
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder)


@functools.lru_cache(maxsize=None)
def compiled(module: str, name: str) -> Any:
    """Function ``name`` of the kernel module ``vision_motion.<module>``, or None when numba cannot be imported."""
    use_numba_cache_dir()
    try:
        mod = importlib.import_module(f"{__package__}.{module}")
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        log.info("numba unavailable (%s): %s runs on its numpy implementation", exc, module)
        return None
    return getattr(mod, name)
