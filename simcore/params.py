"""Run parameters: defaults, validation and the derived constants of the model.

The parameter names, defaults and derived quantities follow the model of
Sherman, Paley & Wereley (SMASIS 2011) as documented in ``docs/MODEL.md``.
Everything here is in SI units; :mod:`simcore.units` turns a validated
:class:`Params` into the scaled units the kernels work in.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields

MU0 = 4.0e-7 * math.pi  # vacuum permeability [H/m]


class ConfigError(ValueError):
    """A bad configuration key or value; the message names the key."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


# name: (default, kind, check, description). kind is "int", "float" or a tuple of choices.
SPEC: dict = {
    "N": (1380, "int", lambda v: v >= 2, "number of particles (>= 2)"),
    "phi": (0.25, "float", lambda v: 0.0 < v < 0.6, "volume fraction, in (0, 0.6)"),
    "a": (3.5e-6, "float", lambda v: v > 0, "particle radius [m], > 0"),
    "mu_f": (MU0, "float", lambda v: v > 0, "fluid permeability [H/m], > 0"),
    "mu_p": (2.513e-3, "float", lambda v: v > 0, "particle permeability [H/m], > 0"),
    "H0": (1.0e5, "float", lambda v: v > 0, "applied field along +y [A/m], > 0"),
    "eta": (0.25, "float", lambda v: v > 0, "carrier viscosity [Pa s], > 0"),
    "shear_rate": (0.0, "float", lambda v: v >= 0, "imposed shear rate [1/s], >= 0"),
    "dt": (5.0e-8, "float", lambda v: v > 0, "time step [s], > 0"),
    "t_end": (2.0e-3, "float", lambda v: v > 0, "simulated time [s], > 0"),
    "k_rep": (20.0, "float", lambda v: v > 0, "exponential repulsion constant, > 0"),
    "cutoff": (8.0, "float", lambda v: v > 2.0, "interaction cutoff R_c in radii, > 2"),
    "repulsion_cutoff": (0.0, "float", lambda v: v == 0 or v > 2.0,
                         "range of the contact exponential in radii; 0 = where it exceeds the "
                         "precision's rounding of its contact value (5.61a in float64 at k = 20); "
                         ">= cutoff = every pair inside R_c"),
    "contact": (2.2, "float", lambda v: v > 0, "connection threshold in radii, > 0"),
    "dipole_model": ("mutual", ("mutual", "fixed"), None, "mutual (Eq. 12) or fixed (Eq. 11)"),
    "dipole_iterations": (3, "int", lambda v: v >= 0,
                          "Jacobi sweeps per force evaluation (the most sweeps or CG products "
                          "when dipole_tolerance > 0), >= 0"),
    "dipole_solver": ("jacobi", ("jacobi", "cg"), None,
                      "mutual-dipole solver: Jacobi sweeps (Eq. 12) or conjugate gradients"),
    "dipole_tolerance": (0.0, "float", lambda v: 0 <= v < 1,
                         "relative change (jacobi) or residual (cg) to iterate to; 0 = exactly "
                         "dipole_iterations sweeps"),
    "repulsion_Q": ("contact", ("contact", "paper_eq15"), None, "repulsion strength Q_ij"),
    "force_convention": ("si", ("si", "paper"), None,
                         "force prefactors: si (MODEL.md) or paper (every magnetic and contact force "
                         "x 4 pi, moments and field unchanged; a hypothesis, docs/MODEL.md)"),
    "precision": ("auto", ("auto", "float32", "float64"), None,
                  "arithmetic precision; auto = float64 on cpu, float32 on cuda"),
    "seed": (0, "int", lambda v: v >= 0, "seed of the random initial state, >= 0"),
    "moment_init": ("cold", ("cold", "warm"), None,
                    "start of the dipole sweeps: cold (C_p H0) or warm (last moments)"),
    "backend": ("auto", ("auto", "cpu", "cuda"), None, "compute backend"),
    "far_every": (1, "int", lambda v: v >= 1,
                  "steps between evaluations of the far field (pairs beyond r_split), held in "
                  "between; 1 = every pair at every evaluation (the paper's method)"),
    "r_split": (4.0, "float", lambda v: v > 2.0,
                "radius in radii beyond which a pair is far (used when far_every > 1), "
                "in (2, cutoff): touching pairs stay near"),
    "metrics_every": (100, "int", lambda v: v >= 1, "steps between measurement samples, >= 1"),
    "snapshot_every": (0, "int", lambda v: v >= 0, "steps between snapshots, 0 = none"),
    "checkpoint_every": (0, "int", lambda v: v >= 0, "steps between checkpoints, 0 = none"),
}


