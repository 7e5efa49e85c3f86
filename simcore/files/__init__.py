"""Files: everything simcore writes or reads, never half-written.

* :mod:`.atomic` - the atomic writer of every output, text and CSV;
* :mod:`.io` - the run file (netCDF schema, CF attributes, writer);
* :mod:`.export` - trajectories in the AMBER NetCDF convention (OVITO,
  MDAnalysis);
* :mod:`.initial_file` - reading an initial state from a run file or a
  trajectory frame.
"""
