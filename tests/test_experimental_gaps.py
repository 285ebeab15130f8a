"""Tests of vision_motion.experimental.gaps: the gap-filling methods kept out of the product.

The tests of :mod:`test_gaps` shared by every method run here on the research
methods, with this module's ``fill_gaps`` in place of the product's.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

import test_gaps
from test_gaps import GAPS, N, signal_tracks, with_gaps
from vision_motion import gaps
from vision_motion.errors import InputError
from vision_motion.experimental.gaps import METHODS, fill_gaps
from vision_motion.markers import N_MARKERS


@pytest.fixture
def experimental(monkeypatch):
    """test_gaps' tests with this module's fill_gaps."""
    monkeypatch.setattr(test_gaps, "fill_gaps", fill_gaps)


@pytest.mark.parametrize("method, scipy_cls", [("pchip", PchipInterpolator), ("linear", None)])
def test_interior_gaps_match_scipy(experimental, method, scipy_cls):
    test_gaps.test_interior_gaps_match_scipy(method, scipy_cls)


@pytest.mark.parametrize("method", ["auto", "lowrank"])
def test_flags_purity_and_meta(experimental, method):
    test_gaps.test_flags_purity_and_meta(method)


@pytest.mark.parametrize("method", ["auto", "lowrank"])
def test_max_gap_leaves_long_gaps(experimental, method):
    test_gaps.test_max_gap_leaves_long_gaps(method)


@pytest.mark.parametrize("method", ["auto", "lowrank"])
def test_never_seen_marker_stays_nan(experimental, method):
    test_gaps.test_never_seen_marker_stays_nan(method)


@pytest.mark.parametrize("method", list(gaps.METHODS))
def test_product_methods_are_the_product(method):
    traj = with_gaps(signal_tracks(), GAPS)
    a, b = fill_gaps(traj, method=method), gaps.fill_gaps(traj, method=method)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.meta == b.meta


@pytest.mark.parametrize("method, bound", [("spline", 1.5), ("pchip", 5.0)])
def test_fill_accuracy_on_smooth_signal(method, bound):
    truth = signal_tracks(seed=3)
    traj = with_gaps(truth, GAPS)
    miss = ~traj.visible

    def rms(t):
        return np.sqrt(np.mean(np.sum((t.points - truth) ** 2, axis=-1)[miss]))

    assert rms(fill_gaps(traj, method=method)) < bound
    assert rms(fill_gaps(traj, method=method)) < rms(fill_gaps(traj, method="linear"))
    # a short gap on a smooth signal is nearly exact for the spline
    if method == "spline":
        out = fill_gaps(traj)
        assert np.linalg.norm(out.points[20, 3] - truth[20, 3]) < 0.05


def _lowrank_signal(n: int, seed: int) -> np.ndarray:
    """Tracks sharing a few temporal patterns (like a linked body): rank 5 after centring, plus a trend."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    w = 2 * np.pi / 20.0                               # a fast gait: 20 frames per cycle
    basis = np.stack([np.sin(w * t), np.cos(w * t), np.sin(2 * w * t), np.cos(2 * w * t), t / n], axis=1)
    coef = rng.normal(0, 15, (basis.shape[1], 2 * N_MARKERS))
    return (200 + basis @ coef).reshape(n, N_MARKERS, 2)


def test_lowrank_predicts_long_gaps_from_the_other_markers():
    truth = _lowrank_signal(N, seed=1)
    gaps = {0: [(10, 20)], 4: [(30, 40), (60, 68)], 9: [(5, 15)], 11: [(44, 54)]}
    traj = with_gaps(truth, gaps)
    miss = ~traj.visible

    def rms(out):
        return float(np.sqrt(np.mean(np.sum((out.points - truth) ** 2, axis=-1)[miss])))

    lowrank = fill_gaps(traj, method="lowrank")
    assert set(lowrank.meta["gap_filling"]["per_marker"].values()) == {"rank5"}   # the true rank, found by prediction
    auto = fill_gaps(traj, method="auto")
    assert auto.meta["gap_filling"]["method"] == "auto" and rms(auto) < rms(fill_gaps(traj, method="spline"))
    assert rms(lowrank) < 0.01
    assert rms(fill_gaps(traj, method="spline")) > 100 * rms(lowrank)
    # known samples are untouched, leading gaps come from the other markers too
    np.testing.assert_array_equal(lowrank.points[~miss], truth[~miss])
    lead = fill_gaps(with_gaps(truth, {3: [(0, 12)]}), method="lowrank")
    assert np.abs(lead.points[:12, 3] - truth[:12, 3]).max() < 0.01


@pytest.mark.parametrize("kwargs, pattern", [
    ({"method": "cubic"}, r"method: expected one of 'kinematic', 'periodic', 'spline', 'auto', 'lowrank', 'pchip', 'linear', got 'cubic'"),
    ({"method": "periodic", "period": 1.5}, r"period: expected a value in \[2, inf\], got 1.5"),
    ({"rank": 0}, r"rank: expected a value in \[1, 23\], got 0"),
    ({"edges": "wrap"}, r"edges: expected one of 'hold', 'linear', 'leave', got 'wrap'"),
    ({"max_gap": 0}, r"max_gap: expected a value in \[1, inf\], got 0"),
])
def test_bad_arguments(kwargs, pattern):
    traj = with_gaps(signal_tracks(), GAPS)
    with pytest.raises(InputError, match=pattern):
        fill_gaps(traj, **kwargs)
    assert set(gaps.METHODS) < set(METHODS)
