"""The fixed model's fused pass (kernels.geometry_forces: separation, geometry and force per
row, no geometry stored) gives the forces of the two passes it replaces
(kernels.pair_geometry, then kernels.pair_forces), bit for bit, in both precisions."""

import numpy as np
import pytest

from simcore.backends.cpu import kernels
from simcore.backends.cpu.backend import CPUBackend
from simcore.model.initial import random_state
from simcore.model.params import make_params
from simcore.model.units import make_consts


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_fused_pass_equals_geometry_then_forces(precision):
    p = make_params({"N": 1380, "dipole_model": "fixed", "seed": 3})
    dtype = np.dtype(precision)
    x0 = random_state(p, make_consts(p, np.float64))
    be = CPUBackend(p, dtype, x0, np.zeros(p.N, np.int8))
    be.begin_step()  # builds the list, the block buffers and the scratch the kernels use
    nl, pos = be.nl, be.pos
    win = (nl.lo, nl.hi, nl.offset)
    m = be.cold  # the fixed moments C_p H0 y
    assert np.abs(m).max() > 0
    fused = np.empty((p.N, 3), dtype)
    r_fused = kernels.geometry_forces(pos, nl.start, nl.index, be.c, be.c64, m, be.bufs, win, fused,
                                      be.rep_inv_r, be.zeros)
    geom = tuple(np.empty(int(nl.start[-1]), dtype) for _ in range(4))
    two = np.empty((p.N, 3), dtype)
    r_two = kernels.pair_geometry(pos, nl.start, nl.index, be.c, be.c64, geom, be.bufs, win, be.zeros)
    kernels.pair_forces(nl.start, nl.index, geom, m, be.c, be.bufs, win, two, be.rep_inv_r, be.zeros)
    assert np.abs(two).max() > 0
    np.testing.assert_array_equal(fused, two)
    assert r_fused == r_two
