"""Tests of vision_motion.correspondence: the compiled kernel vs a naive reference, brute force and dtw-python; fields, warp, synthesis."""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from vision_motion import InputError
from vision_motion._compiled import compiled
from vision_motion._trig import trig_matrix
from vision_motion.containers import N_STEPS, Correspondence, Pattern, cycle_at, step_phases
from vision_motion.correspondence import (
    DEFAULT_LAMBDA,
    DEFAULT_TAU_MODES,
    DEFAULT_UPSAMPLE,
    CorrespondenceBatch,
    centroid_reference,
    combine,
    correspond,
    correspond_batch,
    naturalness,
    synthesize,
    warp,
    warp_at,
)
from vision_motion.correspondence._interp import reference_at, time_map_at
from vision_motion.correspondence._solve import read_only, solve
from vision_motion.correspondence._steps import ADVANCES, band
from vision_motion.markers import N_MARKERS

import _reference_correspondence as naive  # pytest puts tests/ on sys.path

UPSAMPLES = (1, DEFAULT_UPSAMPLE)


# ---------------------------------------------------------------- helpers


def smooth_cycle(rng: np.random.Generator, phase: np.ndarray, n_harm: int = 3) -> np.ndarray:
    """A random closed smooth cycle (sum of sinusoids) at the given phases, shape (n, 12, 2)."""
    out = np.zeros((phase.size, N_MARKERS, 2))
    for k in range(1, n_harm + 1):
        a = rng.normal(scale=0.3 / k, size=(N_MARKERS, 2))
        b = rng.normal(scale=0.3 / k, size=(N_MARKERS, 2))
        out += a * np.cos(2 * np.pi * k * phase)[:, None, None] + b * np.sin(2 * np.pi * k * phase)[:, None, None]
    return out


def cycle_pair(seed: int, warp_fn=None, n_harm: int = 3):
    """Coefficients drawn once; the same cycle at the grid phases and at warped phases."""
    t = step_phases()
    rng = np.random.default_rng(seed)
    ref = smooth_cycle(np.random.default_rng(seed), t, n_harm)
    pat = smooth_cycle(np.random.default_rng(seed), t if warp_fn is None else warp_fn(t), n_harm)
    return ref, pat, rng


def limp_like(p: np.ndarray) -> np.ndarray:
    """Footnote-3-like monotone warp of the phase (fixed ends)."""
    return p + (4 * np.sin(np.pi * p) + 2 * np.sin(2 * np.pi * p)) / 20 / (N_STEPS - 1) * 4


def brute_force(cost: np.ndarray, max_step: int = 2) -> tuple[float, np.ndarray]:
    """Enumerate every admissible path r[0]=0 .. r[M-1]=R-1 with increments 0 .. max_step."""
    m_len, r_len = cost.shape
    best, best_path = np.inf, None
    for steps in itertools.product(range(max_step + 1), repeat=m_len - 1):
        r = np.concatenate([[0], np.cumsum(steps)])
        if r[-1] != r_len - 1:
            continue
        c = cost[np.arange(m_len), r].sum()
        if c < best:
            best, best_path = c, r
    return best, best_path


# ---------------------------------------------------------------- dynamic programming (the step rule, the naive reference)


def advances_up_to(max_step: int) -> tuple[int, ...]:
    """Advances 0 .. max_step, the diagonal (max_step / 2) preferred on ties, then by distance from it."""
    return tuple(sorted(range(max_step + 1), key=lambda k: (abs(2 * k - max_step), k)))


def test_step_rule_is_eq_13_with_the_diagonal_preferred():
    assert sorted(ADVANCES) == [0, 1, 2] and ADVANCES[0] == 1
    assert advances_up_to(2) == ADVANCES


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reference_dp_matches_brute_force(n, seed):
    rng = np.random.default_rng(seed)
    costs = rng.random((4, n, n)) ** 2
    for b in range(4):
        total, path = naive.dp(costs[b])
        want, want_path = brute_force(costs[b])
        assert total == pytest.approx(want, rel=1e-12)
        np.testing.assert_array_equal(path, want_path)
        assert costs[b][np.arange(n), path].sum() == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("shape", [(5, 3), (4, 7), (6, 9)])
def test_reference_dp_rectangular_matches_brute_force(shape):
    costs = np.random.default_rng(7).random(shape)
    total, path = naive.dp(costs)
    want, want_path = brute_force(costs)
    assert total == pytest.approx(want, rel=1e-12)
    np.testing.assert_array_equal(path, want_path)


@pytest.mark.parametrize("batch", [1, 12])
@pytest.mark.parametrize("max_step,shape", [(4, (4, 9)), (4, (5, 13)), (6, (4, 13)), (3, (5, 10))])
def test_band_of_other_step_rules_matches_brute_force(batch, max_step, shape):
    # the band (eq. 14) derived from the advances also holds for the slope bound of a U times denser reference
    costs = np.random.default_rng(max_step).random((batch,) + shape)
    for b in range(batch):
        total, path = naive.dp(costs[b], advances_up_to(max_step))
        want, want_path = brute_force(costs[b], max_step)
        assert total == pytest.approx(want, rel=1e-12)
        np.testing.assert_array_equal(path, want_path)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_dp_matches_dtw_python_asymmetric(seed):
    dtw = pytest.importorskip("dtw")
    rng = np.random.default_rng(seed)
    ref = smooth_cycle(rng, step_phases()).reshape(N_STEPS, -1)
    pat = smooth_cycle(rng, step_phases()).reshape(N_STEPS, -1)
    lam = 0.01
    m = np.arange(N_STEPS)
    cost = ((pat[:, None, :] - ref[None, :, :]) ** 2).sum(-1) + lam * (m[None, :] - m[:, None]) ** 2
    al = dtw.dtw(cost, step_pattern=dtw.asymmetric, keep_internals=False)
    np.testing.assert_array_equal(al.index1, m)  # the query (pattern) steps by one
    total, path = naive.dp(cost)
    assert total == pytest.approx(al.distance, rel=1e-10)
    np.testing.assert_array_equal(al.index2, path)
    _, _, k_total, k_path = solve_local(read_only(pat[None]), *kernel_inputs(ref, lam))  # the compiled DP
    assert k_total[0] == pytest.approx(al.distance, rel=1e-10)
    np.testing.assert_array_equal(al.index2, k_path[0])


