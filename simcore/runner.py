"""One run of the model: initial state, time loop, recording, checkpoints.

Recording schedule (N steps = round(t_end / dt)):

* measurement samples at steps 0, metrics_every, 2 metrics_every, ... and
  always at the final step N (from the state x_N and one extra evaluation);
* snapshots, when snapshot_every > 0, at steps 0, snapshot_every, ... and
  always at step N;
* checkpoints, when checkpoint_every > 0 and a checkpoint path is given, at
  the start of every step that is a multiple of checkpoint_every;
* the profile across the gap (:func:`simcore.measure.gap_profile`) once, at
  the final step N, from the evaluation of its last sample.

Faults: the memory the run needs (:mod:`simcore.resources`) is checked before
any work (ConfigError naming N). A checkpoint that cannot be used (unreadable,
not a checkpoint, another run's) is reported on stderr with its reason and the
run starts afresh. SIGINT or SIGTERM stops the run between two steps: it
writes a checkpoint of that step (when the run has a checkpoint path) and
raises :class:`simcore.errors.Interrupted`; a second signal interrupts at once.

A sample at step n uses x_n and the first Heun evaluation of that step, so
what a run does not record it does not compute.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import signal
import sys
import threading
import time

import numpy as np

from . import __version__
from . import backend as backends
from .errors import Interrupted
from .initial import random_state
from .io import load_checkpoint, make_dataset, read_initial, run_attrs, save_checkpoint
from .measure import gap_profile, sample
from .params import ConfigError, Params, make_params
from .resources import check_memory
from .units import Scales, make_consts


def _config_key(p: Params, initial_digest: str) -> str:
    blob = json.dumps([p.as_dict(), initial_digest, __version__], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


class Progress:
    """Steps done, steps/s and ETA on stderr, at most every ``every`` seconds."""

    def __init__(self, total, start_step, enabled, every=2.0):
        self.total, self.start, self.enabled, self.every = total, start_step, enabled, every
        self.t0 = time.perf_counter()
        self.last = self.t0

    def update(self, step, force=False):
        now = time.perf_counter()
        if not self.enabled or (not force and now - self.last < self.every):
            return
        self.last = now
        rate = (step - self.start) / max(now - self.t0, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        print(
            f"simcore: step {step}/{self.total} ({100.0 * step / self.total:.1f}%), "
            f"{rate:.1f} steps/s, ETA {eta:.0f} s",
            file=sys.stderr, flush=True,
        )


@contextlib.contextmanager
def _stop_requests():
    """Turn SIGINT and SIGTERM into a request (``flag["signal"]``) that the time
    loop answers between steps; a second signal raises KeyboardInterrupt at once.
    Outside the main thread (no signal handlers there) nothing changes."""
    flag = {"signal": None}
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag["signal"] is not None:
            raise KeyboardInterrupt
        flag["signal"] = signal.Signals(signum).name

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run(config, initial=None, *, checkpoint=None, progress=True, progress_every=2.0):
    """Run the model and return the run Dataset (schema: README "Run file").

    ``config``: a flat mapping of parameters (or a :class:`Params`); missing
    keys take their defaults. ``initial``: None for the random initial state,
    a path to a netCDF state, or a ``(positions (N, 3) [m], pinned (N,))``
    pair. ``checkpoint``: path of a checkpoint file to write every
    ``checkpoint_every`` steps and to resume from when it matches this run.
    Attributes of the result: ``resumed_from_step``, the step it resumed at (0
    for a fresh run), and ``neighbour_list_rebuilds``, the list builds of this
    call (since the resume). ``progress``: print steps done, steps/s and the
    ETA on stderr, at most every ``progress_every`` seconds [s].
    """
    if not progress_every > 0:
        raise ConfigError("progress_every", f"must be a positive number of seconds, got {progress_every!r}")
    p = config if isinstance(config, Params) else make_params(config)
    backend_name, cuda_reason = backends.select(p)
    precision = p.resolved_precision(backend_name)
    check_memory(p, backend_name, precision)
    with _stop_requests() as stop:
        return _run(p, backend_name, cuda_reason, precision, initial, checkpoint, progress, progress_every, stop)


def _run(p, backend_name, cuda_reason, precision, initial, checkpoint, progress, progress_every, stop):
    s = Scales(p)

    if initial is None:
        pos0_si, pinned0, digest = None, None, "random"
    else:
        if isinstance(initial, (str, bytes)) or hasattr(initial, "__fspath__"):
            pos0_si, pinned0 = read_initial(str(initial), p)
        else:
            pos0_si = np.asarray(initial[0], np.float64)
            pinned0 = np.asarray(initial[1], np.int8)
            if pos0_si.shape != (p.N, 3) or pinned0.shape != (p.N,):
                raise ConfigError("initial", f"expected positions ({p.N}, 3) and pinned ({p.N},)")
        digest = hashlib.sha256(pos0_si.tobytes() + pinned0.tobytes()).hexdigest()
    key = _config_key(p, digest)

    state, why = load_checkpoint(checkpoint) if checkpoint else (None, "")
    if state is not None and state["key"] != key:
        state, why = None, "it belongs to another run (another config, initial state or simcore version)"
    if why:
        print(f"simcore: checkpoint {checkpoint} not used: {why}; starting afresh", file=sys.stderr)
    if state is not None:
        start_step = state["step"]
        samples, frames = state["samples"], state["frames"]
        backend = backends.restore(backend_name, p, state["backend"])
        print(f"simcore: resuming from {checkpoint} at step {start_step}", file=sys.stderr)
    else:
        start_step, samples, frames = 0, [], []
        if pos0_si is None:
            pos = random_state(p, make_consts(p, np.float64))
            pinned0 = np.zeros(p.N, np.int8)
        else:
            pos = pos0_si / s.length
        backend = backends.create(backend_name, p, pos, pinned0)
    backend.step_index = start_step

    n_steps = p.n_steps
    bar = Progress(n_steps, start_step, progress, every=progress_every)
    profile = _loop(p, backend, s, key, checkpoint, start_step, samples, frames, bar, stop)
    elapsed = time.perf_counter() - bar.t_loop
    steps_done = max(n_steps - start_step - 1, 1)
    bar.update(n_steps, force=True)
    extra = {"cuda_unavailable_reason": cuda_reason} if cuda_reason else {}
    extra.update(backend.provenance())
    extra["resumed_from_step"] = start_step
    extra["neighbour_list_rebuilds"] = backend.neighbour_list_rebuilds()  # in this process (since the resume)
    attrs = run_attrs(p, backend_name, precision, elapsed / steps_done, extra)
    return make_dataset(p, samples, frames, attrs, profile)


def _loop(p, backend, s, key, checkpoint, start_step, samples, frames, bar, stop):
    """Steps start_step ... n_steps (samples and frames appended in place); returns the
    profile across the gap at step n_steps."""
    n_steps = p.n_steps
    bar.t_loop = time.perf_counter()
    for n in range(start_step, n_steps + 1):
        if stop["signal"] is not None:
            if checkpoint:
                save_checkpoint(checkpoint, _checkpoint_state(backend, key, n, samples, frames))
            print(f"simcore: {stop['signal']} at step {n}", file=sys.stderr, flush=True)
            raise Interrupted(n, checkpoint)
        if checkpoint and p.checkpoint_every and n % p.checkpoint_every == 0 and n > start_step:
            save_checkpoint(checkpoint, _checkpoint_state(backend, key, n, samples, frames))
        want_metrics = n % p.metrics_every == 0 or n == n_steps
        want_frame = p.snapshot_every > 0 and (n % p.snapshot_every == 0 or n == n_steps)
        backend.begin_step()
        if want_metrics:
            samples.append((n, sample(p, backend)))
        if want_frame:
            pos_now, pin_now = backend.state()
            frames.append((n, pos_now * s.length, backend.moments() * s.moment, pin_now.copy()))
        if n == n_steps:
            pos_now, pin_now = backend.state()
            return gap_profile(p, pos_now * s.length, backend.forces() * s.force, pin_now)
        backend.finish_step()
        if n == start_step:  # the first step pays the compile (or cache load): not timed
            bar.t_loop = time.perf_counter()
        bar.update(n + 1)


def _checkpoint_state(backend, key, step, samples, frames):
    return {"key": key, "step": step, "backend": backend.checkpoint_state(), "samples": list(samples),
            "frames": list(frames)}


__all__ = ["run"]
