"""simcore: the discrete-particle MR-fluid model of Sherman, Paley & Wereley
(SMASIS 2011), with a numba CPU backend and a numba-CUDA backend.

The public API, what the studies, the bench scripts and users call:

* :func:`run` - a whole run, as an xarray.Dataset (docs/running.md, "The run file");
* :func:`evaluate` - one force evaluation at fixed positions (:class:`Evaluation`);
* :mod:`simcore.bench` - timings: :func:`simcore.bench.time_steps`,
  :class:`simcore.bench.StepTimer`, :func:`simcore.bench.time_evaluations`;
* :mod:`simcore.testing` - one backend against another: the tolerance
  table :data:`simcore.testing.TOL`, :func:`simcore.testing.rel_err`,
  :func:`simcore.testing.compare` on a given state, the check states;
* :mod:`simcore.measure.analysis` - spectral radius of C_p T, lattice clusters,
  the minimum image;
* :func:`make_params`, :data:`SPEC` (the parameter registry: name -> :class:`Param`),
  :func:`parameter_group`, :data:`METRICS`, :func:`random_state`,
  and the atomic writers :func:`atomic_output`, :func:`write_csv`,
  :func:`write_text`;
* the errors :class:`ConfigError` (bad input, naming the key) and
  :class:`SimulationError` (fields step, particle, reason).

    >>> import simcore
    >>> ds = simcore.run({"N": 300, "t_end": 1e-6, "shear_rate": 500})
    >>> float(ds.c_over_c0[-1])
"""

from ._version import NUMERICS_ID, __version__  # noqa: E402
from .errors import SimulationError  # noqa: E402
from .runs.evaluation import Evaluation, evaluate  # noqa: E402
from .model.geometry import minimum_image  # noqa: E402
from .files.atomic import atomic_output, read_csv, write_csv, write_text  # noqa: E402
from .measure.metrics import METRICS, METRIC_INFO  # noqa: E402
from .files.io import PINNED_FLAGS, cf_ready, write_atomic  # noqa: E402
from .files.export import write_trajectory  # noqa: E402
from .measure.snapshot import contact_pairs, label_chains, min_gap  # noqa: E402
from .model.timescales import aligned_dt  # noqa: E402
from .model.params import SPEC, ConfigError, Param, Params, make_params, parameter_group  # noqa: E402


def run(config, initial=None, *, checkpoint=None, progress=False, progress_every=2.0, continue_from=None):
    """Run the model; see :func:`simcore.runs.runner.run` (the same defaults). Returns an xarray.Dataset."""
    from .runs.runner import run as _run

    return _run(config, initial, checkpoint=checkpoint, progress=progress, progress_every=progress_every,
                continue_from=continue_from)


def random_state(config):
    """simcore's random initial state of run ``config``: positions (N, 3) [m] (overlaps
    removed, seed ``seed``) and pinned (N,) int8 zeros, as :func:`run` starts from it."""
    import numpy as np

    from .model.initial import random_state as _random_state
    from .model.units import make_consts

    p = config if isinstance(config, Params) else make_params(config)
    return _random_state(p, make_consts(p, np.float64)) * p.a, np.zeros(p.N, np.int8)


__all__ = ["run", "evaluate", "Evaluation", "make_params", "Params", "Param", "parameter_group", "SPEC", "METRICS", "ConfigError",
           "SimulationError", "random_state", "minimum_image", "atomic_output", "write_csv", "write_text",
           "read_csv", "__version__", "NUMERICS_ID", "METRIC_INFO", "PINNED_FLAGS", "cf_ready", "write_atomic",
           "contact_pairs", "label_chains", "min_gap", "aligned_dt", "write_trajectory"]