def test_dp_end_window_is_reachability():
    # eq. 14: every optimal path satisfies 2m - (N-1) <= r[m] <= 2m
    m = np.arange(N_STEPS)
    lo, hi = band(N_STEPS, N_STEPS)
    np.testing.assert_array_equal(lo, np.maximum(2 * m - (N_STEPS - 1), 0))
    np.testing.assert_array_equal(hi, np.minimum(2 * m, N_STEPS - 1))
    costs = np.random.default_rng(11).random((50, N_STEPS, N_STEPS))
    rng = np.random.default_rng(11)
    paths = [naive.dp(c)[1] for c in costs]
    paths += list(correspond_batch(rng.normal(size=(N_STEPS, N_MARKERS, 2)), rng.normal(size=(50, N_STEPS, N_MARKERS, 2)),
                                   upsample=1, tau_modes=0).path)
    for path in paths:
        assert np.all(path <= 2 * m) and np.all(path >= 2 * m - (N_STEPS - 1))
        d = np.diff(path)
        assert d.min() >= 0 and d.max() <= 2


def test_dp_rejects_unreachable_end():
    lo, hi = band(3, 8)
    assert np.any(lo > hi)  # R - 1 > 2 (M - 1): no admissible path
    with pytest.raises(ValueError, match=r"no admissible path through a 3 x 8 cost matrix"):
        naive.dp(np.zeros((3, 8)))


# ---------------------------------------------------------------- interpolation


def test_trig_interpolation_reproduces_band_limited_cycles():
    rng = np.random.default_rng(0)
    t = step_phases()
    x = smooth_cycle(np.random.default_rng(1), t, n_harm=9).reshape(N_STEPS, -1)
    s = rng.uniform(-3, 25, size=40)
    truth = smooth_cycle(np.random.default_rng(1), s / (N_STEPS - 1), n_harm=9).reshape(40, -1)
    np.testing.assert_allclose(reference_at(x, s, 4), truth, atol=1e-12)
    dense = trig_matrix(N_STEPS, 3) @ x
    np.testing.assert_allclose(dense, reference_at(x, np.arange(dense.shape[0]) / 3, 4), atol=1e-12)
    np.testing.assert_allclose(dense[::3], x, atol=1e-12)
    np.testing.assert_allclose(dense, np.stack([naive.trig_at(x, j / 3) for j in range(dense.shape[0])]), atol=1e-12)


def test_cycle_at_is_the_same_interpolant():
    x = smooth_cycle(np.random.default_rng(3), step_phases(), n_harm=9)
    s = np.random.default_rng(4).uniform(-3, 25, size=40)
    want = reference_at(x.reshape(N_STEPS, -1), s, DEFAULT_UPSAMPLE).reshape(40, N_MARKERS, 2)
    np.testing.assert_allclose(cycle_at(x, s / (N_STEPS - 1)), want, atol=1e-12)


def test_linear_interpolation_is_eq_15():
    x = np.random.default_rng(2).random((N_STEPS, 3))
    s = np.array([0.0, 0.25, 3.5, 19.75, 20.0])
    want = np.stack([np.interp(s, np.arange(N_STEPS), x[:, j]) for j in range(3)], axis=1)
    np.testing.assert_allclose(reference_at(x, s, 1), want, atol=1e-14)


# ---------------------------------------------------------------- correspondence fields


@pytest.mark.parametrize("upsample", UPSAMPLES)
@pytest.mark.parametrize("lam", [1e-4, 0.01, 1.0])
def test_self_correspondence_is_zero(upsample, lam):
    ref, _, _ = cycle_pair(0)
    c = correspond(ref, ref, lam=lam, upsample=upsample)
    np.testing.assert_allclose(c.tau, 0.0, atol=1e-9)
    np.testing.assert_allclose(c.xi, 0.0, atol=1e-9)
    np.testing.assert_array_equal(c.path, np.arange(N_STEPS))
    assert c.cost == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("upsample,tol", [(1, 0.35), (DEFAULT_UPSAMPLE, 0.05)])
def test_pure_time_warp_recovered_as_temporal_shift(seed, upsample, tol):
    ref, pat, _ = cycle_pair(seed, warp_fn=limp_like)
    true_tau = (limp_like(step_phases()) - step_phases()) * (N_STEPS - 1)
    assert np.abs(true_tau).max() > 1.0  # the warp is substantial
    c = correspond(ref, pat, lam=1e-4, upsample=upsample)
    assert np.abs(c.tau - true_tau).max() < tol
    # the spatial shifts are small compared with the pattern amplitude
    assert np.abs(c.xi).max() < 0.1 * np.abs(pat).max()