def _coerce(key: str, value, kind):
    if isinstance(kind, tuple):
        if not isinstance(value, str) or value not in kind:
            raise ConfigError(key, f"must be one of {', '.join(kind)}, got {value!r}")
        return value
    if isinstance(value, bool):
        raise ConfigError(key, f"must be a number, got {value!r}")
    if isinstance(value, str):
        try:  # YAML reads 1e5 (no dot) as a string
            value = float(value)
        except ValueError:
            raise ConfigError(key, f"must be a number, got {value!r}") from None
    if not isinstance(value, (int, float)):
        raise ConfigError(key, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(key, f"must be finite, got {value!r}")
    if kind == "int":
        if float(value) != int(value):
            raise ConfigError(key, f"must be an integer, got {value!r}")
        return int(value)
    return float(value)


_TYPES = {"int": int, "float": float}


class Params:
    """A validated run configuration in SI units (see ``SPEC`` for meanings).

    A frozen dataclass whose fields are made from ``SPEC``, in its order: the
    parameters are declared once.
    """

    __annotations__ = {key: _TYPES.get(spec[1], str) for key, spec in SPEC.items()}

    # ---- derived quantities (MODEL.md "Derived") ----
    @property
    def chi(self) -> float:
        """Relative permeability chi = mu_p / mu_f."""
        return self.mu_p / self.mu_f

    @property
    def chi_eff(self) -> float:
        """Effective susceptibility 3 (chi - 1) / (chi + 2)."""
        return 3.0 * (self.chi - 1.0) / (self.chi + 2.0)

    @property
    def V_p(self) -> float:
        """Particle volume 4/3 pi a^3 [m^3]."""
        return 4.0 / 3.0 * math.pi * self.a**3

    @property
    def C_p(self) -> float:
        """Polarization coefficient V_p chi_eff [m^3]."""
        return self.V_p * self.chi_eff

    @property
    def C_d(self) -> float:
        """Stokes drag coefficient 6 pi a eta [N s/m]."""
        return 6.0 * math.pi * self.a * self.eta

    @property
    def m0(self) -> float:
        """Isolated-particle moment C_p H0 [A m^2]."""
        return self.C_p * self.H0

    @property
    def force_factor(self) -> float:
        """The factor on every magnetic and contact force: 1 (force_convention si) or
        4 pi (paper). The moments and the field of Eq. 12 do not carry it."""
        return 4.0 * math.pi if self.force_convention == "paper" else 1.0

    @property
    def F0(self) -> float:
        """Head-to-tail contact force scale force_factor 3 mu_f m0^2 / (4 pi (2a)^4) [N]."""
        return self.force_factor * 3.0 * self.mu_f * self.m0**2 / (4.0 * math.pi * (2.0 * self.a) ** 4)

    @property
    def h(self) -> float:
        """Box side (N V_p / phi)^(1/3) [m]."""
        return (self.N * self.V_p / self.phi) ** (1.0 / 3.0)

    @property
    def L0(self) -> float:
        """Characteristic chain length h / (2a) (Eq. 21)."""
        return self.h / (2.0 * self.a)

    @property
    def c0(self) -> float:
        """Characteristic connectivity N (1 - 2a/h) (Eq. 20)."""
        return self.N * (1.0 - 2.0 * self.a / self.h)

    @property
    def n_steps(self) -> int:
        """Number of time steps, round(t_end / dt)."""
        return int(round(self.t_end / self.dt))

    def resolved_precision(self, backend: str) -> str:
        if self.precision == "auto":
            return "float32" if backend == "cuda" else "float64"
        return self.precision

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


Params = dataclass(frozen=True)(Params)


def defaults() -> dict:
    """The default configuration (the paper's settings, N = 1380)."""
    return {k: v[0] for k, v in SPEC.items()}


def units(key: str) -> str:
    """Units of parameter ``key``: the [..] of its SPEC description ("1" if none)."""
    m = re.search(r"\[([^\]]+)\]", SPEC[key][3])
    return m.group(1) if m else "1"


def parse_assignment(text: str) -> tuple[str, object]:
    """Parse a ``KEY=VALUE`` override; VALUE is read as YAML (numbers, strings)."""
    import yaml

    if "=" not in text:
        raise ConfigError(text, "an override must look like KEY=VALUE")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        value = raw
    return key, value


def make_params(config: dict | None = None, **overrides) -> Params:
    """Validate a flat configuration mapping and fill in the defaults.

    Raises :class:`ConfigError` naming the first offending key: unknown keys,
    wrong types, values out of range, and boxes too small for the minimum
    image convention (h < 2 R_c).
    """
    merged = defaults()
    given = dict(config or {})
    given.update(overrides)
    for key, value in given.items():
        if key not in SPEC:
            raise ConfigError(str(key), f"unknown key (known keys: {', '.join(SPEC)})")
        default, kind, check, desc = SPEC[key]
        value = _coerce(key, value, kind)
        if check is not None and not check(value):
            raise ConfigError(key, f"out of range: {value!r} ({desc})")
        merged[key] = value
    p = Params(**merged)
    if p.n_steps < 1:
        raise ConfigError("t_end", f"t_end={p.t_end} is shorter than half a time step dt={p.dt}")
    if p.dipole_solver == "cg" and p.dipole_tolerance <= 0 and p.dipole_model == "mutual":
        raise ConfigError("dipole_tolerance", "dipole_solver: cg needs a dipole_tolerance > 0")
    if p.far_every > 1 and p.r_split >= p.cutoff:
        raise ConfigError("r_split", f"r_split={p.r_split} must be below cutoff={p.cutoff} "
                          "when far_every > 1 (beyond R_c there is no far field)")
    if p.force_convention == "paper" and p.repulsion_Q == "paper_eq15":
        raise ConfigError("force_convention", "paper with repulsion_Q: paper_eq15 would "
                          "apply the factor 4 pi twice to the contact repulsion (the printed Eq. 15 is "
                          "the contact value times 4 pi); use repulsion_Q: contact")
    if p.contact > p.cutoff:
        raise ConfigError("contact", f"contact={p.contact} must not exceed cutoff={p.cutoff}")
    rc = p.cutoff * p.a
    if p.h < 2.0 * rc:
        n_min = math.ceil((2.0 * rc) ** 3 * p.phi / p.V_p)
        raise ConfigError(
            "N",
            f"box side h={p.h:.4g} m is below 2 R_c={2 * rc:.4g} m, where the minimum "
            f"image is ambiguous; at phi={p.phi} and cutoff={p.cutoff} use N >= {n_min}",
        )
    return p
