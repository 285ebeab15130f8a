"""Weights of the linear combination of prototype correspondence fields (paper section 5.4, eq. 8-9).

A new pattern, brought into correspondence with the model's reference, has the
fields ``tau (N_STEPS,)`` (steps) and ``xi (N_STEPS, N_MARKERS, 2)`` (hip-head
units). Eq. 4 approximates them by a linear combination of the prototypes'
fields, ``xi ~ sum_p c_p xi_p`` and ``tau ~ sum_p c_p tau_p``. The weights ``c``
are estimated here in two ways:

- :func:`fit_weights_ls` -- least squares, eq. 8: minimise
  ``E_a(c) = int |xi - sum c_p xi_p|^2 + lambda_a (tau - sum c_p tau_p)^2 dt``.
- :class:`MSRMSolver` / :func:`fit_weights_msrm` -- the modified structural risk
  minimisation of eq. 9: minimise ``E_a(c) + c^T W c`` subject to ``c >= 0`` and
  (by default) ``sum(c) = 1``, a convex quadratic programme solved exactly by a
  primal active-set method (``solver="exact"``, numba-compiled); cvxpy stays
  as the reference formulation (``solver="CLARABEL"``, ``"OSQP"``, ``"SCS"``).

The time integral is the trapezoidal rule on the closed cycle (row 0 and row
``N_STEPS - 1`` are the same posture and get half weight each), with ``dt = 1``
cycle, so ``E_a`` does not depend on the number of steps. Both are written as
one least-squares problem on *feature vectors* (:func:`field_features`):
``E_a(c) = |f - F c|^2`` with ``f = [sqrt(w) xi, sqrt(lambda_a w) tau]``.

The penalty matrix ``W`` (:func:`msrm_penalty`) has non-negative elements:

- a **capacity** term on the diagonal, ``capacity * |c|^2`` -- the norm bound
  through which structural risk minimisation limits the capacity (VC dimension)
  of a linear function system; together with ``c >= 0`` it keeps few prototypes
  active, and it is also the diagonal that makes the programme convex;
- an **incompatibility** term off the diagonal, ``W_pq > 0`` for prototypes of
  different styles, growing with the distance of their views (paper Table I and
  Fig. 7: the pattern space is only locally linear, superpositions of prototypes
  that are far apart leave the manifold of natural movements).

Off-diagonal non-negative entries make ``c^T W c`` indefinite; the programme is
convex only when the Hessian of the whole objective, ``2 (F^T F + W_sym)``, is
positive semi-definite on the feasible set. :class:`MSRMSolver` checks this
(:func:`convexity_margin`) and refuses non-convex problems;
:func:`convexify` returns the smallest extra diagonal (capacity) that is needed.

Only this module imports cvxpy, and only inside functions.
"""
from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._compiled import compiled
from ._log import get_logger
from ._validation import check_array, check_choice, check_number, fail
from .containers import N_STEPS
from .errors import SolverError
from .markers import N_MARKERS

log = get_logger(__name__)

DEFAULT_LAMBDA_A: float = 0.1
"""Default trade-off of eq. 8 between temporal and spatial errors of the linear
approximation. Units: ``tau`` in steps of the ``N_STEPS`` grid, ``xi`` in hip-head
units, so ``lambda_a`` converts steps^2 into (hip-head units)^2 summed over the
``2 N_MARKERS`` coordinates. At 0.1 a mismatch of one step counts like a spatial
error of about 0.065 hip-head units on every coordinate."""

SOLVERS = ("exact", "CLARABEL", "OSQP", "SCS")
"""Solvers accepted by :class:`MSRMSolver`: ``"exact"`` (the default), the
active-set method of :class:`MSRMSolver`, which ends on the KKT point to
rounding; the others are cvxpy solvers of the reference formulation, which stop
at their own tolerances (at CLARABEL's defaults visibly short of the optimum in
the weights, because the objective is dominated by the constant ``|f|^2``;
measured by scripts/bench_weights.py)."""

EXACT_TOL: float = 1e-12
"""Relative tolerance of the exact solver's optimality test: a prototype enters
the active set while its bound multiplier is below ``-EXACT_TOL * (max H_pp + max |F^T f|)``
(well above the rounding of those multipliers, so rounding never lets a
prototype in; checked by tests/test_weights.py against the KKT conditions)."""


