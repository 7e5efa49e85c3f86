# The sensitivity study's config: read by the Snakefile (configfile),
# normalised and checked against workflow/schemas/sensitivity.schema.yaml by
# common.smk (CONFIG["sensitivity"]); here every sub-study, an ordinary study
# config, is checked against config.schema.yaml and expanded into the
# parameters of every run, when Snakemake reads the workflow. Included by
# sensitivity.smk.

import posixpath

from simcore.timescales import aligned_dt


SENS_SOURCE = "config/sensitivity.yaml: sensitivity"
# simcore parameters the study sets itself, per run
SENS_STUDY_SET = {"seed": "set by the study (base_seeds, knobs.<name>.seeds)",
                  "snapshot_every": "set by the study (snapshots)"}
SENS_BASE = "base"


def sens_fail(where, message):
    fail(SENS_SOURCE, where, message)


def sens_substudies(cfg):
    """{name: study config}: the base (sweep: seed) and one per knob (sweep: knob, seed),
    each in the form of config/config.yaml (study, sweep, fixed, snapshots, steady_fraction)."""
    out = {SENS_BASE: {"sweep": {"seed": list(cfg["base_seeds"])}, "fixed": dict(cfg["base"])}}
    for name, knob in cfg["knobs"].items():
        if name == SENS_BASE:
            sens_fail(f"knobs.{name}", f"{SENS_BASE!r} is the name of the seed sub-study")
        parameter = knob.get("parameter", name)
        where = f"knobs.{name}"
        check_names(SENS_SOURCE, where, {parameter: None}, SENS_STUDY_SET)
        check_names(SENS_SOURCE, f"{where}.set", knob.get("set", {}), SENS_STUDY_SET)
        if parameter in knob.get("set", {}):
            sens_fail(f"{where}.set.{parameter}", "is the knob itself; give its values in `values`")
        fixed = dict(cfg["base"], **knob.get("set", {}))
        fixed.pop(parameter, None)
        values = [parameter_value(SENS_SOURCE, f"{where}.values[{i}]", parameter, v)
                  for i, v in enumerate(knob["values"])]
        out[name] = {"sweep": {parameter: values,
                               "seed": list(knob["seeds"])},
                     "fixed": fixed}
    for name, sub in out.items():
        sub.update(study=f"{cfg['study']}/{name}", snapshots=cfg["snapshots"], steady_fraction=cfg["steady_fraction"])
        check = {k: v for k, v in sub.items() if k != "study"}
        check_schema(f"{SENS_SOURCE}: knobs.{name}" if name != SENS_BASE else SENS_SOURCE, check,
                     "../schemas/config.schema.yaml")
    return out


def sens_run_parameters(cfg, sub, coords):
    """The complete simcore parameters of one run: the sub-study's fixed values and the
    point's, with dt = aligned_dt(run, base) (base dt / n, n = ceil(tau_c(base) /
    tau_c(run))) and metrics_every = n x the base's, so that every run samples at the
    base's times (when scale_dt), validated by simcore."""
    prm = {"backend": CONFIG["backend"], **sub["fixed"], **coords}  # the profile's backend unless the study names one
    try:
        base = make_params(cfg["base"])
        p = make_params(prm)
        if cfg["scale_dt"]:
            dt = aligned_dt(p, base)
            every = base.metrics_every * int(round(base.dt / dt))
            p = make_params(dict(prm, dt=dt, metrics_every=every))
    except ConfigError as e:
        sens_fail(f"knobs.{sub['study'].split('/')[-1]} ({e.key})", str(e))
    params = p.as_dict()
    params["snapshot_every"] = p.n_steps if cfg["snapshots"] == "first_last" else int(cfg["snapshots"])
    return params


def sens_expand(cfg, subs):
    """{sub: {point: coords}}, {sub: {point: parameters}}, {sub: {point: run directory}}.

    A run whose complete parameters equal an earlier sub-study's run (the base
    values of every knob) is that run: its directory is the first sub-study's
    (the base first, then the knobs in config order)."""
    points, params, where = {}, {}, {}
    seen = {}
    for name, sub in subs.items():
        points[name] = expand_sweep(sub)
        params[name], where[name] = {}, {}
        for point, coords in points[name].items():
            prm = sens_run_parameters(cfg, sub, coords)
            key = tuple(sorted((k, str(v)) for k, v in prm.items()))
            params[name][point] = prm
            where[name][point] = seen.setdefault(key, f"{name}/runs/{point}")
    return points, params, where


def sens_fixed(params):
    """The parameters that are the same in every run of a sub-study."""
    runs = list(params.values())
    return {k: v for k, v in runs[0].items() if all(r[k] == v for r in runs)}


def sens_dims(sub):
    return list(sub["sweep"]) + [d for d in ALWAYS_DIMS if d not in sub["sweep"]]


def sens_parameter(sub):
    """The swept parameter of a sub-study: its knob's (seed for the base)."""
    return "seed" if sub == SENS_BASE else SENS["knobs"][sub].get("parameter", sub)


def sens_stab_study_dt():
    """{stability setting: the dt the study's runs with that setting's values use} [s]."""
    base = make_params(SENS["base"])
    return {name: aligned_dt(dict(SENS["base"], **s["point"]), base) for name, s in SENS_STAB.items()}


def sens_stab_settings(cfg):
    """{directory: {"point", "params"}} of the stability searches (as stab_settings)."""
    out = {}
    axes = cfg["stability"]["settings"]
    check_names(SENS_SOURCE, "stability.settings", axes, SENS_STUDY_SET)
    for combo in itertools.product(*axes.values()):
        point = dict(zip(axes, combo))
        name = posixpath.join(*(f"{k}~{format_value(v)}" for k, v in point.items()))
        prm = {"backend": CONFIG["backend"], **cfg["base"], "dt": cfg["stability"]["search"]["dt_start"],
               "t_end": cfg["stability"]["search"]["t_end"]}
        prm.update(point)
        try:
            out[name] = {"point": point, "params": dict(make_params(prm).as_dict(), seed=cfg["base_seeds"][0])}
        except ConfigError as e:
            sens_fail(f"stability.settings ({name})", str(e))
    return out


# ---- validate, then derive (all before any job; CONFIG is read-only) ----
SENS = CONFIG["sensitivity"]
check_names(SENS_SOURCE, "base", SENS["base"], SENS_STUDY_SET)
SENS_RESULTS = f"results/{SENS['study']}"
SENS_SUBS = sens_substudies(SENS)
SENS_POINTS, SENS_PARAMS, SENS_WHERE = sens_expand(SENS, SENS_SUBS)
# every run directory -> its parameters (the runs that the study makes)
SENS_RUNS = {SENS_WHERE[s][p]: SENS_PARAMS[s][p] for s in SENS_SUBS for p in SENS_POINTS[s]}
SENS_STAB = sens_stab_settings(SENS)
for _i, _name in enumerate(SENS["fits"]):
    if _name not in SENS["knobs"]:
        sens_fail(f"fits[{_i}]", f"no such knob: {_name!r}")
# one figure per knob parameter, with every sub-study of that parameter (the N = 10480 checks too)
SENS_FIGURES = list(dict.fromkeys(sens_parameter(s) for s in SENS["knobs"]))