def test_smooth_time_map_is_the_sine_projection():
    # tau_modes=K: tau is the least-squares sine projection of the raw (tau_modes=0) temporal shifts
    ref, pat, _ = cycle_pair(2, warp_fn=limp_like)
    raw = correspond(ref, pat, lam=1e-3, tau_modes=0)
    m = np.arange(N_STEPS)
    for k in (1, 3, 6):
        smooth = correspond(ref, pat, lam=1e-3, tau_modes=k)
        basis = np.sin(np.pi * np.outer(m, np.arange(1, k + 1)) / (N_STEPS - 1))
        coef, *_ = np.linalg.lstsq(basis, raw.tau, rcond=None)
        want = np.maximum.accumulate(np.clip(m + basis @ coef, 0, N_STEPS - 1)) - m
        np.testing.assert_allclose(smooth.tau, want, atol=1e-9)
        np.testing.assert_allclose(warp(ref, smooth).points, pat, atol=1e-12)
        np.testing.assert_array_equal(smooth.path, raw.path)


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_large_lambda_prefers_spatial_shifts(upsample):
    ref, pat, _ = cycle_pair(1, warp_fn=limp_like)
    small = correspond(ref, pat, lam=1e-4, upsample=upsample)
    large = correspond(ref, pat, lam=100.0, upsample=upsample)
    assert np.abs(large.tau).mean() < 0.2 * np.abs(small.tau).mean()
    assert np.abs(large.xi).mean() > 3 * np.abs(small.xi).mean()


@pytest.mark.parametrize("upsample", UPSAMPLES)
@pytest.mark.parametrize("seed", range(4))
def test_fields_are_monotone_with_fixed_ends_and_warp_reproduces(upsample, seed):
    rng = np.random.default_rng(seed)
    ref = smooth_cycle(rng, step_phases()) + rng.normal(scale=0.05, size=(N_STEPS, N_MARKERS, 2))
    pats = smooth_cycle(rng, step_phases()) + rng.normal(scale=0.2, size=(8, N_STEPS, N_MARKERS, 2))
    ref[-1] = ref[0]
    pats[:, -1] = pats[:, 0]
    batch = correspond_batch(ref, pats, lam=1e-3, upsample=upsample)
    s = np.arange(N_STEPS) + batch.tau
    assert np.all(np.diff(s, axis=1) >= -1e-12)  # non-decreasing up to the rounding of s - m + m
    assert np.all(batch.tau[:, 0] == 0) and np.all(batch.tau[:, -1] == 0)
    assert np.all((s >= 0) & (s <= N_STEPS - 1))
    for i in range(len(batch)):
        np.testing.assert_allclose(warp(ref, batch[i], upsample=upsample).points, pats[i], atol=1e-12)


def test_continuous_step_is_optimal_on_the_linear_interpolation():
    # upsample=1: every unclipped s[m] minimises |pat[m] - ref_lin(s)|^2 + lam (s - m)^2 on [r-1, r+1]
    rng = np.random.default_rng(5)
    ref, pat, _ = cycle_pair(5, warp_fn=limp_like)
    pat = pat + rng.normal(scale=0.02, size=pat.shape)
    lam = 0.01
    c = correspond(ref, pat, lam=lam, upsample=1, tau_modes=0)
    rf, pf = ref.reshape(N_STEPS, -1), pat.reshape(N_STEPS, -1)
    s = np.arange(N_STEPS) + c.tau
    n_checked = 0
    for m in range(1, N_STEPS - 1):
        if s[m] != s[m - 1] and (m + 1 == N_STEPS - 1 or s[m] != s[m + 1]):
            r = c.path[m]
            grid = np.linspace(max(r - 1, 0), min(r + 1, N_STEPS - 1), 4001)
            err = ((pf[m] - reference_at(rf, grid, 1)) ** 2).sum(-1) + lam * (grid - m) ** 2
            got = ((pf[m] - reference_at(rf, s[m:m + 1], 1)) ** 2).sum() + lam * (s[m] - m) ** 2
            assert got <= err.min() + 1e-12
            n_checked += 1
    assert n_checked > N_STEPS // 2


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_batch_equals_single(upsample):
    rng = np.random.default_rng(9)
    ref = smooth_cycle(rng, step_phases())
    pats = [Pattern(points=smooth_cycle(rng, limp_like(step_phases()))) for _ in range(5)]
    batch = correspond_batch(Pattern(points=ref), pats, lam=0.02, upsample=upsample)
    assert len(batch) == 5
    for i, p in enumerate(pats):
        single = correspond(ref, p, lam=0.02, upsample=upsample)
        np.testing.assert_allclose(batch[i].tau, single.tau, atol=1e-12)
        np.testing.assert_allclose(batch[i].xi, single.xi, atol=1e-12)
        np.testing.assert_array_equal(batch[i].path, single.path)
        assert batch[i].cost == pytest.approx(single.cost, rel=1e-12)
    sub = batch[1:3]
    assert isinstance(sub, CorrespondenceBatch) and len(sub) == 2
    np.testing.assert_array_equal(sub.tau, batch.tau[1:3])


def test_cost_matches_path_sum_paper_mode():
    ref, pat, _ = cycle_pair(3, warp_fn=limp_like)
    lam = 0.05
    c = correspond(ref, pat, lam=lam, upsample=1)
    rf, pf = ref.reshape(N_STEPS, -1), pat.reshape(N_STEPS, -1)
    m = np.arange(N_STEPS)
    want = ((pf - rf[c.path]) ** 2).sum(-1) + lam * (c.path - m) ** 2
    assert c.cost == pytest.approx(want.sum(), rel=1e-10)


# ---------------------------------------------------------------- compiled kernel vs the naive reference


def solve_local(*args):
    """The compiled kernel, loaded as the package loads it."""
    fn = compiled("correspondence._kernel", "solve_local")
    assert fn is not None  # numba is a dependency: the one engine is compiled
    return fn(*args)


