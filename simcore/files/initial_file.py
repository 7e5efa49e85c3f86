"""Reading an initial state for a run: a netCDF state or the last frame of an AMBER
trajectory (``simcore run --initial``, :func:`simcore.run`'s ``initial``), checked
against the run before any work. Kept apart from :mod:`simcore.files.io` (the run file)
and :mod:`simcore.files.export` (the trajectories), which both it reads, so that neither
of those imports the other.
"""

from __future__ import annotations

import os

import numpy as np
import xarray as xr

from .export import is_trajectory, read_trajectory_frame
from ..model.params import ConfigError


def read_initial(path: str, p) -> tuple[np.ndarray, np.ndarray]:
    """Read an initial state: ``position`` (particle, axis) [m], optional ``pinned``.

    Returns (positions (N, 3) [m] with x, z wrapped into [0, h), pinned (N,) int8).
    Raises ConfigError naming ``initial`` when the file does not fit run ``p``.
    """
    key = "initial"
    if not os.path.exists(path):
        raise ConfigError(key, f"no such file: {path}")
    if is_trajectory(path):  # an AMBER trajectory (simcore export): its last frame
        return _initial_from_trajectory(path, p)
    try:
        ds = xr.open_dataset(path, engine="netcdf4")
    except Exception as e:  # noqa: BLE001 - any unreadable file is bad input
        raise ConfigError(key, f"cannot read {path} as netCDF: {e}") from None
    with ds:
        if "position" not in ds.variables:
            raise ConfigError(key, f"{path} has no variable 'position' (particle, axis) [m]")
        pos = np.asarray(ds["position"].values, np.float64)
        if pos.shape != (p.N, 3):
            raise ConfigError(key, f"'position' has shape {pos.shape}, expected (N, 3) = ({p.N}, 3)")
        pinned = np.zeros(p.N, np.int8)
        if "pinned" in ds.variables:
            raw = np.asarray(ds["pinned"].values)
            if raw.shape != (p.N,):
                raise ConfigError(key, f"'pinned' has shape {raw.shape}, expected (N,) = ({p.N},)")
            if not np.isin(raw, (-1, 0, 1)).all():
                raise ConfigError(key, "'pinned' may hold only -1, 0 and +1")
            pinned = raw.astype(np.int8)
    return _checked_initial(pos, pinned, p)


def _initial_from_trajectory(path: str, p) -> tuple[np.ndarray, np.ndarray]:
    """The last frame of an AMBER trajectory, in SI, checked as any initial state."""
    key = "initial"
    pos, raw, h = read_trajectory_frame(path, -1)
    if pos.shape != (p.N, 3):
        raise ConfigError(key, f"'coordinates' has {pos.shape[0]} atoms, expected N = {p.N}")
    if h is not None and not np.isclose(h, p.h, rtol=1e-6, atol=0):
        raise ConfigError(key, f"{path}: cell length {h:.7g} m differs from this run's h = {p.h:.7g} m")
    pinned = np.zeros(p.N, np.int8)
    if raw is not None:
        if not np.isin(raw, (-1, 0, 1)).all():
            raise ConfigError(key, "'pinned' may hold only -1, 0 and +1")
        pinned = raw.astype(np.int8)
    # float32 angstroms move a particle by up to ~1e-7 h: one just outside a wall goes onto it
    y, tol = pos[:, 1], 1e-6 * p.h
    y[(y < 0) & (y > -tol)] = 0.0
    y[(y > p.h) & (y < p.h + tol)] = p.h
    return _checked_initial(pos, pinned, p)


def _checked_initial(pos, pinned, p):
    key = "initial"
    if not np.isfinite(pos).all():
        raise ConfigError(key, "'position' holds non-finite values")
    h = p.h
    if (pos[:, 1] < 0).any() or (pos[:, 1] > h).any():
        raise ConfigError(key, f"'position' y must lie in [0, h] = [0, {h:.6g}] m")
    pos[:, 0] = np.mod(pos[:, 0], h)
    pos[:, 2] = np.mod(pos[:, 2], h)
    return pos, pinned
