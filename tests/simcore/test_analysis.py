"""simcore.measure.analysis's time-series definitions (steady windows, strain windows, the
windowed peak, the chain-formation time) and power-law fits, against series
whose answers are known in closed form."""

import math

import numpy as np
import pytest

from simcore.measure.analysis import (fit_power_law, formation_time, local_exponents, steady, steady_mask, strain,
                              strain_window_mask, windowed_peak)

T = np.round(np.arange(0.0, 2.0e-3 + 1e-9, 1e-5), 12)  # 201 samples over 2 ms


def test_steady_is_the_mean_over_the_last_fraction():
    x = np.where(T >= 1e-3, 2.0, 0.0) + np.where(T >= 1.5e-3, 1.0, 0.0)
    assert steady_mask(T, 0.5).sum() == 101  # 1.0 ... 2.0 ms, both ends included
    mean, std = steady(T, x, 0.5)
    assert mean == pytest.approx((50 * 2.0 + 51 * 3.0) / 101)  # 1.00-1.49 ms: 2; 1.50-2.00 ms: 3
    assert std == pytest.approx(np.std(np.r_[np.full(50, 2.0), np.full(51, 3.0)]))
    x[-1] = np.nan  # a missing sample is left out
    assert steady(T, x, 0.5)[0] == pytest.approx((50 * 2.0 + 50 * 3.0) / 100)


def test_strain_windows_are_whole_units_of_strain():
    assert strain(T, 500.0)[-1] == pytest.approx(1.0)
    mask, k = strain_window_mask(T, 500.0, 0.5)  # strain 1: half of it is not a whole unit
    assert k == 0 and (mask == steady_mask(T, 0.5)).all()
    mask, k = strain_window_mask(T, 1000.0, 0.5)  # strain 2: the last unit, 1-2 ms
    assert k == 1 and T[mask][0] == pytest.approx(1e-3)
    mask, k = strain_window_mask(T, 3000.0, 0.5)  # strain 6: the last 3 units, 1-2 ms
    assert k == 3 and T[mask][0] == pytest.approx(1e-3)
    mask, k = strain_window_mask(T, 2500.0, 0.5)  # strain 5: the last 2 units, 1.2-2 ms
    assert k == 2 and T[mask][0] == pytest.approx(1.2e-3)
    mask, k = strain_window_mask(T, 0.0, 0.5)
    assert k == 0 and mask.sum() == 101


def test_the_windowed_peak_ignores_a_single_spike():
    x = np.sin(math.pi * T / 2e-3)  # peak 1 at 1 ms
    x_spiked = x.copy()
    x_spiked[20] = 5.0  # one noisy sample
    # at 500 1/s a strain window of 0.05 is 0.1 ms: 11 samples
    peak, when = windowed_peak(T, x_spiked, 500.0)
    window_mean = np.mean(np.sin(math.pi * np.arange(95, 106) * 1e-5 / 2e-3))
    assert peak == pytest.approx(window_mean, rel=1e-12) and when == pytest.approx(1e-3)
    assert windowed_peak(T, x, 500.0, width=1e-9)[0] == pytest.approx(1.0)  # one sample: the maximum
    # a window longer than the run: the mean of the whole run
    assert windowed_peak(T, x, 10.0)[0] == pytest.approx(np.mean(x))
    assert windowed_peak(T, x, 0.0, zero_rate_window=1e-4)[0] == pytest.approx(window_mean, rel=1e-12)


def test_formation_time_of_an_exponential_rise():
    """c falls linearly to 1.1 at 50 us, then rises as 1.1 + 0.1 (1 - exp(-(t - 50 us) / tau)):
    90 % of the rise to its 0.4 ms value is reached at t = 50 us - tau ln(1 - 0.9 (1 - e^-3.5))."""
    tau = 1e-4
    t = np.round(np.arange(0.0, 1e-3 + 1e-10, 1e-7), 13)
    c = np.where(t < 5e-5, 1.4 - 6000 * t, 1.1 + 0.1 * (1 - np.exp(-(t - 5e-5) / tau)))
    want = 5e-5 - tau * math.log(1 - 0.9 * (1 - math.exp(-3.5)))
    assert formation_time(t, c) == pytest.approx(want, rel=1e-4)
    assert math.isnan(formation_time(t[t < 3e-4], c[t < 3e-4]))  # ends before the reference time
    assert math.isnan(formation_time(t, np.full_like(t, 1.2)))  # never rises


