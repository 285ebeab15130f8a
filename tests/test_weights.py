import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import minimize, nnls

from vision_motion import weights as wt
from vision_motion.containers import N_STEPS
from vision_motion.errors import InputError, SolverError
from vision_motion.markers import N_MARKERS


def random_fields(rng, n, scale=0.2):
    tau = rng.normal(scale=1.0, size=(n, N_STEPS))
    tau[:, [0, -1]] = 0.0
    xi = rng.normal(scale=scale, size=(n, N_STEPS, N_MARKERS, 2))
    return tau, xi


def design(tau, xi, lambda_a):
    """E_a written out with an explicit trapezoid over the closed cycle."""
    w = np.full(N_STEPS, 1.0 / (N_STEPS - 1))
    w[[0, -1]] /= 2
    cols = [np.concatenate([(xi[p] * np.sqrt(w)[:, None, None]).ravel(), np.sqrt(lambda_a * w) * tau[p]]) for p in range(len(tau))]
    return np.array(cols).T


@pytest.mark.parametrize("lambda_a", [0.0, 0.1, 3.0])
def test_features_give_error_functional(rng, lambda_a):
    tau, xi = random_fields(rng, 2)
    f = wt.field_features(tau, xi, lambda_a)
    w = wt.time_weights()
    direct = np.sum(w * (((xi[0] - xi[1]) ** 2).sum((1, 2)) + lambda_a * (tau[0] - tau[1]) ** 2))
    assert np.isclose(((f[0] - f[1]) ** 2).sum(), direct)
    assert np.isclose(w.sum(), 1.0)


@pytest.mark.parametrize("P,lambda_a", [(3, 0.1), (15, 0.5), (40, 0.05)])
def test_ls_matches_numpy_lstsq_batched(rng, P, lambda_a):
    pt, px = random_fields(rng, P)
    tau, xi = random_fields(rng, 7)
    C = wt.fit_weights_ls(tau, xi, pt, px, lambda_a)
    F = design(pt, px, lambda_a)
    for i in range(len(tau)):
        ref = np.linalg.lstsq(F, design(tau[i : i + 1], xi[i : i + 1], lambda_a)[:, 0], rcond=None)[0]
        np.testing.assert_allclose(C[i], ref, atol=1e-9)
    single = wt.fit_weights_ls(tau[0], xi[0], pt, px, lambda_a)
    assert single.shape == (P,)
    np.testing.assert_allclose(single, C[0], atol=1e-12)


def test_ls_recovers_exact_combination(rng):
    pt, px = random_fields(rng, 6)
    c = rng.normal(size=6)
    np.testing.assert_allclose(wt.fit_weights_ls(c @ pt, np.tensordot(c, px, 1), pt, px), c, atol=1e-10)


def test_ls_ridge_and_sum_to_one_match_lstsq(rng):
    P, lam, ridge = 5, 0.2, 0.3
    pt, px = random_fields(rng, P)
    tau, xi = random_fields(rng, 1)
    F, f = design(pt, px, lam), design(tau, xi, lam)[:, 0]
    aug = np.vstack([F, np.sqrt(ridge) * np.eye(P)])
    ref = np.linalg.lstsq(aug, np.concatenate([f, np.zeros(P)]), rcond=None)[0]
    np.testing.assert_allclose(wt.fit_weights_ls(tau[0], xi[0], pt, px, lam, ridge=ridge), ref, atol=1e-9)
    # sum(c) = 1 by elimination: c = e_0 + N z.
    N = null_space(np.ones((1, P)))
    c0 = np.eye(P)[0]
    z = np.linalg.lstsq(F @ N, f - F @ c0, rcond=None)[0]
    got = wt.fit_weights_ls(tau[0], xi[0], pt, px, lam, sum_to_one=True)
    np.testing.assert_allclose(got, c0 + N @ z, atol=1e-9)
    assert np.isclose(got.sum(), 1.0)