def time_weights() -> np.ndarray:
    """Trapezoidal quadrature weights of the closed cycle, shape (N_STEPS,), summing to 1."""
    w = np.full(N_STEPS, 1.0 / (N_STEPS - 1))
    w[[0, -1]] *= 0.5
    return w


def _fields(tau: Any, xi: Any, name: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """Validate fields; return (tau (B, S), xi (B, S, M, 2), was_single)."""
    t = np.asarray(tau, dtype=float)
    single = t.ndim == 1
    tau_a = check_array(t[None] if single else t, f"{name}tau", (None, N_STEPS))
    xi_a = check_array(np.asarray(xi, dtype=float)[None] if single else xi, f"{name}xi", (tau_a.shape[0], N_STEPS, N_MARKERS, 2),
                       fix="tau and xi must describe the same patterns (xi has shape (..., N_STEPS, N_MARKERS, 2)).")
    return tau_a, xi_a, single


def field_features(tau: Any, xi: Any, lambda_a: float = DEFAULT_LAMBDA_A) -> np.ndarray:
    """Feature vectors whose squared distance is the error functional E_a of eq. 8.

    Parameters
    ----------
    tau : array_like, shape (N_STEPS,) or (B, N_STEPS)
        Temporal shifts in steps.
    xi : array_like, shape (N_STEPS, N_MARKERS, 2) or (B, N_STEPS, N_MARKERS, 2)
        Spatial shifts in hip-head units.
    lambda_a : float
        Temporal/spatial trade-off (see :data:`DEFAULT_LAMBDA_A`).

    Returns
    -------
    ndarray, shape (D,) or (B, D), D = N_STEPS * (2 N_MARKERS + 1)
        ``[sqrt(w_t) xi_t, sqrt(lambda_a w_t) tau_t]`` with the trapezoidal
        weights ``w_t`` of :func:`time_weights`.
    """
    lambda_a = check_number(lambda_a, "lambda_a", low=0.0)
    tau_a, xi_a, single = _fields(tau, xi, "")
    sw = np.sqrt(time_weights())
    f = np.concatenate([(xi_a * sw[None, :, None, None]).reshape(len(tau_a), -1), tau_a * (np.sqrt(lambda_a) * sw)], axis=1)
    return f[0] if single else f


def prototype_matrix(proto_tau: Any, proto_xi: Any, lambda_a: float) -> np.ndarray:
    """Design matrix F, shape (D, P), of the prototypes' features."""
    pt = check_array(proto_tau, "proto_tau", (None, N_STEPS))
    if len(pt) == 0:
        raise fail("proto_tau", "at least one prototype", "0 prototypes", "Pass the fields of the model's prototypes.")
    px = check_array(proto_xi, "proto_xi", (len(pt), N_STEPS, N_MARKERS, 2),
                     fix="proto_tau and proto_xi must list the same prototypes.")
    return field_features(pt, px, lambda_a).T


def fit_weights_ls(
    tau: Any,
    xi: Any,
    proto_tau: Any,
    proto_xi: Any,
    lambda_a: float = DEFAULT_LAMBDA_A,
    *,
    ridge: float = 0.0,
    sum_to_one: bool = False,
) -> np.ndarray:
    """Least-squares weights of eq. 8, for one pattern or a batch.

    Parameters
    ----------
    tau : array_like, shape (N_STEPS,) or (B, N_STEPS)
        Temporal shifts of the pattern(s) against the reference, in steps.
    xi : array_like, shape (N_STEPS, N_MARKERS, 2) or (B, N_STEPS, N_MARKERS, 2)
        Spatial shifts in hip-head units.
    proto_tau : array_like, shape (P, N_STEPS)
        Temporal shifts of the P prototypes against the same reference.
    proto_xi : array_like, shape (P, N_STEPS, N_MARKERS, 2)
        Spatial shifts of the prototypes.
    lambda_a : float
        Temporal/spatial trade-off of eq. 8.
    ridge : float, default 0
        Optional Tikhonov term ``ridge * |c|^2`` (the paper's "regularised"
        least squares); 0 gives the minimum-norm least-squares solution.
    sum_to_one : bool, default False
        Constrain ``sum(c) = 1`` (an affine combination, solved through the KKT
        system).

    Returns
    -------
    ndarray, shape (P,) or (B, P)
        The weights ``c``.
    """
    ridge = check_number(ridge, "ridge", low=0.0)
    F = prototype_matrix(proto_tau, proto_xi, lambda_a)
    f = np.atleast_2d(field_features(tau, xi, lambda_a))
    P = F.shape[1]
    if not sum_to_one:
        if ridge == 0.0:
            c = np.linalg.pinv(F) @ f.T
        else:
            c = np.linalg.solve(F.T @ F + ridge * np.eye(P), F.T @ f.T)
    else:
        K = np.zeros((P + 1, P + 1))
        K[:P, :P] = F.T @ F + ridge * np.eye(P)
        K[:P, P] = K[P, :P] = 1.0
        rhs = np.vstack([F.T @ f.T, np.ones((1, len(f)))])
        c = (np.linalg.pinv(K) @ rhs)[:P]
    c = c.T
    return c[0] if np.asarray(tau).ndim == 1 else c


# ----------------------------------------------------------------------------- MSRM penalty


def msrm_penalty(
    labels: Sequence[str],
    views_deg: Any,
    *,
    capacity: float = 0.0,
    incompat: float = 1.0,
    same_view: float = 0.25,
    view_scale_deg: float = 25.0,
) -> np.ndarray:
    """The MSRM penalty matrix W of eq. 9 (non-negative elements).

    ``W = capacity * I + incompat * K`` with, for prototypes p != q,
    ``K_pq = 0`` for the same style and, for different styles,
    ``K_pq = same_view + (1 - same_view) * (1 - exp(-d_pq^2 / (2 view_scale_deg^2)))``
    where ``d_pq`` is the Euclidean distance of their view/direction angles.
    Different styles at the same view cost ``same_view`` (paper Table I: "+"),
    different styles at far-apart views cost up to 1 ("-").

    Parameters
    ----------
    labels : sequence of str, length P
        Style of each prototype.
    views_deg : array_like, shape (P, V)
        View parameters of each prototype in degrees (e.g. azimuth and
        elevation); use zeros when the prototypes have no views.
    capacity : float, default 0
        Diagonal capacity term (add at least what :func:`convexify` asks for).
    incompat, same_view, view_scale_deg : float
        Strength of the incompatibility penalty, its floor for different styles
        at the same view, and its angular scale in degrees.

    Returns
    -------
    ndarray, shape (P, P), symmetric, non-negative
    """
    labels = [str(lab) for lab in labels]
    v = check_array(views_deg, "views_deg", (len(labels), None))
    capacity = check_number(capacity, "capacity", low=0.0)
    incompat = check_number(incompat, "incompat", low=0.0)
    same_view = check_number(same_view, "same_view", low=0.0, high=1.0)
    scale = check_number(view_scale_deg, "view_scale_deg", low=0.0, low_inclusive=False)
    d2 = ((v[:, None, :] - v[None, :, :]) ** 2).sum(-1)
    far = same_view + (1.0 - same_view) * (1.0 - np.exp(-d2 / (2.0 * scale**2)))
    lab = np.asarray(labels)
    K = np.where(lab[:, None] != lab[None, :], far, 0.0)
    return capacity * np.eye(len(labels)) + incompat * K


def _tangent_basis(P: int) -> np.ndarray:
    """Orthonormal basis (P, P-1) of the subspace sum(d) = 0."""
    q, _ = np.linalg.qr(np.hstack([np.ones((P, 1)), np.eye(P)[:, : P - 1]]))
    return q[:, 1:]


def convexity_margin(gram: Any, W: Any, *, sum_to_one: bool = True) -> float:
    """Smallest eigenvalue of the MSRM objective's Hessian / 2 on the feasible set.

    Parameters
    ----------
    gram : array_like, shape (P, P)
        ``F^T F``, the Gram matrix of the prototypes' features (E_a's Hessian / 2).
    W : array_like, shape (P, P)
        Penalty matrix (symmetrised here).
    sum_to_one : bool
        With the constraint ``sum(c) = 1`` only directions with ``sum(d) = 0``
        matter, so the Hessian is projected onto that subspace.

    Returns
    -------
    float
        ``>= 0`` (up to rounding) when the programme is convex.
    """
    G = check_array(gram, "gram", (None, None))
    Wm = check_array(W, "W", G.shape)
    H = G + 0.5 * (Wm + Wm.T)
    if sum_to_one and len(H) > 1:
        B = _tangent_basis(len(H))
        H = B.T @ H @ B
    return float(np.linalg.eigvalsh(H)[0])


def convexify(gram: Any, W: Any, *, sum_to_one: bool = True, margin: float = 0.0) -> np.ndarray:
    """Return ``W + delta I`` with the smallest ``delta >= 0`` that makes the MSRM programme convex.

    ``delta = max(0, margin - convexity_margin(gram, W))``: the capacity term
    the incompatibility penalty needs (``margin > 0`` asks for strict
    convexity, i.e. a unique solution).
    """
    Wm = check_array(W, "W", (None, None))
    delta = max(0.0, float(margin) - convexity_margin(gram, Wm, sum_to_one=sum_to_one))
    return Wm + delta * np.eye(len(Wm))


# ----------------------------------------------------------------------------- exact solver


def _active_set_kernel(H, G, sum_to_one, tol_rel, floor, max_iter, out, iters):  # pragma: no cover - compiled
    """Exact MSRM weights: a primal active-set method (Lawson-Hanson) on each row ``g`` of ``G``.

    Minimises ``c^T H c - 2 g^T c`` subject to ``c >= 0`` and, if ``sum_to_one``,
    ``sum(c) = 1``. The free prototypes are one pivot ``p`` (with the sum
    constraint) and the reduced variables ``idx[:n]``; with ``c = e_p + Z y``,
    ``Z = [e_i - e_p]``, the sub-problem on the free set is the linear system
    ``K y = r`` with ``K = Z^T H Z`` (positive definite because the programme is
    convex on ``sum(d) = 0``; ``H`` itself may be indefinite) and ``r = Z^T (g - H e_p)``,
    solved through a Cholesky factor ``L`` that grows by one row when a
    prototype enters and is kept triangular by Givens rotations when one leaves.
    Starts at the best vertex (or at 0 without the sum constraint); adds the
    prototype of most negative bound multiplier ``(H c - g)_j - mu`` until none
    is below ``-tol_rel * (max H_jj + max |g|)``; pivots below ``floor`` are
    raised to it (only a semi-definite programme reaches it).

    Parameters
    ----------
    H : ndarray, shape (P, P)
        ``F^T F + W_sym``.
    G : ndarray, shape (B, P)
        ``F^T f`` per pattern.
    sum_to_one : bool
    tol_rel, floor : float
    max_iter : int
        Bound on the prototypes entering per pattern.
    out : ndarray, shape (B, P)
        Receives the weights.
    iters : ndarray, shape (B,), int64
        Receives the number of iterations, -1 where ``max_iter`` was reached.
    """
    P = H.shape[0]
    hmax = 0.0
    for i in range(P):
        hmax = max(hmax, abs(H[i, i]))
    L = np.zeros((P, P))
    idx = np.zeros(P, np.int64)
    r = np.zeros(P)
    z = np.zeros(P)
    col = np.zeros(P)
    grad = np.zeros(P)
    c = np.zeros(P)
    free = np.zeros(P, np.bool_)
    blocked = np.zeros(P, np.bool_)
    for b in range(G.shape[0]):
        g = G[b]
        gmax = 0.0
        for i in range(P):
            gmax = max(gmax, abs(g[i]))
        tol = tol_rel * (hmax + gmax)
        c[:] = 0.0
        free[:] = False
        blocked[:] = False
        n = 0
        p = 0
        if sum_to_one:
            best = np.inf
            for j in range(P):
                v = H[j, j] - 2.0 * g[j]
                if v < best:
                    best, p = v, j
            c[p] = 1.0
            free[p] = True
        it = 0
        done = False
        while it < max_iter:
            it += 1
            # bound multipliers lam_j = (H c - g)_j - mu; mu is the pivot's (lam_p = 0); rows of H are contiguous
            for j in range(P):
                grad[j] = -g[j]
            for k in range(-1 if sum_to_one else 0, n):
                i = p if k < 0 else idx[k]
                ci = c[i]
                for j in range(P):
                    grad[j] += ci * H[i, j]
            mu = grad[p] if sum_to_one else 0.0
            jbest = -1
            lbest = -tol
            for j in range(P):
                if not (free[j] or blocked[j]) and grad[j] - mu < lbest:
                    lbest, jbest = grad[j] - mu, j
            if jbest < 0:
                done = True
                break
            j = jbest
            # j enters: one more row of L (L L^T = K on the reduced variables)
            for k in range(n):
                i = idx[k]
                col[k] = H[i, j] - H[i, p] - H[j, p] + H[p, p] if sum_to_one else H[i, j]
            d2 = H[j, j] - 2.0 * H[j, p] + H[p, p] if sum_to_one else H[j, j]
            for k in range(n):
                s = col[k]
                for m in range(k):
                    s -= L[k, m] * L[n, m]
                L[n, k] = s / L[k, k]
                d2 -= L[n, k] * L[n, k]
            L[n, n] = np.sqrt(max(d2, floor))
            idx[n] = j
            r[n] = g[j] - g[p] - H[j, p] + H[p, p] if sum_to_one else g[j]
            n += 1
            free[j] = True
            first = True
            while True:
                # minimiser z of the sub-problem on the free set (zp: the pivot's weight)
                for k in range(n):
                    s = r[k]
                    for m in range(k):
                        s -= L[k, m] * z[m]
                    z[k] = s / L[k, k]
                for k in range(n - 1, -1, -1):
                    s = z[k]
                    for m in range(k + 1, n):
                        s -= L[m, k] * z[m]
                    z[k] = s / L[k, k]
                zp = 1.0
                allpos = True
                for k in range(n):
                    zp -= z[k]
                    if z[k] <= 0.0:
                        allpos = False
                if sum_to_one and zp <= 0.0:
                    allpos = False
                if allpos:
                    for k in range(n):
                        c[idx[k]] = z[k]
                    if sum_to_one:
                        c[p] = zp
                    blocked[:] = False
                    break
                if first and z[n - 1] <= 0.0:
                    # rounding: j cannot enter after all; leave it out until the free set changes
                    n -= 1
                    free[j] = False
                    blocked[j] = True
                    break
                first = False
                # step from c toward z until the first weight reaches 0
                alpha = 1.0
                kmin = -2
                for k in range(n):
                    if z[k] <= 0.0:
                        ci = c[idx[k]]
                        a = ci / (ci - z[k])
                        if a < alpha:
                            alpha, kmin = a, k
                if sum_to_one and zp <= 0.0:
                    a = c[p] / (c[p] - zp)
                    if a < alpha:
                        alpha, kmin = a, -1
                for k in range(n):
                    i = idx[k]
                    c[i] += alpha * (z[k] - c[i])
                if sum_to_one:
                    c[p] += alpha * (zp - c[p])
                if kmin >= 0:
                    c[idx[kmin]] = 0.0
                elif kmin == -1:
                    c[p] = 0.0
                # every reduced variable at 0 leaves; Givens rotations keep L triangular
                k = n - 1
                while k >= 0:
                    i = idx[k]
                    if c[i] <= 0.0:
                        c[i] = 0.0
                        free[i] = False
                        for q in range(k, n - 1):
                            aa = L[q + 1, q]
                            bb = L[q + 1, q + 1]
                            rr = np.hypot(aa, bb)
                            ch = aa / rr
                            sh = bb / rr
                            for m in range(q + 1, n):
                                x = L[m, q]
                                y = L[m, q + 1]
                                L[m, q] = ch * x + sh * y
                                L[m, q + 1] = ch * y - sh * x
                        for q in range(k, n - 1):
                            for m in range(q + 1):
                                L[q, m] = L[q + 1, m]
                            L[q, q + 1] = 0.0
                            idx[q] = idx[q + 1]
                            r[q] = r[q + 1]
                        n -= 1
                    k -= 1
                if sum_to_one and c[p] <= 0.0:
                    # the pivot leaves: the largest remaining weight becomes the pivot, L is refactored
                    c[p] = 0.0
                    free[p] = False
                    kbest = 0
                    for k in range(n):
                        if c[idx[k]] > c[idx[kbest]]:
                            kbest = k
                    p = idx[kbest]
                    for q in range(kbest, n - 1):
                        idx[q] = idx[q + 1]
                    n -= 1
                    for k in range(n):
                        i = idx[k]
                        r[k] = g[i] - g[p] - H[i, p] + H[p, p]
                        for m in range(k + 1):
                            i2 = idx[m]
                            s = H[i, i2] - H[i, p] - H[i2, p] + H[p, p]
                            for q in range(m):
                                s -= L[k, q] * L[m, q]
                            if m < k:
                                L[k, m] = s / L[m, m]
                            else:
                                L[k, k] = np.sqrt(max(s, floor))
                if not sum_to_one and n == 0:
                    break
        out[b] = c
        iters[b] = it if done else -1


def _exact_kernel() -> Any:
    """:func:`_active_set_kernel` from the ahead-of-time build when present (:mod:`vision_motion._aot`), else :func:`jit_exact_kernel`."""
    return compiled("weights", "_active_set_kernel", jit=jit_exact_kernel)


@functools.lru_cache(maxsize=None)
def jit_exact_kernel() -> Any:
    """:func:`_active_set_kernel` compiled by numba (cached on disk), or the plain Python function without numba."""
    try:
        from numba import njit
    except ImportError:  # pragma: no cover - numba is a dependency
        log.info("numba unavailable: the exact MSRM solver runs as plain Python")
        return _active_set_kernel
    return njit(cache=True, nogil=True)(_active_set_kernel)


# ----------------------------------------------------------------------------- MSRM solver


class MSRMSolver:
    """The MSRM quadratic programme of eq. 9, built once and re-solved per pattern.

    Minimises ``E_a(c) + c^T W c`` over ``c`` subject to ``c >= 0`` (if
    ``nonneg``) and ``sum(c) = 1`` (if ``sum_to_one``). Up to the constant
    ``|f|^2`` the objective is ``c^T H c - 2 g^T c`` with ``H = F^T F + W_sym``
    (per model) and ``g = F^T f`` (per pattern).

    ``solver="exact"`` (default) solves it exactly: with ``nonneg`` by a primal
    active-set method whose sub-problems are linear systems on the prototypes
    with non-zero weight (:func:`_active_set_kernel`; the optimum is sparse, so
    they stay small), without ``nonneg`` by one linear solve with a matrix
    factorised per model. It ends where the KKT conditions hold to rounding.

    The cvxpy solvers (``"CLARABEL"``, ``"OSQP"``, ``"SCS"``) solve the
    reference formulation, the DPP-compliant problem ``minimise |A_c c - b_c|^2``
    with parameters ``A_c`` and ``b_c``. Without the sum constraint ``A_c^T A_c = F^T F + W_sym``
    and ``A_c^T b_c = F^T f``. With it, only directions ``d`` with ``sum(d) = 0``
    matter: with ``B`` an orthonormal basis of them, ``c0 = 1/P`` and a
    square-root factor ``A^T A = B^T H B`` (from its eigen-decomposition),
    ``A_c = A B^T`` and ``b_c = A^{-T} B^T (F^T f - H c0) + A_c c0``;
    the objective then equals ``E_a(c) + c^T W c`` up to a constant on the
    feasible set, and it stays well defined when ``H`` itself is indefinite
    along ``1`` (only the projected Hessian must be positive definite). ``A_c``
    is fixed per model, ``b_c`` changes per pattern; cvxpy compiles once, on
    the first solve (cvxpy is imported only then).

    Why these constraints: the prototypes' fields are measured against their
    centroid, so a convex combination (``c >= 0``, ``sum c = 1``) is a morph
    between prototypes as in section 5.3 -- the reference itself is the uniform
    combination, and the weights read as a distribution over prototypes whose
    share per style is meaningful for eq. 10. Non-negativity also makes the
    solution sparse (the fit is a projection onto the convex hull of the
    prototypes' fields).

    Parameters
    ----------
    proto_tau : array_like, shape (P, N_STEPS)
    proto_xi : array_like, shape (P, N_STEPS, N_MARKERS, 2)
        The prototypes' fields against the reference.
    W : array_like, shape (P, P)
        Penalty matrix (:func:`msrm_penalty`, :func:`convexify`).
    lambda_a : float
        Trade-off of eq. 8.
    nonneg, sum_to_one : bool
        The constraints (both default True).
    solver : {"exact", "CLARABEL", "OSQP", "SCS"}
        The exact solver or a cvxpy solver (see :data:`SOLVERS`).

    Raises
    ------
    InputError
        If the programme is not convex (the message says how much capacity to add).
    """

    def __init__(self, proto_tau: Any, proto_xi: Any, W: Any, lambda_a: float = DEFAULT_LAMBDA_A, *,
                 nonneg: bool = True, sum_to_one: bool = True, solver: str = "exact") -> None:
        self.lambda_a = check_number(lambda_a, "lambda_a", low=0.0)
        self._setup(prototype_matrix(proto_tau, proto_xi, self.lambda_a), W, nonneg, sum_to_one, solver)

    @classmethod
    def from_design(cls, F: Any, W: Any, *, nonneg: bool = True, sum_to_one: bool = True, solver: str = "exact") -> MSRMSolver:
        """The same programme on generic feature vectors: minimise ``|f - F c|^2 + c^T W c``.

        Parameters
        ----------
        F : array_like, shape (D, P)
            One column of features per prototype (e.g. from :func:`field_features`).
        W : array_like, shape (P, P)

        Use :meth:`solve_features` with it.
        """
        self = cls.__new__(cls)
        self.lambda_a = float("nan")
        self._setup(check_array(F, "F", (None, None)), W, nonneg, sum_to_one, solver)
        return self

    def _setup(self, F: np.ndarray, W: Any, nonneg: bool, sum_to_one: bool, solver: str) -> None:
        self.F = F
        P = self.F.shape[1]
        self.n_prototypes = P
        self.W = check_array(W, "W", (P, P), fix=f"W must be ({P}, {P}): one row and column per prototype.")
        if (self.W < 0).any():
            raise fail("W", "a matrix with non-negative elements", f"{int((self.W < 0).sum())} negative entries",
                       "Use msrm_penalty() to build W.")
        self.nonneg, self.sum_to_one = bool(nonneg), bool(sum_to_one)
        self.solver = check_choice(solver, "solver", SOLVERS)
        gram = self.F.T @ self.F
        H = gram + 0.5 * (self.W + self.W.T)
        scale = max(float(np.trace(H)) / P, 1e-300)
        margin = convexity_margin(gram, self.W, sum_to_one=self.sum_to_one)
        self.convexity_margin = margin
        if margin < -1e-9 * scale:
            raise fail("W", "a penalty that keeps the MSRM problem convex", f"a Hessian with eigenvalue {margin:.3g} < 0",
                       f"Add at least {-margin:.3g} to the diagonal of W (capacity), e.g. with weights.convexify(gram, W).")
        # Square-root factor on the feasible directions: with sum(c) = 1 write
        # c = c0 + B z (c0 uniform, B an orthonormal basis of sum(d) = 0).
        P_free = P - 1 if self.sum_to_one else P
        self._B = _tangent_basis(P) if self.sum_to_one else np.eye(P)
        self._c0 = np.full(P, 1.0 / P) if self.sum_to_one else np.zeros(P)
        self._H = H
        self._floor = 1e-12 * scale  # rounding only: the margin check above passed
        M = self._B.T @ H @ self._B
        lam, V = np.linalg.eigh(0.5 * (M + M.T))
        lam = np.maximum(lam, self._floor)
        self._A = np.sqrt(lam)[:, None] * V.T  # A^T A = M
        self._Ainv_T = V / np.sqrt(lam)[None, :]  # A^{-T}
        # without c >= 0 the optimum is c0 + B M^{-1} B^T (g - H c0): one matrix per model
        BV = self._B @ V
        self._lin = (BV / lam[None, :]) @ BV.T
        self._n_free = P_free
        self._problem: Any = None

    def __getstate__(self) -> dict[str, Any]:
        """Pickle/copy without the compiled cvxpy problem (rebuilt on the next solve)."""
        state = self.__dict__.copy()
        for key in ("_problem", "_c", "_Ap", "_bp"):
            state.pop(key, None)
        state["_problem"] = None
        return state

    def _build(self) -> None:
        import cvxpy as cp

        n = self._n_free
        P = self.n_prototypes
        # In c: |A B^T (c - c0) - b|^2 = |A_c c - b_c|^2 with A_c = A B^T, b_c = b + A_c c0.
        self._Ac = self._A @ self._B.T
        self._c = cp.Variable(P)
        self._Ap = cp.Parameter((n, P), value=self._Ac)
        self._bp = cp.Parameter(n, value=np.zeros(n))
        cons = [self._c >= 0] if self.nonneg else []
        if self.sum_to_one:
            cons.append(cp.sum(self._c) == 1)
        self._problem = cp.Problem(cp.Minimize(cp.sum_squares(self._Ap @ self._c - self._bp)), cons)
        if not self._problem.is_dpp():  # pragma: no cover - guards the formulation
            raise SolverError("MSRM: internal error, the programme is not DPP-compliant.")

    def _b(self, f: np.ndarray) -> np.ndarray:
        """Right-hand sides b = A^{-T} B^T (F^T f - H c0), shape (n_patterns, n_free)."""
        r = self.F.T @ f.T - (self._H @ self._c0)[:, None]
        return (self._Ainv_T.T @ (self._B.T @ r)).T + self._A @ (self._B.T @ self._c0)

    def objective(self, c: Any, tau: Any, xi: Any) -> np.ndarray:
        """Value of ``E_a(c) + c^T W c`` for weights (P,) or (B, P) and matching fields."""
        f = np.atleast_2d(field_features(tau, xi, self.lambda_a))
        C = np.atleast_2d(np.asarray(c, float))
        r = f - C @ self.F.T
        val = (r**2).sum(1) + np.einsum("bp,pq,bq->b", C, self.W, C)
        return val[0] if np.asarray(tau).ndim == 1 else val

    def solve(self, tau: Any, xi: Any) -> np.ndarray:
        """MSRM weights for one pattern (tau (N_STEPS,), xi (N_STEPS, N_MARKERS, 2)) or a batch.

        Returns
        -------
        ndarray, shape (P,) or (B, P)

        Raises
        ------
        SolverError
            If a cvxpy solver does not report an optimal solution.
        """
        c = self.solve_features(np.atleast_2d(field_features(tau, xi, self.lambda_a)))
        return c[0] if np.asarray(tau).ndim == 1 else c

    def solve_features(self, f: Any) -> np.ndarray:
        """MSRM weights for feature vectors ``f`` of shape (D,) or (B, D); returns (P,) or (B, P)."""
        single = np.ndim(f) == 1
        f = check_array(np.atleast_2d(f), "f", (None, self.F.shape[0]))
        if self.sum_to_one and self.n_prototypes == 1:
            out = np.ones((len(f), 1))
            return out[0] if single else out
        out = self._solve_exact(f) if self.solver == "exact" else self._solve_cvxpy(f, self.solver)
        return out[0] if single else out

    def _solve_exact(self, f: np.ndarray) -> np.ndarray:
        # row by row (matrix-vector products), so a pattern gets the same weights alone or in a batch
        Ft = np.ascontiguousarray(self.F.T)
        G = np.stack([Ft @ x for x in f])
        if not self.nonneg:
            Hc0 = self._H @ self._c0
            return np.stack([self._c0 + self._lin @ (g - Hc0) for g in G])
        P = self.n_prototypes
        out = np.empty((len(f), P))
        iters = np.empty(len(f), np.int64)
        _exact_kernel()(self._H, G, self.sum_to_one, EXACT_TOL, self._floor, 4 * P + 20, out, iters)
        bad = np.flatnonzero(iters < 0)
        if len(bad):  # pragma: no cover - not reached on convex problems
            log.warning("MSRM: the exact solver did not converge on %d of %d patterns; solving them with CLARABEL",
                        len(bad), len(f))
            out[bad] = self._solve_cvxpy(f[bad], "CLARABEL")
        return out

    def _solve_cvxpy(self, f: np.ndarray, solver: str) -> np.ndarray:
        if self._problem is None:
            self._build()
        import cvxpy as cp

        out = np.empty((len(f), self.n_prototypes))
        for i, b in enumerate(self._b(f)):
            self._bp.value = b
            try:
                self._problem.solve(solver=solver)
            except cp.error.SolverError as exc:
                raise SolverError(f"MSRM: the {solver} solver failed ({exc}). Try solver='SCS' or check the "
                                  "prototype fields for NaN/huge values.") from exc
            status = self._problem.status
            if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self._c.value is None:
                raise SolverError(f"MSRM: the {solver} solver ended with status {status!r} instead of 'optimal'. "
                                  "Check that the constraints can be met and W is finite.")
            if status == cp.OPTIMAL_INACCURATE:
                log.warning("MSRM: solver %s reported an inaccurate optimum", solver)
            c = np.asarray(self._c.value, float).reshape(-1)
            if self.nonneg:
                c = np.clip(c, 0.0, None)
                if self.sum_to_one and c.sum() > 0:
                    c = c / c.sum()
            out[i] = c
        return out


def fit_weights_msrm(tau: Any, xi: Any, proto_tau: Any, proto_xi: Any, W: Any, lambda_a: float = DEFAULT_LAMBDA_A,
                     **kwargs: Any) -> np.ndarray:
    """MSRM weights of eq. 9 for one pattern or a batch (builds a :class:`MSRMSolver`; reuse one for many calls).

    Parameters and returns as :class:`MSRMSolver` and :meth:`MSRMSolver.solve`.
    """
    return MSRMSolver(proto_tau, proto_xi, W, lambda_a, **kwargs).solve(tau, xi)
