"""Run parameters: defaults, validation and the derived constants of the model.

The parameter names, defaults and derived quantities follow the model of
Sherman, Paley & Wereley (SMASIS 2011) as documented in ``docs/MODEL.md``.
Everything here is in SI units; :mod:`simcore.model.units` turns a validated
:class:`Params` into the scaled units the kernels work in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

MU0 = 4.0e-7 * math.pi  # vacuum permeability [H/m]


class ConfigError(ValueError):
    """A bad configuration key or value; the message names the key."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


INF = math.inf
GROUPS = ("physics", "numerics", "device", "recording")


@dataclass(frozen=True)
class Param:
    """One config key, declared once: what ``make_params`` checks, what ``simcore params``
    prints, what the workflow schema's ``$defs`` and the figures' axis labels are made from.

    kind: "int", "float" or a tuple of choices; ranges: the allowed values of a
    number, a union of intervals (low, low included, high, high included);
    units: "1" dimensionless, "a" particle radii, "steps" time steps, else SI;
    group: physics (the model; changes the physical result), numerics (how it
    is computed; changes it only to within the method's error), device
    (where; changes it to rounding), recording (what is kept; changes nothing).
    """

    name: str
    default: object
    kind: object
    units: str
    group: str
    doc: str
    ranges: tuple = ()

    def check(self, value) -> bool:
        """True when ``value`` (already of the right kind) is allowed."""
        if isinstance(self.kind, tuple):
            return value in self.kind
        return any((lo < value or (lo_in and value == lo)) and (value < hi or (hi_in and value == hi))
                   for lo, lo_in, hi, hi_in in self.ranges)

    def label(self) -> str:
        """An axis label: the name and its units ("N", "H0 [A/m]", "cutoff [a]")."""
        return f"{self.name} [{self.units}]" if self.units not in ("1", "–") else self.name


def _positive():
    return ((0.0, False, INF, False),)


def _at_least(x):
    return ((x, True, INF, False),)


