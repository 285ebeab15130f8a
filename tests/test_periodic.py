"""Tests of vision_motion.periodic: the Fourier basis and order cap, the gap-free check, the shared stage."""
from __future__ import annotations

import numpy as np
import pytest

from vision_motion import periodic, preprocess
from vision_motion.errors import InputError
from vision_motion.markers import N_MARKERS


def test_fourier_basis_columns():
    p = np.array([0.0, 0.125, 0.5])
    B = periodic.fourier_basis(p, 2)
    assert B.shape == (3, 5)
    np.testing.assert_allclose(B[:, 0], 1.0)
    np.testing.assert_allclose(B[:, 1:3], np.cos(2 * np.pi * p[:, None] * [1, 2]), atol=1e-15)
    np.testing.assert_allclose(B[:, 3:5], np.sin(2 * np.pi * p[:, None] * [1, 2]), atol=1e-15)


def test_cap_order():
    assert periodic.cap_order(6, 30.0) == 6
    assert periodic.cap_order(6, 9.0) == 4                 # (9 - 1) // 2 harmonics in a cycle of 9 frames
    assert periodic.cap_order(6, 30.0, n_samples=10) == 3  # (10 - 2 - 1) // 2 determinable
    assert periodic.cap_order(6, 2.0) == 1


def test_gap_free_points_names_the_gaps():
    pts = np.zeros((5, N_MARKERS, 2))
    pts[1:3, 4] = np.nan
    with pytest.raises(InputError, match=r"points: expected no NaN values \(unfilled gaps\), got NaN in .* \(2 frames\)"):
        periodic.gap_free_points(pts)


def test_fit_residual_of_an_exact_series_is_zero():
    t = np.arange(60, dtype=float)
    body = np.tensordot(periodic.fourier_basis(t / 20.0, 2), np.random.default_rng(0).normal(size=(5, N_MARKERS, 2)), axes=(1, 0))
    assert periodic.fit_residual(body, t, 20.0, 2) < 1e-20
    assert periodic.fit_residual(body, t, 20.0, 2, np.ones((60, N_MARKERS))) < 1e-12


def test_preprocess_re_exports_the_stage():
    for name in ("estimate_period", "fit_fourier", "FourierFit", "fit_scale", "hip_centre", "to_y_up", "DEFAULT_ORDER"):
        assert getattr(preprocess, name) is getattr(periodic, name)
