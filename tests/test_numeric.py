"""vision_motion._numeric against scipy (the reference), and the classification path without scipy."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.optimize import minimize_scalar
from scipy.signal import find_peaks as scipy_find_peaks
from scipy.special import logsumexp as scipy_logsumexp

from vision_motion import _numeric, periodic
from vision_motion.correspondence._interp import time_map_at
from vision_motion.containers import N_STEPS
from vision_motion.errors import InputError
from vision_motion.gaps import spline_interpolant
from vision_motion.markers import N_MARKERS
from vision_motion.model._confidence import platt_features

from conftest import SYNTHETIC_VIDEOS


def knots(rng: np.random.Generator, n: int, kind: str) -> np.ndarray:
    """Strictly increasing breakpoints: uniform frames, frames with gaps (a marker's known samples), or random reals."""
    if kind == "frames":
        return np.arange(n, dtype=float) + 3.0
    if kind == "gappy":
        return np.cumsum(rng.choice([1, 1, 1, 2, 5, 12], size=n)).astype(float)
    return np.cumsum(rng.uniform(0.2, 3.0, size=n)) - 4.0


def queries(rng: np.random.Generator, x: np.ndarray) -> np.ndarray:
    """Inside, at every knot, at both ends, just beyond and far beyond the knots."""
    span = x[-1] - x[0]
    inside = rng.uniform(x[0], x[-1], size=50)
    return np.concatenate([inside, x, [x[0], x[-1], x[0] - 1e-9, x[-1] + 1e-9, x[0] - 0.3 * span, x[-1] + 0.4 * span]])


def assert_close_scaled(ours, theirs, y, rtol=1e-10):
    """Equal to ``rtol`` of the data's scale (NaN where scipy is NaN)."""
    scale = max(1.0, float(np.abs(y).max()))
    np.testing.assert_allclose(ours, theirs, rtol=rtol, atol=rtol * scale, equal_nan=True)
    assert np.array_equal(np.isnan(ours), np.isnan(theirs))


# ----------------------------------------------------------------------------- cubic spline


@pytest.mark.parametrize("n", [2, 3, 4, 5, 7, 30, 400])
@pytest.mark.parametrize("kind", ["frames", "gappy", "real"])
@pytest.mark.parametrize("trailing", [(), (2,), (3, 2)])
@pytest.mark.parametrize("extrapolate", [True, False])
def test_cubic_spline_is_scipys_not_a_knot_spline(n, kind, trailing, extrapolate):
    rng = np.random.default_rng(n * 1000 + len(trailing) * 10 + len(kind))
    x = knots(rng, n, kind)
    y = rng.normal(0.0, 50.0, size=(n,) + trailing) + 300.0
    ours = _numeric.cubic_spline(x, y, extrapolate=extrapolate)
    ref = CubicSpline(x, y, axis=0, bc_type="not-a-knot", extrapolate=extrapolate)
    assert ours.c.shape == ref.c.shape
    np.testing.assert_allclose(ours.c, ref.c, rtol=1e-10, atol=1e-10 * float(np.abs(ref.c).max()))
    q = queries(rng, x)
    assert_close_scaled(ours(q), ref(q), y)
    q2 = q[:40].reshape(-1, 2, 4)  # any query shape
    assert ours(q2).shape == ref(q2).shape == q2.shape + trailing
    assert_close_scaled(ours(q2), ref(q2), y)
    assert_close_scaled(ours(x), y, y, rtol=1e-12)  # through every sample


@pytest.mark.parametrize("seed", range(5))
def test_cubic_spline_of_a_marker_with_gaps(seed):
    """As gaps.py uses it: a track's known frames (long gaps, one isolated sample) and values in pixels."""
    rng = np.random.default_rng(seed)
    n = 300
    known = rng.uniform(size=n) > 0.3
    known[100:160] = False
    known[130] = True
    t = np.flatnonzero(known).astype(float)
    y = 200 + 80 * np.sin(t[:, None] / 9.0 + [0.0, 1.0]) + rng.normal(0, 2, (t.size, 2))
    q = np.arange(n, dtype=float)
    ours = spline_interpolant(t, y)(q)
    assert_close_scaled(ours, CubicSpline(t, y, axis=0, bc_type="not-a-knot", extrapolate=False)(q), y)
    assert np.isnan(ours[: int(t[0])]).all() and np.isfinite(ours[int(t[0]): int(t[-1]) + 1]).all()


def test_cubic_spline_is_exact_on_cubics_and_ill_spaced_knots():
    x = np.array([0.0, 1e-3, 1.0, 50.0, 50.001, 120.0])
    y = 0.5 * x**3 - 2 * x**2 + x - 7
    q = np.linspace(0.0, 120.0, 97)
    ref = CubicSpline(x, y)(q)
    assert_close_scaled(_numeric.cubic_spline(x, y)(q), ref, ref)
    assert_close_scaled(_numeric.cubic_spline(x, y)(q), 0.5 * q**3 - 2 * q**2 + q - 7, ref, rtol=1e-9)


def test_nan_query_gives_nan():
    f = _numeric.cubic_spline([0.0, 1.0, 2.0, 4.0], [1.0, 2.0, 0.0, 3.0])
    out = f(np.array([np.nan, 1.5]))
    ref = CubicSpline([0.0, 1.0, 2.0, 4.0], [1.0, 2.0, 0.0, 3.0])(np.array([np.nan, 1.5]))
    assert np.isnan(out[0]) and np.isnan(ref[0]) and out[1] == pytest.approx(ref[1], abs=1e-13)


@pytest.mark.parametrize("build", [_numeric.cubic_spline, _numeric.pchip])
@pytest.mark.parametrize("x, y, match", [
    ([0.0, 1.0, 2.0, 3.0], [1.0, np.nan, 2.0, 3.0], "y: expected finite"),
    ([0.0, np.inf, 2.0, 3.0], [1.0, 0.0, 2.0, 3.0], "y: expected finite"),
    ([0.0, 2.0, 1.0, 3.0], [1.0, 0.0, 2.0, 3.0], "x: expected strictly increasing"),
    ([0.0, 1.0, 1.0, 3.0], [1.0, 0.0, 2.0, 3.0], "x: expected strictly increasing"),
    ([0.0], [1.0], "x: expected a 1-D array of at least 2"),
    ([0.0, 1.0, 2.0], [1.0, 2.0], "y: expected an array of 3 rows"),
])
def test_bad_samples_are_rejected_as_scipy_rejects_them(build, x, y, match):
    scipy_cls = CubicSpline if build is _numeric.cubic_spline else PchipInterpolator
    with pytest.raises(ValueError):
        scipy_cls(x, y)
    with pytest.raises(InputError, match=match):
        build(x, y)


@pytest.mark.parametrize("seed", range(4))
def test_tridiagonal_solver_with_pivoting(seed):
    rng = np.random.default_rng(seed)
    n = 40
    dl, d, du = rng.normal(size=n - 1), rng.normal(size=n) * (0.1 if seed % 2 else 5.0), rng.normal(size=n - 1)
    a = np.diag(d) + np.diag(dl, -1) + np.diag(du, 1)
    b = rng.normal(size=(n, 3))
    np.testing.assert_allclose(a @ _numeric.solve_tridiagonal(dl, d, du, b), b, atol=1e-9)
    # a tiny (or zero) first pivot: only row interchanges keep the solution accurate
    for d0 in (1e-20, 0.0):
        d = np.array([d0, 1.0, 2.0, 1.0])
        dl, du = np.array([1.0, 1.0, 0.5]), np.array([1.0, 0.3, 1.0])
        a = np.diag(d) + np.diag(dl, -1) + np.diag(du, 1)
        b = np.arange(8.0).reshape(4, 2)
        np.testing.assert_allclose(_numeric.solve_tridiagonal(dl, d, du, b), np.linalg.solve(a, b), rtol=1e-13, atol=1e-13)
    with pytest.raises(InputError, match="non-singular tridiagonal"):
        _numeric.solve_tridiagonal(np.zeros(2), np.array([1.0, 0.0, 1.0]), np.zeros(2), np.ones((3, 1)))


# ----------------------------------------------------------------------------- PCHIP


@pytest.mark.parametrize("n", [2, 3, 4, 21, 60])
@pytest.mark.parametrize("kind", ["frames", "gappy", "real"])
@pytest.mark.parametrize("shape", ["random", "monotone", "flat"])
@pytest.mark.parametrize("extrapolate", [True, False])
def test_pchip_is_scipys(n, kind, shape, extrapolate):
    rng = np.random.default_rng(n * 100 + len(kind) + len(shape))
    x = knots(rng, n, kind)
    y = rng.normal(0.0, 3.0, size=(n, 2))
    if shape == "monotone":  # as the time map: a running maximum (flat stretches, no decrease)
        y = np.maximum.accumulate(y, axis=0)
    elif shape == "flat":
        y = np.round(y)  # repeated values: zero slopes, sign changes
    ours = _numeric.pchip(x, y, extrapolate=extrapolate)
    ref = PchipInterpolator(x, y, axis=0, extrapolate=extrapolate)
    np.testing.assert_allclose(ours.c, ref.c, rtol=1e-13, atol=1e-13)
    q = queries(rng, x)
    assert_close_scaled(ours(q), ref(q), y, rtol=1e-13)
    assert_close_scaled(_numeric.pchip(x, y[:, 0])(q), PchipInterpolator(x, y[:, 0])(q), y, rtol=1e-13)  # 1-D values


@pytest.mark.parametrize("seed", range(5))
def test_time_map_is_scipys_pchip_of_the_cumulative_maximum(seed):
    rng = np.random.default_rng(seed)
    grid = np.arange(N_STEPS, dtype=float)
    tau = rng.normal(0.0, 1.5, N_STEPS)
    t = np.concatenate([rng.uniform(0, N_STEPS - 1, 40), grid])
    expect = PchipInterpolator(grid, np.maximum.accumulate(grid + tau))(t)
    np.testing.assert_allclose(time_map_at(tau, t, 4), expect, rtol=1e-13, atol=1e-13)


# ----------------------------------------------------------------------------- logsumexp


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("axis", [None, 0, 1, -1])
def test_logsumexp_is_scipys(seed, axis):
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 10.0 ** (seed % 4), size=(7, 5))
    a[rng.uniform(size=a.shape) < 0.3] = -np.inf  # log of zero probabilities
    a[2] = -np.inf                                # a row of them only
    a[3, :2] = a[3].max() if np.isfinite(a[3]).any() else 0.0  # a tied maximum
    a[4, 1] = 800.0                               # exp would overflow
    np.testing.assert_allclose(_numeric.logsumexp(a, axis=axis), scipy_logsumexp(a, axis=axis), rtol=1e-15, atol=0)


