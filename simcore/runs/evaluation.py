"""One force evaluation at fixed positions: what the studies measure on a
state without running it (moment errors, solver comparisons, guard checks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import backends
from ..model.params import ConfigError, Params, make_params
from ..model.units import Scales


@dataclass(frozen=True)
class Evaluation:
    """The first Heun evaluation of a step at given positions, in SI units.

    forces (N, 3) [N]; moments (N, 3) [A m^2]; plate_forces (top, bottom)
    [N], the sums of F_x over the top- and bottom-pinned particles (stress
    tau = -top / h^2); contacts (n, 2) int64, pairs i < j closer than
    ``contact`` radii; sweeps, the dipole sweeps (or CG products) done;
    residual, ||C_p H0 - (I - C_p T) m|| / ||C_p H0|| of the moments after the
    sweeps (0 for converged moments; for the fixed model, ||C_p T C_p H0|| /
    ||C_p H0||); backend, the backend that computed it.
    """

    forces: np.ndarray
    moments: np.ndarray
    plate_forces: tuple
    contacts: np.ndarray
    sweeps: int
    residual: float
    backend: str


def evaluation_backend(config, positions, pinned, moments=None):
    """(Params, backend after its first evaluation at ``positions``) for :func:`evaluate`
    and the timings of :mod:`simcore.bench`."""
    p = config if isinstance(config, Params) else make_params(config)
    pos = np.asarray(positions, np.float64)
    pin = np.asarray(pinned, np.int8)
    if pos.shape != (p.N, 3) or pin.shape != (p.N,):
        raise ConfigError("positions", f"expected positions ({p.N}, 3) [m] and pinned ({p.N},), "
                                       f"got {pos.shape} and {pin.shape}")
    s = Scales(p)
    m = None if moments is None else np.asarray(moments, np.float64) / s.moment
    name = backends.select(p).name
    be = backends.create(name, p, pos / s.length, pin, m)
    be.begin_step()
    return p, be


def evaluate(config, positions, pinned, moments=None) -> Evaluation:
    """One force evaluation of run ``config`` at fixed positions.

    ``config``: a flat parameter mapping or :class:`Params` (its ``backend``
    picks the device); ``positions`` (N, 3) [m]; ``pinned`` (N,) int8 (-1
    bottom, 0 free, +1 top); ``moments`` (N, 3) [A m^2] or None: the start
    of the sweeps when ``moment_init`` is warm (cold starts from C_p H0).
    Raises :class:`simcore.SimulationError` when the state is outside the
    model's range (a pair closer than a, diverging sweeps).
    """
    p, be = evaluation_backend(config, positions, pinned, moments)
    s = Scales(p)
    top, bottom = be.plate_forces()
    return Evaluation(
        forces=be.forces() * s.force,
        moments=be.moments() * s.moment,
        plate_forces=(top * s.force, bottom * s.force),
        contacts=be.contact_pairs(),
        sweeps=int(be.sweeps),
        residual=be.dipole_residual(),
        backend=be.name,
    )
