"""Parameters, validation and the reference numbers of the model."""

import math

import pytest

from simcore.model.params import ConfigError, make_params, parse_assignment


def test_reference_numbers():
    # docs/MODEL.md, "Reference numbers for tests"
    p = make_params({})
    assert p.chi_eff == pytest.approx(2.99550, abs=5e-6)
    assert p.C_p == pytest.approx(5.3798e-16, rel=1e-4)
    assert p.m0 == pytest.approx(5.3798e-11, rel=1e-4)
    assert p.C_d == pytest.approx(1.6493e-5, rel=1e-4)
    assert p.F0 == pytest.approx(3.6162e-7, rel=1e-4)
    assert p.C_d * p.a / p.F0 == pytest.approx(1.596e-4, rel=1e-3)
    assert p.n_steps == 40000


@pytest.mark.parametrize("N, h_mm", [(1380, 0.0997), (10480, 0.1960), (103100, 0.4200), (1000000, 0.8956)])
def test_box_sides(N, h_mm):
    assert make_params({"N": N}).h * 1e3 == pytest.approx(h_mm, abs=6e-5)


def test_derived_metrics_scales():
    p = make_params({"N": 10480})
    assert p.L0 == pytest.approx(p.h / (2 * p.a))
    assert p.c0 == pytest.approx(p.N * (1 - 2 * p.a / p.h))


@pytest.mark.parametrize(
    "cfg, key",
    [
        ({"bogus": 1}, "bogus"),
        ({"N": "many"}, "N"),
        ({"N": 2.5}, "N"),
        ({"N": 1}, "N"),
        ({"N": True}, "N"),
        ({"phi": 0.6}, "phi"),
        ({"phi": 0.0}, "phi"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-8}, "dt"),
        ({"dipole_model": "quadrupole"}, "dipole_model"),
        ({"repulsion_Q": 3}, "repulsion_Q"),
        ({"precision": "float16"}, "precision"),
        ({"cutoff": 1.5}, "cutoff"),
        ({"shear_rate": float("nan")}, "shear_rate"),
        ({"N": 200}, "N"),  # h < 2 R_c at phi = 0.25, cutoff 8
        ({"metrics_every": 0}, "metrics_every"),
        ({"t_end": 1e-9}, "t_end"),
    ],
)
def test_bad_values_name_their_key(cfg, key):
    with pytest.raises(ConfigError) as e:
        make_params(cfg)
    assert e.value.key == key
    assert str(e.value).startswith(key)


def test_smallest_box_is_accepted():
    # h >= 2 R_c: N = 245 is the smallest at phi = 0.25, cutoff 8; N = 2 in a dilute box
    assert make_params({"N": 245}).h >= 16 * 3.5e-6
    assert make_params({"N": 2, "phi": 0.001}).N == 2


def test_yaml_style_numbers():
    assert make_params({"H0": "1e5"}).H0 == 1e5
    assert make_params({"N": 1380.0}).N == 1380
    assert parse_assignment("shear_rate=500") == ("shear_rate", 500)
    assert parse_assignment("dipole_model=fixed") == ("dipole_model", "fixed")
    assert math.isclose(parse_assignment("dt=2.0e-7")[1], 2e-7)
