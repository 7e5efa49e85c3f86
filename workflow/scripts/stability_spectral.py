"""Spectral radius of C_p T on chain states and close-packed clusters -> spectral.csv, .md, figure.

Jacobi sweeps m <- C_p (H0 y + T m) converge only when rho(C_p T) < 1 (C_p T
is symmetric; the error shrinks by rho per sweep). States:

* the random initial state and the final frame of each short chain-forming
  run (the paper's physics, float64, at a stable dt);
* the quick study's final state (results/quick/final_state.nc) when present;
* close-packed clusters of touching spheres (nearest centres 2a apart), in a
  box wide enough for the minimum image (h >= 2 R_c): a straight chain along
  the field, and the fcc, hcp, bct (the chain lattice of MR fluids) and
  simple-cubic sites within a radius of a site.

Per state: rho (power iteration, simcore.analysis.spectral_radius), the
lowest and highest eigenvalue of C_p T (an independent sparse build, scipy
eigsh), the
guard check (Jacobi to a relative change of 1e-10 in at most ``sweeps``
sweeps, and CG to a residual of 1e-10: sweeps/products used or simcore's
error message), and the rms moment error of the paper's 3 sweeps against the
CG moments.
"""

import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from io_helpers import atomic_output, setup_log, write_text  # noqa: E402
from simcore import SimulationError  # noqa: E402
from simcore.analysis import spectral_radius  # noqa: E402
from simcore.params import SPEC, make_params  # noqa: E402
from simcore.runner import make_backend  # noqa: E402

PHYSICAL = ("phi", "a", "mu_f", "mu_p", "H0", "eta", "cutoff", "contact", "k_rep", "repulsion_Q", "seed")


def lattice_sites(lattice, radius, size):
    """Sites (n, 3) in units of the sphere diameter d = 2a, nearest neighbours 1 apart."""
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
    elif lattice == "bct":  # chains along y (the field), a = sqrt(6) R, c = 2R (R = d/2)
        w = math.sqrt(6.0) / 2.0
        cell = np.diag([w, 1.0, w])
        basis = np.array([[0, 0, 0], [w / 2, 0.5, w / 2]])
    else:
        raise ValueError(lattice)
    n = int(math.ceil(radius / 0.5)) + 2
    rng = np.arange(-n, n + 1)
    cells = np.array(np.meshgrid(rng, rng, rng, indexing="ij")).reshape(3, -1).T @ cell
    sites = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    keep = np.linalg.norm(sites, axis=1) <= radius / 2.0 + 1e-9  # radius is in a; sites in d = 2a
    return sites[keep]


def cluster_state(spec, base):
    """(params dict, positions (n, 3) [m]) of a cluster centred in a box of side >= 2 R_c."""
    sites = lattice_sites(spec["lattice"], spec.get("radius", 0.0), spec.get("size", 0))
    a, cutoff = float(base["a"]), float(base["cutoff"])
    pos = sites * 2.0 * a
    pos -= pos.mean(axis=0)
    extent = 2.0 * np.abs(pos).max() + 4.0 * a
    h = 1.001 * max(2.0 * cutoff * a, extent)
    n = len(pos)
    phi = n * 4.0 / 3.0 * math.pi * a**3 / h**3
    prm = dict({k: base[k] for k in PHYSICAL if k in base}, N=n, phi=phi, dipole_model="mutual")
    p = make_params(prm)
    return prm, pos + p.h / 2.0


def run_params(attrs):
    """simcore parameters of a run file from its attributes (SPEC keys only)."""
    return {k: np.asarray(attrs[k]).item() for k in SPEC  # netCDF gives numpy scalars
            if k in attrs and k not in ("snapshot_every", "checkpoint_every")}


def guard(prm, pos_m, sweeps):
    """(Jacobi result, CG result, 3-sweep moment error): counts or simcore's messages."""
    p0 = make_params(prm)
    pinned = np.zeros(p0.N, np.int8)
    out = {}
    m_cg = None
    for name, changes in (("jacobi", {"dipole_solver": "jacobi"}), ("cg", {"dipole_solver": "cg"})):
        p = make_params(dict(prm, dipole_model="mutual", dipole_tolerance=1e-10, dipole_iterations=sweeps,
                             backend="cpu", precision="float64", **changes))
        be = make_backend("cpu", p, np.float64, pos_m / p.a, pinned)
        try:
            m, _ = be.begin_step()
            out[name] = f"converged in {be.sweeps}"
            if name == "cg":
                m_cg = m
        except SimulationError as e:
            out[name] = str(e).split(": ", 1)[1] if ": " in str(e) else str(e)
    err3 = math.nan
    if m_cg is not None:
        p = make_params(dict(prm, dipole_model="mutual", dipole_solver="jacobi", dipole_tolerance=0.0,
                             dipole_iterations=3, backend="cpu", precision="float64"))
        be = make_backend("cpu", p, np.float64, pos_m / p.a, pinned)
        m3, _ = be.begin_step()
        err3 = float(np.sqrt(((m3 - m_cg) ** 2).sum(axis=1).mean() / (m_cg**2).sum(axis=1).mean()))
    return out["jacobi"], out["cg"], err3


