"""AMBER NetCDF trajectories: the convention's names and units, the chain
labels against networkx, OVITO and MDAnalysis reading a tiny run's export,
and the export as an initial state."""

import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

import simcore
from simcore.files.export import chain_index
from simcore.measure.metrics import contact_pairs
from reference import contact_pairs_brute, label_chains  # the brute-force and networkx references

REPO = Path(__file__).resolve().parents[2]

DT = 5e-8
TINY = {"N": 300, "t_end": 20 * DT, "shear_rate": 500.0, "metrics_every": 10, "snapshot_every": 10,
        "backend": "cpu", "seed": 3}
# float32 angstroms: half an ulp of the largest coordinate (h ~ 4.6e5 A: 0.03 A)
def f32_tol(values):
    return float(np.spacing(np.float32(np.abs(values).max()))) / 2


def simcore_cli(*args):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    run = d / "run.nc"
    simcore.run(TINY).to_netcdf(run, engine="netcdf4")
    traj = d / "traj.nc"
    res = simcore_cli("export", str(run), "--out", str(traj))
    assert res.returncode == 0, res.stderr
    ds = xr.open_dataset(run, engine="netcdf4").load()
    return ds, traj


def test_amber_convention(exported):
    ds, traj = exported
    n, h = ds.sizes["particle"], float(ds.attrs["h"])
    with netCDF4.Dataset(traj) as nc:
        assert nc.data_model == "NETCDF3_64BIT_OFFSET"
        assert nc.Conventions == "AMBER" and nc.ConventionVersion == "1.0"
        assert nc.program == "simcore" and nc.programVersion == simcore.__version__
        dims = {k: (v.size, v.isunlimited()) for k, v in nc.dimensions.items()}
        assert dims == {"frame": (3, True), "spatial": (3, False), "atom": (n, False),
                        "cell_spatial": (3, False), "cell_angular": (3, False), "label": (5, False)}
        v = nc.variables
        assert b"".join(v["spatial"][:]).decode() == "xyz"
        assert b"".join(v["cell_spatial"][:]).decode() == "abc"
        assert [b"".join(r).decode().strip() for r in v["cell_angular"][:]] == ["alpha", "beta", "gamma"]
        expect = {"time": (("frame",), "picosecond"), "coordinates": (("frame", "atom", "spatial"), "angstrom"),
                  "cell_lengths": (("frame", "cell_spatial"), "angstrom"),
                  "cell_angles": (("frame", "cell_angular"), "degree"), "moment": (("frame", "atom", "spatial"), "A m2")}
        for name, (dims_, units) in expect.items():
            assert v[name].dimensions == dims_ and v[name].units == units, name
        assert v["coordinates"].dtype == np.float32
        assert v["pinned"].dimensions == ("frame", "atom") and v["pinned"].dtype == np.int8
        assert list(v["pinned"].flag_values) == [-1, 0, 1] and v["pinned"].flag_meanings == "pinned_bottom free pinned_top"
        assert v["chain"].dimensions == ("frame", "atom")
        np.testing.assert_allclose(v["time"][:], [0.0, 10 * DT * 1e12, 20 * DT * 1e12], rtol=1e-12)
        np.testing.assert_allclose(v["cell_lengths"][:], np.full((3, 3), h * 1e10), rtol=1e-15)
        np.testing.assert_array_equal(v["cell_angles"][:], np.full((3, 3), 90.0))
        pos_a = ds.position.values * 1e10
        assert np.abs(v["coordinates"][:] - pos_a).max() <= f32_tol(pos_a)
        np.testing.assert_array_equal(v["moment"][:], ds.moment.values)
        np.testing.assert_array_equal(v["pinned"][:], ds.pinned.values)


def test_chain_labels_match_networkx(exported):
    ds, traj = exported
    h, r = float(ds.attrs["h"]), float(ds.attrs["contact"]) * float(ds.attrs["a"])
    with netCDF4.Dataset(traj) as nc:
        chains = np.asarray(nc.variables["chain"][:])
    assert (chains.max(axis=1) > 0).all()  # the random state already has touching pairs
    for f in range(ds.sizes["frame"]):
        pos = ds.position.values[f]
        ref, _, _ = label_chains(len(pos), contact_pairs_brute(pos, h, r), ds.pinned.values[f])
        np.testing.assert_array_equal(chains[f], ref)


