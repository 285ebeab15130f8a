"""The confidence of a result: fit quality, calibrated probability, intervals, the capped cadence prior (model._confidence, _calibrate)."""
import json

import numpy as np
import pytest

from vision_motion import model as mm
from vision_motion.errors import InputError
from vision_motion.model import _confidence as cf
from vision_motion.walker import walker_pattern


@pytest.fixture(scope="module")
def small():
    """Walk and run prototypes at three views; network examples on a grid and population members (own groups)."""
    pats, proto, groups = [], [], []
    for s in ("walk", "run"):
        for d in (-30.0, 0.0, 30.0):
            pats.append(walker_pattern(s, azimuth=d).replace(params={"direction_deg": d}))
            proto.append(True)
            groups.append("canonical")
        for d in (-30.0, -15.0, 0.0, 15.0, 30.0):
            pats.append(walker_pattern(s, azimuth=d).replace(params={"direction_deg": d}))
            proto.append(False)
            groups.append("canonical")
        for k, d in enumerate((-25.0, -8.0, 8.0, 25.0)):
            pats.append(walker_pattern(s, azimuth=d, random_state=50 + k).replace(params={"direction_deg": d}))
            proto.append(False)
            groups.append(f"seed{50 + k}")
    return mm.MorphableModel(mirror_styles=("walk", "run")).fit(pats, prototypes=np.array(proto), groups=groups)


def _held_out(n=3, seed=200):
    return [walker_pattern(s, azimuth=d, random_state=seed + i).replace(label=s, params={"direction_deg": d})
            for i, (s, d) in enumerate((s, d) for s in ("walk", "run") for d in np.linspace(-20.0, 20.0, n))]


def test_fit_time_span_and_held_out_halfwidths(small):
    assert set(small.span_thresholds_) == {"fit_residual", "correspondence_cost"}
    assert all(v > 0 for v in small.span_thresholds_.values())
    # only the population members (groups without a prototype) are left out
    assert set(small.interval_halfwidths_) == {"walk", "run"}
    assert 0 < small.interval_halfwidths_["walk"]["direction_deg"] < 10
    assert small.calibration_ is None


def test_uncalibrated_result_has_quality_and_intervals_but_no_probability(small):
    res = small.analyse(walker_pattern("walk", azimuth=12.0, random_state=9))
    assert res.probability is None and res.probabilities is None
    assert res.fit_residual >= 0 and res.correspondence_cost >= 0 and res.fit_quality == pytest.approx(max(
        res.fit_residual / small.span_thresholds_["fit_residual"], res.correspondence_cost / small.span_thresholds_["correspondence_cost"]))
    lo, hi = res.direction_deg_interval
    assert lo < res.direction_deg < hi
    assert res.elevation_deg_interval is None and res.march_degree_interval is None  # no estimate, no interval
    assert res.warnings == ()


def test_calibrate_then_save_and_load(small, tmp_path):
    import copy

    m = copy.deepcopy(small).calibrate(_held_out())
    cal = m.calibration_
    assert len(cal["platt"]) == 1 + len(cf.FEATURES) and cal["features"] == list(cf.FEATURES)
    assert set(cal["interval_scale"]) == {"direction_deg", "azimuth_deg"} or set(cal["interval_scale"]) == {"direction_deg"}
    res = m.analyse(walker_pattern("run", azimuth=-10.0, random_state=7))
    assert 0.5 < res.probability < 1.0  # Laplace's pseudo-counts: never exactly 1
    assert sum(res.probabilities.values()) == pytest.approx(1.0) and res.probabilities["run"] == res.probability
    d = res.to_dict()
    assert json.loads(json.dumps(d)) == d
    back = mm.load_model(m.save(tmp_path / "m"))
    assert back.calibration_ == json.loads(json.dumps(cal)) and back.span_thresholds_ == m.span_thresholds_
    assert back.interval_halfwidths_ == m.interval_halfwidths_
    again = back.analyse(walker_pattern("run", azimuth=-10.0, random_state=7))
    assert again.probability == pytest.approx(res.probability, abs=1e-9)
    assert again.direction_deg_interval == pytest.approx(res.direction_deg_interval, abs=1e-6)


def test_platt_learns_that_low_margins_are_wrong():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 4, 400)
    correct = rng.uniform(size=400) < 1 / (1 + np.exp(-(2 * x - 3)))
    X = np.column_stack([x, np.zeros((400, 3))])
    th = cf.fit_platt(X, correct)
    assert th[1] > 1.0 and th[0] < -1.0 and np.allclose(th[2:], 0.0, atol=1e-6)
    D = np.array([[0.9, 0.1, 0.0], [0.2, 0.7, 0.1]])
    P = cf.class_probabilities(D, X[:2], th)
    np.testing.assert_allclose(P.sum(1), 1.0)
    assert np.all(P[[0, 1], [0, 1]] >= P.max(1) - 1e-12) and np.all(P[[0, 1], [0, 1]] >= 1 / 3 - 1e-12)  # the top stays the top


