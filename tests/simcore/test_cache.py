"""The compiled-code cache (simcore/cache.py): keyed on the source it was compiled from,
private, bounded, and never serving old physics after an edit.

The end-to-end tests edit a copy of the package and run it again in the same
copy, with the same cache: on 528b80e the second run gave the unedited
result bit for bit (numba's own key misses the files of inlined callees).
They compile cold several times and are marked slow.
"""

import fcntl
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from simcore import cache

REPO = Path(__file__).resolve().parents[2]
RUN = ("import simcore; ds = simcore.run({'N': 300, 't_end': 2e-7, 'dt': 5e-8, 'shear_rate': 500.0, "
       "'dipole_model': 'fixed', 'backend': 'cpu'}); print(repr(float(ds.stress[-1])))")


def package_copy(root: Path) -> Path:
    """A copy of simcore at ``root``/simcore (importable with PYTHONPATH=root)."""
    shutil.copytree(REPO / "simcore", root / "simcore", ignore=shutil.ignore_patterns("__pycache__"))
    return root


def env_for(root: Path, **extra):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "SIMCORE_CACHE_DIR", "NUMBA_OPT")}
    env["PYTHONPATH"] = str(root)
    env.update({k: str(v) for k, v in extra.items()})
    return env


def python(root: Path, code: str, **extra) -> subprocess.CompletedProcess:
    res = subprocess.run([sys.executable, "-c", code], cwd=root, env=env_for(root, **extra),
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    return res


def edit(path: Path, old: str, new: str):
    text = path.read_text()
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new))


def key_of(root: Path, **extra) -> str:
    return python(root, "from simcore import cache; print(cache.active().key)", **extra).stdout.strip()


# ---- the key -------------------------------------------------------------------------------

def test_the_key_follows_code_not_docstrings_or_other_modules(tmp_path):
    root = package_copy(tmp_path / "pkg")
    pkg = root / "simcore"
    compiled = cache.compiled_modules(str(pkg))
    for rel in ("jit.py", "model/pairs.py", "backends/cpu/kernels.py", "backends/cpu/integrate.py",
                "backends/cpu/neighbors.py", "backends/cpu/rows.py", "measure/topology.py"):
        assert rel in compiled, rel
    for rel in ("runs/runner.py", "files/io.py", "cache.py", "cli.py", "model/params.py"):
        assert rel not in compiled, rel
    k0 = cache.source_hash(str(pkg))
    edit(pkg / "model" / "pairs.py", '"""Force on particle i from j:', '"""The force on particle i from j:')
    edit(pkg / "model" / "pairs.py", "    inv_r2 = inv_r * inv_r\n", "    inv_r2 = inv_r * inv_r  # a comment\n")
    edit(pkg / "runs" / "runner.py", "def run_key(", "def run_key_(")
    assert cache.source_hash(str(pkg)) == k0  # docstrings, comments and non-compiling modules
    edit(pkg / "model" / "pairs.py", "inv_r4 = inv_r2 * inv_r2", "inv_r4 = 2.0 * inv_r2 * inv_r2")
    k1 = cache.source_hash(str(pkg))
    assert k1 != k0
    edit(pkg / "jit.py", 'error_model="numpy")\nCPU_FUNC', 'error_model="numpy", fastmath=True)\nCPU_FUNC')
    assert cache.source_hash(str(pkg)) not in (k0, k1)


def test_the_key_holds_numbas_code_generation_settings(tmp_path):
    root = tmp_path
    shutil.copytree(REPO / "simcore", root / "simcore", ignore=shutil.ignore_patterns("__pycache__"))
    plain = key_of(root, SIMCORE_CACHE_DIR=tmp_path / "c")
    assert key_of(root, SIMCORE_CACHE_DIR=tmp_path / "c", NUMBA_OPT=1) != plain
    assert key_of(root, SIMCORE_CACHE_DIR=tmp_path / "c", NUMBA_SLP_VECTORIZE=1) != plain
    assert key_of(root, SIMCORE_CACHE_DIR=tmp_path / "c", NUMBA_NUM_THREADS=1) == plain  # run time only


