import numpy as np
import pytest

from vision_motion import recognition as rec
from vision_motion.errors import InputError


def brute_force_D(c, Cr, labels, sigma, classes):
    k = [np.exp(-np.sum((c - Cr[r]) ** 2) / (2 * sigma**2)) for r in range(len(Cr))]
    return np.array([sum(k[r] for r in range(len(Cr)) if labels[r] == cls) / sum(k) for cls in classes])


@pytest.mark.parametrize("sigma", [0.05, 0.3, 2.0])
def test_discrimination_matches_eq10(rng, sigma):
    P = 9
    labels = ["walk", "run", "limp"] * 3
    Cr = rng.dirichlet(np.ones(P) * 0.3, size=P)
    C = rng.dirichlet(np.ones(P), size=5)
    D, classes = rec.discrimination(C, Cr, labels, sigma)
    assert classes == ["limp", "run", "walk"]
    for i in range(5):
        np.testing.assert_allclose(D[i], brute_force_D(C[i], Cr, labels, sigma, classes), rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(D.sum(1), 1.0)
    assert ((D >= 0) & (D <= 1)).all()


def test_prototypes_classify_as_themselves(rng):
    P = 12
    labels = ["walk", "run", "limp", "march"] * 3
    Cr = np.eye(P) * 0.8 + rng.uniform(0, 0.2 / P, (P, P))
    D, classes = rec.discrimination(Cr, Cr, labels, 0.2)
    got = rec.decide(D, classes)
    assert got == labels
    assert (D.max(1) > 0.5).all()


def test_discrimination_is_stable_for_tiny_sigma(rng):
    Cr = np.eye(3)
    D, _ = rec.discrimination(np.array([0.1, 0.8, 0.1]), Cr, ["a", "b", "c"], 1e-4)
    np.testing.assert_allclose(D, [0.0, 1.0, 0.0])


def test_decide_threshold_and_unknown():
    classes = ["run", "walk"]
    assert rec.decide(np.array([0.2, 0.8]), classes) == "walk"
    assert rec.decide(np.array([[0.5, 0.5], [0.49, 0.51]]), classes) == ["unknown", "walk"]
    assert rec.decide(np.array([0.3, 0.7]), classes, threshold=0.75) == "unknown"
    with pytest.raises(InputError, match=r"threshold: expected a value in \[0.5, 1\)"):
        rec.decide(np.array([0.3, 0.7]), classes, threshold=0.3)


@pytest.mark.parametrize("bad,match", [
    (dict(weights=np.ones(4)), r"weights: expected an array of shape \(n, 3\)"),
    (dict(labels=["a", "b"]), r"proto_labels: expected 3 labels"),
    (dict(sigma=0.0), r"sigma: expected a value in \(0, inf\]"),
])
def test_discrimination_bad_input(bad, match):
    args = dict(weights=np.ones(3) / 3, Cr=np.eye(3), labels=["a", "b", "c"], sigma=0.2) | bad
    with pytest.raises(InputError, match=match):
        rec.discrimination(args["weights"], args["Cr"], args["labels"], args["sigma"])


def smooth(X):
    return np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2


@pytest.mark.parametrize("kernel,epsilon", [("thin_plate_spline", 1.0), ("gaussian", 1.5)])
def test_rbf_recovers_smooth_function(rng, kernel, epsilon):
    g = np.linspace(-1, 1, 9)
    X = np.array([(a, b) for a in g for b in g])
    net = rec.RBFNetwork(kernel=kernel, smoothing=1e-8, epsilon=epsilon).fit(X, smooth(X))
    Xt = rng.uniform(-0.9, 0.9, (200, 2))
    err = np.abs(net.predict(Xt) - smooth(Xt))
    assert err.max() < 0.02
    # and a constant fit would be far off, so the check has teeth
    assert np.abs(smooth(Xt) - smooth(X).mean()).max() > 0.5
    assert np.isclose(net.predict(Xt[0]), net.predict(Xt[:1])[0])


def test_rbf_on_affine_inputs_and_round_trip(rng):
    """Weights constrained to sum 1 live in an affine subspace; the tail must still be solvable."""
    C = rng.dirichlet(np.ones(4), size=40)
    y = C @ np.array([1.0, -2.0, 0.5, 3.0]) + 0.3 * C[:, 0] ** 2
    net = rec.RBFNetwork().fit(C, y)
    Ct = rng.dirichlet(np.ones(4), size=20)
    yt = Ct @ np.array([1.0, -2.0, 0.5, 3.0]) + 0.3 * Ct[:, 0] ** 2
    assert np.abs(net.predict(Ct) - yt).max() < 0.02
    again = rec.RBFNetwork.from_arrays(net.to_arrays())
    np.testing.assert_array_equal(again.predict(Ct), net.predict(Ct))


def test_rbf_clips_far_extrapolation():
    X = np.linspace(0, 1, 8)[:, None]
    y = 10 * X[:, 0] ** 2
    net = rec.RBFNetwork().fit(X, y)
    far = net.predict(np.array([[5.0], [-5.0]]))
    np.testing.assert_allclose(far, [12.5, -2.5])  # range [0, 10] widened by 25 %
    free = rec.RBFNetwork(extrapolate=float("inf")).fit(X, y)
    assert free.predict(np.array([[5.0]]))[0] > 12.5
    assert rec.RBFNetwork.from_arrays(free.to_arrays()).predict(np.array([[5.0]]))[0] == free.predict(np.array([[5.0]]))[0]


def test_rbf_errors():
    with pytest.raises(InputError, match="kernel: expected one of"):
        rec.RBFNetwork(kernel="sinc")
    with pytest.raises(InputError, match="RBFNetwork: expected a fitted network"):
        rec.RBFNetwork().predict(np.zeros((1, 2)))
    with pytest.raises(InputError, match="X: expected more than 3 training examples for a thin_plate_spline network"):
        rec.RBFNetwork().fit(np.eye(3), np.arange(3.0))


# the kernels and tail degrees a network can be fitted with (the tail degree of the scale-invariant kernels is at
# least their minimum; gaussian at -1 is the model's fallback, thin-plate at 1 its default)
SCIPY_CASES = [(k, d) for k in rec.RBF_KERNELS for d in (-1, 0, 1, 2)
               if (d >= 1 or k not in ("thin_plate_spline", "cubic", "linear", "quintic")) and not -1 < d < rec._MIN_DEGREE.get(k, -1)]


@pytest.mark.parametrize("kernel,degree", SCIPY_CASES)
@pytest.mark.parametrize("inputs", ["box", "simplex"])
def test_rbf_predictions_equal_scipys_interpolator(rng, kernel, degree, inputs):
    """The numpy network is scipy's RBFInterpolator on the same projected inputs (the reference), within 1e-10."""
    from scipy.interpolate import RBFInterpolator

    n, d = 40, 4
    X = rng.uniform(-1, 1, (n, d)) if inputs == "box" else rng.dirichlet(np.ones(d), size=n)
    y = np.sin(3 * X[:, 0]) + X[:, 1] * X[:, 2] + 0.1 * rng.normal(size=n)
    Xt = np.vstack([rng.uniform(-1.5, 1.5, (30, d)) if inputs == "box" else rng.dirichlet(np.ones(d), size=30), X[:5]])
    for epsilon, smoothing in [(1.0, 1e-3), (2.5, 0.0), (0.4, 0.1)]:
        net = rec.RBFNetwork(kernel=kernel, degree=degree, epsilon=epsilon, smoothing=smoothing, extrapolate=float("inf")).fit(X, y)
        assert net.degree_used_ == degree and net.basis_.shape == (d, d if inputs == "box" else d - 1)
        project = lambda A: (A - net.mean_) @ net.basis_  # noqa: E731
        ref = RBFInterpolator(project(X), y, kernel=kernel, degree=degree, epsilon=epsilon, smoothing=smoothing)(project(Xt))
        np.testing.assert_allclose(net.predict(Xt), ref, rtol=0, atol=1e-10 * (1 + np.abs(ref).max()))
        assert np.abs(ref - ref.mean()).max() > 0.1  # not a constant, so the comparison has teeth


def test_rbf_save_load_restores_without_refit_and_old_arrays_refit(rng, monkeypatch):
    C = rng.dirichlet(np.ones(5), size=30)
    y = C @ np.array([1.0, -2.0, 0.5, 3.0, 0.0]) + np.sin(4 * C[:, 0])
    Ct = rng.dirichlet(np.ones(5), size=25)
    for net in (rec.RBFNetwork(smoothing=1e-3).fit(C, y), rec.RBFNetwork(kernel="gaussian", degree=-1, epsilon=2.0).fit(C, y)):
        data = net.to_arrays()
        assert set(rec.FITTED_ARRAYS) <= set(data) and data["degree_used"] == net.degree
        old = {k: v for k, v in data.items() if k not in (*rec.FITTED_ARRAYS, "degree_used")}  # a network saved before them
        refit = rec.RBFNetwork.from_arrays(old)
        np.testing.assert_array_equal(refit.predict(Ct), net.predict(Ct))
        with monkeypatch.context() as m:
            m.setattr(rec.RBFNetwork, "fit", lambda *a: pytest.fail("refitted a network saved with its coefficients"))
            again = rec.RBFNetwork.from_arrays({k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in data.items()})
        np.testing.assert_array_equal(again.predict(Ct), net.predict(Ct))
        np.testing.assert_array_equal(again.predict(Ct[0]), net.predict(Ct[0]))


@pytest.mark.parametrize("part,change,match", [
    ("coefficients", lambda a: a[:-1], r"coefficients: expected an array of shape \(33,\)"),
    ("basis", lambda a: a[:, :2], r"shift: expected an array of shape \(2,\)"),
    ("shift", lambda a: a[:-1], r"shift: expected an array of shape \(4,\)"),
    ("mean", lambda a: np.r_[a, 0.0], r"mean: expected an array of shape \(5,\)"),
    ("degree_used", lambda a: 3, r"degree_used: expected a value in \[-1, 1\], got 3"),
])
def test_rbf_from_arrays_refuses_inconsistent_coefficients(rng, part, change, match):
    C = rng.dirichlet(np.ones(5), size=28)
    data = rec.RBFNetwork().fit(C, C[:, 0] ** 2).to_arrays()
    with pytest.raises(InputError, match=match):
        rec.RBFNetwork.from_arrays({**data, part: change(data[part])})


def test_mix_estimates_follows_thresholded_scores():
    est = {"walk": 10.0, "run": 20.0}
    assert rec.mix_estimates(est, {"walk": 0.9, "run": 0.1}) == 10.0
    assert rec.mix_estimates(est, {"walk": 0.1, "run": 0.1, "march": 0.8}) is None
    assert np.isclose(rec.mix_estimates(est, {"walk": 0.3, "run": 0.1, "limp": 0.4}), 12.5)
    assert rec.mix_estimates({}, {"walk": 1.0}) is None
