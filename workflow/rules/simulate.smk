# One simcore run per point of a study, the run's frames as a trajectory, and the
# short benchmark jobs of the main study's Table 1.
#
# Every study's runs are made here: results/<study>/runs/<point>/run.nc, with
# the run's complete parameters from the study's spec (studies.spec.RunSpec:
# the quick and paper grids, the sensitivity and reproduction sub-studies,
# the accuracy study's variants, the stability study's chain runs). A run
# that continues a shorter run of the same trajectory has that run file as
# its input. Threads and GPUs come from the profile (set-threads /
# set-resources); a rule without them runs on one core. A study point runs
# in-process (workflow/scripts/studies/common.py, run_point) on exactly the
# threads Snakemake gave the job; a run that fails leaves a run file with
# failed = 1 and the reason, which the aggregation refuses by name. A simulate
# job that holds `gpu` slots takes its devices in-process
# (workflow/scripts/gpu_slot.py, claim) before the run starts.


rule simulate:
    input:
        unpack(continued_run),
    output:
        run="results/{study}/runs/{point}/run.nc",
        params="results/{study}/runs/{point}/params.yaml",
    params:
        # the run's complete simcore configuration (also written next to the run file) and how it starts
        run=lambda wildcards: study(wildcards.study).run(wildcards.point),
        gpus=machine_gpus,
    resources:
        mem_mb=simulate_mem_mb,
        runtime=simulate_runtime,
        gpu=0,  # profiles give simulate jobs a GPU (set-resources)
    priority: lambda wildcards: study(wildcards.study).priority_of(wildcards.point)
    log:
        "results/{study}/logs/simulate/{point}.log",
    benchmark:
        "results/{study}/benchmarks/simulate/{point}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/simulate.py"


# The run's frames for OVITO and MDAnalysis (AMBER NetCDF, `simcore export`).
rule trajectory:
    input:
        run="results/{study}/runs/{point}/run.nc",
    output:
        "results/{study}/runs/{point}/trajectory.nc",
    log:
        "results/{study}/logs/trajectory/{point}.log",
    benchmark:
        "results/{study}/benchmarks/trajectory/{point}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/trajectory.py"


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
