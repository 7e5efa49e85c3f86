"""numba's disk cache of simcore's compiled kernels, keyed on the source it was compiled from.

numba's own cache key covers a function's own file, its signature, the CPU
and its bytecode, but not the files of the functions it calls and inlines
(every pair formula of :mod:`simcore.model.pairs`), nor the JIT flags of
:mod:`simcore.jit`, nor numba's code-generation settings. An edit of a
formula would then be ignored by every kernel that inlines it. So every
compiled simcore function is cached in a directory of its own per *source
key*::

    <root>/<key>/<subpackage>/<numba's index and data files>

The key (:func:`source_key`) is a SHA-256 over

* the normalised source (the syntax tree, docstrings and comments left out)
  of every simcore module that compiles code (it imports numba or
  :mod:`simcore.jit`; :func:`compiled_modules`), ``jit.py`` among them;
* the numba, llvmlite and Python versions;
* numba's code-generation settings as numba resolved them
  (:data:`CODEGEN_SETTINGS`: ``NUMBA_OPT``, the vectorisers, the CPU name and
  features, bounds checking, debug info, SVML).

A docstring or comment edit keeps the key (numba then recompiles only that
file's own functions); any code edit of a compiling module, a new numba or
another ``NUMBA_OPT`` gives a new directory and a cold compile.

The root is ``$SIMCORE_CACHE_DIR`` if set, else ``$NUMBA_CACHE_DIR/simcore``
if ``NUMBA_CACHE_DIR`` is set (cluster users point it off their home quota),
else ``$XDG_CACHE_HOME/simcore`` (default ``~/.cache/simcore``).

Safety: numba's cache files are pickles plus machine code, so whoever can
write the directory can run code as the user. The root and every key
directory are created private (mode 0700); a directory that is group- or
world-writable or owned by someone else is refused with a message on
stderr, and the process compiles into a private temporary directory instead.

Size: the key directories are kept under ``$SIMCORE_CACHE_MAX_MB`` (default
500 MB) in all, least recently used first; a directory in use by a running
process (a shared lock on its ``.lock`` file, held for the process's
lifetime) is never removed. Two processes that start together on an empty
cache both compile and both write; numba writes each cache file through a
temporary file and a rename, so neither reads a half-written one.
"""

from __future__ import annotations

import ast
import atexit
import fcntl
import hashlib
import json
import os
import shutil
import stat
import sys
import tempfile
import time

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
CODEGEN_SETTINGS = ("OPT", "LOOP_VECTORIZE", "SLP_VECTORIZE", "ENABLE_AVX", "CPU_NAME", "CPU_FEATURES",
                    "BOUNDSCHECK", "DEBUGINFO_DEFAULT", "DISABLE_INTEL_SVML")
DEFAULT_MAX_MB = 500.0
META = "simcore-cache.json"
LOCK = ".lock"

_active = None  # the Cache of this process, made by activate()


# ---- the key -------------------------------------------------------------------------------

COMPILERS = {"cpu_kernel", "cpu_func", "cpu_inline", "shared", "njit", "jit", "intrinsic", "overload", "register_jitable",
             "vectorize", "guvectorize", "kernel", "device"}
MEMO = ".source-memo.json"


def _analyse(text: str, path: str) -> tuple:
    """(compiles, normalised source) of one module's text.

    A module compiles code when it decorates a function with, or calls, one of
    :data:`COMPILERS` (simcore.jit's helpers, numba's njit/jit/intrinsic,
    cuda.jit, the CUDA helpers of simcore.backends.cuda.device). The normalised source
    is its syntax tree without docstrings (comments never reach it).
    """
    tree = ast.parse(text, path)
    compiles = False
    for node in ast.walk(tree):
        names = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names = [d.func if isinstance(d, ast.Call) else d for d in node.decorator_list]
        elif isinstance(node, ast.Call):
            names = [node.func]
        for d in names:
            name = d.id if isinstance(d, ast.Name) else d.attr if isinstance(d, ast.Attribute) else ""
            if name in COMPILERS:
                compiles = True
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return compiles, ast.dump(tree, annotate_fields=False)


def _package_files(package_dir: str) -> list:
    out = []
    for folder, dirs, files in os.walk(package_dir):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        out += [os.path.join(folder, f) for f in sorted(files) if f.endswith(".py")]
    return sorted(out)


