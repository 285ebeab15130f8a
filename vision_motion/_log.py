"""Logging and progress helpers. The library logs and shows tqdm bars on stderr; it never prints."""
from __future__ import annotations

import logging
import sys
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

T = TypeVar("T")

logger = logging.getLogger("vision_motion")


def get_logger(name: str) -> logging.Logger:
    """Return the logger of a vision_motion module (``vision_motion.<name>``)."""
    return logging.getLogger(name if name.startswith("vision_motion") else f"vision_motion.{name}")


def progress(iterable: Iterable[T], *, enabled: bool, desc: str = "", total: int | None = None, unit: str = "it", **kwargs: Any) -> Iterator[T]:
    """Wrap ``iterable`` in a tqdm bar on stderr when ``enabled``; else return it unchanged."""
    if not enabled:
        yield from iterable
        return
    from tqdm import tqdm

    yield from tqdm(iterable, desc=desc, total=total, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True, **kwargs)


def close_progress_bars() -> None:
    """Close every open tqdm bar (so an error message does not share its line)."""
    tqdm_mod = sys.modules.get("tqdm")
    if tqdm_mod is None:
        return
    for bar in list(getattr(tqdm_mod.tqdm, "_instances", ())):
        bar.close()
