"""The final frame of the study's largest run, with its chains labelled (networkx).

Writes final_state.nc: position (particle, axis) [m] (float32, for
rendering), pinned, chain_label (the particle's chain, numbered by decreasing size; -1 = in no chain),
chain_size and chain_spanning (chain); attributes: the run's parameters,
the frame time, and the chain statistics next to the core's own last sample.
"""

import numpy as np
import xarray as xr

from chains import contact_pairs, label_chains
from io_helpers import atomic_output, setup_log
from simcore.io import PINNED_FLAGS, cf_ready


def main(snakemake):
    log = setup_log(snakemake)
    path = snakemake.input.run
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
        "point": snakemake.params.point,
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
    out.attrs["title"] = f"final frame of run {snakemake.params.point}, chains labelled with networkx"
    for key, value in snakemake.params.coords.items():
        out.attrs[f"sweep_{key}"] = value
    with atomic_output(snakemake.output[0]) as tmp:
        cf_ready(out).to_netcdf(tmp, engine="netcdf4")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
