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


class Interrupted(KeyboardInterrupt):
    """The run was stopped by SIGINT or SIGTERM between two steps.

    Fields: ``step``, the step the run would have started next; ``checkpoint``,
    the checkpoint written there (its path), or None when the run has none.
    A KeyboardInterrupt, so that no ``except Exception`` swallows it.
    """

    def __init__(self, step, checkpoint):
        self.step = step
        self.checkpoint = checkpoint
        kept = f"; checkpoint {checkpoint} written, rerun the same command to resume" if checkpoint else \
            "; no checkpoint (checkpoint_every = 0), a rerun starts afresh"
        super().__init__(f"interrupted before step {step}{kept}")

    def __reduce__(self):
        return (type(self), (self.step, self.checkpoint))
