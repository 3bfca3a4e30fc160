"""The results store of a sweep directory: one SQLite file, ``results.sqlite``, in WAL mode.

One row per run, keyed by the SHA-256 of its resolved configuration, with its status
(queued → running → done | failed), timings, error text, the summary as JSON and the
headline metrics as indexed columns; one row per sweep session (an invocation of
``flocke ablate``) with its command, machine and wall time. Only the sweep's coordinator
process writes; ``flocke report`` and other readers may read while it runs.
"""

from __future__ import annotations

import json
import math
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
_ROW_TYPES = {"key": str, "name": str, "condition": str, "body": str, "config": str, "terrain": str,
              "ablation": str, "seed": int, "steps": int, "status": str, "attempts": int}  # fmt: skip


class StoreError(ValueError):
    """A file is not a readable flocke results store (the message names why)."""


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def read_store(directory: str | Path) -> tuple[list[RunRow], list[dict[str, Any]], list[str]]:
    """The runs and sessions of a sweep's store, read only: nothing is created or written (not even the
    schema, a ``-wal`` or a ``-shm`` file), also while a sweep writes it.

    Returns:
        (runs in queue order, sessions oldest first, notes naming each row left out and why).

    Raises:
        StoreError: the file is empty, not SQLite, or lacks the tables and columns of a store.
    """
    from urllib.parse import quote

    path = Path(directory) / STORE_FILE
    try:
        size = path.stat().st_size
    except OSError as e:
        raise StoreError(f"cannot read {path}: {e.strerror or e}") from None
    if size == 0:
        raise StoreError(f"{path} is empty (not a results store)")
    live = Path(str(path) + "-wal").exists()  # a sweep still writing: read its WAL too
    uri = f"file:{quote(str(path))}?mode=ro" + ("" if live else "&immutable=1")
    try:
        db = sqlite3.connect(uri, uri=True, timeout=5.0)
    except sqlite3.Error as e:
        raise StoreError(f"cannot open {path}: {e}") from None
    try:
        try:
            cols = {t: {r[1] for r in db.execute(f"PRAGMA table_info({t})")} for t in ("runs", "sessions")}
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{path} is not a results store ({e})") from None
        for t, need in (("runs", set(_ROW_FIELDS)), ("sessions", {"id", "machine_json", "sweep_json"})):
            missing = sorted(need - cols[t])
            if missing:
                raise StoreError(f"{path} is not a flocke results store (table {t} lacks {', '.join(missing[:3])})")
        notes: list[str] = []
        runs = []
        for r in db.execute(f"SELECT {', '.join(_ROW_FIELDS)} FROM runs ORDER BY queued_at, name"):
            row = dict(zip(_ROW_FIELDS, r, strict=True))
            bad = [k for k, tp in _ROW_TYPES.items() if not isinstance(row[k], tp) or isinstance(row[k], bool)]
            if bad:
                notes.append(f"left out run {row.get('name')!r}: its {bad[0]} is not a {_ROW_TYPES[bad[0]].__name__}")
                continue
            runs.append(RunRow(*r))
        cur = db.execute("SELECT * FROM sessions ORDER BY id")
        names = [d[0] for d in cur.description]
        sessions = []
        for r in cur.fetchall():
            d = dict(zip(names, r, strict=True))
            for k in ("machine", "sweep"):
                try:
                    v = json.loads(d.pop(f"{k}_json") or "{}")
                except (TypeError, ValueError):
                    v = {}
                d[k] = v if isinstance(v, dict) else {}
            times = [d.get(k) for k in ("started_at", "ended_at", "last_seen")]
            if not _number(times[0]) or not all(t is None or _number(t) for t in times[1:]):
                notes.append(f"left out session {d.get('id')!r}: its times are not numbers")
                continue
            sessions.append(d)
        return runs, sessions, notes
    except sqlite3.DatabaseError as e:
        raise StoreError(f"{path} cannot be read ({e})") from None
    finally:
        db.close()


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
