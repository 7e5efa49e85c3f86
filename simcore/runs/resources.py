"""Memory a run needs, from measured bytes per particle, checked before any work.

One estimate serves the run's own check (:func:`check_memory`, called by
:func:`simcore.run` before the initial state is made) and the pipeline's
resource requests (its resources rule asks SLURM for :func:`host_bytes`
times a margin), so that a job is never granted less than the run itself
would ask for.

Host memory (peak resident set of ``simcore run`` on the CPU backend, float64,
the paper's physics, 5 steps, two frames; /usr/bin/time -v, numba's cache
empty so that every kernel is compiled in the run):

    host_bytes = HOST_BASE_BYTES + HOST_BYTES_PER_PARTICLE * N
                 + FRAME_BYTES_PER_PARTICLE * N * (frames - 2)

fitted to 397 MB at N = 10480 and 708 MB at N = 103100: 362 MB of
interpreter, numba and compiled code (of which compiling takes 144 MB: with
the kernels in numba's cache the same runs peak at 254 and 566 MB), and
3.37 kB per particle (neighbour list with its skin, pair geometry, per-thread
buffers). Each further frame keeps position and moment (2 x 24 bytes) and
pinned (1 byte) per particle, held about 3 times on the way to the file.
A CUDA run is checked against the same host estimate (the CPU backend's
figures: its neighbour list lives on the device, so it should need less, but
its host memory has not been measured) and against its device memory, :func:`simcore.backends.cuda.backend.bytes_per_particle`
at the neighbour-row capacity the backend starts with.
"""

from __future__ import annotations

import os

from ..model.params import ConfigError, Params

HOST_BASE_BYTES = 362e6
HOST_BYTES_PER_PARTICLE = 3.37e3
FRAME_BYTES_PER_PARTICLE = 3 * 49


def frame_count(p: Params) -> int:
    """Snapshots the run keeps: steps 0, k, 2k, ... and the last (0 without snapshots)."""
    n, k = p.n_steps, p.snapshot_every
    return n // k + 1 + (n % k > 0) if k else 0


def host_bytes(p: Params) -> float:
    """Estimated peak host memory [bytes] of run ``p`` (the module's formula)."""
    extra = max(frame_count(p) - 2, 0) * FRAME_BYTES_PER_PARTICLE * p.N
    return HOST_BASE_BYTES + HOST_BYTES_PER_PARTICLE * p.N + extra


def device_bytes(p: Params, precision: str) -> float:
    """Estimated device memory [bytes] of a CUDA run of ``p`` in ``precision``."""
    from ..backends.cuda.backend import bytes_per_particle, default_near_capacity
    from ..backends.cuda.cells import DeviceNeighbourList

    cap = DeviceNeighbourList.default_capacity(p.N, p.cutoff, p.h / p.a, p.skin)
    near = default_near_capacity(p.N, p.r_split, p.h / p.a) if p.far_every > 1 else 0
    cg = p.dipole_model == "mutual" and p.dipole_iterations > 0 and p.dipole_solver == "cg"
    return float(bytes_per_particle(precision, cap, near, cg)) * p.N


def machine_memory() -> tuple[float, str]:
    """(bytes, what they are): the physical memory, or a smaller cgroup limit."""
    total = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    what = "the machine's memory"
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            with open(path) as fh:
                raw = fh.read().strip()
        except OSError:
            continue
        if raw.isdigit() and 0 < float(raw) < total:
            total, what = float(raw), f"the memory limit of this process's cgroup ({path})"
        break
    return total, what


def device_memory() -> float:
    """Total memory [bytes] of the current CUDA device."""
    from numba import cuda

    return float(cuda.current_context().get_memory_info()[1])


def _gb(x):
    return f"{x / 1e9:.3g} GB"


def check_memory(p: Params, backend: str, precision: str, available=None) -> None:
    """Raise ConfigError naming N when run ``p`` needs more memory than there is.

    ``available``: {"host": bytes, "device": bytes} to check against instead of
    this machine's (tests); the device is checked only for ``backend == "cuda"``.
    """
    available = available or {}
    need = host_bytes(p)
    have, what = (available["host"], "the memory given") if "host" in available else machine_memory()
    if need > have:
        raise ConfigError("N", f"N = {p.N} needs about {_gb(need)} of host memory "
                               f"({HOST_BYTES_PER_PARTICLE:.0f} bytes per particle + {_gb(HOST_BASE_BYTES)}), "
                               f"more than {what}, {_gb(have)}")
    if backend == "cuda":
        need = device_bytes(p, precision)
        have = available["device"] if "device" in available else device_memory()
        if need > have:
            raise ConfigError("N", f"N = {p.N} needs about {_gb(need)} of GPU memory "
                                   f"({need / p.N:.0f} bytes per particle in {precision}), "
                                   f"more than the GPU's {_gb(have)}")