@pytest.mark.parametrize("a", [[1.0], [-np.inf], [np.inf, 1.0], [np.nan, 1.0], [-np.inf, -np.inf], [], [1e308, 1e308],
                               [-1e308, 3.0, 3.0], [0.5, -np.inf, 2.0]])
def test_logsumexp_special_values(a):
    ours, ref = _numeric.logsumexp(np.array(a)), scipy_logsumexp(np.array(a))
    assert np.shape(ours) == np.shape(ref) == ()
    np.testing.assert_allclose(ours, ref, rtol=1e-15, atol=0, equal_nan=True)


def test_platt_features_use_the_log_odds_of_the_top_class():
    rng = np.random.default_rng(3)
    D = rng.dirichlet(np.ones(4) * 0.3, size=50)
    D[0] = [1.0, 0.0, 0.0, 0.0]
    feats = platt_features(D, rng.uniform(0.5, 2.0, 50), None, np.zeros(50, bool))
    logD = np.log(np.clip(D, 1e-300, 1.0))
    top = D.argmax(axis=1)
    others = np.where(np.arange(4)[None] == top[:, None], -np.inf, logD)
    lse = scipy_logsumexp(others, axis=1)
    expect = np.clip(logD[np.arange(50), top] - np.maximum(lse, np.log(1e-300)), -40.0, 40.0) / 10.0
    np.testing.assert_allclose(feats[:, 0], expect, rtol=1e-14, atol=1e-14)


