"""The GPU check: verify and time the CUDA backend on a GPU machine in one command, in minutes.

    python bench/gpu_check.py OUT_DIR --config CONFIG.yaml --summary SUMMARY.nc [--sim] [--budget SECONDS]
    bash bench/gpu_check.sh OUT_DIR          # the same on the quick study, with the environment report and wheels

Sections, each time-boxed (a share of ``--budget``), each saved to
``OUT_DIR/gpu_check.json`` and ``gpu_check.md`` as soon as it has a result
(gpu_check_report.py, beside this file), so that a check stopped at any
point still leaves everything it measured:

1. **device**: name, driver, CUDA runtime, numba and numba-cuda versions,
   memory. Without a usable GPU the check stops here with
   :func:`simcore.backends.cuda.available`'s reason (exit status 2).
2. **agreement**: CUDA against the CPU backend in float64, both fed the same
   state, at the paper's physics (mutual dipoles, 3 cold sweeps, dt = 5e-8 s,
   500 1/s): a random state with pinned wall layers and a chained state
   (:mod:`simcore.testing`), N = 1380 and 10480, CUDA in float64 and
   float32, measured by :func:`simcore.testing.compare`. Per case the
   measured error, its tolerance (:data:`simcore.testing.TOL`) and ok. Exit
   status 1 when any case fails.
3. **physics**: the study's point N = 10480, 500 1/s with ``--config``'s
   ``fixed`` settings and t_end on CUDA (float32, the CUDA default, and
   float64); the steady c/c0, L/L0 and stress (mean over the last
   ``steady_fraction`` of the run) beside the CPU result in ``--summary``
   (the study's summary.nc).
4. **timings**: seconds per step (:func:`simcore.bench.time_steps`: the
   median of repeats after warm-up, synchronised) of the paper's physics in
   float32 and float64 at N = 1380, 10480, 103100, 10^6 and the largest N
   that fits in 60 % of the free device memory (from
   :func:`simcore.backends.cuda.backend.bytes_per_particle`), beside the paper's
   Table 1 (GTX 480).

``--sim`` runs the same steps under numba's CUDA simulator at tiny sizes
(:data:`SIZES`), as a rehearsal on a machine without a GPU.
"""

from __future__ import annotations

import argparse
import gc
import os
import shutil
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field

import numpy as np

MEMORY_FRACTION = 0.6  # of the free device memory for the largest timed N
HERE = os.path.dirname(os.path.abspath(__file__))


@dataclass
class Sizes:
    agree_n: tuple
    time_n: tuple
    scheme_n: tuple = ()  # the sizes of the Rosenbrock-W agreement cases and the schemes' timings
    scheme_precisions: tuple = ("float64", "float32")  # of the Rosenbrock-W agreement cases
    physics_n: int = 10480
    physics_rate: float = 500.0
    physics_steps: int = 0  # 0: the config's full t_end
    physics_precisions: tuple = ("float32", "float64")
    largest: int = 0  # 0: from the free device memory
    largest_min: int = 10**7
    random_max: int = 10**6  # larger timed states: the jittered lattice
    extra: dict = field(default_factory=dict)  # config overrides (the simulator's cheap cutoff)
    budget: float = 430.0
    skip_by_estimate: bool = True  # skip a size that the last one says cannot finish in time
    # of the budget for the agreement (which includes compiling the CPU and the CUDA kernels: about
    # 110 s with a cold numba cache on a loaded 2-core machine) and the physics; the timings get the rest
    shares: tuple = (0.45, 0.12)

    def schedule(self, n):
        """(steps per repeat, repeats, warm-up steps) at size n."""
        if self.extra:  # simulator
            return 1, 1, 0
        if n <= 20000:
            return 50, 5, 3
        if n <= 200000:
            return 20, 5, 3
        if n <= 2 * 10**6:
            return 5, 5, 2
        return 2, 3, 1


