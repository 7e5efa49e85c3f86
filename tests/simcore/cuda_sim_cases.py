"""CUDA backend cases, run under numba's CUDA simulator by tests/simcore/test_cuda_sim.py.

The simulator must be switched on before numba.cuda is first imported, so
these cases run in their own interpreter with NUMBA_ENABLE_CUDASIM=1 (this
file does not match pytest's test_*.py pattern and is not collected by the
default suite on its own). The simulator is slow (about 4e4 pair terms per
second), so the systems are small: 300 particles at the paper's settings
and 245 (the smallest box for R_c = 8a at phi = 0.25) at the quick study's
for the comparisons with the CPU, 64 dilute particles for the rest.

Tolerances against the CPU backend in float64: :data:`simcore.testing.TOL`
(measured on the simulator: float64 ~1e-15; float32, forces 2.0e-6,
moments 2.6e-7, positions 1.1e-6; the quick study's multirate settings over
24 steps: float64 forces 2.6e-14, positions 4.3e-14; float32 over 9 steps:
forces 3.8e-6, moments 2.4e-7, positions 1.1e-6; docs/cuda.md), with its
error measures.
"""

import argparse
import csv
from pathlib import Path

import numpy as np
import pytest
import yaml
from numba.cuda.core import config

if not config.ENABLE_CUDASIM:
    pytest.skip("run through tests/simcore/test_cuda_sim.py (needs NUMBA_ENABLE_CUDASIM=1)", allow_module_level=True)

from numba import cuda  # noqa: E402

import simcore  # noqa: E402
from simcore.runs.checkpoint import pack, unpack  # noqa: E402
from simcore.backends.cpu.backend import CPUBackend  # noqa: E402
from simcore.backends.cuda.backend import CUDABackend  # noqa: E402
from simcore.backends.cuda.cells import DeviceNeighbourList  # noqa: E402
from simcore.errors import SimulationError  # noqa: E402
from simcore.model.initial import random_state  # noqa: E402
from simcore.model.geometry import minimum_image  # noqa: E402
from simcore.measure.metrics import chain_labels, chain_statistics, force_sums, metrics, sample  # noqa: E402
from simcore.model.params import make_params  # noqa: E402
from simcore.testing import TOL, contact_tolerance, folded, plate_force_error, rel_err, sorted_pairs  # noqa: E402
from simcore.model.units import Scales, make_consts  # noqa: E402

F64 = TOL["float64"]


def pair_set(pairs):
    return set(map(tuple, sorted_pairs(pairs).tolist()))


# ---- the paper's system, 300 particles -----------------------------------------

@pytest.fixture(scope="module")
def paper300():
    p = make_params({"N": 300, "shear_rate": 500.0})
    return p, random_state(p, make_consts(p, np.float64))


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_steps_match_cpu(paper300, precision):
    """Three Heun steps, N = 300: moments, forces, contacts, plate forces, positions, pinning."""
    p, x0 = paper300
    tol = TOL[precision]
    h = p.h / p.a
    pin = np.zeros(p.N, np.int8)
    cpu = CPUBackend(p, np.float64, x0.copy(), pin.copy())
    gpu = CUDABackend(p, np.dtype(precision), x0.copy(), pin.copy())
    for step in range(3):
        cpu.begin_step()
        gpu.begin_step()
        mc, fc, mg, fg = cpu.moments(), cpu.forces(), gpu.moments(), gpu.forces()
        assert mg.shape == fg.shape == (p.N, 3)
        assert rel_err(mg, mc) <= tol["moments"], step
        assert rel_err(fg, fc) <= tol["forces"], step
        a, b = pair_set(cpu.contact_pairs()), pair_set(gpu.contact_pairs())
        assert len(a) > 300
        assert len(a ^ b) <= contact_tolerance(precision, len(a)), step
        pinned = cpu.state()[1]
        want = metrics(p, fc * Scales(p).force, cpu.state()[0] * p.a, pinned, cpu.contact_pairs())
        got = sample(p, gpu)
        assert got.keys() == want.keys()
        for key in want:
            if isinstance(want[key], int) and precision == "float64":
                assert got[key] == want[key], key
            else:
                assert got[key] == pytest.approx(want[key], rel=10 * tol["plate_forces"], abs=1e-300), key
        top, bottom = gpu.plate_forces()
        ref = np.array([fc[pinned > 0, 0].sum(), fc[pinned < 0, 0].sum()])
        assert plate_force_error([top, bottom], ref, fc[:, 0], pinned) <= tol["plate_forces"], step
        assert rel_err(gpu.stress_sums(), cpu.stress_sums()) <= tol["plate_forces"], step
        cpu.finish_step()
        gpu.finish_step()
        xc, pc = cpu.state()
        xg, pg = gpu.state()
        assert xg.dtype == np.float64 and pg.dtype == np.int8
        assert int((pg != pc).sum()) <= tol["heun_pinning"], step
        disp = np.abs(folded(xc - x0, h)).max()
        assert disp > 0
        assert np.abs(folded(xg - xc, h)).max() / disp <= tol["heun_step"], step
    assert (cpu.state()[1] != 0).any(), "the test should see pinned particles"
    assert gpu.step_index == 3


