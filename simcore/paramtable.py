"""The table of config keys that ``simcore params`` prints: default, units,
allowed range and meaning of every key of :data:`simcore.params.SPEC`.

Units and ranges are stated here as data; tests/test_cli_params.py checks
each range against SPEC's own validator at its end points, so the table
cannot drift from what ``make_params`` accepts.
"""

from __future__ import annotations

import math

from .params import SPEC

INF = math.inf

# key: units ("1": dimensionless; "a": in particle radii; "steps": time steps)
UNITS = {
    "N": "1", "phi": "1", "a": "m", "mu_f": "H/m", "mu_p": "H/m", "H0": "A/m", "eta": "Pa s",
    "shear_rate": "1/s", "dt": "s", "t_end": "s", "k_rep": "1", "cutoff": "a", "repulsion_cutoff": "a",
    "contact": "a", "dipole_iterations": "1", "dipole_tolerance": "1", "seed": "1",
    "far_every": "steps", "r_split": "a",
    "metrics_every": "steps", "snapshot_every": "steps", "checkpoint_every": "steps",
}

# key: allowed values of a numeric key, a union of intervals (low, low included, high, high included)
RANGES = {
    "N": [(2, True, INF, False)],
    "phi": [(0.0, False, 0.6, False)],
    "a": [(0.0, False, INF, False)],
    "mu_f": [(0.0, False, INF, False)],
    "mu_p": [(0.0, False, INF, False)],
    "H0": [(0.0, False, INF, False)],
    "eta": [(0.0, False, INF, False)],
    "shear_rate": [(0.0, True, INF, False)],
    "dt": [(0.0, False, INF, False)],
    "t_end": [(0.0, False, INF, False)],
    "k_rep": [(0.0, False, INF, False)],
    "cutoff": [(2.0, False, INF, False)],
    "repulsion_cutoff": [(0.0, True, 0.0, True), (2.0, False, INF, False)],
    "contact": [(0.0, False, INF, False)],
    "dipole_iterations": [(0, True, INF, False)],
    "dipole_tolerance": [(0.0, True, 1.0, False)],
    "seed": [(0, True, INF, False)],
    "far_every": [(1, True, INF, False)],
    "r_split": [(2.0, False, INF, False)],
    "metrics_every": [(1, True, INF, False)],
    "snapshot_every": [(0, True, INF, False)],
    "checkpoint_every": [(0, True, INF, False)],
}


def _num(x) -> str:
    return "∞" if x == INF else f"{x:g}"


def range_text(key: str) -> str:
    """The allowed values of ``key``: 'cold | warm', 'integer in [2, ∞)', '(0, 0.6)', '{0} ∪ (2, ∞)'."""
    kind = SPEC[key][1]
    if isinstance(kind, tuple):
        return " | ".join(kind)
    parts = []
    for lo, lo_in, hi, hi_in in RANGES[key]:
        if lo == hi:
            parts.append(f"{{{_num(lo)}}}")
        else:
            parts.append(f"{'[' if lo_in else '('}{_num(lo)}, {_num(hi)}{']' if hi_in else ')'}")
    text = " ∪ ".join(parts)
    return f"integer in {text}" if kind == "int" else text


def rows() -> list[tuple[str, str, str, str, str]]:
    """(key, default, units, allowed, meaning) for every key of SPEC, in SPEC's order."""
    out = []
    for key, (default, kind, _check, meaning) in SPEC.items():
        units = "–" if isinstance(kind, tuple) else UNITS[key]
        out.append((key, f"{default:.10g}" if isinstance(default, float) else str(default), units,
                    range_text(key), meaning))
    return out


# conditions between keys, checked by make_params after the ranges
JOINT = (
    "round(t_end / dt) >= 1 (at least one step)",
    "contact <= cutoff",
    "box side h = (N V_p / phi)^(1/3) >= 2 cutoff a (N >= 245 at the defaults)",
    "dipole_solver cg (mutual dipoles) needs dipole_tolerance > 0",
)


def format_table(markdown: bool = False) -> str:
    """The rows as aligned text columns, or as a Markdown table; then the joint conditions."""
    head = ("key", "default", "units", "allowed", "meaning")
    body = rows()
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
        lines += ["| " + " | ".join((f"`{r[0]}`",) + r[1:]) + " |" for r in body]
    else:
        widths = [max(len(r[c]) for r in [head] + body) for c in range(4)]
        fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {}"
        lines = [fmt.format(*r) for r in [head] + body]
    lines += ["", "Units: 1 = dimensionless, a = particle radii, steps = time steps. Also required:"]
    lines += [f"- {c}" for c in JOINT]
    return "\n".join(lines)