SIZES = {
    "gpu": Sizes(agree_n=(1380, 10480), time_n=(1380, 10480, 103100, 10**6), scheme_n=(1380, 10480)),
    # the simulator runs ~4e4 pair terms per second: R_c = 4a (about 23 neighbours) and a few hundred particles;
    # the quick study's multirate split moves inside that cutoff, to 3a
    # the Rosenbrock-W case in float64 only: its tight stage solves take about 45 s per precision there
    # (its float32 step is compared in tests/simcore/cuda_sim_cases.py)
    "simulator": Sizes(agree_n=(100, 160), time_n=(100,), scheme_n=(100,), scheme_precisions=("float64",),
                       physics_n=100, physics_steps=2,
                       physics_precisions=("float32",), largest=160, largest_min=0,
                       extra={"cutoff": 4.0, "r_split": 3.0}, budget=390.0, shares=(0.60, 0.12), skip_by_estimate=False),
}


# The step schemes the agreement compares: the paper's Heun step, and the Rosenbrock-W step with
# implicit contacts under the paper's convention at 8x the quick study's aligned dt, its stages
# solved tightly so that CPU and GPU solve the same system to rounding.
SCHEMES = {
    "heun": {},
    "rosenbrock": {"time_scheme": "rosenbrock", "force_convention": "paper", "dt": 8 * 4e-7 / 13,
                   "implicit_tolerance": 1e-12, "implicit_iterations": 500},
}
# The timed comparison of the schemes: the quick study's settings under the paper's convention,
# Heun at its dt (4e-7 s / 13) against the Rosenbrock-W step at ROSENBROCK_MULTIPLE times it.
QUICK_PAPER = {"force_convention": "paper", "dt": 4e-7 / 13, "moment_init": "warm", "dipole_iterations": 1,
               "far_every": 8, "r_split": 4.0}
ROSENBROCK_MULTIPLE = 8


# ---- timings and device memory ----------------------------------------------------

def _timed(p, pos, sizes):
    """Seconds per step of the CUDA backend from ``pos`` [a]: a timing row (without N and precision)."""
    from simcore.bench import time_steps

    steps, repeats, warmup = sizes.schedule(p.N)
    initial = (np.asarray(pos) * p.a, np.zeros(p.N, np.int8))
    med, per_step, be = time_steps(p, steps, repeats, warmup, initial=initial)
    passes = 2 * ((p.dipole_iterations if p.dipole_model == "mutual" else 0) + 1)
    pairs = be.pair_count_within_cutoff()
    row = {"seconds_per_step": med, "min": min(per_step), "max": max(per_step), "steps": steps,
           "repeats": repeats, "warmup": warmup, "pairs_in_cutoff": pairs,
           "pairs_per_second": pairs * passes / med, "device_MB": be.device_bytes() / 1e6,
           "bytes_per_particle": be.device_bytes() / p.N, "neighbour_capacity": int(be.nl.cap),
           "neighbour_rebuilds": int(be.neighbour_list_rebuilds())}
    del be
    _free_device()
    return row


def _bytes_per_particle(p, precision):
    """Device bytes per particle of a CUDA run of ``p`` (row capacity as the backend starts it)."""
    from simcore.backends.cuda.backend import bytes_per_particle
    from simcore.backends.cuda.cells import DeviceNeighbourList

    cap = DeviceNeighbourList.default_capacity(p.N, p.cutoff, p.h / p.a, p.skin)
    return bytes_per_particle(precision, cap)


# ---- helpers ----------------------------------------------------------------------

def _free_device():
    from numba import cuda

    gc.collect()
    try:
        cuda.current_context().deallocations.clear()
    except AttributeError:  # the simulator has no deferred deallocations
        pass


def warm_cpu():
    """Compile the CPU kernels of the agreement into numba's disk cache (run in a child process,
    while the parent compiles the CUDA kernels)."""
    from simcore.bench import bench_config
    from simcore.model.params import make_params
    from simcore.testing import evaluate_and_step, random_pinned

    p = make_params(bench_config(300))
    evaluate_and_step("cpu", p, "float64", *random_pinned(p))


def _start_cpu_warmup(log_dir):
    """The child process of :func:`warm_cpu` (its output in ``log_dir``/cpu_warmup.log), or None."""
    try:
        log = open(os.path.join(log_dir, "cpu_warmup.log"), "w")
        code = f"import sys; sys.path.insert(0, {HERE!r}); from gpu_check import warm_cpu; warm_cpu()"
        return subprocess.Popen([sys.executable, "-c", code], stdout=log, stderr=subprocess.STDOUT)
    except OSError as e:
        print(f"gpu-check: no CPU warm-up child ({e})", file=sys.stderr)
        return None


