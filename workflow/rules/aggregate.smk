# Per-run netCDF files -> one xarray Dataset per study; benchmark CSVs -> Table 1 data.

# Small jobs: on a cluster they run on the submitting machine, not as SLURM jobs.
localrules:
    aggregate,
    table1,


rule aggregate:
    input:
        runs=[run_file(point) for point in POINTS],
    output:
        timeseries=f"{RESULTS}/timeseries.nc",
        summary=f"{RESULTS}/summary.nc",
    params:
        points=lambda wildcards: [dict(POINTS[p]) for p in POINTS],
        sweep=lambda wildcards: {k: list(v) for k, v in CONFIG["sweep"].items()},
        dims=dataset_dims(),
        coord_attrs=coordinate_attrs(),
        fixed=fixed_parameters(),
        steady_fraction=CONFIG["steady_fraction"],
        study=STUDY,
    log:
        f"{RESULTS}/logs/aggregate.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/aggregate.py"


rule final_state:
    input:
        runs=[run_file(point) for point in final_state_points()],
    output:
        f"{RESULTS}/final_state.nc",
    params:
        points=final_state_points(),
        coords=lambda wildcards: [dict(POINTS[p]) for p in final_state_points()],
    log:
        f"{RESULTS}/logs/final_state.log",
    benchmark:
        f"{RESULTS}/benchmarks/final_state.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/final_state.py"


rule table1:
    input:
        bench=[f"{RESULTS}/bench/N~{n}.csv" for n in bench_N_values()],
    output:
        f"{RESULTS}/table1.csv",
    params:
        steps=CONFIG["bench"]["steps"],
        repeats=CONFIG["bench"]["repeats"],
    log:
        f"{RESULTS}/logs/table1.log",
    benchmark:
        f"{RESULTS}/benchmarks/table1.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/table1.py"
