"""Tests of vision_motion.references: the built-in phase-alignment references are walker patterns."""
from __future__ import annotations

import numpy as np

from vision_motion.containers import N_STEPS
from vision_motion.markers import N_MARKERS
from vision_motion.references import (DEFAULT_REFERENCE_AZIMUTHS, DEFAULT_REFERENCE_ELEVATIONS, DEFAULT_REFERENCE_MARCH,
                                      builtin_references)
from vision_motion.walker import walker_pattern


def test_builtin_references_are_walker_patterns():
    refs = builtin_references()
    n_views = len(DEFAULT_REFERENCE_AZIMUTHS) * len(DEFAULT_REFERENCE_ELEVATIONS)
    assert refs.shape == ((3 + len(DEFAULT_REFERENCE_MARCH)) * n_views, N_STEPS, N_MARKERS, 2)
    i_az, i_el = DEFAULT_REFERENCE_AZIMUTHS.index(30.0), DEFAULT_REFERENCE_ELEVATIONS.index(-12.5)
    view = i_el * len(DEFAULT_REFERENCE_AZIMUTHS) + i_az
    np.testing.assert_allclose(refs[2 * n_views + view], walker_pattern("limp", azimuth=30.0, elevation=-12.5).points, atol=1e-12)
    m = DEFAULT_REFERENCE_MARCH.index(0.6)
    np.testing.assert_allclose(refs[(3 + m) * n_views + view],
                               walker_pattern("march", march_degree=0.6, azimuth=30.0, elevation=-12.5).points, atol=1e-12)


def test_builtin_references_are_read_only_and_the_default_of_the_alignment():
    from vision_motion.preprocess import reference_cycles

    refs = builtin_references()
    assert not refs.flags.writeable and reference_cycles(None) is refs
