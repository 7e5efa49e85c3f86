# The accuracy study's config: read by the Snakefile (configfile), normalised
# and checked against workflow/schemas/accuracy.schema.yaml by common.smk
# (CONFIG["accuracy"]), checked further here and expanded into the parameters
# of every job, when Snakemake reads the workflow. Included by accuracy.smk.


ACC_SOURCE = "config/accuracy.yaml: accuracy"
# simcore parameters the study sets itself, per run
ACC_STUDY_SET = {k: "set by the study for every run"
                 for k in ("N", "shear_rate", "t_end", "metrics_every", "snapshot_every", "checkpoint_every")}
ACC_FIGURES = ("pareto", "timeseries", "trajectory", "solvers")


def acc_fail(where, message):
    fail(ACC_SOURCE, where, message)


def _multiple(big, small, tol=1e-9):
    q = big / small
    return abs(q - round(q)) <= tol * max(q, 1.0) and round(q) >= 1


def acc_check(cfg):
    """The checks beyond the schema (common.smk): parameter names, references between the sections."""
    check_names(ACC_SOURCE, "paper", cfg["paper"], ACC_STUDY_SET)
    for name, v in cfg["variants"].items():
        check_names(ACC_SOURCE, f"variants.{name}.set", v["set"], ACC_STUDY_SET)
        for case in v["runs"]:
            if case not in cfg["cases"]:
                acc_fail(f"variants.{name}.runs.{case}", f"no such case (cases: {', '.join(cfg['cases'])})")
    check_names(ACC_SOURCE, "solvers.converged", cfg["solvers"]["converged"], ACC_STUDY_SET)
    for name, s in cfg["solvers"]["settings"].items():
        check_names(ACC_SOURCE, f"solvers.settings.{name}", s, ACC_STUDY_SET)
    for key in ("reference_variant", "cutoff_reference", "chaos_variant"):
        if cfg[key] not in cfg["variants"]:
            acc_fail(key, f"no such variant: {cfg[key]!r}")
    for key in ("seed_variants", "figure_variants"):
        for i, name in enumerate(cfg[key]):
            if name not in cfg["variants"]:
                acc_fail(f"{key}[{i}]", f"no such variant: {name!r}")
    for case, c in cfg["cases"].items():
        for name in (cfg["reference_variant"], "paper"):
            if cfg["variants"].get(name, {}).get("runs", {}).get(case) != c["span"]:
                acc_fail(f"variants.{name}.runs.{case}", f"the {name} run of every case must have the case's span ({c['span']})")
    for case in cfg["timing"]["states"]:
        if case not in cfg["cases"]:
            acc_fail(f"timing.states.{case}", "no such case")
    for name, s in cfg["solvers"]["states"].items():
        if s["case"] not in cfg["cases"]:
            acc_fail(f"solvers.states.{name}.case", f"no such case: {s['case']!r}")
    if cfg["trajectory_time"] > cfg["spans"]["short"] * (1 + 1e-12):
        acc_fail("trajectory_time", f"{cfg['trajectory_time']} s is beyond spans.short = {cfg['spans']['short']} s")


def acc_run_parameters(cfg, case, variant):
    """The complete simcore configuration of one run (simcore-validated)."""
    v = cfg["variants"][variant]
    c = cfg["cases"][case]
    merged = dict(cfg["paper"])
    merged.update(v["set"])
    merged.update(N=c["N"], shear_rate=c["shear_rate"], t_end=cfg["spans"][v["runs"][case]],
                  checkpoint_every=cfg.get("checkpoint_every", 0))
    where = f"variants.{variant} (case {case})"
    try:
        p = make_params(merged)
    except ConfigError as e:
        acc_fail(where, str(e))
    every = cfg["sample_every"]
    if p.dt <= every * (1 + 1e-12):
        if not _multiple(every, p.dt):
            acc_fail(f"{where}: dt", f"dt={p.dt} s does not divide sample_every={every} s")
        steps = int(round(every / p.dt))
    else:
        if not _multiple(p.dt, every):
            acc_fail(f"{where}: dt", f"dt={p.dt} s is not a multiple of sample_every={every} s")
        steps = 1
    if not _multiple(p.t_end, max(p.dt, every)):
        acc_fail(f"{where}: spans", f"the span {p.t_end} s is not a multiple of {max(p.dt, every)} s")
    params = p.as_dict()
    params.update(metrics_every=steps, snapshot_every=steps)
    return params


def acc_solver_parameters(cfg):
    """{state: {setting: complete parameters}}, the converged settings included."""
    out = {}
    for state, s in cfg["solvers"]["states"].items():
        case = cfg["cases"][s["case"]]
        base = dict(cfg["paper"], N=case["N"], shear_rate=case["shear_rate"])
        settings = dict(cfg["solvers"]["settings"], converged=cfg["solvers"]["converged"])
        out[state] = {}
        for name, changes in settings.items():
            try:
                out[state][name] = make_params(dict(base, **changes)).as_dict()
            except ConfigError as e:
                acc_fail(f"solvers.settings.{name}", str(e))
    return out


def acc_run_file(case, variant):
    return f"{ACC_RESULTS}/runs/{case}/{variant}/run.nc"


def acc_run_table():
    """One row per run: case, variant, group, span and its complete parameters."""
    return [
        {"case": case, "variant": variant, "group": ACC["variants"][variant]["group"],
         "span": ACC["variants"][variant]["runs"][case], "params": prm}
        for (case, variant), prm in ACC_RUNS.items()
    ]


def acc_timing_jobs():
    """(case of the timed state, variant, parameters) for every variant at every timed N."""
    jobs = []
    for case in ACC["timing"]["states"]:
        n = ACC["cases"][case]["N"]
        for variant, v in ACC["variants"].items():
            here = [c for c in v["runs"] if ACC["cases"][c]["N"] == n]
            if not here or v["group"] == "seed":
                continue  # seeds cost what the paper's settings cost
            prm = dict(ACC_RUNS[(here[0], variant)], shear_rate=ACC["cases"][case]["shear_rate"])
            jobs.append({"case": case, "variant": variant, "params": prm})
    return jobs


def acc_figure_inputs(fig):
    """The one table or dataset a figure reads."""
    if fig == "solvers":
        return {"solvers": f"{ACC_RESULTS}/solvers.csv"}
    if fig == "pareto":
        return {"table": f"{ACC_RESULTS}/table.csv"}
    return {"collected": f"{ACC_RESULTS}/accuracy.nc"}


# ---- validate, then derive (all before any job; CONFIG is read-only) ----
ACC = CONFIG["accuracy"]
acc_check(ACC)
ACC_RESULTS = f"results/{ACC['study']}"
ACC_REF = ACC["reference_variant"]
ACC_RUNS = {(case, variant): acc_run_parameters(ACC, case, variant)
            for variant, v in ACC["variants"].items() for case in v["runs"]}
ACC_SOLVER_PARAMS = acc_solver_parameters(ACC)
