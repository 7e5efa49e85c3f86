"""Profiles: the tracked SLURM profile holds no site values, make_site.py
writes the per-user one, the simulate jobs' memory and time follow the
measured lines of docs/profiles.md "Resources" (a dry run of the paper grid),
and every rule whose jobs run simcore (found by reading the rules, their
scripts and the study code) is named in every profile."""

import ast
import math
import re
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]


def test_tracked_slurm_profile_has_no_site_values():
    text = (REPO / "workflow/profiles/slurm/config.yaml").read_text()
    profile = yaml.safe_load(text)
    assert "CHANGE_ME" not in text
    assert profile["executor"] == "slurm"
    for block in [profile.get("default-resources", {})] + list(profile.get("set-resources", {}).values()):
        assert "slurm_account" not in block and "slurm_partition" not in block
    assert "workflow/profiles/site/" in (REPO / ".gitignore").read_text().splitlines()


def test_make_site_writes_the_per_user_profile(tmp_path):
    out = tmp_path / "site"
    subprocess.run([sys.executable, str(REPO / "workflow/profiles/make_site.py"), "--account", "proj42",
                    "--partition", "cpu", "--gpu-partition", "gpu", "--set", "simulate.gpu_model=a100",
                    "--out", str(out)], check=True, timeout=60)
    site = yaml.safe_load((out / "config.yaml").read_text())
    tracked = yaml.safe_load((REPO / "workflow/profiles/slurm/config.yaml").read_text())
    assert site["default-resources"] == {**tracked["default-resources"], "slurm_account": "proj42",
                                         "slurm_partition": "cpu"}
    assert site["set-resources"]["simulate"] == {"gpu": 1, "slurm_partition": "gpu", "gpu_model": "a100"}
    assert site["set-resources"]["bench"]["slurm_partition"] == "gpu"
    assert {k: v for k, v in site.items() if k not in ("default-resources", "set-resources")} == \
        {k: v for k, v in tracked.items() if k not in ("default-resources", "set-resources")}
    subprocess.run([sys.executable, str(REPO / "workflow/profiles/make_site.py"), "--partition", "debug",
                    "--gpu-partition", "debug", "--no-gpu", "--out", str(out)], check=True, timeout=60)
    site = yaml.safe_load((out / "config.yaml").read_text())
    assert "slurm_account" not in site["default-resources"]
    assert site["set-resources"]["simulate"]["gpu"] == 0 and site["set-resources"]["bench"]["gpu"] == 0
    assert site["config"] == ["backend=cpu"] and tracked["config"] == ["backend=cuda"]


def expected(N, n_steps, cpu):
    """docs/profiles.md "Resources" (simcore.runs.resources), with first_last frames (2: no extra)."""
    mem = math.ceil(1.5 * (362.0 + 3.37e-3 * N))
    per_step = 4.6e-3 + 3.41e-6 * N if cpu else 1.74e-6 * N
    return mem, math.ceil((3.0 if cpu else 1.5) * n_steps * per_step / 60) + 10


