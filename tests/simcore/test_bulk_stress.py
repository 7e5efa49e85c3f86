"""The stress a rheometer sees beside the plate: the bulk shear stress (the
Irving-Kirkwood virial), the top plate's normal stress and the profile across
the gap (docs/MODEL.md, "Measurements"; simcore/measure/metrics.py).

The virial sigma_yx = -(1/V) sum_i y_i F_i,x, V = h^2 (h - 2a), is the pair
virial -(1/V) sum_{i<j} y_ij F_ij,x, since F_ji = -F_ij and y has no image.
Split by kind of particle, with the pinned layers at y = a and h - a,

    sigma_yx = -(1/V) [ (h - a) F_top + a F_bot + sum_free y_i F_i,x ],

and for a free particle the overdamped model (Eq. 18) balances the pair force
by the drag, F_i = C_d (v_i - shear_rate y_i x). With no force on the free
particles, F_bot = -F_top and sigma_yx = -(h - 2a) F_top / V = -F_top / h^2,
the plate stress.
"""

import numpy as np
import pytest
import xarray as xr

import reference
import simcore
from helpers import backend_for, random_positions
from simcore.testing import rel_err
from simcore.backends.cpu import kernels
from simcore.backends.cpu.backend import CPUBackend
from simcore.files.io import METRIC_ATTRS, PROFILE_ATTRS
from simcore.measure.metrics import METRICS, PROFILE_BINS, gap_profile, gap_volume, plane_stress, sample
from simcore.model.params import make_params
from simcore.model.units import Scales, make_consts

QUICK = {"N": 300, "shear_rate": 500.0, "dt": 4.0e-7, "moment_init": "warm", "dipole_iterations": 1}


@pytest.fixture(scope="module")
def evolved():
    """A sheared state after 120 steps (pinned layers on both walls), after begin_step():
    (params, backend, positions (N, 3) [m], pinned, forces (N, 3) [N], moments [A m^2])."""
    p = make_params(QUICK)
    be = backend_for(random_positions(p, seed=6), **QUICK)
    for _ in range(120):
        be.begin_step()
        be.finish_step()
    be.begin_step()
    s = Scales(p)
    pos, pinned = be.state()
    assert (pinned > 0).sum() >= 3 and (pinned < 0).sum() >= 3
    return p, be, pos * s.length, pinned.copy(), be.forces() * s.force, be.moments() * s.moment


def test_virial_matches_a_numpy_pair_sum(evolved):
    p, be, pos, pinned, force, moment = evolved
    fij = reference.pair_forces(p, pos, moment)  # all pairs, the model's formulas, SI
    assert rel_err(fij.sum(axis=1), force) < 1e-10
    np.testing.assert_allclose(fij, -fij.transpose(1, 0, 2), rtol=0, atol=1e-12 * np.abs(fij).max())
    d = reference.separations(pos, p.h)  # y_ij plain, x_ij and z_ij minimum image
    upper = np.triu(np.ones((p.N, p.N), bool), k=1)
    terms = d[..., 1] * fij[..., 0]
    virial = -terms[upper].sum() / gap_volume(p)
    got = sample(p, be)["stress_bulk"]
    assert got == pytest.approx(virial, rel=1e-9)
    assert got == pytest.approx(-np.sum(pos[:, 1] * force[:, 0]) / gap_volume(p), rel=1e-12)
    # not symmetrised: the dipole force is not central, so sigma_xy is another number
    sigma_xy = -(d[..., 0] * fij[..., 1])[upper].sum() / gap_volume(p)
    assert abs(sigma_xy - virial) > 0.05 * abs(virial)


