"""The registry of backends: which implementations of :class:`simcore.backends.interface.Backend`
exist, which one runs a config, and how to make one.

    >>> from simcore import backends
    >>> sel = backends.select(p)      # Selection(name='cpu', passed_over={'cuda': ('unavailable', '...')})
    >>> be = backends.create(sel.name, p, pos, pinned)

``backend: auto`` takes the first backend of :data:`AUTO_ORDER` that is
available on this machine and supports the config
(:meth:`simcore.backends.interface.Backend.supports`), and records why each earlier one
was passed over: the run file's ``<name>_unavailable_reason`` or
``<name>_unsupported_reason`` attribute (``cuda_unavailable_reason`` on a
machine without a GPU). Naming a backend that cannot run the config is a
ConfigError naming ``backend``, with the reasons.

The backends are imported only when one is asked for, so that importing this
module imports neither (a machine without numba-cuda can still run the CPU).
"""

from __future__ import annotations

import importlib
from typing import NamedTuple

import numpy as np

from ..model.params import ConfigError, Params

# name -> (module, class); auto tries them in this order
_CLASSES = {"cuda": ("simcore.backends.cuda.backend", "CUDABackend"), "cpu": ("simcore.backends.cpu.backend", "CPUBackend")}
AUTO_ORDER = ("cuda", "cpu")


class Selection(NamedTuple):
    """The backend a config runs on, and why each one tried before it was not taken.

    ``passed_over``: {backend name: (``"unavailable"`` or ``"unsupported"``, reason)}.
    """

    name: str
    passed_over: dict

    def attrs(self) -> dict:
        """The run-file attributes ``<name>_<why>_reason`` of the backends passed over."""
        return {f"{b}_{why}_reason": reason for b, (why, reason) in self.passed_over.items()}


def available(name) -> tuple[bool, str]:
    """(True, '') when backend ``name`` can run on this machine, else (False, reason)."""
    if name == "cpu":
        return True, ""
    if name == "cuda":
        try:
            from .cuda import available as cuda_available
        except ImportError:
            return False, "simcore was built without the CUDA backend"
        return cuda_available()
    raise ValueError(f"no backend {name!r}; known: {', '.join(_CLASSES)}")


def backend_class(name):
    """The Backend subclass called ``name`` (cpu or cuda)."""
    try:
        module, cls = _CLASSES[name]
    except KeyError:
        raise ValueError(f"no backend {name!r}; known: {', '.join(_CLASSES)}") from None
    return getattr(importlib.import_module(module), cls)


def unsupported(name, p: Params) -> list[str]:
    """Why backend ``name`` cannot run config ``p`` (empty when it can)."""
    return list(backend_class(name).supports(p))


def select(p: Params) -> Selection:
    """The backend that runs ``p`` (``p.backend``: auto, cpu or cuda).

    ``auto``: the first of :data:`AUTO_ORDER` that is available and supports
    ``p``. A named backend that is unavailable or does not support ``p``
    raises ConfigError naming ``backend``.
    """
    if p.backend != "auto":
        ok, reason = available(p.backend)
        if not ok:
            raise ConfigError("backend", f"{p.backend} requested but unavailable: {reason}")
        reasons = unsupported(p.backend, p)
        if reasons:
            raise ConfigError("backend", f"the {p.backend} backend cannot run this config: " + "; ".join(reasons))
        return Selection(p.backend, {})
    passed = {}
    for name in AUTO_ORDER:
        ok, reason = available(name)
        if not ok:
            passed[name] = ("unavailable", reason)
            continue
        reasons = unsupported(name, p)
        if reasons:
            passed[name] = ("unsupported", "; ".join(reasons))
            continue
        return Selection(name, passed)
    raise ConfigError("backend", "no backend can run this config: "
                      + "; ".join(f"{b} {why}: {r}" for b, (why, r) in passed.items()))


def dtype_of(p: Params, name):
    """The arithmetic dtype of run ``p`` on backend ``name``."""
    return np.dtype(np.float32 if p.resolved_precision(name) == "float32" else np.float64)


def create(name, p, pos, pinned, moments=None, dtype=None):
    """A fresh backend ``name`` on positions (N, 3) [a] and pinning (N,), in particle order."""
    dtype = dtype_of(p, name) if dtype is None else np.dtype(dtype)
    return backend_class(name)(p, dtype, pos, pinned, moments)


def restore(name, p, state, dtype=None):
    """A backend ``name`` continuing from a checkpoint's backend state."""
    dtype = dtype_of(p, name) if dtype is None else np.dtype(dtype)
    return backend_class(name).restore(p, dtype, state)
