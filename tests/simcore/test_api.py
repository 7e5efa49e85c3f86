"""The public API: simcore.evaluate against the brute-force reference, the
backend interface, SimulationError's fields, the timers, the atomic writers
and the minimum image."""

import os
import pickle
from pathlib import Path

import numpy as np
import pytest

import reference
import simcore
from helpers import random_positions
from simcore.backends.interface import Backend
from simcore.bench import StepTimer, time_evaluations, time_steps
from simcore.backends.cpu.backend import CPUBackend
from simcore.model.geometry import minimum_image
from simcore.model.params import make_params


@pytest.fixture(scope="module")
def state300():
    cfg = {"N": 300, "shear_rate": 500.0, "repulsion_cutoff": 8.0, "backend": "cpu"}
    p = make_params(cfg)
    pos = random_positions(p, seed=4) * p.a
    pinned = np.zeros(p.N, np.int8)
    pinned[:20], pinned[-20:] = -1, 1  # some pinned particles, for the plate forces
    return cfg, p, pos, pinned


def brute_contacts(pos, h, r):
    d = minimum_image(pos[:, None, :] - pos[None, :, :], h)
    i, j = np.nonzero(np.triu((d**2).sum(-1) < r * r, 1))
    return np.stack([i, j], axis=1)


def test_evaluate_matches_the_brute_force_reference(state300):
    cfg, p, pos, pinned = state300
    ev = simcore.evaluate(cfg, pos, pinned)
    m = reference.moments(p, pos, 3)
    f = reference.forces(p, pos, m)
    assert ev.backend == "cpu" and ev.sweeps == 3
    assert ev.forces.shape == ev.moments.shape == (p.N, 3)
    np.testing.assert_allclose(ev.moments, m, rtol=1e-12, atol=1e-12 * p.m0)
    assert np.abs(ev.forces - f).max() <= 1e-10 * np.abs(f).max()
    top, bottom = ev.plate_forces
    assert top == pytest.approx(f[pinned > 0, 0].sum(), rel=1e-9, abs=1e-12 * np.abs(f).max())
    assert bottom == pytest.approx(f[pinned < 0, 0].sum(), rel=1e-9, abs=1e-12 * np.abs(f).max())
    np.testing.assert_array_equal(ev.contacts, brute_contacts(pos, p.h, p.contact * p.a))
    # residual ||C_p H0 - (I - C_p T) m|| / ||C_p H0||: one more reference sweep gives C_p H0 + C_p T m
    r = reference.moments(p, pos, 1, m_start=m) - m
    assert ev.residual == pytest.approx(np.linalg.norm(r) / (p.m0 * np.sqrt(p.N)), rel=1e-9)
    assert 1e-4 < ev.residual < 0.2  # three sweeps are not converged


def test_converged_moments_have_a_vanishing_residual(state300):
    cfg, p, pos, pinned = state300
    ev = simcore.evaluate(dict(cfg, dipole_solver="cg", dipole_tolerance=1e-12, dipole_iterations=200), pos, pinned)
    assert ev.residual < 1e-11 and 3 < ev.sweeps < 200


def test_evaluate_starts_warm_from_the_given_moments(state300):
    cfg, p, pos, pinned = state300
    m2 = reference.moments(p, pos, 2)
    ev = simcore.evaluate(dict(cfg, moment_init="warm", dipole_iterations=1), pos, pinned, moments=m2)
    np.testing.assert_allclose(ev.moments, reference.moments(p, pos, 3), rtol=1e-12, atol=1e-12 * p.m0)
    cold = simcore.evaluate(dict(cfg, dipole_iterations=1), pos, pinned, moments=m2)  # cold ignores them
    np.testing.assert_allclose(cold.moments, reference.moments(p, pos, 1), rtol=1e-12, atol=1e-12 * p.m0)


def test_evaluate_refuses_wrong_shapes(state300):
    cfg, p, pos, pinned = state300
    with pytest.raises(simcore.ConfigError) as e:
        simcore.evaluate(cfg, pos[:10], pinned)
    assert e.value.key == "positions"


def test_evaluate_reports_a_pair_closer_than_a_radius(state300):
    cfg, p, pos, pinned = state300
    bad = pos.copy()
    bad[5] = bad[9] + [0.0, 0.8 * p.a, 0.0]
    with pytest.raises(simcore.SimulationError) as e:
        simcore.evaluate(dict(cfg, dipole_model="fixed"), bad, pinned)  # mutual sweeps would diverge first
    assert (e.value.step, e.value.particle) == (0, 5)
    assert e.value.reason.startswith("particles 5 and 9 are 0.8000 a apart")


def test_simulation_error_fields():
    e = simcore.SimulationError(12, 7, "non-finite force")
    assert (e.step, e.particle, e.reason) == (12, 7, "non-finite force")
    assert str(e) == "step 12, particle 7: non-finite force"
    assert str(simcore.SimulationError(3, None, "x")) == "step 3: x"
    back = pickle.loads(pickle.dumps(e))
    assert (back.step, back.particle, back.reason) == (12, 7, "non-finite force")


def _public(cls):
    return {n for n in dir(cls) if not n.startswith("_") and callable(getattr(cls, n))}


