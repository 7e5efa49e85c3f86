"""One force pass of simcore against LAMMPS's lj/cut/dipole/cut, side by side.

    python bench/compare_lammps.py [--N 1380 10480 103100] [--repeats 5] [--steps 100]

Both codes get the same system: simcore's random initial state (phi = 0.25,
overlaps removed), radius 1 (LAMMPS lj units, simcore's kernel units), dipole
cutoff 8 radii, skin 0.5, fixed dipoles along y. LAMMPS runs
``pair_style lj/cut/dipole/cut 2.245 8.0`` (WCA contact, sigma = 2) with
``newton on`` and a half list; simcore runs one force evaluation of the fixed
model (:func:`simcore.bench.time_evaluations`: neighbour-list check, pair
geometry and forces over its half list). The script alternates the
two codes, 1 and 2 threads each, ``--repeats`` times, and reports medians:
LAMMPS's "Pair" time per step (from its timing breakdown) and simcore's
seconds per force pass, the neighbours per atom of LAMMPS's list and the pairs
inside R_c per atom of simcore's, simcore's
full step at the paper's physics (mutual, 3 sweeps), and the paper's GTX 480
seconds per step. LAMMPS is installed into its own virtual environment
(``bench/.lammps-venv`` or ``$LAMMPS_VENV``, git-ignored), never into the
product's.

Writes results/bench/lammps_comparison.csv and .md.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numba

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VENV = os.environ.get("LAMMPS_VENV", os.path.join(HERE, ".lammps-venv"))
LAMMPS_PIN = "lammps[mpi]==2025.7.22.4.0"
PAPER = {1380: 0.011, 10480: 0.025, 103100: 0.179, 1000000: 1.69}


def ensure_lammps():
    lmp = os.path.join(VENV, "bin", "lmp")
    if not os.path.exists(lmp):
        print(f"installing {LAMMPS_PIN} into {VENV} ...", file=sys.stderr, flush=True)
        subprocess.run([sys.executable, "-m", "venv", VENV], check=True)
        subprocess.run([os.path.join(VENV, "bin", "pip"), "install", "-q", LAMMPS_PIN], check=True)
    return lmp


def write_data(path, pos, h):
    """LAMMPS data file, atom_style hybrid sphere dipole, positions [radii]."""
    n = len(pos)
    with open(path, "w") as fh:
        fh.write(f"simcore initial state\n\n{n} atoms\n1 atom types\n\n")
        fh.write(f"0 {h:.12g} xlo xhi\n0 {h:.12g} ylo yhi\n0 {h:.12g} zlo zhi\n\n")
        fh.write("Atoms # hybrid\n\n")
        for i, (x, y, z) in enumerate(pos, 1):
            # id type x y z | sphere: diameter density | dipole: q mux muy muz
            fh.write(f"{i} 1 {x:.12g} {y:.12g} {z:.12g} 2.0 1.0 0.0 0.0 1.0 0.0\n")


LAMMPS_INPUT = """
units lj
atom_style hybrid sphere dipole
boundary p p p
read_data {data}
pair_style lj/cut/dipole/cut 2.245 8.0
pair_coeff * * 1.0 2.0
neighbor 0.5 bin
neigh_modify every 1 delay 0 check yes
newton on
timestep 1e-6
fix 1 all nve
thermo 0
run 10
run {steps}
"""


def run_lammps(lmp, data, steps, threads):
    with tempfile.TemporaryDirectory() as d:
        inp = os.path.join(d, "in.bench")
        with open(inp, "w") as fh:
            fh.write(LAMMPS_INPUT.format(data=data, steps=steps))
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), LD_LIBRARY_PATH=os.path.join(VENV, "lib"))
        out = subprocess.run([lmp, "-in", inp, "-sf", "omp", "-pk", "omp", str(threads), "-log", "none"],
                             cwd=d, env=env,
                             capture_output=True, text=True, check=False)
        text = out.stdout
        if out.returncode != 0:
            raise RuntimeError(f"LAMMPS failed:\n{text[-2000:]}\n{out.stderr[-2000:]}")
    pair = re.findall(r"^Pair\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)", text, re.M)
    neigh = re.findall(r"Ave neighs/atom = ([0-9.]+)", text)
    if not pair:
        raise RuntimeError(f"no Pair timing in LAMMPS output:\n{text[-2000:]}")
    return float(pair[-1][1]) / steps, float(neigh[-1]) if neigh else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, nargs="+", default=[1380, 10480, 103100])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=100, help="LAMMPS steps per timing run")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench", "lammps_comparison"))
    args = ap.parse_args()

    import simcore
    from simcore import make_params
    from simcore.bench import bench_config, machine_name, time_evaluations, time_steps

    lmp = ensure_lammps()
    machine = machine_name("cpu")
    max_threads = numba.config.NUMBA_NUM_THREADS
    rows = []
    for N in args.N:
        p_fixed = make_params({"N": N, "dipole_model": "fixed"})
        pos_m, pinned = simcore.random_state(p_fixed)
        pos = pos_m / p_fixed.a
        h = p_fixed.h / p_fixed.a
        data = os.path.join(tempfile.gettempdir(), f"simcore_lammps_{N}.data")
        write_data(data, pos, h)
        ours_nb = None
        lmp_t = {1: [], 2: []}
        our_t = {1: [], 2: []}
        lmp_nb = float("nan")
        for r in range(args.repeats):
            for th in (1, 2):
                if th > max_threads:
                    continue
                t, lmp_nb = run_lammps(lmp, data, args.steps, th)
                lmp_t[th].append(t)
                numba.set_num_threads(th)
                seconds, be = time_evaluations(p_fixed, pos_m, pinned, 5)
                our_t[th].append(seconds)
                ours_nb = be.pair_count_within_cutoff() / N
            print(f"N={N} round {r + 1}/{args.repeats}: LAMMPS {[f'{v[-1] * 1e3:.2f}' for v in lmp_t.values() if v]} ms, "
                  f"simcore {[f'{v[-1] * 1e3:.2f}' for v in our_t.values() if v]} ms", file=sys.stderr, flush=True)
        numba.set_num_threads(min(2, max_threads))
        steps = max(3, min(50, int(5e5 / N)))
        full, _, _ = time_steps(bench_config(N), steps, max(3, args.repeats // 2))
        row = {"N": N, "neighbours_per_atom_lammps": lmp_nb, "pairs_in_cutoff_per_atom_simcore": ours_nb}
        for th in (1, 2):
            if lmp_t[th]:
                lm, us = statistics.median(lmp_t[th]), statistics.median(our_t[th])
                row[f"lammps_pair_ms_{th}t"] = lm * 1e3
                row[f"simcore_force_pass_ms_{th}t"] = us * 1e3
                row[f"speedup_{th}t"] = lm / us
        row["simcore_full_step_ms_2t"] = full * 1e3
        row["paper_gtx480_ms"] = PAPER.get(N, float("nan")) * 1e3
        row["machine"] = machine
        rows.append(row)
    simcore.write_csv(args.out + ".csv", rows)
    lines = [f"Machine: {machine}. Medians of {args.repeats} alternating runs; "
             "LAMMPS 2025.7.22 lj/cut/dipole/cut (OPENMP), simcore fixed-dipole force evaluation.", "",
             "| N | neigh/atom LAMMPS | pairs in R_c/atom simcore | LAMMPS pair ms 1t | simcore ms 1t | ratio 1t "
             "| LAMMPS pair ms 2t | simcore ms 2t | ratio 2t | simcore full step ms 2t | GTX 480 ms |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['N']} | {r['neighbours_per_atom_lammps']:.1f} | {r['pairs_in_cutoff_per_atom_simcore']:.1f} | "
            f"{r.get('lammps_pair_ms_1t', float('nan')):.2f} | {r.get('simcore_force_pass_ms_1t', float('nan')):.2f} | "
            f"{r.get('speedup_1t', float('nan')):.2f} | {r.get('lammps_pair_ms_2t', float('nan')):.2f} | "
            f"{r.get('simcore_force_pass_ms_2t', float('nan')):.2f} | {r.get('speedup_2t', float('nan')):.2f} | "
            f"{r['simcore_full_step_ms_2t']:.1f} | {r['paper_gtx480_ms']:.0f} |")
    simcore.write_text(args.out + ".md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