def _digests(package_dir: str, memo_path: str | None = None) -> dict:
    """{relative path: (compiles, SHA-256 of the normalised source)} of every module.

    The syntax trees cost about 0.3 s for the package; the results are kept in
    ``memo_path`` (JSON, keyed by the SHA-256 of each file's bytes), so that
    only changed files are parsed again.
    """
    memo = {}
    if memo_path:
        try:
            with open(memo_path) as fh:
                memo = json.load(fh)
        except (OSError, ValueError):
            memo = {}
    out, changed, current = {}, False, {}
    for path in _package_files(package_dir):
        with open(path, "rb") as fh:
            raw = fh.read()
        rel = os.path.relpath(path, package_dir).replace(os.sep, "/")
        h = hashlib.sha256(raw).hexdigest()
        got = memo.get(h)
        if not (isinstance(got, list) and len(got) == 2):
            compiles, text = _analyse(raw.decode("utf-8"), path)
            got = [bool(compiles), hashlib.sha256(text.encode()).hexdigest()]
            changed = True
        current[h] = got
        out[rel] = (bool(got[0]), str(got[1]))
    if memo_path and changed:
        try:
            tmp = f"{memo_path}.{os.getpid()}"
            keep = dict(memo, **current) if len(memo) < 1000 else current  # bounded
            with open(tmp, "w") as fh:
                json.dump(keep, fh)
            os.replace(tmp, memo_path)
        except OSError:
            pass
    return out


def compiled_modules(package_dir: str = PACKAGE_DIR, memo_path: str | None = None) -> list:
    """Relative paths (sorted) of the package's modules that compile code (see :func:`_analyse`),
    ``jit.py`` always among them."""
    return sorted(rel for rel, (compiles, _) in _digests(package_dir, memo_path).items()
                  if compiles or rel == "jit.py")


def source_hash(package_dir: str = PACKAGE_DIR, memo_path: str | None = None) -> str:
    """SHA-256 (hex) of the normalised source of the compiling modules: what the kernels compute."""
    h = hashlib.sha256()
    for rel, (compiles, digest) in sorted(_digests(package_dir, memo_path).items()):
        if compiles or rel == "jit.py":
            h.update(f"{rel}\0{digest}\0".encode())
    return h.hexdigest()


def package_hash(package_dir: str = PACKAGE_DIR, memo_path: str | None = None) -> str:
    """SHA-256 (hex) of the normalised source of every simcore module, compiling or not:
    what a run's numbers can depend on in simcore (docstrings and comments left out)."""
    h = hashlib.sha256()
    for rel, (_, digest) in sorted(_digests(package_dir, memo_path).items()):
        h.update(f"{rel}\0{digest}\0".encode())
    return h.hexdigest()