def test_both_backends_implement_the_interface():
    from simcore.backends.cuda.backend import CUDABackend

    for cls in (CPUBackend, CUDABackend):
        assert issubclass(cls, Backend) and not cls.__abstractmethods__, cls
    interface = _public(Backend)
    assert interface <= _public(CPUBackend) and interface <= _public(CUDABackend)
    assert {"begin_step", "finish_step", "moments", "forces", "plate_forces", "contact_pairs", "chain_counts",
            "state", "sweep", "checkpoint_state", "restore", "dipole_residual", "supports"} <= interface
    for cls in (CPUBackend, CUDABackend):  # both run every option of docs/MODEL.md
        for cfg in ({}, {"far_every": 8, "r_split": 4.0}, {"dipole_solver": "cg", "dipole_tolerance": 1e-8},
                    {"dipole_tolerance": 1e-6, "dipole_iterations": 10}, {"precision": "float32"}):
            assert cls.supports(make_params(cfg)) == [], (cls, cfg)


class _NoMultirate:
    """A stand-in backend that cannot run the multirate far field."""

    @classmethod
    def supports(cls, p):
        return [f"far_every={p.far_every}: not here"] if p.far_every > 1 else []


def test_auto_takes_the_first_backend_that_is_available_and_supports_the_config(monkeypatch):
    from simcore.backends import registry as backends

    monkeypatch.setattr(backends, "available", lambda name: (True, ""))  # as on a GPU machine
    monkeypatch.setattr(backends, "backend_class", lambda name: _NoMultirate if name == "cuda" else CPUBackend)
    assert backends.select(make_params({})) == ("cuda", {})
    sel = backends.select(make_params({"far_every": 8}))
    assert sel.name == "cpu" and sel.attrs() == {"cuda_unsupported_reason": "far_every=8: not here"}
    with pytest.raises(simcore.ConfigError, match="cuda backend cannot run this config: far_every=8") as e:
        backends.select(make_params({"far_every": 8, "backend": "cuda"}))
    assert e.value.key == "backend"
    ds = simcore.run({"N": 300, "far_every": 8, "t_end": 5e-8, "dt": 5e-8}, progress=False)
    assert ds.attrs["backend"] == "cpu" and ds.attrs["cuda_unsupported_reason"] == "far_every=8: not here"
    assert "cuda_unavailable_reason" not in ds.attrs


def test_auto_records_why_cuda_is_unavailable(monkeypatch):
    from simcore.backends import registry as backends

    monkeypatch.setattr(backends, "available", lambda name: (name == "cpu", "" if name == "cpu" else "no GPU here"))
    sel = backends.select(make_params({}))
    assert sel == ("cpu", {"cuda": ("unavailable", "no GPU here")})
    assert sel.attrs() == {"cuda_unavailable_reason": "no GPU here"}
    with pytest.raises(simcore.ConfigError, match="cuda requested but unavailable: no GPU here"):
        backends.select(make_params({"backend": "cuda"}))


def test_step_timer_counts_the_sweeps_per_evaluation():
    cfg = {"N": 300, "backend": "cpu", "dt": 1e-7}
    timer = StepTimer(cfg, warmup=1)
    seconds, products = timer.block(2)
    assert seconds > 0 and products == 3  # the paper's 3 sweeps per evaluation
    med, per_block, be = time_steps(cfg, steps=1, repeats=3, warmup=1)
    assert len(per_block) == 3 and med == sorted(per_block)[1] and be.step_index == 4
    pos, pinned = simcore.random_state(cfg)
    sec, be = time_evaluations(cfg, pos, pinned, 2)
    assert sec > 0 and be.sweeps == 9  # the first evaluation and two timed ones


def test_minimum_image():
    h = 10.0
    d = np.array([[6.0, 6.0, -6.0], [4.0, -9.0, 14.0], [-5.1, 0.0, 5.1]])
    np.testing.assert_allclose(minimum_image(d, h), [[-4.0, 6.0, 4.0], [4.0, -9.0, 4.0], [4.9, 0.0, -4.9]])
    assert d[0, 0] == 6.0  # the input is not changed


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_atomic_output_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.nc"
    with pytest.raises(RuntimeError):
        with simcore.atomic_output(str(target)) as tmp:
            Path(tmp).write_text("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    with simcore.atomic_output(str(target)) as tmp:
        Path(tmp).write_text("whole")
    assert target.read_text() == "whole"
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def test_write_csv_round_trip(tmp_path):
    path = tmp_path / "sub" / "t.csv"
    simcore.write_csv(str(path), [{"a": 1, "b": "x"}, {"a": 2.5, "b": ""}])
    assert simcore.read_csv(str(path)) == [{"a": "1", "b": "x"}, {"a": "2.5", "b": ""}]
    with pytest.raises(ValueError, match="no rows"):
        simcore.write_csv(str(tmp_path / "empty.csv"), [])
    assert not (tmp_path / "empty.csv").exists()


def test_a_step_fetches_its_contacts_once_for_sample_and_frame(monkeypatch):
    """With the topology on, a step that writes both a sample and a frame takes the contact pairs
    from the backend once, and the run's values are those of a fetch per use."""
    from simcore.runs import runner

    cfg = {"N": 300, "t_end": 4 * 5e-8, "metrics_every": 2, "snapshot_every": 2, "topology": "on"}
    calls = []
    original = CPUBackend.contact_pairs

    def counted(self):
        calls.append(self.step_index)
        return original(self)

    monkeypatch.setattr(CPUBackend, "contact_pairs", counted)
    ds = simcore.run(cfg)
    assert calls == [0, 2, 4]  # the steps with a sample and a frame, once each
    monkeypatch.setattr(runner, "_once", lambda fetch: fetch)  # a fetch per use, as before
    calls.clear()
    again = simcore.run(cfg)
    assert calls == [0, 0, 2, 2, 4, 4]
    compared = [name for name in ds.data_vars if {"time", "frame"} & set(ds[name].dims)]
    assert {"c_over_c0", "n_load_paths", "position", "chain_count"} <= set(compared)
    for name in compared:
        np.testing.assert_array_equal(ds[name].values, again[name].values, err_msg=name)
