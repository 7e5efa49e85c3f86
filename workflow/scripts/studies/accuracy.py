"""The accuracy study: the runs collected (accuracy.nc), the timings (timing.csv)
and the dipole solvers on fixed states (solvers.csv, solvers.md).

See docs/accuracy.md. Its runs are made by the simulate rule (its spec:
:mod:`.accuracy_spec`); the table and the figures: :mod:`.accuracy_table`,
:mod:`.accuracy_figures`.
"""

import statistics

import numpy as np
import xarray as xr

import simcore
from simcore import write_atomic
from simcore.measure.analysis import distances, spectral_radius
from simcore.bench import StepTimer, machine_name, time_evaluations

from .common import failure_error, read_csv, write_csv, write_text
from .accuracy_spec import time_scale
from .spec import point_name


# ---- all runs -> accuracy.nc -------------------------------------------------------

SERIES = ("c_over_c0", "L_over_L0", "stress", "n_spanning")
UNITS = {"c_over_c0": "1", "L_over_L0": "1", "stress": "Pa", "n_spanning": "1"}


def grid_index(times, every):
    """Indices of ``times`` [s] on the grid k * every."""
    return np.rint(np.asarray(times) / every).astype(np.int64)


# the run's physics (the registry's physics group) and the range of its contact exponential
PHYSICAL = simcore.parameter_group("physics") + ("repulsion_cutoff",)
# keys that run files written before them lack: such a run had the default
SINCE = {"force_convention"}


def physical_params(ds, **changes):
    """simcore Params of run ``ds``'s physics (its attributes), with ``changes``."""
    prm = {k: np.asarray(ds.attrs[k]).item() for k in PHYSICAL  # netCDF gives numpy scalars
           if k in ds.attrs or k not in SINCE}
    prm.update(changes)
    return simcore.make_params(prm)


def converged_moment_error(ds, converged):
    """rms |m - m*| / rms |m*| at the last frame of run ``ds``."""
    p = physical_params(ds, **converged, dipole_model="mutual", backend="cpu", precision="float64")
    pos = ds["position"].isel(frame=-1).values
    pinned = ds["pinned"].isel(frame=-1).values
    m_star = simcore.evaluate(p, pos, pinned).moments / p.m0
    m = ds["moment"].isel(frame=-1).values / p.m0
    return float(np.sqrt(((m - m_star) ** 2).sum(axis=1).mean() / (m_star**2).sum(axis=1).mean()))


def run_table(spec):
    """One row per run of the study's spec: case, variant, group, span and its complete parameters."""
    variants = spec.settings["variants"]
    return [{"case": c["case"], "variant": c["variant"], "group": variants[c["variant"]]["group"],
             "span": variants[c["variant"]]["runs"][c["case"]], "params": spec.points[p]}
            for p, c in spec.coords.items()]