_PARAMS = (
    Param("N", 1380, "int", "1", "physics", "number of particles (>= 2)", _at_least(2)),
    Param("phi", 0.25, "float", "1", "physics", "volume fraction, in (0, 0.6)", ((0.0, False, 0.6, False),)),
    Param("a", 3.5e-6, "float", "m", "physics", "particle radius [m], > 0", _positive()),
    Param("mu_f", MU0, "float", "H/m", "physics", "fluid permeability [H/m], > 0", _positive()),
    Param("mu_p", 2.513e-3, "float", "H/m", "physics", "particle permeability [H/m], > 0", _positive()),
    Param("H0", 1.0e5, "float", "A/m", "physics", "applied field along +y [A/m], > 0", _positive()),
    Param("eta", 0.25, "float", "Pa s", "physics", "carrier viscosity [Pa s], > 0", _positive()),
    Param("shear_rate", 0.0, "float", "1/s", "physics", "imposed shear rate [1/s], >= 0", _at_least(0.0)),
    Param("dt", 5.0e-8, "float", "s", "numerics", "time step [s], > 0", _positive()),
    Param("t_end", 2.0e-3, "float", "s", "physics", "simulated time [s], > 0", _positive()),
    Param("k_rep", 20.0, "float", "1", "physics", "exponential repulsion constant, > 0", _positive()),
    Param("cutoff", 8.0, "float", "a", "physics", "interaction cutoff R_c in radii, > 2",
          ((2.0, False, INF, False),)),
    Param("repulsion_cutoff", 0.0, "float", "a", "numerics",
          "range of the contact exponential in radii; 0 = where it exceeds the precision's rounding of its "
          "contact value (5.61a in float64 at k = 20); >= cutoff = every pair inside R_c",
          ((0.0, True, 0.0, True), (2.0, False, INF, False))),
    Param("contact", 2.2, "float", "a", "physics", "connection threshold in radii, > 0", _positive()),
    Param("dipole_model", "mutual", ("mutual", "fixed"), "–", "physics", "mutual (Eq. 12) or fixed (Eq. 11)"),
    Param("dipole_iterations", 3, "int", "1", "numerics",
          "Jacobi sweeps per force evaluation (the most sweeps or CG products when dipole_tolerance > 0), >= 0",
          _at_least(0)),
    Param("dipole_solver", "jacobi", ("jacobi", "cg"), "–", "numerics",
          "mutual-dipole solver: Jacobi sweeps (Eq. 12) or conjugate gradients"),
    Param("dipole_tolerance", 0.0, "float", "1", "numerics",
          "relative change (jacobi) or residual (cg) to iterate to; 0 = exactly dipole_iterations sweeps",
          ((0.0, True, 1.0, False),)),
    Param("repulsion_Q", "contact", ("contact", "paper_eq15"), "–", "physics", "repulsion strength Q_ij"),
    Param("force_convention", "si", ("si", "paper"), "–", "physics",
          "force prefactors: si (MODEL.md) or paper (every magnetic and contact force x 4 pi, moments and "
          "field unchanged; a hypothesis, docs/MODEL.md)"),
    Param("precision", "auto", ("auto", "float32", "float64"), "–", "device",
          "arithmetic precision; auto = float64 on cpu, float32 on cuda"),
    Param("seed", 0, "int", "1", "physics", "seed of the random initial state, >= 0", _at_least(0)),
    Param("moment_init", "cold", ("cold", "warm"), "–", "numerics",
          "start of the dipole sweeps: cold (C_p H0) or warm (last moments)"),
    Param("backend", "auto", ("auto", "cpu", "cuda"), "–", "device", "compute backend"),
    Param("far_every", 1, "int", "steps", "numerics",
          "steps between evaluations of the far field (pairs beyond r_split), held in between; 1 = every "
          "pair at every evaluation (the paper's method)", _at_least(1)),
    Param("r_split", 4.0, "float", "a", "numerics",
          "radius in radii beyond which a pair is far (used when far_every > 1), in (2, cutoff): touching "
          "pairs stay near", ((2.0, False, INF, False),)),
    Param("time_scheme", "heun", ("heun", "rosenbrock"), "–", "numerics",
          "time step: heun (explicit trapezoidal, the paper's) or rosenbrock (the two-stage Rosenbrock-W "
          "method ROS2, second order, with the contact repulsion's stiffness of the pairs closer than "
          "implicit_range treated linearly implicitly; docs/MODEL.md)"),
    Param("implicit_range", 2.5, "float", "a", "numerics",
          "pairs closer than this (in radii) enter the implicit contact stiffness of time_scheme rosenbrock, "
          "in (2, cutoff]; at most r_split when far_every > 1", ((2.0, False, INF, False),)),
    Param("implicit_tolerance", 1.0e-4, "float", "1", "numerics",
          "relative residual to which conjugate gradients solve each stage of time_scheme rosenbrock, in (0, 1)",
          ((0.0, False, 1.0, False),)),
    Param("implicit_iterations", 200, "int", "1", "numerics",
          "most conjugate-gradient iterations of one stage of time_scheme rosenbrock, >= 1", _at_least(1)),
    Param("skin", 0.5, "float", "a", "numerics",
          "Verlet-list skin in radii, >= 0 (shrunk so that cutoff + skin <= h/2); changes a run's bits, not "
          "its physics", _at_least(0.0)),
    Param("metrics_every", 100, "int", "steps", "recording", "steps between measurement samples, >= 1",
          _at_least(1)),
    Param("snapshot_every", 0, "int", "steps", "recording", "steps between snapshots, 0 = none", _at_least(0)),
    Param("topology", "on", ("on", "off"), "–", "recording",
          "record the contact graph's topology with every sample (branch points, load paths by max flow, the "
          "largest and the particle-weighted mean chain size); off: only the plate, bulk and chain counts"),
    Param("checkpoint_every", 0, "int", "steps", "recording", "steps between checkpoints, 0 = none",
          _at_least(0)),
)
SPEC: dict = {prm.name: prm for prm in _PARAMS}  # the registry: name -> Param, in declaration order


def parameter_group(group: str) -> tuple:
    """The names of the parameters of one group (:data:`GROUPS`), in declaration order."""
    if group not in GROUPS:
        raise ValueError(f"unknown parameter group {group!r} (groups: {', '.join(GROUPS)})")
    return tuple(k for k, prm in SPEC.items() if prm.group == group)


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

    __annotations__ = {key: _TYPES.get(prm.kind, str) for key, prm in SPEC.items()}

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
    return {k: prm.default for k, prm in SPEC.items()}


def units(key: str) -> str:
    """Units of parameter ``key`` (:attr:`Param.units`)."""
    return SPEC[key].units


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
        prm = SPEC[key]
        value = _coerce(key, value, prm.kind)
        if not prm.check(value):
            raise ConfigError(key, f"out of range: {value!r} ({prm.doc})")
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
    if p.time_scheme == "rosenbrock":
        if p.implicit_range > p.cutoff:
            raise ConfigError("implicit_range", f"implicit_range={p.implicit_range} must not exceed "
                              f"cutoff={p.cutoff}")
        if p.far_every > 1 and p.implicit_range > p.r_split:
            raise ConfigError("implicit_range", f"implicit_range={p.implicit_range} must not exceed "
                              f"r_split={p.r_split} when far_every > 1 (the implicit pairs come from the near list)")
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
