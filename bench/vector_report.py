"""Count the packed (SIMD) instructions in the CPU pair loops, from numba's inspect_asm().

    python bench/vector_report.py [--N 1380]

Compiles the pair loops of :mod:`simcore.cpu.kernels` afresh (a temporary
NUMBA_CACHE_DIR, since numba cannot show the assembly of code loaded from
its cache), runs a few multirate steps in each precision (which call every
pass), and for each pass prints the innermost loop of the assembly that does
pair arithmetic (the loop over a particle's neighbours), with its counts of
packed ymm/zmm arithmetic, scalar arithmetic, gathers and calls. Writes
nothing; bench/NOTES.md quotes its output.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile

ARITH = r"(add|sub|mul|div|sqrt|fmadd\w*|fmsub\w*|fnmadd\w*|fnmsub\w*|max|min|cmp\w*|blendm)"


def loop_bodies(asm):
    """Each loop's instructions: from a label to the last jump back to it."""
    lines = [ln.split("#")[0].strip() for ln in asm.splitlines()]
    where, loops = {}, {}
    for k, s in enumerate(lines):
        m = re.match(r"^(\.LBB\w+):$", s)
        if m:
            where[m.group(1)] = k
            continue
        m = re.match(r"^j\w+\s+(\.LBB\w+)$", s)
        if m and m.group(1) in where:
            body = [x for x in lines[where[m.group(1)] + 1:k + 1] if x and not x.startswith(".")]
            loops[m.group(1)] = body
    return loops


def counts(body):
    ops = [s.split()[0] for s in body]
    packed = sum(1 for s in body if re.match(r"v" + ARITH + r"p[sd]\b", s.split()[0]))
    scalar = sum(1 for o in ops if re.match(r"v" + ARITH + r"s[sd]\b", o))
    return {"instructions": len(body), "packed_arith": packed, "scalar_arith": scalar,
            "gathers": sum("gather" in o for o in ops), "calls": sum(o.startswith("call") for o in ops),
            "widest": "zmm" if any("zmm" in s for s in body) else ("ymm" if any("ymm" in s for s in body) else "xmm")}


def child(N):
    import numpy as np

    from simcore.cpu import kernels
    from simcore.cpu.backend import CPUBackend
    from simcore.initial import random_state
    from simcore.params import make_params
    from simcore.units import make_consts

    for prec in ("float64", "float32"):
        p = make_params({"N": N, "precision": prec, "far_every": 2, "shear_rate": 500.0})
        be = CPUBackend(p, np.dtype(prec), random_state(p, make_consts(p, np.float64)), np.zeros(N, np.int8))
        for _ in range(2):
            be.begin_step()
            be.finish_step()
    for name in ("_geometry", "_sweep", "_forces", "_far"):
        for sig, asm in getattr(kernels, name).inspect_asm().items():
            prec = "float32" if "float32" in str(sig) else "float64"
            bodies = loop_bodies(asm)
            if os.environ.get("VECTOR_REPORT_DUMP"):
                open(f"{os.environ['VECTOR_REPORT_DUMP']}/{name}_{prec}.s", "w").write(asm)
            # the pair loop: the shortest loop body with 10 or more arithmetic instructions
            # (an outer loop contains it and more)
            arith = [b for b in bodies.values() if counts(b)["packed_arith"] + counts(b)["scalar_arith"] >= 10]
            best = min(arith, key=len)
            c = counts(best)
            print(f"{name:10s} {prec}: innermost loop {c['instructions']} instructions, "
                  f"{c['packed_arith']} packed arithmetic (widest register {c['widest']}), {c['scalar_arith']} scalar, "
                  f"{c['gathers']} gathers, {c['calls']} calls")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=1380)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.N)
        return 0
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1")
        return subprocess.call([sys.executable, os.path.abspath(__file__), "--child", "--N", str(args.N)], env=env)


if __name__ == "__main__":
    sys.exit(main())
