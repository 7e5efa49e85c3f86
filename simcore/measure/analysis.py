"""Diagnostics on a state, for the studies: the spectral radius of the dipole
iteration and the ends of C_p T's spectrum, lattice clusters, the box geometry, and the stress of an ideal
chain lattice with the classical point-dipole scaling (:mod:`simcore.model.chain_lattice`).

Jacobi sweeps m <- y + beta T m converge only when the spectral radius
rho(beta T) < 1 (beta T is C_p T in SI, symmetric). :func:`spectral_radius`
estimates rho by power iteration with the backend's sweep, on positions in
metres; values near 1 mean slow convergence, above 1 divergence.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.chain_lattice import ChainLattice, chain_lattice_stress, point_dipole_prefactor, point_dipole_stress
from ..model.geometry import distances, minimum_image
from ..model.params import Params, make_params


def spectral_radius(config, positions, iterations=300, seed=0, tol=1e-6):
    """rho(C_p T) for positions (N, 3) [m] of run ``config``; returns (rho, iterations used).

    The largest |eigenvalue| of the symmetric operator v -> beta T v, by power
    iteration from a random start: ||beta T v|| for unit v (which converges
    also when +rho and -rho are both eigenvalues), stopped when it changes by
    less than ``tol`` relative. Computed on the CPU in float64 with the fixed
    dipole model's evaluation for the geometry (so a state where the mutual
    sweeps diverge can still be measured).
    """
    from ..backends.registry import create

    p = config if isinstance(config, Params) else make_params(config)
    p = make_params(dict(p.as_dict(), dipole_model="fixed", backend="cpu", precision="float64"))
    be = create("cpu", p, np.asarray(positions, np.float64) / p.a, np.zeros(p.N, np.int8))
    be.begin_step()
    y = np.zeros((p.N, 3))
    y[:, 1] = 1.0
    v = np.random.default_rng(seed).standard_normal((p.N, 3))
    v /= np.linalg.norm(v)
    rho_old = rho = 0.0
    for k in range(1, iterations + 1):
        w = be.sweep(v) - y  # beta T v
        rho = float(np.linalg.norm(w))
        if rho == 0:
            return 0.0, k
        v = w / rho
        if k > 10 and abs(rho - rho_old) <= tol * rho:
            return rho, k
        rho_old = rho
    return rho, iterations


def dipole_eigenvalues(config, positions):
    """(lambda_min, lambda_max) of C_p T for positions (N, 3) [m] of run ``config``: a sparse
    build of the matrix independent of the backends' sweeps (their check), dimensionless.

    In units of a: (C_p T)_ij = beta (3 u u^T - I) / r^3 for 0 < r_ij < R_c, the pairs from
    scipy's periodic k-d tree (minimum image in x and z; y in a box of 4h, so never folded),
    beta = chi_eff / 3; the two ends of the spectrum by scipy's eigsh (Lanczos, tol 1e-8).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import eigsh
    from scipy.spatial import cKDTree

    p = config if isinstance(config, Params) else make_params(config)
    pos = np.asarray(positions, np.float64) / p.a
    h = p.h / p.a
    pts = pos.copy()
    pts[:, [0, 2]] = np.mod(pts[:, [0, 2]], h)
    pts[:, [0, 2]] = np.where(pts[:, [0, 2]] >= h, 0.0, pts[:, [0, 2]])
    pts[:, 1] = np.clip(pts[:, 1], 0.0, 4.0 * h * (1 - 1e-12))
    pairs = cKDTree(pts, boxsize=[h, 4.0 * h, h]).query_pairs(p.cutoff, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = minimum_image(pts[i] - pts[j], h)
    r = np.linalg.norm(d, axis=1)
    u = d / r[:, None]
    block = p.chi_eff / 3.0 * (3.0 * u[:, :, None] * u[:, None, :] - np.eye(3)) / r[:, None, None] ** 3
    rows = (3 * i[:, None, None] + np.arange(3)[None, :, None]).repeat(3, axis=2)
    cols = (3 * j[:, None, None] + np.arange(3)[None, None, :]).repeat(3, axis=1)
    n = 3 * p.N
    upper = coo_matrix((block.ravel(), (rows.ravel(), cols.ravel())), shape=(n, n)).tocsr()
    mat = upper + upper.T
    lo = eigsh(mat, k=1, which="SA", return_eigenvectors=False, tol=1e-8)[0]
    hi = eigsh(mat, k=1, which="LA", return_eigenvectors=False, tol=1e-8)[0]
    return float(lo), float(hi)


LATTICES = ("chain", "sc", "fcc", "hcp", "bct")


def lattice_sites(lattice, radius, size=0):
    """Sites (n, 3) of a close-packed cluster, in units of the sphere diameter d = 2a.

    Nearest neighbours are 1 apart (touching spheres). ``chain``: ``size``
    sites along y (the field); otherwise the sites of the lattice (sc, fcc,
    hcp, or bct with chains along y: a = sqrt(6) R, c = 2R) within ``radius``
    [a] of a site at the origin.
    """
    if lattice == "chain":
        return np.stack([np.zeros(size), np.arange(size, dtype=float), np.zeros(size)], axis=1)
    if lattice == "fcc":
        s = math.sqrt(2.0)
        cell, basis = np.eye(3) * s, s * np.array([[0, 0, 0], [0, .5, .5], [.5, 0, .5], [.5, .5, 0]])
    elif lattice == "sc":
        cell, basis = np.eye(3), np.zeros((1, 3))
    elif lattice == "hcp":
        c = math.sqrt(8.0 / 3.0)
        cell = np.array([[1, 0, 0], [.5, math.sqrt(3) / 2, 0], [0, 0, c]])
        basis = np.array([[0, 0, 0], [1 / 3, 1 / 3, .5]]) @ cell
    elif lattice == "bct":
        w = math.sqrt(6.0) / 2.0
        cell = np.diag([w, 1.0, w])
        basis = np.array([[0, 0, 0], [w / 2, 0.5, w / 2]])
    else:
        raise ValueError(f"lattice: unknown {lattice!r} (known: {', '.join(LATTICES)})")
    n = int(math.ceil(radius / 0.5)) + 2
    rng = np.arange(-n, n + 1)
    cells = np.array(np.meshgrid(rng, rng, rng, indexing="ij")).reshape(3, -1).T @ cell
    sites = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    keep = np.linalg.norm(sites, axis=1) <= radius / 2.0 + 1e-9  # radius is in a; sites in d = 2a
    return sites[keep]


def cluster_state(lattice, radius, size, physics):
    """(parameters, positions (n, 3) [m]) of a lattice cluster centred in a box of side >= 2 R_c.

    ``physics``: parameters of the model (a, cutoff, ... ; N and phi are set
    here: phi = n V_p / h^3 with h = 1.001 max(2 R_c, extent + 4a)). The
    parameters returned are a mapping with the mutual dipole model.
    """
    sites = lattice_sites(lattice, radius, size)
    a, cutoff = float(physics["a"]), float(physics["cutoff"])
    pos = sites * 2.0 * a
    pos -= pos.mean(axis=0)
    extent = 2.0 * np.abs(pos).max() + 4.0 * a
    h = 1.001 * max(2.0 * cutoff * a, extent)
    n = len(pos)
    prm = dict(physics, N=n, phi=n * 4.0 / 3.0 * math.pi * a**3 / h**3, dipole_model="mutual")
    p = make_params(prm)
    return prm, pos + p.h / 2.0


__all__ = ["spectral_radius", "dipole_eigenvalues", "lattice_sites", "cluster_state", "minimum_image", "distances", "LATTICES",
           "ChainLattice", "chain_lattice_stress", "point_dipole_stress", "point_dipole_prefactor",
           "TIME_QUANTUM", "steady_mask", "steady", "strain", "strain_window_mask", "windowed_peak",
           "formation_time", "fit_power_law", "local_exponents", "series_error"]


# ---- time series: steady windows, strain, peaks, formation times, power laws -------------------
#
# The one place these are defined; the studies (paper, accuracy, sensitivity,
# reproduction) and the GPU check call them. Times t are sample times [s]
# (ascending), x the sampled values.

TIME_QUANTUM = 1e-12  # [s]: sample times closer than this are the same time


def steady_mask(t, fraction, end=None):
    """Samples in the last ``fraction`` of the span [t_0, end] (the steady window), (n,) bool.

    ``end`` [s]: the end of the span, default the last sample (a study that
    compares runs over a common span gives it; samples after it are outside).
    """
    t = np.asarray(t, np.float64)
    end = t[-1] if end is None else end
    start = end - fraction * (end - t[0])
    return (t >= start - 0.5 * TIME_QUANTUM) & (t <= end + 0.5 * TIME_QUANTUM)


def steady(t, x, fraction, end=None):
    """(mean, std) of ``x`` over the steady window (:func:`steady_mask`); NaN samples ignored."""
    x = np.asarray(x, np.float64)[steady_mask(t, fraction, end)]
    x = x[np.isfinite(x)]
    return (float(np.mean(x)), float(np.std(x))) if x.size else (math.nan, math.nan)


def series_error(t, x, ref):
    """The error of a time series against a reference on the same sample times:
    rms over the samples t > 0 of x(t) - ref(t), over the mean |ref(t)| [1].

    Samples where either is not finite are left out (a run that did not sample
    there, or stopped); t = 0, the common initial state, is not counted. NaN
    when no sample is left or the reference is zero.
    """
    t, x, ref = (np.asarray(v, np.float64) for v in (t, x, ref))
    ok = np.isfinite(x) & np.isfinite(ref) & (t > 0)
    if not ok.any():
        return math.nan
    scale = np.mean(np.abs(ref[ok]))
    return float(np.sqrt(np.mean((x[ok] - ref[ok]) ** 2)) / scale) if scale > 0 else math.nan


def strain(t, shear_rate):
    """Nominal strain gamma = shear_rate t [1] of the plates (the x-period is h, so their
    relative alignment repeats every unit of strain)."""
    return shear_rate * np.asarray(t, np.float64)


def strain_window_mask(t, shear_rate, fraction):
    """The steady window in whole units of strain, and whether it is one.

    With gamma_end = shear_rate t_end and k = floor(fraction gamma_end + 1e-9):
    if k >= 1, the last k units of strain, t >= t_end - k / shear_rate (so
    the average spans whole periods of the plates' alignment); otherwise (a
    run shorter than 1/fraction units of strain, or no shear) the last
    ``fraction`` of the span, as :func:`steady_mask`. Returns ((n,) bool, k).
    """
    t = np.asarray(t, np.float64)
    g_end = shear_rate * (t[-1] - t[0])
    k = int(math.floor(fraction * g_end + 1e-9)) if shear_rate > 0 else 0
    if k < 1:
        return steady_mask(t, fraction), 0
    return t >= t[-1] - k / shear_rate - 0.5 * TIME_QUANTUM, k


def windowed_peak(t, x, shear_rate, width=0.05, zero_rate_window=1e-4):
    """The largest mean of ``x`` over a window of ``width`` units of strain, and its centre time.

    A robust peak: the largest single sample grows with noise and with run
    length, the mean over a strain window of 0.05 does not. Windows start at
    each sample and must end inside the run ([t_i, t_i + width / shear_rate]);
    without shear (no strain) the window is ``zero_rate_window`` seconds. A
    window holds at least one sample. Returns (peak, time of the window's
    centre); (NaN, NaN) without finite samples.
    """
    t = np.asarray(t, np.float64)
    x = np.asarray(x, np.float64)
    span = width / shear_rate if shear_rate > 0 else zero_rate_window
    best, best_t = -math.inf, math.nan
    ok = np.isfinite(x)
    csum = np.concatenate([[0.0], np.cumsum(np.where(ok, x, 0.0))])
    ccount = np.concatenate([[0], np.cumsum(ok)])
    ends = np.searchsorted(t, t + span + 0.5 * TIME_QUANTUM, side="right")
    for i in range(t.size):
        if t[i] + span > t[-1] + 0.5 * TIME_QUANTUM and i > 0:
            break  # this window and every later one would run past the end
        j = ends[i]
        n = ccount[j] - ccount[i]
        if n == 0:
            continue
        mean = (csum[j] - csum[i]) / n
        if mean > best:
            best, best_t = mean, 0.5 * (t[i] + t[j - 1])
    return (float(best), float(best_t)) if math.isfinite(best) else (math.nan, math.nan)


def formation_time(t, c, reference_time=4e-4, level=0.9):
    """The chain-formation time: the first time after its early minimum that c/c0 has
    recovered ``level`` of its rise to its value at ``reference_time``.

    c/c0 first falls (the initial push-off leaves touching pairs that
    separate), reaches a minimum c_min at t_min, then rises as chains form.
    With c_ref the value at ``reference_time`` (linear interpolation), the
    formation time is the first t > t_min with c(t) >= c_min + level
    (c_ref - c_min). NaN when the run ends before ``reference_time`` or c/c0
    does not rise.
    """
    t = np.asarray(t, np.float64)
    c = np.asarray(c, np.float64)
    if t[-1] < reference_time - 0.5 * TIME_QUANTUM:
        return math.nan
    c_ref = float(np.interp(reference_time, t, c))
    early = t <= reference_time + 0.5 * TIME_QUANTUM
    i_min = int(np.argmin(np.where(early, c, np.inf)))
    c_min = float(c[i_min])
    if not c_ref > c_min:
        return math.nan
    target = c_min + level * (c_ref - c_min)
    after = np.flatnonzero((np.arange(t.size) > i_min) & (c >= target))
    if not after.size:
        return math.nan
    j = int(after[0])
    # interpolate between the last sample below and the first at or above the target
    t0, t1, c0_, c1 = t[j - 1], t[j], c[j - 1], c[j]
    return float(t0 + (target - c0_) * (t1 - t0) / (c1 - c0_)) if c1 > c0_ else float(t1)


def fit_power_law(x, y):
    """Least-squares fit of y = A x^alpha on the logs: (alpha, stderr of alpha, A).

    ``x``, ``y``: 1-d arrays of positive values (repeated x allowed: seeds).
    stderr = sqrt(sum r^2 / (n - 2) / sum (log x - mean)^2), the standard error of
    the slope from the residuals r; NaN when n = 2.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(x > 0) and np.all(y > 0)):
        raise ValueError("a power-law fit needs positive, finite x and y")
    lx, ly = np.log(x), np.log(y)
    if lx.size < 2 or np.ptp(lx) == 0:
        raise ValueError("a power-law fit needs at least two distinct x values")
    sxx = float(((lx - lx.mean()) ** 2).sum())
    alpha = float(((lx - lx.mean()) * (ly - ly.mean())).sum() / sxx)
    intercept = float(ly.mean() - alpha * lx.mean())
    n = lx.size
    stderr = math.sqrt(float(((ly - (intercept + alpha * lx)) ** 2).sum()) / (n - 2) / sxx) if n > 2 else math.nan
    return alpha, stderr, math.exp(intercept)


def local_exponents(x, y):
    """d log y / d log x between successive distinct x (y averaged over repeats)."""
    xs = np.unique(np.asarray(x, float))
    ym = np.array([np.mean(np.asarray(y, float)[np.asarray(x, float) == v]) for v in xs])
    return [float(np.log(ym[i + 1] / ym[i]) / np.log(xs[i + 1] / xs[i])) for i in range(len(xs) - 1)]