def simulate_resources(*args) -> dict:
    """{N: (mem_mb, runtime)} of the simulate jobs of a dry run."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--forceall", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    jobs = re.findall(r"rule simulate:.*?wildcards: study=[\w/]+, point=N~(\d+)/shear_rate~\d+"
                      r"(?:/force_convention~(\w+))?.*?resources: ([^\n]+)", proc.stdout, re.S)
    seen = {}
    for n, conv, res in jobs:
        values = dict(kv.split("=", 1) for kv in res.split(", "))
        key = int(n) if not conv else (int(n), conv)
        seen.setdefault(key, set()).add((int(values["mem_mb"]), int(values["runtime"])))
    assert all(len(v) == 1 for v in seen.values())
    return {n: v.pop() for n, v in seen.items()}


def test_simulate_jobs_ask_memory_and_time_from_N():
    paper = simulate_resources("--configfile", "config/paper.yaml", "--profile", "workflow/profiles/gpu-local")
    assert sorted(paper) == [1380, 10480, 103100, 1000000]
    for n, got in paper.items():  # paper.yaml: backend cuda, 40000 steps
        assert got == expected(n, 40000, cpu=False), n
    assert paper[1000000] == (5598, 1750)
    # config/config.yaml names no backend, 2 ms at dt = 1.6e-6 s (si: 1250 steps) and 1.6e-6 s / 13
    # (paper: 16250): without a profile the runs are auto (the CPU's time limit bounds both), the
    # gpu-local profile makes them cuda
    steps = {"si": 1250, "paper": 16250}
    quick = simulate_resources()
    assert sorted(quick) == [(n, c) for n in (1380, 10480) for c in ("paper", "si")]
    for (n, conv), got in quick.items():
        assert got == expected(n, steps[conv], cpu=True), (n, conv)
    quick_gpu = simulate_resources("--profile", "workflow/profiles/gpu-local")
    for (n, conv), got in quick_gpu.items():
        assert got == expected(n, steps[conv], cpu=False), (n, conv)


# ---- every rule whose jobs run simcore is named in every profile ------------------------

STUDIES = REPO / "workflow" / "scripts" / "studies"
# what runs the core: a simcore run or evaluation, the timers, the spectral radius (of simcore, simcore.bench,
# simcore.measure.analysis), and every study function that calls one
CORE = {"run", "evaluate", "StepTimer", "time_steps", "time_evaluations", "spectral_radius"}


def _called(node):
    """Names called in ``node``: f(...) -> f, mod.f(...) -> mod.f."""
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Call):
            f = n.func
            if isinstance(f, ast.Name):
                out.add(f.id)
            elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                out.add(f"{f.value.id}.{f.attr}")
    return out


def core_functions():
    """{(module, function)} of the study code that run simcore, directly or through each other."""
    defs, imports = {}, {}
    for path in STUDIES.glob("*.py"):
        mod = path.stem
        tree = ast.parse(path.read_text())
        imports[mod] = {}
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom):
                for a in n.names:
                    source = n.module or ""
                    imports[mod][a.asname or a.name] = (source.split(".")[-1] if n.level else source, a.name)
        for n in tree.body:
            if isinstance(n, ast.FunctionDef):
                defs[(mod, n.name)] = _called(n)
    runs = set()

    def direct(mod, name):
        if name in ("simcore.run", "simcore.evaluate"):
            return True
        if name in imports[mod]:
            source, real = imports[mod][name]
            return source.startswith("simcore") and real in CORE
        return False

    changed = True
    while changed:
        changed = False
        for (mod, fn), calls in defs.items():
            if (mod, fn) in runs:
                continue
            for name in calls:
                target = imports[mod].get(name, (mod, name)) if "." not in name else None
                if direct(mod, name) or (target and target in runs):
                    runs.add((mod, fn))
                    changed = True
                    break
    return runs


def core_rules():
    """The rules whose jobs run simcore: their script calls a study function that does, or
    their shell command runs simcore."""
    runs = core_functions()
    scripts = {}
    for path in (REPO / "workflow" / "scripts").glob("*.py"):
        tree = ast.parse(path.read_text())
        names = {a.asname or a.name: (n.module.split(".")[-1], a.name) for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and (n.module or "").startswith("studies") for a in n.names}
        scripts[path.name] = any(names.get(c) in runs for c in _called(tree))
    out = set()
    for smk in (REPO / "workflow" / "rules").glob("*.smk"):
        text = smk.read_text()
        for rule, body in re.findall(r"^\s*rule (\w+):\n(.*?)(?=^\s*rule \w+:|\Z)", text, re.S | re.M):
            script = re.search(r'script:\s*"\.\./scripts/(\w+\.py)"', body)
            shell = re.search(r"shell:(.*)", body, re.S)
            if (script and scripts[script.group(1)]) or (shell and "-m simcore" in shell.group(1)):
                out.add(rule)
    return out


def named(profile):
    return set(profile.get("set-threads", {})) | set(profile.get("set-resources", {}))


def test_the_static_scan_finds_the_rules_that_run_simcore():
    assert core_rules() == {"simulate", "bench", "stability_search", "stability_spectral", "accuracy_timing",
                            "accuracy_solvers", "accuracy_collect"}
    assert ("runs", "simulate") in core_functions() and ("runs", "aggregate") not in core_functions()


def test_every_rule_that_runs_simcore_is_in_every_profile(tmp_path):
    rules = core_rules()
    profiles = {name: yaml.safe_load((REPO / "workflow" / "profiles" / name / "config.yaml").read_text())
                for name in ("default", "gpu-local", "slurm")}
    for no_gpu in (False, True):
        out = tmp_path / f"site{int(no_gpu)}"
        subprocess.run([sys.executable, str(REPO / "workflow/profiles/make_site.py"), "--partition", "cpu",
                        "--gpu-partition", "gpu", "--out", str(out)] + (["--no-gpu"] * no_gpu), check=True, timeout=60)
        profiles[out.name] = yaml.safe_load((out / "config.yaml").read_text())
    for name, profile in profiles.items():
        missing = rules - named(profile)
        assert not missing, f"profile {name} names no threads or resources of {sorted(missing)}"
    # the jobs that may run simcore on CUDA hold a GPU under the GPU profiles, and only there
    for rule in ("simulate", "stability_search", "bench"):
        for name in ("gpu-local", "slurm", "site0"):
            assert profiles[name]["set-resources"][rule]["gpu"] == 1, (name, rule)
        assert profiles["site1"]["set-resources"][rule]["gpu"] == 0
        assert profiles["site0"]["set-resources"][rule]["slurm_partition"] == "gpu"