def _warm_cuda(rep, sizes):
    """Compile the CUDA kernels (both precisions) on a lattice state of the first agreement N; seconds."""
    from simcore.bench import bench_config
    from simcore.model.params import make_params
    from simcore.testing import evaluate_and_step, lattice

    p = make_params(bench_config(sizes.agree_n[0], "cuda", **sizes.extra))
    pos, pinned = lattice(p)
    for precision in ("float32", "float64"):
        t0 = time.monotonic()
        evaluate_and_step("cuda", p, precision, pos, pinned)
        rep.data["device"][f"compile_and_first_step_{precision}_s"] = time.monotonic() - t0
        rep.save()
        print(f"gpu-check: CUDA kernels ({precision}) compiled and run in {time.monotonic() - t0:.1f} s",
              file=sys.stderr, flush=True)


class _TimeBox(BaseException):
    """A section's time box ran out (not an Exception: the per-case handlers must not swallow it)."""


def _on_alarm(signum, frame):
    raise _TimeBox()


def _section(rep, name, seconds, fn):
    """Run ``fn(deadline)`` with a time box of ``seconds``; record its status; never raises."""
    t0 = time.monotonic()
    rep.data["sections"][name] = {"status": "running", "budget_s": round(seconds, 1)}
    rep.save()
    print(f"gpu-check: {name} (time box {seconds:.0f} s)", file=sys.stderr, flush=True)
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, max(1.0, seconds + 5.0))  # the cooperative stop comes first
    status, error = "done", ""
    try:
        status = fn(t0 + seconds) or "done"
    except _TimeBox:
        status, error = "stopped", f"time box of {seconds:.0f} s reached"
    except Exception as e:  # noqa: BLE001 - one section's failure must not lose the others
        status, error = "error", f"{type(e).__name__}: " + " ".join(str(e).split())[:300]
        traceback.print_exc()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    if status == "stopped" and not error:
        error = f"time box of {seconds:.0f} s reached: the rest skipped"
    rep.data["sections"][name] = {"status": status, "seconds": time.monotonic() - t0, "error": error,
                                  "budget_s": round(seconds, 1)}
    rep.save()
    print(f"gpu-check: {name}: {status} in {time.monotonic() - t0:.1f} s {error}", file=sys.stderr, flush=True)


def _late(deadline, needed=0.0):
    return time.monotonic() + needed > deadline


# ---- sections -------------------------------------------------------------------------

def device_info(simulated):
    """What the check runs on: (usable, dict)."""
    import numba
    import numba_cuda
    from numba import cuda

    from simcore.backends.cuda import available, device_name

    ok, reason = available()
    info = {"name": device_name(), "usable": ok, "reason": reason, "simulator": simulated,
            "python": sys.version.split()[0], "numpy": np.__version__, "numba": numba.__version__,
            "numba_cuda": getattr(numba_cuda, "__version__", "unknown")}
    probes = {
        "cuda_runtime": lambda: ".".join(map(str, cuda.runtime.get_version())),
        "cuda_driver_api": lambda: ".".join(map(str, __import__("numba.cuda.cudadrv.driver", fromlist=["driver"])
                                                .driver.get_version())),
        "compute_capability": lambda: ".".join(map(str, cuda.get_current_device().compute_capability)),
        "memory_free_GB": lambda: cuda.current_context().get_memory_info()[0] / 1e9,
        "memory_total_GB": lambda: cuda.current_context().get_memory_info()[1] / 1e9,
    }
    if ok:
        for key, probe in probes.items():
            try:
                info[key] = probe()
            except Exception as e:  # noqa: BLE001
                info[key] = f"unknown ({type(e).__name__})"
    smi = shutil.which("nvidia-smi")
    if smi and not simulated:
        try:
            info["nvidia_smi"] = subprocess.run(
                [smi, "--query-gpu=name,driver_version,memory.total,memory.used,clocks.sm,clocks.max.sm",
                 "--format=csv,noheader"], capture_output=True, text=True, timeout=20).stdout.strip()
        except Exception as e:  # noqa: BLE001
            info["nvidia_smi"] = f"failed ({type(e).__name__})"
    info["cpu_threads"] = numba.get_num_threads()
    return ok, info


