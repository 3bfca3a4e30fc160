"""``flocke verify REPORT``: re-run some of a committed report's runs with today's code and compare.

What can be compared depends on what the report holds (`flocke.experiments.committed`):

- **per run**, where it has ``runs.jsonl`` (every report `flocke report` writes now): each re-run's
  summary against the committed one, byte for byte as canonical JSON (sorted keys) without its
  timing fields (`TIMING`);
- **per condition**, from ``tables/table3.csv`` (every ablation report): once every seed of a
  condition has been re-run, its Table 3 row is recomputed and compared cell by cell as written
  (the timing columns left out). Means and standard deviations are computed with exact sums
  (`statistics.fmean`, `statistics.stdev`), so the row does not depend on the runs' order.

A PPO run without ``ppo.deterministic`` does not reproduce across CPU types
(`flocke.experiments.ppo_determinism`); with a ``ppo_tolerance`` its numbers may differ by that
relative amount and still pass ("within tolerance"). Each run's configuration is resolved by
today's code from the report's sweep definition; when its key differs from the committed one the
configuration itself changed, and the verdict says so.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from flocke.config import ConfigError, to_dict
from flocke.experiments import tables
from flocke.experiments.backends import Job, LocalBackend
from flocke.experiments.committed import CommittedReport
from flocke.experiments.sweep import RunSpec, condition_key, condition_label

TIMING = ("wall_s", "steps_per_s")
TABLE3_TIMING = ("steps_per_s_mean", "steps_per_s_std")
TABLE3_LABEL = ("condition",)  # derived from the set of conditions shown, not from the runs
SELECT_KEYS = ("condition", "body", "config", "terrain", "ablation", "seed")


@dataclass
class Target:
    """One run to re-run: today's spec and what the report says of it (None: no per-run record)."""

    spec: RunSpec
    record: dict | None
    label: str


@dataclass
class Verdict:
    """The outcome of one comparison (a run or a condition)."""

    what: str  # run name or condition label
    kind: str  # run | condition
    verdict: str  # identical | within tolerance | differs | not compared
    differences: list[str] = field(default_factory=list)
    note: str = ""

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"what": self.what, "kind": self.kind, "verdict": self.verdict, "differences": self.differences,
                "note": self.note}  # fmt: skip


def canonical(summary: dict) -> str:
    """A summary as the bytes compared: canonical JSON without the timing fields."""
    return json.dumps({k: v for k, v in summary.items() if k not in TIMING}, sort_keys=True, separators=(",", ":"))


def _label(spec: RunSpec, several_bodies: bool) -> str:
    c = spec.cfg
    return condition_label(c.config, c.terrain.name, spec.ablation, c.body.name if several_bodies else None)


def parse_select(items: list[str]) -> dict[str, set[str]]:
    """``KEY=V1,V2`` filters (AND across keys, OR within one); raises `ConfigError` naming a bad one."""
    out: dict[str, set[str]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in SELECT_KEYS or not value.strip():
            raise ConfigError(
                f"--select {item!r}: expected KEY=VALUE[,VALUE…] with KEY one of {', '.join(SELECT_KEYS)}"
            )
        out.setdefault(key, set()).update(v.strip() for v in value.split(",") if v.strip())
    return out


def _matches(t: Target, select: dict[str, set[str]]) -> bool:
    c = t.spec.cfg
    have = {"condition": t.label, "body": c.body.name, "config": c.config, "terrain": c.terrain.name,
            "ablation": t.spec.ablation, "seed": str(c.seed)}  # fmt: skip
    return all(have[k] in vals for k, vals in select.items())


def _identity(spec: RunSpec) -> tuple:
    c = spec.cfg
    return (c.body.name, c.config, c.terrain.name, spec.ablation, c.seed, c.steps)


def targets(report: CommittedReport) -> list[Target]:
    """The report's runs as today's code resolves them, in the report's order.

    Per-run reports: the records of ``runs.jsonl``, each matched to today's spec by body,
    configuration, terrain, ablation, seed and steps. Others: every seed of every Table 3 row.

    Raises:
        ConfigError: a committed run has no counterpart in the sweep today's code resolves.
    """
    specs = report.specs()
    by_identity = {_identity(s): s for s in specs}
    several = len({s.cfg.body.name for s in specs}) > 1
    out = []
    if report.runs is not None:
        for rec in report.runs:
            ident = (rec["body"], rec["config"], rec["terrain"], rec["ablation"], rec["seed"], rec["steps"])
            spec = by_identity.get(ident)
            if spec is None:
                raise ConfigError(f"run {rec['name']} is not in the sweep the report's commands run today")
            out.append(Target(spec, rec, _label(spec, several)))
        return out
    for row in report.table3:
        for seed in row["seeds"].split():
            ident = (row["body"], row["config"], row["terrain"], row["ablation"], int(seed), int(row["steps"]))
            spec = by_identity.get(ident)
            if spec is None:
                raise ConfigError(
                    f"condition {row['condition']} seed {seed} is not in the sweep the report's commands run"
                )
            out.append(Target(spec, None, _label(spec, several)))
    return out


def choose(report: CommittedReport, select: dict[str, set[str]], n: int | None) -> list[Target]:
    """The runs to re-run: those matching ``select``, the first ``n`` of them (per-run reports only).

    Raises:
        ConfigError: nothing matches, or ``n`` is asked of a report without per-run records.
    """
    chosen = [t for t in targets(report) if _matches(t, select)]
    if not chosen:
        raise ConfigError("no run of the report matches the selection")
    if n is not None:
        if report.runs is None:
            raise ConfigError(
                f"{report.path} holds no per-run summaries ({'runs.jsonl'}), only Table 3: verify re-runs whole "
                "conditions there; choose them with --select (e.g. --select condition=A1) instead of --runs"
            )
        chosen = chosen[:n]
    return chosen


def _numbers_close(a, b, rel: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, int | float) or not isinstance(b, int | float):
        return a == b
    if math.isnan(float(a)) and math.isnan(float(b)):
        return True
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-12)