def collect(spec, run_paths, out_path, log):
    """All runs of the study (``run_paths``: one per point of ``spec``) -> accuracy.nc, on
    dims (case, variant, time | frame_time).

    * Time series (``c_over_c0``, ``L_over_L0``, ``stress`` [Pa], ``n_spanning``)
      on the common grid ``time`` = multiples of ``sample_every`` [s]; NaN where
      a run has no sample (not run, failed, shorter span, or a coarser dt).
    * ``trajectory_error`` (case, variant, frame_time): mean over particles of
      |r_variant - r_reference| / a at the common snapshot times up to
      ``trajectory_time`` (minimum image in x and z); ``trajectory_error_cutref``
      the same against the cutoff reference. ``moment_difference``: mean
      |m_variant - m_reference| / m0 at the same snapshots.
    * ``moment_error_final`` (case, variant): rms |m - m*| / rms |m*| at the run's
      final frame, m* the moments converged (``converged`` solver settings, the
      run's own cutoff) at the same positions (:func:`simcore.evaluate`): the
      dipole solver's error along its own trajectory (warm starts included).
    * ``chaos_separation`` (case, frame_time): mean |r_chaos - r_paper| / a, the
      paper's settings from a perturbed initial state against the unperturbed
      run: how fast a small difference grows (chaos).
    * ``failed``, ``error``, ``run_seconds_per_step`` [s] (the run's own wall time
      per step, first-step compile included), ``dt`` [s], ``span`` [s].

    The study's settings: ``cases`` {case: {N, shear_rate, span}}, the
    reference, cutoff reference and chaos variants, ``sample_every``,
    ``trajectory_time``, ``steady_fraction`` and the converged solver settings.
    """
    cfg = spec.settings
    runs = run_table(spec)
    cases_cfg, reference, cutoff_reference, chaos_variant = (cfg["cases"], cfg["reference_variant"],
                                                             cfg["cutoff_reference"], cfg["chaos_variant"])
    sample_every, trajectory_time, steady_fraction = cfg["sample_every"], cfg["trajectory_time"], cfg["steady_fraction"]
    converged = cfg["solvers"]["converged"]
    cases = list(cases_cfg)
    variants = list(dict.fromkeys(r["variant"] for r in runs))
    every = sample_every
    t_traj = trajectory_time
    ref_name = reference
    cutref = cutoff_reference
    n_time = int(round(max(r["params"]["t_end"] for r in runs) / every)) + 1
    n_frame = int(round(t_traj / every)) + 1
    shape2 = (len(cases), len(variants))
    series = {m: np.full(shape2 + (n_time,), np.nan) for m in SERIES}
    traj = np.full(shape2 + (n_frame,), np.nan)
    traj_cut = np.full(shape2 + (n_frame,), np.nan)
    mdiff = np.full(shape2 + (n_frame,), np.nan)
    scalars = {k: np.full(shape2, np.nan) for k in ("moment_error_final", "run_seconds_per_step", "dt", "span", "failed")}
    errors = np.full(shape2, "", dtype=object)
    chaos = chaos_variant
    separation = np.full((len(cases), n_frame), np.nan)
    paths = dict(zip([(r["case"], r["variant"]) for r in runs], run_paths))

    def early_frames(ds, scale):
        idx = grid_index(ds["frame_time"].values * scale, every)
        ok = idx < n_frame
        return idx[ok], ds["position"].values[ok], ds["moment"].values[ok]

    for ci, case in enumerate(cases):
        scale = time_scale(cases_cfg[case])  # this case's times x scale are the study's grid
        ref = xr.open_dataset(paths[(case, ref_name)]).load()
        ref_idx, ref_pos, ref_mom = early_frames(ref, scale)
        cut = xr.open_dataset(paths[(case, cutref)]).load() if (case, cutref) in paths else None
        if cut is not None and cut.attrs["failed"]:
            cut = None
        cut_frames = early_frames(cut, scale) if cut is not None else None
        h, a, m0 = ref.attrs["h"], ref.attrs["a"], physical_params(ref).m0
        frames = {}
        for r in (r for r in runs if r["case"] == case):
            vi = variants.index(r["variant"])
            ds = ref if r["variant"] == ref_name else xr.open_dataset(paths[(case, r["variant"])]).load()
            scalars["dt"][ci, vi] = r["params"]["dt"]
            scalars["span"][ci, vi] = r["params"]["t_end"] * scale
            scalars["failed"][ci, vi] = ds.attrs["failed"]
            if ds.attrs["failed"]:
                errors[ci, vi] = str(failure_error(ds.attrs))
                log.info("%s/%s failed: %s", case, r["variant"], ds.attrs["error"])
                continue
            scalars["run_seconds_per_step"][ci, vi] = ds.attrs["seconds_per_step"]
            k = grid_index(ds["time"].values * scale, every)
            for m in SERIES:
                series[m][ci, vi, k] = ds[m].values
            idx, pos, mom = early_frames(ds, scale)
            frames[r["variant"]] = (idx, pos)
            for against, out in (((ref_idx, ref_pos, ref_mom), traj), (cut_frames, traj_cut)):
                if against is None:
                    continue
                common = {int(j): n for n, j in enumerate(against[0])}
                for n, j in enumerate(idx):
                    if int(j) in common:
                        out[ci, vi, j] = distances(pos[n], against[1][common[int(j)]], h).mean() / a
                        if out is traj:
                            mdiff[ci, vi, j] = np.linalg.norm(mom[n] - against[2][common[int(j)]], axis=1).mean() / m0
            scalars["moment_error_final"][ci, vi] = converged_moment_error(ds, dict(converged))
            log.info("%s/%s: trajectory error at %g s = %.3g a, final moment error %.3g",
                     case, r["variant"], t_traj, traj[ci, vi, n_frame - 1], scalars["moment_error_final"][ci, vi])
        if chaos in frames and "paper" in frames:
            (ic, pc), (ip, pp) = frames[chaos], frames["paper"]
            common = {int(j): n for n, j in enumerate(ip)}
            for n, j in enumerate(ic):
                if int(j) in common:
                    separation[ci, j] = distances(pc[n], pp[common[int(j)]], h).mean() / a

    coords = {
        "case": ("case", cases),
        "variant": ("variant", variants),
        "time": ("time", np.arange(n_time) * every, {"units": "s", "long_name": "simulated time"}),
        "frame_time": ("frame_time", np.arange(n_frame) * every, {"units": "s", "long_name": "snapshot time"}),
        "N": ("case", [cases_cfg[c]["N"] for c in cases], {"units": "1"}),
        "shear_rate": ("case", [float(cases_cfg[c]["shear_rate"]) for c in cases], {"units": "1/s"}),
        "group": ("variant", [next(r["group"] for r in runs if r["variant"] == v) for v in variants]),
    }
    data = {m: (("case", "variant", "time"), series[m], {"units": UNITS[m]}) for m in SERIES}
    data["trajectory_error"] = (("case", "variant", "frame_time"), traj,
                                {"units": "1", "long_name": f"mean |r - r_{ref_name}| / a"})
    data["trajectory_error_cutref"] = (("case", "variant", "frame_time"), traj_cut,
                                       {"units": "1", "long_name": f"mean |r - r_{cutref}| / a"})
    data["moment_difference"] = (("case", "variant", "frame_time"), mdiff,
                                 {"units": "1", "long_name": f"mean |m - m_{ref_name}| / m0"})
    data["chaos_separation"] = (("case", "frame_time"), separation,
                                {"units": "1", "long_name": f"mean |r_{chaos} - r_paper| / a"})
    units = {"moment_error_final": "1", "run_seconds_per_step": "s", "dt": "s", "span": "s", "failed": "1"}
    for k, v in scalars.items():
        data[k] = (("case", "variant"), v, {"units": units[k]})
    data["error"] = (("case", "variant"), errors.astype(str))
    out = xr.Dataset(data, coords=coords)
    out.attrs.update(reference=ref_name, cutoff_reference=cutref, chaos_variant=chaos, sample_every=every,
                     trajectory_time=t_traj, steady_fraction=steady_fraction)
    write_atomic(out, out_path)