def agreement(rep, sizes, deadline, cpu_warmup=None):
    from simcore.bench import bench_config
    from simcore.model.params import make_params
    from simcore.testing import chained, compare, evaluate_and_step, failures, random_pinned

    _warm_cuda(rep, sizes)
    if cpu_warmup is not None:
        try:
            rc = cpu_warmup.wait(timeout=max(1.0, deadline - time.monotonic()))
            print(f"gpu-check: CPU kernels compiled (child exit status {rc})", file=sys.stderr, flush=True)
        except subprocess.TimeoutExpired:
            pass
    cases = [(n, s) for n in sizes.agree_n for s in SCHEMES.items() if s[0] == "heun" or n in sizes.scheme_n]
    for n, (scheme, extra) in cases:
        p = make_params(bench_config(n, "cuda", **sizes.extra, **extra))
        h = p.h / p.a
        states = (("random", random_pinned), ("chained", chained)) if scheme == "heun" else (("chained", chained),)
        for state, make in states:
            if _late(deadline):
                return "stopped"
            pos, pinned = make(p, seed=0)
            ref = evaluate_and_step("cpu", p, "float64", pos, pinned)
            for precision in ("float64", "float32") if scheme == "heun" else sizes.scheme_precisions:
                if _late(deadline):
                    return "stopped"
                t0 = time.monotonic()
                label = f"N={n} {state} {precision}" + ("" if scheme == "heun" else f" {scheme}")
                try:
                    got = evaluate_and_step("cuda", p, precision, pos, pinned)
                    cases = compare(ref, got, pos, pinned, h, precision)
                except Exception as e:  # noqa: BLE001 - recorded as a failed case
                    traceback.print_exc()
                    cases = [("run", None, None, f"{type(e).__name__}: {' '.join(str(e).split())[:200]}")]
                for q, err, tol, note in cases:
                    ok = not failures([(q, err, tol, note)])
                    rep.data["agreement"].append({"name": f"{label} {q}", "error": err, "tolerance": tol,
                                                  "ok": ok, "note": note})
                rep.save()
                worst = [c for c in rep.data["agreement"][-len(cases):] if not c["ok"]]
                print(f"gpu-check: {label}: {len(cases) - len(worst)}/{len(cases)} ok "
                      f"({time.monotonic() - t0:.1f} s)" + "".join(f"; FAIL {c['name']} {c['error']}" for c in worst),
                      file=sys.stderr, flush=True)
    return "done"


def read_cpu_summary(path, n, rate, metrics, reader=None):
    """{metric: (steady, std)}, seconds per step and the reader's name, at point (n, rate) of a summary.nc.

    ``reader``: "xarray" (through netCDF4: installed, or from the carried
    wheels), "h5py" (the netCDF4 file read as the HDF5 file it is; the GPU
    image has h5py, not netCDF4) or None: xarray when netCDF4 imports.
    """
    if reader is None:
        try:
            import netCDF4  # noqa: F401
            reader = "xarray"
        except ImportError:
            reader = "h5py"
    if reader == "h5py":
        import h5py

        with h5py.File(path, "r") as f:
            i = np.flatnonzero(f["N"][:] == n)
            j = np.flatnonzero(np.isclose(f["shear_rate"][:], rate))
            if i.size != 1 or j.size != 1:
                raise ValueError(f"{path}: no point N = {n}, shear_rate = {rate}")
            index = [int(i[0]), int(j[0])]
            if "force_convention" in f:  # a grid of both conventions: the si point (the GPU runs si)
                names = [v.decode() if isinstance(v, bytes) else str(v) for v in f["force_convention"][:]]
                index.append(names.index("si"))
            if "seed" in f:
                index.append(0)
            index = tuple(index)
            vals = {m: (float(f[f"{m}_steady"][index]), float(f[f"{m}_steady_std"][index])) for m in metrics}
            return vals, float(f["seconds_per_step"][index]), f"h5py {h5py.__version__}"
    import netCDF4
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        pt = ds.sel(N=n, shear_rate=rate)
        if "force_convention" in pt.dims:  # a grid of both conventions: the si point (the GPU runs si)
            pt = pt.sel(force_convention="si")
        if "seed" in pt.dims:
            pt = pt.isel(seed=0)
        vals = {m: (float(pt[f"{m}_steady"]), float(pt[f"{m}_steady_std"])) for m in metrics}
        return vals, float(pt["seconds_per_step"]), f"xarray {xr.__version__} + netCDF4 {netCDF4.__version__}"


