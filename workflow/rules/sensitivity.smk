# The sensitivity study: one sub-study per knob around the paper's point
# (docs/pipeline.md, "The sensitivity study").
#
#   snakemake sensitivity --cores 2
#
# Its config, config/sensitivity.yaml (the keys under `sensitivity:`), is read by
# Snakemake's configfile and checked by the validator of common.smk when
# Snakemake reads the workflow. Each sub-study is an ordinary study of the main
# pipeline: its runs are made by the simulate rule's script and aggregated by the
# aggregate rule's script into results/sensitivity/<knob>/timeseries.nc and
# summary.nc, with the knob and the seed as sweep dimensions. Data path:
# config -> <knob>/runs/<point>/run.nc -> <knob>/summary.nc -> table.csv,
# exponents.csv, figures; stability/<setting>/trials.csv -> stability.csv.


include: "sensitivity_config.smk"


rule sensitivity:
    input:
        [f"{SENS_RESULTS}/{s}/summary.nc" for s in SENS_SUBS],
        f"{SENS_RESULTS}/stability.csv",
        f"{SENS_RESULTS}/table.csv",
        f"{SENS_RESULTS}/table.md",
        f"{SENS_RESULTS}/exponents.csv",
        f"{SENS_RESULTS}/exponents.md",
        [f"{SENS_RESULTS}/figures/{k}.{ext}" for k in SENS_FIGURES for ext in ("png", "pdf", "txt")],


rule sensitivity_simulate:
    output:
        run=f"{SENS_RESULTS}/{{srun}}/run.nc",
        params=f"{SENS_RESULTS}/{{srun}}/params.yaml",
    wildcard_constraints:
        srun="|".join(re.escape(r) for r in SENS_RUNS),
    params:
        config=lambda wildcards: SENS_RUNS[wildcards.srun],
        gpus=machine_gpus,
    resources:
        gpu=0,
    log:
        f"{SENS_RESULTS}/logs/simulate/{{srun}}.log",
    benchmark:
        f"{SENS_RESULTS}/benchmarks/simulate/{{srun}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/simulate.py"


rule sensitivity_aggregate:
    input:
        runs=lambda wildcards: [f"{SENS_RESULTS}/{SENS_WHERE[wildcards.sub][p]}/run.nc" for p in SENS_POINTS[wildcards.sub]],
    output:
        timeseries=f"{SENS_RESULTS}/{{sub}}/timeseries.nc",
        summary=f"{SENS_RESULTS}/{{sub}}/summary.nc",
    wildcard_constraints:
        sub="|".join(re.escape(s) for s in SENS_SUBS),
    params:
        points=lambda wildcards: [dict(c) for c in SENS_POINTS[wildcards.sub].values()],
        sweep=lambda wildcards: {k: list(v) for k, v in SENS_SUBS[wildcards.sub]["sweep"].items()},
        dims=lambda wildcards: sens_dims(SENS_SUBS[wildcards.sub]),
        coord_attrs=lambda wildcards: {k: {"units": SPEC[k].units, "long_name": SPEC[k].doc}
                                       for k in sens_dims(SENS_SUBS[wildcards.sub])},
        fixed=lambda wildcards: sens_fixed(SENS_PARAMS[wildcards.sub]),
        steady_fraction=SENS["steady_fraction"],
        study=lambda wildcards: f"{SENS['study']}/{wildcards.sub}",
    log:
        f"{SENS_RESULTS}/logs/aggregate/{{sub}}.log",
    benchmark:
        f"{SENS_RESULTS}/benchmarks/aggregate/{{sub}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/aggregate.py"


rule sensitivity_stability_search:
    output:
        f"{SENS_RESULTS}/stability/{{ssetting}}/trials.csv",
    wildcard_constraints:
        ssetting="|".join(re.escape(s) for s in SENS_STAB),
    params:
        config=lambda wildcards: SENS_STAB[wildcards.ssetting]["params"],
        point=lambda wildcards: SENS_STAB[wildcards.ssetting]["point"],
        search=SENS["stability"]["search"],
    log:
        f"{SENS_RESULTS}/logs/stability/{{ssetting}}.log",
    benchmark:
        f"{SENS_RESULTS}/benchmarks/stability/{{ssetting}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_search.py"


rule sensitivity_report:
    input:
        summaries=[f"{SENS_RESULTS}/{s}/summary.nc" for s in SENS_SUBS],
        trials=[f"{SENS_RESULTS}/stability/{s}/trials.csv" for s in SENS_STAB],
    output:
        table=f"{SENS_RESULTS}/table.csv",
        table_md=f"{SENS_RESULTS}/table.md",
        exponents=f"{SENS_RESULTS}/exponents.csv",
        exponents_md=f"{SENS_RESULTS}/exponents.md",
        stability=f"{SENS_RESULTS}/stability.csv",
        figures=[f"{SENS_RESULTS}/figures/{k}.{ext}" for k in SENS_FIGURES for ext in ("png", "pdf", "txt")],
    params:
        subs=list(SENS_SUBS),
        sub_info={s: {"parameter": sens_parameter(s), "N": sens_fixed(SENS_PARAMS[s])["N"]} for s in SENS_SUBS},
        runs={s: [{"coords": dict(SENS_POINTS[s][p]), "dt": SENS_PARAMS[s][p]["dt"],
                   "steps": int(round(SENS_PARAMS[s][p]["t_end"] / SENS_PARAMS[s][p]["dt"])),
                   "t_end": SENS_PARAMS[s][p]["t_end"]}
                  for p in SENS_POINTS[s]] for s in SENS_SUBS},
        stab_settings={s: v["point"] for s, v in SENS_STAB.items()},
        study_dt=sens_stab_study_dt(),
        fits=SENS["fits"],
        paper_peak=SENS["paper_peak_stress"],
        base=make_params(SENS["base"]).as_dict(),
        figure_parameters=SENS_FIGURES,  # output.figures: png, pdf, txt of each, in this order
    log:
        f"{SENS_RESULTS}/logs/report.log",
    benchmark:
        f"{SENS_RESULTS}/benchmarks/report.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/sensitivity_report.py"