def test_virial_splits_into_plates_and_the_free_particles_drag(evolved):
    p, be, pos, pinned, force, moment = evolved
    a, h, V = p.a, p.h, gap_volume(p)
    top, bottom, free = pinned > 0, pinned < 0, pinned == 0
    np.testing.assert_allclose(pos[top, 1], h - a, rtol=1e-15)  # the layers sit at the walls' contact
    np.testing.assert_allclose(pos[bottom, 1], a, rtol=1e-15)
    f_top, f_bot = force[top, 0].sum(), force[bottom, 0].sum()
    m = sample(p, be)
    split = -((h - a) * f_top + a * f_bot + np.sum(pos[free, 1] * force[free, 0])) / V
    assert m["stress_bulk"] == pytest.approx(split, rel=1e-10)
    assert m["stress"] == pytest.approx(-f_top / h**2, rel=1e-12)
    assert m["stress_normal"] == pytest.approx(force[top, 1].sum() / h**2, rel=1e-12)
    # the overdamped model's velocities at x_n: the pair force on a free particle is its drag
    s = Scales(p)
    c = make_consts(p, np.float64)
    vel = np.empty((p.N, 3))
    kernels.velocities(pos / s.length, force / s.force, pinned, c, vel)
    vel *= s.velocity
    drag = p.C_d * (vel - np.outer(p.shear_rate * pos[:, 1], [1.0, 0.0, 0.0]))
    assert rel_err(drag[free], force[free]) < 1e-12
    by_drag = -((h - a) * f_top + a * f_bot + np.sum(pos[free, 1] * drag[free, 0])) / V
    assert m["stress_bulk"] == pytest.approx(by_drag, rel=1e-10)
    assert abs(m["stress_bulk"] - m["stress"]) > 0.05 * abs(m["stress"])  # the drag carries load


def triple():
    """Three particles where only the two pinned ones feel a net pair force: A pinned to the
    bottom at (4, 1, 5) a, B to the top at (6, h - 1, 5) a, free C at their midpoint
    (5, h / 2, 5) a, h = 16.5 a (R_c = 8a reaches from C to A and B, not from A to B).
    Inversion through C maps A onto B, and the pair force is odd in r for equal moments,
    so C's two forces cancel exactly; A and B feel -F_CA and +F_CA."""
    h = 16.5
    n = 3
    phi = n * 4.0 / 3.0 * np.pi / h**3
    p = make_params({"N": n, "phi": phi, "shear_rate": 500.0})
    assert p.h / p.a == pytest.approx(h, rel=1e-12)
    h = p.h / p.a
    pos = np.array([[4.0, 1.0, 5.0], [6.0, h - 1.0, 5.0], [5.0, h / 2, 5.0]])
    pinned = np.array([-1, 1, 0], np.int8)
    return p, pos, pinned


def test_virial_equals_the_plate_stress_when_only_pinned_particles_carry_force():
    p, pos, pinned = triple()
    be = CPUBackend(p, np.float64, pos.copy(), pinned.copy())
    be.begin_step()
    f = be.forces()
    assert np.abs(f[2]).max() <= 1e-14 * np.abs(f[0]).max()  # the free particle: no net force
    assert abs(f[1, 0]) > 1e-5 and f[0, 0] == pytest.approx(-f[1, 0], rel=1e-14)
    # kernel units: sums [F_u], [F_u a]; V = h^2 (h - 2) a^3
    top, bottom, top_y, virial = be.stress_sums()
    hk = p.h / p.a
    assert -virial / (hk**2 * (hk - 2.0)) == pytest.approx(-top / hk**2, rel=1e-13)
    # SI, through the runner and the run file's variables
    ds = simcore.run({"N": p.N, "phi": p.phi, "shear_rate": p.shear_rate, "t_end": p.dt, "metrics_every": 1,
                      "backend": "cpu"}, (pos * p.a, pinned))
    assert ds["stress"].values[0] != 0
    assert ds["stress_bulk"].values[0] == pytest.approx(ds["stress"].values[0], rel=1e-13)
    assert ds["stress"].values[0] == pytest.approx(-top * Scales(p).stress / hk**2, rel=1e-13)