def steady(t, x, fraction):
    """(mean, std) of x over the last ``fraction`` of the sample times t (as the pipeline's summary)."""
    t_start = t[-1] - fraction * (t[-1] - t[0])
    w = x[t >= t_start - 0.5e-12]
    return float(np.mean(w)), float(np.std(w))


def physics(rep, sizes, deadline, config_path, summary_path):
    import yaml

    import simcore

    with open(config_path) as fh:
        cfg = yaml.safe_load(fh)
    fixed, fraction = dict(cfg["fixed"]), float(cfg["steady_fraction"])
    # the quick study's settings as they are, the multirate far field included (both backends have it)
    fixed.pop("backend", None)
    n, rate = sizes.physics_n, sizes.physics_rate
    cpu_n = 10480 if sizes.extra else n
    sweeps = [g["sweep"] for g in (cfg.get("grids") or {}).values()] or [cfg["sweep"]]
    if not any(cpu_n in sw.get("N", []) and rate in [float(r) for r in sw.get("shear_rate", [])] for sw in sweeps):
        raise ValueError(f"{config_path}: no sweep has the point N = {cpu_n}, shear_rate = {rate}")
    metrics = ("c_over_c0", "L_over_L0", "stress")
    cpu, cpu_sps, reader = read_cpu_summary(summary_path, cpu_n, rate, metrics)
    ph = rep.data["physics"]
    ph.update(point=f"N = {n}, shear_rate = {rate:g} 1/s" + (f" (simulator; CPU point N = {cpu_n})" if sizes.extra
                                                              else ""),
              cpu_file=summary_path, reader=reader, steady_fraction=fraction, dt=fixed["dt"],
              cpu_seconds_per_step=cpu_sps, rows=[], seconds_per_step={}, config=config_path)
    rep.save()
    for precision in sizes.physics_precisions:
        run = {**fixed, **sizes.extra, "N": n, "shear_rate": rate, "backend": "cuda", "precision": precision}
        if sizes.physics_steps:
            run.update(t_end=sizes.physics_steps * float(fixed["dt"]), metrics_every=1)
        p = simcore.make_params(run)
        ph["steps"] = p.n_steps
        if _late(deadline):
            return "stopped"
        t0 = time.monotonic()
        ds = simcore.run(p, progress=True)
        label = f"cuda {precision}"
        ph["seconds_per_step"][label] = float(ds.attrs["seconds_per_step"])
        t = ds["time"].values
        for m in metrics:
            s, sd = steady(t, ds[m].values.astype(np.float64), fraction)
            c, csd = cpu[m]
            ph["rows"].append({"metric": m, "run": label, "steady": s, "std": sd, "cpu_steady": c, "cpu_std": csd,
                               "diff_over_cpu_std": (s - c) / csd if csd > 0 else None})
        rep.save()
        print(f"gpu-check: physics {label}: {p.n_steps} steps in {time.monotonic() - t0:.1f} s", file=sys.stderr,
              flush=True)
    return "done"


def largest_n(free_bytes, bytes_per_particle, fraction=MEMORY_FRACTION):
    """The largest N, in whole millions, whose ``bytes_per_particle`` fit in ``fraction`` of ``free_bytes``."""
    return int(fraction * free_bytes / bytes_per_particle) // 10**6 * 10**6


def _largest_n(sizes):
    """The largest timed N and how it was found: fixed (simulator) or from the free device memory."""
    from numba import cuda

    from simcore.bench import bench_config
    from simcore.model.params import make_params

    if sizes.largest:
        return sizes.largest, "fixed size (simulator)"
    _free_device()
    free = cuda.current_context().get_memory_info()[0]
    bpp = _bytes_per_particle(make_params(bench_config(10**6, "cuda")), "float64")
    return largest_n(free, bpp), f"{MEMORY_FRACTION:.0%} of {free / 1e9:.1f} GB free at {bpp} bytes per particle (float64)"


