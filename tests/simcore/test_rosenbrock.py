"""time_scheme rosenbrock (simcore/model/motion.py, simcore/backends/cpu/implicit.py): the contact stiffness and
its solve against a dense brute-force build, Heun's step when no pair is in contact, the second
order of the scheme, stability where Heun fails, and the run-time guard."""

import math

import numpy as np
import pytest

import simcore
import simcore.runs.checkpoint
from helpers import final_positions, jittered_cube, random_positions
from simcore.backends.cpu.implicit import ContactSolver
from simcore.model.motion import ROS2_GAMMA
from simcore.model.params import make_params
from simcore.model.units import make_consts

A = 3.5e-6


def half_list(pos, h):
    """Every pair i < j as a CSR half list (rows sorted), minimum image not needed for the test box."""
    n = len(pos)
    start = np.zeros(n + 1, np.int64)
    index = []
    for i in range(n):
        index += list(range(i + 1, n))
        start[i + 1] = len(index)
    return start, np.array(index, np.int32)


def dense_matrix(pos, m, pinned, c, rng, s):
    """I + s K (3N, 3N) by brute force from docs/MODEL.md: kappa = (k/2) Q_ij e^{-k(r/2a - 1)} along u,
    over the pairs closer than ``rng`` [a]; rows of pinned particles the identity."""
    n = len(pos)
    out = np.eye(3 * n)
    h = float(c.h)
    for i in range(n):
        for j in range(i + 1, n):
            d = pos[i] - pos[j]
            d[[0, 2]] -= h * np.round(d[[0, 2]] / h)
            r = np.linalg.norm(d)
            if r >= rng:
                continue
            u = d / r
            kappa = max(0.0, 0.5 * float(c.k) * 0.125 * float(m[i] @ m[j]) * math.exp(float(c.k) * (1 - r / 2)))
            block = s * kappa * np.outer(u, u)
            for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
                if pinned[a] == 0:
                    out[3 * a:3 * a + 3, 3 * b:3 * b + 3] += sign * block
    return out


@pytest.fixture
def cluster():
    """30 particles in a ball of touching-range separations, a few pinned, random moments near y."""
    p = make_params({"N": 300, "time_scheme": "rosenbrock"})
    c = make_consts(p, np.float64)
    rng = np.random.default_rng(4)
    pos = random_positions(p, seed=3)
    centre = pos[0]
    d = pos - centre
    keep = np.argsort((d ** 2).sum(1))[:30]
    pos = pos[keep]
    m = np.tile([0.0, 1.0, 0.0], (30, 1)) + rng.normal(0, 0.2, (30, 3))
    pinned = np.zeros(30, np.int8)
    pinned[[3, 17]] = (1, -1)
    return p, c, pos, m, pinned


def test_the_contact_matrix_is_the_brute_force_one(cluster):
    p, c, pos, m, pinned = cluster
    s = 0.37
    solver = ContactSolver(len(pos))
    start, index = half_list(pos, float(c.h))
    solver.assemble(pos, start, index, m, pinned, c, p.implicit_range, s)
    assert solver.pairs() > 20  # the ball holds many pairs in range
    want = dense_matrix(pos, m, pinned, c, p.implicit_range, s)
    got = np.zeros_like(want)
    eye = np.eye(3 * len(pos))
    from simcore.backends.cpu.implicit import _row_product

    for col in range(3 * len(pos)):
        x = eye[col].reshape(-1, 3).copy()
        for i in range(len(pos)):
            row = x[i] if pinned[i] else _row_product(x, i, solver.row_start, solver.row_j, solver.row_w, s)
            got[3 * i:3 * i + 3, col] = row
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)  # float64, the same formula in another order
    free = np.repeat(pinned == 0, 3)
    block = want[np.ix_(free, free)]
    np.testing.assert_allclose(block, block.T, atol=1e-14)
    assert np.linalg.eigvalsh(block).min() >= 1.0 - 1e-12  # I + s K, K >= 0: SPD


def test_the_solve_matches_a_dense_solve(cluster):
    p, c, pos, m, pinned = cluster
    s = 2.5  # a stiff stage: the contact modes dominate
    solver = ContactSolver(len(pos))
    solver.assemble(pos, *half_list(pos, float(c.h)), m, pinned, c, p.implicit_range, s)
    b = np.random.default_rng(1).normal(size=(len(pos), 3))
    k = solver.solve(b, 0, 1e-13, 500, 0).copy()
    dense = dense_matrix(pos, m, pinned, c, p.implicit_range, s)
    want = np.linalg.solve(dense, b.reshape(-1)).reshape(-1, 3)
    np.testing.assert_allclose(k, want, rtol=0, atol=1e-11 * np.abs(want).max())
    np.testing.assert_array_equal(k[pinned != 0], b[pinned != 0])  # a pinned particle moves as prescribed