@pytest.mark.parametrize("bad,match", [
    (dict(tau=np.zeros((2, N_STEPS + 1))), r"tau: expected an array of shape \(n, 21\)"),
    (dict(xi=np.zeros((3, N_STEPS, N_MARKERS, 2))), r"xi: expected an array of shape \(2, 21, 12, 2\)"),
    (dict(pt=np.zeros((0, N_STEPS))), "proto_tau: expected at least one prototype"),
    (dict(lambda_a=-1.0), r"lambda_a: expected a value in \[0, inf\]"),
])
def test_ls_bad_input(rng, bad, match):
    pt, px = random_fields(rng, 4)
    tau, xi = random_fields(rng, 2)
    args = dict(tau=tau, xi=xi, pt=pt, px=px, lambda_a=0.1) | bad
    with pytest.raises(InputError, match=match):
        wt.fit_weights_ls(args["tau"], args["xi"], args["pt"], args["px"], args["lambda_a"])


def test_penalty_structure():
    labels = ["walk", "walk", "run", "run"]
    views = np.array([[0.0, 0.0], [25.0, 0.0], [0.0, 0.0], [25.0, 25.0]])
    W = wt.msrm_penalty(labels, views, capacity=0.1, incompat=2.0, same_view=0.25, view_scale_deg=25.0)
    assert np.allclose(W, W.T) and (W >= 0).all()
    assert W[0, 1] == 0.0 and W[2, 3] == 0.0  # same style: compatible
    assert np.isclose(W[0, 2], 2.0 * 0.25)  # different style, same view
    d2 = 25.0**2 + 25.0**2
    assert np.isclose(W[0, 3], 2.0 * (0.25 + 0.75 * (1 - np.exp(-d2 / (2 * 25.0**2)))))
    assert W[0, 3] > W[1, 2] > W[0, 2]  # grows with the view distance
    assert np.allclose(np.diag(W), 0.1)


@pytest.mark.parametrize("sum_to_one", [True, False])
def test_convexity_margin_and_convexify(rng, sum_to_one):
    P = 6
    A = rng.normal(size=(30, P))
    gram = A.T @ A * 0.01
    W = wt.msrm_penalty(["a", "a", "b", "b", "c", "c"], rng.uniform(-25, 25, (P, 2)), incompat=5.0)
    H = gram + W
    if sum_to_one:
        B = null_space(np.ones((1, P)))
        H = B.T @ H @ B
    expected = np.linalg.eigvalsh(H).min()
    assert np.isclose(wt.convexity_margin(gram, W, sum_to_one=sum_to_one), expected)
    assert expected < 0  # this penalty is indefinite
    W2 = wt.convexify(gram, W, sum_to_one=sum_to_one, margin=1e-3)
    assert np.isclose(wt.convexity_margin(gram, W2, sum_to_one=sum_to_one), 1e-3)
    assert np.allclose(W2 - W, (W2 - W)[0, 0] * np.eye(P))


def scipy_reference(F, f, W, nonneg, sum_to_one):
    P = F.shape[1]
    obj = lambda c: np.sum((F @ c - f) ** 2) + c @ W @ c  # noqa: E731
    jac = lambda c: 2 * F.T @ (F @ c - f) + (W + W.T) @ c  # noqa: E731
    cons = [{"type": "eq", "fun": lambda c: c.sum() - 1, "jac": lambda c: np.ones(P)}] if sum_to_one else []
    res = minimize(obj, np.full(P, 1.0 / P), jac=jac, bounds=[(0, None)] * P if nonneg else None, constraints=cons,
                   method="SLSQP", options={"ftol": 1e-14, "maxiter": 1000})
    assert res.success
    return res.x, obj(res.x)