def timings(rep, sizes, deadline):
    from simcore.bench import bench_config
    from simcore.benchcli import PAPER_GTX480
    from simcore.model.initial import random_state
    from simcore.model.params import make_params
    from simcore.testing import lattice
    from simcore.model.units import make_consts

    sizes_n = list(sizes.time_n) + ["largest"]
    last = None  # (N, seconds per step) of the last row, to size what is left
    while sizes_n:
        n, note = sizes_n.pop(0), ""
        if n == "fallback":
            n, note = sizes.largest_min, "the largest N failed: 10^7 instead"
        if n == "largest":
            n, note = _largest_n(sizes)
            rep.data["largest_N"] = {"N": n, "how": note}
            if n < sizes.largest_min:
                note += f"; below {sizes.largest_min:.0e}"
        p = make_params(bench_config(n, "cuda", "float32", **sizes.extra))
        steps, repeats, warmup = sizes.schedule(n)
        if last and sizes.skip_by_estimate:
            need = last[1] * n / last[0] * (steps * repeats + warmup + 4) * 2
            if _late(deadline, need):
                rep.data["timings"].append({"N": n, "precision": "both", "state": "",
                                            "error": f"skipped: about {need:.0f} s needed, time box ends sooner"})
                rep.save()
                continue
        if _late(deadline):
            return "stopped"
        t0 = time.monotonic()
        state = "random" if n <= sizes.random_max else "lattice"
        pos = random_state(p, make_consts(p, np.float64)) if state == "random" else lattice(p)[0]
        t_state = time.monotonic() - t0
        for precision in ("float32", "float64"):
            if _late(deadline):
                return "stopped"
            p = make_params(bench_config(n, "cuda", precision, **sizes.extra))
            row = {"N": n, "precision": precision, "state": state, "h_mm": p.h * 1e3, "note": note,
                   "state_seconds": t_state}
            try:
                row.update(_timed(p, pos, sizes))
            except Exception as e:  # noqa: BLE001 - e.g. out of memory at the largest N
                traceback.print_exc()
                row["error"] = f"{type(e).__name__}: {' '.join(str(e).split())[:200]}"
                _free_device()
                if n > sizes.largest_min > 0 and n not in sizes.time_n and "fallback" not in sizes_n:
                    sizes_n.append("fallback")
            paper = PAPER_GTX480.get(n)
            row["paper_gtx480_s"] = paper
            if paper and row.get("seconds_per_step"):
                row["speedup_vs_gtx480"] = paper / row["seconds_per_step"]
            rep.data["timings"].append(row)
            rep.save()
            if row.get("seconds_per_step"):
                last = (n, row["seconds_per_step"])
                print(f"gpu-check: N={n} {precision}: {row['seconds_per_step'] * 1e3:.3f} ms/step "
                      f"({time.monotonic() - t0:.1f} s)", file=sys.stderr, flush=True)
        del pos
    return scheme_timings(rep, sizes, deadline)


def scheme_timings(rep, sizes, deadline):
    """Seconds per step and per simulated microsecond of the quick study's settings under the paper's
    convention: Heun at its dt against the Rosenbrock-W step at ROSENBROCK_MULTIPLE times it (float32,
    from the random initial state), at the agreement's sizes."""
    from simcore.bench import bench_config
    from simcore.model.initial import random_state
    from simcore.model.params import make_params
    from simcore.model.units import make_consts

    rep.data.setdefault("scheme_timings", [])
    for n in sizes.scheme_n:
        for scheme, extra in (("heun", {}), ("rosenbrock", {"time_scheme": "rosenbrock",
                                                            "dt": ROSENBROCK_MULTIPLE * QUICK_PAPER["dt"]})):
            if _late(deadline):
                return "stopped"
            p = make_params(bench_config(n, "cuda", "float32", **{**QUICK_PAPER, **sizes.extra, **extra}))
            pos = random_state(p, make_consts(p, np.float64))
            row = {"N": n, "scheme": scheme, "dt": p.dt, "precision": "float32"}
            try:
                row.update(_timed(p, pos, sizes))
                row["seconds_per_simulated_us"] = row["seconds_per_step"] / (p.dt * 1e6)
            except Exception as e:  # noqa: BLE001 - recorded
                traceback.print_exc()
                row["error"] = f"{type(e).__name__}: {' '.join(str(e).split())[:200]}"
            rep.data["scheme_timings"].append(row)
            rep.save()
    return "done"


