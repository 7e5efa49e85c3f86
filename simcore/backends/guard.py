"""The run-time guard shared by both backends: when the physics leaves its
valid range, the run stops with a :class:`SimulationError` saying why.

* Diverging sweeps. C_p T is symmetric, so the changes d_k = m^{k+1} - m^k of
  the Jacobi sweeps obey ||d_k|| <= rho ||d_{k-1}||, rho the spectral radius
  of C_p T. A change that grows (beyond rounding) proves rho > 1, where the
  sweeps cannot converge.
* A pair closer than one radius (r < a): the time step is too large for the
  contact stiffness.
* A non-finite force or position.
"""

import numpy as np

from ..errors import SimulationError
from ..model.geometry import distances


def sweep_grew(last, delta, size, dtype=np.float64):
    """True when the sweep change ``delta`` grew from the one before, ``last``.

    ``size`` is ||m|| after the sweep; changes below max(1e-12, 100 eps) ||m||,
    eps the machine epsilon of the run's ``dtype``, are rounding (a float32
    run near convergence, e.g. warm-started, changes by a few eps ||m|| per
    sweep, up or down). ``last`` None (the first measured sweep) never counts.
    """
    floor = max(1e-12, 100.0 * float(np.finfo(dtype).eps))
    return last is not None and delta > last * (1.0 + 1e-9) and delta > floor * size


def diverging_sweeps(step, particle, last, delta, sweep, remedy="use a smaller dt, dipole_solver: cg or dipole_model: fixed"):
    """The error for a sweep change that grew from ``last`` to ``delta`` [m0] at sweep ``sweep``."""
    return SimulationError(
        step, particle,
        f"mutual-dipole sweeps diverge (change grew from {last:.3g} to {delta:.3g} m0 at sweep "
        f"{sweep}): the spectral radius of C_p T exceeds 1 for this configuration (a pair "
        f"pushed too close by a too large time step, or a dense cluster); {remedy}",
    )


def tolerance_not_reached(step, tol, sweeps, last, size):
    """The error for Jacobi sweeps whose last change ``last`` [m0] is still above
    ``tol`` times the moments' norm ``size`` after ``sweeps`` sweeps."""
    return SimulationError(
        step, None,
        f"mutual-dipole sweeps did not reach dipole_tolerance={tol:g} in {sweeps} sweeps "
        f"(last relative change {last / max(size, 1e-300):.3g})",
    )


def cg_not_reached(step, tol, products, residual):
    """The error for conjugate gradients still at relative ``residual`` after ``products`` products."""
    return SimulationError(
        step, None,
        f"dipole CG did not reach dipole_tolerance={tol:g} in {products} products "
        f"(relative residual {residual:.3g})",
    )


def not_positive_definite(step):
    """The error for conjugate gradients meeting d.(I - beta T) d <= 0."""
    return SimulationError(
        step, None,
        "the mutual-dipole matrix I - C_p T is not positive definite here "
        "(polarization catastrophe of point dipoles); use dipole_model: fixed",
    )


def solve_not_reached(step, what, tol, iterations, residual):
    """The error for an iterative solve (:mod:`simcore.backends.solvers`) still at relative ``residual``."""
    return SimulationError(
        step, None,
        f"the {what} did not reach its tolerance {tol:g} in {iterations} iterations (relative residual "
        f"{residual:.3g}); raise implicit_iterations or implicit_tolerance, or use a smaller dt",
    )


def solve_not_positive_definite(step, what):
    """The error for conjugate gradients meeting d.A d <= 0 in the ``what`` solve."""
    return SimulationError(step, None, f"the matrix of the {what} is not positive definite (non-finite state?)")


def non_finite(step, particle, what="force"):
    """The error for a non-finite force or position of ``particle``."""
    hint = " (time step too large?)" if what == "force" else ""
    return SimulationError(step, particle, f"non-finite {what}{hint}")


def too_close(step, pos, i, j, h):
    """The error for particles i and j closer than one radius; ``pos`` (N, 3) [a], box side ``h`` [a].

    Reported with i < j, the particle being i.
    """
    i, j = min(i, j), max(i, j)
    r = float(distances(pos[i:i + 1], pos[j:j + 1], h)[0])
    return SimulationError(
        step, i,
        f"particles {i} and {j} are {r:.4f} a apart, closer than one radius "
        "(time step too large for the contact stiffness?)",
    )


def worst_particle(change):
    """Index of the row of ``change`` (N, 3) with the largest |change|."""
    return int(np.argmax(np.square(np.asarray(change, np.float64)).sum(axis=1)))
