"""Run a command on GPUs of its own: take free device slots, set CUDA_VISIBLE_DEVICES, exec.

    python workflow/scripts/gpu_slot.py --devices D --need K -- COMMAND ...

Snakemake's ``gpu`` resource (``resources: gpu: D`` in a profile, ``gpu: K``
per job) bounds how many GPUs the running jobs hold together, but does not
say which: every job would land on device 0. Here each of the D devices is
a slot, a lock file ``gpu-<slot>.lock`` in ``$SIMCORE_GPU_LOCK_DIR`` (default:
the system's temporary folder, so that every workflow on the machine
shares them). The job takes K free slots with non-blocking ``flock`` (waiting
while none is free), sets CUDA_VISIBLE_DEVICES to their devices and execs
the command; the locks belong to the open files, which the command inherits,
so they are released when the command ends, however it ends.

In-process (a Snakemake ``script`` job, the simulate rule): :func:`claim`
takes the slots and sets CUDA_VISIBLE_DEVICES in the job's own environment
before it touches a GPU; the slots are held while the returned files stay
open, i.e. until the job's process ends.

Slot k is device k, or the k-th entry of CUDA_VISIBLE_DEVICES when the
caller already restricts the devices. With ``--devices 0`` or ``--need 0``
(no gpu resource, or a SLURM job, where SLURM sets CUDA_VISIBLE_DEVICES)
the command runs unchanged.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import sys
import tempfile
import time


def device_ids(n_devices: int, visible: str | None) -> list[str]:
    """Device id of each slot: the caller's CUDA_VISIBLE_DEVICES entries, or 0..n-1."""
    if visible:
        ids = [d.strip() for d in visible.split(",") if d.strip()]
        if len(ids) < n_devices:
            raise SystemExit(f"gpu_slot: --devices {n_devices} but CUDA_VISIBLE_DEVICES={visible!r} lists {len(ids)}")
        return ids[:n_devices]
    return [str(k) for k in range(n_devices)]


def take_slots(n_devices: int, need: int, lock_dir: str, poll: float = 0.2, timeout: float | None = None):
    """Lock ``need`` free slots of ``n_devices``; returns [(slot, open file)], waiting while too few are free."""
    if need > n_devices:
        raise SystemExit(f"gpu_slot: a job needs {need} GPUs, the machine has {n_devices}")
    os.makedirs(lock_dir, exist_ok=True)
    start = time.monotonic()
    while True:
        held = []
        for slot in range(n_devices):
            fh = open(os.path.join(lock_dir, f"gpu-{slot}.lock"), "a")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                fh.close()
                continue
            held.append((slot, fh))
            if len(held) == need:
                return held
        for _, fh in held:  # too few free: give them back, so that jobs never deadlock
            fh.close()
        if timeout is not None and time.monotonic() - start > timeout:
            raise SystemExit(f"gpu_slot: no {need} free GPU slots of {n_devices} after {timeout} s")
        time.sleep(poll)


def claim(n_devices: int, need: int):
    """Take ``need`` of the ``n_devices`` slots and set os.environ's CUDA_VISIBLE_DEVICES to
    their devices; returns [(slot, open file)], which hold the slots while open.
    With ``n_devices`` or ``need`` 0, nothing is taken or changed (returns [])."""
    if n_devices <= 0 or need <= 0:
        return []
    ids = device_ids(n_devices, os.environ.get("CUDA_VISIBLE_DEVICES"))
    lock_dir = os.environ.get("SIMCORE_GPU_LOCK_DIR", os.path.join(tempfile.gettempdir(), "simcore-gpu-slots"))
    held = take_slots(n_devices, need, lock_dir)
    os.environ["CUDA_VISIBLE_DEVICES"] = ",".join(ids[slot] for slot, _ in held)
    print(f"gpu_slot: CUDA_VISIBLE_DEVICES={os.environ['CUDA_VISIBLE_DEVICES']}", file=sys.stderr)
    return held


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--devices", type=int, required=True, help="GPUs of the machine (Snakemake's global gpu resource)")
    ap.add_argument("--need", type=int, required=True, help="GPUs of this job (its gpu resource)")
    ap.add_argument("command", nargs=argparse.REMAINDER)
    args = ap.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        ap.error("no command given")
    held = claim(args.devices, args.need)  # kept open: the command inherits the locks
    for _, fh in held:
        os.set_inheritable(fh.fileno(), True)
    os.execvp(command[0], command)
    return 127  # not reached


if __name__ == "__main__":
    sys.exit(main())