@pytest.mark.parametrize("seed", [0, 1])
def test_platt_keeps_each_coefficient_to_its_sign(seed):
    """A calibration set in which cadence disagreement goes with right answers (noise) cannot make disagreement raise confidence."""
    rng = np.random.default_rng(seed)
    n = 300
    margin = rng.uniform(0, 4, n)
    dis = rng.uniform(0, 1, n)
    correct = rng.uniform(size=n) < 1 / (1 + np.exp(-(2 * margin - 3 + 3 * dis)))
    X = np.column_stack([margin, np.zeros(n), dis, np.zeros(n)])
    free = cf.fit_platt(X, correct, signs=None)
    bound = cf.fit_platt(X, correct)
    assert free[3] > 1.0  # the unconstrained fit learns the spurious sign
    assert bound[3] == pytest.approx(0.0, abs=1e-8) and bound[1] > 1.0
    with pytest.raises(InputError, match="signs: expected 4 entries"):
        cf.fit_platt(X, correct, signs=(1, -1))


def test_interval_scale_reaches_the_nominal_coverage():
    rng = np.random.default_rng(1)
    err = rng.normal(0.0, 3.0, 2000)
    s, g = cf.fit_interval_scale(err, np.full(2000, 1.0), np.full(2000, 0.5))
    assert np.mean(np.abs(err) <= s) == pytest.approx(cf.INTERVAL_LEVEL, abs=0.01) and g == 0.0
    assert cf.interval_halfwidth(2.0, 3.0, 1.5, 1.0) == pytest.approx(9.0)
    assert cf.interval_halfwidth(2.0, 0.5, 1.5, 1.0) == pytest.approx(3.0)  # never narrowed inside the span


def test_expected_calibration_error():
    assert cf.expected_calibration_error([0.9] * 10, [1] * 9 + [0]) == pytest.approx(0.0)
    assert cf.expected_calibration_error([1.0] * 4, [1, 0, 1, 0]) == pytest.approx(0.5)


def test_capped_cadence_prior_never_overturns_a_clear_shape_decision():
    cad = {"run": (np.log(0.71), 0.08), "walk": (np.log(1.1), 0.08)}
    D = np.array([[0.05, 0.95], [0.5, 0.5]])  # walk clearly by shape; a tie
    per = mm.check_periods([0.7, 0.7], 2)
    free = mm.combine_cadence(D, per, cad, ["run", "walk"], 3.0)
    capped = mm.combine_cadence(D, per, cad, ["run", "walk"], 3.0, cap=2.0)
    assert free[0].argmax() == 0  # uncapped, a run's period overturns the clear walk
    assert capped[0].argmax() == 1 and capped[0, 0] == pytest.approx(0.05 / (0.05 + 0.95 * np.exp(-2.0)))
    assert capped[1].argmax() == 0  # an ambiguous shape still follows the cadence


