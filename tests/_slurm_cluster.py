"""A single-node SLURM cluster on localhost for the SLURM backend's tests (Debian's slurm-wlm and munge).

`start` writes a munge key and a ``slurm.conf`` into a temporary directory (its own ports, node name
and cluster name, so two test sessions on one machine do not meet), starts ``munged``,
``slurmctld`` and ``slurmd`` in the foreground as children of this process, and waits until the
node is idle; `Cluster.stop` cancels what is left in its queue and ends the three daemons by their
pids. Where a daemon is missing or cannot run (no root, a container without the permissions
slurmd needs), `start` raises `Unavailable` saying why.
"""

from __future__ import annotations

import getpass
import os
import shutil
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

DAEMONS = ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel", "srun")


class Unavailable(RuntimeError):
    """No single-node cluster on this machine; the message says why."""


@dataclass
class Cluster:
    """A running single-node cluster: ``env`` points the SLURM commands at it."""

    root: Path
    node: str
    env: dict[str, str]
    procs: list[subprocess.Popen] = field(default_factory=list)

    def stop(self) -> None:
        """Cancels every job of this cluster, then ends its daemons (slurmd, slurmctld, munged)."""
        if self.procs and self.procs[-1].poll() is None:
            subprocess.run(
                ["scancel", "--full", "-u", getpass.getuser()], env=self.env, capture_output=True, timeout=30
            )
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline:
                q = subprocess.run(["squeue", "-h"], env=self.env, capture_output=True, text=True, timeout=30)
                if q.returncode != 0 or not q.stdout.strip():
                    break
                time.sleep(0.5)
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.procs.clear()


def _free_ports(n: int) -> list[int]:
    socks = []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _tail(path: Path, n: int = 3) -> str:
    try:
        lines = [ln for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return "no log"
    return " | ".join(lines[-n:]) or "empty log"


def start(root: Path, cpus: int = 2, timeout_s: float = 40.0) -> Cluster:
    """Starts munged, slurmctld and slurmd for one node of ``cpus`` CPUs under ``root``; raises `Unavailable`."""
    missing = [d for d in DAEMONS if shutil.which(d) is None]
    if missing:
        raise Unavailable(
            f"{', '.join(missing)} not installed (scripts/install-system-deps.sh installs slurm-wlm, munge)"
        )
    if os.geteuid() != 0:
        raise Unavailable("slurmd needs root to start jobs as their user; the tests run as an ordinary user")
    root.mkdir(parents=True, exist_ok=True)
    for d in ("munge", "state", "spool"):
        (root / d).mkdir(exist_ok=True)
    (root / "munge").chmod(0o700)
    ctl_port, d_port = _free_ports(2)
    node = f"flocke{d_port}"
    key, sock = root / "munge" / "munge.key", root / "munge" / "munge.sock"
    r = subprocess.run(["mungekey", "-c", "-f", "-k", str(key)], capture_output=True, text=True)
    if r.returncode != 0:
        raise Unavailable(f"mungekey failed: {(r.stderr or r.stdout).strip()}")
    mem_mb = 1024 * cpus
    conf = root / "slurm.conf"
    conf.write_text(
        "\n".join(
            [
                f"ClusterName=flocke{ctl_port}",
                "SlurmctldHost=localhost(127.0.0.1)",
                "SlurmUser=root",
                "SlurmdUser=root",
                "AuthType=auth/munge",
                "CredType=cred/munge",
                f"AuthInfo=socket={sock}",
                f"SlurmctldPort={ctl_port}",
                f"SlurmdPort={d_port}",
                f"StateSaveLocation={root / 'state'}",
                f"SlurmdSpoolDir={root / 'spool'}",
                f"SlurmctldPidFile={root / 'slurmctld.pid'}",
                f"SlurmdPidFile={root / 'slurmd.pid'}",
                f"SlurmctldLogFile={root / 'slurmctld.log'}",
                f"SlurmdLogFile={root / 'slurmd.log'}",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none",
                "JobCompType=jobcomp/none",
                "SchedulerType=sched/backfill",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_CPU",
                "ReturnToService=2",
                "MpiDefault=none",
                "SwitchType=switch/none",
                "MinJobAge=600",
                f"NodeName={node} NodeHostname=localhost NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem_mb} "
                "State=UNKNOWN",
                f"PartitionName=test Nodes={node} Default=YES MaxTime=INFINITE State=UP",
                "",
            ]
        )
    )
    env = {**os.environ, "SLURM_CONF": str(conf)}
    cluster = Cluster(root, node, env)
    logs = open(root / "daemons.log", "ab")
    try:
        cluster.procs.append(
            subprocess.Popen(
                [
                    "munged",
                    "-F",
                    "-f",
                    f"--socket={sock}",
                    f"--key-file={key}",
                    f"--pid-file={root / 'munged.pid'}",
                    f"--log-file={root / 'munge' / 'munged.log'}",
                    f"--seed-file={root / 'munge' / 'munged.seed'}",
                ],
                stdout=logs,
                stderr=logs,
            )
        )
        deadline = time.monotonic() + timeout_s
        while not sock.exists():
            if cluster.procs[0].poll() is not None or time.monotonic() > deadline:
                raise Unavailable(f"munged did not start: {_tail(root / 'munge' / 'munged.log')}")
            time.sleep(0.1)
        cluster.procs.append(subprocess.Popen(["slurmctld", "-D", "-f", str(conf)], env=env, stdout=logs, stderr=logs))
        cluster.procs.append(
            subprocess.Popen(["slurmd", "-D", "-f", str(conf), "-N", node], env=env, stdout=logs, stderr=logs)
        )
        while True:
            for p, name in zip(cluster.procs[1:], ("slurmctld", "slurmd"), strict=True):
                if p.poll() is not None:
                    raise Unavailable(f"{name} exited with code {p.returncode}: {_tail(root / f'{name}.log')}")
            r = subprocess.run(["sinfo", "-h", "-n", node, "-o", "%t"], env=env, capture_output=True, text=True)
            if r.returncode == 0 and r.stdout.strip() == "idle":
                return cluster
            if time.monotonic() > deadline:
                state = r.stdout.strip() or _first(r.stderr)
                raise Unavailable(f"the node did not become idle in {timeout_s:.0f} s (sinfo: {state}; slurmd: "
                                  f"{_tail(root / 'slurmd.log')})")  # fmt: skip
            time.sleep(0.3)
    except BaseException:
        cluster.stop()
        raise
    finally:
        logs.close()


def _first(text: str) -> str:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return lines[0] if lines else "no answer"