def kernel_inputs(ref: np.ndarray, lam: float):
    """Arguments of the compiled kernel for a paper-mode (u = 1) reference of any length ``(n, D)``."""
    n = ref.shape[0]
    norm = (ref * ref).sum(1)
    cross = (ref[1:] * ref[:-1]).sum(1)
    m = np.arange(n)
    coarse = norm[None, :] + lam * (m[None, :] - m[:, None]) ** 2.0
    unused = np.zeros((1, ref.shape[1]))
    arrays = (ref, ref, norm, cross, norm[1:] - 2 * cross + norm[:-1], coarse, np.zeros((n, n)), unused, unused, np.zeros((n, n)))
    lo, hi = band(n, n)
    return (*map(read_only, arrays), ADVANCES, read_only(lo, np.int64), read_only(hi, np.int64), lam, 1, False)


@pytest.mark.parametrize("n", [2, 3, 5, 7])
@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_dp_matches_brute_force(n, seed):
    rng = np.random.default_rng(seed)
    ref, pats, lam = rng.normal(size=(n, 3)), rng.normal(size=(4, n, 3)), 0.3
    _, _, total, path = solve_local(read_only(pats), *kernel_inputs(ref, lam))
    m = np.arange(n)
    for b in range(len(pats)):
        cost = ((pats[b][:, None, :] - ref[None, :, :]) ** 2).sum(-1) + lam * (m[None, :] - m[:, None]) ** 2
        want, want_path = brute_force(cost)
        assert total[b] == pytest.approx(want, rel=1e-12)
        np.testing.assert_array_equal(path[b], want_path)


@pytest.mark.parametrize("upsample,tau_modes", [(1, 0), (1, 3), (2, 2), (DEFAULT_UPSAMPLE, 0), (DEFAULT_UPSAMPLE, DEFAULT_TAU_MODES)])
@pytest.mark.parametrize("lam", [0.0, 1e-4, 0.01, 0.5])
def test_compiled_kernel_matches_naive_reference(upsample, tau_modes, lam):
    rng = np.random.default_rng(7)
    ref = smooth_cycle(rng, step_phases())
    pats = np.stack([smooth_cycle(rng, limp_like(step_phases())) for _ in range(3)] + [ref, smooth_cycle(rng, step_phases())])
    got = correspond_batch(ref, pats, lam=lam, upsample=upsample, tau_modes=tau_modes)
    naive.assert_batch_matches(got, ref, pats, lam, upsample, tau_modes)


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_naive_reference_is_exact_on_the_grid(upsample):
    ref, pat, _ = cycle_pair(4, warp_fn=limp_like)
    tau, xi, _, _ = naive.correspond(ref.reshape(N_STEPS, -1), pat.reshape(N_STEPS, -1), DEFAULT_LAMBDA, upsample, DEFAULT_TAU_MODES)
    c = Correspondence(tau=tau, xi=xi.reshape(N_STEPS, N_MARKERS, 2))
    np.testing.assert_allclose(warp(ref, c, upsample=upsample).points, pat, atol=1e-12)
    assert c.tau[0] == c.tau[-1] == 0.0 and np.all(np.diff(np.arange(N_STEPS) + c.tau) >= 0)


# ---------------------------------------------------------------- warp, synthesis, centroid


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_warp_at_grid_phases_equals_warp(upsample):
    ref, pat, _ = cycle_pair(4, warp_fn=limp_like)
    c = correspond(ref, pat, upsample=upsample)
    np.testing.assert_allclose(warp_at(ref, c, step_phases(), upsample=upsample), pat, atol=1e-12)


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_one_hot_synthesis_returns_prototype(upsample):
    rng = np.random.default_rng(6)
    protos = np.stack([smooth_cycle(rng, limp_like(step_phases()) if i % 2 else step_phases()) for i in range(4)])
    ref, batch = centroid_reference(protos, upsample=upsample)
    for i in range(4):
        w = np.zeros(4)
        w[i] = 1.0
        np.testing.assert_allclose(synthesize(ref, batch, w).points, protos[i], atol=1e-12)
        np.testing.assert_allclose(synthesize(ref, list(batch), w, upsample=upsample).points, protos[i], atol=1e-12)


def test_synthesis_combines_tau_and_xi_linearly():
    rng = np.random.default_rng(8)
    protos = np.stack([smooth_cycle(rng, step_phases()) for _ in range(3)])
    ref, batch = centroid_reference(protos)
    w = np.array([0.2, 0.5, 0.3])
    out = synthesize(ref, batch, w)
    tau = w @ batch.tau
    xi = np.tensordot(w, batch.xi, axes=1)
    c = Correspondence(tau=tau, xi=xi)
    np.testing.assert_allclose(out.points, warp(ref, c, upsample=batch.upsample).points, atol=1e-12)
    assert out.meta["weights"] == pytest.approx(list(w))


def test_time_warp_blend_interpolates_timing():
    # walk and its time warp: the 50/50 morph is (close to) the half-way time warp, not a spatial average
    t = step_phases()
    coef_rng = 21
    walk = smooth_cycle(np.random.default_rng(coef_rng), t)
    limp = smooth_cycle(np.random.default_rng(coef_rng), limp_like(t))
    half = smooth_cycle(np.random.default_rng(coef_rng), 0.5 * (t + limp_like(t)))
    batch = correspond_batch(walk, np.stack([walk, limp]), lam=1e-4)
    morph = synthesize(walk, batch, [0.5, 0.5]).points
    naive = 0.5 * (walk + limp)
    err_morph = np.abs(morph - half).max()
    assert err_morph < 0.1 * np.abs(naive - half).max()


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_centroid_is_centred(upsample):
    rng = np.random.default_rng(10)
    protos = np.stack([smooth_cycle(np.random.default_rng(30), limp_like(step_phases()) * a + step_phases() * (1 - a))
                       + rng.normal(scale=0.01, size=(N_STEPS, N_MARKERS, 2)) for a in (0.0, 0.5, 1.0, 1.5)])
    first = correspond_batch(protos[0], protos, upsample=upsample)
    ref, batch = centroid_reference(protos, upsample=upsample)
    assert ref.label == "centroid"
    assert np.abs(batch.tau.mean(0)).mean() < 0.25 * np.abs(first.tau.mean(0)).mean()


