"""A short chain-forming run for the spectral-radius measurement -> run.nc.

simcore.run on the given complete parameters (the paper's physics at a
stable dt); the run file keeps the first and the last frame (positions [m]).
"""

import numba

import simcore
from io_helpers import atomic_output, setup_log


def main(snakemake):
    log = setup_log(snakemake)
    numba.set_num_threads(snakemake.threads)
    ds = simcore.run(dict(snakemake.params.config), progress=False)
    log.info("N=%d shear_rate=%g: c/c0 = %.3f, L/L0 = %.3f at t = %g s", ds.attrs["N"], ds.attrs["shear_rate"],
             float(ds["c_over_c0"][-1]), float(ds["L_over_L0"][-1]), float(ds["time"][-1]))
    with atomic_output(snakemake.output[0]) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