# ----------------------------------------------------------------------------- bounded minimisation


FUNCTIONS = {
    "quadratic": lambda x: (x - 0.3) ** 2,
    "quartic": lambda x: (x - 1.7) ** 4 + 0.1 * x,
    "cosine": lambda x: np.cos(3 * x) + 0.2 * x,
    "kink": lambda x: abs(x - 0.77) + 2.0,
    "at_lower_bound": lambda x: x,
    "at_upper_bound": lambda x: -np.exp(x),
    "flat": lambda x: 1.0,
    "steps": lambda x: np.floor(4 * x) ** 2 - 3 * np.floor(4 * x),
    "rounded_cosine": lambda x: np.round(2 * np.cos(5 * x)) / 2,           # ties between the kept points
    "rounded_wave": lambda x: np.round(np.sin(7 * x) + (x - 0.5) ** 2),
}


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
@pytest.mark.parametrize("bounds", [(-1.0, 2.0), (0.25, 0.35), (0.3, 0.3), (-30.0, 41.0)])
@pytest.mark.parametrize("xatol", [1e-5, 1e-3, 0.5])
def test_minimize_bounded_takes_scipys_steps(name, bounds, xatol):
    f = FUNCTIONS[name]
    seen = []
    ref = minimize_scalar(f, bounds=bounds, method="bounded", options={"xatol": xatol})
    x, fx, nfev = _numeric.minimize_bounded(lambda v: seen.append(v) or f(v), *bounds, xatol=xatol)
    assert nfev == ref.nfev == len(seen)
    assert x == ref.x and fx == ref.fun  # the same points evaluated, the same arithmetic


