"""Batch processing of whole folders of clips, resumable, local or on a Dask cluster.

One CSV row per clip (:data:`COLUMNS`). Rows are appended and flushed as each
clip finishes, so a killed run loses nothing that was finished, and a re-run
skips the clips already in the CSV. A clip that fails gives a row with the
``error`` column set instead of aborting the batch.

The CSV is plain (one header row, any CSV reader or ``pandas.read_csv`` reads
it); its format version is the ``csv_version`` column of every row
(:data:`CSV_VERSION`). A results file of format 1 (:data:`V1_COLUMNS`, before
the confidence and quality columns) is upgraded in place when a run resumes it:
its rows are kept, with the new columns empty and ``csv_version`` 1.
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

from ._io import VIDEO_EXTENSIONS, atomic_path
from ._log import get_logger, progress
from ._validation import check_not_input, check_number, check_output_path, fail
from .errors import VisionMotionError
from .preprocess import MAX_CYCLES

log = get_logger(__name__)

V1_COLUMNS: tuple[str, ...] = (
    "file", "label", "best_score", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree",
    "period_s", "seconds", "error", "scores",
)
"""Columns of format 1 of the results CSV (``scores`` is a JSON object class -> D_k); the first columns of every format."""

_ESTIMATES: tuple[str, ...] = ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree")

CSV_VERSION: int = 2
"""Format of the results CSV this version writes (the ``csv_version`` column of each row)."""

COLUMNS: tuple[str, ...] = (
    *V1_COLUMNS, "probability", "fit_quality", "limp_probability", *(f"{k}_{end}" for k in _ESTIMATES for end in ("lo", "hi")),
    "n_warnings", "warnings", "quality_poor", "quality_cause", "frames_used", "frames_decoded", "min_visible_fraction",
    "csv_version",
)
"""Columns of the results CSV, in order: :data:`V1_COLUMNS`, then the confidence (``probability``, ``fit_quality``,
``limp_probability``: the asymmetric-gait detector's, the bounds ``<param>_lo``, ``<param>_hi`` of each 90 % ``<param>_interval``), ``n_warnings`` and ``warnings`` (a
JSON list: the model's warnings, then the quality report's), the quality report (``quality_poor`` true/false,
``quality_cause``, ``frames_used``, ``frames_decoded``, ``min_visible_fraction``: the least visible marker's share of
the frames used) and ``csv_version``. Empty where a value does not apply (an error row; a pattern file has no
quality report)."""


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
    """Files already present in a results CSV (empty set if it does not exist or is empty); see :func:`read_results`."""
    return read_results(output)[1]


def _header_version(output: Path, header: list[str]) -> int:
    if tuple(header) == COLUMNS:
        return CSV_VERSION
    if tuple(header) == V1_COLUMNS:
        return 1
    if header[:1] == ["file"] and "csv_version" in header:
        raise fail("output", f"a results CSV of format {CSV_VERSION} or 1", f"{output} of another format (columns {','.join(header)})",
                   "It was written by a newer vision_motion: use that version, or choose another output file.")
    raise fail("output", f"a results CSV with columns {','.join(COLUMNS)}", f"{output} with columns {','.join(header)}",
               "It was written by another program: choose another output file.")


def read_results(output: Path) -> tuple[int | None, set[str]]:
    """The format version of a results CSV and the files already in it.

    Returns ``(None, set())`` if the file does not exist or is empty. The
    version is :data:`CSV_VERSION` for :data:`COLUMNS`, 1 for
    :data:`V1_COLUMNS`. A last row cut off by a kill (no final newline) is
    ignored, so that clip is processed again. A file that is not a results CSV
    of either format, or is damaged (not UTF-8, binary, an unclosed quote, a
    field over the csv module's limit, a row of the wrong length), is refused
    naming the line.
    """
    if not output.exists() or output.stat().st_size == 0:
        return None, set()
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
            return None, done
        version = _header_version(output, header)
        width = len(header)
        line = reader.line_num + 1
        for row in reader:
            if row and (len(row) != width or not row[0]):
                raise _damaged(output, line, f"{len(row)} fields instead of {width}" if row[0] else "no file name")
            if row:
                done.add(row[0])
            line = reader.line_num + 1
    except csv.Error as exc:
        raise _damaged(output, line, str(exc)) from exc
    return version, done


def _number(value: Any) -> str:
    return "" if value is None else f"{float(value):.6g}"


def format_row(result: dict[str, Any]) -> str:
    """One CSV line (with its newline) of :data:`COLUMNS` for the result of one clip (:func:`analyse_one`)."""
    scores = result.get("scores") or {}
    row: dict[str, Any] = {
        "file": result["file"],
        "label": result.get("label", ""),
        "best_score": max(scores.values()) if scores else "",
        "scores": json.dumps(scores, sort_keys=True) if scores else "",
        "csv_version": CSV_VERSION,
    }
    for key in (*_ESTIMATES, "period_s", "seconds", "probability", "fit_quality", "limp_probability"):
        row[key] = _number(result.get(key))
    for key in _ESTIMATES:
        bounds = result.get(f"{key}_interval")
        if bounds is not None:
            row[f"{key}_lo"], row[f"{key}_hi"] = (_number(b) for b in bounds)
    error = result.get("error") or ""
    row["error"] = error
    quality = result.get("quality") or {}
    if not error:
        warnings = [*(result.get("warnings") or ()), *(quality.get("warnings") or ())]
        row["n_warnings"] = len(warnings)
        row["warnings"] = json.dumps([str(w) for w in warnings])
    if quality:
        visible = quality.get("visible") or {}
        row.update(quality_poor="true" if quality.get("poor") else "false", quality_cause=quality.get("cause") or "",
                   frames_used=quality.get("frames_used", ""), frames_decoded=quality.get("frames_decoded", ""),
                   min_visible_fraction=_number(min(visible.values())) if visible else "")
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([row.get(c, "") for c in COLUMNS])
    return buf.getvalue()


def upgrade_v1(text: str) -> str:
    """The rows of a format-1 results CSV (``text``, whole lines) as format :data:`CSV_VERSION` (new columns empty, ``csv_version`` 1)."""
    rows = list(csv.reader(io.StringIO(text), strict=True))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for row in rows[1:]:
        if row:
            old = dict(zip(V1_COLUMNS, row))
            w.writerow([old.get(c, "1" if c == "csv_version" else "") for c in COLUMNS])
    return buf.getvalue()


class _RowWriter:
    """The results file, locked against a second batch run; appends whole rows with one ``write`` each, flushed to disk."""

    def __init__(self, path: Path) -> None:
        self._path = path
        self._fd = self._open_locked(path)

    @staticmethod
    def _open_locked(path: Path) -> int:
        fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            if os.fstat(fd).st_ino != os.stat(path).st_ino:  # replaced (upgraded) by another run meanwhile
                raise OSError("replaced")
        except OSError as exc:
            os.close(fd)
            raise fail("output", "a results file no other batch run is writing", f"{path} (another 'vision-motion batch' holds it)",
                       "Wait for that run to finish, or write to another file.") from exc
        return fd

    def start(self, upgrade: bool = False) -> None:
        """Drop a row cut off by a kill, upgrade a format-1 file (``upgrade``), and write the header into an empty file."""
        size = os.fstat(self._fd).st_size
        if size:
            data = os.pread(self._fd, size, 0)
            keep = data.rfind(b"\n") + 1
            if keep != size:
                os.ftruncate(self._fd, keep)
            size = keep
            if upgrade:
                self._upgrade(data[:keep].decode("utf-8"))
                return
        if size == 0:
            self.write(",".join(COLUMNS) + "\n")

    def _upgrade(self, text: str) -> None:
        """Replace the format-1 file by its format-2 form (written aside and renamed), then hold the new file."""
        new = upgrade_v1(text)
        with atomic_path(self._path) as tmp:
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(new)
                fh.flush()
                os.fsync(fh.fileno())
        old, self._fd = self._fd, self._open_locked(self._path)
        os.close(old)
        n = new.count("\n") - 1
        log.warning("%s: upgraded from results format 1 to %d; its %d rows keep their answers without the confidence and "
                    "quality columns (csv_version 1): delete those rows to analyse their clips again", self._path,
                    CSV_VERSION, n)

    def write(self, line: str) -> None:
        os.write(self._fd, line.encode("utf-8"))
        os.fsync(self._fd)

    def close(self) -> None:
        os.close(self._fd)  # releases the lock


@lru_cache(maxsize=4)
def _model(model_dir: str | None) -> Any:
    from .model import default_model, load_model

    return default_model() if model_dir is None else load_model(model_dir)


def analyse_one(path: str, rel: str, model_dir: str | None, max_cycles: int | None = MAX_CYCLES,
                tracker_options: Any = None) -> dict[str, Any]:
    """Analyse one clip in a worker; never raises (errors become the ``error`` field).

    ``tracker_options``: a :class:`vision_motion.pipeline.TrackingOptions` (None = the defaults).
    """
    from threadpoolctl import threadpool_limits

    from .pipeline import analyse

    t0 = time.perf_counter()
    try:
        # parallelism is over clips: one BLAS thread per worker avoids oversubscribing the cores
        with threadpool_limits(limits=1):
            result = analyse(path, model=_model(model_dir), max_cycles=max_cycles, tracker_options=tracker_options)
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


DECODER_THREADS_ENV: str = "OPENCV_FFMPEG_THREADS"
"""OpenCV's variable for FFmpeg's decoding threads per video; a local worker sets it (:func:`decoder_threads`) unless the user did."""


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


def decoder_threads(workers: int) -> int:
    """FFmpeg decoding threads per video for ``workers`` local workers: the cores shared out, at least one.

    FFmpeg's default is one thread per core in every worker, so that several
    workers oversubscribe the cores and pay for the threads' hand-overs; one
    worker keeps the default (decoding then overlaps its tracking). Measured
    by ``scripts/bench_batch.py``.
    """
    return max(1, _cores() // max(1, workers))


def _worker_init(parent: int, model_dir: str | None = None, load: bool = False, decoders: int | None = None) -> None:
    """Make a local worker exit when the batch process dies, even by SIGKILL, and load the model before the first clip.

    On Linux the kernel sends the worker SIGTERM (``prctl(PR_SET_PDEATHSIG)``);
    everywhere a daemon thread also polls the parent's pid. A forked worker
    finds the model in the cache it inherited; a spawned one loads it here
    (``load``: the default analysis, which uses it). ``decoders``: FFmpeg
    decoding threads per video (:data:`DECODER_THREADS_ENV`, unless the user set it).
    """
    if decoders is not None:
        os.environ.setdefault(DECODER_THREADS_ENV, str(decoders))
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
    if not load:
        return
    try:
        _model(model_dir)
    except VisionMotionError:  # reported by the first clip's row, as without the warm start
        pass


def _uses_model(fn: Callable) -> bool:
    """Whether ``fn`` is the default analysis (possibly with bound options), which loads the model."""
    return (fn.func if isinstance(fn, partial) else fn) is analyse_one


def _pool_context() -> Any:
    """``fork`` where the OS has it (workers start warm: a copy of the parent's imports, model and loaded kernels), else the default."""
    import multiprocessing

    return multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None


def warm_up(model_dir: str | None) -> None:
    """Load the model and the compiled kernels of the default analysis in this process (analysing one of the model's prototypes).

    Workers forked afterwards inherit them, instead of each paying the
    imports, the model load and the kernels' load from the disk cache before
    its first clip (measured by ``scripts/bench_batch.py``). A failure is
    logged and left to the clips' rows.
    """
    from threadpoolctl import threadpool_limits

    from .pipeline import analyse  # noqa: F401 - the stage modules a clip imports
    from .tracking import load_kernels

    try:
        with threadpool_limits(limits=1):
            model = _model(model_dir)
            model.analyse(model.prototype_points_[0])
            load_kernels()
            _warm_filling()
    except Exception as exc:  # noqa: BLE001 - the warm start is an optimisation; each clip still reports its own error
        log.debug("warm-up failed (%s: %s); workers start cold", type(exc).__name__, exc)


def _warm_filling() -> None:
    """Load the symmetry kernel that filling a clip's hidden markers uses (a delay fit on a synthetic gait)."""
    import numpy as np

    from .markers import N_MARKERS
    from .symmetry import fit_delay

    period = 20.0
    t = np.arange(3 * int(period))[:, None, None]
    phase = np.linspace(0.0, np.pi, N_MARKERS)[None, :, None] + np.array([0.0, 1.0])
    fit_delay(0.3 * np.sin(2 * np.pi * t / period + phase), period, "left")


def largest_first(jobs: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The jobs ``(path, relative name)`` by decreasing file size (the order of ``jobs`` on ties; a missing file last).

    Handed out to the workers in this order, the long clips start first and
    the last clips to finish are short ones, so no worker is left alone with a
    long clip at the end (measured by ``scripts/bench_batch.py``).
    """
    def size(job: tuple[str, str]) -> int:
        try:
            return os.stat(job[0]).st_size
        except OSError:
            return -1

    return sorted(jobs, key=size, reverse=True)


def _local(jobs: list[tuple[str, str]], model_dir: str | None, workers: int, fn: Callable) -> Iterator[dict[str, Any]]:
    """Results of ``fn`` on every job, in the order they finish; with several workers they are forked from a warm parent (:func:`warm_up`)."""
    if workers == 1 or len(jobs) <= 1:
        for path, rel in jobs:
            yield fn(path, rel, model_dir)
        return
    load = _uses_model(fn)
    if load and _pool_context() is not None:
        warm_up(model_dir)
    workers = min(workers, len(jobs))
    with ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(), initializer=_worker_init,
                             initargs=(os.getpid(), model_dir, load, decoder_threads(workers))) as pool:
        futures = [pool.submit(fn, path, rel, model_dir) for path, rel in largest_first(jobs)]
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
    tracker_options: Any = None,
    format_error: Callable[[str], str] | None = None,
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
    tracker_options : TrackingOptions or mapping, optional
        Tracker settings of every clip (the default analysis only), see
        :class:`vision_motion.pipeline.TrackingOptions`; checked before anything is written.
    format_error : callable, optional
        ``message -> message`` applied to each error row's message before it is
        written (the command line names its options in the advice this way).
    """
    t0 = time.perf_counter()
    workers = check_number(workers, "workers", low=1, integer=True)
    scheduler = check_scheduler(scheduler) if scheduler is not None else None
    if max_cycles is not None:
        max_cycles = check_number(max_cycles, "max_cycles", low=1, integer=True, fix="Use a positive whole number (0 on the command line: no bound).")
    if tracker_options is not None:
        from .pipeline import tracking_options

        tracker_options = tracking_options(tracker_options)
    out = check_output_path(output)
    root = Path(os.fspath(input_dir))
    files = find_videos(root)
    if out.suffix.lower() in VIDEO_EXTENSIONS:
        check_not_input(out, files)
    mdir = None if model_dir is None else str(Path(os.fspath(model_dir)).resolve())
    if mdir is not None:
        _model(mdir)  # fail fast on a bad model folder, before any row is written
    client, own = _connect(scheduler) if scheduler is not None else (None, False)
    if analyse_fn is analyse_one and (max_cycles != MAX_CYCLES or tracker_options is not None):
        analyse_fn = partial(analyse_one, max_cycles=max_cycles, tracker_options=tracker_options)  # picklable for the workers
    try:
        writer = _RowWriter(out)  # locked: a second run on the same file is refused
        try:
            version, done = read_results(out)
            jobs = [(str(p), p.relative_to(root).as_posix()) for p in files]
            todo = [j for j in jobs if j[1] not in done]
            log.info("%d clips, %d already done, %d to run", len(jobs), len(jobs) - len(todo), len(todo))
            writer.start(upgrade=version == 1)
            ok = failed = 0
            results = _dask(todo, mdir, client, analyse_fn) if client is not None else _local(todo, mdir, workers, analyse_fn)
            for result in progress(results, enabled=show_progress, desc="clips", total=len(todo), unit="clip"):
                if format_error is not None and result.get("error"):
                    result = {**result, "error": format_error(str(result["error"]))}
                writer.write(format_row(result))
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
