"""The mutual-dipole solvers on fixed states -> solvers.csv, solvers.md.

States: the random initial state of a case (``initial``) or the final frame
of the case's paper run (``final``, chains formed). For each solver setting
(the paper's Jacobi sweeps, Jacobi to a tolerance, conjugate gradients, the
fixed model) one force evaluation from the cold start C_p H0 y is compared
with the converged moments m* and forces F* at the same positions:

* moment_error_rms = rms |m - m*| / rms |m*|, moment_error_max = max_i |m_i - m*_i| / |m*_i|;
* force_error_rms = rms |F - F*| / rms |F*| (pair forces, all particles);
* products_per_evaluation: sweeps (Jacobi) or matrix-vector products (CG);
* seconds_per_evaluation [s]: median over ``repeats`` evaluations, one thread
  (neighbour geometry, moments and forces: one of the two evaluations of a step).

spectral_radius is rho(C_p T) of the state (power iteration), which sets the
Jacobi convergence factor per sweep.
"""

import csv
import statistics
import time

import numba
import numpy as np
import xarray as xr

from io_helpers import atomic_output, setup_log, write_text
from simcore import SimulationError
from simcore.analysis import spectral_radius
from simcore.initial import random_state
from simcore.params import make_params
from simcore.runner import make_backend
from simcore.units import make_consts


def state_positions(path, frame, p):
    """(positions (N, 3) [m], pinned (N,)) of the state."""
    if frame == "initial":
        return random_state(p, make_consts(p, np.float64)) * p.a, np.zeros(p.N, np.int8)
    with xr.open_dataset(path) as ds:
        return ds["position"].isel(frame=-1).values, ds["pinned"].isel(frame=-1).values


def evaluate(prm, pos_m, pinned, repeats):
    """(moments [m0], forces [F_u], products, seconds per evaluation) of one cold evaluation."""
    p = make_params(prm)
    be = make_backend("cpu", p, np.float64, pos_m / p.a, pinned)
    m, f = be.begin_step()
    products = be.sweeps
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        be.begin_step()
        times.append(time.perf_counter() - t0)
    return m, f, products, statistics.median(times)


def rms(a):
    return float(np.sqrt((np.asarray(a) ** 2).sum(axis=1).mean()))


def render(rows):
    lines = [
        "# Mutual-dipole solvers on fixed states",
        "",
        "One force evaluation from the cold start, against the moments converged by CG to 1e-12. "
        "Errors: rms over particles, relative to the rms converged value. "
        "Time: median of repeated evaluations on one thread (geometry, moments, forces).",
    ]
    for state in dict.fromkeys(r["state"] for r in rows):
        sub = [r for r in rows if r["state"] == state]
        lines += ["", f"## {state} (N = {sub[0]['N']}, rho(C_p T) = {sub[0]['spectral_radius']:.4f})", "",
                  "| setting | products / evaluation | ms / evaluation | moment error (rms) | moment error (max) "
                  "| force error (rms) | status |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | --- |"]
        for r in sub:
            lines.append(f"| {r['setting']} | {r['products_per_evaluation']} | {1e3 * r['seconds_per_evaluation']:.3g} "
                         f"| {r['moment_error_rms']:.3g} | {r['moment_error_max']:.3g} | {r['force_error_rms']:.3g} "
                         f"| {r['status']} |")
    return "\n".join(lines) + "\n"


def main(snakemake):
    log = setup_log(snakemake)
    numba.set_num_threads(1)
    rows = []
    for path, (state, settings) in zip(snakemake.input.states, snakemake.params.settings.items()):
        conv = settings["converged"]
        p = make_params(conv)
        pos_m, pinned = state_positions(path, snakemake.params.frames[state], p)
        rho, _ = spectral_radius(p, pos_m)
        m_star, f_star, n_star, _ = evaluate(conv, pos_m, pinned, 1)
        log.info("%s: rho = %.4f, converged in %d products", state, rho, n_star)
        for name, prm in settings.items():
            if name == "converged":
                continue
            row = {"state": state, "N": p.N, "setting": name, "dipole_model": prm["dipole_model"],
                   "dipole_solver": prm["dipole_solver"], "dipole_iterations": prm["dipole_iterations"],
                   "dipole_tolerance": prm["dipole_tolerance"], "spectral_radius": rho}
            try:
                m, f, n, sec = evaluate(prm, pos_m, pinned, snakemake.params.repeats)
            except SimulationError as e:
                row.update(products_per_evaluation="", seconds_per_evaluation=np.nan, moment_error_rms=np.nan,
                           moment_error_max=np.nan, force_error_rms=np.nan, status=str(e))
            else:
                per = np.linalg.norm(m - m_star, axis=1) / np.linalg.norm(m_star, axis=1)
                row.update(products_per_evaluation=n, seconds_per_evaluation=sec,
                           moment_error_rms=rms(m - m_star) / rms(m_star), moment_error_max=float(per.max()),
                           force_error_rms=rms(f - f_star) / rms(f_star), status="ok")
            rows.append(row)
            log.info("%s/%s: %s products, moment error %.3g, force error %.3g", state, name,
                     row["products_per_evaluation"], row["moment_error_rms"], row["force_error_rms"])
    with atomic_output(snakemake.output.csv) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    write_text(snakemake.output.md, render(rows))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
