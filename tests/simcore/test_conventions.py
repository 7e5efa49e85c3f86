"""netCDF conventions of the run file, read back with netCDF4: CF-1.10,
pinned's flags, no _FillValue on coordinate variables, no coordinates
attribute naming a variable the file lacks. (The aggregated datasets:
tests/workflow/test_workflow.py::test_datasets_follow_cf.)"""

import netCDF4
import pytest
import xarray as xr
from helpers import check_cf_file

import simcore
from simcore.files.io import cf_ready, write_atomic

TINY = {"N": 300, "t_end": 10 * 5e-8, "metrics_every": 5, "snapshot_every": 5, "backend": "cpu"}


@pytest.mark.parametrize("writer", ["write_atomic", "to_netcdf"])
def test_run_file_conventions(tmp_path, writer):
    ds = simcore.run(TINY)
    path = tmp_path / "run.nc"
    if writer == "write_atomic":
        write_atomic(ds, str(path))
    else:  # a user's own write of simcore.run's Dataset
        ds.to_netcdf(path, engine="netcdf4")
    names = check_cf_file(path)
    assert {"time", "step", "frame_time", "frame_step", "particle", "axis", "pinned"} <= names
    with netCDF4.Dataset(path) as nc:
        assert nc.variables["stress"].coordinates == "step"  # step is in the run file: not dangling


def test_cf_ready_removes_a_dangling_coordinates_attribute(tmp_path):
    path = tmp_path / "run.nc"
    simcore.run(TINY).to_netcdf(path, engine="netcdf4")
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ts = ds[["stress", "c"]].load().drop_vars("step")
    assert ts["stress"].encoding.get("coordinates") == "step"  # what xarray carries over
    out = tmp_path / "ts.nc"
    cf_ready(ts).to_netcdf(out, engine="netcdf4")
    check_cf_file(out)
    with netCDF4.Dataset(out) as nc:
        assert "coordinates" not in nc.variables["stress"].ncattrs()
