#!/usr/bin/env python3
"""The identity set: short runs that together take every path of a tick, a run and an experiment.

Records, per run, SHA-256 digests of what the run wrote, so a change of the code that must not
change behaviour can be checked byte for byte::

    scripts/identity_set.py record --out /tmp/ids  expected.json     # run everything, write the digests
    scripts/identity_set.py check  --out /tmp/ids  expected.json     # run again, compare, exit 1 on a change
    scripts/identity_set.py check  --only B-flat,ppo expected.json   # a part of the set

Digests per run directory:

* ``frames``: the FLOG log's bytes after its header (every frame, in order);
* ``header``: the header (it holds the resolved configuration, so a new setting changes it;
  ``check`` then lists the settings that differ);
* ``state``: the final checkpoint's content with what only describes the header (the
  configuration hash) taken out — the learnt and simulated state;
* ``checkpoint``: the checkpoint file as written;
* ``summary``: ``summary.json`` without its timing fields (``wall_s``, ``steps_per_s``).

Settings and summary fields are stored too, so ``check`` lists the keys that differ.

The digests depend on the CPU (MuJoCo and numba results do, and PPO's torch); keep the
expected file beside the machine that wrote it. Runs execute one after the other through the
CLI (``flocke run``, ``flocke branch``, ``flocke resume``) and the learning experiment's API.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

TIMING = ("wall_s", "steps_per_s")

CREDIT = "--set attribution.credit_steps=400"  # short end-of-run evaluations

# name -> (kind, command-line arguments); kind: run | branch SOURCE | resume SOURCE | learn
RUNS: dict[str, tuple[str, str]] = {
    "A-flat": ("run", "--config A --steps 3000 --seed 42"),
    "B-flat": ("run", f"--config B --steps 3000 --seed 42 {CREDIT}"),
    "C-flat": ("run", f"--config C --steps 3000 --seed 42 {CREDIT}"),
    "B-hilly": ("run", f"--config B --terrain hilly --steps 2500 --seed 7 {CREDIT}"),
    "B-injury-payload": (
        "run",
        f"--config B --steps 3000 --seed 3 {CREDIT} --set perturb.injury.onset=800 --set perturb.payload.onset=1500"
        " --set log.stats_every=250",
    ),
    "B-slope-friction-freeze": (
        "run",
        f"--config B --steps 3000 --seed 5 {CREDIT} --set perturb.slope.onset=1000 --set perturb.friction.onset=2000"
        " --set freeze.all=2000 --set log.stats_every=500",
    ),
    "B-source": ("run", "--config B --steps 1500 --seed 11 --set attribution.credit_steps=0 --set log.stats_every=250"),
    "B-branch": (
        "branch B-source",
        f"--steps 3000 --set freeze.all=1500 --set perturb.injury.onset=1500 --set perturb.payload.onset=1500 {CREDIT}",
    ),
    "B-resumed": (
        "run",
        f"--config B --steps 1500 --seed 13 {CREDIT} --set perturb.payload.onset=500 --set perturb.injury.onset=1500"
        " --set freeze.rstdp=1000 --set log.stats_every=250",
    ),
    "B-resumed+": ("resume B-resumed", "--steps 3000"),
    "C-every": (
        "run",
        f"--config C --steps 3000 --seed 17 {CREDIT} --set log.checkpoint_every=1000"
        " --set brain.snn.spike_window_every=700 --set log.stats_every=300 --set log.physics_every=7"
        " --set freeze.hebbian=1200 --set freeze.synaptogenesis=1500 --set freeze.world_model=1800"
        " --set perturb.friction.onset=2100",
    ),
    "bommel-B": ("run", f"--body bommel --config B --steps 2000 --seed 2 {CREDIT}"),
    "hexapod-B": (
        "run",
        f"--body hexapod --config B --steps 2000 --seed 2 {CREDIT} --set perturb.injury.onset=1000"
        " --set perturb.injury.joints=R3",
    ),
    "B-blind": ("run", f"--config B --steps 2000 --seed 9 {CREDIT} --set brain.blind=true"),
    "B-nodrives": ("run", f"--config B --steps 1500 --seed 5 {CREDIT} --set brain.cognition.drives.enabled=false"),
    "Bcons": (
        "run",
        f"--config Bcons --steps 2500 --seed 21 {CREDIT} --set freeze.phase_feedforward=1200"
        " --set freeze.cerebellum=2000 --set perturb.injury.onset=1500",
    ),
    "Bwp": (
        "run",
        f"--config Bwp --steps 2000 --seed 23 {CREDIT} --set freeze.actor_learning=1200 --set freeze.critic=1600",
    ),
    "ppo": ("run", "--config ppo --steps 2500 --seed 42"),
    "ppo-injury": ("run", "--config ppo --steps 2500 --seed 42 --set perturb.injury.onset=500"),
    "learn": ("learn", ""),
}
# runs whose behaviour a change may alter on purpose (reported, never a failure)
EXPECTED_TO_CHANGE = {"ppo-injury": "PPO under a perturbation: the environment applies perturbations for PPO too"}

LEARN_DESIGN = {
    "seeds": (3,),
    "rows": ("core",),
    "perturbations": ("none", "injury"),
    "steps": 1600,
    "branch_at": 800,
    "eval_window": 800,
    "credit_steps": 200,
    "config": "B",
    "overrides": {"log.stats_every": 200},
    "gain_twin": ("injury",),
}


def _sha(blob: bytes) -> str:
    return hashlib.sha256(blob).hexdigest()


def _header_length(data: bytes) -> int:
    import struct

    _, _, n = struct.unpack_from("<HBI", data, 4)
    return 4 + 7 + n


def digest_run(run_dir: Path) -> dict:
    """The digests of one run directory (see the module docstring)."""
    from flocke import checkpoint

    out: dict = {}
    log = (run_dir / "log.flog").read_bytes()
    h = _header_length(log)
    out["frames"] = _sha(log[h:])
    out["header"] = _sha(log[:h])
    out["settings"] = json.loads(log[11:h].decode())["settings"]
    ck = run_dir / "checkpoint.msgpack"
    if ck.is_file():
        raw = ck.read_bytes()
        out["checkpoint"] = _sha(raw)
        state = checkpoint.load(ck)
        state.pop("config_hash", None)  # (``log_bytes`` counts the frames only)
        out["state"] = _sha(checkpoint.encode(state))
    summary = json.loads((run_dir / "summary.json").read_text())
    for k in TIMING:
        summary.pop(k, None)
    if isinstance(summary.get("branched_from"), dict):  # the source's path: relative to the set's directory
        src = Path(summary["branched_from"]["run"])
        summary["branched_from"]["run"] = "/".join(src.parts[-3:] if "learn" in src.parts else src.parts[-1:])
    out["summary"] = _sha(json.dumps(summary, sort_keys=True).encode())
    out["summary_fields"] = summary
    return out


def _flocke(args: list[str], log: Path) -> None:
    exe = Path(sys.executable).with_name("flocke")
    cmd = [str(exe), *args] if exe.is_file() else [sys.executable, "-m", "flocke", *args]
    with open(log, "a") as f:
        f.write("$ " + " ".join(cmd) + "\n")
        f.flush()
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT, env={**os.environ, "COLUMNS": "120"})
    if rc != 0:
        raise SystemExit(f"{' '.join(args[:2])}… failed with exit code {rc} (see {log})")


def _learn(root: Path) -> list[Path]:
    from flocke.experiments.learning import Design, run

    run(Design(**LEARN_DESIGN), root, workers=1)
    return sorted(p.parent for p in root.rglob("summary.json"))


def execute(name: str, out: Path, console: Path) -> dict[str, dict]:
    """Runs one member of the set into ``out/name``; returns {label: digests} of what it wrote."""
    kind, line = RUNS[name]
    args = shlex.split(line)
    target = out / name
    if kind.startswith("resume"):
        source = out / kind.split()[1]
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(source, target)
        _flocke(["resume", str(target), *args], console)
        return {name: digest_run(target)}
    shutil.rmtree(target, ignore_errors=True)
    if kind == "run":
        _flocke(["run", *args, "--out", str(target)], console)
    elif kind.startswith("branch"):
        _flocke(["branch", str(out / kind.split()[1]), "--out", str(target), *args], console)
    elif kind == "learn":
        dirs = _learn(target)
        return {f"{name}/{d.relative_to(target)}": digest_run(d) for d in dirs}
    return {name: digest_run(target)}


def _order(names: list[str]) -> list[str]:
    """``names`` with the sources their branches and resumes need, sources first."""
    need: list[str] = []
    for n in names:
        kind = RUNS[n][0]
        if " " in kind and kind.split()[1] not in names and kind.split()[1] not in need:
            need.append(kind.split()[1])
    return [n for n in RUNS if n in set(names) | set(need)]


def run_set(names: list[str], out: Path) -> dict[str, dict]:
    """Runs ``names`` (and their sources) into ``out``; returns every digest."""
    out.mkdir(parents=True, exist_ok=True)
    console = out / "console.log"
    digests: dict[str, dict] = {}
    for name in _order(names):
        t0 = time.perf_counter()
        got = execute(name, out, console)
        print(f"{name:26s} {time.perf_counter() - t0:6.1f} s", flush=True)
        if name in names:
            digests.update(got)
    return digests


def adopt(names: list[str], out: Path) -> dict[str, dict]:
    """The digests of runs already written into ``out`` (by an earlier ``check``)."""
    digests: dict[str, dict] = {}
    for name in names:
        if RUNS[name][0] == "learn":
            dirs = sorted(p.parent for p in (out / name).rglob("summary.json"))
            digests.update({f"{name}/{d.relative_to(out / name)}": digest_run(d) for d in dirs})
        else:
            digests[name] = digest_run(out / name)
    return digests


def _settings_diff(old: dict, new: dict, prefix: str = "") -> list[str]:
    lines = []
    for k in sorted(set(old) | set(new)):
        key = f"{prefix}{k}"
        if k not in old:
            lines.append(f"+ {key} = {json.dumps(new[k])}")
        elif k not in new:
            lines.append(f"- {key} = {json.dumps(old[k])}")
        elif isinstance(old[k], dict) and isinstance(new[k], dict):
            lines += _settings_diff(old[k], new[k], key + ".")
        elif old[k] != new[k]:
            lines.append(f"~ {key}: {json.dumps(old[k])} -> {json.dumps(new[k])}")
    return lines


def first_difference(old: Path, new: Path) -> str:
    """Where two logs part: the first frame (type and step) whose bytes differ."""
    from flocke import flog

    a, b = list(flog.iter_frames(old)), list(flog.iter_frames(new))
    for k, (fa, fb) in enumerate(zip(a, b, strict=False)):
        if fa != fb:
            ta, tb = flog.FRAME_NAMES.get(fa[1], fa[1]), flog.FRAME_NAMES.get(fb[1], fb[1])
            return f"frame {k}: {ta} at step {fa[2].get('step')} vs {tb} at step {fb[2].get('step')}"
    return f"the same {min(len(a), len(b))} frames, then {len(a)} vs {len(b)}"


def compare(
    expected: dict[str, dict], got: dict[str, dict], old: Path | None = None, new: Path | None = None
) -> tuple[bool, list[str]]:
    """(every behaviour digest equal, report lines); a run of `EXPECTED_TO_CHANGE` never fails.

    With ``old`` and ``new`` (directories of the expected and the new runs) a changed log says
    where it first differs.
    """
    ok, lines = True, []
    for label, d in got.items():
        e = expected.get(label)
        if e is None:
            lines.append(f"{label}: no expected digests")
            ok = False
            continue
        behaviour = [k for k in ("frames", "state", "summary") if k in e or k in d]
        differ = [k for k in behaviour if e.get(k) != d.get(k)]
        header = "header identical" if e.get("header") == d.get("header") else "header differs"
        ck = "" if e.get("checkpoint") == d.get("checkpoint") else ", checkpoint file differs"
        if differ:
            why = EXPECTED_TO_CHANGE.get(label.split("/")[0])
            verdict = f"CHANGED ({', '.join(differ)})" + (f" — expected: {why}" if why else "")
            ok = ok and why is not None
        else:
            verdict = "identical"
        lines.append(f"{label}: {verdict}; {header}{ck}")
        if "frames" in differ and old is not None and (old / label / "log.flog").is_file():
            lines.append(f"    log: {first_difference(old / label / 'log.flog', new / label / 'log.flog')}")
        if e.get("header") != d.get("header"):
            lines += [f"    settings {x}" for x in _settings_diff(e.get("settings", {}), d.get("settings", {}))]
        if e.get("summary") != d.get("summary"):
            diff = _settings_diff(e.get("summary_fields", {}), d.get("summary_fields", {}))
            lines += [f"    summary {x}" for x in diff]
    return ok, lines


def main(argv: list[str] | None = None) -> int:
    """Records or checks the identity set."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "mode",
        choices=("record", "check", "adopt", "compare"),
        help="record, check: run the set; adopt, compare: the same for the runs already in --out",
    )
    ap.add_argument("expected", type=Path, help="the file of expected digests (written by record)")
    ap.add_argument("--out", type=Path, default=Path("/tmp/flocke-identity"), help="where the runs are written")
    ap.add_argument("--only", default="", help="comma-separated names of the runs (default: all)")
    ap.add_argument("--against", type=Path, help="the directory of the expected runs: say where a changed log parts")
    a = ap.parse_args(argv)
    names = [n.strip() for n in a.only.split(",") if n.strip()] or list(RUNS)
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        print(f"unknown run(s): {', '.join(unknown)} (known: {', '.join(RUNS)})", file=sys.stderr)
        return 2
    if a.mode in ("check", "compare") and not a.expected.is_file():
        print(f"{a.expected}: no such file (write it with `record`)", file=sys.stderr)
        return 2
    got = adopt(names, a.out) if a.mode in ("adopt", "compare") else run_set(names, a.out)
    if a.mode in ("record", "adopt"):
        old = json.loads(a.expected.read_text()) if a.expected.is_file() else {}
        old.update(got)
        a.expected.write_text(json.dumps(old, indent=1, sort_keys=True) + "\n")
        print(f"{len(got)} digests written to {a.expected}")
        return 0
    ok, lines = compare(json.loads(a.expected.read_text()), got, a.against, a.out)
    print("\n".join(lines))
    print("identity set: " + ("every behaviour identical" if ok else "BEHAVIOUR CHANGED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
