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
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

from ._io import VIDEO_EXTENSIONS
from ._log import get_logger, progress
from ._validation import check_number, check_output_path, fail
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


def read_done(output: Path) -> set[str]:
    """Files already present in a results CSV (empty set if it does not exist)."""
    if not output.exists() or output.stat().st_size == 0:
        return set()
    text = output.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]  # a row cut off by a kill: process that clip again
    reader = csv.reader(io.StringIO("".join(lines)))
    header = next(reader, None)
    if header is None:
        return set()
    if tuple(header) != COLUMNS:
        raise fail("output", f"a results CSV with columns {','.join(COLUMNS)}", f"{output} with columns {','.join(header)}",
                   "It was written by another program or version: choose another output file.")
    return {row[0] for row in reader if row}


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
    """Appends whole rows with one ``write`` each and flushes them to disk."""

    def __init__(self, path: Path) -> None:
        fresh = not path.exists() or path.stat().st_size == 0
        if not fresh:
            self._truncate_partial_row(path)
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if fresh:
            self.write(",".join(COLUMNS) + "\n")

    @staticmethod
    def _truncate_partial_row(path: Path) -> None:
        data = path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def write(self, line: str) -> None:
        os.write(self._fd, line.encode("utf-8"))
        os.fsync(self._fd)

    def close(self) -> None:
        os.close(self._fd)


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


def _local(jobs: list[tuple[str, str]], model_dir: str | None, workers: int, fn: Callable) -> Iterator[dict[str, Any]]:
    if workers == 1:
        for path, rel in jobs:
            yield fn(path, rel, model_dir)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(fn, path, rel, model_dir) for path, rel in jobs]
        for fut in as_completed(futures):
            yield fut.result()


def _dask(jobs: list[tuple[str, str]], model_dir: str | None, scheduler: Any, fn: Callable) -> Iterator[dict[str, Any]]:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError as exc:
        raise fail("scheduler", "dask.distributed installed", "it is missing", "pip install 'vision-motion[dask]'") from exc
    client = scheduler if isinstance(scheduler, Client) else None
    own = client is None
    if own:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise fail("scheduler", "the address of a running Dask scheduler (tcp://host:port)", str(scheduler),
                       "Start one with 'dask scheduler' and 'dask worker ADDRESS'.") from exc
    try:
        futures = [client.submit(fn, path, rel, model_dir, pure=False) for path, rel in jobs]
        for fut in dask_completed(futures):
            yield fut.result()
    finally:
        if own:
            client.close()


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
    if max_cycles is not None:
        max_cycles = check_number(max_cycles, "max_cycles", low=1, integer=True, fix="Use a positive whole number (0 on the command line: no bound).")
    out = check_output_path(output)
    root = Path(os.fspath(input_dir))
    files = find_videos(root)
    done = read_done(out)
    jobs = [(str(p), p.relative_to(root).as_posix()) for p in files]
    todo = [j for j in jobs if j[1] not in done]
    mdir = None if model_dir is None else str(Path(os.fspath(model_dir)).resolve())
    if mdir is not None:
        _model(mdir)  # fail fast on a bad model folder, before any row is written
    log.info("%d clips, %d already done, %d to run", len(jobs), len(jobs) - len(todo), len(todo))
    if analyse_fn is analyse_one and max_cycles != MAX_CYCLES:
        analyse_fn = partial(analyse_one, max_cycles=max_cycles)  # picklable for the workers
    writer = _RowWriter(out)
    ok = failed = 0
    try:
        results = _dask(todo, mdir, scheduler, analyse_fn) if scheduler is not None else _local(todo, mdir, workers, analyse_fn)
        for result in progress(results, enabled=show_progress, desc="clips", total=len(todo), unit="clip"):
            writer.write(_format_row(result))
            if result.get("error"):
                failed += 1
            else:
                ok += 1
    finally:
        writer.close()
    return BatchSummary(total=len(jobs), skipped=len(jobs) - len(todo), succeeded=ok, failed=failed,
                        seconds=time.perf_counter() - t0, output=out)
