"""The numba-CUDA backend: the whole Heun step of the model on one GPU.

    >>> from simcore.backends import cuda
    >>> cuda.available()          # (True, '') or (False, why not)
    >>> cuda.device_name()

Select it with ``backend: cuda`` (or ``auto``, which takes it when
:func:`available` says yes). With ``NUMBA_ENABLE_CUDASIM=1`` in the
environment before numba is imported, the same kernels run on numba's CUDA
simulator (slow; for tests on machines without a GPU). See docs/cuda.md.
"""


def _simulated():
    from numba.cuda.core import config

    return bool(config.ENABLE_CUDASIM)


def _one_line(e):
    return f"{type(e).__name__}: " + " ".join(str(e).split()).rstrip(" :")


def available():
    """(True, '') when a usable CUDA device (or the simulator) is present, else (False, reason).

    Usable means: numba-cuda imports, the driver finds a GPU, and libNVVM (the
    compiler numba-cuda needs) loads. Never raises.
    """
    try:
        from numba import cuda
    except Exception as e:  # noqa: BLE001 - any import failure means "not available"
        return False, f"numba-cuda cannot be imported ({_one_line(e)})"
    try:
        if _simulated():
            return True, ""
        if not cuda.is_available():
            try:
                cuda.detect()
                cuda.get_current_device()
            except Exception as e:  # noqa: BLE001
                return False, f"no usable CUDA GPU ({_one_line(e)})"
            return False, "no usable CUDA GPU (numba.cuda.is_available() is False)"
        if len(cuda.gpus) == 0:
            return False, "the CUDA driver reports no GPU"
        from numba.cuda.cudadrv import nvvm

        nvvm.NVVM()
    except Exception as e:  # noqa: BLE001
        return False, (f"CUDA GPU found but not usable ({_one_line(e)}); "
                       "on a GPU machine: pip install 'numba-cuda[cu12]' (or [cu13])")
    return True, ""


def device_name():
    """Name of the CUDA device the backend runs on ('numba CUDA simulator' under it)."""
    try:
        if _simulated():
            return "numba CUDA simulator"
        from numba import cuda

        name = cuda.get_current_device().name
        return name.decode() if isinstance(name, bytes) else str(name)
    except Exception as e:  # noqa: BLE001
        return f"unknown CUDA device ({type(e).__name__})"


__all__ = ["available", "device_name"]
