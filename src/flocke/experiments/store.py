"""The results store of a sweep directory: one SQLite file, ``results.sqlite``, in WAL mode.

One row per run, keyed by the SHA-256 of its resolved configuration, with its status
(queued → running → done | failed), timings, error text, the summary as JSON and the
headline metrics as indexed columns; one row per sweep session (an invocation of
``flocke ablate``) with its command, machine and wall time. Only the sweep's coordinator
process writes; ``flocke report`` and other readers may read while it runs.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flocke.config import to_dict
from flocke.experiments.sweep import RunSpec, condition_key

STORE_FILE = "results.sqlite"
STATUSES = ("queued", "running", "done", "failed")
METRIC_COLUMNS = (  # summary fields mirrored as columns (the full summary is in summary_json)
    ("distance_m", "REAL"),
    ("falls", "INTEGER"),
    ("upright_steps", "INTEGER"),
    ("upright_streak", "INTEGER"),
    ("actor_competence", "REAL"),
    ("pci", "REAL"),
    ("scents_found", "INTEGER"),
    ("steps_per_s", "REAL"),
)

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    condition TEXT NOT NULL,
    body TEXT NOT NULL,
    config TEXT NOT NULL,
    terrain TEXT NOT NULL,
    ablation TEXT NOT NULL,
    seed INTEGER NOT NULL,
    steps INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN {STATUSES}),
    attempts INTEGER NOT NULL DEFAULT 0,
    session INTEGER,
    worker TEXT,
    queued_at REAL NOT NULL,
    started_at REAL,
    finished_at REAL,
    run_wall_s REAL,
    error TEXT,
    config_json TEXT NOT NULL,
    summary_json TEXT,
    {", ".join(f"{c} {t}" for c, t in METRIC_COLUMNS)}
);
CREATE INDEX IF NOT EXISTS runs_condition ON runs (body, config, terrain, ablation, steps);
CREATE INDEX IF NOT EXISTS runs_status ON runs (status);
CREATE TABLE IF NOT EXISTS sessions (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    started_at REAL NOT NULL,
    ended_at REAL,
    last_seen REAL,
    status TEXT NOT NULL,
    command TEXT NOT NULL,
    backend TEXT NOT NULL,
    workers INTEGER,
    machine_json TEXT NOT NULL,
    sweep_json TEXT NOT NULL,
    planned INTEGER NOT NULL,
    skipped INTEGER NOT NULL,
    done INTEGER NOT NULL DEFAULT 0,
    failed INTEGER NOT NULL DEFAULT 0
);
"""


@dataclass(frozen=True)
class RunRow:
    """One run as stored (see the ``runs`` table)."""

    key: str
    name: str
    condition: str
    body: str
    config: str
    terrain: str
    ablation: str
    seed: int
    steps: int
    status: str
    attempts: int
    session: int | None
    worker: str | None
    queued_at: float
    started_at: float | None
    finished_at: float | None
    run_wall_s: float | None
    error: str | None
    config_json: str
    summary_json: str | None

    @property
    def summary(self) -> dict | None:
        """The run's summary (None unless done)."""
        return json.loads(self.summary_json) if self.summary_json else None


_ROW_FIELDS = tuple(RunRow.__dataclass_fields__)


