# The stability study's config: read by the Snakefile (configfile), normalised
# and checked against workflow/schemas/stability.schema.yaml by common.smk
# (CONFIG["stability"]), checked further here and expanded into the parameters
# of every job, when Snakemake reads the workflow. Included by stability.smk.

import posixpath


STAB_SOURCE = "config/stability.yaml: stability"
# simcore parameters the study sets itself, per trial
STAB_STUDY_SET = {k: "set by the study for every run" for k in ("dt", "t_end", "metrics_every", "snapshot_every",
                                                                "checkpoint_every")}
STAB_FIGURES = ("map", "spectral")


def stab_fail(where, message):
    fail(STAB_SOURCE, where, message)


def value_text(value):
    """Directory form of a value: 500.0 -> 500, float32 -> float32."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def stab_check(cfg):
    """The checks beyond the schema (common.smk): parameter names, one place for each parameter."""
    check_names(STAB_SOURCE, "base", cfg["base"], STAB_STUDY_SET)
    for axis, values in cfg["settings"].items():
        if isinstance(values, dict):
            for name, preset in values.items():
                check_names(STAB_SOURCE, f"settings.{axis}.{name}", preset, STAB_STUDY_SET)
                clash = set(preset) & set(cfg["base"])
                if clash:
                    stab_fail(f"base.{sorted(clash)[0]}", f"is also set by settings.{axis}.{name}; give it in one place")
        else:
            check_names(STAB_SOURCE, "settings", {axis: values}, STAB_STUDY_SET)
            if axis in cfg["base"]:
                stab_fail(f"base.{axis}", "is also in settings; give it in one of them")
    s = cfg["search"]
    if not s["dt_min"] <= s["dt_start"] <= s["dt_max"]:
        stab_fail("search.dt_start", "must lie in [dt_min, dt_max]")


def stab_settings(cfg):
    """{directory: {"point": axis -> value, "params": complete parameters}}.

    A directory is e.g. precision~float64/dipoles~mutual3/k_rep~20/shear_rate~500;
    dt and t_end are those of the first trial: the search sets dt per trial.
    """
    out = {}
    axes = cfg["settings"]
    for combo in itertools.product(*(list(v) for v in axes.values())):
        point = dict(zip(axes, combo))
        name = posixpath.join(*(f"{k}~{value_text(v)}" for k, v in point.items()))
        prm = dict(cfg["base"], dt=cfg["search"]["dt_start"], t_end=cfg["search"]["t_end"])
        for axis, value in point.items():
            prm.update(axes[axis][value] if isinstance(axes[axis], dict) else {axis: value})
        try:
            out[name] = {"point": point, "params": make_params(prm).as_dict()}
        except ConfigError as e:
            stab_fail(f"settings ({name})", str(e))
    return out


def stab_chain_runs(cfg):
    """{state: parameters} of the chain-forming runs: the paper's physics, float64, k = 20."""
    out = {}
    sp = cfg["spectral"]
    for name, c in sp["chain_states"].items():
        prm = dict(cfg["base"], dipole_model="mutual", dipole_iterations=3, moment_init="cold", k_rep=20.0,
                   precision="float64", N=c["N"], shear_rate=c["shear_rate"], dt=sp["dt"], t_end=sp["t_end"],
                   checkpoint_every=cfg.get("checkpoint_every", 0))
        try:
            p = make_params(prm)
        except ConfigError as e:
            stab_fail(f"spectral.chain_states.{name}", str(e))
        prm = p.as_dict()
        prm.update(metrics_every=max(1, p.n_steps // 40), snapshot_every=p.n_steps)
        out[name] = prm
    return out


# ---- validate, then derive (all before any job; CONFIG is read-only) ----
STAB = CONFIG["stability"]
stab_check(STAB)
STAB_RESULTS = f"results/{STAB['study']}"
STAB_SETTINGS = stab_settings(STAB)
STAB_CHAINS = stab_chain_runs(STAB)
