"""The limp detector inside the model: scikit-learn fit, numpy prediction, bands, the walk/limp decision on results, persistence."""
import json
import subprocess
import sys

import numpy as np
import pytest

from vision_motion import model as mm
from vision_motion import symmetry
from vision_motion.errors import InputError
from vision_motion.walker import walker_pattern


def _rows(n=120, seed=0, nan_share=0.1):
    """Positive features (asymmetries) whose logs separate the classes, some unmeasured (NaN)."""
    rng = np.random.default_rng(seed)
    y = rng.random(n) < 0.35
    k = len(symmetry.DEFAULT_FEATURES)
    X = np.exp(rng.normal(size=(n, k)) + np.outer(y, np.linspace(1.5, -0.5, k)))
    X[rng.random((n, k)) < nan_share] = np.nan
    return X, y


@pytest.mark.parametrize("ridge", [0.1, 1.0, 10.0])
def test_numpy_prediction_matches_sklearn_predict_proba(ridge):
    from sklearn.impute import SimpleImputer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    X, y = _rows()
    det = symmetry.LimpDetector(ridge=ridge).fit(X, y)
    ref = make_pipeline(SimpleImputer(strategy="mean"), StandardScaler(),
                        LogisticRegression(C=1.0 / ridge, class_weight="balanced", solver="newton-cholesky", tol=1e-10, max_iter=1000))
    ref.fit(det.matrix(X), y)  # the same estimator fitted independently: what is tested is the numpy prediction
    Xt, _ = _rows(60, seed=1, nan_share=0.2)
    np.testing.assert_allclose(det.predict_proba(Xt), ref.predict_proba(det.matrix(Xt))[:, 1], rtol=0, atol=1e-10)
    # the stored JSON gives the same prediction, without scikit-learn
    again = symmetry.LimpDetector.from_dict(json.loads(json.dumps(det.to_dict())))
    np.testing.assert_array_equal(again.predict_proba(Xt), det.predict_proba(Xt))


def test_fit_is_the_balanced_penalised_optimum():
    """The gradient of sum_i w_i logloss_i + ridge / 2 |coef|^2 (w balanced, intercept free) vanishes at the fit."""
    X, y = _rows(seed=3)
    det = symmetry.LimpDetector(ridge=2.0).fit(X, y)
    Z = np.where(np.isfinite(det.matrix(X)), det.matrix(X), det.mean_)
    Z = (Z - det.mean_) / det.scale_
    p = 1 / (1 + np.exp(-(Z @ det.coef_ + det.intercept_)))
    w = np.where(y, len(y) / (2 * y.sum()), len(y) / (2 * (~y).sum()))
    g = Z.T @ (w * (p - y)) + 2.0 * det.coef_
    assert np.abs(g).max() < 1e-6 and abs(np.sum(w * (p - y))) < 1e-6
    assert np.abs(det.coef_).max() > 0.1  # the features do carry the classes


def test_classify_path_does_not_import_sklearn(tmp_path):
    code = ("import sys, json\nfrom vision_motion.symmetry import LimpDetector\n"
            f"d = LimpDetector.from_dict(json.load(open({str(tmp_path / 'd.json')!r})))\n"
            "d.predict_proba([{n: 0.1 for n in d.features}])\nassert 'sklearn' not in sys.modules, 'sklearn imported'\n")
    X, y = _rows()
    (tmp_path / "d.json").write_text(json.dumps(symmetry.LimpDetector().fit(X, y).to_dict()))
    subprocess.run([sys.executable, "-c", code], check=True)


def test_bands_are_the_normal_quantiles_of_the_real_walks_and_limps():
    from scipy.stats import norm

    rng = np.random.default_rng(0)
    zw, zl = rng.normal(-3.0, 1.5, 400), rng.normal(4.0, 0.5, 300)
    p = 1 / (1 + np.exp(-np.r_[zw, zl, np.full(50, -20.0)]))  # + synthetic walks, ignored
    y = np.r_[np.zeros(400, bool), np.ones(300, bool), np.zeros(50, bool)]
    real = np.r_[np.ones(700, bool), np.zeros(50, bool)]
    b = symmetry.choose_limp_bands(p, y, real)
    sig = lambda z: 1 / (1 + np.exp(-z))  # noqa: E731
    assert b["change"] == pytest.approx(max(0.5, sig(zw.mean() + norm.ppf(0.99) * zw.std(ddof=1))), rel=1e-9)
    assert b["doubt"] == pytest.approx(sig(zw.mean() + norm.ppf(0.9) * zw.std(ddof=1)), rel=1e-9)
    assert b["symmetric"] == 0.5  # the limps' 1 % quantile is far above 0.5
    assert 0.5 < b["change"] < 0.9 and b["doubt"] < b["change"]
    with pytest.raises(InputError, match="at least 2 real walks"):
        symmetry.choose_limp_bands(p, y, np.zeros(len(p), bool))


