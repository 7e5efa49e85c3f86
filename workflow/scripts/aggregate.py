"""Per-run netCDF files -> timeseries.nc and summary.nc of one study.

Both datasets have the sweep's dimensions (in the sweep's order, then N and
shear_rate when they are fixed); timeseries.nc adds ``time``.

Time alignment: the runs are joined on their sample times (an outer join,
nothing interpolated). Runs that share dt, metrics_every and t_end have the
same grid; where they do not, a run holds NaN at the times it did not sample.
Sample times are snapped to 1 ps first, so that step * dt computed with
different dt meets on the same coordinate value.

Steady values: the mean over the last ``steady_fraction`` of each run's time
span, their spread the standard deviation (ddof = 0) over the same samples.
"""

import numpy as np
import xarray as xr

from io_helpers import atomic_output, setup_log
from simcore.io import cf_ready

METRICS = ("stress", "stress_bottom", "c", "c_over_c0", "L", "L_over_L0",
           "n_chains", "n_spanning", "n_pinned_top", "n_pinned_bottom")
STEADY = ("stress", "stress_bottom", "c_over_c0", "L_over_L0", "n_chains", "n_spanning")
TIME_QUANTUM = 1e-12  # s
RUN_STRINGS = ("backend", "precision", "device")


def read_run(path, coords, log):
    """The run's time series (time-snapped, ``step`` dropped) and its attributes."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        missing = [m for m in METRICS if m not in ds]
        if missing:
            raise ValueError(f"{path}: no variable {missing[0]!r}; not a simcore run file")
        ts = ds[list(METRICS)].load()
        attrs = dict(ds.attrs)
    for key, want in coords.items():
        got = attrs.get(key)
        same = got == want if isinstance(want, str) else np.isclose(float(got), float(want), rtol=1e-12, atol=0)
        if not same:
            raise ValueError(f"{path}: its {key} is {got!r}, but the sweep point says {want!r} (a stale run file?)")
    ts = ts.drop_vars([v for v in ("step",) if v in ts.coords])
    snapped = np.rint(ts["time"].values / TIME_QUANTUM).astype(np.int64) * TIME_QUANTUM
    ts = ts.assign_coords(time=("time", snapped, ts["time"].attrs))
    log.info("%s: %d samples, t = %g..%g s", path, ts.sizes["time"], snapped[0], snapped[-1])
    return ts, attrs


def run_summary(ts, attrs, steady_fraction):
    """Scalars of one run: steady means and spreads, peak stress, provenance."""
    t = ts["time"].values
    t_start = t[-1] - steady_fraction * (t[-1] - t[0])
    window = ts.sel(time=ts["time"] >= t_start - 0.5 * TIME_QUANTUM)
    out = {}
    for m in STEADY:
        units = ts[m].attrs.get("units", "1")
        name = ts[m].attrs.get("long_name", m)
        out[f"{m}_steady"] = xr.DataArray(
            float(window[m].mean()), attrs={"units": units, "long_name": f"steady mean of {name}"})
        out[f"{m}_steady_std"] = xr.DataArray(
            float(window[m].std()), attrs={"units": units, "long_name": f"standard deviation over the steady window of {name}"})
    stress = ts["stress"]
    i_peak = int(stress.argmax())
    out["stress_peak"] = xr.DataArray(
        float(stress[i_peak]), attrs={"units": "Pa", "long_name": "peak (largest) top-plate shear stress of the run"})
    out["stress_peak_time"] = xr.DataArray(
        float(t[i_peak]), attrs={"units": "s", "long_name": "time of the peak shear stress"})
    out["steady_start"] = xr.DataArray(
        float(t_start), attrs={"units": "s", "long_name": "start of the steady window"})
    out["steady_samples"] = xr.DataArray(
        int(window.sizes["time"]), attrs={"units": "1", "long_name": "samples in the steady window"})
    out["seconds_per_step"] = xr.DataArray(
        float(attrs["seconds_per_step"]), attrs={"units": "s", "long_name": "wall time per step of the run"})
    for key, units, name in (("h", "m", "box side"), ("L0", "1", "L0 = h / (2a)"), ("c0", "1", "c0 = N (1 - 2a/h)")):
        out[key] = xr.DataArray(float(attrs[key]), attrs={"units": units, "long_name": name})
    for key in RUN_STRINGS:
        out[key] = xr.DataArray(str(attrs.get(key, "")), attrs={"long_name": f"{key} of the run"})
    return xr.Dataset(out)


def combine(per_run, points, sweep, dims, coord_attrs):
    """One Dataset from per-run Datasets, by the sweep's Cartesian product (combine_nested)."""
    expanded = []
    for ds, coords in zip(per_run, points):
        ds = ds.copy()
        ds.attrs = {}
        expanded.append(ds.expand_dims({d: [coords[d]] for d in dims}))
    sweep_dims = list(sweep)
    if sweep_dims:
        grid = np.empty(len(expanded), dtype=object)
        for k, ds in enumerate(expanded):
            grid[k] = ds
        nested = grid.reshape([len(v) for v in sweep.values()]).tolist()
        combined = xr.combine_nested(
            nested, concat_dim=sweep_dims, join="outer", combine_attrs="override",
            data_vars="all", coords="different", compat="no_conflicts",
        )
    else:
        combined = expanded[0]
    order = list(dims) + [d for d in combined.dims if d not in dims]
    combined = combined.transpose(*order)
    for d in dims:
        combined[d].attrs.update(coord_attrs[d])
    return combined