# ---- timings -> timing.csv -----------------------------------------------------------

def timing_jobs(spec):
    """(case of the timed state, variant, parameters) for every variant at every timed N."""
    cfg = spec.settings
    jobs = []
    for case in cfg["timing"]["states"]:
        n = cfg["cases"][case]["N"]
        for variant, v in cfg["variants"].items():
            here = [c for c in v["runs"] if cfg["cases"][c]["N"] == n]
            if not here or v["group"] == "seed":
                continue  # seeds cost what the paper's settings cost
            prm = dict(spec.points[point_name({"case": here[0], "variant": variant})],
                       shear_rate=cfg["cases"][case]["shear_rate"])
            jobs.append({"case": case, "variant": variant, "params": prm})
    return jobs


def timing(spec, state_paths, out_path, log):
    """Seconds per step of every variant -> timing.csv (:class:`simcore.bench.StepTimer`).

    Each variant is timed at each N it runs at, on one thread, starting from a
    chained state: the final frame of the paper's run of the case that
    ``steps_per_case`` names for that N (its value: the steps per block).
    After ``warmup`` untimed steps, ``repeats`` blocks are timed; the blocks of
    all variants are interleaved (variant 1 block 1, variant 2 block 1, ...),
    so that a change in the load of a shared machine falls on every variant
    alike. A variant that fails is timed no further. Columns:
    seconds_per_step (median) [s], min, max, products_per_evaluation (dipole
    sweeps or CG products per force evaluation, mean over the timed blocks),
    dt [s], seconds_per_paper_step = seconds_per_step * paper_dt / dt [s] (the
    wall time per paper_dt of simulated time: the cost of a variant at equal
    simulated time), machine.
    """
    import numba

    numba.set_num_threads(1)
    cfg = spec.settings
    steps_per_case, jobs = cfg["timing"]["states"], timing_jobs(spec)
    warmup, repeats, paper_dt = cfg["timing"]["warmup"], cfg["timing"]["repeats"], float(cfg["paper"]["dt"])
    rows = []
    for path, (case, steps) in zip(state_paths, steps_per_case.items()):
        with xr.open_dataset(path) as ds:
            initial = (ds["position"].isel(frame=-1).values, ds["pinned"].isel(frame=-1).values)
        timed = []  # [job, timer, seconds per step of each block, products per evaluation of each block]
        for j in (j for j in jobs if j["case"] == case):
            try:
                timed.append([j, StepTimer(dict(j["params"], backend="cpu"), initial, warmup), [], []])
            except simcore.SimulationError as e:  # an unstable variant is timed no further
                log.warning("%s/%s: not timed: %s", case, j["variant"], e)
        log.info("%s: timing %d variants, %d x %d steps", case, len(timed), repeats, steps)
        for _ in range(repeats):
            for t in timed:
                j, timer, per_step, products = t
                if timer is None:
                    continue
                try:
                    seconds, per_eval = timer.block(steps)
                except simcore.SimulationError as e:
                    log.warning("%s/%s: stopped: %s", case, j["variant"], e)
                    t[1] = None
                    per_step.clear()
                    continue
                per_step.append(seconds)
                products.append(per_eval)
        machine = machine_name("cpu")
        for j, timer, per_step, products in timed:
            if not per_step:
                continue
            p = simcore.make_params(j["params"])
            med = statistics.median(per_step)
            rows.append({
                "case": case, "N": p.N, "variant": j["variant"], "dt": p.dt,
                "seconds_per_step": med, "min": min(per_step), "max": max(per_step),
                "seconds_per_paper_step": med * paper_dt / p.dt,
                "products_per_evaluation": float(np.mean(products)),
                "repeats": repeats, "steps": steps, "machine": machine,
            })
            log.info("%s/%s: %.3g ms/step, %.3g products/evaluation", case, j["variant"], med * 1e3,
                     rows[-1]["products_per_evaluation"])
    write_csv(out_path, rows)


