"""All runs of the accuracy study -> accuracy.nc, on dims (case, variant, time | frame_time).

* Time series (``c_over_c0``, ``L_over_L0``, ``stress`` [Pa], ``n_spanning``)
  on the common grid ``time`` = multiples of ``sample_every`` [s]; NaN where
  a run has no sample (not run, failed, shorter span, or a coarser dt).
* ``trajectory_error`` (case, variant, frame_time): mean over particles of
  |r_variant - r_reference| / a at the common snapshot times up to
  ``trajectory_time`` (minimum image in x and z); ``trajectory_error_cutref``
  the same against the cutoff reference. ``moment_difference``: mean
  |m_variant - m_reference| / m0 at the same snapshots.
* ``moment_error_final`` (case, variant): rms |m - m*| / rms |m*| at the run's
  final frame, m* the moments converged (``converged`` solver settings, the
  run's own cutoff) at the same positions: the dipole solver's error along
  its own trajectory (warm starts included).
* ``chaos_separation`` (case, frame_time): mean |r_chaos - r_paper| / a, the
  paper's settings from a perturbed initial state against the unperturbed
  run: how fast a small difference grows (chaos).
* ``failed``, ``error``, ``run_seconds_per_step`` [s] (the run's own wall time
  per step, first-step compile included), ``dt`` [s], ``span`` [s].
"""

import numpy as np
import xarray as xr

from io_helpers import atomic_output, setup_log
from simcore.params import make_params
from simcore.runner import make_backend

SERIES = ("c_over_c0", "L_over_L0", "stress", "n_spanning")
UNITS = {"c_over_c0": "1", "L_over_L0": "1", "stress": "Pa", "n_spanning": "1"}


def grid_index(times, every):
    """Indices of ``times`` [s] on the grid k * every."""
    return np.rint(np.asarray(times) / every).astype(np.int64)


def displacement(a_pos, b_pos, h):
    """|a - b| per particle [m], minimum image in x and z; positions (N, 3) [m]."""
    d = a_pos - b_pos
    d[:, 0] -= h * np.rint(d[:, 0] / h)
    d[:, 2] -= h * np.rint(d[:, 2] / h)
    return np.sqrt((d**2).sum(axis=1))


PHYSICAL = ("N", "phi", "a", "mu_f", "mu_p", "H0", "eta", "shear_rate", "k_rep", "cutoff",
            "repulsion_cutoff", "contact", "repulsion_Q", "seed")


def physical_params(ds, **changes):
    """simcore Params of run ``ds``'s physics (its attributes), with ``changes``."""
    prm = {k: np.asarray(ds.attrs[k]).item() for k in PHYSICAL}  # netCDF gives numpy scalars
    prm.update(changes)
    return make_params(prm)


def converged_moment_error(ds, converged):
    """rms |m - m*| / rms |m*| at the last frame of run ``ds``."""
    p = physical_params(ds, **converged, dipole_model="mutual", backend="cpu", precision="float64")
    pos = ds["position"].isel(frame=-1).values / p.a
    pinned = ds["pinned"].isel(frame=-1).values
    be = make_backend("cpu", p, np.float64, pos, pinned)
    m_star, _ = be.begin_step()
    m = ds["moment"].isel(frame=-1).values / p.m0
    return float(np.sqrt(((m - m_star) ** 2).sum(axis=1).mean() / (m_star**2).sum(axis=1).mean()))


