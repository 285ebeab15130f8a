"""Tests of vision_motion.experimental.align: the phase alignment by the correspondence cost."""
from __future__ import annotations

import pytest
from test_preprocess import circ, rms, walker_tracks

from vision_motion import preprocess as pp
from vision_motion.errors import InputError
from vision_motion.experimental import align
from vision_motion.references import DEFAULT_REFERENCE_AZIMUTHS, DEFAULT_REFERENCE_ELEVATIONS, builtin_references
from vision_motion.walker import walker_pattern


@pytest.mark.parametrize("method", ["l2", "correspondence"])
def test_align_phase_with_own_reference(method):
    traj, _ = walker_tracks("walk", start_phase=0.3)
    ref = walker_pattern("walk", random_state=3)
    pat = align.make_pattern(traj, reference=ref, align=method)
    assert pat.meta["alignment"] == method and pat.meta["alignment_reference"] == 0
    assert circ(pat.meta["start_phase"], -0.3) <= 0.01
    assert rms(pat.points, ref.points) <= 0.02
    several = align.make_pattern(traj, reference=[walker_pattern("run"), ref], align=method)
    assert several.meta["alignment_reference"] == 1


def test_correspondence_alignment_with_the_default_family():
    traj, _ = walker_tracks("limp", start_phase=0.3, direction=20.0, elevation=10.0)
    pat = align.make_pattern(traj, align="correspondence")
    assert circ(pat.meta["start_phase"], -0.3) <= 0.01
    refs = builtin_references()
    n_views = len(DEFAULT_REFERENCE_AZIMUTHS) * len(DEFAULT_REFERENCE_ELEVATIONS)
    assert pat.meta["alignment_reference"] // n_views == 2  # a limp reference
    assert rms(pat.points, walker_pattern("limp", azimuth=20.0, elevation=10.0, random_state=3).points) <= 0.02
    assert refs.shape[0] > align.MAX_CORRESPONDENCE_REFERENCES


def test_l2_is_the_product_alignment():
    traj, _ = walker_tracks("walk", start_phase=0.3)
    ref = walker_pattern("walk", random_state=3)
    a, b = align.make_pattern(traj, reference=ref, align="l2"), pp.make_pattern(traj, reference=ref)
    assert a.meta == b.meta and (a.points == b.points).all()


def test_bad_align_method():
    traj, _ = walker_tracks("walk", cycles=2.5)
    with pytest.raises(InputError, match=r"method: expected one of 'l2', 'correspondence', got 'dtw'"):
        align.make_pattern(traj, align="dtw")