@pytest.mark.parametrize("cap,favour", [(0.3, 1), (0.3, None), (0.05, 2), (0.6, 3)])
def test_cap_probability_keeps_a_distribution_under_the_cap(cap, favour):
    P = np.array([0.85, 0.1, 0.05, 0.0])
    Q = mm.cap_probability(P, 0, cap, favour=favour)
    c = max(cap, 0.25)
    assert Q.sum() == pytest.approx(1.0) and (Q >= 0).all() and (Q <= c + 1e-12).all()
    assert Q[0] == pytest.approx(c)
    if favour is not None and cap == 0.3:
        assert Q[favour] == pytest.approx(0.3)  # the favoured class is filled first
    np.testing.assert_array_equal(mm.cap_probability(P, 0, 0.9), P)  # nothing above the cap: unchanged


CLASSES = ["limp", "march", "run", "walk"]
BANDS = {"change": 0.8, "doubt": 0.35, "symmetric": 0.2}


def test_limp_adjust_changes_doubts_and_leaves_alone():
    P = np.array([0.02, 0.01, 0.02, 0.95])
    lab, Q, why = mm.limp_adjust("walk", P, CLASSES, 0.9, BANDS)
    assert lab == "limp" and "label changed to limp" in why and "0.90" in why
    assert Q[0] == pytest.approx(0.97 * 0.9) and Q[3] == pytest.approx(0.97 * 0.1) and Q.sum() == pytest.approx(1.0)
    lab, Q, why = mm.limp_adjust("walk", P, CLASSES, 0.6, BANDS)
    assert lab == "walk" and Q[3] == pytest.approx(0.4) and Q.sum() == pytest.approx(1.0) and "limp probability 0.60" in why
    assert Q[0] == pytest.approx(0.4)  # the excess goes to limp first
    lab, Q, why = mm.limp_adjust("limp", P[[3, 1, 2, 0]], CLASSES, 0.05, BANDS)
    assert lab == "limp" and Q[0] == pytest.approx(0.25) and "symmetric gait" in why  # never below 1 / K
    for args in (("walk", 0.2), ("limp", 0.5), ("run", 0.99), ("unknown", 0.99)):
        lab, Q, why = mm.limp_adjust(args[0], P, CLASSES, args[1], BANDS)
        assert lab == args[0] and Q is P and why is None
    assert mm.limp_adjust("walk", None, CLASSES, 0.9, BANDS)[:2] == ("limp", None)
    assert mm.limp_adjust("walk", P, ["run", "walk"], 0.99, BANDS)[0] == "walk"  # no limp class: left alone


def _detector(p_limp, bands=BANDS):
    """A detector that says ``p_limp`` for every pattern (zero coefficients)."""
    k = len(symmetry.DEFAULT_FEATURES)
    z = float(np.log(p_limp / (1 - p_limp)))
    return symmetry.LimpDetector.from_dict({"features": list(symmetry.DEFAULT_FEATURES), "ridge": 1.0, "threshold": 0.5, "mean": [0.0] * k,
                                            "scale": [1.0] * k, "coef": [0.0] * k, "intercept": z, "bands": bands})


@pytest.fixture(scope="module")
def wl():
    pats, proto = [], []
    for s in ("walk", "limp"):
        for d in (-30.0, 0.0, 30.0):
            pats.append(walker_pattern(s, azimuth=d).replace(params={"direction_deg": d}))
            proto.append(True)
        for d in (-20.0, 10.0):
            pats.append(walker_pattern(s, azimuth=d, elevation=5.0).replace(params={"direction_deg": d}))
            proto.append(False)
    model = mm.MorphableModel().fit(pats, prototypes=np.array(proto))
    cal = [walker_pattern(s, azimuth=d, random_state=k).replace(params={"direction_deg": d}) for s in ("walk", "limp")
           for k, d in enumerate((-25.0, -5.0, 15.0, 25.0))]
    return model.calibrate(cal)


def test_model_without_detector_is_unchanged(wl):
    p = walker_pattern("walk", azimuth=12.0, random_state=5)
    res = wl.analyse(p)
    assert res.label == "walk" and res.limp_probability is None and res.asymmetry is None
    assert list(res.to_dict())[-2:] == ["limp_probability", "asymmetry"]