class Store:
    """The results store of one sweep directory."""

    def __init__(self, directory: str | Path):
        """Opens (creating if needed) ``directory/results.sqlite``.

        Args:
            directory: the sweep directory (must exist).
        """
        self.path = Path(directory) / STORE_FILE
        self.db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=FULL")
        self.db.executescript(_SCHEMA)

    def close(self) -> None:
        """Closes the connection."""
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ runs
    def add(self, specs: Iterable[RunSpec]) -> int:
        """Queues the runs not yet in the store; returns how many were added."""
        now = time.time()
        rows = [
            (
                s.key,
                s.name,
                condition_key(s.cfg),
                s.cfg.body.name,
                s.cfg.config,
                s.cfg.terrain.name,
                s.ablation,
                s.cfg.seed,
                s.cfg.steps,
                now,
                json.dumps(to_dict(s.cfg), sort_keys=True),
            )
            for s in specs
        ]
        with self.db:
            before = self.db.total_changes
            self.db.executemany(
                "INSERT OR IGNORE INTO runs (key, name, condition, body, config, terrain, ablation, seed, steps,"
                " status, queued_at, config_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 'queued', ?, ?)",
                rows,
            )
            return self.db.total_changes - before

    def get(self, key: str) -> RunRow | None:
        """The run with this key, or None."""
        cur = self.db.execute(f"SELECT {', '.join(_ROW_FIELDS)} FROM runs WHERE key = ?", (key,))
        r = cur.fetchone()
        return RunRow(*r) if r else None

    def runs(self, status: str | None = None) -> list[RunRow]:
        """Every run (or those of one status), in the order they were queued."""
        sql = f"SELECT {', '.join(_ROW_FIELDS)} FROM runs"
        args: tuple = ()
        if status is not None:
            sql, args = sql + " WHERE status = ?", (status,)
        return [RunRow(*r) for r in self.db.execute(sql + " ORDER BY queued_at, name", args)]

    def counts(self) -> dict[str, int]:
        """Number of runs per status."""
        out = dict.fromkeys(STATUSES, 0)
        for status, n in self.db.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"):
            out[status] = n
        return out

    def requeue_stale(self) -> int:
        """Marks runs left 'running' by a dead sweep as queued again; returns how many."""
        with self.db:
            return self.db.execute(
                "UPDATE runs SET status = 'queued', worker = NULL, started_at = NULL WHERE status = 'running'"
            ).rowcount

    def mark_running(self, key: str, session: int, worker: str) -> None:
        """A worker has started the run."""
        with self.db:
            self.db.execute(
                "UPDATE runs SET status = 'running', attempts = attempts + 1, session = ?, worker = ?,"
                " started_at = ?, finished_at = NULL, error = NULL WHERE key = ?",
                (session, worker, time.time(), key),
            )

    def mark_done(self, key: str, summary: dict, finished_at: float | None = None) -> None:
        """The run finished and its directory is in place; stores its summary and metrics."""
        now = finished_at or time.time()
        cols = ", ".join(f"{c} = ?" for c, _ in METRIC_COLUMNS)
        values = [summary.get(c) for c, _ in METRIC_COLUMNS]
        with self.db:
            self.db.execute(
                f"UPDATE runs SET status = 'done', finished_at = ?, run_wall_s = ? - COALESCE(started_at, ?),"
                f" error = NULL, summary_json = ?, {cols} WHERE key = ?",
                (now, now, now, json.dumps(summary, sort_keys=True), *values, key),
            )

    def mark_failed(self, key: str, error: str) -> None:
        """The run raised or its worker died; records the error text."""
        now = time.time()
        with self.db:
            self.db.execute(
                "UPDATE runs SET status = 'failed', finished_at = ?, run_wall_s = ? - COALESCE(started_at, ?),"
                " error = ? WHERE key = ?",
                (now, now, now, error, key),
            )

    # -------------------------------------------------------------- sessions
    def begin_session(
        self, command: str, backend: str, workers: int | None, machine: dict, sweep: dict, planned: int, skipped: int
    ) -> int:
        """Records the start of a sweep invocation; marks sessions that never ended as killed."""
        now = time.time()
        with self.db:
            self.db.execute("UPDATE sessions SET status = 'killed', ended_at = last_seen WHERE ended_at IS NULL")
            cur = self.db.execute(
                "INSERT INTO sessions (started_at, last_seen, status, command, backend, workers, machine_json,"
                " sweep_json, planned, skipped) VALUES (?, ?, 'running', ?, ?, ?, ?, ?, ?, ?)",
                (now, now, command, backend, workers, json.dumps(machine), json.dumps(sweep), planned, skipped),
            )
            return int(cur.lastrowid)

    def touch_session(self, session: int, done: int, failed: int, skipped: int | None = None) -> None:
        """Records the session's progress (and that it was alive now); ``skipped`` grows as rounds find runs done."""
        with self.db:
            self.db.execute(
                "UPDATE sessions SET last_seen = ?, done = ?, failed = ?, skipped = COALESCE(?, skipped) WHERE id = ?",
                (time.time(), done, failed, skipped, session),
            )

    def end_session(self, session: int, status: str) -> None:
        """Records the end of a sweep invocation (``finished`` or ``interrupted``)."""
        now = time.time()
        with self.db:
            self.db.execute(
                "UPDATE sessions SET ended_at = ?, last_seen = ?, status = ? WHERE id = ?", (now, now, status, session)
            )

    def sessions(self) -> list[dict[str, Any]]:
        """Every session, oldest first, as dicts (machine and sweep decoded)."""
        cur = self.db.execute("SELECT * FROM sessions ORDER BY id")
        names = [d[0] for d in cur.description]
        out = []
        for r in cur.fetchall():
            d = dict(zip(names, r, strict=True))
            d["machine"] = json.loads(d.pop("machine_json"))
            d["sweep"] = json.loads(d.pop("sweep_json"))
            out.append(d)
        return out
