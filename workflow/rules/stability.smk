# The stability study: the largest stable time step per setting, and the
# spectral radius of the mutual-dipole iteration (docs/stability.md).
#
#   snakemake stability --cores 2
#
# Its config, config/stability.yaml (the keys under `stability:`), is read by
# Snakemake's configfile and checked against workflow/schemas/stability.schema.yaml
# by the validator of common.smk when Snakemake reads the workflow. Data path:
# config -> search/<setting>/trials.csv -> trials.csv, table.csv, table.md ->
# figures; chains/<state>/run.nc + the quick study's final_state.nc + clusters
# -> spectral.csv, spectral.md.


configfile: "config/stability.yaml"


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
    """The checks beyond the schema: parameter names, one place for each parameter."""
    check_schema(STAB_SOURCE, cfg, "../schemas/stability.schema.yaml")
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
        name = "/".join(f"{k}~{value_text(v)}" for k, v in point.items())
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
                   precision="float64", N=c["N"], shear_rate=c["shear_rate"], dt=sp["dt"], t_end=sp["t_end"])
        try:
            p = make_params(prm)
        except ConfigError as e:
            stab_fail(f"spectral.chain_states.{name}", str(e))
        prm = p.as_dict()
        prm.update(metrics_every=max(1, p.n_steps // 40), snapshot_every=p.n_steps)
        out[name] = prm
    return out


# ---- validate, then derive (all before any job; nothing is written back into the config) ----
if not isinstance(config.get("stability"), dict):
    fail("config/stability.yaml", "stability", "the stability study's keys must sit under `stability:`")
STAB = config["stability"]
stab_check(STAB)
STAB_RESULTS = f"results/{STAB['study']}"
STAB_SETTINGS = stab_settings(STAB)
STAB_CHAINS = stab_chain_runs(STAB)


rule stability:
    input:
        f"{STAB_RESULTS}/table.csv",
        f"{STAB_RESULTS}/table.md",
        f"{STAB_RESULTS}/trials.csv",
        f"{STAB_RESULTS}/spectral.csv",
        f"{STAB_RESULTS}/spectral.md",
        [f"{STAB_RESULTS}/figures/{fig}.{ext}" for fig in STAB_FIGURES for ext in ("png", "pdf", "txt")],


rule stability_search:
    output:
        f"{STAB_RESULTS}/search/{{setting}}/trials.csv",
    wildcard_constraints:
        setting="|".join(re.escape(s) for s in STAB_SETTINGS),
    params:
        config=lambda wildcards: STAB_SETTINGS[wildcards.setting]["params"],
        point=lambda wildcards: STAB_SETTINGS[wildcards.setting]["point"],
        search=STAB["search"],
    log:
        f"{STAB_RESULTS}/logs/search/{{setting}}.log",
    benchmark:
        f"{STAB_RESULTS}/benchmarks/search/{{setting}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_search.py"


rule stability_map:
    input:
        trials=[f"{STAB_RESULTS}/search/{s}/trials.csv" for s in STAB_SETTINGS],
    output:
        table=f"{STAB_RESULTS}/table.csv",
        md=f"{STAB_RESULTS}/table.md",
        trials=f"{STAB_RESULTS}/trials.csv",
        png=f"{STAB_RESULTS}/figures/map.png",
        pdf=f"{STAB_RESULTS}/figures/map.pdf",
        caption=f"{STAB_RESULTS}/figures/map.txt",
    params:
        settings=list(STAB["settings"]),
        search=STAB["search"],
        paper_dt=5.0e-8,
    log:
        f"{STAB_RESULTS}/logs/map.log",
    benchmark:
        f"{STAB_RESULTS}/benchmarks/map.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_map.py"


rule stability_chain_run:
    output:
        f"{STAB_RESULTS}/chains/{{chain}}/run.nc",
    wildcard_constraints:
        chain="|".join(re.escape(s) for s in STAB_CHAINS),
    params:
        config=lambda wildcards: STAB_CHAINS[wildcards.chain],
    log:
        f"{STAB_RESULTS}/logs/chains/{{chain}}.log",
    benchmark:
        f"{STAB_RESULTS}/benchmarks/chains/{{chain}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_chain_run.py"


rule stability_spectral:
    input:
        chains=[f"{STAB_RESULTS}/chains/{c}/run.nc" for c in STAB_CHAINS],
        quick_final_state=STAB["spectral"]["quick_final_state"],
    output:
        csv=f"{STAB_RESULTS}/spectral.csv",
        md=f"{STAB_RESULTS}/spectral.md",
        png=f"{STAB_RESULTS}/figures/spectral.png",
        pdf=f"{STAB_RESULTS}/figures/spectral.pdf",
        caption=f"{STAB_RESULTS}/figures/spectral.txt",
    params:
        chain_names=list(STAB_CHAINS),
        clusters=STAB["spectral"]["clusters"],
        base=STAB["base"],
        sweeps=STAB["spectral"]["sweeps"],
    log:
        f"{STAB_RESULTS}/logs/spectral.log",
    benchmark:
        f"{STAB_RESULTS}/benchmarks/spectral.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_spectral.py"