def global_attrs(snakemake, attrs_list, kind):
    attrs = {
        "title": f"MR-fluid study {snakemake.params.study}: {kind}",
        "study": snakemake.params.study,
        "sweep_dims": " ".join(snakemake.params.sweep),
        "dims": " ".join(snakemake.params.dims),
        "runs": len(attrs_list),
        "steady_fraction": float(snakemake.params.steady_fraction),
        "time_alignment": "outer join on sample time (snapped to 1 ps); NaN where a run has no sample",
    }
    versions = sorted({str(a.get("simcore_version", "")) for a in attrs_list})
    attrs["simcore_version"] = " ".join(versions)
    for key, value in snakemake.params.fixed.items():
        attrs[key] = value
    return attrs


def main(snakemake):
    log = setup_log(snakemake)
    points = snakemake.params.points
    dims = snakemake.params.dims
    series, summaries, attrs_list, full_points = [], [], [], []
    for path, coords in zip(snakemake.input.runs, points):
        ts, attrs = read_run(path, coords, log)
        full = dict(coords)
        for d in dims:  # N or shear_rate when they are fixed
            full.setdefault(d, attrs[d])
        full_points.append(full)
        series.append(ts)
        summaries.append(run_summary(ts, attrs, snakemake.params.steady_fraction))
        attrs_list.append(attrs)
    sweep, coord_attrs = snakemake.params.sweep, snakemake.params.coord_attrs
    timeseries = combine(series, full_points, sweep, dims, coord_attrs)
    timeseries["time"].attrs.update(units="s", long_name="simulated time")
    timeseries.attrs.update(global_attrs(snakemake, attrs_list, "time series of every run"))
    summary = combine(summaries, full_points, sweep, dims, coord_attrs)
    summary.attrs.update(global_attrs(snakemake, attrs_list, "steady values and peak stress of every run"))
    for name, ds in (("timeseries", timeseries), ("summary", summary)):
        for var in ds.variables:
            if var not in ds.dims and "units" not in ds[var].attrs and ds[var].dtype.kind in "fiu":
                raise ValueError(f"{name}: variable {var} has no units")
        log.info("%s: dims %s", name, dict(ds.sizes))
    with atomic_output(snakemake.output.timeseries) as tmp:
        cf_ready(timeseries).to_netcdf(tmp, engine="netcdf4")
    with atomic_output(snakemake.output.summary) as tmp:
        cf_ready(summary).to_netcdf(tmp, engine="netcdf4")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
