"""Inputs of the compiled kernel for one reference (cached), and the call that runs it.

The kernel (:mod:`vision_motion.correspondence._kernel`) is the one engine; this
module prepares what it needs once per reference -- the reference on the
grid of the continuous step with its products, the pattern-independent parts
of the errors, the trigonometric coefficients, the sine projector of the
smooth time map and the DP's step rule (:mod:`vision_motion.correspondence._steps`) --
and hands them over read-only.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._compiled import bind, compiled
from .._trig import trig_matrix
from ..containers import N_STEPS
from . import _steps
from ._interp import coefficients


@dataclass(frozen=True)
class Grid:
    """The reference on the grid searched by the continuous step, with the products it needs.

    ``rows (R, D)``: reference samples at grid times ``j / factor`` (steps);
    ``norm (R,)``: ``|rows|^2``; ``cross (R-1,)``: ``rows[j+1] . rows[j]``;
    ``diff2 (R-1,)``: ``|rows[j+1] - rows[j]|^2``.
    """

    rows: np.ndarray
    norm: np.ndarray
    cross: np.ndarray
    diff2: np.ndarray
    factor: int

    @classmethod
    def of(cls, rows: np.ndarray, factor: int) -> Grid:
        norm = np.einsum("rd,rd->r", rows, rows)
        cross = np.einsum("rd,rd->r", rows[1:], rows[:-1])
        return cls(rows, norm, cross, norm[1:] - 2.0 * cross + norm[:-1], factor)


def _kernel(name: str = "solve_local") -> Any:
    """The compiled :func:`vision_motion.correspondence._kernel.solve_local` (or ``solve_one``; numba, a dependency)."""
    fn = compiled("correspondence._kernel", name)
    if fn is None:  # pragma: no cover - numba is a dependency
        raise ImportError("vision_motion.correspondence needs numba (pip install numba)")
    return fn


def solve(ref: np.ndarray, pats: np.ndarray, lam: float, u: int, tau_modes: int = 0) -> tuple[np.ndarray, ...]:
    """Correspondence of flattened cycles (eq. 11-17 and the options of :func:`~vision_motion.correspondence.correspond`).

    Parameters
    ----------
    ref : ndarray, shape (N_STEPS, D)
    pats : ndarray, shape (B, N_STEPS, D)
    lam : float
        Per step^2.
    u : int
        Upsampling of the reference for the continuous step (1 = the paper's algorithm).
    tau_modes : int
        Sine modes of the smooth time map; 0 = off.

    Returns
    -------
    tau (B, N), xi (B, N, D), cost (B,), path (B, N) int64
    """
    key = np.ascontiguousarray(ref, dtype=np.float64).tobytes()
    last = LAST[0]  # one read of an immutable tuple: consistent across threads
    # the same reference again: its bytes compared (not hashed) with the last one's
    if not (last[0] == key and last[1] == lam and last[2] == u and last[3] == tau_modes and last[4] == ref.shape[1]):
        last = prepare(key, lam, u, tau_modes, ref.shape[1])
    return last[6](read_only(pats))


def prepare(key: bytes, lam: float, u: int, tau_modes: int, dim: int) -> tuple[Any, ...]:
    """Prepare (or take from the cache) the kernel's inputs for a checked reference and remember them in :data:`LAST`.

    Parameters
    ----------
    key : bytes
        The checked reference's (N_STEPS, dim) float64 bytes (C order).
    lam, u, tau_modes : see :func:`solve`.
    dim : int
        Flattened spatial dimension.

    Returns
    -------
    tuple
        The new value of ``LAST[0]``: ``(key, lam, u, tau_modes, dim, inputs, kernel, kernel_one)``, where
        ``kernel(pats)`` runs the compiled correspondence of ``pats (B, N_STEPS, dim)`` (read-only,
        C-contiguous float64) and ``kernel_one(pat, tau, xi, path)`` that of one pattern into the given arrays
        (:func:`vision_motion.correspondence._kernel.solve_local` and ``solve_one`` with ``inputs`` bound,
        :func:`vision_motion._compiled.bind`).
    """
    inputs = _reference_inputs(key, dim, int(u), float(lam), int(tau_modes))
    last = LAST[0] = (key, lam, u, tau_modes, dim, inputs, bind(_kernel(), inputs, head=1),
                      bind(_kernel("solve_one"), inputs, head=1))
    return last


LAST: list[tuple[Any, ...]] = [(None,) * 8]
"""``[(key, lam, u, tau_modes, dim, inputs, kernel, kernel_one)]`` of the last reference :func:`prepare` prepared (a model
corresponds pattern after pattern to one reference); ``key`` is its float64 bytes, so a reference equal to it
passed the checks when it was prepared, and an in-place change of the caller's array gives other bytes."""


@functools.lru_cache(maxsize=64)
def _reference_inputs(key: bytes, dim: int, u: int, lam: float, tau_modes: int) -> tuple[Any, ...]:
    """Every kernel argument after the patterns, read-only, for one reference and options (cached: a
    single call then prepares only the patterns)."""
    ref = np.frombuffer(key, dtype=np.float64).reshape(N_STEPS, dim)
    grid, coef = _reference_grid(key, u)
    coarse, dense = _tables(key, u, lam)
    if coef is None:
        coef_re = coef_im = np.zeros((1, dim))
    else:
        coef_re, coef_im = np.ascontiguousarray(coef.real), np.ascontiguousarray(coef.imag)
    proj = sine_projector(tau_modes) if tau_modes else np.zeros((N_STEPS, N_STEPS))
    arrays = (ref, grid.rows, grid.norm, grid.cross, grid.diff2, coarse, dense, coef_re, coef_im, proj)
    return (*map(read_only, arrays), *_step_rule(), lam, u, bool(tau_modes))


def read_only(x: np.ndarray, dtype: type = np.float64) -> np.ndarray:
    """A C-contiguous read-only view of ``dtype`` (one compiled signature for every call; inputs never modified)."""
    out = np.ascontiguousarray(x, dtype=dtype).view()
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=None)
def _step_rule() -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """The DP's advances (a tuple: its length is part of the compiled signature) and band on the 21-step grid."""
    lo, hi = _steps.band(N_STEPS, N_STEPS)
    return tuple(_steps.ADVANCES), read_only(lo, np.int64), read_only(hi, np.int64)


