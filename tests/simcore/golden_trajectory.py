"""The golden trajectory whose hash the numerics id stands for (docs/numerics.md).

    python tests/simcore/golden_trajectory.py      # prints the CPU name and the hashes on this machine

The quick study's settings (dt = 4e-7 s, one warm sweep, the multirate far
field) at N = 300 and 500 1/s over 24 steps (three far-field refreshes),
float64 on the CPU. The hash covers the final positions and moments and
every sample's plate stress and connectivity, as bytes.
"""

import hashlib

import numpy as np

CONFIG = {"N": 300, "shear_rate": 500.0, "dt": 4.0e-7, "t_end": 24 * 4.0e-7, "moment_init": "warm",
          "dipole_iterations": 1, "far_every": 8, "r_split": 4.0, "metrics_every": 4, "snapshot_every": 24,
          "backend": "cpu", "precision": "float64"}


# the same with the Rosenbrock-W step (numerics n3 on): the paper's convention at 8x the quick step
ROSENBROCK_CONFIG = dict(CONFIG, time_scheme="rosenbrock", force_convention="paper", dt=8 * 4.0e-7 / 13,
                         t_end=24 * 8 * 4.0e-7 / 13)


def golden_hash(ds) -> str:
    h = hashlib.sha256()
    for name in ("position", "moment", "stress", "c"):
        h.update(np.ascontiguousarray(ds[name].values).tobytes())
    return h.hexdigest()


def cpu_name() -> str:
    import llvmlite.binding as ll

    return ll.get_host_cpu_name()


if __name__ == "__main__":
    import simcore

    print(cpu_name(), "heun", golden_hash(simcore.run(CONFIG)))
    print(cpu_name(), "rosenbrock", golden_hash(simcore.run(ROSENBROCK_CONFIG)))