def test_without_pairs_in_range_the_step_is_heuns():
    # a dilute box: no pair closer than implicit_range, W = 0, ROS2 reduces to Heun (to rounding:
    # dt/2 (3 k1 + (v2 - 2 k1)) is dt/2 (v1 + v2) summed in another order)
    cfg = {"N": 300, "phi": 0.02, "t_end": 20 * 4e-7, "dt": 4e-7, "shear_rate": 500.0, "metrics_every": 5,
           "snapshot_every": 20}
    h = make_params(cfg).h / A
    g = (np.arange(7) + 0.5) * h / 7  # a lattice of spacing h / 7 = 6.6a: every pair beyond 2.7a
    lattice = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)[:300] * A
    start = (lattice, np.zeros(300, np.int8))
    heun = simcore.run(cfg, initial=start)
    ros = simcore.run(dict(cfg, time_scheme="rosenbrock"), initial=start)
    np.testing.assert_allclose(ros.position.values, heun.position.values, rtol=1e-12, atol=0)


def touching_cluster(seed=0):
    """8 particles on a jittered cube of side 2.1a (every edge a contact under compression) in a dilute box."""
    return jittered_cube(1.05, 0.03, seed)


def test_rosenbrock_is_second_order():
    # global error over a fixed T: e(dt) ~ C dt^2 for any W (a W-method), with the contacts
    # stiff and in W; the stages solved far below the time-step error
    pos, cfg = touching_cluster()
    cfg = {**cfg, "shear_rate": 2000.0, "time_scheme": "rosenbrock", "implicit_tolerance": 1e-12,
           "implicit_iterations": 500, "dipole_iterations": 30, "dipole_solver": "jacobi"}
    T = 4e-6
    ref = final_positions(pos, cfg, T / 1024, T)
    errs = [np.abs(final_positions(pos, cfg, T / n, T) - ref).max() for n in (16, 32, 64)]
    slopes = [math.log2(errs[0] / errs[1]), math.log2(errs[1] / errs[2])]
    assert all(1.8 < s < 2.3 for s in slopes), (errs, slopes)


def test_rosenbrock_runs_where_heun_fails():
    # the paper's convention at 6x the quick study's aligned dt: Heun overlaps within ~100 steps
    cfg = {"N": 300, "force_convention": "paper", "dt": 6 * 4e-7 / 13, "t_end": 200 * 6 * 4e-7 / 13,
           "shear_rate": 500.0, "moment_init": "warm", "dipole_iterations": 1, "metrics_every": 50}
    with pytest.raises(simcore.SimulationError):
        simcore.run(cfg)
    ds = simcore.run(dict(cfg, time_scheme="rosenbrock"))
    assert np.isfinite(ds.stress.values).all()


def test_a_solve_that_does_not_converge_stops_the_run():
    cfg = {"N": 300, "force_convention": "paper", "dt": 1e-7, "t_end": 50 * 1e-7, "time_scheme": "rosenbrock",
           "implicit_iterations": 1, "implicit_tolerance": 1e-12, "moment_init": "warm", "dipole_iterations": 1}
    with pytest.raises(simcore.SimulationError, match="implicit contact stage did not reach its tolerance"):
        simcore.run(cfg)


def test_the_gamma_is_the_l_stable_root():
    # ROS2's stability function tends to (gamma^2 - 2 gamma + 1/2) / gamma^2 at z -> -inf: 0 for this gamma
    assert abs(ROS2_GAMMA ** 2 - 2 * ROS2_GAMMA + 0.5) < 1e-15


def test_a_rosenbrock_run_resumes_bit_for_bit(tmp_path):
    # the stages' warm starts (each stage's correction of the last step) are state: a resumed run
    # carries them, and equals the run made without a stop
    cfg = {"N": 300, "force_convention": "paper", "dt": 4 * 4e-7 / 13, "t_end": 30 * 4 * 4e-7 / 13,
           "shear_rate": 500.0, "moment_init": "warm", "dipole_iterations": 1, "far_every": 4, "r_split": 4.0,
           "time_scheme": "rosenbrock", "implicit_tolerance": 1e-2, "metrics_every": 3, "snapshot_every": 10,
           "checkpoint_every": 7}
    whole = simcore.run(cfg)
    ckpt = tmp_path / "run.ckpt"
    simcore.run(dict(cfg, t_end=15 * 4 * 4e-7 / 13), checkpoint=str(ckpt))  # leaves its checkpoint at step 14
    state, _ = simcore.runs.checkpoint.load(str(ckpt))
    assert state["step"] == 14 and state["backend"]["implicit_carry"]["stage1"].shape == (300, 3)
    resumed = simcore.run(cfg, checkpoint=str(ckpt))
    assert resumed.attrs["resumed_from_step"] == 14
    for name in ("position", "moment", "stress", "c"):
        np.testing.assert_array_equal(resumed[name].values, whole[name].values, err_msg=name)
