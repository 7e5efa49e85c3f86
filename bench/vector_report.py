"""Count the packed (SIMD) instructions in the CPU pair loops, from numba's inspect_asm().

    python bench/vector_report.py [--N 300] [--check]

Compiles the pair loops of :mod:`simcore.backends.cpu.kernels` afresh (a temporary
cache, since numba cannot show the assembly of code loaded from its cache),
runs a few steps in each precision that call every pass (cold and warm
starts, the multirate far field), and for each hot kernel and precision
prints its innermost loops that do packed arithmetic: instructions, packed
arithmetic instructions (and how many of them are square roots and
divisions), the widest vector register they use. Scalar loops (the gathers,
the ordered sums and scatters, the vector loops' remainders) are counted,
not listed.

``--check`` also compares the loops with what the kernels are written to
vectorise (:data:`EXPECTED`) on the widest vector register this CPU offers
to LLVM (ymm with AVX or AVX2, ymm or zmm with AVX-512, xmm otherwise) and
exits with status 1 if a kernel has fewer such loops: tests/simcore/test_vector.py
runs it, so that an edit that breaks the vectorisation fails loudly.
Writes nothing; bench/NOTES.md quotes its output.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile

ARITH = r"(add|sub|mul|div|sqrt|fmadd\w*|fmsub\w*|fnmadd\w*|fnmsub\w*|max|min|cmp\w*|blendm)"
PACKED = re.compile(r"^v?" + ARITH + r"p[sd]$")
SCALAR = re.compile(r"^v?" + ARITH + r"s[sd]$")

#: The loops each hot kernel is written to vectorise, per precision: (the element-wise loops of the
#: gather-compute-sum pattern, of them with packed square roots and divisions), each loop one
#: phase of simcore.backends.cpu.rows. _geometry: the separation, the geometry, both fields (the first
#: sweep, cold or warm); _far: both fields, the force; _geometry_forces (the fixed model's one
#: pass): the separation, the geometry, the force.
EXPECTED = {"_geometry": (3, 1), "_sweep": (1, 0), "_forces": (1, 0), "_far": (2, 0), "_geometry_forces": (3, 1)}
MIN_PACKED = 8  # packed arithmetic instructions that make a loop count as vectorised


def loop_bodies(asm):
    """{label: instructions} of each loop: from a label to the last jump back to it."""
    lines = [ln.split("#")[0].strip() for ln in asm.splitlines()]
    where, loops = {}, {}
    for k, s in enumerate(lines):
        m = re.match(r"^(\.LBB\w+):$", s)
        if m:
            where[m.group(1)] = k
            continue
        m = re.match(r"^j\w+\s+(\.LBB\w+)$", s)
        if m and m.group(1) in where:
            loops[m.group(1)] = (where[m.group(1)], k)
    out = {}
    for lab, (a, b) in loops.items():
        inner = any(a < a2 and b2 <= b and (a2, b2) != (a, b) for a2, b2 in loops.values())
        body = [x for x in lines[a + 1:b + 1] if x and not x.startswith(".")]
        out[lab] = (body, not inner)
    return out


def counts(body):
    ops = [s.split()[0] for s in body]
    packed = [o for o in ops if PACKED.match(o)]
    regs = [r for r in ("zmm", "ymm", "xmm") if any(r in s for s, o in zip(body, ops) if PACKED.match(o))]
    return {"instructions": len(body), "packed_arith": len(packed),
            "packed_sqrt_div": sum(1 for o in packed if "sqrt" in o or "div" in o),
            "scalar_arith": sum(1 for o in ops if SCALAR.match(o)),
            "gathers": sum("gather" in o for o in ops), "calls": sum(o.startswith("call") for o in ops),
            "widest": regs[0] if regs else "-"}


def vector_loops(asm):
    """Innermost loops with at least :data:`MIN_PACKED` packed arithmetic instructions, and the
    number of other innermost loops with arithmetic (scalar)."""
    vec, scalar = [], 0
    for body, innermost in loop_bodies(asm).values():
        if not innermost:
            continue
        c = counts(body)
        if c["packed_arith"] >= MIN_PACKED:
            vec.append(c)
        elif c["scalar_arith"] >= 3:
            scalar += 1
    return vec, scalar


def widest_register():
    """The widest vector register LLVM may use on this CPU: zmm, ymm or xmm."""
    import llvmlite.binding as ll

    feats = ll.get_host_cpu_features()
    if feats.get("avx512f"):
        return "zmm"
    return "ymm" if feats.get("avx") else "xmm"


def child(N, check):
    import numpy as np

    from simcore.backends.cpu import kernels
    from simcore.backends.cpu.backend import CPUBackend
    from simcore.model.initial import random_state
    from simcore.model.params import make_params
    from simcore.model.units import make_consts

    for prec in ("float64", "float32"):
        for extra in ({}, {"far_every": 2, "moment_init": "warm", "dipole_iterations": 1},
                      {"dipole_model": "fixed"}):
            p = make_params({"N": N, "precision": prec, "shear_rate": 500.0, **extra})
            be = CPUBackend(p, np.dtype(prec), random_state(p, make_consts(p, np.float64)), np.zeros(N, np.int8))
            for _ in range(3):
                be.begin_step()
                be.finish_step()
    wide = widest_register()
    ok_regs = {"zmm": ("zmm", "ymm"), "ymm": ("ymm",), "xmm": ("xmm",)}[wide]
    import llvmlite.binding as ll

    print(f"CPU {ll.get_host_cpu_name()}: widest vector register {wide}")
    failed = []
    for name, (n_loops, n_sqrt) in EXPECTED.items():
        for sig, asm in getattr(kernels, name).inspect_asm().items():
            prec = "float32" if "float32" in str(sig) else "float64"
            if os.environ.get("VECTOR_REPORT_DUMP"):
                with open(f"{os.environ['VECTOR_REPORT_DUMP']}/{name}_{prec}.s", "w") as fh:
                    fh.write(asm)
            vec, scalar = vector_loops(asm)
            print(f"{name:10s} {prec}: {len(vec)} vectorised loops, {scalar} scalar loops with arithmetic")
            for c in vec:
                print(f"    {c['instructions']:4d} instructions, {c['packed_arith']:3d} packed arithmetic "
                      f"({c['packed_sqrt_div']} sqrt/div), widest register {c['widest']}, "
                      f"{c['scalar_arith']} scalar, {c['gathers']} gathers, {c['calls']} calls")
            good = [c for c in vec if c["widest"] in ok_regs]
            if len(good) < n_loops or sum(1 for c in good if c["packed_sqrt_div"] > 0) < n_sqrt:
                failed.append(f"{name} {prec}: {len(good)} loops with packed {'/'.join(ok_regs)} arithmetic "
                              f"(expected {n_loops}, {n_sqrt} of them with packed sqrt/div)")
    if check and failed:
        print("NOT VECTORISED: " + "; ".join(failed))
        return 1
    if check:
        print("every hot kernel vectorised as expected")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=300)
    ap.add_argument("--check", action="store_true", help="exit 1 unless every hot kernel vectorises")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args.N, args.check)
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, SIMCORE_CACHE_DIR=cache, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1")
        cmd = [sys.executable, os.path.abspath(__file__), "--child", "--N", str(args.N)]
        return subprocess.call(cmd + (["--check"] if args.check else []), env=env)


if __name__ == "__main__":
    sys.exit(main())