# ---- the quick study's settings (multirate far field), 245 particles --------------

def quick_study_params(**extra):
    """The Heun step at config/config.yaml's earlier quick settings (dt 4e-7 s, one warm sweep,
    far_every 8, r_split 4a) at N = 245 and 500 1/s, the physics of config/config.yaml's ``fixed``
    otherwise (run length, sampling, device and the time scheme dropped)."""
    config = yaml.safe_load((Path(__file__).resolve().parents[2] / "config" / "config.yaml").read_text())
    run_only = ("t_end", "metrics_every", "checkpoint_every", "snapshot_every", "backend", "precision", "time_scheme",
                "implicit_tolerance", "dt")
    cfg = {k: v for k, v in config["fixed"].items() if k not in run_only}
    p = make_params({**cfg, "N": 245, "shear_rate": 500.0, "dt": 4e-7, **extra})
    assert p.far_every == 8 and p.moment_init == "warm" and p.dipole_iterations == 1, "the quick study changed"
    return p


# steps compared: far evaluations at 0, 8, 16 in float64, at 0, 8 in float32 (errors: docs/cuda.md)
QUICK_STEPS = {"float64": 24, "float32": 9}


def _random_pair(p, precision):
    """simcore's random initial state x0 [a] (nothing pinned), and a float64 CPU backend and a CUDA
    backend in ``precision`` on it."""
    x0 = random_state(p, make_consts(p, np.float64))
    pin = np.zeros(p.N, np.int8)
    return x0, CPUBackend(p, np.float64, x0.copy(), pin.copy()), CUDABackend(p, np.dtype(precision), x0.copy(), pin.copy())


