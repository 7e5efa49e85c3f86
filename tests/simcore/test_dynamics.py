"""Time integration: Heun's order, energy descent, determinism, runtime guards."""

import os
import subprocess
import sys

import numpy as np
import pytest

import simcore
from helpers import backend_for, final_positions, jittered_cube, random_positions
from simcore.backends.cpu import kernels
from simcore.model.params import make_params

A = 3.5e-6


def small_cluster(seed=0):
    """8 particles on a jittered cube of side 2.6a at the centre of a dilute box [a].

    Every pair stays well inside R_c = 8a and far from the walls, so the
    right-hand side is smooth over the test interval (a pair crossing the
    cutoff or a particle pinning would make it non-smooth and cut the order).
    """
    return jittered_cube(1.3, 0.3, seed)


@pytest.mark.slow
def test_heun_is_second_order():
    # global error over a fixed interval T: e(dt) ~ C dt^2, so halving dt cuts it ~4x
    pos, cfg = small_cluster()
    cfg = {**cfg, "shear_rate": 2000.0}
    T = 2e-5
    ref = final_positions(pos, cfg, T / 512, T)
    errs = [np.abs(final_positions(pos, cfg, T / n, T) - ref).max() for n in (16, 32, 64)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(3.5 < r < 4.5 for r in ratios), (errs, ratios)


@pytest.mark.slow
def test_fixed_dipole_energy_never_rises_without_shear():
    # overdamped motion is a gradient flow, dU/dt = -|F|^2 / C_d <= 0
    p = make_params({"N": 300, "dipole_model": "fixed"})
    be = backend_for(random_positions(p, seed=2), N=300, dipole_model="fixed")
    energies = []
    for _ in range(300):
        be.begin_step()
        energies.append(kernels.pair_energies(be.pos, be.cold, be.nl.start, be.nl.index, be.c))
        be.finish_step()
    e = np.array(energies)
    assert e[-1] < e[0]
    assert (np.diff(e) <= 1e-12 * np.abs(e).max()).all()


THREADS = """
import hashlib, numba, simcore
assert numba.config.NUMBA_NUM_THREADS == 2, numba.config.NUMBA_NUM_THREADS
heun = {"N": 300, "t_end": 20 * 5e-8, "shear_rate": 500.0, "metrics_every": 5, "snapshot_every": 10}
ros = dict(heun, time_scheme="rosenbrock", force_convention="paper", dt=4 * 4e-7 / 13, t_end=20 * 4 * 4e-7 / 13,
           moment_init="warm", dipole_iterations=1, far_every=4, r_split=4.0, implicit_tolerance=1e-2)
for threads in (1, 2):
    numba.set_num_threads(threads)
    runs = [simcore.run(cfg) for cfg in (heun, ros)]
    assert all(ds.attrs["numba_threads"] == threads for ds in runs)
    print(threads, *(hashlib.sha256(ds[n].values.tobytes()).hexdigest() for ds in runs
                     for n in ("position", "moment", "stress", "c", "L")))
"""


def test_same_result_with_one_or_two_threads():
    # a subprocess with two numba threads whatever this host offers (one core still runs both)
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    res = subprocess.run([sys.executable, "-c", THREADS], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    one, two = (line.split() for line in res.stdout.strip().splitlines())
    assert one[0] == "1" and two[0] == "2"
    assert one[1:] == two[1:]


def test_too_large_time_step_stops_with_a_clear_error():
    with pytest.raises(simcore.SimulationError) as e:
        simcore.run({"N": 300, "dt": 2e-5, "t_end": 2e-3})
    assert e.value.step is not None and e.value.step < 100
    assert "step" in str(e.value)
