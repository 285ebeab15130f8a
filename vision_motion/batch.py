"""Batch processing of whole folders of clips, resumable, local or on a Dask cluster.

One CSV row per clip (:data:`COLUMNS`). Rows are appended and flushed as each
clip finishes, so a killed run loses nothing that was finished, and a re-run
skips the clips already in the CSV. A clip that fails gives a row with the
``error`` column set instead of aborting the batch.
"""
from __future__ import annotations

import csv
import io
import json
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

from ._io import VIDEO_EXTENSIONS
from ._log import get_logger, progress
from ._validation import check_not_input, check_number, check_output_path, fail
from .errors import VisionMotionError
from .preprocess import MAX_CYCLES

log = get_logger(__name__)

COLUMNS: tuple[str, ...] = (
    "file", "label", "best_score", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree",
    "period_s", "seconds", "error", "scores",
)
"""Columns of the results CSV, in order (``scores`` is a JSON object class -> D_k)."""


@dataclass(frozen=True)
class BatchSummary:
    """What a batch run did.

    Attributes
    ----------
    total : int
        Clips found in the input folder.
    skipped : int
        Clips already in the results file (resumed).
    succeeded, failed : int
        Clips processed in this run, with and without an error.
    seconds : float
        Wall time of this run.
    output : Path
        The results CSV.
    """

    total: int
    skipped: int
    succeeded: int
    failed: int
    seconds: float
    output: Path


def find_videos(input_dir: str | os.PathLike, param: str = "input_dir") -> list[Path]:
    """All video files below ``input_dir`` (recursively, :data:`VIDEO_EXTENSIONS`), sorted."""
    root = Path(os.fspath(input_dir))
    if not root.is_dir():
        raise fail(param, "an existing folder of clips", str(root), "Check the path.")
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in VIDEO_EXTENSIONS and not p.name.startswith("."))
    if not files:
        raise fail(param, f"a folder containing videos ({', '.join(VIDEO_EXTENSIONS)})", f"none in {root}", "Point it at the folder of clips.")
    return files


def _damaged(output: Path, line: int, what: str) -> Exception:
    return fail("output", "a results CSV written by 'vision-motion batch'", f"{output}, line {line}: {what}",
                "Repair or delete that line, or choose another output file; it is not appended to.")


def read_done(output: Path) -> set[str]:
    """Files already present in a results CSV (empty set if it does not exist or is empty).

    A last row cut off by a kill (no final newline) is ignored, so that clip is
    processed again. A file that is not a results CSV of :data:`COLUMNS`, or
    is damaged (not UTF-8, binary, an unclosed quote, a field over the csv
    module's limit, a row of the wrong length), is refused naming the line.
    """
    if not output.exists() or output.stat().st_size == 0:
        return set()
    data = output.read_bytes()
    data = data[: data.rfind(b"\n") + 1]  # a row cut off by a kill: process that clip again
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _damaged(output, data.count(b"\n", 0, exc.start) + 1, "not UTF-8 text") from exc
    if "\0" in text:
        raise _damaged(output, text.count("\n", 0, text.index("\0")) + 1, "a NUL byte (binary data)")
    reader = csv.reader(io.StringIO(text), strict=True)
    done: set[str] = set()
    line = 1
    try:
        header = next(reader, None)
        if header is None:
            return done
        if tuple(header) != COLUMNS:
            raise fail("output", f"a results CSV with columns {','.join(COLUMNS)}", f"{output} with columns {','.join(header)}",
                       "It was written by another program or version: choose another output file.")
        line = reader.line_num + 1
        for row in reader:
            if row and (len(row) != len(COLUMNS) or not row[0]):
                raise _damaged(output, line, f"{len(row)} fields instead of {len(COLUMNS)}" if row[0] else "no file name")
            if row:
                done.add(row[0])
            line = reader.line_num + 1
    except csv.Error as exc:
        raise _damaged(output, line, str(exc)) from exc
    return done


def _format_row(result: dict[str, Any]) -> str:
    scores = result.get("scores") or {}
    row = {
        "file": result["file"],
        "label": result.get("label", ""),
        "best_score": max(scores.values()) if scores else "",
        "scores": json.dumps(scores, sort_keys=True) if scores else "",
    }
    for key in ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree", "period_s", "seconds"):
        value = result.get(key)
        row[key] = "" if value is None else f"{float(value):.6g}"
    row["error"] = result.get("error", "")
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([row.get(c, "") for c in COLUMNS])
    return buf.getvalue()


