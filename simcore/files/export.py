"""Trajectories in the AMBER NetCDF convention, which OVITO and MDAnalysis read.

    python -m simcore export RUN.nc --out TRAJ.nc

The AMBER convention (https://ambermd.org/netcdf/nctraj.xhtml) fixes names
and units: the run file's SI values are converted here and only here.

* global attributes: Conventions "AMBER", ConventionVersion "1.0",
  program "simcore", programVersion;
* dimensions: frame (unlimited), atom (N), spatial (3), cell_spatial (3),
  cell_angular (3), label (5);
* label variables: spatial "xyz", cell_spatial "abc", cell_angular
  "alpha", "beta", "gamma";
* per frame: time (frame) [picosecond] = t [s] * 1e12; coordinates
  (frame, atom, spatial) float32 [angstrom] = x [m] * 1e10; cell_lengths
  (frame, cell_spatial) [angstrom] = (h, h, h); cell_angles (frame,
  cell_angular) [degree] = (90, 90, 90);
* extra per-atom variables: moment (frame, atom, spatial) [A m2], pinned
  (frame, atom) int8 (flag_values -1 0 1, as in the run file), chain (frame, atom) int32: the
  particle's chain in that frame, chains numbered by decreasing size (ties:
  smallest member first), -1 for a particle in no chain. Chains are the
  connected components (>= 2 particles) of the pairs closer than contact*a
  (:func:`simcore.measure.metrics.contact_pairs`, :func:`simcore.measure.metrics.chain_labels`).

The box is orthogonal, periodic in x and z; y runs from the bottom wall
(y = 0) to the top wall (y = h), which a viewer shows as the cell's y faces.
"""

from __future__ import annotations

import os

import numpy as np

from .._version import __version__
from .atomic import atomic_output
from .io import PINNED_FLAGS
from ..measure.metrics import chain_labels, contact_pairs
from ..model.params import ConfigError

ANGSTROM = 1e-10  # m
PICOSECOND = 1e-12  # s
CONVENTIONS = "AMBER"
CONVENTION_VERSION = "1.0"


def chain_index(n: int, pairs: np.ndarray) -> np.ndarray:
    """Chain of each particle: (n,) int32, chains by decreasing size, -1 = in no chain.

    ``pairs`` (n_pairs, 2) contact pairs; components from simcore's union-find
    (:func:`simcore.measure.metrics.chain_labels`, labelled by their smallest member).
    """
    root = chain_labels(n, np.ascontiguousarray(pairs, dtype=np.int64))
    size = np.bincount(root, minlength=n)
    roots = np.nonzero(size >= 2)[0]  # ascending: ties keep the smallest member first
    order = roots[np.argsort(-size[roots], kind="stable")]
    number = np.full(n, -1, np.int32)
    number[order] = np.arange(len(order), dtype=np.int32)
    return number[root]


def _char_var(nc, name, dims, values):
    """A character variable: one letter per entry (1-D) or one padded word per row (2-D)."""
    var = nc.createVariable(name, "S1", dims)
    if len(dims) == 1:
        var[:] = np.array(list(values), "S1")
    else:
        width = nc.dimensions[dims[-1]].size
        var[:] = np.array([list(v.ljust(width)) for v in values], "S1")
    return var


