"""simcore's version and numerics id (imported by the modules that record them,
so that they need not import the package top).

``NUMERICS_ID`` names the floating-point behaviour of the kernels: two versions
with the same id give bit-identical runs on one machine (same CPU, same
numba and llvmlite); a change of summation order, of a formula's algebra or of
a compiler option changes it. Every change is listed, with its reason, in
docs/numerics.md; tests/simcore/test_numerics.py holds the golden trajectory whose
hash the id stands for.
"""

__version__ = "0.2.0"
NUMERICS_ID = "n3"