@pytest.mark.parametrize("seed", range(6))
def test_contact_pairs_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    h, r = 1.0, 0.11
    pos = rng.uniform(0, h, (400, 3))
    pos[:10, 0] = rng.choice([0.0, h - 1e-12], 10)  # on the periodic faces
    pos[10:20, 1] = rng.choice([0.0, h], 10)  # on the walls: no pair across them
    got = contact_pairs(pos, h, r)
    np.testing.assert_array_equal(got, contact_pairs_brute(pos, h, r))
    ref_chain, _, _ = label_chains(len(pos), got, np.zeros(len(pos), np.int8))
    np.testing.assert_array_equal(chain_index(len(pos), got), ref_chain)


def test_mdanalysis_reads_positions_in_angstrom(exported):
    from MDAnalysis.coordinates.TRJ import NCDFReader

    ds, traj = exported
    h_a = float(ds.attrs["h"]) * 1e10
    reader = NCDFReader(str(traj))
    try:
        assert reader.n_frames == 3 and reader.n_atoms == ds.sizes["particle"]
        for f, ts in enumerate(reader):
            pos_a = ds.position.values[f] * 1e10
            assert np.abs(ts.positions - pos_a).max() <= f32_tol(pos_a)
            np.testing.assert_allclose(ts.dimensions, [h_a, h_a, h_a, 90, 90, 90], rtol=1e-6)
            assert ts.time == pytest.approx(float(ds.frame_time[f]) * 1e12, rel=1e-6, abs=1e-9)
    finally:
        reader.close()


def test_ovito_reads_positions_in_angstrom(exported):
    from ovito.io import import_file

    ds, traj = exported
    h_a = float(ds.attrs["h"]) * 1e10
    pipeline = import_file(str(traj))
    assert pipeline.source.num_frames == 3
    with netCDF4.Dataset(traj) as nc:
        chains = np.asarray(nc.variables["chain"][:])
    for f in range(3):
        data = pipeline.compute(f)
        pos_a = ds.position.values[f] * 1e10
        assert np.abs(np.asarray(data.particles.positions) - pos_a).max() <= f32_tol(pos_a)
        np.testing.assert_allclose(np.diag(np.asarray(data.cell)[:, :3]), [h_a] * 3, rtol=1e-6)
        # the extra per-atom variables arrive as particle properties
        np.testing.assert_array_equal(np.asarray(data.particles["pinned"]).ravel(), ds.pinned.values[f])
        np.testing.assert_array_equal(np.asarray(data.particles["chain"]).ravel(), chains[f])


def test_export_as_initial_state(exported, tmp_path):
    ds, traj = exported
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({**TINY, "t_end": DT, "snapshot_every": 1}))
    out = tmp_path / "again.nc"
    res = simcore_cli("run", str(cfg), "--initial", str(traj), "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    again = xr.open_dataset(out, engine="netcdf4")
    last_m = ds.position.values[-1]
    first = again.position.values[0]  # SI again, x and z wrapped into [0, h)
    tol = f32_tol(last_m * 1e10) * 1e-10
    assert np.abs(first - last_m).max() <= tol
    np.testing.assert_array_equal(again.pinned.values[0], ds.pinned.values[-1])


def test_initial_trajectory_of_another_box_is_refused(exported, tmp_path):
    _, traj = exported
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({**TINY, "phi": 0.2, "N": 300}))
    out = tmp_path / "no.nc"
    res = simcore_cli("run", str(cfg), "--initial", str(traj), "--out", str(out))
    assert res.returncode == 2 and "initial" in res.stderr and "cell length" in res.stderr
    assert not out.exists()


def test_export_without_frames_is_refused(tmp_path):
    run = tmp_path / "run.nc"
    simcore.run({**TINY, "snapshot_every": 0}).to_netcdf(run, engine="netcdf4")
    out = tmp_path / "traj.nc"
    res = simcore_cli("export", str(run), "--out", str(out))
    assert res.returncode == 2 and "no snapshot frames" in res.stderr
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))
