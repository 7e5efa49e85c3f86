"""Time scales of the model and the time step that keeps a run as far inside
the stability map as a reference run.

The stability study (docs/stability.md and the study's CONCLUSION.md)
found the largest stable time step set by the contact stiffness: an
overdamped particle pressed into a contact relaxes on

    tau_c = C_d / (d F_c / d r at r = 2a) = C_d 2a / (k_rep Q)          [s]

with the contact force F_c = Q exp(-k_rep (r/2a - 1)) (MODEL.md, Eq. 14).
With fixed moments m0 = C_p H0,

    Q = 3 mu_f m0^2 / (32 pi a^4) = 2 F0               (repulsion_Q: contact)
    Q = 3 mu_f m0^2 / (8 a^4)     = 8 pi F0            (repulsion_Q: paper_eq15)

so tau_c = t0 / (k_rep q) with the magnetic time t0 = C_d a / F0 and q = 1
(contact) or 4 pi (paper_eq15). Under ``force_convention: paper`` every
magnetic and contact force, Q included, is 4 pi larger, and so is
F0 = :attr:`simcore.model.params.Params.force_factor` x 3 mu_f m0^2 / (4 pi (2a)^4):
t0 and tau_c shrink by 4 pi (the same factor as paper_eq15's, which the
paper convention refuses to combine with). Since C_d = 6 pi eta a and F0 ~ mu_f C_p^2 H0^2
/ a^4 ~ a^2 H0^2, t0 ~ eta / (mu_f chi_eff^2 H0^2) does not depend on a:
the model is scale-free in the radius. phi, N, the cutoff and the shear
rate do not enter tau_c; the mutual moments raise every contact force by a
factor the state sets (the stability limit of the fixed model is 3.1-3.7x
the mutual one's), so mutual dipoles are the reference and the fixed model
only gains margin.

:func:`scaled_dt` shortens the reference time step in proportion to tau_c
where a parameter makes the contacts faster (larger H0, larger k_rep, the
printed Eq. 15, the paper's force convention, smaller eta) and keeps it where they are slower (a time step
is never lengthened beyond the reference's, whose accuracy was measured).
"""

from __future__ import annotations

import math

from .params import Params, make_params

Q_FACTOR = {"contact": 1.0, "paper_eq15": 4.0 * math.pi}  # Q / (2 F0)


def _params(p) -> Params:
    return p if isinstance(p, Params) else make_params(dict(p))


def magnetic_time(p) -> float:
    """t0 = C_d a / F0 [s]: the time an isolated touching pair takes to move one radius
    under its head-to-tail attraction F0 = f 3 mu_f m0^2 / (4 pi (2a)^4), f = 1
    (force_convention si) or 4 pi (paper). ``p``: Params or a parameter mapping."""
    p = _params(p)
    return p.C_d * p.a / p.F0


def contact_time(p) -> float:
    """tau_c = t0 / (k_rep q) [s], q = 1 (repulsion_Q contact) or 4 pi (paper_eq15): the
    relaxation time of an overdamped contact, C_d 2a / (k_rep Q) (see the module)."""
    p = _params(p)
    return magnetic_time(p) / (p.k_rep * Q_FACTOR[p.repulsion_Q])


def dt_factor(p, reference) -> float:
    """min(1, tau_c(p) / tau_c(reference)): the factor on the reference's time step."""
    return min(1.0, contact_time(p) / contact_time(reference))


def scaled_dt(p, reference) -> float:
    """The time step [s] of run ``p`` that stays as far inside the stability map as the
    ``reference`` run at its dt: reference dt x :func:`dt_factor`. Examples at the paper's
    point (H0 = 1e5 A/m, k_rep = 20, contact Q, dt 4e-7 s): H0 = 4e5 A/m -> 2.5e-8 s
    (1/16), k_rep = 30 -> 2.67e-7 s, paper_eq15 or force_convention paper -> 3.18e-8 s
    (1/(4 pi)); a, phi,
    N, the cutoff and H0 < 1e5 A/m -> 4e-7 s."""
    return _params(reference).dt * dt_factor(p, reference)


def aligned_dt(p, reference) -> float:
    """reference dt / n with n = ceil(1 / dt_factor) [s]: the largest time step at most
    :func:`scaled_dt` that divides the reference's, so that runs sampled every
    n x reference metrics_every steps share the reference's sample times. Examples
    (reference dt 4e-7 s): H0 = 4e5 A/m -> 2.5e-8 s (n = 16), k_rep = 30 -> 2e-7 s
    (n = 2), paper_eq15 or force_convention paper -> 3.08e-8 s (n = 13)."""
    n = math.ceil(1.0 / dt_factor(p, reference) - 1e-9)
    return _params(reference).dt / n
