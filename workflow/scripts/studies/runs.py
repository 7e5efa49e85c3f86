"""Every study's runs: one run per sweep point -> timeseries.nc and summary.nc (the one
reader of run files), and a run's frames as a trajectory.

Datasets: both have the sweep's dimensions (in the sweep's order, then N and
shear_rate when they are fixed); timeseries.nc adds ``time``.

Time alignment: the runs are joined on their sample times (an outer join,
nothing interpolated). Runs that share dt, metrics_every and t_end have the
same grid; where they do not, a run holds NaN at the times it did not sample.
Sample times are snapped to 1 ps first, so that step * dt computed with
different dt meets on the same coordinate value.

Snapshots: the chain size distribution of each run's snapshots
(``chain_count``, ``chain_particles`` on ``frame_time`` and ``chain_size``,
the run file's logarithmic size bins) joins timeseries.nc the same way,
on the snapshot times snapped like the sample times.

Steady values: the mean over the last ``steady_fraction`` of each run's time
span, their spread the standard deviation (ddof = 0) over the same samples.
Peaks: the largest sample of the plate and the bulk shear stress, and the
normal stress's sample of largest magnitude (with its sign).

The carrier's stress ``stress_carrier`` (eta * shear_rate, one number per
run) joins both datasets; the profile across the gap at each run's final
step (``gap_y``, ``profile_*`` on ``gap_bin``, the same 20 bins across
[a, h - a] for every N) joins summary.nc.

Failed points (a run that stopped with a SimulationError leaves a failure
record, :mod:`.common`): both datasets carry ``failed`` (int8 over the sweep
dimensions, 1 for a failed point) and ``error`` (the run's message, "step S,
particle P: reason"; empty for a point that ran); every metric of a failed
point is NaN, and the global attribute ``failed_runs`` counts them. The
aggregation logs each one as an error and goes on; only when every run
failed does it stop.
"""

import numpy as np
import xarray as xr
import yaml

import simcore
from simcore import METRIC_INFO, METRICS, write_atomic, write_trajectory
from simcore.measure import analysis
from simcore.measure.analysis import TIME_QUANTUM

from .common import failure_error, perturbed_initial, remove_checkpoint, run_point, write_text

STEADY = ("stress", "stress_bottom", "stress_bulk", "stress_normal", "c_over_c0", "L_over_L0", "L_all_over_L0",
          "n_chains", "n_spanning", "n_branch_points", "cycle_rank", "n_load_paths", "largest_chain_fraction",
          "chain_size_weighted")  # those a run records (topology: off records no topology)
WINDOWED_PEAKS = ("stress", "stress_bulk")  # the largest mean over a strain window (simcore.measure.analysis)
PEAK_STRAIN = 0.05  # the window's width [strain]
SNAPSHOT_VARS = ("chain_count", "chain_particles")  # on (frame, chain_size) in the run file
PROFILE_VARS = ("gap_y", "gap_y_lower", "gap_y_upper", "profile_particles", "profile_velocity_x",
                "profile_stress")  # on gap_bin in the run file: the final step's profile -> summary.nc
RUN_SCALARS = ("stress_carrier",)  # one number per run file
# the peaks of summary.nc: (variable, how: "max" = largest sample, "abs" = sample of largest magnitude)
PEAKS = (("stress", "max"), ("stress_bulk", "max"), ("stress_normal", "abs"))
RUN_STRINGS = ("backend", "precision", "device")


# ---- one run per sweep point ---------------------------------------------------

def simulate(run, threads, out_run, out_params, log=None):
    """Run one study point (a :class:`.spec.RunSpec`): its complete parameters to
    ``out_params`` (YAML), the run Dataset (or its failure record, see :mod:`.common`)
    to ``out_run``.

    With ``checkpoint_every`` > 0 the run checkpoints to ``out_run``.ckpt and
    resumes from a checkpoint a killed job left there; it is removed once the
    run file is written. ``run.continues``: the run file it continues;
    ``run.perturb`` > 0: the random initial state displaced by Gaussian noise
    of that rms per coordinate [a]; ``run.keep_frames_until`` [s]: the
    snapshots kept (up to that time, and the last one).
    """
    params = dict(run.params)
    write_text(out_params, yaml.safe_dump(params, sort_keys=False, default_flow_style=False))
    p = simcore.make_params(params)
    initial = perturbed_initial(p, run.perturb) if run.perturb else None
    ckpt = f"{out_run}.ckpt"
    ds = run_point(p, threads, initial, log=log, checkpoint=ckpt, continue_from=run.continues)
    if not ds.attrs["failed"] and run.keep_frames_until is not None:
        keep = ds["frame_time"].values <= run.keep_frames_until * (1 + 1e-9)
        keep[-1] = True
        ds = ds.isel(frame=np.flatnonzero(keep))
    if run.perturb and not ds.attrs["failed"]:
        ds.attrs["perturb"] = float(run.perturb)
    write_atomic(ds, out_run)
    remove_checkpoint(ckpt)