# ---------------------------------------------------------------- bad input


def test_fast_paths_of_a_single_call_check_what_changed():
    """The last reference is recognised by its bytes (an in-place change is checked again); Patterns, Fortran-ordered
    and read-only arrays give the same result; the caller's arrays keep their flags."""
    ref, pat, _ = cycle_pair(0)
    want = correspond(ref, pat)
    ref2 = ref.copy()
    assert np.array_equal(correspond(ref2, pat).tau, want.tau)  # equal bytes, another object: the prepared reference
    ref2[4, 1, 0] = np.inf
    with pytest.raises(InputError, match=r"^reference: expected finite values, got infinite values"):
        correspond(ref2, pat)
    ref2[4, 1, 0] = np.nan
    with pytest.raises(InputError, match=r"^reference: expected no NaN values"):
        correspond(ref2, pat)
    for p in (Pattern(points=pat), np.asfortranarray(pat), pat[::-1][::-1]):
        got = correspond(Pattern(points=ref), p)
        assert np.array_equal(got.tau, want.tau) and np.array_equal(got.xi, want.xi) and got.cost == want.cost
    assert pat.flags.writeable and ref.flags.writeable
    assert not (want.tau.flags.writeable or want.xi.flags.writeable or want.path.flags.writeable)


def test_bad_inputs_have_clear_messages():
    ref, pat, _ = cycle_pair(0)
    with pytest.raises(InputError, match=r"pattern: expected an array of shape \(21, 12, 2\), got shape \(20, 12, 2\)"):
        correspond(ref, pat[:-1])
    with pytest.raises(InputError, match=r"reference: expected an array of shape \(21, 12, 2\), got shape \(21, 11, 2\)"):
        correspond(ref[:, :-1], pat)
    bad = pat.copy()
    bad[3, 2, 1] = np.nan
    with pytest.raises(InputError, match=r"pattern: expected no NaN values, got 1 NaN entries"):
        correspond(ref, bad)
    with pytest.raises(InputError, match=r"lam: expected a value in \[0, inf\], got -1.0"):
        correspond(ref, pat, lam=-1.0)
    with pytest.raises(InputError, match=r"upsample: expected a value in \[1, 16\], got 0"):
        correspond(ref, pat, upsample=0)
    with pytest.raises(InputError, match=r"tau_modes: expected a value in \[0, 19\], got 20. Use a whole number from 0"):
        correspond(ref, pat, tau_modes=20)
    with pytest.raises(InputError, match=r"upsample: expected a whole number, got 2.5"):
        correspond(ref, pat, upsample=2.5)
    with pytest.raises(InputError, match=r"patterns: expected an array of shape \(n, 21, 12, 2\), got shape \(21, 12, 2, 1\)"):
        correspond_batch(ref, pat[..., None])
    with pytest.raises(InputError, match=r"patterns: expected at least one pattern, got an empty batch"):
        correspond_batch(ref, np.zeros((0, N_STEPS, N_MARKERS, 2)))


def test_bad_synthesis_inputs_have_clear_messages():
    rng = np.random.default_rng(1)
    protos = np.stack([smooth_cycle(rng, step_phases()) for _ in range(3)])
    ref, batch = centroid_reference(protos)
    with pytest.raises(InputError, match=r"weights: expected 3 weights \(one per prototype\), got shape \(2,\)"):
        synthesize(ref, batch, [0.5, 0.5])
    with pytest.raises(InputError, match=r"weights: expected finite numbers, got 1 non-finite entries"):
        synthesize(ref, batch, [0.5, np.nan, 0.5])
    with pytest.raises(InputError, match=r"weights: expected 3 numbers \(one per prototype\), got str"):
        synthesize(ref, batch, "abc")
    with pytest.raises(InputError, match=r"weights: expected a sequence of 3 numbers \(one per prototype\), got a mapping"):
        synthesize(ref, batch, {"walk": 1.0})
    with pytest.raises(InputError, match=r"correspondences: expected a CorrespondenceBatch or a non-empty list of Correspondence, got list"):
        synthesize(ref, [], [])
    with pytest.raises(InputError, match=r"correspondence: expected a Correspondence \(from correspond\), got CorrespondenceBatch"):
        warp(ref, batch)
    with pytest.raises(InputError, match=r"reference: expected an array of shape \(21, 12, 2\), got shape \(3, 21, 12, 2\)"):
        synthesize(protos, batch, [1, 0, 0])


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_warp_at_is_monotone_in_time_and_periodic(upsample):
    ref, pat, _ = cycle_pair(12, warp_fn=limp_like)
    c = correspond(ref, pat, lam=1e-3, upsample=upsample)
    p = np.linspace(0.0, 1.0, 401)
    one = warp_at(ref, c, p, upsample=upsample)
    two = warp_at(ref, c, p + 1.0, upsample=upsample)
    np.testing.assert_allclose(one[1:], two[1:], atol=1e-12)
    s = time_map_at(c.tau, p * (N_STEPS - 1), upsample)
    assert np.all(np.diff(s) >= -1e-12)


