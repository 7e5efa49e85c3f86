"""Scaled units: the one place where SI quantities become kernel quantities.

The kernels work in units in which every pair formula is free of physical
constants of very different magnitude, so that float32 keeps its relative
accuracy:

* length        ``a``                                   (particle radius)
* moment        ``m0 = C_p H0``                         (isolated moment)
* field         ``H0``
* force         ``F_u = f 3 mu_f m0^2 / (4 pi a^4)``    (= 16 F0)
* time          ``t_u = C_d a / F_u``

with f = ``Params.force_factor``: 1 (``force_convention: si``) or 4 pi
(``paper``). Every magnetic and contact force is bilinear in the moments
with one common prefactor, so multiplying all of them by f is a change of
the force unit alone: the kernel formulas below carry no f, and both
backends get the convention from here, with no kernel change. Since t_u =
C_d a / F_u, the time unit shrinks by f, so a run's dt and shear rate are
f times larger in kernel units. The moments (unit m0) and the field of
Eq. 12 (unit H0, the dipole sweep's beta) do not change.

In these units the model of docs/MODEL.md reads (tilde dropped):

* dipole sweep  ``m_i = y + beta * sum_j (3 (m_j . r) r - m_j) / r^3``,  ``beta = chi_eff / 3``
* magnetic force ``F_i = [(m_i.r) m_j + (m_j.r) m_i + (m_i.m_j) r - 5 (m_i.r)(m_j.r) r] / r^4``
* contact force ``F_i = q (m_i.m_j) exp(k - (k/2) r) r``, q = 1/8 (``contact``) or pi/2 (``paper_eq15``)
* velocity      ``v_i = gamma y_i x + F_i``

(r the unit vector r_i - r_j, r its length). The pair functions take their
constants from a :class:`Consts` tuple whose fields carry the run's dtype, so
that a float32 run does float32 arithmetic (numba promotes float32 with a
Python float literal to float64).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from .params import Params

Consts = namedtuple(
    "Consts",
    [
        "zero", "half", "one", "two", "three", "five",
        "beta",        # chi_eff / 3: dipole-field prefactor
        "q",           # repulsion strength per unit m_i.m_j
        "k",           # k_rep
        "k_half",      # k_rep / 2
        "rc2",         # cutoff^2
        "contact2",    # contact^2
        "gamma",       # shear rate [1/t_u]
        "dt",          # time step [t_u]
        "h",           # box side [a]
        "ymin",        # 1, lowest free centre (a)
        "ymax",        # h - 1
        "inf",         # +infinity in the run's dtype
    ],
)


class Scales:
    """Conversion factors between SI and the kernel units for one run."""

    def __init__(self, p: Params):
        self.length = p.a  # [m]
        self.moment = p.m0  # [A m^2]
        # the one place the force convention enters the kernels (module docstring)
        self.force = p.force_factor * 3.0 * p.mu_f * p.m0**2 / (4.0 * math.pi * p.a**4)  # [N]
        self.time = p.C_d * p.a / self.force  # [s]
        self.velocity = self.length / self.time  # [m/s]
        self.stress = self.force / self.length**2  # [Pa] per (force unit / a^2)


def make_consts(p: Params, dtype) -> Consts:
    """The kernel constants of run ``p`` in dtype ``dtype`` (np.float32 or np.float64)."""
    s = Scales(p)
    t = np.dtype(dtype).type
    q = 0.125 if p.repulsion_Q == "contact" else 0.5 * math.pi
    h = p.h / p.a
    return Consts(
        zero=t(0.0), half=t(0.5), one=t(1.0), two=t(2.0), three=t(3.0), five=t(5.0),
        beta=t(p.chi_eff / 3.0),
        q=t(q),
        k=t(p.k_rep),
        k_half=t(0.5 * p.k_rep),
        rc2=t(p.cutoff**2),
        contact2=t(p.contact**2),
        gamma=t(p.shear_rate * s.time),
        dt=t(p.dt / s.time),
        h=t(h),
        ymin=t(1.0),
        ymax=t(h - 1.0),
        inf=t(np.inf),
    )


def repulsion_inv_range(p: Params, dtype) -> float:
    """1 / (range of the contact exponential) [1/a]; 0 means everywhere inside R_c.

    ``repulsion_cutoff = 0`` (default) picks the range beyond which the
    exponential is below the rounding of the run's precision relative to its
    contact value Q: exp(-k (r/2 - 1)) < eps for r > 2 (1 + ln(1/eps) / k),
    5.61a in float64 and 3.59a in float32 at k = 20. Dropping those terms
    changes no force by more than rounding. A value >= ``cutoff`` keeps the
    exponential on every pair inside R_c.
    """
    if p.repulsion_cutoff == 0:
        eps = float(np.finfo(dtype).eps)
        r = 2.0 * (1.0 + math.log(1.0 / eps) / p.k_rep)
    else:
        r = p.repulsion_cutoff
    return 0.0 if r >= p.cutoff else 1.0 / r
