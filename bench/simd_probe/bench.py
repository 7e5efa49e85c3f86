"""Time the probe's pair loops side by side, count their packed instructions, compare their bits.

    NUMBA_NUM_THREADS=1 python bench/simd_probe/bench.py [--data /tmp/simd_probe/data.npz]
        [--families pforce sweep forces geom far parts] [--rounds 15] [--inner 3] [--only NAME ...] [--json out.json]

Runs itself again in a fresh, empty NUMBA_CACHE_DIR (a temporary directory
under $NUMBA_CACHE_DIR or /tmp), so that every first call compiles (its
time is reported) and numba can show every loop's assembly. Variants are
timed in alternating rounds (per round, each variant is called ``--inner``
times in a row and its fastest call kept, which drops most preemptions by
other jobs; the order is rotated from round to round); the table gives the
best and the median over the rounds of the wall-clock time, and the median
of the process CPU time (which leaves out the time the process waited for
a core, not the slowdown from sharing one); ratios and M entries/s use the
CPU-time medians, which scatter far less than the wall-clock ones on a
loaded machine. Throughput is in half-list entries per second (each pair i < j
within the list radius once), whatever the variant computes; the cluster
variants' extra lanes are thus counted as cost, not as work.

Bit identity: each variant's output (the per-particle sums after the block
reduction of the backend, ``_reduce_sum``; for geom also the stored
geometry and the smallest r^2) is hashed and compared with the plain strict
loop of the same family and precision; where they differ the table gives
the largest difference relative to the largest value of the output, the
largest relative difference among the elements above 1e-3 of it, and the
fraction of elements that differ; an ``nr`` variant is also compared with
the plain loop under the same flags.
"""

import argparse
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


# ---- assembly counts --------------------------------------------------------------------
ARITH = r"(?:add|sub|mul|div|sqrt|fn?madd\w*|fn?msub\w*|max|min|cmp\w*|blendv|and|andn|or|xor|round)"


def asm_counts(asm):
    """Packed and scalar floating-point arithmetic in ``asm`` (the whole function, its
    parallel-region functions included), by register width; gathers; packed sqrt/div."""
    out = dict(xmm=0, ymm=0, zmm=0, scalar=0, gathers=0, sqrt_div=0)
    for line in asm.splitlines():
        s = line.split("#")[0].strip()
        if not s or s.startswith(".") or s.endswith(":"):
            continue
        op = s.split()[0]
        if "gather" in op:
            out["gathers"] += 1
        if re.fullmatch(r"v" + ARITH + r"p[sd]", op):
            reg = "zmm" if "%zmm" in s else ("ymm" if "%ymm" in s else "xmm")
            out[reg] += 1
            if re.match(r"v(sqrt|div)p", op):
                out["sqrt_div"] += 1
        elif re.fullmatch(r"v" + ARITH + r"s[sd]", op):
            out["scalar"] += 1
    return out


# ---- the variants -------------------------------------------------------------------------
PATTERNS = (("plain", "strict"), ("plain", "nr"), ("plain_u", "strict"), ("gcs", "strict"), ("gcs", "nr"))
EXTRA = {"pforce": (("gcs2", "strict"), ("gcs2", "nr")), "geom": (("gcs2", "strict"), ("gcs2", "nr"))}

