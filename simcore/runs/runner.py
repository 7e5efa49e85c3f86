"""One run of the model: initial state, time loop, recording, checkpoints.

Recording schedule (N steps = round(t_end / dt)):

* measurement samples at steps 0, metrics_every, 2 metrics_every, ... and
  always at the final step N (from the state x_N and one extra evaluation);
* snapshots, when snapshot_every > 0, at steps 0, snapshot_every, ... and
  always at step N;
* checkpoints, when checkpoint_every > 0 and a checkpoint path is given, at
  the start of every step that is a multiple of checkpoint_every;
* the profile across the gap (:func:`simcore.measure.metrics.gap_profile`) once, at
  the final step N, from the evaluation of its last sample.

Faults: the memory the run needs (:mod:`simcore.runs.resources`) is checked before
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
import functools
import hashlib
import json
import signal
import sys
import threading
import time

import numpy as np

from .. import backends
from . import continuation, replay
from .._version import NUMERICS_ID, __version__
from ..cache import active
from .checkpoint import load as load_checkpoint
from .checkpoint import save as save_checkpoint
from ..errors import Interrupted
from ..model.initial import random_state
from ..files.initial_file import read_initial
from ..files.io import make_dataset, run_attrs
from ..measure.metrics import frame_sizes, gap_profile, sample
from ..model.params import ConfigError, Params, make_params
from .resources import check_memory
from ..model.units import Scales, make_consts


def run_key(p: Params, initial_digest: str) -> str:
    """The key of a run's trajectory: what a checkpoint or a continuation must match.

    The config without ``t_end`` (a longer run passes through the same states)
    and ``checkpoint_every`` (checkpoints change nothing), the initial state
    and the numerics id. The build (source, compiler, CPU) is not in the key:
    a state of another build continues only after a replay proves the bits
    unchanged (:mod:`simcore.runs.replay`).
    """
    cfg = {k: v for k, v in p.as_dict().items() if k not in ("t_end", "checkpoint_every")}
    blob = json.dumps([cfg, initial_digest, NUMERICS_ID], sort_keys=True)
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


def run(config, initial=None, *, checkpoint=None, progress=False, progress_every=2.0, continue_from=None):
    """Run the model and return the run Dataset (schema: docs/running.md, "The run file").

    ``config``: a flat mapping of parameters (or a :class:`Params`); missing
    keys take their defaults. ``initial``: None for the random initial state,
    a path to a netCDF state, or a ``(positions (N, 3) [m], pinned (N,))``
    pair. ``checkpoint``: path of a checkpoint file to write every
    ``checkpoint_every`` steps and to resume from when it matches this run.
    ``continue_from``: a finished run (its run file's path, or its Dataset)
    of the same config, initial state and numerics with a shorter ``t_end``:
    this run continues it and returns what a run made this long from the
    start returns, bit for bit on the CPU (``initial`` must then be None).
    Attributes of the result: ``resumed_from_step``, the step it resumed or
    continued at (0 for a fresh run), and ``neighbour_list_rebuilds``, the
    list builds of this call. ``progress``: print steps done, steps/s and the
    ETA on stderr, at most every ``progress_every`` seconds [s].
    """
    if not progress_every > 0:
        raise ConfigError("progress_every", f"must be a positive number of seconds, got {progress_every!r}")
    p = config if isinstance(config, Params) else make_params(config)
    selection = backends.select(p)
    backend_name = selection.name
    precision = p.resolved_precision(backend_name)
    check_memory(p, backend_name, precision)
    if continue_from is not None and initial is not None:
        raise ConfigError("initial", "a continued run starts from the run it continues: give no initial state")
    with _stop_requests() as stop:
        return _run(p, backend_name, selection, precision, initial, checkpoint, progress, progress_every, stop,
                    continue_from)


def _initial(p, initial):
    """(positions (N, 3) [m] or None, pinned (N,) or None, digest) of the initial state."""
    if initial is None:
        return None, None, "random"
    if isinstance(initial, (str, bytes)) or hasattr(initial, "__fspath__"):
        pos0_si, pinned0 = read_initial(str(initial), p)
    else:
        pos0_si = np.asarray(initial[0], np.float64)
        pinned0 = np.asarray(initial[1], np.int8)
        if pos0_si.shape != (p.N, 3) or pinned0.shape != (p.N,):
            raise ConfigError("initial", f"expected positions ({p.N}, 3) and pinned ({p.N},)")
    return pos0_si, pinned0, hashlib.sha256(pos0_si.tobytes() + pinned0.tobytes()).hexdigest()


def _usable(p, state, key, backend_name, precision, advance):
    """The reason a checkpoint state cannot continue this run, or "".

    A state of another build (:func:`simcore.cache.build_hash`) with this
    run's key is replayed first (:func:`simcore.runs.replay.verify`); when it
    holds, this build is added to ``state["builds"]`` from the state's step.
    """
    if state["backend_name"] != backend_name or state["precision"] != precision:
        return (f"it was written by the {state['backend_name']} backend in {state['precision']}, "
                f"this run uses {backend_name} in {precision}")
    if state["numerics_id"] != NUMERICS_ID:
        return (f"it was computed with numerics {state['numerics_id']}, this simcore computes numerics "
                f"{NUMERICS_ID} (docs/numerics.md): not replayed, the bits differ by design")
    if state["key"] != key:
        return "it belongs to another run (another config or initial state)"
    if state["step"] > p.n_steps:
        return f"it is at step {state['step']}, past this run's last step {p.n_steps}"
    build = active().build_hash
    last, last_step, last_version = state["builds"][-1]
    if last != build:
        why = replay.verify(p, backend_name, state, advance)
        if why:
            return (f"it was written by build {last[:16]} (simcore {last_version}), and this build "
                    f"{build[:16]} (simcore {__version__}) does not reproduce it: {why}")
        print(f"simcore: build {build[:16]} (simcore {__version__}) reproduced the last interval of "
              f"build {last[:16]} (simcore {last_version}) bit for bit: continuing", file=sys.stderr)
        state["builds"] = list(state["builds"]) + [(build, state["step"], __version__)]
    return ""


def _run(p, backend_name, selection, precision, initial, checkpoint, progress, progress_every, stop,
         continue_from=None):
    s = Scales(p)
    if continue_from is not None:
        state, digest = continuation.read(continue_from, p)
        pos0_si = pinned0 = None
    else:
        pos0_si, pinned0, digest = _initial(p, initial)
    key = run_key(p, digest)

    def advance(backend, n, samples, frames):
        _advance(p, backend, s, n, samples, frames)

    if continue_from is not None:
        why = _usable(p, state, key, backend_name, precision, advance)
        if why:
            raise ConfigError("continue", f"{continuation.describe(continue_from)} cannot be continued: {why}")
        source = continuation.describe(continue_from)
        print(f"simcore: continuing {source} from step {state['step']}", file=sys.stderr)
    else:
        state, why = load_checkpoint(checkpoint) if checkpoint else (None, "")
        if state is not None:
            why = _usable(p, state, key, backend_name, precision, advance)
            state = None if why else state
        if why:
            print(f"simcore: checkpoint {checkpoint} not used: {why}; starting afresh", file=sys.stderr)
        source = checkpoint
    if state is not None:
        start_step = state["step"]
        samples, frames = state["samples"], state["frames"]
        builds, base = state["builds"], state.get("replay")
        backend = backends.restore(backend_name, p, state["backend"])
        if continue_from is None:
            print(f"simcore: resuming from {checkpoint} at step {start_step}", file=sys.stderr)
    else:
        start_step, samples, frames = 0, [], []
        builds, base = [(active().build_hash, 0, __version__)], None
        if pos0_si is None:
            pos = random_state(p, make_consts(p, np.float64))
            pinned0 = np.zeros(p.N, np.int8)
        else:
            pos = pos0_si / s.length
        backend = backends.create(backend_name, p, pos, pinned0)
    backend.step_index = start_step
    info = {"key": key, "numerics_id": NUMERICS_ID, "backend_name": backend_name, "precision": precision,
            "builds": builds, "replay": base}

    n_steps = p.n_steps
    bar = Progress(n_steps, start_step, progress, every=progress_every)
    final, profile = _loop(p, backend, s, info, checkpoint, start_step, samples, frames, bar, stop)
    elapsed = time.perf_counter() - bar.t_loop
    steps_done = max(n_steps - start_step - 1, 1)
    bar.update(n_steps, force=True)
    extra = selection.attrs()  # why auto passed over a backend (cuda_unavailable_reason, ...)
    extra.update(backend.provenance())
    extra["resumed_from_step"] = start_step
    extra["initial_state"] = digest
    if continue_from is not None:
        extra["continued_from"] = str(source)
    extra["neighbour_list_rebuilds"] = backend.neighbour_list_rebuilds()  # in this process (since the resume)
    extra["simcore_build_hash"] = active().build_hash
    extra["simcore_builds"] = "; ".join(f"from step {k}: build {h} (simcore {v})" for h, k, v in builds)
    attrs = run_attrs(p, backend_name, precision, elapsed / steps_done, extra)
    ds = make_dataset(p, samples, frames, attrs, profile)
    continuation.attach(ds, final)
    return ds


def _loop(p, backend, s, info, checkpoint, start_step, samples, frames, bar, stop):
    """Steps start_step ... n_steps (samples and frames appended in place).

    Returns (the backend's state at the start of the last step, before its
    evaluation: what a continuation of the run starts from; the profile
    across the gap at the last step). ``info["replay"]`` follows the run: the
    backend's state at the last sample step so far, which every checkpoint
    written later carries for a replay by another build (:mod:`simcore.runs.replay`).
    """
    n_steps = p.n_steps
    bar.t_loop = time.perf_counter()
    final = None
    for n in range(start_step, n_steps + 1):
        if stop["signal"] is not None:
            if checkpoint:
                save_checkpoint(checkpoint, _checkpoint_state(backend, info, n, samples, frames))
            print(f"simcore: {stop['signal']} at step {n}", file=sys.stderr, flush=True)
            raise Interrupted(n, checkpoint)
        if checkpoint and p.checkpoint_every and n % p.checkpoint_every == 0 and n > start_step:
            save_checkpoint(checkpoint, _checkpoint_state(backend, info, n, samples, frames))
        if n == n_steps:
            final = _checkpoint_state(backend, info, n, [], [])
        elif _base_due(p, n, bool(checkpoint), info["replay"] is not None):
            info["replay"] = {"step": n, "backend": backend.checkpoint_state()}
        _advance(p, backend, s, n, samples, frames)
        if n == n_steps:
            pos_now, pin_now = backend.state()
            return final, gap_profile(p, pos_now * s.length, backend.forces() * s.force, pin_now)
        if n == start_step:  # the first step pays the compile (or cache load): not timed
            bar.t_loop = time.perf_counter()
        bar.update(n + 1)
    raise AssertionError("the time loop ends at its last step")


def _sampled(p, n):
    return n % p.metrics_every == 0 or n == p.n_steps


def _base_due(p, n, checkpointing, have_base):
    """Whether step n's state becomes the replay base: n is a sample step and either no base is
    held yet or no other sample step comes before the next file that carries a base (the next
    checkpoint, the run's end). A checkpoint written on a signal carries the last base taken."""
    if not _sampled(p, n):
        return False
    if not have_base:
        return True
    next_sample = min(n - n % p.metrics_every + p.metrics_every, p.n_steps)
    next_save = p.n_steps
    if checkpointing and p.checkpoint_every:
        next_save = min(next_save, n - n % p.checkpoint_every + p.checkpoint_every)
    return next_sample >= next_save


def _once(fetch):
    """``fetch`` called at most once: later calls return its first result."""
    return functools.cache(fetch)


def _advance(p, backend, s, n, samples, frames):
    """Step n: its first evaluation, its sample and frame when the schedule asks for them
    (appended to ``samples``, ``frames``), then, unless n is the last step, the step to n + 1."""
    want_frame = p.snapshot_every > 0 and (n % p.snapshot_every == 0 or n == p.n_steps)
    backend.begin_step()
    contacts = _once(backend.contact_pairs)  # a step's sample and frame share one fetch
    if _sampled(p, n):
        samples.append((n, sample(p, backend, contacts)))
    if want_frame:
        pos_now, pin_now = backend.state()
        frames.append((n, pos_now * s.length, backend.moments() * s.moment, pin_now.copy(),
                       *frame_sizes(p, backend, contacts)))
    if n < p.n_steps:
        backend.finish_step()


def _checkpoint_state(backend, info, step, samples, frames):
    replay_base = info["replay"] if info["replay"] is not None and info["replay"]["step"] < step else None
    return dict(info, step=step, replay=replay_base, backend=backend.checkpoint_state(), samples=list(samples),
                frames=list(frames))


__all__ = ["run", "run_key"]
