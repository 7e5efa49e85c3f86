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


include: "stability_config.smk"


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
