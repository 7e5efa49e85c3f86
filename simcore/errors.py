"""Errors a run can stop with."""


class SimulationError(RuntimeError):
    """The physics left its valid range (non-finite values, r < a, diverging sweeps).

    ``step`` is the step at whose start the failure was found, ``particle`` the
    first offending particle (or None).
    """

    def __init__(self, step, particle, message):
        self.step = step
        self.particle = particle
        where = f"step {step}" + (f", particle {particle}" if particle is not None else "")
        super().__init__(f"{where}: {message}")
