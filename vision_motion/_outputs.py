"""Several output files of one command, replaced together or not at all.

:func:`replace_together` checks every target first, yields a temporary path
beside each one, and renames them all onto their targets only when every one
was written. A failure while writing removes the temporary files and leaves the
old outputs as they were. The rename phase is short (the old files are linked
or copied to backups beforehand), SIGINT / SIGTERM / SIGHUP arriving during it
are delivered right after it, and an error inside it puts the old files back
from their backups, so an old set of outputs is never mixed with a new one.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import signal
import stat
import threading
import uuid
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from ._io import clean_stale_temps, temp_path, writing_into
from ._log import get_logger
from ._validation import fail

log = get_logger(__name__)

MAX_NAME_BYTES: int = 255
"""Longest file name of common file systems; temporary names stay below it."""

DEFERRED_SIGNALS: tuple[str, ...] = ("SIGINT", "SIGTERM", "SIGHUP")
"""Signals held back during the rename phase (where the platform has them)."""

_after_rename: Callable[[Path], None] | None = None
"""Test hook: called after each rename of the commit phase with the target just replaced."""


def _side_name(target: Path, tag: str) -> Path:
    """A hidden name beside ``target`` (same suffix), at most :data:`MAX_NAME_BYTES` bytes long."""
    extra = f".{tag}-{uuid.uuid4().hex[:8]}{target.suffix}"
    stem = target.stem
    room = MAX_NAME_BYTES - 1 - len(extra.encode())
    while len(stem.encode()) > room:
        stem = stem[:-1]
    return target.with_name(f".{stem}{extra}")


def check_targets(targets: Mapping[str, Any], param: str = "output") -> dict[str, Path]:
    """Check output paths before anything is written: existing folders, distinct, regular files or new.

    Parameters
    ----------
    targets : mapping of str to path-like
        What each file is (``"video"``, ``"sidecar"`` ...) -> its path.
    param : str
        Parameter named in the messages.

    Raises
    ------
    InputError
        A missing folder, a path that is a folder or another non-regular file
        (FIFO, device, socket), or two outputs on one path.
    """
    out: dict[str, Path] = {}
    for what, path in targets.items():
        p = Path(os.fspath(path))
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise fail(param, f"a path in an existing folder for the {what}", str(p), f"Create the folder first: mkdir -p {parent}")
        try:
            mode = p.stat().st_mode
        except FileNotFoundError:
            mode = None
        if mode is not None and not stat.S_ISREG(mode):
            kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
            raise fail(param, f"a regular file or a new path for the {what}", f"{p} ({kind})",
                       "Move it out of the way or choose another output name.")
        out[what] = p
    resolved = [os.path.realpath(p) for p in out.values()]
    if len(set(resolved)) != len(resolved):
        raise fail(param, "a different path for every output", ", ".join(str(p) for p in out.values()),
                   "Choose another output name.")
    return out


@contextlib.contextmanager
def replace_together(targets: Mapping[str, Any], param: str = "output") -> Iterator[dict[str, Path]]:
    """Yield temporary paths for ``targets``; on success rename them all into place together.

    Parameters
    ----------
    targets : mapping of str to path-like
        What each output is -> its final path (checked by :func:`check_targets`
        before the block runs).
    param : str
        Parameter named in the messages.

    Yields
    ------
    dict of str to Path
        The same keys -> temporary paths beside the targets (same suffix); the
        block must write every one of them.

    Notes
    -----
    On an exception in the block nothing is renamed and the temporary files
    are removed. In the commit phase an existing target is first hard-linked
    (or copied) to a backup; then the files are renamed one after another; an
    error there renames the backups back, so the old outputs are restored.
    """
    checked = check_targets(targets, param)
    for p in checked.values():
        clean_stale_temps(p)
    temps = {what: temp_path(p) for what, p in checked.items()}
    with contextlib.ExitStack() as held:
        for folder in {p.parent for p in checked.values()}:
            held.enter_context(writing_into(folder))
        yield from _write_then_commit(temps, checked, param)


def _write_then_commit(temps: dict[str, Path], checked: dict[str, Path], param: str) -> Iterator[dict[str, Path]]:
    """The body of :func:`replace_together`: yield the temporaries, then commit them or remove them."""
    try:
        yield dict(temps)
        missing = [what for what, t in temps.items() if not t.is_file()]
        if missing:
            raise fail(param, "every output written", f"no {', '.join(missing)}", "This is a bug in vision_motion; please report it.")
        _commit([(temps[w], checked[w]) for w in checked])
    finally:
        for t in temps.values():
            with contextlib.suppress(OSError):
                t.unlink()


def _backup(target: Path) -> Path | None:
    """A hidden copy (hard link where possible) of an existing ``target``, or None when there is none."""
    if not target.exists():
        return None
    backup = _side_name(target, "old")
    try:
        os.link(target, backup)
    except OSError:
        shutil.copy2(target, backup)
    return backup


def _commit(pairs: list[tuple[Path, Path]]) -> None:
    """Rename every ``(temporary, target)`` pair; on any error put the old targets back."""
    backups: list[tuple[Path, Path | None]] = []
    done: list[tuple[Path, Path | None]] = []
    try:
        for _, target in pairs:
            backups.append((target, _backup(target)))
        with _signals_deferred():
            try:
                for (tmp, target), (_, backup) in zip(pairs, backups):
                    os.replace(tmp, target)
                    done.append((target, backup))
                    if _after_rename is not None:
                        _after_rename(target)
            except BaseException:
                _restore(done)
                raise
    finally:
        for _, backup in backups:
            if backup is not None:
                with contextlib.suppress(OSError):
                    backup.unlink()


def _restore(done: list[tuple[Path, Path | None]]) -> None:
    """Undo the renames of ``done`` (newest first): the backup back onto the target, or remove a new target."""
    for target, backup in reversed(done):
        try:
            if backup is None:
                target.unlink()
            else:
                os.replace(backup, target)
        except OSError as exc:  # the backup stays for the user: name it
            log.error("could not restore %s (%s); its previous content is in %s", target, exc, backup)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold back :data:`DEFERRED_SIGNALS` (main thread only) and deliver them when the block ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous: dict[int, Any] = {}
    for name in DEFERRED_SIGNALS:
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        old = signal.getsignal(sig)
        if old is None or old == signal.SIG_IGN:  # a handler set outside Python, or ignored: leave it
            continue
        previous[sig] = signal.signal(sig, lambda s, _frame: caught.append(s))
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        for sig in dict.fromkeys(caught):
            signal.raise_signal(sig)