def build_hash(package_dir: str = PACKAGE_DIR, memo_path: str | None = None) -> str:
    """The build a run's bits come from (SHA-256 hex): :func:`package_hash` and numba's
    code-generation settings and versions (:func:`codegen_settings`: the CPU among them).

    A checkpoint or run file of another build is continued only after a replay
    (:mod:`simcore.runs.replay`) reproduces its last stored interval bit for bit.
    """
    blob = json.dumps([package_hash(package_dir, memo_path), codegen_settings(), host_cpu()], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def host_cpu() -> str:
    """The CPU that LLVM compiles for on this host (``znver3``, ...), unless NUMBA_CPU_NAME says otherwise."""
    import llvmlite.binding as llvm

    return str(llvm.get_host_cpu_name())


def codegen_settings() -> dict:
    """numba's resolved code-generation settings (:data:`CODEGEN_SETTINGS`) and the versions."""
    import llvmlite
    import numba
    from numba.core import config

    out = {name: repr(getattr(config, name, None)) for name in CODEGEN_SETTINGS}
    out.update(numba=numba.__version__, llvmlite=llvmlite.__version__, python=sys.version.split()[0])
    return out


def source_key(package_dir: str = PACKAGE_DIR, memo_path: str | None = None) -> str:
    """The cache key: the source hash and the code-generation settings, hashed (20 hex digits)."""
    blob = json.dumps([source_hash(package_dir, memo_path), codegen_settings()], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


# ---- the directories -------------------------------------------------------------------------

def cache_root() -> str:
    """Where the key directories live (see the module docstring)."""
    if os.environ.get("SIMCORE_CACHE_DIR"):
        return os.path.abspath(os.environ["SIMCORE_CACHE_DIR"])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.path.join(os.path.abspath(os.environ["NUMBA_CACHE_DIR"]), "simcore")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(os.path.abspath(base), "simcore")


def max_bytes() -> float:
    raw = os.environ.get("SIMCORE_CACHE_MAX_MB", "")
    try:
        mb = float(raw) if raw else DEFAULT_MAX_MB
    except ValueError:
        mb = DEFAULT_MAX_MB
    return max(mb, 0.0) * 1e6


class UnsafeCacheDir(Exception):
    """A cache directory that others could write (or that is not the user's)."""


def check_private(path: str) -> None:
    """Raise :class:`UnsafeCacheDir` unless ``path`` is a directory owned by this user that
    neither group nor others may write; its parent, if others may write it, must be sticky
    (as /tmp is), so that nobody else can replace ``path``."""
    st = os.lstat(path)
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        raise UnsafeCacheDir(f"{path} is not a plain directory")
    if st.st_uid != os.getuid():
        raise UnsafeCacheDir(f"{path} belongs to uid {st.st_uid}, not to this user (uid {os.getuid()})")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise UnsafeCacheDir(f"{path} is writable by its group or by others (mode {stat.S_IMODE(st.st_mode):o}); "
                             f"fix: chmod go-w {path}")
    parent = os.lstat(os.path.dirname(path))
    if parent.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and not parent.st_mode & stat.S_ISVTX:
        raise UnsafeCacheDir(f"its parent {os.path.dirname(path)} is writable by others and not sticky: "
                             "anyone could replace the cache; set SIMCORE_CACHE_DIR to a private place")


def make_private_dir(path: str) -> None:
    """Create ``path`` (and missing parents) with mode 0700, then :func:`check_private` it."""
    if not os.path.isdir(path):
        os.makedirs(path, mode=0o700, exist_ok=True)
    check_private(path)


def dir_bytes(path: str) -> int:
    total = 0
    for folder, _, files in os.walk(path):
        for name in files:
            try:
                total += os.lstat(os.path.join(folder, name)).st_size
            except OSError:
                pass
    return total


class Cache:
    """The key directory this process compiles into and loads from.

    ``path``: the directory; ``key``; ``private_fallback``: True when the
    configured root was refused and a temporary private directory is used.
    """

    def __init__(self, root: str):
        self.root = root
        self.private_fallback = False
        self._lock_fd = None
        try:
            make_private_dir(root)
            memo = os.path.join(root, MEMO)
        except (UnsafeCacheDir, OSError):
            memo = None
        self.source_hash = source_hash(memo_path=memo)
        self.key = source_key(memo_path=memo)
        self.build_hash = build_hash(memo_path=memo)
        try:
            make_private_dir(root)
            path = os.path.join(root, self.key)
            new = not os.path.isdir(path)
            make_private_dir(path)
        except (UnsafeCacheDir, OSError) as e:
            print(f"simcore: not using the compiled-code cache {root}: {e}; compiling into a private "
                  "temporary cache for this process", file=sys.stderr)
            path = tempfile.mkdtemp(prefix="simcore-numba-")
            atexit.register(shutil.rmtree, path, True)
            self.private_fallback, new = True, False
        self.path = path
        self._hold()
        self._write_meta()
        if new:
            prune(self.root, keep=self.key)

    def _hold(self):
        """A shared lock on the key directory's .lock for this process's lifetime (in use)."""
        try:
            fd = os.open(os.path.join(self.path, LOCK), os.O_RDWR | os.O_CREAT, 0o600)
            fcntl.flock(fd, fcntl.LOCK_SH)
            self._lock_fd = fd
        except OSError:
            pass

    def _write_meta(self):
        from ._version import NUMERICS_ID, __version__

        meta = {"key": self.key, "source_hash": self.source_hash, "simcore_version": __version__,
                "numerics_id": NUMERICS_ID, "codegen": codegen_settings(), "last_used": time.time()}
        tmp = os.path.join(self.path, f".{META}.{os.getpid()}")
        try:
            with open(tmp, "w") as fh:
                json.dump(meta, fh, indent=1, sort_keys=True)
            os.replace(tmp, os.path.join(self.path, META))
        except OSError:
            pass

    def release(self):
        """Give up this process's hold on its key directory (before clearing the cache)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def subdir(self, py_file: str) -> str:
        """The directory of one source file's cache entries (its subpackage's name)."""
        rel = os.path.relpath(os.path.dirname(os.path.abspath(py_file)), PACKAGE_DIR)
        return os.path.join(self.path, "simcore" if rel == "." else rel.replace(os.sep, "."))


def entries(root: str | None = None) -> list:
    """[{key, path, bytes, last_used, in_use, simcore_version, numerics_id}] of the root's key
    directories, least recently used first."""
    root = cache_root() if root is None else root
    out = []
    if not os.path.isdir(root):
        return out
    for name in sorted(os.listdir(root)):
        path = os.path.join(root, name)
        if name.startswith(".") or not os.path.isdir(path):
            continue
        meta = {}
        try:
            with open(os.path.join(path, META)) as fh:
                meta = json.load(fh)
        except (OSError, ValueError):
            pass
        out.append({"key": name, "path": path, "bytes": dir_bytes(path),
                    "last_used": float(meta.get("last_used", os.path.getmtime(path))),
                    "in_use": _in_use(path), "simcore_version": meta.get("simcore_version", "?"),
                    "numerics_id": meta.get("numerics_id", "?")})
    return sorted(out, key=lambda e: e["last_used"])


def _try_lock(path: str) -> tuple:
    """(fd, in_use): the directory's lock taken exclusively without waiting, as an open fd;
    or fd None, with in_use True when a process holds the lock (False when the lock file
    cannot be opened)."""
    try:
        fd = os.open(os.path.join(path, LOCK), os.O_RDWR | os.O_CREAT, 0o600)
    except OSError:
        return None, False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None, True
    return fd, False


def _in_use(path: str) -> bool:
    """True when a process holds the directory's lock (it has loaded or compiles into it)."""
    fd, in_use = _try_lock(path)
    if fd is not None:
        os.close(fd)
    return in_use


def remove(path: str) -> bool:
    """Remove a key directory unless it is in use; True when removed.

    The exclusive lock taken for the check is held while the directory is
    renamed aside, so no process can start using it in between.
    """
    fd, _ = _try_lock(path)
    if fd is None:
        return False
    try:
        trash = os.path.join(os.path.dirname(path), f".trash-{os.path.basename(path)}-{os.getpid()}")
        os.rename(path, trash)
    except OSError:
        os.close(fd)
        return False
    os.close(fd)
    shutil.rmtree(trash, ignore_errors=True)
    return True


def prune(root: str, keep: str | None = None, limit: float | None = None) -> list:
    """Remove least recently used key directories until the root holds at most ``limit``
    bytes (default :func:`max_bytes`); never ``keep`` nor one in use. Returns the removed keys."""
    limit = max_bytes() if limit is None else limit
    found = entries(root)
    total = sum(e["bytes"] for e in found)
    removed = []
    for e in found:
        if total <= limit:
            break
        if e["key"] == keep or e["in_use"]:
            continue
        if remove(e["path"]):
            total -= e["bytes"]
            removed.append(e["key"])
    return removed


# ---- numba's side ----------------------------------------------------------------------------

def _locator_class():
    from numba.core import caching

    class SourceKeyedLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        """numba cache locator for simcore's own files: the active key directory."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = _active.subdir(py_file)

        def get_cache_path(self):
            return self._cache_path

        def ensure_cache_path(self):
            os.makedirs(self._cache_path, mode=0o700, exist_ok=True)
            tempfile.TemporaryFile(dir=self._cache_path).close()

        @classmethod
        def from_function(cls, py_func, py_file):
            path = os.path.abspath(py_file)
            if _active is None or not path.startswith(PACKAGE_DIR + os.sep):
                return None
            return super().from_function(py_func, py_file)

    return SourceKeyedLocator


def activate() -> Cache:
    """Compute the key, open (or create) its directory and put simcore's locator first in
    numba's list; idempotent. Called by :mod:`simcore.jit` before any kernel is defined."""
    global _active
    if _active is not None:
        return _active
    from numba.core import caching

    _active = Cache(cache_root())
    locators = caching.CacheImpl._locator_classes
    if not any(getattr(c, "__name__", "") == "SourceKeyedLocator" for c in locators):
        locators.insert(0, _locator_class())
    return _active


def active() -> Cache:
    """The active :class:`Cache` (activating it if needed)."""
    return activate()


# ---- `simcore cache` ----------------------------------------------------------------------------

def describe() -> str:
    """Text for ``simcore cache``: the root, its size and limit, every key directory."""
    this = active()
    root, key = this.root, this.key
    found = entries(root)
    lines = [f"root: {root}" + (" (refused; this process uses a private temporary cache)" if this.private_fallback else ""),
             f"this version's key: {key} (source hash {this.source_hash[:16]})",
             f"size: {sum(e['bytes'] for e in found) / 1e6:.1f} MB in {len(found)} key director"
             f"{'y' if len(found) == 1 else 'ies'} (limit {max_bytes() / 1e6:.0f} MB: SIMCORE_CACHE_MAX_MB)"]
    for e in reversed(found):
        flags = [f for f, on in (("this version", e["key"] == key), ("in use", e["in_use"])) if on]
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(e["last_used"]))
        lines.append(f"  {e['key']}  {e['bytes'] / 1e6:7.1f} MB  last used {when}  simcore "
                     f"{e['simcore_version']} numerics {e['numerics_id']}" + (f"  ({', '.join(flags)})" if flags else ""))
    return "\n".join(lines)


def clear() -> tuple:
    """Remove every key directory not in use: (removed keys, kept keys in use)."""
    if _active is not None:
        _active.release()
    removed, kept = [], []
    for e in entries(cache_root()):
        (removed if remove(e["path"]) else kept).append(e["key"])
    return removed, kept