# ---------------------------------------------------------------- with the synthetic walker


@pytest.fixture(scope="module")
def walker_protos():
    from vision_motion import walker_pattern

    views = ((0.0, 0.0), (25.0, 0.0), (0.0, 25.0))
    protos = [(s, az, el) for s in ("walk", "run", "limp") for (az, el) in views]
    pats = np.stack([walker_pattern(s, azimuth=az, elevation=el).points for s, az, el in protos])
    ref, batch = centroid_reference(pats)
    return protos, pats, ref, batch


@pytest.mark.parametrize("upsample,tol", [(1, 0.1), (DEFAULT_UPSAMPLE, 0.25)])
def test_walker_limp_warp_recovered(upsample, tol):
    from vision_motion import limp_warp, walker_pattern

    true = limp_warp(step_phases()) * (N_STEPS - 1)
    c = correspond(walker_pattern("walk"), walker_pattern("limp"), lam=1e-4, upsample=upsample)
    assert np.abs(np.arange(N_STEPS) + c.tau - true).max() < tol
    assert np.abs(true - np.arange(N_STEPS)).max() > 4.0  # the warp is large


def test_walker_smooth_time_map_describes_the_motion_between_steps():
    # against the generator's continuous truth at 10x finer phases: the smooth time map beats the raw shifts
    from vision_motion.camera import parallel_project
    from vision_motion.markers import HEAD, HIP
    from vision_motion.walker import body_joints, walker_pattern

    fine = np.linspace(0.0, 1.0, 201)

    def truth(style):
        def proj(ph):
            p = parallel_project(body_joints(style, ph))
            return p - p[:, HIP : HIP + 1]
        g = proj(step_phases())
        return proj(fine) / np.linalg.norm(g[:, HEAD] - g[:, HIP], axis=-1).mean()

    walk, run = walker_pattern("walk"), walker_pattern("run")
    x = truth("run")
    assert np.allclose(truth("walk")[::10], walk.points)
    errs = {}
    for k in (0, DEFAULT_TAU_MODES):
        c = correspond(walk, run, tau_modes=k)
        errs[k] = np.sqrt(((warp_at(walk, c, fine) - x) ** 2).sum(axis=(1, 2)).mean())
    amp = np.sqrt(((x - x.mean(0)) ** 2).sum(axis=(1, 2)).mean())
    assert errs[DEFAULT_TAU_MODES] < 0.5 * errs[0]
    assert errs[DEFAULT_TAU_MODES] < 0.02 * amp


def test_walker_walk_run_morph_is_in_between(walker_protos):
    protos, pats, ref, batch = walker_protos
    from vision_motion.markers import MARKER_INDEX

    iw, ir = protos.index(("walk", 0.0, 0.0)), protos.index(("run", 0.0, 0.0))
    w = np.zeros(len(protos))
    w[iw] = w[ir] = 0.5
    morph = synthesize(ref, batch, w).points
    ank, knee, hip = MARKER_INDEX["right_ankle"], MARKER_INDEX["right_knee"], MARKER_INDEX["hip"]

    def features(p):  # stride (ankle x range), knee lift (knee y range), knee-ankle vertical span range
        return np.array([np.ptp(p[:, ank, 0]), np.ptp(p[:, knee, 1]), np.ptp(p[:, knee, 1] - p[:, ank, 1])])

    fw, fr, fm = features(pats[iw]), features(pats[ir]), features(morph)
    lo, hi = np.minimum(fw, fr), np.maximum(fw, fr)
    assert np.all(hi - lo > 0.02)  # the two styles differ in every feature
    assert np.all((fm > lo) & (fm < hi))


def test_walker_exaggeration_extends_beyond_the_prototype(walker_protos):
    protos, pats, ref, batch = walker_protos
    from vision_motion.markers import MARKER_INDEX

    iw, ir = protos.index(("walk", 0.0, 0.0)), protos.index(("run", 0.0, 0.0))
    w = np.zeros(len(protos))
    w[iw], w[ir] = -0.5, 1.5  # "very dynamic running"
    morph = synthesize(ref, batch, w).points
    knee = MARKER_INDEX["right_knee"]
    assert np.ptp(morph[:, knee, 1]) > np.ptp(pats[ir][:, knee, 1]) > np.ptp(pats[iw][:, knee, 1])
    tau = combine(batch, w)[0]
    assert np.all(np.diff(np.arange(N_STEPS) + tau) >= -1e-12) and tau[0] == 0 and tau[-1] == 0
    for extreme in (np.eye(len(protos))[iw] * 6 - np.eye(len(protos))[ir] * 5, np.eye(len(protos))[ir] * 6 - np.eye(len(protos))[iw] * 5):
        s = np.arange(N_STEPS) + combine(batch, extreme)[0]
        assert np.all(np.diff(s) >= -1e-12) and s[0] == 0 and s[-1] == N_STEPS - 1 and s.min() >= 0 and s.max() <= N_STEPS - 1


def test_walker_naturalness_reproduces_table_1(walker_protos):
    protos, pats, ref, batch = walker_protos
    scores = {}
    for i, j in itertools.combinations(range(len(protos)), 2):
        w = np.zeros(len(protos))
        w[i] = w[j] = 0.5
        scores[(protos[i], protos[j])] = naturalness(ref, batch, w)
    same_style = [n for (a, b), n in scores.items() if a[0] == b[0]]
    same_view = [n for (a, b), n in scores.items() if a[0] != b[0] and a[1:] == b[1:]]
    far = [n for (a, b), n in scores.items() if a[0] != b[0] and np.hypot(a[1] - b[1], a[2] - b[2]) > 30]
    assert len(same_style) == 9 and len(same_view) == 9 and len(far) == 6
    assert all(n.natural for n in same_style + same_view)
    assert not any(n.natural for n in far)
    assert max(n.score for n in same_style + same_view) < min(n.score for n in far)


