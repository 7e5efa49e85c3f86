"""Run files: the netCDF schema and its writer, initial-state files.

The run file (netCDF4, SI units) has dims ``time`` (samples), ``frame``
(snapshots), ``particle`` and ``axis`` (x, y, z); see docs/running.md, "The run file".
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from .._version import NUMERICS_ID, __version__
from .atomic import atomic_output
from ..measure.metrics import METRIC_INFO
from ..measure.topology import size_bin_lower

# units and long names of the sampled metrics, from the metric registry (simcore.measure.metrics)
METRIC_ATTRS = {m.name: (m.units, m.long_name) for m in METRIC_INFO.values()}
INT_METRICS = {m.name for m in METRIC_INFO.values() if m.kind == "int"}
CONVENTIONS = "CF-1.10"
# CF flags of every `pinned` variable (run files, datasets, trajectories)
PINNED_FLAGS = {"flag_values": np.array([-1, 0, 1], np.int8), "flag_meanings": "pinned_bottom free pinned_top"}


def cf_ready(ds: xr.Dataset) -> xr.Dataset:
    """Prepare ``ds`` (in place) for a CF-1.10 netCDF file and return it.

    Sets the global ``Conventions``; coordinate variables get no _FillValue
    (CF: a coordinate has no missing values); a ``coordinates`` encoding that
    names variables ``ds`` no longer has (``step`` after it was dropped) is
    removed, so no variable points at a coordinate the file lacks.
    """
    ds.attrs["Conventions"] = CONVENTIONS
    for name in ds.coords:
        ds[name].encoding["_FillValue"] = None
    for name in ds.variables:
        enc = ds[name].encoding
        if "coordinates" in enc and any(c not in ds.variables for c in str(enc["coordinates"]).split()):
            del enc["coordinates"]
    return ds


# the profile across the gap at the final step (simcore.measure.metrics.gap_profile): {name: (key, units, long_name)}
PROFILE_ATTRS = {
    "gap_y": ("centre", "m", "centre of the profile's bin across the gap (equal bins across [a, h - a])"),
    "gap_y_lower": ("lower", "m", "lower edge of the profile's bin"),
    "gap_y_upper": ("upper", "m", "upper edge of the profile's bin"),
    "profile_particles": ("particles", "1", "particles whose centre lies in the bin, at the final step"),
    "profile_velocity_x": ("velocity_x", "m/s", "mean x-velocity of the particles in the bin at the final step "
                           "(overdamped model: shear_rate y + F_x / C_d free, 0 bottom-pinned, "
                           "shear_rate h top-pinned; NaN for an empty bin)"),
    "profile_stress": ("stress", "Pa", "shear stress carried across the planes y0 in the bin at the final step, "
                       "the mean over the bin of -sum_{y_i > y0} F_i,x / h^2 (method of planes; its mean over "
                       "the bins is stress_bulk)"),
}


def profile_variables(profile):
    """The run file's variables of :func:`simcore.measure.metrics.gap_profile`'s dict, on ``gap_bin``."""
    data = {}
    for name, (key, units, long_name) in PROFILE_ATTRS.items():
        values = np.asarray(profile[key], np.int64 if key == "particles" else np.float64)
        data[name] = xr.Variable(("gap_bin",), values, {"units": units, "long_name": long_name})
    return data


def make_dataset(p, samples, frames, attrs, profile=None) -> xr.Dataset:
    """Build the run Dataset.

    ``samples``: list of (step, metrics dict) (the metrics the run records,
    :func:`simcore.measure.metrics.recorded`); ``frames``: list of (step, position
    (N, 3) [m], moment (N, 3) [A m^2], pinned (N,) int8, chain components per
    size bin, chain particles per size bin (SIZE_BINS,), from the run's own
    contacts: :func:`simcore.measure.metrics.frame_sizes`); ``profile``:
    :func:`simcore.measure.metrics.gap_profile`'s dict at the final step, or None. The
    run also gets ``stress_carrier``.
    """
    from ..measure.metrics import recorded

    steps = np.array([s for s, _ in samples], np.int64)
    data = {}
    for name in recorded(p):
        dtype = np.int64 if name in INT_METRICS else np.float64
        units, long_name = METRIC_ATTRS[name]
        data[name] = xr.Variable(
            ("time",), np.array([m[name] for _, m in samples], dtype), {"units": units, "long_name": long_name}
        )
    fsteps = np.array([f[0] for f in frames], np.int64)
    n = p.N
    pos = np.array([f[1] for f in frames], np.float64).reshape(len(frames), n, 3)
    mom = np.array([f[2] for f in frames], np.float64).reshape(len(frames), n, 3)
    pin = np.array([f[3] for f in frames], np.int8).reshape(len(frames), n)
    data["position"] = xr.Variable(("frame", "particle", "axis"), pos, {"units": "m", "long_name": "particle centre"})
    data["moment"] = xr.Variable(
        ("frame", "particle", "axis"), mom, {"units": "A m2", "long_name": "magnetic moment used for the step's forces"}
    )
    data["pinned"] = xr.Variable(
        ("frame", "particle"), pin,
        {"long_name": "wall pinning at the start of the step (-1 bottom, 0 free, +1 top)", **PINNED_FLAGS},
    )
    data.update(chain_size_variables(frames))
    data["stress_carrier"] = xr.Variable((), np.float64(p.eta * p.shear_rate), {
        "units": "Pa", "long_name": "shear stress of the carrier fluid alone, eta * shear_rate (in no "
                                    "particle stress; a rheometer sees it beside them)"})
    if profile is not None:
        data.update(profile_variables(profile))
    coords = {
        "chain_size": xr.Variable(("chain_size",), size_bin_lower(), {
            "units": "1", "long_name": "smallest component size of the bin (bins [2^k, 2^(k+1)) particles)"}),
        "time": xr.Variable(("time",), steps * p.dt, {"units": "s", "long_name": "simulated time"}),
        "step": xr.Variable(("time",), steps, {"long_name": "time step index"}),
        "frame_time": xr.Variable(("frame",), fsteps * p.dt, {"units": "s", "long_name": "simulated time of the snapshot"}),
        "frame_step": xr.Variable(("frame",), fsteps, {"long_name": "time step index of the snapshot"}),
        "particle": np.arange(n, dtype=np.int64),
        **({"gap_bin": xr.Variable(("gap_bin",), np.arange(len(profile["centre"]), dtype=np.int64), {
            "units": "1", "long_name": "bin across the gap, from the bottom plate up"})} if profile is not None else {}),
        "axis": np.array(["x", "y", "z"]),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return cf_ready(ds)


def chain_size_variables(frames):
    """The chain size distribution of each frame: {name: Variable (frame, chain_size)}.

    From the frames' own histograms (the run's contact pairs at that step,
    components binned by size on the logarithmic bins of
    :func:`simcore.measure.topology.size_bin_lower`: bin k holds 2^k <= size <
    2^(k+1); bin 0 the particles in no chain). ``chain_count``: components
    per bin; ``chain_particles``: particles in them (sums to N per frame).
    """
    from ..measure.topology import SIZE_BINS

    counts = np.array([f[4] for f in frames], np.int64).reshape(len(frames), SIZE_BINS)
    members = np.array([f[5] for f in frames], np.int64).reshape(len(frames), SIZE_BINS)
    dims = ("frame", "chain_size")
    return {
        "chain_count": xr.Variable(dims, counts, {
            "units": "1", "long_name": "components of the contact graph per size bin (bin 0: particles in no chain)"}),
        "chain_particles": xr.Variable(dims, members, {
            "units": "1", "long_name": "particles in the components of each size bin"}),
    }


def run_attrs(p, backend, precision, seconds_per_step, extra=None) -> dict:
    """Global attributes: every config key, the derived h, L0, c0 and provenance.

    Provenance: ``simcore_version``; ``simcore_source_hash``, the hash of the
    compiling modules' source the kernels were compiled from (:mod:`simcore.cache`);
    ``numerics_id``, the floating-point behaviour (docs/numerics.md). The runner
    adds ``simcore_build_hash`` (this build: every module's source, numba's
    settings, the CPU) and ``simcore_builds``, every build that computed part
    of the run with the step from which it did (:mod:`simcore.runs.replay`).
    """
    from ..cache import active

    attrs = {k: v for k, v in p.as_dict().items()}
    attrs.update(backend=backend, precision=precision)
    attrs.update(
        h=p.h, L0=p.L0, c0=p.c0, n_steps=p.n_steps,
        seconds_per_step=float(seconds_per_step),  # wall time per step after the first
        simcore_version=__version__,
        simcore_source_hash=active().source_hash,
        numerics_id=NUMERICS_ID,
        title="MR-fluid discrete-particle run (Sherman, Paley & Wereley, SMASIS 2011 model)",
    )
    if extra:
        attrs.update(extra)
    return attrs


def write_atomic(ds: xr.Dataset, path: str) -> None:
    """Write ``ds`` to ``path`` as CF-1.10 netCDF4 (:func:`cf_ready`) through
    :func:`atomic_output`."""
    with atomic_output(path) as tmp:
        cf_ready(ds).to_netcdf(tmp, engine="netcdf4")