# ---- the exponent fit ------------------------------------------------------------

@pytest.mark.parametrize("alpha, prefactor", [(2.0, 3.0e-7), (1.37, 5.0), (-0.5, 1.0)])
def test_fit_recovers_an_exact_power_law(alpha, prefactor):
    x = np.array([25e3, 50e3, 100e3, 200e3, 400e3])
    got, err, pref = fit_power_law(x, prefactor * x**alpha)
    assert got == pytest.approx(alpha, abs=1e-12)
    assert pref == pytest.approx(prefactor, rel=1e-9)
    assert err < 1e-10
    assert local_exponents(x, prefactor * x**alpha) == pytest.approx([alpha] * 4, abs=1e-12)


def test_fit_uncertainty_matches_the_scatter():
    """Log-normal noise of sigma on y: the slope's standard error is sigma / sqrt(Sxx)
    and the fitted slopes of many draws scatter by it."""
    rng = np.random.default_rng(1)
    x = np.repeat([0.10, 0.15, 0.25, 0.35], 3)  # three seeds per value
    sigma = 0.1
    sxx = ((np.log(x) - np.log(x).mean()) ** 2).sum()
    slopes, errs = [], []
    for _ in range(2000):
        y = 2.0e3 * x**1.5 * np.exp(rng.normal(0, sigma, x.size))
        a, e, _ = fit_power_law(x, y)
        slopes.append(a)
        errs.append(e)
    assert np.mean(slopes) == pytest.approx(1.5, abs=0.01)
    assert np.std(slopes) == pytest.approx(sigma / math.sqrt(sxx), rel=0.05)
    assert np.sqrt(np.mean(np.square(errs))) == pytest.approx(sigma / math.sqrt(sxx), rel=0.05)


def test_fit_with_two_values_has_no_uncertainty_and_bad_input_is_refused():
    a, err, _ = fit_power_law([1.0, 2.0], [3.0, 12.0])
    assert a == pytest.approx(2.0) and math.isnan(err)
    with pytest.raises(ValueError, match="two distinct"):
        fit_power_law([2.0, 2.0], [1.0, 3.0])
    with pytest.raises(ValueError, match="positive"):
        fit_power_law([1.0, 2.0, 3.0], [1.0, -1.0, 2.0])


@pytest.mark.parametrize("N", [2, 200])
def test_the_ends_of_the_dipole_spectrum_match_a_dense_build(N):
    """dipole_eigenvalues (sparse, k-d tree pairs, Lanczos) against numpy's eigvalsh of the dense
    C_p T built from tests/reference.py's all-pairs geometry: C_p T_ij = (chi_eff / 3) a^3
    (3 u u^T - I) / r^3 inside R_c; two touching spheres along the field give -chi_eff / 12
    and chi_eff / 12 in closed form (the pair's eigenvalues, as in test_dipoles.py)."""
    from reference import pair_geometry
    from simcore.measure.analysis import dipole_eigenvalues
    from simcore.model.params import make_params
    from simcore.testing import random_pinned

    cfg = {"N": N, "phi": 0.001 if N == 2 else 0.2}
    p = make_params(cfg)
    if N == 2:
        pos = np.array([[p.h / 2, p.h / 2 - p.a, p.h / 2], [p.h / 2, p.h / 2 + p.a, p.h / 2]])
    else:
        pos = random_pinned(p)[0] * p.a
    _, r, u, inside = pair_geometry(p, pos)
    blocks = (3 * u[..., :, None] * u[..., None, :] - np.eye(3)) * (p.a / r)[..., None, None] ** 3
    dense = np.where(inside[..., None, None], p.chi_eff / 3 * blocks, 0.0).transpose(0, 2, 1, 3).reshape(3 * N, 3 * N)
    want = np.linalg.eigvalsh(dense)
    lo, hi = dipole_eigenvalues(cfg, pos)
    assert lo == pytest.approx(want[0], rel=1e-6) and hi == pytest.approx(want[-1], rel=1e-6)
    if N == 2:
        assert lo == pytest.approx(-p.chi_eff / 12, rel=1e-9) and hi == pytest.approx(p.chi_eff / 12, rel=1e-9)