def test_naturalness_of_a_prototype_is_perfect(walker_protos):
    protos, pats, ref, batch = walker_protos
    for i in (0, 4, 8):
        w = np.zeros(len(protos))
        w[i] = 1.0
        n = naturalness(ref, batch, w)
        assert n.score == pytest.approx(0.0, abs=1e-9) and n.natural
        assert set(n.segments) and all(v == pytest.approx(0.0, abs=1e-9) for v in n.segments.values())


def test_naturalness_bad_input(walker_protos):
    protos, pats, ref, batch = walker_protos
    with pytest.raises(InputError, match=r"weights: expected 9 weights \(one per prototype\), got shape \(2,\)"):
        naturalness(ref, batch, [0.5, 0.5])
    with pytest.raises(InputError, match=r"threshold: expected a value in \[0, inf\], got -1.0"):
        naturalness(ref, batch, np.eye(len(protos))[0], threshold=-1.0)


def test_naturalness_is_a_json_mapping_with_a_reason(walker_protos):
    import json

    protos, pats, ref, batch = walker_protos
    labels = ["-".join(map(str, p)) for p in protos]
    w = np.zeros(len(protos))
    w[0] = w[4] = 0.5
    n = naturalness(ref, batch, w, labels=labels)
    d = json.loads(json.dumps(dict(n)))
    assert d["natural"] is n.natural and d["score"] == pytest.approx(n.score)
    assert labels[0] in n.reason and labels[4] in n.reason
    assert dataclasses.asdict(n) == dict(n)
    with pytest.raises(InputError, match=r"labels: expected 9 names \(one per prototype\), got 2 names"):
        naturalness(ref, batch, w, labels=["a", "b"])


def test_zero_lambda_is_pure_dtw_and_still_exact():
    # lam = 0 (no temporal penalty): flat reference intervals must not divide by zero
    ref, pat, _ = cycle_pair(8, warp_fn=limp_like)
    ref = ref.copy()
    ref[5:8] = ref[5]  # a pause in the reference: zero-length interpolation intervals
    for upsample in UPSAMPLES:
        c = correspond(ref, pat, lam=0.0, upsample=upsample)
        assert np.isfinite(c.tau).all() and np.isfinite(c.xi).all()
        np.testing.assert_allclose(warp(ref, c, upsample=upsample).points, pat, atol=1e-12)


def test_batch_container_copies_and_freezes_its_arrays():
    tau = np.zeros((2, N_STEPS))
    batch = CorrespondenceBatch(tau=tau, xi=np.zeros((2, N_STEPS, N_MARKERS, 2)), cost=np.zeros(2),
                                path=np.tile(np.arange(N_STEPS), (2, 1)), lam=0.01, upsample=4)
    tau[0, 3] = 5.0
    assert batch.tau[0, 3] == 0.0
    with pytest.raises(ValueError):
        batch.xi[0, 0, 0, 0] = 1.0
    with pytest.raises(IndexError, match="correspondence index 2 out of range for a batch of 2"):
        batch[2]
    with pytest.raises(InputError, match=r"xi: expected an array of shape \(2, 21, 12, 2\), got shape \(3, 21, 12, 2\)"):
        CorrespondenceBatch(tau=tau, xi=np.zeros((3, N_STEPS, N_MARKERS, 2)), cost=np.zeros(2), path=np.zeros((2, N_STEPS), int))


@pytest.mark.parametrize("upsample", UPSAMPLES)
def test_open_cycles_still_warp_exactly(upsample):
    # real data may not close exactly (last row != first row): the grid identity must still hold
    rng = np.random.default_rng(13)
    ref, pat, _ = cycle_pair(13, warp_fn=limp_like)
    ref = ref + rng.normal(scale=0.02, size=ref.shape)
    pat = pat + rng.normal(scale=0.02, size=pat.shape)
    assert np.abs(ref[-1] - ref[0]).max() > 0.01
    c = correspond(ref, pat, upsample=upsample)
    np.testing.assert_allclose(warp(ref, c, upsample=upsample).points, pat, atol=1e-12)
    # warp_at treats the cycle as periodic: phase 1 is phase 0 again, so only the open rows are compared
    np.testing.assert_allclose(warp_at(ref, c, step_phases()[:-1], upsample=upsample), pat[:-1], atol=1e-12)


def test_single_call_result_is_a_frozen_container_like_the_checked_one():
    """correspond() freezes the kernel's output in place; it equals the container built (checked, copied) from it."""
    import copy
    import pickle

    from vision_motion import walker_pattern

    c = correspond(walker_pattern("walk"), walker_pattern("limp"), 0.01)
    again = Correspondence(tau=c.tau, xi=c.xi, cost=c.cost, path=c.path, lam=c.lam)
    for name in ("tau", "xi", "path"):
        a, b = getattr(c, name), getattr(again, name)
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b) and not a.flags.writeable
    assert (c.cost, c.lam) == (again.cost, again.lam) and isinstance(c.cost, float)
    for clone in (copy.deepcopy(c), pickle.loads(pickle.dumps(c))):
        assert np.array_equal(clone.xi, c.xi) and clone.lam == c.lam
    with pytest.raises(Exception):
        c.tau = c.tau
    assert correspond(walker_pattern("walk"), walker_pattern("limp"), 0.01).tau.tolist() == c.tau.tolist()


