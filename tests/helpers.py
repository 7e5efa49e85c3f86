"""Shared helpers of the tests: small systems (the error measure is simcore.testing.rel_err), and the
netCDF conventions every written file keeps."""

import netCDF4
import numpy as np

import simcore

from simcore.backends.cpu.backend import CPUBackend
from simcore.model.params import make_params
from simcore.model.units import make_consts


def backend_for(positions_a, dtype=np.float64, pinned=None, **cfg):
    """A CPU backend on given positions (N, 3) [a]; cfg overrides the defaults."""
    positions_a = np.asarray(positions_a, np.float64)
    cfg.setdefault("N", positions_a.shape[0])
    p = make_params(cfg)
    if pinned is None:
        pinned = np.zeros(p.N, np.int8)
    return CPUBackend(p, dtype, positions_a, pinned)


def random_positions(p, seed=0):
    """Random initial state of run p, in [a] (overlaps removed)."""
    from simcore.model.initial import random_state

    return random_state(p.__class__(**{**p.as_dict(), "seed": seed}), make_consts(p, np.float64))


def first_evaluation(be):
    """(moments (N, 3) [m0], forces (N, 3) [F_u]) of the backend's begin_step()."""
    be.begin_step()
    return be.moments(), be.forces()


def check_cf_file(path):
    """Assert the conventions on one file; returns the open netCDF4 Dataset's variable names."""
    with netCDF4.Dataset(path) as nc:
        assert nc.Conventions == "CF-1.10"
        names = set(nc.variables)
        for name, var in nc.variables.items():
            attrs = set(var.ncattrs())
            if name in nc.dimensions:  # a coordinate variable
                assert "_FillValue" not in attrs, f"{path}: coordinate {name} has a _FillValue"
            if "coordinates" in attrs:
                missing = set(var.coordinates.split()) - names
                assert not missing, f"{path}: {name}.coordinates names {missing}, absent from the file"
            if name == "pinned":
                assert list(var.flag_values) == [-1, 0, 1] and var.flag_values.dtype == np.int8
                assert var.flag_meanings.split() == ["pinned_bottom", "free", "pinned_top"]
        return names


def jittered_cube(half_side, jitter, seed=0):
    """8 particles on a cube of side 2 ``half_side`` [a], each moved by up to ``jitter`` [a], at the
    centre of a dilute box: positions (8, 3) [a] and the config (N, phi)."""
    cfg = {"N": 8, "phi": 0.006}
    p = make_params(cfg)
    g = p.h / p.a / 2 + np.array([-half_side, half_side])
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pos += np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape)
    return pos, cfg


def final_positions(pos_a, cfg, dt, t_end):
    """The positions [a] at ``t_end`` of a run from ``pos_a`` [a] (nothing pinned) with step ``dt``."""
    a = make_params(cfg).a
    ds = simcore.run({**cfg, "dt": dt, "t_end": t_end, "metrics_every": 10**6, "snapshot_every": 10**6},
                     initial=(pos_a * a, np.zeros(len(pos_a), np.int8)))
    return ds.position.isel(frame=-1).values / a
