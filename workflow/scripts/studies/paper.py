"""The paper's study's own outputs: Fig. 3's final state (the best run's last frame, its
chains labelled) and Table 1 (the benchmark CSVs merged, and as Markdown). The runs and
their datasets are every study's (:mod:`.runs`)."""

import numpy as np
import xarray as xr

from simcore import PINNED_FLAGS, contact_pairs, label_chains, write_atomic

from .common import read_csv, write_csv
from .runs import failure_message

# ---- Fig. 3's state ------------------------------------------------------------

def final_state(spec, paths, out_path, log):
    """The final frame of the first run of ``paths`` (those of ``spec.final_state_points()``,
    best first) that did not fail, with its chains labelled (networkx) -> ``out_path``.

    final_state.nc: position (particle, axis) [m] (float32, for rendering),
    pinned, chain_label (the particle's chain, numbered by decreasing size;
    -1 = in no chain), chain_size and chain_spanning (chain); attributes: the
    run's parameters, the frame time, and the chain statistics next to the
    core's own last sample, and ``skipped_failed_runs`` (the better runs that failed).
    """
    points = spec.final_state_points()
    coords_list = [spec.coords[p] for p in points]
    skipped = []
    for path, point, coords in zip(paths, points, coords_list):
        with xr.open_dataset(path, engine="netcdf4") as ds:
            failed = bool(ds.attrs.get("failed"))
            if failed:
                log.error("%s; Fig. 3 shows the next run instead", failure_message(path, ds.attrs))
                skipped.append(point)
        if not failed:
            break
    else:
        raise ValueError("no run to show in Fig. 3: every run failed")
    with xr.open_dataset(path, engine="netcdf4") as ds:
        if "position" not in ds or ds.sizes.get("frame", 0) == 0:
            raise ValueError(f"{path}: no snapshot frames; the run needs snapshots (config key `snapshots`)")
        frame = ds[["position", "pinned"]].isel(frame=-1).load()
        last = ds[["c_over_c0", "n_chains", "n_spanning", "L_over_L0"]].isel(time=-1).load()
        attrs = dict(ds.attrs)
    pos = frame["position"].values.astype(np.float64)
    pinned = frame["pinned"].values.astype(np.int8)
    n, h, a = len(pos), float(attrs["h"]), float(attrs["a"])
    r_contact = float(attrs["contact"]) * a
    pairs = contact_pairs(pos, h, r_contact)
    chain, size, spanning = label_chains(n, pairs, pinned)
    n_chains = len(size)
    L = float(size.mean()) if n_chains else 0.0
    stats = {
        "frame_time": float(frame["frame_time"]),
        "frame_step": int(frame["frame_step"]),
        "point": point,
        "n_contacts": int(len(pairs)),
        "c_over_c0": len(pairs) / float(attrs["c0"]),
        "n_chains": n_chains,
        "n_spanning": int(spanning.sum()),
        "L_over_L0": L / float(attrs["L0"]),
        "largest_chain": int(size.max()) if n_chains else 0,
    }
    if np.isclose(float(last["time"]), stats["frame_time"], rtol=0, atol=0.5e-12):
        for key in ("c_over_c0", "n_chains", "n_spanning", "L_over_L0"):
            core = float(last[key])
            stats[f"core_{key}"] = core
            if not np.isclose(core, stats[key], rtol=1e-9, atol=1e-12):
                log.warning("%s: networkx gives %r, the core's last sample %r", key, stats[key], core)
    log.info("final state of %s: %s", path, stats)
    out = xr.Dataset(
        {
            "position": (("particle", "axis"), pos.astype(np.float32),
                         {"units": "m", "long_name": "particle centre (float32, for rendering)"}),
            "pinned": (("particle",), pinned,
                       {"units": "1", "long_name": "wall pinning (-1 bottom, 0 free, +1 top)", **PINNED_FLAGS}),
            "chain_label": (("particle",), chain,
                      {"units": "1", "long_name": "chain index, by decreasing chain size; -1: in no chain"}),
            "chain_size": (("chain",), size, {"units": "1", "long_name": "particles in the chain"}),
            "chain_spanning": (("chain",), spanning.astype(np.int8),
                               {"units": "1", "long_name": "1 if the chain holds top- and bottom-pinned particles"}),
        },
        coords={"particle": np.arange(n), "axis": ["x", "y", "z"], "chain": np.arange(n_chains)},
    )
    out.attrs.update({k: v for k, v in attrs.items() if isinstance(v, (str, int, float, np.number))})
    out.attrs.update(stats)
    out.attrs["title"] = f"final frame of run {point}, chains labelled with networkx"
    out.attrs["skipped_failed_runs"] = " ".join(skipped)
    for key, value in coords.items():
        out.attrs[f"sweep_{key}"] = value
    write_atomic(out, out_path)