def _full_path(ref, pat, lam, upsample, tau_modes) -> Correspondence:
    """The checked path of one correspondence: copies checked by check_array, the batch engine, a checked container."""
    from vision_motion._validation import check_array

    r = check_array(ref.points if isinstance(ref, Pattern) else ref, "reference", (N_STEPS, N_MARKERS, 2))
    p = check_array(pat.points if isinstance(pat, Pattern) else pat, "pattern", (N_STEPS, N_MARKERS, 2))
    b = correspond_batch(r, p[None].copy(), lam=lam, upsample=upsample, tau_modes=tau_modes)
    return Correspondence(tau=b.tau[0], xi=b.xi[0], cost=float(b.cost[0]), path=b.path[0], lam=lam)


def _same_bits(a: Correspondence, b: Correspondence) -> bool:
    return (a.tau.tobytes() == b.tau.tobytes() and a.xi.tobytes() == b.xi.tobytes() and a.path.tobytes() == b.path.tobytes()
            and a.path.dtype == b.path.dtype and np.float64(a.cost).tobytes() == np.float64(b.cost).tobytes() and a.lam == b.lam)


@pytest.mark.parametrize("upsample,tau_modes", [(1, 0), (2, 2), (DEFAULT_UPSAMPLE, DEFAULT_TAU_MODES)])
@pytest.mark.parametrize("lam", [0.0, DEFAULT_LAMBDA, 0.5])
def test_single_call_fast_path_is_bit_identical_to_the_checked_path(upsample, tau_modes, lam):
    """correspond() with every shortcut (prepared reference recognised by its bytes, cheap pattern check, output frozen
    in place) gives the same bits as the checked batch path, on seeded random cycles, walker styles and real (CMU,
    biomechZoo) patterns, in every kind of input; alternating references and options re-prepare correctly."""
    from vision_motion import walker_pattern
    from vision_motion.model import real_training_patterns

    rng = np.random.default_rng(11)
    real = real_training_patterns(subjects=None)[:6]
    assert len(real) == 6
    walkers = [walker_pattern(s, random_state=k) for k, s in enumerate(("walk", "run", "limp", "march"))]
    randoms = [smooth_cycle(rng, limp_like(step_phases())) + rng.normal(scale=0.02, size=(N_STEPS, N_MARKERS, 2)) for _ in range(4)]
    refs = [walker_pattern("walk"), real[0], smooth_cycle(rng, step_phases())]
    pats = [*real[1:], *walkers, *randoms]
    n_checked = 0
    for _ in range(2):  # the second pass finds each reference prepared (or re-prepares it after another)
        for ref in refs:
            for pat in pats:
                points = pat.points if isinstance(pat, Pattern) else pat
                want = _full_path(ref, pat, lam, upsample, tau_modes)
                for r in (ref, np.array(ref.points if isinstance(ref, Pattern) else ref)):
                    for p in (pat, np.array(points), np.asfortranarray(points), np.repeat(points, 2, axis=0)[::2]):
                        got = correspond(r, p, lam, upsample=upsample, tau_modes=tau_modes)
                        assert _same_bits(got, want)
                        n_checked += 1
    assert n_checked == 2 * len(refs) * len(pats) * 2 * 4
    assert len(compiled("correspondence._kernel", "solve_one").signatures) == 1  # every kind of input: one compiled signature


def test_single_call_rechecks_a_reference_changed_in_place():
    """The prepared reference is recognised by its bytes: an in-place change of the caller's array prepares it again."""
    ref, pat, _ = cycle_pair(2)
    first, row = correspond(ref, pat), ref[7].copy()
    ref[7] += 0.1
    second = correspond(ref, pat)
    assert _same_bits(second, _full_path(ref, pat, DEFAULT_LAMBDA, DEFAULT_UPSAMPLE, DEFAULT_TAU_MODES))
    assert not np.array_equal(first.xi, second.xi)
    ref[7] = row
    assert _same_bits(correspond(ref, pat), first)


def test_single_call_pattern_check_catches_every_non_finite_value():
    """The cheap finiteness test of a clean pattern (its dot product with zeros) sends NaN and both infinities to the
    full check and its messages; huge finite values (whose sum overflows) are accepted like the checked path does."""
    ref, pat, _ = cycle_pair(3)
    for bad, message in ((np.nan, "no NaN values, got 1 NaN entries"), (np.inf, "finite values, got infinite values"),
                         (-np.inf, "finite values, got infinite values")):
        p = pat.copy()
        p[N_STEPS - 1, N_MARKERS - 1, 1] = bad
        with pytest.raises(InputError, match=rf"^pattern: expected {message}"):
            correspond(ref, p)
        with pytest.raises(InputError, match=rf"^pattern: expected {message}"):
            correspond(ref, np.asfortranarray(p))
    both = pat.copy()
    both[0, 0, 0], both[1, 0, 0] = np.inf, -np.inf  # their sum is NaN, with a warning: the check does not sum
    for call in (lambda: correspond(ref, both), lambda: correspond_batch(ref, both[None])):
        with pytest.raises(InputError, match=r"^pattern(s)?: expected finite values, got infinite values"):
            call()
    huge = np.full_like(pat, 1e308)  # finite, but its sum overflows (with a warning)
    with np.errstate(over="ignore", invalid="ignore"):  # the kernel's own arithmetic overflows on it
        got = correspond(ref, huge)
        tau, xi, _, path = solve(ref.reshape(N_STEPS, -1), huge.reshape(1, N_STEPS, -1), DEFAULT_LAMBDA, DEFAULT_UPSAMPLE, DEFAULT_TAU_MODES)
    assert got.tau.tobytes() == tau.tobytes() and got.xi.tobytes() == xi.tobytes() and got.path.tobytes() == path.tobytes()
