"""Kill -9 a run at a chosen step, resume it, and compare it with a run that was never interrupted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from flocke import flog

STEPS = 6000
SETTINGS = "[log]\ncheckpoint_every = 500\nstats_every = 100\n"
RUN_ARGS = ("--config", "A", "--seed", "2")
WALL_KEYS = ("wall_s", "steps_per_s")


def _env() -> dict:
    return {**os.environ, "FLOCKE_NO_PROGRESS": "1"}


def settings_file(tmp: Path) -> Path:
    """The configuration file every run of the comparison uses."""
    f = tmp / "settings.toml"
    f.write_text(SETTINGS)
    return f


def _run_cmd(tmp: Path, out: Path, steps: int) -> list[str]:
    f = settings_file(tmp)
    return [
        sys.executable,
        "-m",
        "flocke",
        "run",
        *RUN_ARGS,
        "--steps",
        str(steps),
        "--config-file",
        str(f),
        "--out",
        str(out),
    ]


def straight_run(tmp: Path, steps: int = STEPS) -> Path:
    """The uninterrupted reference run."""
    out = tmp / f"straight-{steps}"
    cmd = _run_cmd(tmp, out, steps)
    subprocess.run(cmd, check=True, capture_output=True, env=_env())
    return out


def last_step(log: Path) -> int:
    """The last step the log's frames reach (0 while there is none)."""
    try:
        frames = flog.read(log).frames
    except (OSError, flog.FlogError):
        return 0
    return max((p.get("step", 0) for _, t, p in frames if t in (flog.PHYSICS, flog.TRAINING)), default=0)


def start_and_kill(cmd: list[str], log: Path, target: int, timeout: float = 120) -> tuple[int, int | None]:
    """Starts ``cmd``, kills it with SIGKILL once ``log`` reaches step ``target``.

    Returns (the step the log reached when the kill came, the process's return code).
    """
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())
    t0 = time.monotonic()
    try:
        while p.poll() is None and time.monotonic() - t0 < timeout:
            if log.exists() and last_step(log) >= target:
                break
            time.sleep(0.002)
        reached = last_step(log)
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
        return reached, p.wait()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def kill_and_resume(tmp: Path, straight: Path, target: int, resume_kill: int | None = None, steps: int = STEPS) -> dict:
    """One kill point: a run killed at ``target`` (and its first resume killed ``resume_kill`` steps
    past where the run was killed), resumed to the end without --steps, compared with ``straight``.

    Returns a dict: killed (bool), reached (step at the kill), identical (log and summary bytes
    alike but for the wall-time fields), resumes (number of resume invocations).
    """
    out = tmp / f"killed-{steps}-{target}-{resume_kill}"
    reached, rc = start_and_kill(_run_cmd(tmp, out, steps), out / "log.flog", target)
    killed = rc == -signal.SIGKILL
    resume = [sys.executable, "-m", "flocke", "resume", str(out)]
    resumes = 0
    finished = False
    if killed and resume_kill is not None:
        # under load the resume may finish before the poller sees its kill step: then it simply ran to the end
        _, rc_resume = start_and_kill(resume, out / "log.flog", reached + resume_kill)
        resumes += 1
        finished = rc_resume == 0
    if killed and not finished:
        r = subprocess.run(resume, capture_output=True, text=True, env=_env())
        resumes += 1
        if r.returncode != 0:
            return {"killed": killed, "reached": reached, "identical": False, "resumes": resumes, "error": r.stderr}
    same_log = (out / "log.flog").read_bytes() == (straight / "log.flog").read_bytes()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (out, straight))
    for k in WALL_KEYS:
        a.pop(k, None), b.pop(k, None)
    return {"killed": killed, "reached": reached, "identical": same_log and a == b, "resumes": resumes}