def _diff(old: dict, new: dict, limit: int = 6) -> list[str]:
    keys = sorted(set(old) | set(new))
    out = []
    for k in keys:
        if k in TIMING or old.get(k) == new.get(k):
            continue
        a, b = json.dumps(old.get(k))[:60], json.dumps(new.get(k))[:60]
        out.append(f"{k}: {a} → {b}")
    return out[:limit] + ([f"… and {len(out) - limit} more"] if len(out) > limit else [])


def _within(old: dict, new: dict, rel: float) -> bool:
    for k in set(old) | set(new):
        if k in TIMING:
            continue
        a, b = old.get(k), new.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            if not _within(a, b, rel):
                return False
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b) or not all(_numbers_close(x, y, rel) for x, y in zip(a, b, strict=True)):
                return False
        elif not _numbers_close(a, b, rel):
            return False
    return True


def _tolerant(spec: RunSpec, tolerance: float | None) -> bool:
    return tolerance is not None and spec.cfg.config == "ppo" and not spec.cfg.ppo.deterministic


def compare_run(t: Target, summary: dict, tolerance: float | None) -> Verdict:
    """The verdict of one re-run against its committed summary."""
    rec = t.record
    note = "" if rec is None or rec["key"] == t.spec.key else "today's code resolves another configuration for it"
    if rec is None:
        return Verdict(t.spec.name, "run", "not compared", note="the report holds no per-run summary")
    if canonical(rec["summary"]) == canonical(summary):
        return Verdict(t.spec.name, "run", "identical", note=note)
    diffs = _diff(rec["summary"], summary)
    if _tolerant(t.spec, tolerance) and _within(rec["summary"], summary, tolerance):
        return Verdict(t.spec.name, "run", "within tolerance", diffs, note or f"PPO, relative tolerance {tolerance:g}")
    if t.spec.cfg.config == "ppo" and not t.spec.cfg.ppo.deterministic and not note:
        note = "PPO without ppo.deterministic reproduces on the same CPU type only"
    return Verdict(t.spec.name, "run", "differs", diffs, note)


def _row_of(results: list[tables.Result]) -> dict:
    conds = tables.group(results)
    rows = list(csv.DictReader(io.StringIO(tables.table3_csv(conds))))
    return rows[0]


