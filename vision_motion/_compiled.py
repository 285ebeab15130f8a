"""Lazy loading of the numba-compiled kernels.

The kernel modules (:mod:`vision_motion.correspondence._kernel`,
:mod:`vision_motion.tracking._kernel`) import numba at import time; the stage
modules load them through :func:`compiled` on first use, so importing the
package and ``vision-motion --help`` stay fast. numba is a dependency and the
kernels are the only engine of their stage (their naive references live in
the tests), so a stage without numba raises an ImportError on first use.
"""
from __future__ import annotations

import functools
import importlib
from typing import Any

from ._log import get_logger

log = get_logger(__name__)


@functools.lru_cache(maxsize=None)
def compiled(module: str, name: str) -> Any:
    """Function ``name`` of the kernel module ``vision_motion.<module>``, or None when numba cannot be imported."""
    try:
        mod = importlib.import_module(f"{__package__}.{module}")
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        log.info("numba unavailable (%s): %s runs on its numpy implementation", exc, module)
        return None
    return getattr(mod, name)