def main(snakemake):
    log = setup_log(snakemake)
    runs = snakemake.params.runs
    cases = list(snakemake.params.cases)
    variants = list(dict.fromkeys(r["variant"] for r in runs))
    every = snakemake.params.sample_every
    t_traj = snakemake.params.trajectory_time
    ref_name = snakemake.params.reference
    cutref = snakemake.params.cutoff_reference
    n_time = int(round(max(r["params"]["t_end"] for r in runs) / every)) + 1
    n_frame = int(round(t_traj / every)) + 1
    shape2 = (len(cases), len(variants))
    series = {m: np.full(shape2 + (n_time,), np.nan) for m in SERIES}
    traj = np.full(shape2 + (n_frame,), np.nan)
    traj_cut = np.full(shape2 + (n_frame,), np.nan)
    mdiff = np.full(shape2 + (n_frame,), np.nan)
    scalars = {k: np.full(shape2, np.nan) for k in ("moment_error_final", "run_seconds_per_step", "dt", "span", "failed")}
    errors = np.full(shape2, "", dtype=object)
    chaos = snakemake.params.chaos_variant
    separation = np.full((len(cases), n_frame), np.nan)
    paths = dict(zip([(r["case"], r["variant"]) for r in runs], snakemake.input.runs))

    def early_frames(ds):
        idx = grid_index(ds["frame_time"].values, every)
        ok = idx < n_frame
        return idx[ok], ds["position"].values[ok], ds["moment"].values[ok]

    for ci, case in enumerate(cases):
        ref = xr.open_dataset(paths[(case, ref_name)]).load()
        ref_idx, ref_pos, ref_mom = early_frames(ref)
        cut = xr.open_dataset(paths[(case, cutref)]).load() if (case, cutref) in paths else None
        if cut is not None and cut.attrs["failed"]:
            cut = None
        cut_frames = early_frames(cut) if cut is not None else None
        h, a, m0 = ref.attrs["h"], ref.attrs["a"], physical_params(ref).m0
        frames = {}
        for r in (r for r in runs if r["case"] == case):
            vi = variants.index(r["variant"])
            ds = ref if r["variant"] == ref_name else xr.open_dataset(paths[(case, r["variant"])]).load()
            scalars["dt"][ci, vi] = r["params"]["dt"]
            scalars["span"][ci, vi] = r["params"]["t_end"]
            scalars["failed"][ci, vi] = ds.attrs["failed"]
            if ds.attrs["failed"]:
                errors[ci, vi] = ds.attrs["error"]
                log.info("%s/%s failed: %s", case, r["variant"], ds.attrs["error"])
                continue
            scalars["run_seconds_per_step"][ci, vi] = ds.attrs["seconds_per_step"]
            k = grid_index(ds["time"].values, every)
            for m in SERIES:
                series[m][ci, vi, k] = ds[m].values
            idx, pos, mom = early_frames(ds)
            frames[r["variant"]] = (idx, pos)
            for against, out in (((ref_idx, ref_pos, ref_mom), traj), (cut_frames, traj_cut)):
                if against is None:
                    continue
                common = {int(j): n for n, j in enumerate(against[0])}
                for n, j in enumerate(idx):
                    if int(j) in common:
                        out[ci, vi, j] = displacement(pos[n], against[1][common[int(j)]], h).mean() / a
                        if out is traj:
                            mdiff[ci, vi, j] = np.linalg.norm(mom[n] - against[2][common[int(j)]], axis=1).mean() / m0
            scalars["moment_error_final"][ci, vi] = converged_moment_error(ds, dict(snakemake.params.converged))
            log.info("%s/%s: trajectory error at %g s = %.3g a, final moment error %.3g",
                     case, r["variant"], t_traj, traj[ci, vi, n_frame - 1], scalars["moment_error_final"][ci, vi])
        if chaos in frames and "paper" in frames:
            (ic, pc), (ip, pp) = frames[chaos], frames["paper"]
            common = {int(j): n for n, j in enumerate(ip)}
            for n, j in enumerate(ic):
                if int(j) in common:
                    separation[ci, j] = displacement(pc[n], pp[common[int(j)]], h).mean() / a

    coords = {
        "case": ("case", cases),
        "variant": ("variant", variants),
        "time": ("time", np.arange(n_time) * every, {"units": "s", "long_name": "simulated time"}),
        "frame_time": ("frame_time", np.arange(n_frame) * every, {"units": "s", "long_name": "snapshot time"}),
        "N": ("case", [snakemake.params.cases[c]["N"] for c in cases], {"units": "1"}),
        "shear_rate": ("case", [float(snakemake.params.cases[c]["shear_rate"]) for c in cases], {"units": "1/s"}),
        "group": ("variant", [next(r["group"] for r in runs if r["variant"] == v) for v in variants]),
    }
    data = {m: (("case", "variant", "time"), series[m], {"units": UNITS[m]}) for m in SERIES}
    data["trajectory_error"] = (("case", "variant", "frame_time"), traj,
                                {"units": "1", "long_name": f"mean |r - r_{ref_name}| / a"})
    data["trajectory_error_cutref"] = (("case", "variant", "frame_time"), traj_cut,
                                       {"units": "1", "long_name": f"mean |r - r_{cutref}| / a"})
    data["moment_difference"] = (("case", "variant", "frame_time"), mdiff,
                                 {"units": "1", "long_name": f"mean |m - m_{ref_name}| / m0"})
    data["chaos_separation"] = (("case", "frame_time"), separation,
                                {"units": "1", "long_name": f"mean |r_{chaos} - r_paper| / a"})
    units = {"moment_error_final": "1", "run_seconds_per_step": "s", "dt": "s", "span": "s", "failed": "1"}
    for k, v in scalars.items():
        data[k] = (("case", "variant"), v, {"units": units[k]})
    data["error"] = (("case", "variant"), errors.astype(str))
    out = xr.Dataset(data, coords=coords)
    out.attrs.update(reference=ref_name, cutoff_reference=cutref, chaos_variant=chaos, sample_every=every,
                     trajectory_time=t_traj, steady_fraction=snakemake.params.steady_fraction)
    with atomic_output(snakemake.output[0]) as tmp:
        out.to_netcdf(tmp, engine="netcdf4")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