def _quick_study_matches_cpu(precision):
    p = quick_study_params()
    tol = TOL[precision]
    h = p.h / p.a
    x0, cpu, gpu = _random_pair(p, precision)
    worst = dict.fromkeys(("forces", "moments", "heun_step", "plate_forces"), 0.0)
    far_steps = []
    for step in range(QUICK_STEPS[precision]):
        cpu.begin_step()
        gpu.begin_step()
        assert gpu.far["step"] == int(cpu.far["step"]), step  # the same far evaluations
        far_steps.append(gpu.far["step"])
        err = {"forces": rel_err(gpu.forces(), cpu.forces()), "moments": rel_err(gpu.moments(), cpu.moments())}
        fc = cpu.forces()
        pinned = cpu.state()[1]
        ref = np.array([fc[pinned > 0, 0].sum(), fc[pinned < 0, 0].sum()])
        err["plate_forces"] = rel_err(gpu.plate_forces(), ref)
        a, b = pair_set(cpu.contact_pairs()), pair_set(gpu.contact_pairs())
        assert len(a) > 300
        assert len(a ^ b) <= (0 if precision == "float64" else 2), step
        assert gpu.chain_counts() == cpu.chain_counts(), step
        cpu.finish_step()
        gpu.finish_step()
        xc, pc = cpu.state()
        xg, pg = gpu.state()
        np.testing.assert_array_equal(pg, pc)
        err["heun_step"] = np.abs(folded(xg - xc, h)).max() / np.abs(folded(xc - x0, h)).max()
        for key, value in err.items():
            assert value <= tol[key], (step, key, value)
            worst[key] = max(worst[key], value)
    assert sorted(set(far_steps)) == [0, 8, 16][: (len(far_steps) - 1) // 8 + 1]
    print(f"quick study, {precision}, {len(far_steps)} steps: largest errors", worst)


def test_quick_study_float64_matches_cpu():
    """The quick study's multirate settings over 24 steps (three far-field refreshes), float64."""
    _quick_study_matches_cpu("float64")


def test_quick_study_float32_matches_cpu():
    """The same over 9 steps in float32 (one refresh)."""
    _quick_study_matches_cpu("float32")


def _rosenbrock_matches_cpu(precision, steps):
    """time_scheme rosenbrock at 8x the quick study's dt under the paper's convention (stiff
    contacts, many in the implicit rows), the stages solved tightly so that both backends
    solve the same system to rounding: positions, pinning and forces against the CPU."""
    p = quick_study_params(time_scheme="rosenbrock", force_convention="paper", dt=8 * 4e-7 / 13,
                           implicit_tolerance=1e-12, implicit_iterations=500)
    tol = TOL[precision]
    h = p.h / p.a
    x0, cpu, gpu = _random_pair(p, precision)
    for step in range(steps):
        cpu.begin_step()
        gpu.begin_step()
        assert rel_err(gpu.forces(), cpu.forces()) <= tol["forces"], step
        cpu.finish_step()
        gpu.finish_step()
        assert gpu.implicit.row_j.shape[0] >= 1 and cpu.implicit.pairs() > 100, "the test should see contacts"
        xc, pc = cpu.state()
        xg, pg = gpu.state()
        np.testing.assert_array_equal(pg, pc)
        err = np.abs(folded(xg - xc, h)).max() / np.abs(folded(xc - x0, h)).max()
        assert err <= tol["heun_step"], (step, err)
    assert cpu.implicit.iterations > 0 and gpu.implicit.iterations > 0


def test_rosenbrock_float64_matches_cpu():
    """The Rosenbrock-W step over 3 steps, float64."""
    _rosenbrock_matches_cpu("float64", 3)


def test_rosenbrock_float32_matches_cpu():
    """The same over 2 steps in float32."""
    _rosenbrock_matches_cpu("float32", 2)


# ---- a dilute lattice with wall layers: cheap cases ------------------------------

def lattice(seed=0):
    """64 particles, phi = 0.05, on a jittered 4x4x4 lattice (spacing h/4 ~ 4.4 a).

    The bottom layer sits at y = 0.9999 a and the top layer at h - 0.9999 a,
    free, so the first corrector pins them; particle 0 is already pinned to
    the bottom (y = a) and particle 63 to the top (y = h - a).
    """
    p = make_params({"N": 64, "phi": 0.05, "shear_rate": 500.0})
    h = p.h / p.a
    rng = np.random.default_rng(seed)
    g = (np.arange(4) + 0.5) * h / 4
    ly = np.array([0.9999, 1 + (h - 2) / 3, 1 + 2 * (h - 2) / 3, h - 0.9999])
    pos = np.array([[x, y, z] for y in ly for x in g for z in g], np.float64)
    pos[:, [0, 2]] += rng.uniform(-0.3, 0.3, (64, 2))
    pos[16:48, 1] += rng.uniform(-0.3, 0.3, 32)
    pinned = np.zeros(64, np.int8)
    pos[0, 1], pinned[0] = 1.0, -1
    pos[63, 1], pinned[63] = h - 1.0, 1
    return p, pos, pinned


def brute_rows(pos, h, r_list):
    """Sorted j != i with r_ij < r_list (minimum image), and pairs too close to r_list to call."""
    d = minimum_image(pos[None, :, :] - pos[:, None, :], h)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    rows = [np.flatnonzero(r[i] < r_list) for i in range(len(pos))]
    unsure = {(i, j) for i, j in zip(*np.nonzero(np.abs(r - r_list) < 1e-9))}
    return rows, unsure


@pytest.mark.parametrize("n, phi, cutoff, seed", [
    (64, 0.05, 8.0, 0),   # 2 cells per side: periodic neighbour cells repeat
    (64, 0.05, 8.0, 1),
    (120, 0.1, 3.0, 2),   # 4 cells per side
    (200, 0.05, 2.5, 3),  # 8 cells per side
])
def test_neighbour_list_matches_brute_force(n, phi, cutoff, seed):
    p = make_params({"N": n, "phi": phi, "cutoff": cutoff, "contact": 2.0})
    h = p.h / p.a
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.uniform(0, h, n), rng.uniform(1, h - 1, n), rng.uniform(0, h, n)])
    pos[:4] = [[0.0, 1.0, 0.0], [np.nextafter(h, 0), h - 1, np.nextafter(h, 0)], [h / 2, 1.0, 0.0], [0.0, h - 1, h / 2]]
    nl = DeviceNeighbourList(n, cutoff, h, skin=0.5)
    nl.build(cuda.to_device(pos), make_consts(p, np.float64))
    start, index = nl.host_rows()
    rows, unsure = brute_rows(pos, h, nl.r_list)
    assert nl.reallocations == 0
    for i in range(n):
        got = index[start[i]:start[i + 1]]
        assert np.all(np.diff(got) > 0), f"row {i} not strictly ascending"
        want = rows[i]
        diff = set(got.tolist()) ^ set(want.tolist())
        assert all((i, j) in unsure for j in diff), (i, sorted(diff))
    assert nl.longest_row == int(np.diff(start).max())


