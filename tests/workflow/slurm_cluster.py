"""A one-node SLURM cluster on this machine, for tests/workflow/test_slurm.py.

Debian's packages (slurmctld, slurmd, slurm-client, munge) are installed
with apt-get when absent (root only). munged, slurmctld and slurmd run on
localhost with a slurm.conf in a temporary folder (no cgroups, no
accounting database) and are stopped by the pids this harness started.
Clients find the cluster through ``SLURM_CONF`` in :attr:`LocalSlurm.env`
and, because Snakemake's job-step plugin removes every ``SLURM_*`` variable
but the job's identity before its inner ``srun``, at the default place
/etc/slurm/slurm.conf too: a file already there is moved aside while the
cluster runs and put back by :meth:`LocalSlurm.stop`.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

PACKAGES = ("slurmctld", "slurmd", "slurm-client", "munge")
COMMANDS = ("/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/sbin/munged", "sbatch", "squeue", "sinfo")
MUNGE_PID = Path("/run/munge/munged.pid")
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")

SLURM_CONF = """\
ClusterName=localcluster
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MinJobAge=3600
MpiDefault=none
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=300, **kw)


def ensure_packages() -> None:
    """Install the SLURM and munge packages when a command is missing (needs root)."""
    if all(shutil.which(c) for c in COMMANDS):
        return
    if os.geteuid() != 0:
        raise RuntimeError(f"SLURM is not installed and installing it needs root: apt-get install {' '.join(PACKAGES)}")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    run(["apt-get", "update"], env=env)
    run(["apt-get", "install", "-y", "--no-install-recommends", *PACKAGES], env=env)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _read_pid(path: Path, timeout=30.0) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and path.read_text().strip():
            return int(path.read_text().split()[0])
        time.sleep(0.2)
    raise RuntimeError(f"no pid file {path} after {timeout} s")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalSlurm:
    """Start with :meth:`start`, stop with :meth:`stop` (or use as a context manager)."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.pids: dict[str, int] = {}
        self.env = dict(os.environ)
        self._moved_conf: Path | None = None
        self._wrote_conf = False

    def start(self) -> "LocalSlurm":
        ensure_packages()
        if os.geteuid() != 0:
            raise RuntimeError("the one-node cluster runs slurmd as root")
        for sub in ("state", "spool"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        self._start_munge()
        host = socket.gethostname().split(".")[0]
        memory = int(re.search(r"RealMemory=(\d+)", run(["/usr/sbin/slurmd", "-C"]).stdout).group(1))
        conf = self.root / "slurm.conf"
        conf.write_text(SLURM_CONF.format(host=host, root=self.root, cpus=os.cpu_count(), memory=memory,
                                          ctld_port=_free_port(), d_port=_free_port()))
        self.env["SLURM_CONF"] = str(conf)
        self._install_conf(conf)
        run(["/usr/sbin/slurmctld", "-f", str(conf)], env=self.env)
        self.pids["slurmctld"] = _read_pid(self.root / "slurmctld.pid")
        run(["/usr/sbin/slurmd", "-f", str(conf)], env=self.env)
        self.pids["slurmd"] = _read_pid(self.root / "slurmd.pid")
        self._wait_idle(host)
        return self

    def _install_conf(self, conf: Path) -> None:
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
            self._moved_conf = self.root / "slurm.conf.system"
            shutil.move(str(SYSTEM_CONF), self._moved_conf)
        shutil.copy(conf, SYSTEM_CONF)
        self._wrote_conf = True

    def _restore_conf(self) -> None:
        if self._wrote_conf:
            SYSTEM_CONF.unlink(missing_ok=True)
            self._wrote_conf = False
        if self._moved_conf is not None:
            shutil.move(str(self._moved_conf), SYSTEM_CONF)
            self._moved_conf = None

    def _start_munge(self) -> None:
        if MUNGE_PID.exists() and _alive(_read_pid(MUNGE_PID)):
            return  # a munged that this harness did not start: use it, leave it running
        MUNGE_PID.parent.mkdir(parents=True, exist_ok=True)
        shutil.chown(MUNGE_PID.parent, "munge", "munge")
        run(["runuser", "-u", "munge", "--", "/usr/sbin/munged"])
        self.pids["munged"] = _read_pid(MUNGE_PID)

    def _wait_idle(self, host: str, timeout=60.0) -> None:
        end = time.monotonic() + timeout
        state = ""
        while time.monotonic() < end:
            res = subprocess.run(["sinfo", "-h", "-n", host, "-o", "%T"], capture_output=True, text=True, env=self.env)
            state = res.stdout.strip()
            if state == "idle":
                return
            time.sleep(0.5)
        raise RuntimeError(f"node {host} not idle after {timeout} s (state {state!r}); see {self.root}/slurmctld.log")

    def stop(self) -> None:
        """Cancel what is left in the queue, then stop the daemons this harness started, by pid."""
        if "slurmctld" in self.pids:
            subprocess.run(["scancel", "--user", "root"], capture_output=True, env=self.env, timeout=30)
        for name in ("slurmd", "slurmctld", "munged"):
            pid = self.pids.pop(name, None)
            if pid is None or not _alive(pid):
                continue
            os.kill(pid, signal.SIGTERM)
            end = time.monotonic() + 30
            while _alive(pid) and time.monotonic() < end:
                time.sleep(0.2)
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        self._restore_conf()

    def __enter__(self):
        try:
            return self.start()
        except BaseException:
            self.stop()  # whatever did start
            raise

    def __exit__(self, *exc):
        self.stop()