def test_planes_and_the_profile(evolved):
    p, be, pos, pinned, force, moment = evolved
    m = sample(p, be)
    y = pos[:, 1]
    highest_free = y[pinned == 0].max()
    assert plane_stress(p, pos, force, highest_free) == pytest.approx(m["stress"], rel=1e-12)
    assert plane_stress(p, pos, force, p.a) == pytest.approx(m["stress_bottom"], rel=1e-12)
    # the mean over the planes in [a, h - a] is the virial (midpoint rule on fine planes)
    planes = p.a + (np.arange(20000) + 0.5) * (p.h - 2 * p.a) / 20000
    assert plane_stress(p, pos, force, planes).mean() == pytest.approx(m["stress_bulk"], rel=2e-3)
    prof = gap_profile(p, pos, force, pinned)
    assert prof["stress"].shape == (PROFILE_BINS,)
    assert prof["stress"].mean() == pytest.approx(m["stress_bulk"], rel=1e-12)  # exact
    assert prof["lower"][0] == p.a and prof["upper"][-1] == p.h - p.a
    np.testing.assert_allclose(np.diff(prof["lower"]), (p.h - 2 * p.a) / PROFILE_BINS, rtol=1e-12)
    # bin means of the model's velocities
    s = Scales(p)
    vel = np.empty((p.N, 3))
    kernels.velocities(pos / s.length, force / s.force, pinned, make_consts(p, np.float64), vel)
    vel *= s.velocity
    k = np.clip(((y - p.a) // ((p.h - 2 * p.a) / PROFILE_BINS)).astype(int), 0, PROFILE_BINS - 1)
    assert prof["particles"].sum() == p.N
    for b in range(PROFILE_BINS):
        inside = k == b
        assert prof["particles"][b] == inside.sum()
        assert prof["velocity_x"][b] == pytest.approx(vel[inside, 0].mean(), rel=1e-12)
    assert prof["velocity_x"][-1] > prof["velocity_x"][0]  # the shear


def test_run_file_records_the_new_variables():
    cfg = {**QUICK, "t_end": 30 * 4.0e-7, "metrics_every": 10, "backend": "cpu"}
    ds = simcore.run(cfg)
    p = make_params(cfg)
    for name in METRICS:
        assert ds[name].attrs["units"] == METRIC_ATTRS[name][0] and ds[name].attrs["long_name"], name
    for name in ("stress_bulk", "stress_normal"):
        assert ds[name].dims == ("time",)
    assert "outward" in ds["stress_normal"].attrs["long_name"]  # the sign, stated
    for name in PROFILE_ATTRS:
        assert ds[name].dims == ("gap_bin",) and ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert ds["gap_bin"].attrs["units"] == "1"
    assert float(ds["stress_carrier"]) == pytest.approx(p.eta * p.shear_rate, rel=1e-15)
    assert ds["stress_carrier"].attrs["units"] == "Pa"
    # the profile is the last sample's: its mean is that sample's bulk stress
    assert float(ds["profile_stress"].mean()) == pytest.approx(float(ds["stress_bulk"][-1]), rel=1e-12)
    assert float(ds["gap_y_lower"][0]) == p.a and float(ds["gap_y_upper"][-1]) == p.h - p.a
    assert int(ds["profile_particles"].sum()) == p.N


def test_profile_survives_a_netcdf_round_trip(tmp_path):
    from helpers import check_cf_file

    ds = simcore.run({**QUICK, "t_end": 4.0e-7, "metrics_every": 1, "backend": "cpu"})
    path = tmp_path / "run.nc"
    ds.to_netcdf(path, engine="netcdf4")
    check_cf_file(path)
    with xr.open_dataset(path, engine="netcdf4") as back:
        for name in list(PROFILE_ATTRS) + ["stress_bulk", "stress_normal", "stress_carrier"]:
            np.testing.assert_array_equal(back[name].values, ds[name].values, err_msg=name)



@pytest.mark.parametrize("gap, sign", [(2.5, -1), (1.9, +1)])
def test_normal_stress_sign(gap, sign):
    """A free particle below a top-pinned one, along the field: at 2.5a the head-to-tail
    attraction pulls the plate in (negative), at 1.9a the contact repulsion pushes it out."""
    h = 16.5
    p = make_params({"N": 2, "phi": 2 * 4.0 / 3.0 * np.pi / h**3})
    h = p.h / p.a
    pos = np.array([[5.0, h - 1.0, 5.0], [5.0, h - 1.0 - gap, 5.0]])
    be = CPUBackend(p, np.float64, pos, np.array([1, 0], np.int8))
    be.begin_step()
    m = sample(p, be)
    assert np.sign(m["stress_normal"]) == sign
    assert m["stress_normal"] == pytest.approx(be.forces()[0, 1] * Scales(p).stress / h**2, rel=1e-14)
