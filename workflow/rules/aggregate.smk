# Per-run netCDF -> one xarray Dataset per study; the run Fig. 3 shows; benchmark
# CSVs -> Table 1 data. The aggregate and final_state rules serve every study
# that has runs (results/<study>/: the main study, sensitivity/<knob>,
# reproduction/<grid>), each from its spec (studies.spec.StudySpec).

# Small jobs: on a cluster they run on the submitting machine, not as SLURM jobs.
localrules:
    aggregate,
    table1,


rule aggregate:
    input:
        runs=lambda wildcards: study(wildcards.study).run_files(),
    output:
        timeseries="results/{study}/timeseries.nc",
        summary="results/{study}/summary.nc",
    params:
        spec=lambda wildcards: study(wildcards.study),
    log:
        "results/{study}/logs/aggregate.log",
    benchmark:
        "results/{study}/benchmarks/aggregate.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/aggregate.py"


rule final_state:
    input:
        runs=lambda wildcards: final_state_runs(study(wildcards.study)),
    output:
        "results/{study}/final_state.nc",
    params:
        spec=lambda wildcards: study(wildcards.study),
    log:
        "results/{study}/logs/final_state.log",
    benchmark:
        "results/{study}/benchmarks/final_state.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/final_state.py"


rule table1:
    input:
        bench=[f"{RESULTS}/bench/N~{n}.csv" for n in MAIN.settings["bench"]["N"]],
    output:
        f"{RESULTS}/table1.csv",
    params:
        bench=MAIN.settings["bench"],
    log:
        f"{RESULTS}/logs/table1.log",
    benchmark:
        f"{RESULTS}/benchmarks/table1.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/table1.py"
