"""Spectral radius of C_p T on chain states and close-packed clusters -> spectral.csv;
spectral.md and the figure from it.

Jacobi sweeps m <- C_p (H0 y + T m) converge only when rho(C_p T) < 1 (C_p T
is symmetric; the error shrinks by rho per sweep). States:

* the random initial state and the final frame of each short chain-forming
  run (the paper's physics, float64, at a stable dt);
* the quick study's final state (its final_state.nc, a declared input);
* close-packed clusters of touching spheres (nearest centres 2a apart), in a
  box wide enough for the minimum image (h >= 2 R_c): a straight chain along
  the field, and the fcc, hcp, bct (the chain lattice of MR fluids) and
  simple-cubic sites within a radius of a site.

Per state: rho (power iteration, simcore.measure.analysis.spectral_radius), the
lowest and highest eigenvalue of C_p T (an independent sparse build,
simcore.measure.analysis.dipole_eigenvalues), the
guard check (Jacobi to a relative change of 1e-10 in at most ``sweeps``
sweeps, and CG to a residual of 1e-10: sweeps/products used or simcore's
error message), and the rms moment error of the paper's 3 sweeps against the
CG moments.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

import simcore  # noqa: E402
from simcore.measure.analysis import cluster_state, dipole_eigenvalues, spectral_radius  # noqa: E402

from .common import failure_error, read_csv, write_csv, write_text  # noqa: E402
from .plotkit import save_figure  # noqa: E402

# the material's physics (the registry's physics group without what a cluster sets itself)
PHYSICAL = tuple(k for k in simcore.parameter_group("physics")
                 if k not in ("N", "shear_rate", "t_end", "dipole_model"))


def run_params(attrs):
    """simcore parameters of a run file from its attributes (SPEC keys only)."""
    return {k: np.asarray(attrs[k]).item() for k in simcore.SPEC  # netCDF gives numpy scalars
            if k in attrs and k not in ("snapshot_every", "checkpoint_every")}


def guard(prm, pos_m, sweeps):
    """(Jacobi result, CG result, 3-sweep moment error): counts or simcore's reasons (:func:`simcore.evaluate`)."""
    pinned = np.zeros(simcore.make_params(prm).N, np.int8)
    out = {}
    m_cg = None
    for name in ("jacobi", "cg"):
        cfg = dict(prm, dipole_model="mutual", dipole_tolerance=1e-10, dipole_iterations=sweeps,
                   backend="cpu", precision="float64", dipole_solver=name)
        try:
            ev = simcore.evaluate(cfg, pos_m, pinned)
        except simcore.SimulationError as e:
            out[name] = e.reason
        else:
            out[name] = f"converged in {ev.sweeps}"
            if name == "cg":
                m_cg = ev.moments
    err3 = math.nan
    if m_cg is not None:
        m3 = simcore.evaluate(dict(prm, dipole_model="mutual", dipole_solver="jacobi", dipole_tolerance=0.0,
                                   dipole_iterations=3, backend="cpu", precision="float64"), pos_m, pinned).moments
        err3 = float(np.sqrt(((m3 - m_cg) ** 2).sum(axis=1).mean() / (m_cg**2).sum(axis=1).mean()))
    return out["jacobi"], out["cg"], err3


def measure(name, kind, prm, pos_m, sweeps, log):
    rho, iters = spectral_radius(prm, pos_m, iterations=2000, tol=1e-7)
    lam_min, lam_max = dipole_eigenvalues(prm, pos_m)
    jac, cg, err3 = guard(prm, pos_m, sweeps)
    log.info("%s: N=%d rho=%.4f (%d iterations), eigenvalues in [%.4f, %.4f]; jacobi: %s; cg: %s",
             name, prm["N"], rho, iters, lam_min, lam_max, jac, cg)
    return {"state": name, "kind": kind, "N": prm["N"], "spectral_radius": rho, "power_iterations": iters,
            "lambda_min": lam_min, "lambda_max": lam_max,
            "jacobi_to_1e-10": jac, "cg_to_1e-10": cg, "three_sweep_moment_error": err3}


def render(rows, quick_path):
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
    lines += ["", f"Quick study final state ({quick_path}): included."]
    return "\n".join(lines) + "\n"


def spectral(spec, chain_paths, quick_final_state, out_path, log):
    """Every state of the module's list -> spectral.csv (``out_path``); ``spec``: the study's
    (its ``chains`` part, whose run files are ``chain_paths``, and its ``spectral``
    clusters and ``base``)."""
    chains, sp, base = spec.parts["chains"], spec.settings["spectral"], spec.settings["base"]
    sweeps = sp["sweeps"]
    rows = []
    for point, path in zip(chains.points, chain_paths):
        name = chains.coords[point]["state"]
        with xr.open_dataset(path) as ds:
            if int(ds.attrs.get("failed", 0)):
                raise failure_error(ds.attrs)
            prm = run_params(ds.attrs)
            for frame, label in ((0, "initial"), (-1, "final")):
                t = float(ds["frame_time"][frame]) * 1e3
                rows.append(measure(f"{name} t={t:g} ms", f"run {label}", prm,
                                    ds["position"].isel(frame=frame).values, sweeps, log))
    with xr.open_dataset(quick_final_state) as ds:
        prm = run_params(ds.attrs)
        rows.append(measure(f"quick final ({ds.attrs.get('point', '')}, t_end={ds.attrs['t_end']:g} s)",
                            "quick study final", prm, ds["position"].values.astype(np.float64), sweeps, log))
    for name, cluster in sp["clusters"].items():
        physics = {k: base[k] for k in PHYSICAL if k in base}
        prm, pos = cluster_state(cluster["lattice"], cluster.get("radius", 0.0), cluster.get("size", 0), physics)
        rows.append(measure(name, f"cluster ({cluster['lattice']})", prm, pos, sweeps, log))
    write_csv(out_path, rows)


NUMBERS = ("spectral_radius", "lambda_min", "lambda_max", "three_sweep_moment_error")


def spectral_report(csv_path, quick_final_state, out, log):
    """spectral.csv -> ``out`` md and the figure (png, pdf, caption)."""
    rows = read_csv(csv_path)
    for r in rows:
        for key in NUMBERS:
            r[key] = float(r[key])
    log.info("%d states", len(rows))
    write_text(out["md"], render(rows, quick_final_state))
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
    save_figure(fig, out, """Spectral radius of C_p T, the iteration matrix of the mutual-dipole Jacobi
sweeps (Eq. 12), by power iteration. Blue: the random initial state and the
final frame (0.2 ms) of short chain-forming runs (the paper's physics at dt =
4e-7 s) and the quick study's final state; green: close-packed
clusters of touching spheres (a straight chain along the field; fcc, hcp,
bct and simple-cubic balls); red: rho >= 1, where Jacobi sweeps diverge.
The dashed line is rho = 1. Numbers: spectral.md.
""", bbox_inches="tight")
