"""One run of the accuracy study: simcore.run on a variant's complete parameters.

Writes simcore's run Dataset (SI units: position [m], moment [A m^2], stress
[Pa], time [s]) keeping the snapshots up to ``keep_frames_until`` [s] (the
short-time trajectory window) and the last one. With ``perturb`` > 0 the run
starts from simcore's random initial state of its seed displaced by Gaussian
noise of that rms per coordinate [a] (x, z wrapped, y clamped to [a, h - a]).

A run that stops with a SimulationError (an unstable variant) still writes a
file: no data, attributes ``failed = 1``, ``error`` (simcore's message) and
``error_step``; a successful run has ``failed = 0``.
"""

import time

import numba
import numpy as np
import xarray as xr

import simcore
from io_helpers import atomic_output, setup_log
from simcore.initial import random_state
from simcore.units import make_consts


def perturbed_initial(p, rms, seed=20111):
    """(positions (N, 3) [m], pinned (N,)): simcore's initial state plus noise of ``rms`` [a]."""
    pos = random_state(p, make_consts(p, np.float64))
    pos = pos + rms * np.random.default_rng(seed).standard_normal(pos.shape)
    h = p.h / p.a
    pos[:, 0] = np.mod(pos[:, 0], h)
    pos[:, 2] = np.mod(pos[:, 2], h)
    pos[:, 1] = np.clip(pos[:, 1], 1.0, h - 1.0)
    return pos * p.a, np.zeros(p.N, np.int8)


def main(snakemake):
    log = setup_log(snakemake)
    numba.set_num_threads(snakemake.threads)
    cfg = dict(snakemake.params.config)
    p = simcore.make_params(cfg)
    initial = perturbed_initial(p, snakemake.params.perturb) if snakemake.params.perturb else None
    log.info("N=%d shear_rate=%g dt=%g t_end=%g (%d steps), %s", p.N, p.shear_rate, p.dt, p.t_end,
             p.n_steps, {k: cfg[k] for k in ("dipole_model", "dipole_solver", "dipole_iterations",
                                               "dipole_tolerance", "moment_init", "cutoff", "precision")})
    t0 = time.perf_counter()
    try:
        ds = simcore.run(p, initial, progress=False)
    except simcore.SimulationError as e:
        log.warning("unstable: %s", e)
        attrs = {k: v for k, v in p.as_dict().items()}
        attrs.update(failed=1, error=str(e), error_step=-1 if e.step is None else int(e.step))
        ds = xr.Dataset(attrs=attrs)
    else:
        keep = (ds["frame_time"].values <= snakemake.params.keep_frames_until * (1 + 1e-9))
        keep[-1] = True
        ds = ds.isel(frame=np.flatnonzero(keep))
        ds.attrs.update(failed=0, perturb=float(snakemake.params.perturb))
    ds.attrs["wall_seconds"] = time.perf_counter() - t0
    log.info("done in %.1f s", ds.attrs["wall_seconds"])
    with atomic_output(snakemake.output[0]) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
