"""Checkpoints as data: everything a run needs to continue, as plain arrays, never code.

A checkpoint is a NumPy ``.npz`` archive (a zip of ``.npy`` arrays) read
with ``allow_pickle=False``: loading one parses array headers and copies
bytes, and nothing in it can run. It holds

* ``format`` ("simcore-checkpoint"), ``format_version`` (:data:`FORMAT_VERSION`);
* ``key``: the run's key (config without ``t_end`` and ``checkpoint_every``,
  initial state and numerics id), ``numerics_id``, ``backend`` and
  ``precision``, ``step``;
* ``builds.hash``, ``builds.step``, ``builds.version``: every build
  (:func:`simcore.cache.build_hash`) that computed part of the run, with the
  step at which it took over and its simcore version; the last one wrote
  the file;
* ``backend.*``: the backend's state (positions, pinning, permutation,
  warm-start moments, the neighbour list's reference positions, the held
  multirate far field), nested keys joined by dots; an absent key is None;
* ``replay.step`` and ``replay.backend.*``: the backend's state at an earlier
  step (the run's last sample step before ``step``), from which another
  build replays the interval up to ``step`` before it continues the run
  (:mod:`simcore.runs.replay`); absent when the run has no such step yet;
* ``samples.step`` and ``samples.<metric>``: the measurements so far;
* ``frames.step``, ``frames.position`` [m], ``frames.moment`` [A m2],
  ``frames.pinned``, ``frames.chain_count``, ``frames.chain_particles``:
  the snapshots so far;
* ``checksum``: SHA-256 over every other entry's name, dtype, shape and bytes.

A file that is not such an archive is refused with the reason: a pickle
(the checkpoints of simcore 0.1, which could run code when loaded) is named
as such and never unpickled; a damaged archive, a wrong checksum or another
format version is reported. :mod:`simcore.runs.runner` then starts afresh.
"""

from __future__ import annotations

import hashlib
import io
import os
import zipfile

import numpy as np

from ..files.atomic import atomic_output

FORMAT = "simcore-checkpoint"
FORMAT_VERSION = 4
ZIP_MAGIC = b"PK\x03\x04"


# ---- nested state <-> flat arrays ------------------------------------------------------------

def _flatten(prefix: str, tree, out: dict) -> None:
    for name, value in tree.items():
        if "." in name:
            raise ValueError(f"checkpoint key {name!r} may not contain a dot")
        key = f"{prefix}.{name}"
        if value is None:
            continue
        if isinstance(value, dict):
            _flatten(key, value, out)
            out[f"{key}.__dict__"] = np.array(True)  # an empty dict still comes back
        else:
            arr = np.asarray(value)
            if arr.dtype.hasobject:
                raise TypeError(f"checkpoint entry {key} is not a plain array ({arr.dtype})")
            out[key] = arr


def _unflatten(prefix: str, flat: dict) -> dict:
    tree: dict = {}
    for key, value in flat.items():
        if not key.startswith(prefix + "."):
            continue
        parts = key[len(prefix) + 1:].split(".")
        node = tree
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        if parts[-1] != "__dict__":
            node[parts[-1]] = value
    return tree


def pack(state: dict) -> dict:
    """The arrays of a checkpoint from the runner's ``state``: {key, numerics_id, step,
    backend_name, precision, builds [(build hash, step, version)], backend (dict), replay
    (None or {step, backend}), samples [(step, {metric: scalar})], frames [(step, pos, mom,
    pin, chain_count, chain_particles)]}."""
    out = {
        "format": np.array(FORMAT), "format_version": np.array(FORMAT_VERSION, np.int64),
        "key": np.array(state["key"]), "numerics_id": np.array(state["numerics_id"]),
        "step": np.array(state["step"], np.int64),
        "backend": np.array(state["backend_name"]), "precision": np.array(state["precision"]),
        "builds.hash": np.array([b[0] for b in state["builds"]], dtype="U64"),
        "builds.step": np.array([b[1] for b in state["builds"]], np.int64),
        "builds.version": np.array([b[2] for b in state["builds"]], dtype="U32"),
    }
    _flatten("backend", state["backend"], out)
    if state.get("replay") is not None:
        out["replay.step"] = np.array(state["replay"]["step"], np.int64)
        _flatten("replay.backend", state["replay"]["backend"], out)
    samples = state["samples"]
    out["samples.step"] = np.array([s for s, _ in samples], np.int64)
    names = list(samples[0][1]) if samples else []
    out["samples.names"] = np.array(names, dtype="U64") if names else np.zeros(0, "U64")
    for name in names:
        values = [m[name] for _, m in samples]
        kind = np.int64 if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values) \
            else np.float64
        out[f"samples.{name}"] = np.array(values, kind)
    frames = state["frames"]
    out["frames.step"] = np.array([f[0] for f in frames], np.int64)
    if frames:
        out["frames.position"] = np.stack([np.asarray(f[1], np.float64) for f in frames])
        out["frames.moment"] = np.stack([np.asarray(f[2], np.float64) for f in frames])
        out["frames.pinned"] = np.stack([np.asarray(f[3], np.int8) for f in frames])
        out["frames.chain_count"] = np.stack([np.asarray(f[4], np.int64) for f in frames])
        out["frames.chain_particles"] = np.stack([np.asarray(f[5], np.int64) for f in frames])
    out["checksum"] = np.array(checksum(out))
    return out


