from functools import partial

import numpy as np
import pytest
from sklearn.utils.estimator_checks import estimator_checks_generator, parametrize_with_checks

from vision_motion.estimators import PATTERN_FEATURES, MorphableClassifier, MorphableRegressor
from vision_motion.walker import walker_pattern

ESTIMATORS = [MorphableClassifier(), MorphableRegressor()]
# Every applicable check passes; the only skip is sklearn's own array-API check
# (it needs SCIPY_ARRAY_API, and the estimators compute with numpy only).
# The classifier solves one MSRM programme per sample (about 1 ms), so its full
# set of checks takes ~12 s: the fast run keeps a representative subset of it
# (API contract, input validation, fit/predict) and all regressor checks; the
# full parametrize_with_checks run is marked slow.
FAST_CLASSIFIER_CHECKS = {
    "check_no_attributes_set_in_init", "check_estimators_unfitted", "check_n_features_in_after_fitting",
    "check_fit2d_1sample", "check_classifiers_one_label", "check_estimators_nan_inf", "check_fit_check_is_fitted",
    "check_get_params_invariance", "check_set_params", "check_estimators_empty_data", "check_classifiers_regression_target",
    "check_dont_overwrite_parameters", "check_estimators_overwrite_params", "check_fit2d_1feature",
}


def _name(check):
    return (check.func if isinstance(check, partial) else check).__name__


def _fast_params():
    for est in ESTIMATORS:
        for estimator, check in estimator_checks_generator(est, legacy=True, mark=None):
            if isinstance(est, MorphableRegressor) or _name(check) in FAST_CLASSIFIER_CHECKS:
                yield pytest.param(estimator, check, id=f"{type(est).__name__}-{_name(check)}")


@pytest.mark.parametrize("estimator,check", list(_fast_params()))
def test_sklearn_checks_fast_subset(estimator, check):
    check(estimator)


@pytest.mark.slow
@parametrize_with_checks(ESTIMATORS)
def test_parametrize_with_checks(estimator, check):
    check(estimator)


def _patterns(seed0, views, styles=("walk", "run", "limp")):
    X, y, a = [], [], []
    for i, (s, az) in enumerate((s, az) for s in styles for az in views):
        X.append(walker_pattern(s, azimuth=az, random_state=seed0 + i).points.reshape(-1))
        y.append(s)
        a.append(az)
    return np.array(X), np.array(y), np.array(a)


def test_classifier_on_patterns():
    X, y, _ = _patterns(100, (-25, -10, 0, 10, 25))
    Xt, yt, _ = _patterns(500, (-18, 5, 20))
    clf = MorphableClassifier(max_prototypes=5).fit(X, y)
    assert clf.mode_ == "pattern" and X.shape[1] == PATTERN_FEATURES
    proba = clf.predict_proba(Xt)
    np.testing.assert_allclose(proba.sum(1), 1.0)
    assert (clf.predict(Xt) == yt).all()
    assert list(clf.classes_) == ["limp", "run", "walk"]


def test_regressor_on_patterns():
    views = np.linspace(-25, 25, 11)
    X, _, a = _patterns(0, views, styles=("walk",))
    Xt, _, at = _patterns(50, (-21.0, -7.5, 3.0, 17.0), styles=("walk",))
    reg = MorphableRegressor(max_prototypes=5).fit(X, a)
    err = reg.predict(Xt) - at
    assert np.sqrt(np.mean(err**2)) < 1.5
    assert len(reg.prototype_index_) == 5


def test_bad_input_mode():
    X = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"input: expected one of \('auto', 'pattern', 'features'\)"):
        MorphableClassifier(input="video").fit(X, [0, 1, 0, 1])
    with pytest.raises(ValueError, match=f"X: expected {PATTERN_FEATURES} columns"):
        MorphableRegressor(input="pattern").fit(X, [0.0, 1.0, 2.0, 3.0])