def compare_conditions(report: CommittedReport, done: dict[str, tuple[Target, dict]], tolerance: float | None):
    """Verdicts for the Table 3 rows whose every seed was re-run."""
    out = []
    by_cond: dict[tuple, list[tuple[Target, dict]]] = {}
    for t, summary in done.values():
        c = t.spec.cfg
        by_cond.setdefault((c.body.name, c.config, c.terrain.name, t.spec.ablation, c.steps), []).append((t, summary))
    for row in report.table3:
        key = (row["body"], row["config"], row["terrain"], row["ablation"], int(row["steps"]))
        got = by_cond.get(key, [])
        seeds = sorted(int(s) for s in row["seeds"].split())
        if sorted(t.spec.cfg.seed for t, _ in got) != seeds:
            continue
        results = [tables.Result(s, t.spec.ablation, condition_key(t.spec.cfg), t.spec.name) for t, s in got]
        new = _row_of(results)
        skip = set(TABLE3_TIMING) | set(TABLE3_LABEL)
        diffs = [f"{k}: {row[k]} → {new.get(k)}" for k in row if k not in skip and row[k] != new.get(k)]
        if not diffs:
            out.append(Verdict(row["condition"], "condition", "identical"))
            continue
        spec = got[0][0].spec
        changed = [k for k in row if k not in skip and row[k] != new.get(k)]
        close = all(
            _is_number(row[k]) and _is_number(new.get(k)) and _numbers_close(float(row[k]), float(new[k]), tolerance)
            for k in changed
        ) if _tolerant(spec, tolerance) else False  # fmt: skip
        out.append(Verdict(row["condition"], "condition", "within tolerance" if close else "differs", diffs[:6]))
    return out


def _is_number(x) -> bool:
    try:
        float(x)
    except (TypeError, ValueError):
        return False
    return True


class _Collector:
    """A backend listener that keeps the summaries and tells a progress callback."""

    def __init__(self, on_event: Callable[[str, Job, object], None] | None):
        self.summaries: dict[str, dict] = {}
        self.errors: dict[str, str] = {}
        self.on_event = on_event

    def _tell(self, kind: str, job: Job, value: object = None) -> None:
        if self.on_event is not None:
            self.on_event(kind, job, value)

    def started(self, job: Job, worker: str) -> None:
        self._tell("started", job, worker)

    def progress(self, job: Job, step: int) -> None:
        self._tell("progress", job, step)

    def finished(self, job: Job, summary: dict) -> None:
        self.summaries[job.key] = summary
        self._tell("finished", job, summary)

    def failed(self, job: Job, error: str) -> None:
        self.errors[job.key] = error
        self._tell("failed", job, error)

    def tick(self) -> None:
        self._tell("tick", None)  # type: ignore[arg-type]


@dataclass
class Outcome:
    """What a verification found."""

    runs: list[Verdict]
    conditions: list[Verdict]
    failed: dict[str, str]

    @property
    def ok(self) -> bool:
        """Every comparison identical or within tolerance, and no run failed."""
        return not self.failed and all(v.verdict in ("identical", "within tolerance", "not compared")
                                       for v in self.runs + self.conditions)  # fmt: skip


def verify(
    report: CommittedReport,
    chosen: list[Target],
    workers: int = 2,
    out: Path | None = None,
    tolerance: float | None = None,
    on_event: Callable[[str, Job, object], None] | None = None,
    backend=None,
) -> Outcome:
    """Re-runs ``chosen`` (in fresh single-threaded processes, as a sweep does) and compares.

    Args:
        report: the committed report.
        chosen: the runs (`choose`).
        workers: processes at a time.
        out: where the re-runs' run directories go (None: a temporary directory, removed after).
        tolerance: relative tolerance for PPO runs without ``ppo.deterministic`` (None: byte for byte).
        on_event: progress callback (kind, job, value).
        backend: another backend than the local pool (tests).
    """
    root = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="flocke-verify-"))
    tmp = root / ".tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    jobs = [
        Job(t.spec.key, t.spec.name, to_dict(t.spec.cfg), t.spec.cfg.steps, tmp / f"{t.spec.name}.1") for t in chosen
    ]
    for j in jobs:
        shutil.rmtree(j.tmp, ignore_errors=True)
    listener = _Collector(on_event)
    try:
        (backend or LocalBackend(workers)).run(jobs, listener)
        if out is not None:
            for j in jobs:
                if j.key in listener.summaries:
                    final = root / j.name
                    if final.exists():
                        shutil.rmtree(final)
                    j.tmp.rename(final)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if out is None:
            shutil.rmtree(root, ignore_errors=True)
    done = {t.spec.key: (t, listener.summaries[t.spec.key]) for t in chosen if t.spec.key in listener.summaries}
    runs = [compare_run(t, s, tolerance) for t, s in done.values()]
    conditions = compare_conditions(report, done, tolerance)
    failed = {t.spec.name: listener.errors[t.spec.key] for t in chosen if t.spec.key in listener.errors}
    return Outcome(runs, conditions, failed)
