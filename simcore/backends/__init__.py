"""The backends: one interface, its registry, and the CPU and CUDA implementations.

* :mod:`.interface` - :class:`~.interface.Backend`, what the runner, the bench and
  :func:`simcore.evaluate` call; it imports neither implementation;
* :mod:`.registry` - which backends exist, whether each is available here and
  why not, and the choice of one for a run (re-exported here: ``create``,
  ``restore``, ``select``, ``available``, ``unsupported``, ``dtype_of``);
* :mod:`.solvers` - the iterative solvers written once over the backends'
  primitives; :mod:`.guard` - the run-time guard both backends share;
* :mod:`.cpu` (numba, parallel) and :mod:`.cuda` (numba-CUDA) - the same
  physics (:mod:`simcore.model.pairs`, :mod:`simcore.model.motion`), looped
  two ways.

Imports point one way: cpu/ and cuda/ import the interface, solvers and
guard; the registry names them by module path and imports one only when it
is chosen.

    >>> from simcore import backends
    >>> backends.available("cuda")   # (False, "<why not>") on a machine without a GPU
"""

from .registry import Selection, available, create, dtype_of, restore, select, unsupported  # noqa: F401