class _RowWriter:
    """The results file, locked against a second batch run; appends whole rows with one ``write`` each, flushed to disk."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            return
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._fd)
            raise fail("output", "a results file no other batch run is writing", f"{path} (another 'vision-motion batch' holds it)",
                       "Wait for that run to finish, or write to another file.") from exc

    def start(self) -> None:
        """Drop a row cut off by a kill, and write the header into an empty file."""
        size = os.fstat(self._fd).st_size
        if size:
            data = os.pread(self._fd, size, 0)
            keep = data.rfind(b"\n") + 1
            if keep != size:
                os.ftruncate(self._fd, keep)
            size = keep
        if size == 0:
            self.write(",".join(COLUMNS) + "\n")

    def write(self, line: str) -> None:
        os.write(self._fd, line.encode("utf-8"))
        os.fsync(self._fd)

    def close(self) -> None:
        os.close(self._fd)  # releases the lock


@lru_cache(maxsize=4)
def _model(model_dir: str | None) -> Any:
    from .model import default_model, load_model

    return default_model() if model_dir is None else load_model(model_dir)


def analyse_one(path: str, rel: str, model_dir: str | None, max_cycles: int | None = MAX_CYCLES) -> dict[str, Any]:
    """Analyse one clip in a worker; never raises (errors become the ``error`` field)."""
    from threadpoolctl import threadpool_limits

    from .pipeline import analyse

    t0 = time.perf_counter()
    try:
        # parallelism is over clips: one BLAS thread per worker avoids oversubscribing the cores
        with threadpool_limits(limits=1):
            result = analyse(path, model=_model(model_dir), max_cycles=max_cycles)
    except VisionMotionError as exc:
        result = {"error": str(exc)}
    except OSError as exc:
        result = {"error": f"{exc.filename or path}: {exc.strerror or exc}"}
    except Exception as exc:  # noqa: BLE001 - a bug must not abort a long batch; it is reported in the row
        log.exception("internal error on %s", path)
        result = {"error": f"internal error: {type(exc).__name__}: {exc}"}
    result["file"] = rel
    result.setdefault("seconds", time.perf_counter() - t0)
    return result


PARENT_POLL_S: float = 1.0
"""How often a local worker checks that the batch process is still alive (where the OS cannot tell it)."""


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Make a local worker exit when the batch process dies, even by SIGKILL.

    On Linux the kernel sends the worker SIGTERM (``prctl(PR_SET_PDEATHSIG)``);
    everywhere a daemon thread also polls the parent's pid.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="vision-motion-parent-watch").start()


def _local(jobs: list[tuple[str, str]], model_dir: str | None, workers: int, fn: Callable) -> Iterator[dict[str, Any]]:
    if workers == 1:
        for path, rel in jobs:
            yield fn(path, rel, model_dir)
        return
    with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init, initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(fn, path, rel, model_dir) for path, rel in jobs]
        for fut in as_completed(futures):
            yield fut.result()


_ADDRESS = re.compile(r"(?:(?P<scheme>tcp|tls|ws|wss|ucx)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+):(?P<port>\d{1,5})")
_ADDRESS_FIX = "Start one with 'dask scheduler' and 'dask worker ADDRESS', and pass its address, e.g. tcp://host:8786."


def check_scheduler(scheduler: Any, param: str = "scheduler") -> Any:
    """Check the form of a scheduler address (``[tcp://]host:port``) before anything is written; other objects pass."""
    if not isinstance(scheduler, str):
        return scheduler
    m = _ADDRESS.fullmatch(scheduler.strip())
    if m is None or not 0 < int(m["port"]) < 65536:
        raise fail(param, "the address of a Dask scheduler, [tcp://]host:port", repr(scheduler), _ADDRESS_FIX)
    return scheduler.strip()


def _connect(scheduler: Any, param: str = "scheduler") -> tuple[Any, bool]:
    """A Dask client for ``scheduler`` (a Client is used as is); returns it and whether this run owns it."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise fail(param, "dask.distributed installed", "it is missing", "pip install 'vision-motion[dask]'") from exc
    if isinstance(scheduler, Client):
        return scheduler, False
    if isinstance(scheduler, str):
        m = _ADDRESS.fullmatch(scheduler)
        if m and m["scheme"] in (None, "tcp"):  # a quick, quiet check: a failed Client prints noise when collected
            import socket

            try:
                socket.create_connection((m["host"].strip("[]"), int(m["port"])), timeout=10).close()
            except OSError as exc:
                raise fail(param, "the address of a running Dask scheduler", f"{scheduler} ({exc.strerror or exc})",
                           _ADDRESS_FIX) from exc
    try:
        return Client(scheduler, timeout="10s"), True
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise fail(param, "the address of a running Dask scheduler (tcp://host:port)", f"{scheduler} ({exc})",
                   _ADDRESS_FIX) from exc


def _dask(jobs: list[tuple[str, str]], model_dir: str | None, client: Any, fn: Callable) -> Iterator[dict[str, Any]]:
    from distributed import as_completed as dask_completed

    futures = [client.submit(fn, path, rel, model_dir, pure=False) for path, rel in jobs]
    for fut in dask_completed(futures):
        yield fut.result()


def run_batch(
    input_dir: str | os.PathLike,
    output: str | os.PathLike,
    *,
    model_dir: str | os.PathLike | None = None,
    workers: int = 1,
    scheduler: Any = None,
    show_progress: bool = False,
    analyse_fn: Callable[[str, str, str | None], dict[str, Any]] = analyse_one,
    max_cycles: int | None = MAX_CYCLES,
) -> BatchSummary:
    """Analyse every video below ``input_dir`` and append one row per clip to ``output``.

    Parameters
    ----------
    input_dir : path-like
        Folder searched recursively for videos.
    output : path-like
        Results CSV; clips already in it are skipped (resume).
    model_dir : path-like, optional
        A saved model folder; the built-in default model when omitted.
    workers : int
        Local worker processes (ignored with ``scheduler``).
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``tcp://host:port``) or a Client: run on that cluster.
    show_progress : bool
        tqdm bar on stderr.
    analyse_fn : callable
        ``(path, relative_name, model_dir) -> result dict``; a picklable top-level
        function. The default runs :func:`vision_motion.pipeline.analyse`.
    max_cycles : int or None
        Most gait cycles of a clip analysed (the default analysis only), see
        :func:`vision_motion.pipeline.load_pattern`.
    """
    t0 = time.perf_counter()
    workers = check_number(workers, "workers", low=1, integer=True)
    scheduler = check_scheduler(scheduler) if scheduler is not None else None
    if max_cycles is not None:
        max_cycles = check_number(max_cycles, "max_cycles", low=1, integer=True, fix="Use a positive whole number (0 on the command line: no bound).")
    out = check_output_path(output)
    root = Path(os.fspath(input_dir))
    files = find_videos(root)
    if out.suffix.lower() in VIDEO_EXTENSIONS:
        check_not_input(out, files)
    mdir = None if model_dir is None else str(Path(os.fspath(model_dir)).resolve())
    if mdir is not None:
        _model(mdir)  # fail fast on a bad model folder, before any row is written
    client, own = _connect(scheduler) if scheduler is not None else (None, False)
    if analyse_fn is analyse_one and max_cycles != MAX_CYCLES:
        analyse_fn = partial(analyse_one, max_cycles=max_cycles)  # picklable for the workers
    try:
        writer = _RowWriter(out)  # locked: a second run on the same file is refused
        try:
            done = read_done(out)
            jobs = [(str(p), p.relative_to(root).as_posix()) for p in files]
            todo = [j for j in jobs if j[1] not in done]
            log.info("%d clips, %d already done, %d to run", len(jobs), len(jobs) - len(todo), len(todo))
            writer.start()
            ok = failed = 0
            results = _dask(todo, mdir, client, analyse_fn) if client is not None else _local(todo, mdir, workers, analyse_fn)
            for result in progress(results, enabled=show_progress, desc="clips", total=len(todo), unit="clip"):
                writer.write(_format_row(result))
                if result.get("error"):
                    failed += 1
                else:
                    ok += 1
        finally:
            writer.close()
    finally:
        if own:
            client.close()
    return BatchSummary(total=len(jobs), skipped=len(jobs) - len(todo), succeeded=ok, failed=failed,
                        seconds=time.perf_counter() - t0, output=out)