def test_the_cache_root_follows_the_environment(tmp_path, monkeypatch):
    for name in ("SIMCORE_CACHE_DIR", "NUMBA_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_root() == str(tmp_path / "home" / ".cache" / "simcore")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == str(tmp_path / "xdg" / "simcore")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert cache.cache_root() == str(tmp_path / "numba" / "simcore")
    monkeypatch.setenv("SIMCORE_CACHE_DIR", str(tmp_path / "mine"))
    assert cache.cache_root() == str(tmp_path / "mine")


# ---- private directories -------------------------------------------------------------------------

def test_cache_directories_are_private(tmp_path):
    root = package_copy(tmp_path / "pkg")
    key = key_of(root, SIMCORE_CACHE_DIR=tmp_path / "c")
    for path in (tmp_path / "c", tmp_path / "c" / key):
        assert (path.stat().st_mode & 0o777) == 0o700, path


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o755 | 0o020])
def test_a_cache_others_can_write_is_refused(tmp_path, mode):
    root = package_copy(tmp_path / "pkg")
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, mode)
    code = ("import tempfile; from simcore import cache; from simcore.model import pairs; from simcore.backends.cpu import kernels; c = cache.active(); "
            "print(c.private_fallback, c.path.startswith(tempfile.gettempdir()), "
            "kernels._forces._cache._cache_path.startswith(c.path))")
    res = python(root, code, SIMCORE_CACHE_DIR=shared)
    assert f"not using the compiled-code cache {shared}" in res.stderr and "writable by its group or by others" \
        in res.stderr, res.stderr
    assert res.stdout.split() == ["True", "True", "True"]  # kernels go to a private temporary cache
    assert os.listdir(shared) == []  # nothing loaded from it, nothing written into it


def test_a_cache_of_another_owner_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "c"
    path.mkdir(mode=0o700)
    monkeypatch.setattr(os, "getuid", lambda: os.stat(path).st_uid + 1)
    with pytest.raises(cache.UnsafeCacheDir, match="belongs to uid"):
        cache.check_private(str(path))


# ---- the size bound ----------------------------------------------------------------------------------

def fake_key(root: Path, key: str, size: int, last_used: float):
    path = root / key
    (path / "cpu").mkdir(parents=True, mode=0o700)
    (path / "cpu" / "x.nbc").write_bytes(b"\0" * size)
    (path / cache.META).write_text(json.dumps({"key": key, "last_used": last_used}))
    return path


def test_the_cache_is_pruned_least_recently_used_first_never_one_in_use(tmp_path):
    root = tmp_path / "c"
    now = time.time()
    for k, age in enumerate((50, 40, 30, 20, 10)):
        fake_key(root, f"k{k}", 1000, now - age)
    fd = os.open(root / "k0" / cache.LOCK, os.O_RDWR | os.O_CREAT, 0o600)  # a process using the oldest
    fcntl.flock(fd, fcntl.LOCK_SH)
    try:
        removed = cache.prune(str(root), keep="k1", limit=3500)
    finally:
        os.close(fd)
    assert removed == ["k2", "k3"]  # k0 in use, k1 kept (this version): the next oldest go
    assert sorted(e["key"] for e in cache.entries(str(root))) == ["k0", "k1", "k4"]


def test_simcore_cache_shows_and_clears(tmp_path):
    root = package_copy(tmp_path / "pkg")
    c = tmp_path / "c"
    fake_key(c, "old", 2_000_000, time.time() - 100)
    res = python(root, "from simcore.cli import main; main(['cache'])", SIMCORE_CACHE_DIR=c)
    key = key_of(root, SIMCORE_CACHE_DIR=c)
    assert f"root: {c}" in res.stdout and f"this version's key: {key}" in res.stdout
    assert "old" in res.stdout and "2.0 MB" in res.stdout
    res = python(root, "from simcore.cli import main; main(['cache', '--clear'])", SIMCORE_CACHE_DIR=c)
    assert "removed 2 key directories" in res.stdout, res.stdout
    assert [e["key"] for e in cache.entries(str(c))] == []


# ---- edits take effect (slow: cold compiles) -----------------------------------------------------------

