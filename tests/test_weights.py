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


@pytest.mark.parametrize("solver", ["exact", "CLARABEL"])
@pytest.mark.parametrize("P,nonneg,sum_to_one", [(4, True, True), (7, True, True), (5, True, False), (5, False, True)])
def test_msrm_matches_slsqp(rng, P, nonneg, sum_to_one, solver):
    lam = 0.1
    pt, px = random_fields(rng, P)
    labels = [str(i % 2) for i in range(P)]
    F = design(pt, px, lam)
    W = wt.convexify(F.T @ F, wt.msrm_penalty(labels, rng.uniform(-25, 25, (P, 1)), incompat=0.5), sum_to_one=sum_to_one, margin=1e-3)
    solver = wt.MSRMSolver(pt, px, W, lam, nonneg=nonneg, sum_to_one=sum_to_one, solver=solver)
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


@pytest.mark.parametrize("solver", ["exact", "CLARABEL"])
def test_msrm_without_penalty_is_nnls(rng, solver):
    pt, px = random_fields(rng, 6)
    tau, xi = random_fields(rng, 1)
    F, f = design(pt, px, 0.1), design(tau, xi, 0.1)[:, 0]
    got = wt.fit_weights_msrm(tau[0], xi[0], pt, px, np.zeros((6, 6)), 0.1, sum_to_one=False, solver=solver)
    np.testing.assert_allclose(got, nnls(F, f)[0], atol=1e-6)


def test_msrm_builds_problem_once(rng):
    pt, px = random_fields(rng, 4)
    solver = wt.MSRMSolver(pt, px, np.eye(4) * 0.01, solver="CLARABEL")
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
    with pytest.raises(InputError, match="solver: expected one of 'exact', 'CLARABEL'"):
        wt.MSRMSolver(pt, px, np.eye(4), solver="MOSEK")


@pytest.mark.parametrize("status", ["infeasible", "unbounded", "solver_error"])
def test_msrm_status_error(rng, monkeypatch, status):
    pt, px = random_fields(rng, 4)
    solver = wt.MSRMSolver(pt, px, np.eye(4) * 0.01, solver="CLARABEL")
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


# ----------------------------------------------------------------------------- exact solver against tight cvxpy


def tight_reference(F, f, W, nonneg=True, sum_to_one=True):
    """Eq. 9 by CLARABEL at tolerances 1e-12, written independently of MSRMSolver.

    A QP in the coordinates z of the feasible affine set, ``c = c0 + N z``
    (N a basis of sum(d) = 0), where its Hessian ``N^T H N`` is positive
    definite even though ``H = F^T F + W_sym`` is not; the quadratic objective
    (rather than a sum of squares) makes CLARABEL's stopping test act on the
    gradient, so the weights come out accurate well beyond the objective's
    relative accuracy.
    """
    import cvxpy as cp

    P = F.shape[1]
    H = F.T @ F + 0.5 * (W + W.T)
    N, c0 = (null_space(np.ones((1, P))), np.full(P, 1.0 / P)) if sum_to_one else (np.eye(P), np.zeros(P))
    if N.shape[1] == 0:
        return c0, msrm_objective(F, f, W, c0)
    M = N.T @ H @ N
    q = N.T @ (F.T @ f - H @ c0)
    z = cp.Variable(N.shape[1])
    cons = [c0 + N @ z >= 0] if nonneg else []
    prob = cp.Problem(cp.Minimize(cp.quad_form(z, cp.psd_wrap(0.5 * (M + M.T))) - 2 * q @ z), cons)
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10, max_iter=400)
    assert prob.status == cp.OPTIMAL
    c = c0 + N @ z.value
    return c, msrm_objective(F, f, W, c)


def msrm_objective(F, f, W, c):
    return float(np.sum((F @ c - f) ** 2) + c @ W @ c)


def assert_kkt(F, f, W, c, nonneg=True, sum_to_one=True, tol=1e-10):
    """The KKT conditions of eq. 9, scaled by max H_pp + max |F^T f|."""
    H = F.T @ F + 0.5 * (W + W.T)
    g = F.T @ f
    grad = H @ c - g
    scale = np.abs(np.diag(H)).max() + np.abs(g).max()
    free = c > 0 if nonneg else np.ones(len(c), bool)
    assert free.any() or not sum_to_one
    if nonneg:
        assert (c >= 0).all()
    if sum_to_one:
        assert abs(c.sum() - 1.0) <= 1e-13
    mu = grad[free].mean() if sum_to_one else 0.0
    if free.any():
        assert np.abs(grad[free] - mu).max() <= tol * scale  # stationarity on the free prototypes
    if nonneg and not free.all():
        assert (grad[~free] - mu).min() >= -tol * scale  # non-negative bound multipliers


