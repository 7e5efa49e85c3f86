"""Errors a run can stop with."""


class SimulationError(RuntimeError):
    """The physics left its valid range (non-finite values, r < a, diverging sweeps).

    Fields: ``step``, the step at whose start the failure was found (or None);
    ``particle``, the first offending particle in the caller's particle order
    (or None); ``reason``, what went wrong, in words. ``str(e)`` is
    "step S, particle P: reason".
    """

    def __init__(self, step, particle, reason):
        self.step = step
        self.particle = particle
        self.reason = reason
        where = f"step {step}" + (f", particle {particle}" if particle is not None else "")
        super().__init__(f"{where}: {reason}")

    def __reduce__(self):  # picklable with its fields (multiprocessing, checkpoints)
        return (type(self), (self.step, self.particle, self.reason))