# ---- the dipole solvers on fixed states -> solvers.csv, solvers.md -------------------

def state_positions(path, frame, p):
    """(positions (N, 3) [m], pinned (N,)) of the state."""
    if frame == "initial":
        return simcore.random_state(p)
    with xr.open_dataset(path) as ds:
        return ds["position"].isel(frame=-1).values, ds["pinned"].isel(frame=-1).values


def evaluate(prm, pos_m, pinned, repeats):
    """(moments [A m^2], forces [N], products, seconds per evaluation) of one cold evaluation.

    The time: :func:`simcore.bench.time_evaluations` over ``repeats`` evaluations (0: not timed).
    """
    prm = dict(prm, backend="cpu")  # timed on the CPU, as every cost this study compares
    ev = simcore.evaluate(prm, pos_m, pinned)
    seconds = time_evaluations(prm, pos_m, pinned, repeats)[0] if repeats else float("nan")
    return ev.moments, ev.forces, ev.sweeps, seconds


def rms(a):
    return float(np.sqrt((np.asarray(a) ** 2).sum(axis=1).mean()))


def render_solvers(rows):
    lines = [
        "# Mutual-dipole solvers on fixed states",
        "",
        "One force evaluation from the cold start, against the moments converged by CG to 1e-12. "
        "Errors: rms over particles, relative to the rms converged value. "
        "Time: median of repeated evaluations on one thread (geometry, moments, forces).",
    ]
    for state in dict.fromkeys(r["state"] for r in rows):
        sub = [r for r in rows if r["state"] == state]
        lines += ["", f"## {state} (N = {sub[0]['N']}, rho(C_p T) = {sub[0]['spectral_radius']:.4f})", "",
                  "| setting | products / evaluation | ms / evaluation | moment error (rms) | moment error (max) "
                  "| force error (rms) | status |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | --- |"]
        for r in sub:
            lines.append(f"| {r['setting']} | {r['products_per_evaluation']} | {1e3 * r['seconds_per_evaluation']:.3g} "
                         f"| {r['moment_error_rms']:.3g} | {r['moment_error_max']:.3g} | {r['force_error_rms']:.3g} "
                         f"| {r['status']} |")
    return "\n".join(lines) + "\n"