# ---- the command --------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python bench/gpu_check.py", description=__doc__.split("\n")[0])
    ap.add_argument("out_dir", metavar="OUT_DIR")
    ap.add_argument("--config", required=True, metavar="CONFIG.yaml",
                    help="the study config whose fixed settings the physics section runs")
    ap.add_argument("--summary", required=True, metavar="SUMMARY.nc",
                    help="the study's aggregated CPU result, read beside the physics section's runs")
    ap.add_argument("--sim", action="store_true", help="rehearse under numba's CUDA simulator at tiny sizes")
    ap.add_argument("--budget", type=float, default=None, help="seconds for all sections (default 430; 240 with --sim)")
    args = ap.parse_args(argv)
    return run_check(args.out_dir, args.sim, args.budget, args.config, args.summary)


def run_check(out_dir, sim, budget, config, summary) -> int:
    """The check; its exit status (0 all cases in tolerance, 1 a case failed or none ran, 2 no usable GPU)."""
    if sim:
        if "numba" in sys.modules and os.environ.get("NUMBA_ENABLE_CUDASIM") != "1":
            print("gpu-check: --sim needs NUMBA_ENABLE_CUDASIM=1 before numba is imported", file=sys.stderr)
            return 2
        os.environ["NUMBA_ENABLE_CUDASIM"] = "1"
    from gpu_check_report import Report

    for path in (config, summary):
        if not os.path.exists(path):
            print(f"gpu-check: no such file: {path}", file=sys.stderr)
            return 2
    os.makedirs(out_dir, exist_ok=True)
    try:
        from numba.cuda.core import config as cuda_config

        simulated = bool(cuda_config.ENABLE_CUDASIM)
    except Exception as e:  # noqa: BLE001 - numba-cuda missing or too old: reported as the device
        rep = Report(out_dir, "gpu")
        reason = f"numba-cuda unusable ({type(e).__name__}: {e})"
        rep.data["device"] = {"usable": False, "reason": reason}
        rep.data["sections"]["device"] = {"status": "no usable GPU", "error": reason}
        rep.save()
        print(f"gpu-check: no usable GPU: {reason}", file=sys.stderr)
        return 2
    sizes = SIZES["simulator" if simulated else "gpu"]
    budget = float(budget or sizes.budget)
    rep = Report(out_dir, "simulator" if simulated else "gpu")
    t_end = time.monotonic() + budget
    warm = _start_cpu_warmup(out_dir)

    usable, info = device_info(simulated)
    rep.data["device"] = info
    rep.data["sections"]["device"] = {"status": "done" if usable else "no usable GPU", "error": info["reason"]}
    rep.save()
    print("gpu-check: device: " + ", ".join(f"{k} {v}" for k, v in info.items()), file=sys.stderr, flush=True)
    if not usable:
        print(f"gpu-check: no usable GPU: {info['reason']}", file=sys.stderr)
        if warm is not None:
            warm.kill()
            warm.wait()
        return 2

    share_agree, share_physics = sizes.shares
    _section(rep, "agreement", share_agree * budget, lambda d: agreement(rep, sizes, d, warm))
    if warm is not None and warm.poll() is None:
        warm.kill()
        warm.wait()
    _section(rep, "physics", max(1.0, min(share_physics * budget, t_end - time.monotonic())),
             lambda d: physics(rep, sizes, d, config, summary))
    _section(rep, "timings", max(1.0, t_end - time.monotonic()), lambda d: timings(rep, sizes, d))

    failed = [c["name"] for c in rep.data["agreement"] if not c["ok"]]
    complete = rep.data["sections"]["agreement"]["status"] == "done"
    print(f"gpu-check: wrote {os.path.join(out_dir, 'gpu_check.json')} and gpu_check.md", file=sys.stderr)
    if failed:
        print(f"gpu-check: {len(failed)} agreement case(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    if not complete or not rep.data["agreement"]:
        print("gpu-check: the agreement section did not finish: no verdict", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