@pytest.fixture(scope="module")
def edited_reference(tmp_path_factory):
    """The stress of the run with the dipole force doubled, compiled with an empty cache."""
    root = package_copy(tmp_path_factory.mktemp("ref"))
    edit(root / "simcore" / "model" / "pairs.py", "inv_r4 = inv_r2 * inv_r2", "inv_r4 = 2.0 * inv_r2 * inv_r2")
    return float(python(root, RUN, SIMCORE_CACHE_DIR=root / "fresh").stdout)


@pytest.mark.slow
@pytest.mark.parametrize("where", ["NUMBA_CACHE_DIR", "default"])
def test_an_edit_of_a_shared_formula_takes_effect_at_the_next_run(tmp_path, edited_reference, where):
    root = package_copy(tmp_path / "pkg")
    extra = {"NUMBA_CACHE_DIR": tmp_path / "numba"} if where == "NUMBA_CACHE_DIR" else \
        {"XDG_CACHE_HOME": tmp_path / "xdg", "HOME": tmp_path}
    before = float(python(root, RUN, **extra).stdout)
    assert float(python(root, RUN, **extra).stdout) == before  # warm: loaded from the cache
    edit(root / "simcore" / "model" / "pairs.py", "inv_r4 = inv_r2 * inv_r2", "inv_r4 = 2.0 * inv_r2 * inv_r2")
    after = float(python(root, RUN, **extra).stdout)
    assert after != before
    assert after == edited_reference
    where_root = Path(extra.get("NUMBA_CACHE_DIR", tmp_path / "xdg")) / "simcore"
    assert len(cache.entries(str(where_root))) == 2  # one key directory per source


@pytest.mark.slow
def test_a_changed_jit_option_takes_effect_at_the_next_run(tmp_path):
    root = package_copy(tmp_path / "pkg")
    extra = {"NUMBA_CACHE_DIR": tmp_path / "numba"}
    code = RUN.replace("print(repr(float(ds.stress[-1])))", "print(ds.attrs['simcore_source_hash'])") + \
        "\nfrom simcore.backends.cpu.kernels import _forces; print(_forces.targetoptions.get('fastmath'))"
    first = python(root, code, **extra).stdout.split()
    edit(root / "simcore" / "jit.py", 'CPU_KERNEL = dict(cache=True,', 'CPU_KERNEL = dict(cache=True, fastmath=True,')
    second = python(root, code, **extra).stdout.split()
    assert first[0] != second[0]  # the run file names the source it ran
    assert first[1] == "None" and second[1] == "True"
    got = python(root, RUN, **extra).stdout  # loaded from the cache the edited options compiled into
    assert got == python(root, RUN, NUMBA_CACHE_DIR=tmp_path / "empty").stdout  # as compiled afresh


@pytest.mark.slow
def test_two_first_runs_at_once_on_an_empty_cache(tmp_path):
    """Two Snakemake jobs start together on an empty cache: both finish, with the same results."""
    wd = tmp_path / "wd"
    wd.mkdir()
    shutil.copy(REPO / "Snakefile", wd / "Snakefile")
    for name in ("workflow", "config"):
        shutil.copytree(REPO / name, wd / name, ignore=shutil.ignore_patterns("__pycache__"))
    # two points with the same physics: checkpoint_every changes nothing in a run
    study = {"study": "twice", "sweep": {"N": [300], "shear_rate": [500.0], "checkpoint_every": [1000, 2000]},
             "fixed": {"t_end": 4.0e-6, "dt": 4.0e-7, "metrics_every": 2, "backend": "cpu"},
             "bench": {"N": [300], "steps": 2, "repeats": 1}}
    (wd / "study.yaml").write_text(yaml.safe_dump(study))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "empty"))
    env.pop("SIMCORE_CACHE_DIR", None)
    res = subprocess.run([sys.executable, "-m", "snakemake", "results/twice/summary.nc", "--cores", "2",
                          "--configfile", "study.yaml"], cwd=wd, env=env, capture_output=True, text=True, timeout=1200)
    assert res.returncode == 0, res.stdout + res.stderr
    import xarray as xr

    runs = sorted((wd / "results" / "twice" / "runs").glob("**/run.nc"))
    assert len(runs) == 2
    a, b = (xr.open_dataset(p) for p in runs)
    for name in ("stress", "c_over_c0", "position", "moment"):
        assert (a[name].values == b[name].values).all(), name
    assert len(cache.entries(str(tmp_path / "empty" / "simcore"))) == 1
