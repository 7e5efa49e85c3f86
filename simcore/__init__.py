"""simcore: the discrete-particle MR-fluid model of Sherman, Paley & Wereley
(SMASIS 2011), with a numba CPU backend and a numba-CUDA backend.

    >>> import simcore
    >>> ds = simcore.run({"N": 300, "t_end": 1e-6, "shear_rate": 500})
    >>> float(ds.c_over_c0[-1])
"""

__version__ = "0.1.0"

from .errors import SimulationError  # noqa: E402
from .params import ConfigError, Params, make_params  # noqa: E402


def run(config, initial=None, *, checkpoint=None, progress=False):
    """Run the model; see :func:`simcore.runner.run`. Returns an xarray.Dataset."""
    from .runner import run as _run

    return _run(config, initial, checkpoint=checkpoint, progress=progress)


__all__ = ["run", "make_params", "Params", "ConfigError", "SimulationError", "__version__"]