def test_a_detector_changes_a_walk_into_a_limp_and_lowers_its_probability(wl):
    import copy

    p = walker_pattern("walk", azimuth=12.0, random_state=5)
    base = wl.analyse(p)
    m = copy.copy(wl)
    m.limp_detector_ = _detector(0.9)
    res = m.analyse(p)
    assert res.label == "limp" and res.limp_probability == pytest.approx(0.9)
    assert res.probability == pytest.approx(res.probabilities["limp"]) and sum(res.probabilities.values()) == pytest.approx(1.0)
    assert res.probabilities["limp"] == pytest.approx(0.9)  # two classes: walk + limp = 1
    assert any("label changed to limp" in w for w in res.warnings)
    assert set(res.asymmetry) == set(symmetry.FEATURE_NAMES) and res.asymmetry["shape_legs"] < 1e-3  # a symmetric walker
    assert res.scores == base.scores and res.direction_deg == base.direction_deg
    assert m.classify(p)["limp_probability"] == res.limp_probability and json.loads(json.dumps(res.to_dict())) == res.to_dict()
    m.limp_detector_ = _detector(0.6)
    res = m.analyse(p)
    assert res.label == "walk" and res.probability == pytest.approx(min(base.probability, 0.5))  # 1 - p, never below 1 / K
    assert any("asymmetric gait: limp probability 0.60" in w for w in res.warnings)
    m.limp_detector_ = _detector(0.1)
    assert m.analyse(p).probability == pytest.approx(base.probability) and m.analyse(p).warnings == base.warnings
    lim = m.analyse(walker_pattern("limp", azimuth=12.0, random_state=5))
    assert lim.label == "limp" and lim.probability == pytest.approx(0.5) and any("symmetric gait" in w for w in lim.warnings)


def test_a_detector_without_bands_only_reports(wl):
    import copy

    m = copy.copy(wl)
    m.limp_detector_ = _detector(0.95, bands=None)
    p = walker_pattern("walk", azimuth=-12.0, random_state=6)
    res = m.analyse(p)
    assert res.label == "walk" and res.limp_probability == pytest.approx(0.95) and res.probability == wl.analyse(p).probability


def test_detector_saved_and_loaded_with_the_model(wl, tmp_path):
    import copy

    m = copy.copy(wl)
    m.limp_detector_ = _detector(0.9)
    m.save(tmp_path / "m")
    back = mm.load_model(tmp_path / "m")
    assert back.limp_detector_.to_dict() == m.limp_detector_.to_dict()
    p = walker_pattern("walk", azimuth=3.0, random_state=2)
    assert back.analyse(p).to_dict() == m.analyse(p).to_dict()
    doc = json.loads((tmp_path / "m" / "model.json").read_text())
    del doc["limp_detector"]  # a model file from before the detector
    (tmp_path / "m" / "model.json").write_text(json.dumps(doc))
    old = mm.load_model(tmp_path / "m")
    assert old.limp_detector_ is None and old.analyse(p).to_dict() == wl.analyse(p).to_dict()
    doc["limp_detector"] = {**m.limp_detector_.to_dict(), "coef": [0.0]}
    (tmp_path / "m" / "model.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="consistent model folder"):
        mm.load_model(tmp_path / "m")


def test_default_detector_is_fitted_on_shippable_patterns_with_bands():
    pats = [walker_pattern(s, azimuth=d, random_state=k).replace(meta={"subject": f"population-{k}"}) for s in ("walk", "limp")
            for k, d in enumerate((-20.0, 0.0, 20.0, 30.0))]
    rng = np.random.default_rng(0)
    real = []
    for k in range(6):  # "real" walks: walker walks with a little left/right noise, their own subjects
        pt = walker_pattern("walk", azimuth=10.0 * k - 25, random_state=100 + k).points
        real.append(walker_pattern("walk").replace(points=pt + rng.normal(0, 0.01, pt.shape), meta={"subject": f"real{k}"}))
    det = symmetry.default_limp_detector([*pats, *real])
    assert set(det.bands_) == set(symmetry.LIMP_BANDS) and 0.5 <= det.bands_["change"] < 1 and det.bands_["doubt"] <= det.bands_["change"]
    assert det.predict_proba([symmetry.limp_features(walker_pattern("limp", azimuth=5.0))])[0] > 0.9
    assert det.predict_proba([symmetry.limp_features(walker_pattern("walk", azimuth=5.0))])[0] < 0.1
