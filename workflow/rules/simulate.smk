# One simcore run per point of the sweep, and the short benchmark jobs of Table 1.
#
# Threads and GPUs come from the profile (set-threads / set-resources); a rule
# without them runs on one core. A study point runs in-process
# (workflow/scripts/studies/common.py, run_point) on exactly the threads
# Snakemake gave the job; a run that fails leaves a run file with failed = 1
# and the reason, which the aggregation refuses by name.


rule simulate:
    output:
        run=f"{RESULTS}/runs/{{point}}/run.nc",
        params=f"{RESULTS}/runs/{{point}}/params.yaml",
    params:
        # the complete simcore configuration, also written next to the run file
        config=lambda wildcards: RUN_PARAMETERS[wildcards.point],
    log:
        f"{RESULTS}/logs/simulate/{{point}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{point}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/simulate.py"


rule bench:
    output:
        f"{RESULTS}/bench/N~{{N}}.csv",
    params:
        options=bench_options(),
    # A timing needs the machine to itself: by default a benchmark job takes
    # every core Snakemake was given, so that nothing runs beside it. This is
    # a property of the measurement, not a site setting; profiles override it
    # with set-threads (on a cluster, where the job has its node share).
    threads: lambda wildcards: workflow.cores
    log:
        f"{RESULTS}/logs/bench/N~{{N}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/bench/N~{{N}}.tsv"
    conda:
        "../envs/simcore.yaml"
    shell:
        "NUMBA_NUM_THREADS={threads} python -m simcore bench --N {wildcards.N} "
        "{params.options} --out {output} > {log} 2>&1"