@pytest.mark.parametrize("P,nonneg,sum_to_one", [(4, True, True), (7, True, True), (5, True, False), (5, False, True)])
def test_msrm_matches_slsqp(rng, P, nonneg, sum_to_one):
    lam = 0.1
    pt, px = random_fields(rng, P)
    labels = [str(i % 2) for i in range(P)]
    F = design(pt, px, lam)
    W = wt.convexify(F.T @ F, wt.msrm_penalty(labels, rng.uniform(-25, 25, (P, 1)), incompat=0.5), sum_to_one=sum_to_one, margin=1e-3)
    solver = wt.MSRMSolver(pt, px, W, lam, nonneg=nonneg, sum_to_one=sum_to_one)
    tau, xi = random_fields(rng, 3)
    C = solver.solve(tau, xi)
    for i in range(3):
        f = design(tau[i : i + 1], xi[i : i + 1], lam)[:, 0]
        ref, ref_obj = scipy_reference(F, f, W, nonneg, sum_to_one)
        assert solver.objective(C[i], tau[i], xi[i]) <= ref_obj + 1e-6 * max(1, ref_obj)
        np.testing.assert_allclose(C[i], ref, atol=2e-4)
    if nonneg:
        assert (C >= 0).all()
    if sum_to_one:
        np.testing.assert_allclose(C.sum(1), 1.0, atol=1e-8)


def test_msrm_without_penalty_is_nnls(rng):
    pt, px = random_fields(rng, 6)
    tau, xi = random_fields(rng, 1)
    F, f = design(pt, px, 0.1), design(tau, xi, 0.1)[:, 0]
    got = wt.fit_weights_msrm(tau[0], xi[0], pt, px, np.zeros((6, 6)), 0.1, sum_to_one=False)
    np.testing.assert_allclose(got, nnls(F, f)[0], atol=1e-6)


def test_msrm_builds_problem_once(rng):
    pt, px = random_fields(rng, 4)
    solver = wt.MSRMSolver(pt, px, np.eye(4) * 0.01)
    tau, xi = random_fields(rng, 2)
    solver.solve(tau[0], xi[0])
    problem = solver._problem
    solver.solve(tau[1], xi[1])
    assert solver._problem is problem and problem.is_dpp()


def test_msrm_refuses_nonconvex(rng):
    pt, px = random_fields(rng, 4, scale=1e-3)
    pt *= 1e-3
    W = wt.msrm_penalty(["a", "a", "b", "b"], np.zeros((4, 1)), incompat=10.0, same_view=1.0)
    with pytest.raises(InputError, match=r"W: expected a penalty that keeps the MSRM problem convex.*Add at least"):
        wt.MSRMSolver(pt, px, W)


@pytest.mark.parametrize("W,match", [
    (np.zeros((3, 3)), r"W: expected an array of shape \(4, 4\)"),
    (-np.eye(4), "W: expected a matrix with non-negative elements"),
])
def test_msrm_bad_w(rng, W, match):
    pt, px = random_fields(rng, 4)
    with pytest.raises(InputError, match=match):
        wt.MSRMSolver(pt, px, W)


def test_msrm_bad_solver(rng):
    pt, px = random_fields(rng, 4)
    with pytest.raises(InputError, match="solver: expected one of 'CLARABEL'"):
        wt.MSRMSolver(pt, px, np.eye(4), solver="MOSEK")


@pytest.mark.parametrize("status", ["infeasible", "unbounded", "solver_error"])
def test_msrm_status_error(rng, monkeypatch, status):
    pt, px = random_fields(rng, 4)
    solver = wt.MSRMSolver(pt, px, np.eye(4) * 0.01)
    tau, xi = random_fields(rng, 1)
    solver.solve(tau[0], xi[0])
    problem = solver._problem

    def fake_solve(*args, **kwargs):
        import cvxpy as cp

        if status == "solver_error":
            raise cp.error.SolverError("boom")
        problem._status = status
        return None

    monkeypatch.setattr(problem, "solve", fake_solve)
    match = "the CLARABEL solver failed" if status == "solver_error" else f"ended with status '{status}'"
    with pytest.raises(SolverError, match=match):
        solver.solve(tau[0], xi[0])
