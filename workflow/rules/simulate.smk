# One simcore run per point of the sweep, and the short benchmark jobs of Table 1.
#
# Threads and GPUs come from the profile (set-threads / set-resources); a rule
# without them runs on one core. NUMBA_NUM_THREADS makes simcore's parallel
# loops use exactly the threads Snakemake gave the job.


rule simulate:
    output:
        run=f"{RESULTS}/runs/{{point}}/run.nc",
        params=f"{RESULTS}/runs/{{point}}/params.yaml",
    params:
        # the complete simcore configuration, written next to the run file
        config=lambda wildcards: yaml_text(RUN_PARAMETERS[wildcards.point]),
        gpus=machine_gpus,
        gpu_slot=GPU_SLOT,
    resources:
        mem_mb=simulate_mem_mb,
        runtime=simulate_runtime,
        gpu=0,  # profiles give simulate jobs a GPU (set-resources)
    log:
        f"{RESULTS}/logs/simulate/{{point}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{point}}.tsv"
    conda:
        "../envs/simcore.yaml"
    shell:
        "printf '%s' {params.config:q} > {output.params} && "
        "NUMBA_NUM_THREADS={threads} python {params.gpu_slot:q} --devices {params.gpus} --need {resources.gpu} -- "
        "python -m simcore run {output.params} --out {output.run} > {log} 2>&1"


# The run's frames for OVITO and MDAnalysis (AMBER NetCDF, `simcore export`).
rule trajectory:
    input:
        run=f"{RESULTS}/runs/{{point}}/run.nc",
    output:
        f"{RESULTS}/runs/{{point}}/trajectory.nc",
    log:
        f"{RESULTS}/logs/trajectory/{{point}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/trajectory/{{point}}.tsv"
    conda:
        "../envs/simcore.yaml"
    shell:
        "python -m simcore export {input.run} --out {output} > {log} 2>&1"


rule bench:
    output:
        f"{RESULTS}/bench/N~{{N}}.csv",
    params:
        options=bench_options(),
        gpus=machine_gpus,
        gpu_slot=GPU_SLOT,
    resources:
        gpu=0,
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
        "NUMBA_NUM_THREADS={threads} python {params.gpu_slot:q} --devices {params.gpus} --need {resources.gpu} -- "
        "python -m simcore bench --N {wildcards.N} "
        "{params.options} --out {output} > {log} 2>&1"
