"""The command line, a thin layer over :func:`simcore.run`.

    python -m simcore run CONFIG.yaml [--set KEY=VALUE ...] [--initial STATE.nc | --continue OLD.nc] --out RUN.nc
    python -m simcore bench [--backend cpu|cuda] [--N 1380 10480 ...] [--steps S] [--repeats R] [--set KEY=VALUE ...]
    python -m simcore export RUN.nc --out TRAJ.nc    (AMBER NetCDF, for OVITO and MDAnalysis)
    python -m simcore params [--markdown | --schema] (every config key: default, units, group, range, meaning)
    python -m simcore cache [--clear]                (the compiled-code cache: where, size, keys)

The console script ``simcore`` is the same command.

Exit status: 0 on success, 2 for bad input (nothing is computed or
written; a run needing more memory than the machine or GPU has is bad
input), 1 when the simulation fails or a file cannot be written (nothing is
written but the last checkpoint), 130 after SIGINT or SIGTERM (the run stops
between two steps and writes a checkpoint there when it has one: rerunning the
same command resumes).
"""

from __future__ import annotations

import argparse
import os
import sys


def _load_config(path):
    import yaml

    from .model.params import ConfigError

    if not os.path.exists(path):
        raise ConfigError("CONFIG", f"no such file: {path}")
    with open(path) as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as e:
            raise ConfigError("CONFIG", f"{path} is not valid YAML: {e}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("CONFIG", f"{path} must hold a flat mapping of parameters")
    for k, v in data.items():
        if isinstance(v, (dict, list)):
            raise ConfigError(str(k), "the config is a flat mapping: values must be scalars")
    return data


def cmd_run(args) -> int:
    from .errors import Interrupted, SimulationError
    from .model.params import ConfigError, make_params, parse_assignment

    try:
        config = _load_config(args.config)
        for item in args.set or []:
            key, value = parse_assignment(item)
            config[key] = value
        p = make_params(config)
        if not args.progress_every > 0:
            raise ConfigError("--progress-every", f"must be a positive number of seconds, got {args.progress_every}")
        out = os.path.abspath(args.out)
        if not os.path.isdir(os.path.dirname(out)):
            raise ConfigError("--out", f"directory does not exist: {os.path.dirname(out)}")
        initial = None
        if args.initial and args.continue_from:
            raise ConfigError("--continue", "a continued run starts from the run it continues: give no --initial")
        if args.initial:
            from .files.initial_file import read_initial

            initial = read_initial(args.initial, p)
        if args.continue_from and not os.path.exists(args.continue_from):
            raise ConfigError("--continue", f"no such file: {args.continue_from}")
        from .backends.registry import select
        from .runs.runner import run

        select(p)
    except ConfigError as e:
        print(f"simcore: error: {e}", file=sys.stderr)
        return 2
    from .files.io import write_atomic

    ckpt = out + ".ckpt" if p.checkpoint_every else None
    try:
        ds = run(p, initial, checkpoint=ckpt, progress=not args.quiet, progress_every=args.progress_every,
                 continue_from=args.continue_from)
        write_atomic(ds, out)
    except ConfigError as e:
        print(f"simcore: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"simcore: simulation failed: {e}", file=sys.stderr)
        return 1
    except Interrupted as e:
        print(f"simcore: {e}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:  # a second signal, or one before the run took over SIGINT
        print("simcore: interrupted; no run file written", file=sys.stderr)
        return 130
    except OSError as e:  # simcore.files.atomic.OutputError: a full disk, while writing the run file or a checkpoint
        print(f"simcore: error: {e}", file=sys.stderr)
        return 1
    if ckpt and os.path.exists(ckpt):
        os.remove(ckpt)
    print(f"simcore: wrote {out}", file=sys.stderr)
    return 0


def cmd_bench(args) -> int:
    # on cuda: the CUDA-vs-CPU check, then timings at N up to 1e6
    from .benchcli import main as bench_main

    return bench_main(args)


def cmd_export(args) -> int:
    from .files.export import write_trajectory
    from .model.params import ConfigError

    try:
        out = os.path.abspath(args.out)
        if not os.path.isdir(os.path.dirname(out)):
            raise ConfigError("--out", f"directory does not exist: {os.path.dirname(out)}")
        n_frames = write_trajectory(args.run, out)
    except ConfigError as e:
        print(f"simcore: error: {e}", file=sys.stderr)
        return 2
    print(f"simcore: wrote {out} ({n_frames} frames)", file=sys.stderr)
    return 0


def cmd_params(args) -> int:
    from .model.paramtable import format_table, schema_text

    print(schema_text() if args.schema else format_table(markdown=args.markdown), end="\n" * (not args.schema))
    return 0


def cmd_cache(args) -> int:
    from . import cache

    if args.clear:
        removed, kept = cache.clear()
        print(f"simcore: removed {len(removed)} key director{'y' if len(removed) == 1 else 'ies'} from "
              f"{cache.cache_root()}" + (f"; kept {len(kept)} in use: {', '.join(kept)}" if kept else ""))
        return 0
    print(cache.describe())
    return 0


def main(argv=None) -> int:
    from ._version import __version__

    ap = argparse.ArgumentParser(prog="simcore", description=__doc__.split("\n")[0])
    ap.add_argument("--version", action="version", version=f"simcore {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one simulation and write its netCDF run file",
                       epilog="CONFIG.yaml is a flat mapping of config keys; `simcore params` lists them all.")
    r.add_argument("config", metavar="CONFIG.yaml")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a config key")
    r.add_argument("--initial", metavar="STATE.nc", help="initial positions (and pinning)")
    r.add_argument("--continue", dest="continue_from", metavar="OLD.nc",
                   help="continue this finished run (same config, shorter t_end) to the config's t_end")
    r.add_argument("--out", required=True, metavar="RUN.nc")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr")
    r.add_argument("--progress-every", type=float, default=2.0, metavar="SECONDS",
                   help="seconds between progress lines (default 2)")
    r.set_defaults(func=cmd_run)
    b = sub.add_parser("bench", help="seconds per step at the paper's settings")
    b.add_argument("--backend", default="cpu", choices=("cpu", "cuda"))
    b.add_argument("--N", type=int, nargs="+", default=None)
    b.add_argument("--steps", type=int, default=None, help="timed steps per repeat")
    b.add_argument("--repeats", type=int, default=5)
    b.add_argument("--precision", default=None, choices=("float32", "float64"))
    b.add_argument("--out", default=None, help="also write the table as CSV here")
    b.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a setting of the paper's physics (e.g. far_every=4)")
    b.set_defaults(func=cmd_bench)
    e = sub.add_parser("export", help="write a run's frames as an AMBER NetCDF trajectory (OVITO, MDAnalysis)")
    e.add_argument("run", metavar="RUN.nc")
    e.add_argument("--out", required=True, metavar="TRAJ.nc")
    e.set_defaults(func=cmd_export)
    k = sub.add_parser("params", help="list every config key with its default, units, range and meaning")
    k.add_argument("--markdown", action="store_true", help="as a Markdown table")
    k.add_argument("--schema", action="store_true",
                   help="the JSON-schema definitions of every settable parameter (YAML; the workflow's params schema)")
    k.set_defaults(func=cmd_params)
    c = sub.add_parser("cache", help="the compiled-code cache: where it lives, its size and keys; --clear empties it")
    c.add_argument("--clear", action="store_true", help="remove every key directory that no process is using")
    c.set_defaults(func=cmd_cache)
    args = ap.parse_args(argv)
    return args.func(args)
