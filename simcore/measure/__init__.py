"""Measurement: what a run records and what the studies measure on a state.

* :mod:`.metrics` - the recorded metrics (plate and bulk stress, c/c0,
  L/L0, chains and spanning chains) and their table;
* :mod:`.topology` - the contact graph's branch points, loops, load paths
  and chain sizes;
* :mod:`.snapshot` - one snapshot on the host: contact pairs, chains, the
  smallest gap;
* :mod:`.analysis` - diagnostics for the studies (spectral radius, lattice
  clusters, windowed peaks, formation times).
"""