def extreme_eigenvalues(prm, pos_m):
    """(lambda_min, lambda_max) of C_p T, an independent sparse build of the matrix.

    In units of a: (beta T)_ij = beta (3 u u^T - I) / r^3 for 0 < r_ij < R_c
    (minimum image in x and z), beta = chi_eff / 3; scipy's eigsh (Lanczos).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import eigsh
    from scipy.spatial import cKDTree

    p = make_params(prm)
    pos = pos_m / p.a
    h = p.h / p.a
    pts = pos.copy()
    pts[:, [0, 2]] = np.mod(pts[:, [0, 2]], h)
    pts[:, [0, 2]] = np.where(pts[:, [0, 2]] >= h, 0.0, pts[:, [0, 2]])
    pts[:, 1] = np.clip(pts[:, 1], 0.0, 4.0 * h * (1 - 1e-12))
    pairs = cKDTree(pts, boxsize=[h, 4.0 * h, h]).query_pairs(p.cutoff, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = pts[i] - pts[j]
    d[:, [0, 2]] -= h * np.rint(d[:, [0, 2]] / h)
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


def measure(name, kind, prm, pos_m, sweeps, log):
    rho, iters = spectral_radius(prm, pos_m, iterations=2000, tol=1e-7)
    lam_min, lam_max = extreme_eigenvalues(prm, pos_m)
    jac, cg, err3 = guard(prm, pos_m, sweeps)
    log.info("%s: N=%d rho=%.4f (%d iterations), eigenvalues in [%.4f, %.4f]; jacobi: %s; cg: %s",
             name, prm["N"], rho, iters, lam_min, lam_max, jac, cg)
    return {"state": name, "kind": kind, "N": prm["N"], "spectral_radius": rho, "power_iterations": iters,
            "lambda_min": lam_min, "lambda_max": lam_max,
            "jacobi_to_1e-10": jac, "cg_to_1e-10": cg, "three_sweep_moment_error": err3}


def render(rows, quick_path, quick_found):
    lines = [
        "# Spectral radius of C_p T (the Jacobi iteration matrix of the mutual dipoles)",
        "",
        "Jacobi sweeps converge when rho < 1, by a factor rho per sweep; CG needs only I - C_p T "
        "positive definite (lowest eigenvalue of I - C_p T = 1 - highest of C_p T > 0). rho: simcore's "
        "power iteration; eigenvalues: an independent sparse build of C_p T, scipy eigsh. Guard check: Jacobi to a "
        "relative change of 1e-10 and CG to a residual of 1e-10 from the cold start (sweeps / products "
        "used, or simcore's error). 3-sweep error: rms |m_3 - m_CG| / rms |m_CG| of the paper's 3 sweeps.",
        "",
        "| state | kind | N | rho(C_p T) | lowest, highest eigenvalue | Jacobi to 1e-10 | CG to 1e-10 | 3-sweep moment error |",
        "| --- | --- | ---: | ---: | ---: | --- | --- | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r['state']} | {r['kind']} | {r['N']} | {r['spectral_radius']:.4f} "
                     f"| {r['lambda_min']:.4f}, {r['lambda_max']:.4f} | {r['jacobi_to_1e-10'][:110]} "
                     f"| {r['cg_to_1e-10'][:110]} | {r['three_sweep_moment_error']:.3g} |")
    lines += ["", f"Quick study final state ({quick_path}): " + ("included." if quick_found else "not on disk when this ran.")]
    return "\n".join(lines) + "\n"


def main(snakemake):
    log = setup_log(snakemake)
    prm_all = snakemake.params
    rows = []
    for name, path in zip(prm_all.chain_names, snakemake.input.chains):
        with xr.open_dataset(path) as ds:
            prm = run_params(ds.attrs)
            for frame, label in ((0, "initial"), (-1, "final")):
                t = float(ds["frame_time"][frame]) * 1e3
                rows.append(measure(f"{name} t={t:g} ms", f"run {label}", prm,
                                    ds["position"].isel(frame=frame).values, prm_all.sweeps, log))
    quick = prm_all.quick_final_state
    found = os.path.exists(quick)
    if found:
        with xr.open_dataset(quick) as ds:
            prm = run_params(ds.attrs)
            rows.append(measure(f"quick final ({ds.attrs.get('point', '')}, t_end={ds.attrs['t_end']:g} s)",
                                "quick study final", prm, ds["position"].values.astype(np.float64), prm_all.sweeps, log))
    else:
        log.info("%s not present: the quick study's final state is not measured", quick)
    for name, spec in prm_all.clusters.items():
        prm, pos = cluster_state(spec, prm_all.base)
        rows.append(measure(name, f"cluster ({spec['lattice']})", prm, pos, prm_all.sweeps, log))
    with atomic_output(snakemake.output.csv) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    write_text(snakemake.output.md, render(rows, quick, found))
    fig, ax = plt.subplots(figsize=(7, 0.32 * len(rows) + 1.5))
    y = np.arange(len(rows))
    colours = ["C3" if r["spectral_radius"] >= 1 else ("C0" if r["kind"].startswith("run") or r["kind"].startswith("quick")
               else "C2") for r in rows]
    ax.barh(y, [r["spectral_radius"] for r in rows], color=colours)
    ax.axvline(1.0, color="k", ls="--", lw=1)
    ax.set_yticks(y)
    ax.set_yticklabels([f"{r['state']} (N={r['N']})" for r in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("rho(C_p T)")
    for i, r in enumerate(rows):
        ax.text(r["spectral_radius"], i, f" {r['spectral_radius']:.3f}", va="center", fontsize=7)
    for key in ("png", "pdf"):
        with atomic_output(snakemake.output[key]) as tmp:
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format=key)
    plt.close(fig)
    write_text(snakemake.output.caption, """Spectral radius of C_p T, the iteration matrix of the mutual-dipole Jacobi
sweeps (Eq. 12), by power iteration. Blue: the random initial state and the
final frame (0.2 ms) of short chain-forming runs (the paper's physics at dt =
4e-7 s) and the quick study's final state when present; green: close-packed
clusters of touching spheres (a straight chain along the field; fcc, hcp,
bct and simple-cubic balls); red: rho >= 1, where Jacobi sweeps diverge.
The dashed line is rho = 1. Numbers: spectral.md.
""")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
