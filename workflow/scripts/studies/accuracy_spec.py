"""The accuracy study's spec (config/accuracy.yaml, docs/accuracy.md): every run is
the paper's settings changed by one variant's ``set``, in one case (N, shear
rate), over a short or a long span. A run's point is ``case~<case>/variant~<variant>``;
the reference runs, the longest, go first (priority). The study's sections
(cases, variants, timing, solvers) are its ``settings``.
"""

from __future__ import annotations

from simcore import ConfigError, make_params

from .spec import StudySpec, point_name
from .validate import check_names, fail

SOURCE = "config/accuracy.yaml: accuracy"
# simcore parameters the study sets itself, per run
STUDY_SET = {k: "set by the study for every run"
             for k in ("N", "shear_rate", "t_end", "metrics_every", "snapshot_every", "checkpoint_every")}
REFERENCE_PRIORITY = 100


def _multiple(big, small, tol=1e-9):
    q = big / small
    return abs(q - round(q)) <= tol * max(q, 1.0) and round(q) >= 1


def check(cfg):
    """The checks beyond the schema: parameter names, references between the sections."""
    check_names(SOURCE, "paper", cfg["paper"], STUDY_SET)
    for name, c in cfg["cases"].items():
        check_names(SOURCE, f"cases.{name}.set", c.get("set", {}), STUDY_SET)
    for name, v in cfg["variants"].items():
        check_names(SOURCE, f"variants.{name}.set", v["set"], STUDY_SET)
        for case in v["runs"]:
            if case not in cfg["cases"]:
                fail(SOURCE, f"variants.{name}.runs.{case}", f"no such case (cases: {', '.join(cfg['cases'])})")
    check_names(SOURCE, "solvers.converged", cfg["solvers"]["converged"], STUDY_SET)
    for name, s in cfg["solvers"]["settings"].items():
        check_names(SOURCE, f"solvers.settings.{name}", s, STUDY_SET)
    for key in ("reference_variant", "cutoff_reference", "chaos_variant"):
        if cfg[key] not in cfg["variants"]:
            fail(SOURCE, key, f"no such variant: {cfg[key]!r}")
    for key in ("seed_variants", "figure_variants"):
        for i, name in enumerate(cfg[key]):
            if name not in cfg["variants"]:
                fail(SOURCE, f"{key}[{i}]", f"no such variant: {name!r}")
    for case, c in cfg["cases"].items():
        for name in (cfg["reference_variant"], "paper"):
            if cfg["variants"].get(name, {}).get("runs", {}).get(case) != c["span"]:
                fail(SOURCE, f"variants.{name}.runs.{case}",
                     f"the {name} run of every case must have the case's span ({c['span']})")
    for case in cfg["timing"]["states"]:
        if case not in cfg["cases"]:
            fail(SOURCE, f"timing.states.{case}", "no such case")
    for name, s in cfg["solvers"]["states"].items():
        if s["case"] not in cfg["cases"]:
            fail(SOURCE, f"solvers.states.{name}.case", f"no such case: {s['case']!r}")
    if cfg["trajectory_time"] > cfg["spans"]["short"] * (1 + 1e-12):
        fail(SOURCE, "trajectory_time", f"{cfg['trajectory_time']} s is beyond spans.short = {cfg['spans']['short']} s")


def time_scale(case_cfg):
    """A case's ``time_scale`` s (default 1): its runs take every time of the study's design
    divided by s (each variant's dt, the sample grid, the spans, the trajectory time), so that
    a case under force_convention paper (forces 4 pi larger, s = 13 as the quick study aligns
    its dt) runs the same number of steps over the same magnetic time as its si case."""
    return float(case_cfg.get("time_scale", 1.0))


def run_parameters(cfg, case, variant):
    """The complete simcore configuration of one run (simcore-validated): samples and
    snapshots every ``sample_every`` (or every step, for a longer dt)."""
    v = cfg["variants"][variant]
    c = cfg["cases"][case]
    scale = time_scale(c)
    merged = dict(cfg["paper"])
    merged.update(v["set"])
    merged.update(c.get("set", {}))
    merged.update(N=c["N"], shear_rate=c["shear_rate"], t_end=cfg["spans"][v["runs"][case]] / scale,
                  dt=merged["dt"] / scale, checkpoint_every=cfg.get("checkpoint_every", 0))
    where = f"variants.{variant} (case {case})"
    try:
        p = make_params(merged)
    except ConfigError as e:
        fail(SOURCE, where, str(e))
    every = cfg["sample_every"] / scale
    if p.dt <= every * (1 + 1e-12):
        if not _multiple(every, p.dt):
            fail(SOURCE, f"{where}: dt", f"dt={p.dt} s does not divide sample_every={every} s")
        steps = int(round(every / p.dt))
    else:
        if not _multiple(p.dt, every):
            fail(SOURCE, f"{where}: dt", f"dt={p.dt} s is not a multiple of sample_every={every} s")
        steps = 1
    if not _multiple(p.t_end, max(p.dt, every)):
        fail(SOURCE, f"{where}: spans", f"the span {p.t_end} s is not a multiple of {max(p.dt, every)} s")
    params = p.as_dict()
    params.update(metrics_every=steps, snapshot_every=steps)
    return params


def solver_parameters(cfg):
    """{state: {setting: complete parameters}} of the solver comparison, the converged settings included."""
    out = {}
    for state, s in cfg["solvers"]["states"].items():
        case = cfg["cases"][s["case"]]
        base = dict(cfg["paper"], N=case["N"], shear_rate=case["shear_rate"])
        settings = dict(cfg["solvers"]["settings"], converged=cfg["solvers"]["converged"])
        out[state] = {}
        for name, changes in settings.items():
            try:
                out[state][name] = make_params(dict(base, **changes)).as_dict()
            except ConfigError as e:
                fail(SOURCE, f"solvers.settings.{name}", str(e))
    return out


def point(case, variant):
    return point_name({"case": case, "variant": variant})


def build(cfg, backend=None):
    """The study's spec; ``backend`` is unused: the study names its own (cpu), whose timings it compares."""
    check(cfg)
    points, coords, options, priorities = {}, {}, {}, {}
    for variant, v in cfg["variants"].items():
        for case in v["runs"]:
            name = point(case, variant)
            points[name] = run_parameters(cfg, case, variant)
            coords[name] = {"case": case, "variant": variant}
            options[name] = {"perturb": float(v.get("perturb", 0.0)),
                             "keep_frames_until": cfg["trajectory_time"] / time_scale(cfg["cases"][case])}
            if variant == cfg["reference_variant"]:
                priorities[name] = REFERENCE_PRIORITY
    settings = dict(cfg, solver_parameters=solver_parameters(cfg))
    return StudySpec("accuracy", SOURCE, points=points, coords=coords, options=options, priorities=priorities,
                     steady_fraction=cfg["steady_fraction"], settings=settings)