def test_a_label_held_against_its_period_beyond_the_cap_is_doubted(small):
    """A clear walk shape at a run's period keeps its label (the cap), with the cadence warning and a probability of
    CADENCE_DOUBT_PROBABILITY; at a walk's period neither. ``cadence_against`` is the uncapped preference beyond the cap."""
    import copy

    from vision_motion.model import _calibrate

    m = copy.deepcopy(small).calibrate(_held_out())
    p = walker_pattern("walk", azimuth=12.0, random_state=9)
    mu = {k: v[0] for k, v in m.cadence_.items()}
    sd = {k: v[1] for k, v in m.cadence_.items()}
    w = m.cadence_weight

    def ll(k, T):
        return w * (-((np.log(T) - mu[k]) ** 2) / (2 * sd[k] ** 2) - np.log(sd[k]))

    fast = float(np.exp(mu["run"]))
    beyond = ll("run", fast) - ll("walk", fast) - m.cadence_cap
    assert beyond > 0  # the run's period argues against a walk by more than the cap
    own, doubted = m.analyse(p.replace(period_s=float(np.exp(mu["walk"])))), m.analyse(p.replace(period_s=fast))
    assert own.label == doubted.label == "walk"
    assert own.probability > _calibrate.CADENCE_DOUBT_PROBABILITY and not any("gait period" in x for x in own.warnings)
    assert doubted.probability == pytest.approx(_calibrate.CADENCE_DOUBT_PROBABILITY)
    assert sum(doubted.probabilities.values()) == pytest.approx(1.0)
    assert any("suits a run better than a walk" in x and "confidence lowered" in x for x in doubted.warnings)
    D = np.array([[0.02, 0.98], [0.6, 0.4]])
    cad_ll = np.array([[ll(k, fast) for k in m.classes_]] * 2)
    got = _calibrate.cadence_against(D, cad_ll, m.cadence_cap)
    iw = m.classes_.index("walk")
    ref0 = max(cad_ll[0].max() - cad_ll[0, int(D[0].argmax())] - m.cadence_cap, 0.0)
    assert int(D[0].argmax()) == iw and got[0] == pytest.approx(ref0) and got[0] == pytest.approx(beyond) and got[1] == 0.0
    assert np.array_equal(_calibrate.cadence_against(D, None, 3.0), [0.0, 0.0]) and np.array_equal(_calibrate.cadence_against(D, cad_ll, None), [0.0, 0.0])
    q = mm.cap_probability(np.array([0.1, 0.2, 0.7]), 2, 0.5)  # the doubt's cap: the others in proportion
    np.testing.assert_allclose(q, [0.5 / 3, 1.0 / 3, 0.5])
    r = np.array([0.3, 0.3, 0.4])
    np.testing.assert_array_equal(mm.cap_probability(r, 2, 0.5), r)


def test_symmetry_doubt_turns_into_a_warning_and_caps_a_symmetric_label(small):
    import copy

    from vision_motion.model import _calibrate

    p = walker_pattern("walk", azimuth=12.0, random_state=9)
    rec = {"rebuilt": ["left_knee"], "checked": False, "asymmetry": None, "asymmetric": False, "pairs": 0, "time_warped": False}
    res = small.analyse(p.replace(meta={**p.meta, _calibrate.SYMMETRY_KEY: rec}))
    assert len(res.warnings) == 1 and "left_knee" in res.warnings[0] and "symmetric" in res.warnings[0]
    sym = ("walk", "run")
    assert _calibrate.symmetry_doubt({**rec, "checked": True}, "walk", sym) == (None, False)
    why, lower = _calibrate.symmetry_doubt({**rec, "checked": True, "asymmetric": True, "asymmetry": 0.8}, "walk", sym)
    assert "asymmetrically" in why and lower
    assert _calibrate.symmetry_doubt({**rec, "time_warped": True}, "walk", sym) == (None, False)
    # not rebuilt, but the partners are asymmetric: a symmetric label is doubted, a limp is not
    plain = {**rec, "rebuilt": [], "checked": True, "asymmetric": True, "asymmetry": 0.8}
    assert _calibrate.symmetry_doubt(plain, "walk", sym)[1] and _calibrate.symmetry_doubt(plain, "limp", sym) == (None, False)
    m = copy.deepcopy(small).calibrate(_held_out())
    free = m.analyse(p)
    doubted = m.analyse(p.replace(meta={**p.meta, _calibrate.SYMMETRY_KEY: plain}))
    assert free.probability > 0.5 and doubted.probability == pytest.approx(_calibrate.SYMMETRY_DOUBT_PROBABILITY)
    assert sum(doubted.probabilities.values()) == pytest.approx(1.0) and doubted.label == free.label and doubted.warnings


MARCH_CLASSES = ["limp", "march", "run", "walk"]


def test_march_adjust_turns_a_march_below_its_trained_degrees_into_a_walk():
    from scipy.stats import norm

    P = np.array([0.01, 0.9, 0.02, 0.07])
    lab, Q, why = cf.march_adjust("march", P, MARCH_CLASSES, 0.06, [0.015, 0.105], 0.25)
    s = norm.cdf((0.06 - 0.25) / (0.045 / norm.ppf(0.95)))  # the interval as a Gaussian's central 90 %
    assert lab == "walk" and "0.25, the lowest degree the march class was trained on" in why and "label changed to walk" in why
    assert Q[3] == pytest.approx(0.07 + 0.9 * (1 - s)) and Q[1] == pytest.approx(0.9 * s) and Q.sum() == pytest.approx(1.0)
    assert Q[[0, 2]].tolist() == [0.01, 0.02] and P[1] == 0.9  # the others untouched, the input not changed
    assert cf.march_span_share(0.25, [0.2, 0.3], 0.25) == pytest.approx(0.5)
    assert cf.march_adjust("march", None, MARCH_CLASSES, 0.06, [0.015, 0.105], 0.25)[:2] == ("walk", None)


