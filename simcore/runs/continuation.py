"""Continuing a finished run to a later ``t_end``.

Every run file carries ``continuation`` (dim ``continuation_byte``, uint8):
the backend's state at the start of the run's last step, before its
evaluation, as the bytes of a checkpoint archive (:mod:`simcore.runs.checkpoint`,
read with ``allow_pickle=False``, checksummed). A run of the same config
with a later ``t_end`` starts from it, takes the samples and frames of the
run file before that step, and so returns what a run made that long from the
start returns (bit for bit on the CPU): the last step of the shorter run is
evaluated again, and sampled only where the longer run's schedule samples it.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import checkpoint
from ..measure.metrics import recorded
from ..model.params import ConfigError

VARIABLE = "continuation"


def attach(ds: xr.Dataset, state: dict) -> None:
    """Add the continuation of ``state`` (the runner's state at the last step) to run Dataset ``ds``."""
    data = np.frombuffer(checkpoint.to_bytes(state), np.uint8)
    ds[VARIABLE] = xr.Variable(("continuation_byte",), data, {
        "long_name": "the run's state at its last step: a checkpoint archive (.npz, no pickles) that "
                     "`simcore run --continue` starts from",
        "format": f"{checkpoint.FORMAT} {checkpoint.FORMAT_VERSION}",
    })


def describe(source) -> str:
    return str(source) if isinstance(source, (str, bytes)) or hasattr(source, "__fspath__") else "the given run"


def read(source, p) -> tuple:
    """(state, initial-state digest) of a finished run to continue: a run-file path or a Dataset.

    Raises ConfigError naming ``continue`` when ``source`` is not a finished
    run that carries a continuation.
    """
    name = describe(source)
    if isinstance(source, xr.Dataset):
        return _read(source, p, name)
    try:
        ds = xr.open_dataset(source, engine="netcdf4")
    except (OSError, ValueError) as e:
        raise ConfigError("continue", f"cannot read {name} as a run file: {e}") from None
    with ds:
        return _read(ds.load(), p, name)


def _read(ds, p, name):
    if int(ds.attrs.get("failed", 0)):
        raise ConfigError("continue", f"{name} is the record of a failed run")
    if VARIABLE not in ds.variables:
        raise ConfigError("continue", f"{name} holds no continuation (a run file of simcore 0.1, or not a run file)")
    arrays, why = checkpoint.from_bytes(np.asarray(ds[VARIABLE].values, np.uint8).tobytes())
    if arrays is None:
        raise ConfigError("continue", f"{name}: its continuation is unusable: {why}")
    state = checkpoint.unpack(arrays)
    missing = [m for m in recorded(p) if m not in ds.variables]
    if missing:
        raise ConfigError("continue", f"{name} does not record {', '.join(missing)} (another topology setting?)")
    last = state["step"]
    steps = np.asarray(ds["step"].values)
    samples = []
    for k, step in enumerate(steps):
        if step >= last:
            continue
        m = {}
        for metric in recorded(p):
            v = ds[metric].values[k]
            m[metric] = int(v) if ds[metric].dtype.kind in "iu" else float(v)
        samples.append((int(step), m))
    frames = []
    for k, step in enumerate(np.asarray(ds["frame_step"].values)):
        if step >= last:
            continue
        frames.append((int(step), np.array(ds["position"].values[k], np.float64),
                       np.array(ds["moment"].values[k], np.float64), np.array(ds["pinned"].values[k], np.int8),
                       np.array(ds["chain_count"].values[k], np.int64),
                       np.array(ds["chain_particles"].values[k], np.int64)))
    state["samples"], state["frames"] = samples, frames
    return state, str(ds.attrs.get("initial_state", "random"))
