"""What fails at the explicit time-step limit: the stiff modes, the dipole iteration, the overlaps.

    python bench/stiffness_probe.py --N 1380 --shear-rate 500 --multiples 2 2.5 3 \
        --set force_convention=paper --out results/stability/probe

Runs the quick settings (dt = 4e-7 s / aligned to the convention, one warm
sweep, the far field held 8 steps beyond 4a) at multiples of that dt from the
random initial state (seed 0) for ``--t-end`` or until simcore stops the run,
and keeps the last states. On the sampled states, and on the states just before
a failure, it measures, in the kernel units of simcore.model.units (length a,
mobility 1, so an eigenvalue of the force Jacobian is a rate in 1/t_u and
dt times it is the dimensionless number that Heun's stability bound, -2 on the
real axis, limits):

* ``lam_contact``: the most negative eigenvalue of dt * J_c, J_c the Jacobian
  of the contact repulsion alone at the step's moments (pairs with an
  exponential above 1e-6 of its contact value, r < 3.38a);
* ``lam_full``: the same for the whole pair force at frozen moments (dipole
  force of Eq. 6 and repulsion, every pair inside R_c);
* ``lam_soft``: the whole pair force without the contact repulsion, whose
  limit a scheme that treats the contacts implicitly would meet next;
* ``rho_local``: the spectral radius of C_p T over the particles within 6a of
  the closest pair (the dipole iteration's local convergence factor), and
  ``rho``: over all particles (power iteration);
* ``min_gap``: the smallest r / 2a, and the pairs closer than 1.9a.

Free particles only (pinned ones do not move). Prints one line per sampled
state and writes ``probe.csv`` (and the failure's last states' lines) to
``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time

import numpy as np
import scipy.linalg
from scipy.spatial import cKDTree

from simcore import backends
from simcore.bench import machine_name
from simcore.errors import SimulationError
from simcore.model.initial import random_state
from simcore.model.params import make_params, parse_assignment
from simcore.model.timescales import aligned_dt
from simcore.model.units import make_consts

QUICK = {"dt": 4.0e-7, "moment_init": "warm", "dipole_iterations": 1, "far_every": 8, "r_split": 4.0,
         "backend": "cpu", "precision": "float64", "seed": 0}
CONTACT_RANGE = 2.0 * (1.0 + math.log(1e6) / 20.0)  # exp term below 1e-6 of Q beyond it (k = 20)


def pairs_within(pos, h, r):
    """(i, j, d) of the pairs closer than r, d = r_i - r_j (minimum image in x, z) [a]."""
    box = np.array([h, 4.0 * h, h])
    tree = cKDTree(np.column_stack([pos[:, 0] % h, pos[:, 1], pos[:, 2] % h]), boxsize=box)
    ij = tree.query_pairs(r, output_type="ndarray")
    d = pos[ij[:, 0]] - pos[ij[:, 1]]
    for ax in (0, 2):
        d[:, ax] -= h * np.round(d[:, ax] / h)
    return ij[:, 0], ij[:, 1], d


def pair_force(d, mi, mj, c, parts):
    """Force on i from j (n, 3) in kernel units: the dipole force and/or the repulsion."""
    r = np.linalg.norm(d, axis=1)
    u = d / r[:, None]
    mi_u = (mi * u).sum(1)
    mj_u = (mj * u).sum(1)
    mi_mj = (mi * mj).sum(1)
    f = np.zeros_like(d)
    if "dipole" in parts:
        inv_r4 = r ** -4.0
        f += ((mi_u[:, None] * mj + mj_u[:, None] * mi) + (mi_mj - 5.0 * mi_u * mj_u)[:, None] * u) * inv_r4[:, None]
    if "contact" in parts:
        f += (float(c.q) * mi_mj * np.exp(float(c.k) - float(c.k_half) * r))[:, None] * u
    return f


def jacobian(pos, m, pinned, c, parts, r_max):
    """The symmetric Jacobian dF/dx (3n, 3n) over the free particles at frozen moments, from
    central differences of each pair's force in its separation (step 1e-6 a)."""
    h = float(c.h)
    i, j, d = pairs_within(pos, h, r_max)
    eps = 1e-6
    blocks = np.empty((len(i), 3, 3))
    for ax in range(3):
        e = np.zeros(3)
        e[ax] = eps
        blocks[:, :, ax] = (pair_force(d + e, m[i], m[j], c, parts) - pair_force(d - e, m[i], m[j], c, parts)) / (2 * eps)
    free = np.flatnonzero(pinned == 0)
    where = -np.ones(len(pos), np.int64)
    where[free] = np.arange(len(free))
    jac = np.zeros((3 * len(free), 3 * len(free)))
    for (a, b, blk) in zip(where[i], where[j], blocks):
        if a >= 0:
            jac[3 * a:3 * a + 3, 3 * a:3 * a + 3] += blk
        if b >= 0:
            jac[3 * b:3 * b + 3, 3 * b:3 * b + 3] += blk
        if a >= 0 and b >= 0:
            jac[3 * a:3 * a + 3, 3 * b:3 * b + 3] -= blk
            jac[3 * b:3 * b + 3, 3 * a:3 * a + 3] -= blk
    return 0.5 * (jac + jac.T)


