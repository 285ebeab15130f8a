"""BLAS threads for the small matrices of the chain: one thread per process.

The chain's linear algebra is small (least squares on a few hundred rows and
a dozen columns) and called often; on such matrices a multi-threaded BLAS
spends more time waking and synchronising its threads than computing, and
with several processes it oversubscribes the cores (measured by
``scripts/bench_scaling.py``). Every command runs inside
:func:`blas_threads`; the user's own thread settings win.
"""
from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

__all__ = ["BLAS_ENV", "blas_threads"]

BLAS_ENV: tuple[str, ...] = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS",
                             "OMP_NUM_THREADS")
"""Variables that set the BLAS thread count of a library when it loads; any of them set by the user disables :func:`blas_threads`."""


@contextlib.contextmanager
def blas_threads(limit: int = 1) -> Iterator[None]:
    """Run the body with at most ``limit`` BLAS threads, unless the user set a thread variable of :data:`BLAS_ENV`.

    Libraries loaded in the body (numpy's and scipy's OpenBLAS read their
    variable once, when they load) get the variables, and keep that limit;
    libraries loaded already are limited through threadpoolctl for the
    duration of the body.
    """
    if any(os.environ.get(v) for v in BLAS_ENV):
        yield
        return
    ours = BLAS_ENV[:-1]  # OMP_NUM_THREADS is left to the user: it also sizes other OpenMP pools
    os.environ.update({v: str(limit) for v in ours})
    try:
        if "numpy" not in sys.modules and "scipy" not in sys.modules:
            yield
            return
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=limit, user_api="blas"):
            yield
    finally:  # a library loaded in the body keeps its single thread; subprocesses started later do not inherit it
        for v in ours:
            os.environ.pop(v, None)