def trajectory(run_path, out_path, log):
    """The run's frames as an AMBER NetCDF trajectory (:func:`simcore.write_trajectory`);
    for a failed run, a netCDF file with no frames whose attributes say why
    (``failed = 1``, ``error``). Returns the number of frames."""
    with xr.open_dataset(run_path, engine="netcdf4") as ds:
        attrs = dict(ds.attrs)
    if not attrs.get("failed"):
        return write_trajectory(run_path, out_path)
    log.error("%s; no trajectory", failure_message(run_path, attrs))
    note = xr.Dataset(attrs={"title": "no trajectory: the run failed", "failed": 1,
                             "error": str(failure_error(attrs)), "run": str(run_path)})
    write_atomic(note, out_path)
    return 0


# ---- run files -> datasets --------------------------------------------------------

def failure_message(path, attrs):
    """"PATH: the run failed at step S (particle P): reason"."""
    return (f"{path}: the run failed at step {attrs.get('error_step')} "
            f"(particle {attrs.get('error_particle')}): {attrs.get('error')}")


def _snap(seconds):
    return np.rint(np.asarray(seconds) / TIME_QUANTUM).astype(np.int64) * TIME_QUANTUM


def read_run(path, coords, log):
    """The run's time series (time-snapped, ``step`` dropped), with its snapshots' chain
    size distributions on ``frame_time`` (snapped), its ``stress_carrier`` and its
    final profile (on ``gap_bin``), and its attributes; (None, attributes) for a
    failed run (its failure record, :mod:`.common`)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        attrs = dict(ds.attrs)
        for key, want in coords.items():
            got = attrs.get(key)
            same = got == want if isinstance(want, str) else np.isclose(float(got), float(want), rtol=1e-12, atol=0)
            if not same:
                raise ValueError(f"{path}: its {key} is {got!r}, but the sweep point says {want!r} (a stale run file?)")
        if attrs.get("failed"):
            if log:
                log.error("%s; this point is left out (NaN)", failure_message(path, attrs))
            return None, attrs
        missing = [m for m in METRICS if m not in ds and METRIC_INFO[m].needs != "topology"]
        if missing:
            raise ValueError(f"{path}: no variable {missing[0]!r}; not a simcore run file")
        present = [m for m in METRICS if m in ds]
        missing = [m for m in SNAPSHOT_VARS + PROFILE_VARS + RUN_SCALARS if m not in ds]
        if missing:
            raise ValueError(f"{path}: no variable {missing[0]!r}; a run file of an older simcore? (rerun it)")
        ts = ds[present + list(RUN_SCALARS) + list(PROFILE_VARS)].load()
        snaps = ds[list(SNAPSHOT_VARS)].load()
    ts = ts.drop_vars([v for v in ("step",) if v in ts.coords])
    snapped = _snap(ts["time"].values)
    ts = ts.assign_coords(time=("time", snapped, ts["time"].attrs))
    frame_time = snaps["frame_time"]
    snaps = snaps.drop_vars([v for v in ("frame_step", "frame_time") if v in snaps.coords])
    snaps = snaps.assign_coords(frame_time=("frame", _snap(frame_time.values), frame_time.attrs))
    ts = xr.merge([ts, snaps.swap_dims(frame="frame_time")], combine_attrs="drop_conflicts")
    log.info("%s: %d samples, t = %g..%g s", path, ts.sizes["time"], snapped[0], snapped[-1])
    return ts, attrs


def run_summary(ts, attrs, steady_fraction):
    """Scalars of one run: steady means and spreads, peaks, the chain-formation time, provenance.

    The steady window is the last whole units of strain when the run holds
    at least 1/``steady_fraction`` of them, else the last ``steady_fraction``
    of its span (:func:`simcore.measure.analysis.strain_window_mask`); the windowed
    peak is the largest mean over a strain window of :data:`PEAK_STRAIN`
    (:func:`simcore.measure.analysis.windowed_peak`), the sample peak the largest
    single sample; the chain-formation time is
    :func:`simcore.measure.analysis.formation_time` of c/c0.
    """
    t = ts["time"].values
    rate = float(attrs.get("shear_rate", 0.0))
    mask, units_of_strain = analysis.strain_window_mask(t, rate, steady_fraction)
    t_start = float(t[mask][0])
    window = ts.isel(time=np.flatnonzero(mask))
    out = {}
    for m in STEADY:
        if m not in ts:
            continue
        units = ts[m].attrs.get("units", "1")
        name = ts[m].attrs.get("long_name", m)
        out[f"{m}_steady"] = xr.DataArray(
            float(window[m].mean()), attrs={"units": units, "long_name": f"steady mean of {name}"})
        out[f"{m}_steady_std"] = xr.DataArray(
            float(window[m].std()), attrs={"units": units, "long_name": f"standard deviation over the steady window of {name}"})
    for m, how in PEAKS:
        series = ts[m]
        values = series.values if how == "max" else np.abs(series.values)
        i_peak = int(np.nanargmax(values))
        name = series.attrs.get("long_name", m).split(",")[0]
        what = "peak (largest sample)" if how == "max" else "peak (sample of largest magnitude, signed)"
        out[f"{m}_peak"] = xr.DataArray(
            float(series[i_peak]), attrs={"units": "Pa", "long_name": f"{what} of the {name} of the run"})
        out[f"{m}_peak_time"] = xr.DataArray(
            float(t[i_peak]), attrs={"units": "s", "long_name": f"time of the peak of the {name}"})
    for m in WINDOWED_PEAKS:
        name = ts[m].attrs.get("long_name", m).split(",")[0]
        peak, when = analysis.windowed_peak(t, ts[m].values, rate, PEAK_STRAIN)
        out[f"{m}_peak_windowed"] = xr.DataArray(peak, attrs={
            "units": "Pa", "long_name": f"peak of the {name}: the largest mean over a strain window of {PEAK_STRAIN:g}"})
        out[f"{m}_peak_windowed_time"] = xr.DataArray(when, attrs={
            "units": "s", "long_name": f"centre of the strain window of the windowed peak of the {name}"})
    out["formation_time"] = xr.DataArray(analysis.formation_time(t, ts["c_over_c0"].values), attrs={
        "units": "s", "long_name": "chain-formation time: the first time after its early minimum that c/c0 "
                                   "recovers 90 % of its rise to its 0.4 ms value (NaN for runs shorter than 0.4 ms)"})
    out["strain_end"] = xr.DataArray(rate * float(t[-1]), attrs={
        "units": "1", "long_name": "nominal strain shear_rate t at the end of the run"})
    for m in RUN_SCALARS + PROFILE_VARS:
        out[m] = ts[m]
    out["steady_start"] = xr.DataArray(
        t_start, attrs={"units": "s", "long_name": "start of the steady window"})
    out["steady_strain_units"] = xr.DataArray(units_of_strain, attrs={
        "units": "1", "long_name": "whole units of strain in the steady window (0: the last steady_fraction of the "
                                   "span, the run being too short in strain)"})
    out["steady_samples"] = xr.DataArray(
        int(window.sizes["time"]), attrs={"units": "1", "long_name": "samples in the steady window"})
    out["seconds_per_step"] = xr.DataArray(
        float(attrs["seconds_per_step"]), attrs={"units": "s", "long_name": "wall time per step of the run"})
    for key, units, name in (("h", "m", "box side"), ("L0", "1", "L0 = h / (2a)"), ("c0", "1", "c0 = N (1 - 2a/h)")):
        out[key] = xr.DataArray(float(attrs[key]), attrs={"units": units, "long_name": name})
    for key in RUN_STRINGS:
        out[key] = xr.DataArray(str(attrs.get(key, "")), attrs={"long_name": f"{key} of the run"})
    return xr.Dataset(out)


FAILED_ATTRS = {"units": "1", "long_name": "1 if the run of this point failed (its metrics are NaN)",
                "flag_values": np.array([0, 1], np.int8), "flag_meanings": "ran failed"}
ERROR_ATTRS = {"long_name": "why the run failed: step S, particle P: reason (empty when it ran)"}


def failed_flag(value):
    return xr.DataArray(np.int8(value), attrs=FAILED_ATTRS)


def failed_like(template, attrs):
    """``template`` (a run's time series or summary) with NaN for every number, the
    run strings from the failure record ``attrs``, failed = 1 and its error."""
    out = xr.Dataset(coords=template.coords)
    for name, var in template.data_vars.items():
        if name in ("h", "L0", "c0"):  # the box, known without running
            out[name] = xr.DataArray(float(attrs[name]), attrs=var.attrs)
        elif var.dtype.kind in "fiu":
            out[name] = xr.full_like(var, np.nan, dtype=np.float64)
        else:  # the run strings: backend and precision as configured, no device
            out[name] = xr.DataArray(str(attrs.get(name, "")) if name != "device" else "", attrs=var.attrs)
    out["failed"] = failed_flag(1)
    out["error"] = xr.DataArray(str(failure_error(attrs)), attrs=ERROR_ATTRS)
    return out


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


def global_attrs(study, sweep, dims, fixed, steady_fraction, attrs_list, kind):
    attrs = {
        "title": f"MR-fluid study {study}: {kind}",
        "study": study,
        "sweep_dims": " ".join(sweep),
        "dims": " ".join(dims),
        "runs": len(attrs_list),
        "steady_fraction": float(steady_fraction),
        "time_alignment": "outer join on sample time (snapped to 1 ps); NaN where a run has no sample",
    }
    versions = sorted({str(a.get("simcore_version", "")) for a in attrs_list})
    attrs["simcore_version"] = " ".join(versions)
    for key, value in fixed.items():
        attrs[key] = value
    return attrs


def aggregate(spec, run_paths, out, log):
    """The run files of study ``spec`` (a :class:`.spec.StudySpec`; one per point, in its
    order) -> ``out["timeseries"]`` and ``out["summary"]`` (see the module).

    Dimensions: ``spec.dims`` (attributes ``spec.coord_attrs``), by the sweep's
    Cartesian product; global attributes: the study, its sweep, its steady
    fraction and ``spec.fixed``, the parameters shared by every run.
    """
    points = [spec.coords[p] for p in spec.points]
    sweep, dims, coord_attrs = spec.sweep, spec.dims, spec.coord_attrs
    steady_fraction, study = spec.steady_fraction, spec.name
    series, summaries, attrs_list, full_points = [], [], [], []
    for path, coords in zip(run_paths, points):
        ts, attrs = read_run(path, coords, log)
        full = dict(coords)
        for d in dims:  # N or shear_rate when they are fixed
            full.setdefault(d, attrs[d])
        full_points.append(full)
        summaries.append(None if ts is None else run_summary(ts, attrs, steady_fraction))
        if ts is not None:  # the profile goes to summary.nc only
            ts = ts.drop_vars(list(PROFILE_VARS) + ["gap_bin"])
        series.append(ts)
        attrs_list.append(attrs)
    ok = [k for k, ts in enumerate(series) if ts is not None]
    if not ok:
        raise ValueError("every run of the study failed: " + "; ".join(
            failure_message(path, a) for path, a in zip(run_paths, attrs_list)))
    for k, attrs in enumerate(attrs_list):
        if series[k] is None:  # NaN in the shape of a run that ran
            series[k] = failed_like(series[ok[0]], attrs)
            summaries[k] = failed_like(summaries[ok[0]], attrs)
        else:
            for ds in (series[k], summaries[k]):
                ds["failed"], ds["error"] = failed_flag(0), xr.DataArray("", attrs=ERROR_ATTRS)
    n_failed = len(series) - len(ok)
    if n_failed:
        log.error("%d of %d runs failed; they are NaN in the datasets, flagged by `failed`", n_failed, len(series))
    timeseries = combine(series, full_points, sweep, dims, coord_attrs)
    timeseries["time"].attrs.update(units="s", long_name="simulated time")
    fixed = spec.fixed
    timeseries.attrs.update(global_attrs(study, sweep, dims, fixed, steady_fraction, attrs_list,
                                         "time series of every run"))
    summary = combine(summaries, full_points, sweep, dims, coord_attrs)
    summary.attrs.update(global_attrs(study, sweep, dims, fixed, steady_fraction, attrs_list,
                                      "steady values and peak stress of every run"))
    for ds in (timeseries, summary):
        ds.attrs["failed_runs"] = n_failed
        for var in ds.variables.values():  # integer counts that hold NaN now: write them as floats
            if var.dtype.kind == "f" and np.dtype(var.encoding.get("dtype", var.dtype)).kind in "iu":
                del var.encoding["dtype"]
    for name, ds in (("timeseries", timeseries), ("summary", summary)):
        for var in ds.variables:
            if var not in ds.dims and "units" not in ds[var].attrs and ds[var].dtype.kind in "fiu":
                raise ValueError(f"{name}: variable {var} has no units")
        log.info("%s: dims %s", name, dict(ds.sizes))
    for name, ds in (("timeseries", timeseries), ("summary", summary)):
        write_atomic(ds, out[name])
