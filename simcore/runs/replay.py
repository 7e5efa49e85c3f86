"""Continuing a run across builds: replay the last stored interval and compare bits.

A checkpoint or a run file's continuation holds the state at its step n and,
under ``replay``, the backend's state at the run's last sample step b < n
(:mod:`simcore.runs.checkpoint`). A build (:func:`simcore.cache.build_hash`: the
normalised source of every simcore module, numba's code-generation settings,
the CPU) other than the one that wrote the file continues the run only after
:func:`verify` has recomputed steps b ... n-1 from the state at b and found

* the sample at b, and any sample or frame the run recorded in [b, n), equal
  to the stored ones, value for value (as bytes; NaN equals NaN), and
* the backend's state at n (positions, pinning, order, warm-start moments,
  the neighbour list's reference, the held far field) equal array for array.

The interval holds a sample, so the replay exercises both the trajectory's
code (both Heun evaluations, the integrator and pinning) and the measurements'.
It costs at most ``metrics_every`` steps. A different numerics id is refused
before any replay: it announces different bits.
"""

from __future__ import annotations

import numpy as np

from .. import backends
from .checkpoint import _flatten


def _flat(state: dict) -> dict:
    out: dict = {}
    _flatten("backend", state, out)
    return out


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def first_difference(stored: dict, replayed: dict) -> str:
    """The name of the first backend-state array (sorted by name) that differs between the
    two states, with how it differs, or "" when every array is equal as bytes."""
    a, b = _flat(stored), _flat(replayed)
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            return f"{name} (present in only one of them)"
        if not _same(a[name], b[name]):
            x, y = np.asarray(a[name]), np.asarray(b[name])
            if x.shape == y.shape and x.dtype.kind == "f" and y.dtype.kind == "f":
                diff = np.abs(x.astype(np.float64) - y.astype(np.float64))
                return f"{name} (largest difference {float(np.nanmax(diff)):.3g}, {int((x != y).sum())} values)"
            return f"{name} ({x.dtype}{list(x.shape)} against {y.dtype}{list(y.shape)})"
    return ""


def _sample_difference(stored: list, replayed: list) -> str:
    want = dict(stored)
    missing = sorted(set(want) - {step for step, _ in replayed})
    if missing:
        return f"the sample at step {missing[0]} (stored, not replayed)"
    for step, values in replayed:
        if step not in want:
            return f"the sample at step {step} (not stored)"
        for name, v in values.items():
            w = want[step].get(name)
            if w is None or not _same(np.float64(w), np.float64(v)):
                return f"sample {name} at step {step} ({w!r} stored, {v!r} replayed)"
    return ""


def _frame_difference(stored: list, replayed: list) -> str:
    want = {f[0]: f for f in stored}
    names = ("position", "moment", "pinned", "chain_count", "chain_particles")
    for frame in replayed:
        old = want.get(frame[0])
        if old is None:
            return f"the frame at step {frame[0]} (not stored)"
        for name, x, y in zip(names, old[1:], frame[1:]):
            if not _same(np.asarray(x, np.asarray(y).dtype), y):
                return f"frame {name} at step {frame[0]}"
    return ""


def verify(p, backend_name: str, state: dict, advance) -> str:
    """"" when this build reproduces ``state``'s last interval bit for bit, else what differs.

    ``state``: a checkpoint state (:func:`simcore.runs.checkpoint.unpack`) with its
    samples and frames; ``advance(backend, n, samples, frames)``: the runner's
    step n (its measurements appended, then the step to n + 1), so that the
    replay runs the very code the continued run will run.
    """
    base = state.get("replay")
    if base is None:
        return "it holds no earlier state to replay from (it was written at its run's first step)"
    start, stop = int(base["step"]), int(state["step"])
    backend = backends.restore(backend_name, p, base["backend"])
    backend.step_index = start
    samples, frames = [], []
    for n in range(start, stop):
        advance(backend, n, samples, frames)
    stored_samples = [s for s in state["samples"] if start <= s[0] < stop]
    stored_frames = [f for f in state["frames"] if start <= f[0] < stop]
    why = (_sample_difference(stored_samples, samples) or _frame_difference(stored_frames, frames)
           or first_difference(state["backend"], backend.checkpoint_state()))
    return f"{why}, after replaying steps {start}-{stop - 1}" if why else ""


__all__ = ["verify", "first_difference"]
