"""The solvers written once for both backends (simcore.backends.solvers), driven here by numpy
primitives over small dense systems and checked against numpy.linalg.solve."""

import numpy as np
import pytest

import simcore
from simcore.backends import solvers


def spd(n, seed, condition=50.0):
    """A symmetric positive-definite n x n matrix with eigenvalues in [1, condition]."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return (q * np.linspace(1.0, condition, n)) @ q.T


def cg_primitives(a, b, x0, precondition):
    """start / product / update of solvers.conjugate_gradients for A x = b, M = diag(A)^-1 or I."""
    minv = 1.0 / np.diag(a) if precondition else np.ones(len(b))
    v = {"x": x0.copy()}

    def start():
        v["r"] = b - a @ v["x"]
        v["z"] = minv * v["r"]
        v["d"] = np.zeros_like(b)
        return float(v["r"] @ v["z"]), float(v["r"] @ v["r"]), float(b @ b)

    def product(beta):
        v["d"] = v["z"] + beta * v["d"]
        v["q"] = a @ v["d"]
        return float(v["d"] @ v["q"])

    def update(alpha):
        v["x"] += alpha * v["d"]
        v["r"] -= alpha * v["q"]
        v["z"] = minv * v["r"]
        return float(v["r"] @ v["z"]), float(v["r"] @ v["r"])

    return (start, product, update), v


@pytest.mark.parametrize("precondition", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_conjugate_gradients_solve_an_spd_system(seed, precondition):
    n = 40
    a = spd(n, seed)
    b = np.random.default_rng(seed + 10).normal(size=n)
    prims, v = cg_primitives(a, b, np.zeros(n), precondition)
    done = solvers.conjugate_gradients(*prims, tol=1e-12, max_iter=200, step=0)
    exact = np.linalg.solve(a, b)
    # ||r|| <= 1e-12 ||b|| and cond(A) = 50 bound the error by 5e-11 relative
    assert np.linalg.norm(v["x"] - exact) <= 5e-11 * np.linalg.norm(exact)
    assert 0 < done <= n  # exact arithmetic would need at most n


def test_conjugate_gradients_stop_at_the_start_when_it_already_solves():
    a = spd(10, 3)
    b = np.ones(10)
    prims, v = cg_primitives(a, b, np.linalg.solve(a, b), False)
    assert solvers.conjugate_gradients(*prims, tol=1e-8, max_iter=5, step=0) == 0


def test_conjugate_gradients_report_what_they_did_not_reach():
    a = spd(30, 4, condition=1e4)
    prims, _ = cg_primitives(a, np.ones(30), np.zeros(30), False)
    with pytest.raises(simcore.SimulationError, match="implicit contact stage did not reach its tolerance 1e-12 in 3"):
        solvers.conjugate_gradients(*prims, tol=1e-12, max_iter=3, step=7)
    prims, _ = cg_primitives(a, np.ones(30), np.zeros(30), False)
    with pytest.raises(RuntimeError, match="3 iterations, residual"):
        solvers.conjugate_gradients(*prims, tol=1e-12, max_iter=3, step=7,
                                    not_reached=lambda done, res: RuntimeError(f"{done} iterations, residual {res:g}"))


def test_conjugate_gradients_refuse_an_indefinite_matrix():
    a = np.diag([1.0, 2.0, -1.0])
    b = np.array([0.0, 0.0, 1.0])
    prims, _ = cg_primitives(a, b, np.zeros(3), False)
    with pytest.raises(simcore.SimulationError, match="not positive definite"):
        solvers.conjugate_gradients(*prims, tol=1e-10, max_iter=10, step=0)
    prims, _ = cg_primitives(a, b, np.zeros(3), False)
    with pytest.raises(ValueError, match="indefinite"):
        solvers.conjugate_gradients(*prims, tol=1e-10, max_iter=10, step=0, not_definite=lambda: ValueError("indefinite"))


def jacobi_primitives(bmat, y):
    """sweep / diverging of solvers.jacobi for m = y + B m, from m = y."""
    v = {"m": y.copy(), "prev": None}

    def sweep():
        new = y + bmat @ v["m"]
        v["prev"], v["m"] = v["m"], new
        return float(np.linalg.norm(new - v["prev"])), float(np.linalg.norm(new))

    def diverging(_sweeps):
        return int(np.argmax(np.abs(v["m"] - v["prev"])))

    return sweep, diverging, v


def contraction(n, seed, radius):
    """A symmetric n x n matrix of spectral radius ``radius``."""
    a = spd(n, seed, condition=2.0) - 1.5 * np.eye(n)  # eigenvalues in [-0.5, 0.5]
    return a * (radius / np.max(np.abs(np.linalg.eigvalsh(a))))


def test_jacobi_converges_to_the_solution():
    n = 30
    bmat, y = contraction(n, 5, 0.5), np.ones(n)
    sweep, diverging, v = jacobi_primitives(bmat, y)
    done = solvers.jacobi(sweep, 200, 1e-12, True, 0, np.float64, diverging)
    exact = np.linalg.solve(np.eye(n) - bmat, y)
    # the last change bounds the error by rho / (1 - rho) times it: 1e-12 ||m||
    assert np.linalg.norm(v["m"] - exact) <= 2e-12 * np.linalg.norm(exact)
    # the error shrinks by at most rho = 0.5 per sweep: about log2(1e12) = 40 sweeps, no fewer
    assert 35 <= done <= 60


def test_jacobi_without_tolerance_does_exactly_its_sweeps():
    bmat, y = contraction(20, 6, 0.5), np.ones(20)
    sweep, diverging, v = jacobi_primitives(bmat, y)
    assert solvers.jacobi(sweep, 3, 0.0, False, 0, np.float64, diverging) == 3
    m3 = y.copy()
    for _ in range(3):
        m3 = y + bmat @ m3
    np.testing.assert_array_equal(v["m"], m3)


def test_jacobi_counts_a_sweep_made_before_the_call():
    bmat, y = contraction(20, 7, 0.3), np.ones(20)
    sweep, diverging, _ = jacobi_primitives(bmat, y)
    last, size = sweep()
    rest = solvers.jacobi(sweep, 100, 1e-10, True, 0, np.float64, diverging, 1, last, size)
    sweep2, diverging2, _ = jacobi_primitives(bmat, y)
    assert rest == solvers.jacobi(sweep2, 100, 1e-10, True, 0, np.float64, diverging2)


def test_jacobi_stops_when_the_sweeps_diverge():
    n = 20
    bmat = contraction(n, 8, 1.5)
    sweep, diverging, _ = jacobi_primitives(bmat, np.ones(n))
    with pytest.raises(simcore.SimulationError, match="sweeps diverge") as e:
        solvers.jacobi(sweep, 100, 1e-12, True, 4, np.float64, diverging)
    assert e.value.step == 4 and 0 <= e.value.particle < n


def test_jacobi_reports_a_tolerance_it_did_not_reach():
    bmat = contraction(20, 9, 0.9)
    sweep, diverging, _ = jacobi_primitives(bmat, np.ones(20))
    with pytest.raises(simcore.SimulationError, match="did not reach dipole_tolerance=1e-12 in 5 sweeps"):
        solvers.jacobi(sweep, 5, 1e-12, True, 0, np.float64, diverging)
