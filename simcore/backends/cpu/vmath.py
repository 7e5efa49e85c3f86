"""Type helpers for the CPU loops.

:func:`cast_like` converts a value to the floating type of another, so that
one kernel source serves float32 and float64 runs: positions and their
differences are float64 in every run, the pair arithmetic is in the run's
precision.
"""

from numba.extending import intrinsic


@intrinsic
def cast_like(typingctx, x, like):
    """``x`` converted to the type of ``like`` (float32 or float64)."""
    sig = like(x, like)

    def codegen(context, builder, signature, args):
        return context.cast(builder, args[0], signature.args[0], signature.return_type)

    return sig, codegen