def solvers(spec, state_paths, out_path, log):
    """The mutual-dipole solvers on fixed states -> solvers.csv (``out_path``); solvers.md
    is made from it (:func:`solvers_table`).

    States: the random initial state of a case (``initial``) or the final frame
    of the case's paper run (``final``, chains formed). For each solver setting
    (the paper's Jacobi sweeps, Jacobi to a tolerance, conjugate gradients, the
    fixed model) one force evaluation from the cold start C_p H0 y is compared
    with the converged moments m* and forces F* at the same positions:

    * moment_error_rms = rms |m - m*| / rms |m*|, moment_error_max = max_i |m_i - m*_i| / |m*_i|;
    * force_error_rms = rms |F - F*| / rms |F*| (pair forces, all particles);
    * products_per_evaluation: sweeps (Jacobi) or matrix-vector products (CG);
    * seconds_per_evaluation [s]: median over ``repeats`` evaluations, one thread
      (neighbour geometry, moments and forces: one of the two evaluations of a step).

    spectral_radius is rho(C_p T) of the state (power iteration), which sets the
    Jacobi convergence factor per sweep. ``state_paths``: the states' run files, in
    the order of the study's ``solvers.states``.
    """
    import numba

    numba.set_num_threads(1)
    cfg = spec.settings["solvers"]
    frames = {name: s["frame"] for name, s in cfg["states"].items()}
    settings_per_state, repeats = spec.settings["solver_parameters"], cfg["repeats"]
    rows = []
    for path, (state, settings) in zip(state_paths, settings_per_state.items()):
        conv = settings["converged"]
        p = simcore.make_params(conv)
        pos_m, pinned = state_positions(path, frames[state], p)
        rho, _ = spectral_radius(p, pos_m)
        m_star, f_star, n_star, _ = evaluate(conv, pos_m, pinned, 0)
        log.info("%s: rho = %.4f, converged in %d products", state, rho, n_star)
        for name, prm in settings.items():
            if name == "converged":
                continue
            row = {"state": state, "N": p.N, "setting": name, "dipole_model": prm["dipole_model"],
                   "dipole_solver": prm["dipole_solver"], "dipole_iterations": prm["dipole_iterations"],
                   "dipole_tolerance": prm["dipole_tolerance"], "spectral_radius": rho}
            try:
                m, f, n, sec = evaluate(prm, pos_m, pinned, repeats)
            except simcore.SimulationError as e:
                row.update(products_per_evaluation="", seconds_per_evaluation=np.nan, moment_error_rms=np.nan,
                           moment_error_max=np.nan, force_error_rms=np.nan, status=str(e))
            else:
                per = np.linalg.norm(m - m_star, axis=1) / np.linalg.norm(m_star, axis=1)
                row.update(products_per_evaluation=n, seconds_per_evaluation=sec,
                           moment_error_rms=rms(m - m_star) / rms(m_star), moment_error_max=float(per.max()),
                           force_error_rms=rms(f - f_star) / rms(f_star), status="ok")
            rows.append(row)
            log.info("%s/%s: %s products, moment error %.3g, force error %.3g", state, name,
                     row["products_per_evaluation"], row["moment_error_rms"], row["force_error_rms"])
    write_csv(out_path, rows)


SOLVER_NUMBERS = ("spectral_radius", "seconds_per_evaluation", "moment_error_rms", "moment_error_max",
                  "force_error_rms")


def solvers_table(csv_path, out_path, log):
    """solvers.csv -> solvers.md (a table per state)."""
    rows = read_csv(csv_path)
    for r in rows:
        for key in SOLVER_NUMBERS:
            r[key] = float(r[key])
    log.info("%d rows", len(rows))
    write_text(out_path, render_solvers(rows))