@pytest.mark.parametrize("method", ["bitonic", "insertion"])
def test_row_sort(method):
    """Both row sorts give np.sort of every row and leave the rest of the column alone."""
    from simcore.backends.cuda.cells import sort_list

    rng = np.random.default_rng(5)
    cnt = np.array([0, 1, 2, 3, 31, 32, 33, 64], np.int32)
    nbr = np.full((64, cnt.size), -7, np.int32)
    for i, c in enumerate(cnt):
        nbr[:c, i] = rng.choice(10**7, c, replace=False)
    d = cuda.to_device(nbr)
    sort_list(d, cuda.to_device(cnt), int(cnt.max()), method)
    out = d.copy_to_host()
    for i, c in enumerate(cnt):
        np.testing.assert_array_equal(out[:c, i], np.sort(nbr[:c, i]))
        assert (out[c:, i] == -7).all()


def test_device_memory_per_particle():
    from simcore.backends.cuda.backend import bytes_per_particle

    p, pos, pinned = lattice()
    for precision in ("float32", "float64"):
        be = CUDABackend(p, np.dtype(precision), pos, pinned)
        cells = 12 * be.nl.nc**3 + 8
        assert be.device_bytes() == p.N * bytes_per_particle(precision, be.nl.cap) + cells
    # multirate (the held far part, the near rows) and CG (four work arrays), after one step
    q = make_params({"N": p.N, "phi": p.phi, "far_every": 2, "r_split": 3.0, "dipole_solver": "cg",
                     "dipole_tolerance": 1e-8, "dipole_iterations": 50})
    be = CUDABackend(q, np.float64, pos, pinned)
    be.begin_step()
    assert be.near_capacity() > 0 and be.cg_work is not None
    cells = 12 * be.nl.nc**3 + 8
    blocks = 8 * be.cg_work["partial"].size  # one float64 per thread block
    assert be.device_bytes() == p.N * bytes_per_particle("float64", be.nl.cap, be.near_capacity(),
                                                         cg=True) + cells + blocks


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_chains_match_union_find(seed):
    """Device union-find: the labels and statistics of simcore.measure.metrics on random graphs."""
    from simcore.backends.cuda import chains

    rng = np.random.default_rng(seed)
    n = 150
    pairs = rng.integers(0, n, (120, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    pairs = np.concatenate([pairs, pairs[:5]])  # repeated pairs are harmless
    pinned = rng.choice(np.array([-1, 0, 0, 0, 1], np.int8), n)
    work = [cuda.device_array(n, t) for t in (np.int32, np.int32, np.int8, np.int8)]
    got = chains.statistics(cuda.to_device(pairs.astype(np.int32)), len(pairs), cuda.to_device(pinned),
                            *work, cuda.device_array(chains.RESULT_SIZE))
    labels = chain_labels(n, np.sort(pairs, axis=1).astype(np.int64))
    want = (*chain_statistics(labels, pinned), int((pinned > 0).sum()), int((pinned < 0).sum()))
    assert got == want
    parent = work[0].copy_to_host()
    roots = np.arange(n)
    for _ in range(n):
        roots = parent[roots]
    np.testing.assert_array_equal(roots, labels)


def test_overflow_reallocates():
    p, pos, pinned = lattice()
    h = p.h / p.a
    nl = DeviceNeighbourList(p.N, p.cutoff, h, capacity=2)
    nl.build(cuda.to_device(pos), make_consts(p, np.float64))
    assert nl.reallocations == 1
    assert nl.cap >= nl.longest_row > 2
    start, index = nl.host_rows()
    rows, _ = brute_rows(pos, h, nl.r_list)
    for i in range(p.N):
        np.testing.assert_array_equal(index[start[i]:start[i + 1]], rows[i])
    # a run that starts too small ends with the same numbers as one that does not
    small = CUDABackend(p, np.float64, pos.copy(), pinned.copy(), capacity=4)
    big = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
    for be in (small, big):
        be.begin_step()
        be.finish_step()
    assert small.nl.reallocations >= 1 and big.nl.reallocations == 0
    np.testing.assert_array_equal(small.state()[0], big.state()[0])


def test_pinning():
    p, pos, pinned = lattice()
    h = p.h / p.a
    cg = make_consts(p, np.float64)
    cpu = CPUBackend(p, np.float64, pos.copy(), pinned.copy())
    gpu = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
    x_prev = pos.copy()
    for step in range(2):
        for be in (cpu, gpu):
            be.begin_step()
            be.finish_step()
        xg, pg = gpu.state()
        xc, pc = cpu.state()
        np.testing.assert_array_equal(pg, pc)
        assert np.abs(folded(xg - xc, h)).max() <= 1e-12
        assert (pg[:16] == -1).all() and (xg[:16, 1] == 1.0).all()
        assert (pg[48:] == 1).all() and (xg[48:, 1] == h - 1.0).all()
        assert (pg[16:48] == 0).all()
        np.testing.assert_array_equal(xg[0], pos[0])  # bottom-pinned from the start: at rest
        # top-pinned from the start: x += dt (v1 + v2) / 2 with v = gamma h, wrapped
        x_top = x_prev[63, 0] + cg.half * cg.dt * (cg.gamma * cg.h + cg.gamma * cg.h)
        assert xg[63, 0] == (x_top - h if x_top >= h else x_top)
        assert xg[63, 1] == pos[63, 1] and xg[63, 2] == pos[63, 2]
        x_prev = xg.copy()


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_plate_force_reduction(precision):
    p, pos, pinned = lattice()
    gpu = CUDABackend(p, np.dtype(precision), pos, pinned)
    gpu.begin_step()
    gpu.finish_step()  # pins both wall layers
    gpu.begin_step()
    pin = gpu.state()[1]
    fx = gpu.forces()[:, 0]
    top, bottom = gpu.plate_forces()
    assert top == pytest.approx(fx[pin > 0].sum(), rel=1e-12, abs=1e-300)
    assert bottom == pytest.approx(fx[pin < 0].sum(), rel=1e-12, abs=1e-300)
    # known values across several blocks: F_x = i + 1
    synth = np.zeros((3, p.N), np.dtype(precision))
    synth[0] = np.arange(1, p.N + 1)
    gpu.force = cuda.to_device(synth)  # the reduction reads the device forces (3, N)
    top, bottom = gpu.plate_forces()
    assert top == float(synth[0][pin > 0].sum()) and bottom == float(synth[0][pin < 0].sum())
    assert top == sum(range(49, 65)) and bottom == sum(range(1, 17))
    # the virial and normal sums of the same synthetic forces, F_y = 2 (i + 1)
    synth[1] = 2 * synth[0]
    gpu.force = cuda.to_device(synth)
    y = gpu.state()[0][:, 1]
    s_top, s_bottom, s_top_y, s_virial = gpu.stress_sums()
    assert (s_top, s_bottom) == (top, bottom)
    assert s_top_y == 2 * top
    assert s_virial == pytest.approx(float(np.sum(y * synth[0])), rel=1e-13)
    # and the device's sums of the real forces equal the host's (only the order of the sums differs)
    gpu.begin_step()
    x, pin_now = gpu.state()
    assert rel_err(gpu.stress_sums(), force_sums(gpu.forces(), x, pin_now)) <= 1e-10


def test_force_convention_is_a_change_of_units():
    """force_convention paper at H0 is si at H0 sqrt(4 pi) (tests/simcore/test_force_convention.py
    derives why), on the cuda backend: 12 steps of the 64-particle lattice, float64."""
    import math

    p0, pos, pinned = lattice(seed=4)
    base = {"N": p0.N, "phi": p0.phi, "shear_rate": p0.shear_rate}
    runs = {}
    for name, cfg in (("paper", {"force_convention": "paper"}), ("si", {"H0": 1.0e5 * math.sqrt(4 * math.pi)})):
        p = make_params({**base, **cfg})
        gpu = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
        for _ in range(12):
            gpu.begin_step()
            gpu.finish_step()
        gpu.begin_step()
        runs[name] = (p, gpu.state()[0].copy(), sample(p, gpu), gpu.moments())
    (pp, xp, sp, mp), (_, xs, ss, ms) = runs["paper"], runs["si"]
    h = pp.h / pp.a
    assert np.abs(folded(xp - xs, h)).max() <= 1e-10
    assert np.abs(folded(xp - pos, h)).max() > 1e-3  # it moved
    for key in ("stress", "stress_bottom", "stress_bulk", "stress_normal"):
        assert sp[key] == pytest.approx(ss[key], rel=1e-9, abs=1e-300), key
    assert sp["stress"] != 0 and sp["stress_bulk"] != 0
    assert rel_err(mp, ms) <= 1e-12  # kernel units: the same moments [m0]


@pytest.mark.parametrize("cfg", [
    {"moment_init": "warm"},
    {"dipole_model": "fixed"},
    {"dipole_iterations": 1},
    {"repulsion_cutoff": 3.0},
    {"repulsion_cutoff": 8.0},
    {"repulsion_Q": "paper_eq15"},
    {"dipole_tolerance": 1e-8, "dipole_iterations": 50},
    {"dipole_solver": "cg", "dipole_tolerance": 1e-10, "dipole_iterations": 100},
    {"far_every": 2, "r_split": 3.0, "dipole_tolerance": 1e-8, "dipole_iterations": 50},
    {"far_every": 2, "r_split": 3.0, "dipole_solver": "cg", "dipole_tolerance": 1e-10, "dipole_iterations": 100,
     "moment_init": "warm"},
])
def test_options_match_cpu(cfg):
    p0, pos, pinned = lattice(seed=1)
    p = make_params({**{k: getattr(p0, k) for k in ("N", "phi", "shear_rate")}, **cfg})
    h = p.h / p.a
    cpu = CPUBackend(p, np.float64, pos.copy(), pinned.copy())
    gpu = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
    for _ in range(2):
        cpu.begin_step()
        gpu.begin_step()
        assert rel_err(gpu.moments(), cpu.moments()) <= F64["moments"]
        assert rel_err(gpu.forces(), cpu.forces()) <= F64["forces"]
        assert gpu.sweeps == cpu.sweeps  # the same sweeps or CG products
        cpu.finish_step()
        gpu.finish_step()
    assert np.abs(folded(gpu.state()[0] - cpu.state()[0], h)).max() <= 1e-12
    assert rel_err(gpu.moments(), cpu.moments()) <= F64["moments"]


def _through_a_checkpoint(be):
    """``be.checkpoint_state()`` after a round trip through the checkpoint file's arrays."""
    state = {"key": "k", "numerics_id": "n", "step": be.step_index, "backend_name": "cuda",
             "precision": be.dtype.name, "builds": [("b", 0, "v")], "backend": be.checkpoint_state(),
             "replay": None, "samples": [], "frames": []}
    return unpack(pack(state))["backend"]


@pytest.mark.parametrize("cfg", [
    {"moment_init": "cold"},
    {"moment_init": "warm"},
    # a checkpoint between two far evaluations carries the held far part and the near rows
    {"moment_init": "warm", "dipole_iterations": 1, "far_every": 3, "r_split": 3.0},
])
def test_resume_is_bit_identical(cfg):
    """A run rebuilt from checkpoint_state() (what the runner checkpoints)
    continues bit for bit: sorted rows make the sums independent of the list."""
    p0, pos, pinned = lattice(seed=2)
    p = make_params({"N": p0.N, "phi": p0.phi, "shear_rate": p0.shear_rate, **cfg})
    whole = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
    part = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
    for be, n in ((whole, 4), (part, 4)):
        for _ in range(n):
            be.begin_step()
            be.finish_step()
    resumed = CUDABackend.restore(p, np.float64, _through_a_checkpoint(part))
    resumed.step_index = part.step_index
    if p.far_every > 1:
        assert resumed.far["step"] == 3 and resumed.far["h_far"].copy_to_host().any()
    for be in (whole, resumed):
        for _ in range(3):
            be.begin_step()
            be.finish_step()
    assert resumed.nl.builds >= 1
    np.testing.assert_array_equal(resumed.state()[0], whole.state()[0])
    np.testing.assert_array_equal(resumed.moments(), whole.moments())
    if p.far_every > 1:
        assert whole.far["step"] == resumed.far["step"] == 6


def test_far_evaluation_comes_early():
    """A particle farther from the list's reference than (R_c + skin - contact) / 2 makes
    the next evaluation a far one, as on the CPU."""
    p0, pos, pinned = lattice(seed=1)
    p = make_params({"N": p0.N, "phi": p0.phi, "shear_rate": p0.shear_rate, "far_every": 5, "r_split": 3.0})
    runs = {}
    for lim2 in (None, 0.0):
        be = CUDABackend(p, np.float64, pos.copy(), pinned.copy())
        if lim2 is not None:
            be.far_lim2 = lim2  # any motion counts as too far
        steps = []
        for _ in range(3):
            be.begin_step()
            steps.append(be.far["step"])
            be.finish_step()
        runs[lim2] = steps
    assert runs[None] == [0, 0, 0] and runs[0.0] == [0, 1, 2]
    cpu = CPUBackend(p, np.float64, pos.copy(), pinned.copy())
    cpu.begin_step()
    cpu.finish_step()
    assert not cpu._far_due()
    cpu.nl.ref[7, 0] += 0.5 * (cpu.nl.r_list - p.contact) + 0.01
    assert cpu._far_due()


def _failure(be_cls, p, pos, pinned, steps=2):
    be = be_cls(p, np.float64, pos, pinned)
    with pytest.raises(SimulationError) as info:
        for _ in range(steps):
            be.begin_step()
            be.finish_step()
    return info.value


@pytest.mark.parametrize("model", ["mutual", "fixed"])
def test_errors_match_cpu(model):
    """Same step, particle and cause as the CPU: diverging sweeps or r < a, and NaN."""
    p0, pos, pinned = lattice()
    p = make_params({"N": p0.N, "phi": p0.phi, "shear_rate": p0.shear_rate, "dipole_model": model})
    close = pos.copy()
    close[21] = close[22] + [0.0, 0.9, 0.0]  # r = 0.9 a along the field
    nan = pos.copy()
    nan[30, 2] = np.nan
    for bad in (close, nan):
        e_cpu = _failure(CPUBackend, p, bad.copy(), pinned.copy())
        e_gpu = _failure(CUDABackend, p, bad.copy(), pinned.copy())
        assert (e_gpu.step, e_gpu.particle) == (e_cpu.step, e_cpu.particle), (str(e_gpu), str(e_cpu))
        assert e_gpu.reason.split("(")[0] == e_cpu.reason.split("(")[0], (str(e_gpu), str(e_cpu))


def dense_chain():
    """A line of 12 particles 1.2a apart along the field: beta T has spectral radius > 1.

    The last one is 1.3a from its neighbour, so that no two particles change alike
    (the worst particle of a diverging sweep is then not a tie)."""
    cfg = {"N": 12, "phi": 0.002}
    h = make_params(cfg).h / make_params(cfg).a
    pos = np.zeros((12, 3)) + h / 2
    pos[:, 1] = h / 2 + 1.2 * (np.arange(12) - 5.5)
    pos[-1, 1] += 0.1
    return pos, cfg


@pytest.mark.parametrize("cfg, reason", [
    ({"dipole_solver": "cg", "dipole_tolerance": 1e-10, "dipole_iterations": 100}, "not positive definite"),
    ({"dipole_tolerance": 1e-10, "dipole_iterations": 100}, "diverge"),
    ({"dipole_iterations": 4}, "diverge"),
])
def test_solver_errors_match_cpu(cfg, reason):
    pos, base = dense_chain()
    p = make_params({**base, **cfg})
    pinned = np.zeros(p.N, np.int8)
    e_cpu = _failure(CPUBackend, p, pos.copy(), pinned.copy())
    e_gpu = _failure(CUDABackend, p, pos.copy(), pinned.copy())
    assert reason in e_cpu.reason
    assert (e_gpu.step, e_gpu.particle, e_gpu.reason) == (e_cpu.step, e_cpu.particle, e_cpu.reason)


def test_tolerance_not_reached_matches_cpu():
    p0, pos, pinned = lattice()
    for cfg in ({"dipole_tolerance": 1e-14, "dipole_iterations": 3},
                {"dipole_solver": "cg", "dipole_tolerance": 1e-14, "dipole_iterations": 2}):
        p = make_params({"N": p0.N, "phi": p0.phi, "shear_rate": p0.shear_rate, **cfg})
        e_cpu = _failure(CPUBackend, p, pos.copy(), pinned.copy())
        e_gpu = _failure(CUDABackend, p, pos.copy(), pinned.copy())
        assert "did not reach" in e_cpu.reason
        assert (e_gpu.step, e_gpu.particle) == (e_cpu.step, e_cpu.particle)
        assert e_gpu.reason.split("(")[0] == e_cpu.reason.split("(")[0]


def test_runner_records_cuda_and_matches_cpu():
    p, pos, pinned = lattice()
    s = Scales(p)
    cfg = {"N": p.N, "phi": p.phi, "shear_rate": p.shear_rate, "t_end": 3 * p.dt, "metrics_every": 1,
           "snapshot_every": 1, "precision": "float64"}
    ds_cpu = simcore.run({**cfg, "backend": "cpu"}, (pos * s.length, pinned), progress=False)
    ds_gpu = simcore.run({**cfg, "backend": "cuda"}, (pos * s.length, pinned), progress=False)
    assert ds_gpu.attrs["backend"] == "cuda" and ds_gpu.attrs["precision"] == "float64"
    assert ds_gpu.attrs["device"] == "numba CUDA simulator"
    assert "cuda_unavailable_reason" not in ds_gpu.attrs
    assert ds_gpu.sizes["frame"] == 4
    for name, q in (("position", "heun_step"), ("moment", "moments"), ("stress", "plate_forces"),
                    ("stress_bottom", "plate_forces"), ("stress_bulk", "plate_forces"),
                    ("stress_normal", "plate_forces"), ("profile_stress", "plate_forces"), ("gap_y", "heun_step")):
        assert rel_err(ds_gpu[name].values, ds_cpu[name].values) <= F64[q], name
    np.testing.assert_allclose(ds_gpu["profile_velocity_x"].values, ds_cpu["profile_velocity_x"].values,
                               rtol=F64["forces"], equal_nan=True)  # NaN: bins the lattice leaves empty
    for name in ("pinned", "c", "n_chains", "n_spanning", "n_pinned_top", "n_pinned_bottom", "L",
                 "profile_particles"):
        np.testing.assert_array_equal(ds_gpu[name].values, ds_cpu[name].values, err_msg=name)
    assert (ds_gpu.stress.values[1:] != 0).all()
    ds_auto = simcore.run({**cfg, "t_end": p.dt, "precision": "auto", "backend": "auto"},
                          (pos * s.length, pinned), progress=False)
    assert ds_auto.attrs["backend"] == "cuda" and ds_auto.attrs["precision"] == "float32"


def test_contacts_are_searched_once_per_step(monkeypatch):
    """With ``topology: off`` a step's sample (chain counts, on the device) and its frame (the
    contact pairs of the size histogram) share one contact search; each step searches anew."""
    import simcore.backends.cuda.backend as cuda_backend

    p, pos, pinned = lattice()
    s = Scales(p)
    launches = []
    real = cuda_backend.contact_count

    class Counting:
        def __getitem__(self, launch):
            launches.append(launch)
            return real[launch]

    monkeypatch.setattr(cuda_backend, "contact_count", Counting())
    cfg = {"N": p.N, "phi": p.phi, "shear_rate": p.shear_rate, "t_end": 2 * p.dt, "metrics_every": 1,
           "snapshot_every": 1, "topology": "off", "precision": "float64"}
    ds_gpu = simcore.run({**cfg, "backend": "cuda"}, (pos * s.length, pinned), progress=False)
    assert ds_gpu.sizes["frame"] == 3 and ds_gpu.sizes["time"] == 3
    assert len(launches) == 3  # steps 0, 1, 2; 6 when the frame searched again
    ds_cpu = simcore.run({**cfg, "backend": "cpu"}, (pos * s.length, pinned), progress=False)
    for name in ("c", "n_chains", "chain_count", "chain_particles"):
        np.testing.assert_array_equal(ds_gpu[name].values, ds_cpu[name].values, err_msg=name)


@pytest.mark.parametrize("cfg", [{}, {"dipole_model": "fixed"}, {"moment_init": "warm"}])
def test_evaluate_matches_cpu(cfg):
    """simcore.evaluate on the cuda backend: the same SI evaluation as on the cpu."""
    p, pos, pinned = lattice(seed=3)
    s = Scales(p)
    base = {"N": p.N, "phi": p.phi, "shear_rate": p.shear_rate, "precision": "float64", **cfg}
    warm = np.zeros((p.N, 3))
    warm[:, 1] = 1.01 * s.moment  # a warm start, read only when moment_init is warm
    ev = {b: simcore.evaluate({**base, "backend": b}, pos * s.length, pinned, warm) for b in ("cpu", "cuda")}
    cpu, gpu = ev["cpu"], ev["cuda"]
    assert (cpu.backend, gpu.backend) == ("cpu", "cuda")
    assert gpu.forces.shape == gpu.moments.shape == (p.N, 3)
    assert rel_err(gpu.forces, cpu.forces) <= F64["forces"]
    assert rel_err(gpu.moments, cpu.moments) <= F64["moments"]
    assert plate_force_error(gpu.plate_forces, cpu.plate_forces, cpu.forces[:, 0], pinned) <= F64["plate_forces"]
    np.testing.assert_array_equal(gpu.contacts, cpu.contacts)
    assert gpu.sweeps == cpu.sweeps
    assert gpu.residual == pytest.approx(cpu.residual, rel=1e-9)


def test_bench_script(tmp_path, capsys):
    """simcore bench --backend cuda: the check (simcore.testing's cases) passes, then the table."""
    from simcore.benchcli import main
    from simcore.testing import QUANTITIES

    out = tmp_path / "bench.csv"
    args = argparse.Namespace(backend="cuda", N=[250], steps=1, repeats=1, precision=None, out=str(out))
    assert main(args) == 0
    printed = capsys.readouterr().out
    for precision in ("float64", "float32"):
        line = next(x for x in printed.splitlines() if x.startswith(f"check N=250 {precision}: "))
        assert all(f"{q} " in line for q in QUANTITIES) and line.endswith("OK"), line
    with out.open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    assert reader.fieldnames == [
        "N", "h_mm", "backend", "precision", "seconds_per_step", "min", "max", "pairs_in_cutoff",
        "pairs_per_second", "neighbour_list_rebuilds", "neighbour_capacity", "device_MB", "bytes_per_particle",
        "sample_host_chains_s", "sample_device_chains_s", "paper_gtx480_s", "speedup_vs_gtx480", "steps",
        "repeats", "device"]
    assert len(rows) == 1
    r = rows[0]
    assert r["N"] == "250" and r["device"] == "numba CUDA simulator" and r["precision"] == "float32"
    assert float(r["seconds_per_step"]) > 0 and int(r["pairs_in_cutoff"]) > 0
