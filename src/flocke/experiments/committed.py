"""What a report directory holds for re-running its sweep: the run records, the sweep definitions, Table 3.

`flocke report` writes, beside ``report.md``:

    runs.jsonl    one line per finished run: name, key (`flocke.experiments.sweep.config_key`),
                  condition_key, body, config, terrain, ablation, seed, steps, summary
    sweep.json    every session's command, backend, machine and sweep definition (`Sweep.to_dict`)

`read_report` reads a report directory back as a `CommittedReport`: its sweeps (from ``sweep.json``,
or, for a report written before it, from the ``flocke ablate`` commands in ``report.md``), its runs
(``runs.jsonl``; None when the report has none) and its Table 3 rows (``tables/table3.csv``).
"""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from flocke.config import ConfigError
from flocke.experiments.sweep import Ablation, RunSpec, Sweep, merged_overrides

RUNS_FILE = "runs.jsonl"
SWEEP_FILE = "sweep.json"
TABLE3 = Path("tables") / "table3.csv"
REPORT = "report.md"
_COMMAND = re.compile(r"`(flocke ablate [^`]+)`")
_MACHINE = re.compile(r"^Machine \(last session\): (.+)$", re.M)


def write_records(out: Path, rows, sessions: list[dict]) -> None:
    """Writes ``runs.jsonl`` (the finished ``rows``, `flocke.experiments.store.RunRow`) and ``sweep.json``."""
    lines = []
    for r in sorted((r for r in rows if r.status == "done"), key=lambda r: r.name):
        rec = {
            "name": r.name,
            "key": r.key,
            "condition_key": r.condition,
            "body": r.body,
            "config": r.config,
            "terrain": r.terrain,
            "ablation": r.ablation,
            "seed": r.seed,
            "steps": r.steps,
            "summary": r.summary,
        }
        lines.append(json.dumps(rec, sort_keys=True))
    (out / RUNS_FILE).write_text("".join(f"{ln}\n" for ln in lines))
    keep = ("id", "command", "backend", "workers", "started_at", "status", "machine", "sweep")
    (out / SWEEP_FILE).write_text(
        json.dumps({"sessions": [{k: s.get(k) for k in keep} for s in sessions]}, indent=2, sort_keys=True) + "\n"
    )


def sweep_from_record(d: dict) -> Sweep:
    """A `Sweep` from its stored description (`Sweep.to_dict`)."""
    ablations = tuple(Ablation.make(a["name"], a["overrides"], a.get("configs")) for a in d.get("ablations", []))
    return Sweep(
        bodies=tuple(d["bodies"]),
        configs=tuple(d["configs"]),
        terrains=tuple(d["terrains"]),
        seeds=tuple(d["seeds"]),
        steps=int(d["steps"]),
        overrides=merged_overrides((), d.get("overrides", {})),
        ablations=ablations,
        baseline=bool(d.get("baseline", True)),
    )


@dataclass
class CommittedReport:
    """A report directory, read back.

    Attributes:
        path: the directory.
        sweeps: the sweeps of its sessions (oldest first).
        commands: their command lines.
        runs: the run records of ``runs.jsonl`` (None: the report has no per-run records).
        table3: the rows of ``tables/table3.csv`` (strings, as written).
        machine: the machine of its last session, as the report names it.
        packages: the versions of the libraries its last session ran with (mujoco, numpy …; {} if unknown).
    """

    path: Path
    sweeps: list[Sweep]
    commands: list[str]
    runs: list[dict] | None
    table3: list[dict]
    machine: str
    packages: dict[str, str] = field(default_factory=dict)

    def specs(self) -> list[RunSpec]:
        """Every run of its sweeps as today's code resolves them (one per configuration key)."""
        out: dict[str, RunSpec] = {}
        for sweep in self.sweeps:
            for spec in sweep.runs():
                out.setdefault(spec.key, spec)
        return list(out.values())


def packages_of_machine_line(line: str) -> dict[str, str]:
    """The library versions of a report's machine line (``…; mujoco 4.1.0, numpy 2.3.5, ….``)."""
    parts = line.rstrip(". ").split(";")
    if len(parts) < 3:
        return {}
    out = {}
    for item in parts[-1].split(","):
        name, _, version = item.strip().partition(" ")
        if name and version:
            out[name] = version.strip()
    return out


def _machine_text(m: dict | None) -> str:
    if not m:
        return "unknown"
    return f"{m.get('cpu')}, {m.get('cores')} cores, {m.get('platform')}, Python {m.get('python')}"


def read_report(path: str | Path, sweep_of_command: Callable[[str, Path], Sweep] | None = None) -> CommittedReport:
    """Reads a report directory (see the module docstring).

    Args:
        path: the report directory.
        sweep_of_command: the sweep a ``flocke ablate`` command line runs, given the repository a sweep file
            may be under (`flocke.cli.ablate.sweep_of_command`); needed for reports without ``sweep.json``.

    Raises:
        ConfigError: it is not a report directory, or its sweep cannot be rebuilt (the message says why).
    """
    d = Path(path)
    if not (d / REPORT).is_file() and not (d / SWEEP_FILE).is_file():
        raise ConfigError(f"{str(d)!r} is not a sweep report (no {REPORT} or {SWEEP_FILE})")
    repo = d.resolve().parents[2] if len(d.resolve().parents) > 2 else Path.cwd()
    sweeps, commands, machine, packages = [], [], "unknown", {}
    if (d / SWEEP_FILE).is_file():
        sessions = json.loads((d / SWEEP_FILE).read_text())["sessions"]
        for s in sessions:
            sweeps.append(sweep_from_record(s["sweep"]))
            commands.append(s.get("command") or "")
        machine = _machine_text(sessions[-1].get("machine") if sessions else None)
        packages = dict((sessions[-1].get("machine") or {}).get("packages") or {}) if sessions else {}
    else:
        text = (d / REPORT).read_text()
        commands = _COMMAND.findall(text)
        if not commands and (d / "results.json").is_file():
            raise ConfigError(
                f"{str(d)!r} is a learning-experiment report (results.json); flocke verify re-runs sweep reports"
            )
        if not commands:
            raise ConfigError(f"{d / REPORT} names no `flocke ablate` command to re-run")
        if sweep_of_command is None:
            raise ConfigError(f"{str(d)!r} has no {SWEEP_FILE}: its sweep must be rebuilt from its command")
        for c in commands:
            try:
                sweeps.append(sweep_of_command(c, repo))
            except SystemExit:
                raise ConfigError(f"{d / REPORT}: today's `flocke ablate` does not accept {c!r}") from None
        m = _MACHINE.search(text)
        machine = m.group(1).split(";")[0] if m else "unknown"
        packages = packages_of_machine_line(m.group(1)) if m else {}
    runs = None
    if (d / RUNS_FILE).is_file():
        runs = [json.loads(ln) for ln in (d / RUNS_FILE).read_text().splitlines() if ln.strip()]
    table3 = []
    if (d / TABLE3).is_file():
        with open(d / TABLE3, newline="") as f:
            table3 = list(csv.DictReader(f))
    return CommittedReport(d, sweeps, commands, runs, table3, machine, packages)