def random_problem(rng, P, *, sum_to_one=True, margin=1e-3):
    """Random prototypes (D = N_STEPS (2 N_MARKERS + 1)) with the model's kind of penalty, and three targets:
    a random pattern, a sparse mixture of 3 prototypes and a dense mixture of all, both with noise."""
    pt, px = random_fields(rng, P)
    F = wt.prototype_matrix(pt, px, 0.1)
    gram = F.T @ F
    scale = np.trace(gram) / P
    W = wt.msrm_penalty([str(i % 3) for i in range(P)], rng.uniform(-25, 25, (P, 2)), incompat=0.1 * scale)
    W = wt.convexify(gram, W, sum_to_one=sum_to_one, margin=margin * scale)
    tau, xi = random_fields(rng, 3)
    noise = wt.field_features(tau, xi, 0.1)
    sparse = np.zeros(P)
    sparse[rng.choice(P, min(3, P), replace=False)] = rng.dirichlet(np.ones(min(3, P)))
    targets = np.stack([noise[0], F @ sparse + 0.1 * noise[1], F @ rng.dirichlet(np.full(P, 0.5)) + 0.1 * noise[2]])
    return F, W, targets


OPTIONS = [(True, True), (True, False), (False, True), (False, False)]


@pytest.mark.parametrize("P,nonneg,sum_to_one", [(P, *o) for P in (1, 2, 3, 15, 60) for o in OPTIONS] + [(240, True, True)])
def test_exact_matches_tight_cvxpy_on_random_problems(rng, P, nonneg, sum_to_one):
    F, W, targets = random_problem(rng, P, sum_to_one=sum_to_one)
    assert F.shape == (N_STEPS * (2 * N_MARKERS + 1), P)
    solver = wt.MSRMSolver.from_design(F, W, nonneg=nonneg, sum_to_one=sum_to_one)
    C = solver.solve_features(targets)
    for i, (f, c) in enumerate(zip(targets, C)):
        assert_kkt(F, f, W, c, nonneg, sum_to_one)
        if P == 240 and i < 2:
            continue  # the reference takes seconds at this size: compare on the dense mixture only
        ref, ref_obj = tight_reference(F, f, W, nonneg, sum_to_one)
        assert msrm_objective(F, f, W, c) <= ref_obj + 1e-12 * max(1.0, abs(ref_obj))
        np.testing.assert_allclose(c, ref, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(solver.solve_features(targets[1]), C[1])  # one pattern = a row of the batch


@pytest.fixture(scope="module")
def builtin_problems():
    """The built-in model's prototype design, penalty and the features of walker patterns (all four styles)."""
    from vision_motion.correspondence import correspond
    from vision_motion.model import default_model
    from vision_motion.walker import STYLES, walker_pattern

    m = default_model()
    hp = m.hyper_
    F = wt.prototype_matrix(m.proto_tau_, m.proto_xi_, hp["lambda_a"])
    gen = np.random.default_rng(7)
    f = []
    for s in STYLES:
        for _ in range(3):
            p = walker_pattern(s, azimuth=float(gen.uniform(-45, 45)), elevation=float(gen.uniform(-25, 25)),
                               march_degree=float(gen.uniform(0.5, 1.0)) if s == "march" else 0.0,
                               random_state=int(gen.integers(10**6)))
            c = correspond(m.reference, p, hp["lam"], upsample=hp["upsample"])
            f.append(wt.field_features(c.tau, c.xi, hp["lambda_a"]))
    return m, F, m.W_, np.array(f)


def test_exact_on_the_builtin_model(builtin_problems):
    m, F, W, f = builtin_problems
    exact = wt.MSRMSolver(m.proto_tau_, m.proto_xi_, W, m.hyper_["lambda_a"])
    assert exact.solver == "exact"
    C = exact.solve_features(f)
    Cp = exact.solve(m.proto_tau_, m.proto_xi_)  # the prototypes' own weights (input of eq. 10)
    np.testing.assert_array_equal(wt.MSRMSolver.from_design(F, W).solve_features(f), C)
    for x, c in [*zip(f, C), *zip(F.T, Cp)]:
        ref, ref_obj = tight_reference(F, x, W)
        assert msrm_objective(F, x, W, c) <= ref_obj + 1e-12 * max(1.0, abs(ref_obj))
        np.testing.assert_allclose(c, ref, rtol=0, atol=1e-7)
        assert_kkt(F, x, W, c)
    # cvxpy at its default tolerances (the model's CLARABEL path) agrees only to its early stop
    np.testing.assert_allclose(m.weights(m.prototype_points_), Cp, atol=5e-3)


def test_exact_degenerate_cases(rng):
    pt, px = random_fields(rng, 5)
    F = wt.prototype_matrix(pt, px, 0.1)
    # P = 1: the sum constraint fixes c; without it, c = max(0, g / H)
    for f in (F[:, 0] * 2.0, -F[:, 0]):
        assert wt.MSRMSolver.from_design(F[:, :1], np.eye(1)).solve_features(f)[0] == 1.0
        got = wt.MSRMSolver.from_design(F[:, :1], np.eye(1) * 0.5, sum_to_one=False).solve_features(f)[0]
        assert got == pytest.approx(max(0.0, F[:, 0] @ f / (F[:, 0] @ F[:, 0] + 0.5)), rel=1e-13)
    # a vertex: the target is a prototype and W has no diagonal, so the objective reaches 0 there only
    W = wt.msrm_penalty(list("aabbc"), np.zeros((5, 1)), incompat=1e-3 * np.trace(F.T @ F) / 5)
    for j in range(5):
        np.testing.assert_allclose(wt.MSRMSolver.from_design(F, W).solve_features(F[:, j]), np.eye(5)[j], atol=1e-14)
    # all weight on one prototype: a target far beyond it
    c = wt.MSRMSolver.from_design(F, W).solve_features(3.0 * F[:, 2] - 2.0 * F[:, :].mean(1))
    assert c[2] == 1.0 and (np.delete(c, 2) == 0).all()
    # rank-deficient F (a duplicated prototype), regularised by the capacity term: an exact tie
    F2 = np.hstack([F, F[:, 1:2]])
    W2 = np.eye(6) * 1e-3
    for f in (F[:, 1], F[:, 1] + 0.3 * F[:, 3], rng.normal(size=F.shape[0]) * 0.1):
        for sum_to_one in (True, False):
            c = wt.MSRMSolver.from_design(F2, W2, sum_to_one=sum_to_one).solve_features(f)
            assert c[1] == pytest.approx(c[5], abs=1e-12)
            assert_kkt(F2, f, W2, c, sum_to_one=sum_to_one)
            ref, ref_obj = tight_reference(F2, f, W2, sum_to_one=sum_to_one)
            assert msrm_objective(F2, f, W2, c) <= ref_obj + 1e-12
    # only semi-definite (duplicate, no penalty): any split of the tie is optimal, the objective is
    f = (F[:, 1] + 0.2 * F[:, 4]) / 1.2
    c = wt.MSRMSolver.from_design(F2, np.zeros((6, 6))).solve_features(f)
    assert msrm_objective(F2, f, np.zeros((6, 6)), c) <= 1e-20
    np.testing.assert_allclose([c[1] + c[5], c[4]], [1 / 1.2, 0.2 / 1.2], atol=1e-8)


def test_exact_compiled_matches_python(rng):
    """The numba kernel and the same function run as plain Python (the fallback without numba) agree."""
    for P, sum_to_one in [(7, True), (12, False), (30, True)]:
        F, W, targets = random_problem(rng, P, sum_to_one=sum_to_one)
        solver = wt.MSRMSolver.from_design(F, W, sum_to_one=sum_to_one)
        G = targets @ F
        out, iters = np.empty((3, P)), np.empty(3, np.int64)
        wt._active_set_kernel(solver._H, G, sum_to_one, wt.EXACT_TOL, solver._floor, 4 * P + 20, out, iters)
        assert (iters > 0).all()
        np.testing.assert_allclose(out, solver.solve_features(targets), rtol=0, atol=1e-14)


def test_exact_solver_pickles_and_needs_no_cvxpy(rng, tmp_path, monkeypatch):
    import pickle
    import subprocess
    import sys

    F, W, targets = random_problem(rng, 8)
    solver = wt.MSRMSolver.from_design(F, W)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(solver)).solve_features(targets), solver.solve_features(targets))
    monkeypatch.setitem(sys.modules, "cvxpy", None)  # any `import cvxpy` now fails
    for nonneg, sum_to_one in OPTIONS:
        wt.MSRMSolver.from_design(F, W, nonneg=nonneg, sum_to_one=sum_to_one).solve_features(targets)
    with pytest.raises(ImportError):
        wt.MSRMSolver.from_design(F, W, solver="CLARABEL").solve_features(targets)
    code = "import sys\nimport vision_motion.weights\nassert 'cvxpy' not in sys.modules and 'numba' not in sys.modules\n"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path)