@functools.lru_cache(maxsize=64)
def _tables(key: bytes, u: int, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Pattern-independent parts of the errors (cached with the reference grid):
    ``|ref[r]|^2 + lam (r - m)^2`` on the 21 samples (N, N), and the same on the
    dense grid with ``lam / u^2`` (N, (N-1) u + 1) for the dense-sample search."""
    grid, _ = _reference_grid(key, u)
    m = np.arange(N_STEPS)
    coarse = grid.norm[::u][None, :] + lam * (m[None, :] - m[:, None]) ** 2.0
    r = np.arange(grid.rows.shape[0])
    dense = grid.norm[None, :] + (lam / u**2) * (r[None, :] - u * m[:, None]) ** 2.0
    coarse.setflags(write=False)
    dense.setflags(write=False)
    return coarse, dense


@functools.lru_cache(maxsize=32)
def _reference_grid(key: bytes, u: int) -> tuple[Grid, np.ndarray | None]:
    """The reference's dense grid and trigonometric coefficients (cached: a model corresponds many
    patterns to one reference). ``key`` is the reference's (N_STEPS, D) float64 bytes."""
    ref = np.frombuffer(key, dtype=np.float64).reshape(N_STEPS, -1)
    grid = Grid.of(ref.copy() if u == 1 else trig_matrix(N_STEPS, u) @ ref, u)
    for arr in (grid.rows, grid.norm, grid.cross, grid.diff2):
        arr.setflags(write=False)
    coef = None if u == 1 else coefficients(ref)
    if coef is not None:
        coef.setflags(write=False)
    return grid, coef


@functools.lru_cache(maxsize=None)
def sine_projector(k: int) -> np.ndarray:
    """Least-squares projection (N, N) onto sin(pi j m / (N-1)), j = 1..k (zero at both ends)."""
    m = np.arange(N_STEPS)
    basis = np.sin(np.pi * np.outer(m, np.arange(1, k + 1)) / (N_STEPS - 1))
    proj = basis @ np.linalg.pinv(basis)
    proj.setflags(write=False)
    return proj
