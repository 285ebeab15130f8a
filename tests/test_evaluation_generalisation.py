"""Tests of vision_motion.evaluation (no real data needed: file names and the synthetic walker only)."""
from __future__ import annotations

import numpy as np
import pytest

from vision_motion import evaluation as E
from vision_motion.errors import InputError


@pytest.mark.parametrize("name, source, subject, content", [
    ("walk/dataset-2_walk_normal_001.bvh", "bandai_namco", "bn:d2:normal", "walk"),
    ("run/dataset-2_run_normal_001.bvh", "bandai_namco", "bn:d2:normal", "run"),
    ("dataset-1_walk-left_normal_001.bvh", "bandai_namco", "bn:d1:normal", "walk-left"),
    ("cmu-amc/07/07_01.amc", "cmu", "cmu07", "amc"),
    ("09_06.amc", "cmu", "cmu09", "amc"),
    ("other/131_02.bvh", "cmu", "cmu131", "bvh"),
    ("HC002D_Straight_HC002D06.c3d", "biomechzoo", "HC002D", "Straight"),
    ("HC021A_Turn_HC21A23.c3d", "biomechzoo", "HC021A", "Turn"),
    ("subject10_Seq_3_Gen_M_GeometricPositions_AR.csv", "ucalgary", "ucalgary10", "AR"),
])
def test_identify(name, source, subject, content):
    cid = E.identify(name)
    assert (cid.source, cid.subject, cid.content) == (source, subject, content)
    assert cid.source in E.SOURCES


def test_identify_unknown_name():
    with pytest.raises(InputError, match="path: expected a file named as one of the real sources"):
        E.identify("holiday.mp4")


def test_ucalgary_trial():
    t = E.ucalgary_trial("subject7_Seq_5_Gen_F_GeometricPositions_AL.csv")
    assert t == {"subject": 7, "seq": 5, "sex": "F", "type": "AL", "label": "limp", "side": "left"}
    assert E.ucalgary_trial("subject7_Seq_1_Gen_F_GeometricPositions_N.csv")["label"] == "walk"
    with pytest.raises(InputError):
        E.ucalgary_trial("07_01.amc")


def test_loso_splits_and_predict():
    subjects = ["b", "a", "b", "c", "a"]
    folds = E.loso_splits(subjects)
    assert [f[0] for f in folds] == ["a", "b", "c"]
    for s, train, test in folds:
        assert all(subjects[i] == s for i in test) and all(subjects[i] != s for i in train)
        assert sorted(np.r_[train, test].tolist()) == list(range(5))
    assert E.loso_splits(["x", "x"]) == []
    # the prediction of each item never sees its subject
    items = list(range(5))
    pred = E.loso_predict(items, subjects, lambda tr, te: [tuple(sorted({subjects[i] for i in tr}))] * len(te))
    for i, p in enumerate(pred):
        assert subjects[i] not in p
    with pytest.raises(InputError):
        E.loso_predict(items, subjects[:3], lambda tr, te: te)


def test_result_probability_and_interval():
    assert E.result_probability({"label": "walk", "scores": {"walk": 0.99}}) is None
    assert E.result_probability({"label": "walk", "probabilities": {"walk": 0.7, "run": 0.3}}) == 0.7
    assert E.result_probability({"label": "unknown", "probabilities": {"walk": 0.4, "run": 0.6}}) == 0.6
    assert E.result_probability({"label": "walk", "probability": 0.8}) == 0.8
    assert E.result_interval({"direction_deg": 10.0}, "direction_deg") is None
    assert E.result_interval({"direction_deg_interval": [5, 15]}, "direction_deg") == (5.0, 15.0)
    assert E.result_interval({"direction_deg": 10.0, "uncertainty": {"direction_deg": 3.0}}, "direction_deg") == (7.0, 13.0)
    assert E.result_interval({"intervals": {"direction_deg": (1, 2)}}, "direction_deg") == (1.0, 2.0)


def test_accuracy_and_cluster_bootstrap():
    assert E.accuracy(["a", "b", "a"], ["a", "a", "a"]) == pytest.approx(2 / 3)
    assert np.isnan(E.accuracy([], []))
    v = [1, 1, 1, 0, 0, 0]
    lo, hi = E.cluster_bootstrap_ci(v, ["x", "x", "x", "y", "y", "y"], n_boot=500)
    assert lo == 0.0 and hi == 1.0  # two clusters: the mean is 0, 0.5 or 1
    lo, hi = E.cluster_bootstrap_ci([1.0] * 4, list("abcd"))
    assert lo == hi == 1.0
    assert E.cluster_bootstrap_ci(v, ["x"] * 6, seed=1) == E.cluster_bootstrap_ci(v, ["x"] * 6, seed=1)