def build(data_path, families):
    import numpy as np

    import kernels as K
    from simcore.backends.cpu.kernels import _reduce_sum
    from simcore.model.params import make_params
    from simcore.model.units import make_consts, repulsion_inv_range

    d = np.load(data_path)
    p = make_params({"N": int(d["pos"].shape[0])})
    n = p.N
    cs = {"f64": make_consts(p, np.float64), "f32": make_consts(p, np.float32)}
    c64 = cs["f64"]
    dt = {"f64": np.float64, "f32": np.float32}
    start, index = d["start"], d["index"]
    win = (d["lo"], d["hi"], d["off"])
    mrow = int(np.diff(start).max())
    pos = d["pos"]
    m = {"f64": d["m"], "f32": d["m"].astype(np.float32)}
    geom = {"f64": tuple(d[k] for k in ("ux", "uy", "uz", "ir")),
            "f32": tuple(d[k + "32"] for k in ("ux", "uy", "uz", "ir"))}
    rep = {pr: dt[pr](repulsion_inv_range(p, dt[pr])) for pr in dt}
    ws = [int(w) for w in d["clusters"]]
    cl = {}
    for w in ws:
        npad = -(-n // w) * w
        cstart, cid = d[f"c{w}_start"], d[f"c{w}_id"]
        e = dict(start=cstart, index=cid, win=(d[f"c{w}_lo"], d[f"c{w}_hi"], d[f"c{w}_off"]),
                 mrow=int(np.diff(cstart).max()) * w, lanes=int(cid.shape[0]) * w,
                 pos=np.zeros((npad, 3)))
        e["pos"][:n] = pos
        for pr in dt:
            mp = np.zeros((npad, 3), dt[pr])
            mp[:n] = m[pr]
            e["m" + pr] = mp
            tag = "" if pr == "f64" else "32"
            e["geom" + pr] = tuple(d[f"c{w}_{k}{tag}"] for k in ("ux", "uy", "uz", "ir"))
        cl[w] = e

    def reduced(bufs, w_, pr):
        out = np.empty((n, 3), dt[pr])
        _reduce_sum(bufs, w_, cs[pr], out, np.zeros((n, 3), dt[pr]))
        return out

    V = []

    def add(name, family, pr, pattern, fm, fn, call, output, lanes=None):
        V.append(dict(name=name, family=family, prec=pr, pattern=pattern, fastmath=fm, fn=fn,
                      call=call, output=output, lanes=lanes))

    for pr in ("f64", "f32"):
        c = cs[pr]
        ux, uy, uz, ir = geom[pr]
        bufs = np.zeros((int(win[2][-1]), 3), dt[pr])
        if "pforce" in families:
            def mk(fn, bufs=bufs, c=c, pr=pr):
                return (lambda: fn(pos, start, index, m[pr], c, c64, bufs, win, n, mrow),
                        lambda: reduced(bufs, win, pr))
            for pat, fm in PATTERNS + EXTRA["pforce"]:
                fn = getattr(K, "pforce_" + pat)(K.FASTMATH[fm])
                add(f"pforce_{pat}_{fm}_{pr}", "pforce", pr, pat, fm, fn, *mk(fn))
            for w in ws:
                e = cl[w]
                cb = np.zeros((int(e["win"][2][-1]), 3), dt[pr])
                for fm in ("strict", "nr"):
                    fn = K.pforce_cluster(K.FASTMATH[fm], w)
                    add(f"pforce_cl{w}_{fm}_{pr}", "pforce", pr, f"cl{w}", fm, fn,
                        (lambda fn=fn, e=e, cb=cb, c=c, pr=pr: fn(e["pos"], e["start"], e["index"], e["m" + pr],
                                                                  c, c64, cb, e["win"], n, e["mrow"])),
                        (lambda e=e, cb=cb, pr=pr: reduced(cb, e["win"], pr)), lanes=e["lanes"])
        if "sweep" in families:
            for pat, fm in PATTERNS:
                if pat == "plain":
                    fn = K.REAL["sweep"] if fm == "strict" else K.rejit("sweep", K.FASTMATH[fm])
                    call = (lambda fn=fn, bufs=bufs, c=c, pr=pr, g=geom[pr]:
                            fn(start, index, *g, m[pr], c, bufs, win))
                else:
                    fn = getattr(K, "sweep_" + pat)(K.FASTMATH[fm])
                    call = (lambda fn=fn, bufs=bufs, c=c, pr=pr, g=geom[pr]:
                            fn(start, index, *g, m[pr], c, bufs, win, mrow))
                add(f"sweep_{pat}_{fm}_{pr}", "sweep", pr, pat, fm, fn, call,
                    (lambda bufs=bufs, pr=pr: reduced(bufs, win, pr)))
            for w in ws:
                e = cl[w]
                cb = np.zeros((int(e["win"][2][-1]), 3), dt[pr])
                for fm in ("strict", "nr"):
                    fn = K.sweep_cluster(K.FASTMATH[fm], w)
                    add(f"sweep_cl{w}_{fm}_{pr}", "sweep", pr, f"cl{w}", fm, fn,
                        (lambda fn=fn, e=e, cb=cb, c=c, pr=pr: fn(e["start"], e["index"], *e["geom" + pr],
                                                                  e["m" + pr], c, cb, e["win"], e["mrow"], n)),
                        (lambda e=e, cb=cb, pr=pr: reduced(cb, e["win"], pr)), lanes=e["lanes"])
        if "forces" in families:
            for pat, fm in PATTERNS:
                if pat == "plain":
                    fn = K.REAL["forces"] if fm == "strict" else K.rejit("forces", K.FASTMATH[fm])
                    call = (lambda fn=fn, bufs=bufs, c=c, pr=pr, g=geom[pr]:
                            fn(start, index, *g, m[pr], c, bufs, win, rep[pr]))
                else:
                    fn = getattr(K, "forces_" + pat)(K.FASTMATH[fm])
                    call = (lambda fn=fn, bufs=bufs, c=c, pr=pr, g=geom[pr]:
                            fn(start, index, *g, m[pr], c, bufs, win, rep[pr], mrow))
                add(f"forces_{pat}_{fm}_{pr}", "forces", pr, pat, fm, fn, call,
                    (lambda bufs=bufs, pr=pr: reduced(bufs, win, pr)))
        if "parts" in families:  # the memory floor, and the sweep's gcs loop cut after step 1 or 2
            fn = K.stream()
            sink = np.empty(16, dt[pr])
            add(f"sweep_stream_{pr}", "sweep", pr, "stream", "strict", fn,
                (lambda fn=fn, g=geom[pr], sink=sink: fn(start, index, *g, sink)), lambda: None)
            for parts in (1, 2):
                fn = K.sweep_gcs(K.STRICT, parts)
                add(f"sweep_gcs{parts}_strict_{pr}", "sweep", pr, f"gcs{parts}", "strict", fn,
                    (lambda fn=fn, bufs=bufs, c=c, pr=pr, g=geom[pr]:
                     fn(start, index, *g, m[pr], c, bufs, win, mrow)), lambda: None)
        if "far" in families:
            fb = np.zeros_like(bufs)
            irs = dt[pr](1.0 / p.r_split)
            for pat, fm in (("plain", "strict"), ("plain", "nr"), ("gcs", "strict"), ("gcs", "nr")):
                if pat == "plain":
                    fn = K.REAL["far"] if fm == "strict" else K.rejit("far", K.FASTMATH[fm])
                    extra = ()
                else:
                    fn = K.far_gcs(K.FASTMATH[fm])
                    extra = (mrow,)
                add(f"far_{pat}_{fm}_{pr}", "far", pr, pat, fm, fn,
                    (lambda fn=fn, bufs=bufs, fb=fb, c=c, pr=pr, g=geom[pr], irs=irs, extra=extra:
                     fn(start, index, *g, m[pr], c, bufs, fb, win, rep[pr], irs, *extra)),
                    (lambda bufs=bufs, fb=fb, pr=pr: np.concatenate([reduced(bufs, win, pr), reduced(fb, win, pr)])))
        if "geom" in families:
            gout = tuple(np.empty_like(a) for a in geom[pr])
            rmin2 = np.empty(16, dt[pr])
            ysrc = np.zeros((n, 3), dt[pr])
            for pat, fm in (("plain", "strict"), ("plain", "nr"), ("gcs", "strict"), ("gcs", "nr")) + EXTRA["geom"]:
                if pat == "plain":
                    fn = K.REAL["geom"] if fm == "strict" else K.rejit("geom", K.FASTMATH[fm])
                else:
                    fn = getattr(K, "geom_" + pat)(K.FASTMATH[fm])
                for fuse in (0, 1):
                    extra = () if pat == "plain" else (mrow,)
                    call = (lambda fn=fn, fuse=fuse, bufs=bufs, c=c, g=gout, r=rmin2, y=ysrc, extra=extra:
                            fn(pos, start, index, c, c64, *g, fuse, y, bufs, win, r, *extra))

                    def output(fuse=fuse, bufs=bufs, g=gout, r=rmin2, pr=pr):
                        parts = [a.copy() for a in g] + [r.copy()]
                        if fuse:
                            parts.append(reduced(bufs, win, pr).ravel())
                        return np.concatenate(parts)
                    add(f"geom{fuse}_{pat}_{fm}_{pr}", f"geom{fuse}", pr, pat, fm, fn, call, output)
    meta = dict(N=n, entries=int(start[-1]), inside=int(np.count_nonzero(geom["f64"][3])),
                lanes={w: cl[w]["lanes"] for w in ws}, mrow=mrow)
    return V, meta


def child(args):
    import numba
    import numpy as np
    from llvmlite import binding as ll

    sys.path.insert(0, HERE)
    load0 = os.getloadavg()
    V, meta = build(args.data, args.families)
    if args.only:
        V = [v for v in V if v["name"] in args.only or any(re.fullmatch(o, v["name"]) for o in args.only)]
    for v in V:  # first calls compile (a dispatcher shared by two variants compiles once per signature)
        nsig = len(v["fn"].signatures)
        t0 = time.perf_counter()
        v["call"]()
        v["first_s"] = time.perf_counter() - t0
        v["compiled_here"] = len(v["fn"].signatures) > nsig
        v["sig"] = v["fn"].signatures[-1] if v["compiled_here"] else None
        out = v["output"]()
        v["hash"] = None if out is None else hashlib.sha256(np.ascontiguousarray(out).tobytes()).hexdigest()[:16]
        v["_out"] = out
    ref = {}
    for v in V:
        if v["pattern"] == "plain" and v["fastmath"] == "strict":
            ref[(v["family"], v["prec"])] = v
    for v in V:
        r = ref.get((v["family"], v["prec"]))
        if r is None or v["hash"] is None:
            continue
        v["identical"] = v["hash"] == r["hash"]
        a, b = v["_out"].astype(np.float64), r["_out"].astype(np.float64)
        scale = float(np.abs(b).max())
        v["max_diff_scaled"] = float(np.abs(a - b).max()) / scale
        v["frac_differ"] = float(np.mean(a != b))
        big = np.abs(b) > 1e-3 * scale
        v["max_rel_diff"] = float((np.abs(a - b)[big] / np.abs(b[big])).max())
    ref_nr = {(v["family"], v["prec"]): v for v in V if v["pattern"] == "plain" and v["fastmath"] == "nr"}
    for v in V:  # does the vectorised loop round as the scalar one under the same flags?
        r = ref_nr.get((v["family"], v["prec"]))
        if v["fastmath"] == "nr" and r is not None and r is not v:
            v["same_as_plain_nr"] = v["hash"] == r["hash"]
    for (fam, pr), r in ref.items():  # float32 against float64, for scale
        r64 = ref.get((fam, "f64"))
        if pr == "f32" and r64 is not None:
            a, b = r["_out"].astype(np.float64), r64["_out"]
            r["f32_vs_f64_scaled"] = float(np.abs(a - b).max()) / float(np.abs(b).max())
    times = {v["name"]: [] for v in V}
    cpu = {v["name"]: [] for v in V}
    for rnd in range(args.rounds):
        k = rnd % len(V)
        for v in V[k:] + V[:k]:
            best = cbest = float("inf")
            for _ in range(args.inner):
                c0 = time.process_time()
                t0 = time.perf_counter()
                v["call"]()
                best = min(best, time.perf_counter() - t0)
                cbest = min(cbest, time.process_time() - c0)
            times[v["name"]].append(best)
            cpu[v["name"]].append(cbest)
    load1 = os.getloadavg()
    for v in V:
        t = np.array(times[v["name"]])
        v["best_ms"] = float(t.min()) * 1e3
        v["median_ms"] = float(np.median(t)) * 1e3
        v["median_cpu_ms"] = float(np.median(cpu[v["name"]])) * 1e3
        v["compile_s"] = v["first_s"] - float(np.median(t)) if v["compiled_here"] else None
        v["Mpairs_s"] = meta["entries"] / (v["median_cpu_ms"] * 1e-3) / 1e6
        if v["compiled_here"]:
            try:
                v["asm"] = asm_counts(v["fn"].inspect_asm(v["sig"]))
            except Exception as exc:  # noqa: BLE001 - report, do not fail the run
                v["asm"] = {"error": str(exc)}
    with open("/proc/cpuinfo") as f:
        model = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), "?")
    head = dict(meta, cpu=model, llvm_cpu=ll.get_host_cpu_name(), numba=numba.__version__,
                threads=numba.get_num_threads(), rounds=args.rounds, inner=args.inner,
                load_start=load0, load_end=load1, data=args.data)
    keys = ("name", "family", "prec", "pattern", "fastmath", "best_ms", "median_ms", "median_cpu_ms",
            "Mpairs_s", "compile_s", "asm", "hash", "identical", "max_diff_scaled", "frac_differ",
            "max_rel_diff", "same_as_plain_nr", "f32_vs_f64_scaled", "lanes")
    rows = [{k: v.get(k) for k in keys} for v in V]
    print(f"# {model} ({head['llvm_cpu']}), numba {head['numba']}, {head['threads']} thread(s), "
          f"{args.rounds} rounds of {args.inner} calls; load average {load0[0]:.2f} at start, {load1[0]:.2f} at end")
    print(f"# N = {meta['N']}: {meta['entries']} half-list entries, {meta['inside']} inside R_c; "
          + ", ".join(f"W = {w}: {lanes} lanes" for w, lanes in meta["lanes"].items()))
    print("| variant | best ms | median ms | median CPU ms | M entries/s | vs plain | vs plain f64 | packed ymm / xmm "
          "| scalar | sqrt,div packed | gathers | compile s | = plain strict |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---|")
    for v in rows:
        r = ref.get((v["family"], v["prec"]))
        speed = f"{r['median_cpu_ms'] / v['median_cpu_ms']:.2f}" if r is not None else "-"
        r64 = ref.get((v["family"], "f64"))
        speed64 = f"{r64['median_cpu_ms'] / v['median_cpu_ms']:.2f}" if r64 is not None else "-"
        a = v["asm"] or {}
        if v["identical"] is None:
            ident = "-"
        elif v["identical"]:
            ident = "yes"
        else:
            ident = (f"no ({v['max_diff_scaled']:.1e} of max, {v['max_rel_diff']:.1e} rel., "
                     f"{v['frac_differ']:.0%} differ)")
        if v.get("same_as_plain_nr") is not None:
            ident += "; = plain nr: " + ("yes" if v["same_as_plain_nr"] else "no")
        comp = "-" if v["compile_s"] is None else f"{v['compile_s']:.2f}"
        print(f"| {v['name']} | {v['best_ms']:.2f} | {v['median_ms']:.2f} | {v['median_cpu_ms']:.2f} "
              f"| {v['Mpairs_s']:.1f} | {speed} | {speed64} "
              f"| {a.get('ymm', '-')} / {a.get('xmm', '-')} | {a.get('scalar', '-')} | {a.get('sqrt_div', '-')} "
              f"| {a.get('gathers', '-')} | {comp} | {ident} |")
    for v in rows:
        if v.get("f32_vs_f64_scaled") is not None:
            print(f"# {v['name']}: float32 against float64 plain, max difference / max value "
                  f"{v['f32_vs_f64_scaled']:.1e}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(head=head, rows=rows), f, indent=1, default=str)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default="/tmp/simd_probe/data.npz")
    ap.add_argument("--families", nargs="+", default=["pforce", "sweep", "forces", "geom", "far"])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--inner", type=int, default=3, help="calls per variant and round (the round keeps the fastest)")
    ap.add_argument("--only", nargs="*", help="variant names or regular expressions")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)
    parent = os.environ.get("NUMBA_CACHE_DIR") or tempfile.gettempdir()
    os.makedirs(parent, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=parent, prefix="simd-probe-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        env.setdefault("NUMBA_NUM_THREADS", "1")
        return subprocess.call([sys.executable, os.path.abspath(__file__), "--child"] + sys.argv[1:], env=env)


if __name__ == "__main__":
    sys.exit(main())
