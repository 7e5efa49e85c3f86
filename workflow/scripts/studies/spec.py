"""The typed spec of a study: what the rules and the study code know of it.

A study is named by its folder below results/: ``quick``, ``paper``,
``sensitivity/H0``, ``reproduction/n1380``, ``stability/search``. Its runs
are ``results/<study>/runs/<point>/run.nc``, the point naming the run's
swept parameters (``N~1380/shear_rate~500``). Every component of a point
is ``key~value`` and a study's name holds no ``~``, so a path splits into
study and point one way only.

:class:`StudySpec` is built once per study from its validated config
(:mod:`.catalog`) and handed to the entry scripts (a rule's
``params.spec``); :class:`RunSpec` is one run of it, what the simulate rule
needs. Both are frozen; their mappings refuse changes and pickle as plain
dicts.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from dataclasses import dataclass, field
from pathlib import PurePosixPath
from typing import Mapping

from simcore import SPEC

from .validate import fail

# Parameters that are always dimensions of the aggregated datasets, because the
# figures are organised by them (length 1 when fixed).
ALWAYS_DIMS = ("N", "shear_rate")
# The paper's figures (the registry: :mod:`.figures`), drawn from a study's datasets.
PAPER_FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "profile", "topology", "chain_sizes")
# the one dataset each of them reads (the others: timeseries)
FIGURE_READS = {"fig3": "final_state", "fig4": "summary", "fig6": "summary", "fig8": "summary", "profile": "summary"}
SEP = "~"  # between a point's key and value; never in a study's name


# ---- read-only containers ------------------------------------------------------------

class ReadOnlyDict(dict):
    """A dict that refuses changes. It copies and pickles (into a rule's script) as a
    plain dict, and its repr is a dict's, so that rule params compare as before."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("read-only (the frozen config or a study spec); change a copy: dict(...)")

    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _refuse

    def __reduce__(self):
        return (dict, (dict(self),))


class ReadOnlyList(list):
    """A list that refuses changes; it copies and pickles as a plain list."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("read-only (the frozen config or a study spec); change a copy: list(...)")

    __setitem__ = __delitem__ = __iadd__ = __imul__ = _refuse
    append = clear = extend = insert = pop = remove = reverse = sort = _refuse

    def __reduce__(self):
        return (list, (list(self),))


def read_only(value):
    """A read-only copy of nested dicts and lists (other values as they are)."""
    if isinstance(value, dict):
        return ReadOnlyDict({k: read_only(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)) and not isinstance(value, ReadOnlyList):
        return ReadOnlyList(read_only(v) for v in value)
    return value


def plain(value):
    """A plain-dict and -list copy (for YAML and JSON)."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


# ---- names and points: a study's folder, a run's directory ---------------------------------

# A point: every component key~value (no "/" in either, no "~" in the key).
POINT_PATTERN = rf"[^/{SEP}]+{SEP}[^/]+(?:/[^/{SEP}]+{SEP}[^/]+)*"


def study_pattern(main, families):
    """The names of the studies: the main study's and its grids' (``<main>/<grid>``), and
    ``<family>`` or ``<family>/<part>...`` for each side study (a name holds no ``~``, so that a
    path splits one way)."""
    return "|".join([rf"{re.escape(main)}(?:/[^/{SEP}]+)*"] + [rf"{re.escape(f)}(?:/[^/{SEP}]+)*" for f in families])


def format_value(value):
    """Directory form of a parameter value: 500.0 -> 500, 5e-08 -> 5e-08, contact -> contact."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    return str(value)


def typed(key, value):
    """A swept value as simcore types parameter ``key`` (other keys as given)."""
    kind = SPEC[key].kind if key in SPEC else None
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return value


def point_name(coords):
    """``N~10480/shear_rate~500``: the point of ``coords`` {key: value}, in their order."""
    if not coords:
        return ""
    return PurePosixPath(*(f"{k}{SEP}{format_value(v)}" for k, v in coords.items())).as_posix()


def expand_sweep(source, sweep):
    """{point: coords}: the Cartesian product of ``sweep`` {key: values}, in its key order
    (an empty sweep: one point, named ``""`` until its parameters name it)."""
    points = {}
    for combo in itertools.product(*sweep.values()):
        coords = {k: typed(k, v) for k, v in zip(sweep, combo)}
        name = point_name(coords)
        if name in points:
            fail(source, f"sweep.{list(sweep)[0]}", f"two runs share the directory {name}")
        points[name] = coords
    return points


def snapshot_every(p, snapshots):
    """simcore's snapshot_every from a study's ``snapshots``: first_last (frames at step 0
    and the last step) or every k steps."""
    return p.n_steps if snapshots == "first_last" else int(snapshots)


# ---- the specs ---------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSpec:
    """One simcore run of a study: its complete parameters and how it starts.

    ``perturb`` [a]: rms Gaussian displacement of the random initial state (0: none);
    ``keep_frames_until`` [s]: keep the snapshots up to this time and the last one
    (None: all); ``coords``: its swept values; ``continues``: the run file of a shorter
    run of the same trajectory that this run continues (:func:`simcore.run`'s
    ``continue_from``).
    """

    study: str
    point: str
    params: Mapping
    coords: Mapping = field(default_factory=dict)
    perturb: float = 0.0
    keep_frames_until: float | None = None
    continues: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "params", read_only(self.params))
        object.__setattr__(self, "coords", read_only(self.coords))


FROZEN_FIELDS = ("points", "coords", "sweep", "shared", "continues", "options", "priorities", "settings")


@dataclass(frozen=True)
class StudySpec:
    """A study: its runs and what its rules need (see the module).

    * ``points``: {point: the run's complete simcore parameters}; ``coords``:
      {point: its swept values}; ``sweep``: {parameter: values}, in directory
      order;
    * ``shared``: {point: run file} for the runs that are another study's
      (the same complete parameters: made once); ``continues``: {point: run
      file} for the runs that continue a shorter one; ``options``: {point:
      RunSpec options (perturb, keep_frames_until)}; ``priority`` and
      ``priorities`` ({point: priority}): Snakemake's, higher first;
    * ``steady_fraction``, ``snapshots``: as config.schema.yaml;
      ``figures``: the paper's figures it draws; ``settings``: the rest of
      its validated config (bench, the side study's sections);
    * ``parts``: {name: the spec of sub-study <name>/<part>} of a study made
      of several (sensitivity: a sub-study per knob).
    """

    name: str
    source: str = ""
    points: Mapping = field(default_factory=dict)
    coords: Mapping = field(default_factory=dict)
    sweep: Mapping = field(default_factory=dict)
    steady_fraction: float = 0.5
    snapshots: object = "first_last"
    figures: tuple = ()
    shared: Mapping = field(default_factory=dict)
    continues: Mapping = field(default_factory=dict)
    options: Mapping = field(default_factory=dict)
    priority: int = 0
    priorities: Mapping = field(default_factory=dict)
    settings: Mapping = field(default_factory=dict)
    parts: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if SEP in self.name:
            raise ValueError(f"a study's name holds no {SEP!r}: {self.name!r}")
        for key in FROZEN_FIELDS:
            object.__setattr__(self, key, read_only(getattr(self, key)))
        object.__setattr__(self, "parts", ReadOnlyDict(self.parts))
        object.__setattr__(self, "figures", tuple(self.figures))

    @property
    def results(self):
        """The study's folder: results/<name>."""
        return f"results/{self.name}"

    @property
    def dims(self):
        """Dimensions of the aggregated datasets: the sweep's, then N and shear_rate if fixed."""
        return tuple(self.sweep) + tuple(d for d in ALWAYS_DIMS if d not in self.sweep)

    @property
    def coord_attrs(self):
        """{dim: {"units", "long_name"}} from simcore's parameter registry."""
        return {d: {"units": SPEC[d].units, "long_name": SPEC[d].doc} for d in self.dims}

    @property
    def fixed(self):
        """The parameters that are the same in every run and not swept (a dimension of the
        datasets, even with one value), in the runs' order."""
        runs = list(self.points.values())
        return {k: v for k, v in runs[0].items()
                if k not in self.sweep and all(r[k] == v for r in runs)} if runs else {}

    def run_file(self, point):
        return self.shared.get(point) or f"{self.results}/runs/{point}/run.nc"

    def run_files(self):
        """Every point's run file, in the points' order."""
        return [self.run_file(p) for p in self.points]

    def own_points(self):
        """The points whose runs this study makes (not another study's)."""
        return [p for p in self.points if p not in self.shared]

    def run(self, point):
        """The :class:`RunSpec` of ``point``."""
        if point not in self.points:
            raise KeyError(f"study {self.name} has no point {point!r}")
        opts = dict(self.options.get(point, {}))
        return RunSpec(self.name, point, self.points[point], coords=self.coords.get(point, {}),
                       perturb=float(opts.get("perturb", 0.0)), keep_frames_until=opts.get("keep_frames_until"),
                       continues=self.continues.get(point))

    def priority_of(self, point):
        return int(self.priorities.get(point, self.priority))

    def part(self, name):
        """The spec of sub-study ``<self.name>/<name>``."""
        if name not in self.parts:
            known = ", ".join(self.parts) or "none"
            fail(self.source or self.name, name, f"study {self.name} has no part {name!r} (parts: {known})")
        return self.parts[name]

    def final_state_points(self):
        """The runs Fig. 3 may show, best first: the largest N, the shear rate nearest
        500 1/s, the first of any other value. The first one that did not fail is shown."""
        def key(point):
            prm = self.points[point]
            order = [list(self.sweep[k]).index(self.coords[point][k]) for k in self.sweep if k not in ALWAYS_DIMS]
            return (-prm["N"], abs(prm["shear_rate"] - 500.0), prm["shear_rate"], order)

        return sorted(self.points, key=key)


def sweep_study(name, source, sweep, make_run, **fields):
    """The :class:`StudySpec` of a sweep: one run per point of the Cartesian product of
    ``sweep`` {parameter: values}, with parameters ``make_run(point, coords)``.

    A study that sweeps nothing has one run, its point named by N and the shear rate.
    """
    points, coords = {}, {}
    for point, c in expand_sweep(source, sweep).items():
        params = make_run(point, c)
        if not point:
            point = point_name({d: params[d] for d in ALWAYS_DIMS})
        points[point], coords[point] = params, c
    return StudySpec(name, source, points=points, coords=coords, sweep={k: list(v) for k, v in sweep.items()},
                     **fields)


def run_key(params):
    """What makes two runs the same run: their complete parameters."""
    return tuple(sorted((k, str(v)) for k, v in params.items()))


def share_runs(parts):
    """{part: spec} with every run whose complete parameters equal an earlier part's
    run (in the parts' order) named as that run (``shared``): made once."""
    seen, out = {}, {}
    for name, spec in parts.items():
        shared = dict(spec.shared)
        for point, params in spec.points.items():
            here = spec.run_file(point)
            there = seen.setdefault(run_key(params), here)
            if there != here:
                shared[point] = there
        out[name] = dataclasses.replace(spec, shared=shared)
    return out