def write_trajectory(run_path: str, out_path: str) -> int:
    """Write the frames of run file ``run_path`` to ``out_path`` (AMBER NetCDF).

    Returns the number of frames. Raises ConfigError naming ``RUN.nc`` when
    the run file has no frames or is not a simcore run file. The output is
    written through :func:`simcore.files.atomic.atomic_output`, so a failure leaves none.
    """
    import netCDF4
    import xarray as xr

    key = "RUN.nc"
    if not os.path.exists(run_path):
        raise ConfigError(key, f"no such file: {run_path}")
    try:
        ds = xr.open_dataset(run_path, engine="netcdf4")
    except Exception as e:  # noqa: BLE001 - any unreadable file is bad input
        raise ConfigError(key, f"cannot read {run_path} as netCDF: {e}") from None
    with ds:
        missing = [v for v in ("position", "moment", "pinned", "frame_time") if v not in ds.variables]
        missing += [a for a in ("h", "a", "contact") if a not in ds.attrs]
        if missing:
            raise ConfigError(key, f"{run_path} is not a simcore run file (no {', '.join(missing)})")
        n_frames = ds.sizes.get("frame", 0)
        if n_frames == 0:
            raise ConfigError(key, f"{run_path} has no snapshot frames (run it with snapshot_every > 0)")
        h, a, contact = float(ds.attrs["h"]), float(ds.attrs["a"]), float(ds.attrs["contact"])
        n = ds.sizes["particle"]
        with atomic_output(out_path) as tmp:
            with netCDF4.Dataset(tmp, "w", format="NETCDF3_64BIT_OFFSET") as nc:
                nc.Conventions = CONVENTIONS
                nc.ConventionVersion = CONVENTION_VERSION
                nc.program = "simcore"
                nc.programVersion = __version__
                nc.title = f"simcore trajectory of {os.path.basename(run_path)}"
                nc.application = "MR-fluid discrete-particle model (Sherman, Paley & Wereley, SMASIS 2011)"
                for name, size in (("frame", None), ("spatial", 3), ("atom", n), ("cell_spatial", 3),
                                   ("cell_angular", 3), ("label", 5)):
                    nc.createDimension(name, size)
                _char_var(nc, "spatial", ("spatial",), "xyz")
                _char_var(nc, "cell_spatial", ("cell_spatial",), "abc")
                _char_var(nc, "cell_angular", ("cell_angular", "label"), ("alpha", "beta", "gamma"))
                time = nc.createVariable("time", "f8", ("frame",))
                time.units = "picosecond"
                coords = nc.createVariable("coordinates", "f4", ("frame", "atom", "spatial"))
                coords.units = "angstrom"
                lengths = nc.createVariable("cell_lengths", "f8", ("frame", "cell_spatial"))
                lengths.units = "angstrom"
                angles = nc.createVariable("cell_angles", "f8", ("frame", "cell_angular"))
                angles.units = "degree"
                moment = nc.createVariable("moment", "f8", ("frame", "atom", "spatial"))
                moment.units = "A m2"
                moment.long_name = "magnetic moment used for the step's forces"
                pinned = nc.createVariable("pinned", "i1", ("frame", "atom"))
                pinned.long_name = "wall pinning at the start of the step"
                pinned.setncatts(PINNED_FLAGS)
                chain = nc.createVariable("chain", "i4", ("frame", "atom"))
                chain.long_name = (f"chain index in the frame, by decreasing size; -1: in no chain "
                                   f"(contact: r < {contact:g} a)")
                for f in range(n_frames):
                    fr = ds.isel(frame=f)
                    pos = np.asarray(fr["position"].values, np.float64)
                    pin = np.asarray(fr["pinned"].values, np.int8)
                    time[f] = float(fr["frame_time"]) / PICOSECOND
                    coords[f] = (pos / ANGSTROM).astype(np.float32)
                    lengths[f] = np.full(3, h / ANGSTROM)
                    angles[f] = np.full(3, 90.0)
                    moment[f] = np.asarray(fr["moment"].values, np.float64)
                    pinned[f] = pin
                    chain[f] = chain_index(n, contact_pairs(pos, h, contact * a))
    return n_frames


def is_trajectory(path: str) -> bool:
    """True when ``path`` is a netCDF file of the AMBER convention."""
    import netCDF4

    try:
        with netCDF4.Dataset(path) as nc:
            return CONVENTIONS in str(getattr(nc, "Conventions", "")).split()
    except OSError:
        return False


def read_trajectory_frame(path: str, frame: int = -1):
    """One frame of an AMBER trajectory in SI units.

    Returns (positions (N, 3) float64 [m], pinned (N,) int8 or None, box side
    h [m] from cell_lengths or None). Raises ConfigError naming ``initial``
    when the file lacks coordinates in angstrom or the frame.
    """
    import netCDF4

    key = "initial"
    with netCDF4.Dataset(path) as nc:
        if "coordinates" not in nc.variables:
            raise ConfigError(key, f"{path}: an AMBER trajectory without 'coordinates'")
        var = nc.variables["coordinates"]
        units = getattr(var, "units", "angstrom")
        if units != "angstrom":
            raise ConfigError(key, f"{path}: coordinates in {units!r}, expected 'angstrom'")
        n_frames = var.shape[0]
        if not -n_frames <= frame < n_frames:
            raise ConfigError(key, f"{path}: no frame {frame} (it has {n_frames})")
        pos = np.asarray(var[frame], np.float64) * ANGSTROM
        pinned = None
        if "pinned" in nc.variables:
            pinned = np.asarray(nc.variables["pinned"][frame])
        h = None
        if "cell_lengths" in nc.variables:
            lengths = np.asarray(nc.variables["cell_lengths"][frame], np.float64)
            h = float(lengths[0]) * ANGSTROM
    return pos, pinned, h
