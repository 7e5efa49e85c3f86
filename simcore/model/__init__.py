"""The model: what a run computes, independent of the hardware.

* :mod:`.params` - every key of a run (defaults, units, ranges, validation) and
  the derived constants; :mod:`.paramtable` prints the registry;
* :mod:`.units` - SI to kernel units and back, the one place that converts;
* :mod:`.pairs` - every pair formula (dipole field, pair force, contact
  repulsion, the closing formula of the moments), compiled for both backends;
* :mod:`.motion` - the per-particle motion (velocity, Heun and Rosenbrock-W
  stages, wall pinning), compiled for both backends;
* :mod:`.geometry` - the box (periodic in x and z, walls in y);
* :mod:`.initial` - the random initial state; :mod:`.chain_lattice` - the
  ideal chain lattice's stress; :mod:`.timescales` - the model's time scales
  and the time step.
"""