@pytest.mark.parametrize("maxiter", [1, 2, 5])
def test_minimize_bounded_stops_at_maxiter_as_scipy(maxiter):
    f = FUNCTIONS["cosine"]
    ref = minimize_scalar(f, bounds=(-1.0, 2.0), method="bounded", options={"xatol": 1e-9, "maxiter": maxiter})
    x, fx, nfev = _numeric.minimize_bounded(f, -1.0, 2.0, xatol=1e-9, maxiter=maxiter)
    assert (x, fx, nfev) == (ref.x, ref.fun, ref.nfev)


def test_minimize_bounded_rejects_bad_bounds():
    with pytest.raises(InputError, match="bounds: expected finite bounds lo <= hi"):
        _numeric.minimize_bounded(abs, 1.0, 0.0)
    with pytest.raises(InputError, match="bounds"):
        _numeric.minimize_bounded(abs, 0.0, np.inf)


@pytest.mark.parametrize("seed", range(4))
def test_refine_period_is_scipys_bounded_minimum_of_the_fit_residual(seed):
    rng = np.random.default_rng(seed)
    period = rng.uniform(25.0, 40.0)
    frames = np.arange(int(3.3 * period), dtype=float)
    coef = rng.normal(size=(2 * periodic.DEFAULT_ORDER + 1, N_MARKERS, 2)) / np.arange(1, 2 * periodic.DEFAULT_ORDER + 2)[:, None, None]
    body = np.tensordot(periodic.fourier_basis(frames / (period * 1.004), periodic.DEFAULT_ORDER), coef, axes=(1, 0))
    body += 0.01 * rng.normal(size=body.shape) + 1e-3 * frames[:, None, None]
    order = periodic.cap_order(periodic.DEFAULT_ORDER, period, frames.size)
    half = max(1.0, 0.015 * period)
    ref = minimize_scalar(lambda p: periodic.fit_residual(body, frames, p, order), bounds=(period - half, period + half),
                          method="bounded", options={"xatol": 1e-3})
    got = periodic.refine_period(body, period, frames)
    assert got == float(ref.x)
    assert abs(got - period * 1.004) < 0.05


# ----------------------------------------------------------------------------- peaks


def peak_signals():
    rng = np.random.default_rng(7)
    t = np.arange(400)
    yield "gait", np.abs(np.sin(t / 9.0)) * 30 + rng.normal(0, 1.0, t.size)
    yield "plateaus", np.round(np.abs(np.sin(t / 6.0)) * 4 + rng.normal(0, 0.3, t.size))
    yield "noise", rng.normal(size=300)
    yield "flat_ends", np.r_[5.0, 5.0, 1.0, 3.0, 3.0, 3.0, 0.0, 2.0, 2.0]
    yield "short", np.array([0.0, 1.0, 0.0])
    yield "two", np.array([1.0, 2.0])
    yield "empty", np.array([])
    yield "monotone", np.arange(10.0)


@pytest.mark.parametrize("name, x", list(peak_signals()))
@pytest.mark.parametrize("distance", [None, 1, 1.5, 6, 40])
@pytest.mark.parametrize("prominence", [None, 1e-6, 0.5, 5.0])
def test_find_peaks_is_scipys(name, x, distance, prominence):
    ref, _ = scipy_find_peaks(x, distance=distance, prominence=prominence)
    ours = _numeric.find_peaks(x, distance=distance, prominence=prominence)
    assert ours.dtype.kind == "i" and np.array_equal(ours, ref)


