"""Hash every variable of a few short runs, to compare two versions' bits (compare_bits.sh).

    PYTHONPATH=CHECKOUT python bench/run_hashes.py

Runs N = 300 at 500 1/s for 60 steps of 1e-7 s from one random state, once per
case: simcore's defaults (Heun, 3 cold Jacobi sweeps), Jacobi to a tolerance,
the dipole CG, and the paper's convention on the Rosenbrock-W step in float32
with CG (the quick study's scheme). Prints, per case, a SHA-256 over every data
variable of the run file except its continuation record (which names the
build), in name order: equal lines mean bit-identical runs.
"""
import hashlib

import numpy as np

import simcore

BASE = {"N": 300, "shear_rate": 500.0, "seed": 3, "dt": 1e-7, "t_end": 60e-7, "metrics_every": 10,
        "snapshot_every": 20}
CASES = {
    "heun_default": {},
    "jacobi_tol": {"dipole_tolerance": 1e-3, "dipole_iterations": 80},
    "cg_tol": {"dipole_solver": "cg", "dipole_tolerance": 1e-6, "dipole_iterations": 30},
    "paper_ros_f32_cg": {"force_convention": "paper", "time_scheme": "rosenbrock", "precision": "float32",
                         "dipole_solver": "cg", "dipole_tolerance": 1e-4, "dipole_iterations": 20},
}


def run_hash(ds):
    """SHA-256 (hex) over the data variables of run ``ds`` but the continuation record."""
    h = hashlib.sha256()
    for name in sorted(ds.data_vars):
        if "continuation" in name:
            continue
        h.update(name.encode())
        h.update(np.ascontiguousarray(ds[name].values).tobytes())
    return h.hexdigest()


if __name__ == "__main__":
    print("simcore from", simcore.__file__)
    for case, change in CASES.items():
        ds = simcore.run({**BASE, **change})
        print(f"{case:18s} {'failed' if ds.attrs.get('failed') else 'ran':6s} {run_hash(ds)}", flush=True)