def lowest_eigen(jac, dt):
    """(most negative eigenvalue of dt * jac, its mode's largest particle amplitude index)."""
    w, v = scipy.linalg.eigh(dt * jac, subset_by_index=[0, 0])
    amp = (v[:, 0].reshape(-1, 3) ** 2).sum(1)
    return float(w[0]), int(np.argmax(amp)), float(amp.max())


def dipole_matrix(pos, idx, p, c):
    """C_p T (3n, 3n) over the particles ``idx`` (beta times the dipole tensor, kernel units)."""
    h = float(c.h)
    n = len(idx)
    out = np.zeros((3 * n, 3 * n))
    sub = pos[idx]
    for a in range(n):
        d = sub[a] - sub
        for ax in (0, 2):
            d[:, ax] -= h * np.round(d[:, ax] / h)
        r = np.linalg.norm(d, axis=1)
        for b in range(n):
            if b == a or r[b] >= p.cutoff:
                continue
            u = d[b] / r[b]
            out[3 * a:3 * a + 3, 3 * b:3 * b + 3] = float(c.beta) * (3.0 * np.outer(u, u) - np.eye(3)) / r[b] ** 3
    return out


def measure(pos, m, pinned, p, c, dt):
    h = float(c.h)
    i, j, d = pairs_within(pos, h, CONTACT_RANGE)
    r = np.linalg.norm(d, axis=1)
    k = int(np.argmin(r))
    row = {"min_gap": float(r[k] / 2.0), "pairs_below_1.9a": int((r < 1.9).sum()),
           "contacts_2.2a": int((r < 2.2).sum())}
    for name, parts, r_max in (("contact", ("contact",), CONTACT_RANGE), ("full", ("dipole", "contact"), p.cutoff),
                               ("soft", ("dipole",), p.cutoff)):
        lam, where, _ = lowest_eigen(jacobian(pos, m, pinned, c, parts, r_max), dt)
        row[f"lam_{name}"] = lam
    # the dipole iteration near the closest pair
    centre = pos[i[k]]
    dd = pos - centre
    for ax in (0, 2):
        dd[:, ax] -= h * np.round(dd[:, ax] / h)
    near = np.flatnonzero(np.linalg.norm(dd, axis=1) < 6.0)
    row["rho_local"] = float(np.max(np.abs(np.linalg.eigvals(dipole_matrix(pos, near, p, c)))))
    row["closest_pair"] = f"{int(i[k])}-{int(j[k])}"
    row["m_closest"] = float(np.sqrt((m[i[k]] ** 2).sum()))
    return row


def run(p, multiple, t_end, every, keep, out_rows):
    c = make_consts(p, np.float64)
    pos = random_state(p, make_consts(p, np.float64))
    be = backends.create("cpu", p, pos, np.zeros(p.N, np.int8))
    n_steps = int(round(t_end / p.dt))
    last = []
    failure = ""
    t0 = time.perf_counter()
    for n in range(n_steps + 1):
        try:
            be.begin_step()
        except SimulationError as e:
            failure = str(e)
            break
        state = (n, *[a.copy() for a in be.state()], be.moments().copy())
        last = (last + [state])[-keep:]
        if n % every == 0:
            out_rows.append(dict(multiple=multiple, step=n, t=n * p.dt, phase="run",
                                 **measure(state[1], state[3], state[2], p, c, float(c.dt))))
            print(out_rows[-1], flush=True)
        try:
            be.finish_step()
        except SimulationError as e:
            failure = str(e)
            break
    print(f"x{multiple}: {'failed: ' + failure if failure else 'ran'} after {n} steps "
          f"({time.perf_counter() - t0:.0f} s)", flush=True)
    if failure:
        for (k, pos_k, pin_k, m_k) in last:
            out_rows.append(dict(multiple=multiple, step=k, t=k * p.dt, phase="before failure",
                                 **measure(pos_k, m_k, pin_k, p, c, float(c.dt)), failure=failure))
            print(out_rows[-1], flush=True)
    return failure


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, default=1380)
    ap.add_argument("--shear-rate", type=float, default=500.0)
    ap.add_argument("--multiples", type=float, nargs="+", default=[2.0, 3.0])
    ap.add_argument("--t-end", type=float, default=2e-5, help="simulated time per run [s]")
    ap.add_argument("--every", type=int, default=50, help="steps between measured states")
    ap.add_argument("--keep", type=int, default=3, help="states measured before a failure")
    ap.add_argument("--set", nargs="*", default=[], help="extra config assignments (key=value)")
    ap.add_argument("--out", default="")
    a = ap.parse_args(argv)
    extra = dict(parse_assignment(s) for s in a.set)
    rows = []
    print(f"machine: {machine_name('cpu')}", flush=True)
    for multiple in a.multiples:
        base = make_params(dict(QUICK, N=a.N, shear_rate=a.shear_rate, **extra))
        dt = aligned_dt(base.as_dict(), QUICK) if "force_convention" in extra else base.dt
        p = make_params(dict(base.as_dict(), dt=multiple * dt, t_end=a.t_end))
        run(p, multiple, a.t_end, a.every, a.keep, rows)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        names = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
        with open(os.path.join(a.out, "probe.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, names)
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