@pytest.mark.parametrize("style, fps", [("walk", 30.0), ("run", 60.0), ("limp", 25.0)])
def test_motion_cadence_is_from_scipys_peaks(style, fps):
    from vision_motion.markers import MARKER_INDEX
    from vision_motion.motion import Motion3D, motion_summary
    from vision_motion.walker import body_joints

    rng = np.random.default_rng(len(style))
    phase = np.arange(int(4.3 * fps)) / (fps * (0.7 if style == "run" else 1.1))
    joints = body_joints(style, phase) + rng.normal(0.0, 0.004, (phase.size, N_MARKERS, 3))
    d = joints[:, MARKER_INDEX["left_ankle"]] - joints[:, MARKER_INDEX["right_ankle"]]
    dist = np.hypot(d[:, 0], d[:, 2])
    peaks, _ = scipy_find_peaks(dist, distance=max(1, int(0.2 * fps)),
                                prominence=0.3 * (np.percentile(dist, 95) - np.percentile(dist, 5)))
    assert peaks.size >= 4
    got = motion_summary(Motion3D(joints3d=joints, fps=fps, skeleton="BN"))["cadence_steps_per_min"]
    assert got == 60.0 * fps / np.median(np.diff(peaks))


def test_find_peaks_rejects_bad_arguments():
    with pytest.raises(InputError, match="distance: expected at least 1"):
        _numeric.find_peaks(np.zeros(5), distance=0.5)
    with pytest.raises(InputError, match="x: expected a 1-D signal"):
        _numeric.find_peaks(np.zeros((5, 2)))


# ----------------------------------------------------------------------------- the commands without scipy


_TRACE = r"""
import json, sys, traceback
importers = {}
class Trace:
    '''Record which package imports each scipy module first (the innermost frame outside importlib and scipy).'''
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "scipy" and name not in importers:
            frames = [f.filename for f in traceback.extract_stack()[:-1]]
            outer = [f for f in frames if "importlib" not in f and "/scipy/" not in f and not f.startswith("<")]
            importers[name] = outer[-1] if outer else "?"
        return None
sys.meta_path.insert(0, Trace())
from vision_motion.cli import main
rc = main(sys.argv[1:])
print("\n" + json.dumps({"rc": rc, "importers": importers, "numba": "numba" in sys.modules,
                         "scipy": sorted(m for m in sys.modules if m.startswith("scipy"))}))
"""


@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    """A bundled clip with gaps (spline filling on both the kinematic and the plain path), its tracks and pattern."""
    from vision_motion.cli import main
    from vision_motion.model import default_model

    default_model()  # the built-in model in the session's disk cache: the commands below load it, not build it
    clip = SYNTHETIC_VIDEOS / "05_walk_par_azp25_elm10.mp4"
    out = tmp_path_factory.mktemp("noscipy")
    tracks, pattern = out / "clip.tracks.npz", out / "clip.pattern.npz"
    assert main(["track", str(clip), "-o", str(tracks), "-q"]) == 0
    assert main(["pattern", str(clip), "-o", str(pattern), "-q"]) == 0
    return {"CLIP": clip, "TRACKS": tracks, "PATTERN": pattern}


@pytest.mark.parametrize("command, source", [("classify", "CLIP"), ("classify", "PATTERN"), ("analyse", "TRACKS")])
def test_the_classification_path_imports_no_scipy(derived, command, source):
    """Whole process: nothing on the path from a clip, tracks or pattern to its label imports scipy.

    numba (while the kernels are JIT-compiled) imports ``scipy`` and ``scipy.linalg`` itself; every other
    importer fails the test, and without numba no scipy module may be loaded at all.
    """
    proc = subprocess.run([sys.executable, "-c", _TRACE, command, str(derived[source]), "--json"],
                          capture_output=True, text=True, check=True)
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["rc"] == 0
    assert json.loads(proc.stdout.strip().rsplit("\n", 1)[0])["label"]  # the command did classify
    not_numba = {m: f for m, f in report["importers"].items() if "/numba/" not in f}
    assert not not_numba
    if not report["numba"]:
        assert not any(m.startswith("scipy") for m in report["scipy"])


def test_the_builtin_model_key_hashes_this_module(monkeypatch):
    """The built-in model is calibrated through these routines (logsumexp, PCHIP): a change must rebuild its cache."""
    from pathlib import Path

    from vision_motion.model import _builtin

    key = _builtin._default_model_key()
    read = Path.read_bytes
    target = Path(_numeric.__file__)
    monkeypatch.setattr(Path, "read_bytes", lambda self: read(self) + (b"#" if self == target else b""))
    assert _builtin._default_model_key() != key