def unpack(arrays: dict) -> dict:
    """The runner's state from a checkpoint's arrays (inverse of :func:`pack`)."""
    backend = _unflatten("backend", arrays)
    replay = None
    if "replay.step" in arrays:
        replay = {"step": int(arrays["replay.step"]), "backend": _unflatten("replay.backend", arrays)}
    builds = [(str(h), int(k), str(v)) for h, k, v in
              zip(arrays["builds.hash"], arrays["builds.step"], arrays["builds.version"])]
    steps = arrays["samples.step"]
    names = [str(n) for n in arrays["samples.names"]]
    samples = []
    for k, step in enumerate(steps):
        m = {}
        for name in names:
            v = arrays[f"samples.{name}"][k]
            m[name] = int(v) if arrays[f"samples.{name}"].dtype.kind in "iu" else float(v)
        samples.append((int(step), m))
    frames = []
    for k, step in enumerate(arrays["frames.step"]):
        frames.append((int(step), arrays["frames.position"][k].copy(), arrays["frames.moment"][k].copy(),
                       arrays["frames.pinned"][k].copy(), arrays["frames.chain_count"][k].copy(),
                       arrays["frames.chain_particles"][k].copy()))
    return {"key": str(arrays["key"]), "numerics_id": str(arrays["numerics_id"]), "step": int(arrays["step"]),
            "backend_name": str(arrays["backend"]), "precision": str(arrays["precision"]), "builds": builds,
            "backend": backend, "replay": replay, "samples": samples, "frames": frames}


def checksum(arrays: dict) -> str:
    """SHA-256 (hex) over the name, dtype, shape and bytes of every entry but ``checksum``."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == "checksum":
            continue
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


# ---- files ---------------------------------------------------------------------------------------

def save(path: str, state: dict) -> None:
    """Write the checkpoint of ``state`` (see :func:`pack`) to ``path`` through
    :func:`simcore.files.atomic.atomic_output`: a killed write leaves the previous checkpoint."""
    arrays = pack(state)
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def read_arrays(path: str) -> tuple:
    """(arrays, why not): the checked arrays of the checkpoint at ``path`` and "", or None and
    the reason the file is not a usable checkpoint ("" when there is no file). Runs no code."""
    if not os.path.exists(path):
        return None, ""
    try:
        with open(path, "rb") as fh:
            return parse(fh)
    except OSError as e:
        return None, f"it cannot be read ({e.strerror or e})"


def to_bytes(state: dict) -> bytes:
    """The checkpoint of ``state`` as the bytes of an .npz archive, its integer arrays compressed.

    Integers (indices, the neighbour lists, pinning) shrink several times under
    deflate; floating-point state barely does, and compressing it took 10 s of a
    2-step run at N = 10^6, so it is stored as it is. ``numpy.load`` reads both.
    """
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", allowZip64=True) as zf:
        for name, value in pack(state).items():
            a = np.asanyarray(value)
            member = io.BytesIO()
            np.lib.format.write_array(member, a, allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            deflate = a.dtype.kind in "biu" and a.nbytes > 1024
            zf.writestr(info, member.getvalue(), compress_type=zipfile.ZIP_DEFLATED if deflate else zipfile.ZIP_STORED,
                        compresslevel=1 if deflate else None)
    return buf.getvalue()


def from_bytes(data: bytes) -> tuple:
    """(arrays, why not) of a checkpoint held in memory (see :func:`parse`)."""
    return parse(io.BytesIO(bytes(data)))


def parse(fh) -> tuple:
    """(arrays, why not) of the checkpoint in the binary file object ``fh``: a pickle is
    named and never unpickled; anything but a complete archive of this format with a
    matching checksum is refused with the reason."""
    head = fh.read(4)
    fh.seek(0)
    if head[:1] == b"\x80":
        return None, ("it is a pickle (a checkpoint of simcore 0.1, or a file made to look like one); "
                      "pickles can run code when loaded, so it was not read")
    if head != ZIP_MAGIC:
        return None, "it is not a simcore checkpoint (not an .npz archive)"
    try:
        with np.load(fh, allow_pickle=False) as z:
            arrays = {name: z[name] for name in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as e:
        return None, f"it cannot be read ({type(e).__name__}: {e})"
    if str(arrays.get("format", "")) != FORMAT:
        return None, "it is not a simcore checkpoint (no format marker)"
    version = int(arrays["format_version"]) if "format_version" in arrays else -1
    if version != FORMAT_VERSION:
        return None, f"it has checkpoint format {version}, this simcore reads {FORMAT_VERSION}"
    if "checksum" not in arrays or str(arrays["checksum"]) != checksum(arrays):
        return None, "its checksum does not match its contents (a damaged or edited file)"
    return arrays, ""


def load(path: str) -> tuple:
    """(state, why not): the runner's state of the checkpoint at ``path`` and "", or None and
    the reason it cannot be used ("" when there is no file). See :func:`read_arrays`."""
    arrays, why = read_arrays(path)
    if arrays is None:
        return None, why
    try:
        return unpack(arrays), ""
    except (KeyError, IndexError, ValueError) as e:
        return None, f"it is incomplete ({type(e).__name__}: {e})"