def test_march_adjust_only_warns_when_the_interval_reaches_the_trained_degrees_and_leaves_the_rest_alone():
    P = np.array([0.01, 0.9, 0.02, 0.07])
    lab, Q, why = cf.march_adjust("march", P, MARCH_CLASSES, 0.22, [0.175, 0.265], 0.25)
    assert lab == "march" and Q is P and "0.22 below 0.25" in why and "reaches 0.27" in why
    for args in (("march", 0.3, [0.25, 0.35], 0.25), ("march", 0.06, [0.015, 0.105], None), ("march", 0.06, None, 0.25),
                 ("march", None, None, 0.25), ("walk", 0.06, [0.015, 0.105], 0.25), ("run", 0.06, [0.015, 0.105], 0.25)):
        lab, Q, why = cf.march_adjust(args[0], P, MARCH_CLASSES, *args[1:])
        assert (lab, why) == (args[0], None) and Q is P
    assert cf.march_adjust("march", P[:3], ["limp", "march", "run"], 0.06, [0.015, 0.105], 0.25)[0] == "march"  # no walk class


@pytest.fixture(scope="module")
def walk_march():
    """Walk and march (degrees 0.5, 1) prototypes at three views; march examples at degrees 0.25..1, population members (own groups)."""
    pats, proto, groups = [], [], []
    for d in (-20.0, 0.0, 20.0):
        pats.append(walker_pattern("walk", azimuth=d).replace(params={"direction_deg": d}))
        pats += [walker_pattern("march", azimuth=d, march_degree=m).replace(params={"direction_deg": d, "march_degree": m}) for m in (0.5, 1.0)]
        proto += [True] * 3
        groups += ["canonical"] * 3
        for m in (0.25, 0.75):
            pats.append(walker_pattern("march", azimuth=d, march_degree=m).replace(params={"direction_deg": d, "march_degree": m}))
            proto.append(False)
            groups.append("canonical")
    for k, (d, m) in enumerate(((-15.0, 0.3), (-5.0, 0.6), (5.0, 0.9), (15.0, 0.45))):
        pats.append(walker_pattern("march", azimuth=d, march_degree=m, random_state=60 + k).replace(params={"direction_deg": d, "march_degree": m}))
        pats.append(walker_pattern("walk", azimuth=d, random_state=60 + k).replace(params={"direction_deg": d}))
        proto += [False, False]
        groups += [f"seed{60 + k}"] * 2
    return mm.MorphableModel().fit(pats, prototypes=np.array(proto), groups=groups)


def test_a_march_whose_interval_lies_below_the_trained_degrees_reads_as_walk(walk_march):
    import copy

    assert walk_march.trained_ranges_ == cf.trained_ranges(walk_march.networks_)
    assert walk_march.trained_ranges_["march"]["march_degree"] == [0.25, 1.0]  # the march training patterns' degrees
    assert "march_degree" not in walk_march.trained_ranges_["walk"] and walk_march.trained_ranges_["walk"]["direction_deg"] == [-20.0, 20.0]
    pats = [walker_pattern("march", azimuth=10.0, march_degree=0.7, random_state=5), walker_pattern("walk", azimuth=10.0, random_state=5)]
    march, walk = walk_march.analyse_batch(pats)
    assert (march.label, walk.label) == ("march", "walk")
    assert not any("march class" in w for w in march.warnings + walk.warnings)
    lo, hi = march.march_degree_interval
    assert 0.25 < lo < march.march_degree < hi
    # the same model trained (as declared) on marches of degree above this one's whole interval: the march is a walk
    m = copy.deepcopy(walk_march)
    m.trained_ranges_ = {**m.trained_ranges_, "march": {**m.trained_ranges_["march"], "march_degree": [hi + 0.05, 1.0]}}
    moved, walk2 = m.analyse_batch(pats)
    assert moved.label == "walk" and moved.warnings[:-1] == march.warnings and "label changed to walk" in moved.warnings[-1]
    assert moved.scores == march.scores and moved.march_degree == march.march_degree  # the estimates stay the march networks'
    assert moved.march_degree_interval == march.march_degree_interval and moved.direction_deg_interval == march.direction_deg_interval
    assert walk2 == walk
    # only the estimate below: a warning, the label kept
    m.trained_ranges_ = {**m.trained_ranges_, "march": {"march_degree": [0.5 * (march.march_degree + hi), 1.0]}}
    kept = m.analyse_batch(pats[:1])[0]
    assert kept.label == "march" and kept.warnings[:-1] == march.warnings and "a slight march, or a walk" in kept.warnings[-1]