# ---- Table 1 --------------------------------------------------------------------

COLUMNS = ("N", "h_mm", "seconds_per_step", "min", "max", "backend", "precision", "machine",
           "paper_gtx480_s", "ratio_to_gtx480", "steps", "repeats", "pairs_per_second")


def table1(bench_paths, bench, out_path, log):
    """Benchmark CSVs (one per N, from `python -m simcore bench`) -> table1.csv; ``bench``:
    the study's bench settings (steps, repeats).

    Columns: N, h_mm [mm], seconds_per_step [s] (median of the repeats), min and
    max [s], backend, precision, machine, paper_gtx480_s [s] (the paper's
    Table 1), ratio_to_gtx480 (seconds_per_step / paper_gtx480_s: > 1 is slower
    than the paper's GTX 480), steps and repeats of the timing, pairs_per_second.
    """
    rows = []
    steps, repeats = bench["steps"], bench["repeats"]
    for path in bench_paths:
        found = read_csv(path)
        if not found:
            raise ValueError(f"{path}: no benchmark row")
        for row in found:
            paper = float(row["paper_gtx480_s"]) if row.get("paper_gtx480_s") else None
            seconds = float(row["seconds_per_step"])
            rows.append({
                "N": int(row["N"]), "h_mm": float(row["h_mm"]), "seconds_per_step": seconds,
                "min": float(row["min"]), "max": float(row["max"]),
                "backend": row["backend"], "precision": row["precision"], "machine": row["machine"],
                "paper_gtx480_s": "" if paper is None else paper,
                "ratio_to_gtx480": "" if paper is None else seconds / paper,
                "steps": steps, "repeats": repeats,
                "pairs_per_second": float(row["pairs_per_second"]),
            })
            log.info("N=%s: %.4g s/step on %s", row["N"], seconds, row["machine"])
    rows.sort(key=lambda r: r["N"])
    write_csv(out_path, rows, COLUMNS)


def _g(value, fmt):
    return format(float(value), fmt) if value not in ("", None) else "-"


def table1_markdown(rows) -> str:
    """table1.csv rows -> table1.md: Table 1 of the paper, next to this machine's timings."""
    lines = [
        "# Table 1: seconds per time step",
        "",
        "The paper's physics (mutual dipoles, 3 sweeps, R_c = 8a, k = 20, dt = 5e-8 s, "
        "phi = 0.25, shear rate 500 1/s), timed by dedicated short benchmark jobs "
        "(`python -m simcore bench`: the median of the timed repeats, after warm-up steps), "
        "not by the study's long runs. The paper's column is its GTX 480 in float32.",
        "",
        "| N | h [mm] | s/step (this machine) | backend | precision | machine | GTX 480 s/step (paper) | this / GTX 480 |",
        "| ---: | ---: | ---: | --- | --- | --- | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {int(r['N'])} | {_g(r['h_mm'], '.3f')} | {_g(r['seconds_per_step'], '.4g')} | {r['backend']} "
            f"| {r['precision']} | {r['machine']} | {_g(r['paper_gtx480_s'], 'g')} | {_g(r['ratio_to_gtx480'], '.3g')} |"
        )
    if rows:
        r = rows[0]
        lines += ["", f"Timing: {r['repeats']} repeats of {r['steps']} steps per N."]
    return "\n".join(lines) + "\n"