def test_expected_calibration_error():
    # perfectly calibrated: in the 0.75 bin, 3 of 4 right
    assert E.expected_calibration_error([0.75] * 4, [1, 1, 1, 0]) == pytest.approx(0.0)
    # always sure, right half of the time
    assert E.expected_calibration_error([1.0] * 4, [1, 0, 1, 0]) == pytest.approx(0.5)
    # two bins weighted by their counts
    ece = E.expected_calibration_error([0.95, 0.95, 0.55, 0.55], [1, 1, 0, 0])
    assert ece == pytest.approx(0.5 * 0.05 + 0.5 * 0.55)
    with pytest.raises(InputError):
        E.expected_calibration_error([1.2], [1])
    assert E.confident_wrong_rate([0.95, 0.95, 0.5, 0.99], [1, 0, 0, 1]) == pytest.approx(0.25)


def test_interval_coverage_gain_rms_spearman():
    assert E.interval_coverage([(0, 2), (0, 2), None, (3, 1)], [1, 5, 1, 2]) == pytest.approx(0.5)
    t = np.array([-45, -20, 0, 20, 45], float)
    g = E.gain_fit(t, 0.65 * t + 2)
    assert g["gain"] == pytest.approx(0.65) and g["offset"] == pytest.approx(2.0) and g["n"] == 5
    assert np.isnan(E.gain_fit([1, 1], [2, 3])["gain"])
    assert E.end_gain(t, 0.65 * t + 2) == pytest.approx(0.65)
    assert np.isnan(E.end_gain([0, 45], [0, 40]))
    assert E.rms([3, -4, np.nan]) == pytest.approx(np.sqrt(12.5))
    assert E.spearman([0, 1, 2, 3], [0, 10, 20, 1000]) == pytest.approx(1.0)
    assert E.spearman([0, 1, 2, 3], [3, 2, 1, 0]) == pytest.approx(-1.0)
    assert np.isnan(E.spearman([1, 1, 1], [1, 2, 3]))


def test_frame_step_and_middle_window():
    assert E.frame_step(120, 30) == 4 and E.frame_step(100, 30) == 3 and E.frame_step(30, 30) == 1 and E.frame_step(20, 30) == 1
    assert E.middle_window(100, 30.0, None) == slice(0, 100)
    assert E.middle_window(100, 30.0, 10.0) == slice(0, 100)
    w = E.middle_window(300, 30.0, 4.0)
    assert w.stop - w.start == 121 and w.start == (300 - 121) // 2


def test_body_gait_stats_of_the_walker():
    from vision_motion.walker import WalkerParams, sample_params, simulate_walker

    p = sample_params("walk")
    m = simulate_walker("walk", cycles=2.0, fps=30.0, params=p)
    s = E.body_gait_stats(m.joints3d, m.fps)
    hh = s["hip_head_m"]
    # rigid segments: the measured lengths are the walker's own
    assert s["shoulder_width_hh"] * hh == pytest.approx(2 * p.shoulder_half_width, rel=1e-6)
    assert s["upper_arm_hh"] * hh == pytest.approx(p.upper_arm, rel=1e-6)
    assert s["forearm_hh"] * hh == pytest.approx(p.forearm, rel=1e-6)
    assert s["speed_mps"] == pytest.approx(p.stride_m * p.cadence_hz, rel=0.05)
    assert 0 < s["step_width_hh"] < 0.5 and s["arm_swing_hh"] > 0
    # wider shoulders and a larger arm swing are measured as such
    wide = WalkerParams(**{**p.__dict__, "shoulder_half_width": 1.4 * p.shoulder_half_width, "arm_amplitude": 2.0})
    s2 = E.body_gait_stats(simulate_walker("walk", cycles=2.0, fps=30.0, params=wide).joints3d, 30.0)
    assert s2["shoulder_width_hh"] == pytest.approx(1.4 * s["shoulder_width_hh"], rel=0.02)
    assert s2["arm_swing_hh"] > 1.5 * s["arm_swing_hh"]
    summ = E.summarise_stats([s, s2])
    assert summ["shoulder_width_hh"]["n"] == 2 and summ["shoulder_width_hh"]["min"] == pytest.approx(s["shoulder_width_hh"])
