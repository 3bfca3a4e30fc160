"""`flocke.open_sweep`: a sweep's results store as a pandas DataFrame, read without writing anything.

The store (``results.sqlite``, WAL mode) is opened read-only. While a sweep's coordinator
holds it open its ``-wal`` and ``-shm`` files exist and the reader uses them as SQLite's
read-only mode does; once the sweep has ended they are gone, and the file is opened as
immutable, so reading never creates them.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import TYPE_CHECKING

from flocke.analysis.rundata import pandas

if TYPE_CHECKING:
    import pandas as pd

STORE_FILE = "results.sqlite"  # = flocke.experiments.store.STORE_FILE (not imported: it pulls in the sweep code)
RUN_COLUMNS = (
    "name",
    "condition",
    "body",
    "config",
    "terrain",
    "ablation",
    "seed",
    "steps",
    "status",
    "attempts",
    "worker",
    "started_at",
    "finished_at",
    "run_wall_s",
    "error",
)


class SweepError(ValueError):
    """The path holds no readable results store."""


def connect_read_only(path: Path) -> sqlite3.Connection:
    """A read-only connection to a SQLite file that creates no ``-wal``/``-shm`` files beside it."""
    live = path.with_name(path.name + "-wal").exists() or path.with_name(path.name + "-shm").exists()
    mode = "mode=ro" if live else "immutable=1"
    return sqlite3.connect(f"{path.resolve().as_uri()}?{mode}", uri=True, timeout=5.0)


def open_sweep(path: str | Path, summary: bool = True) -> pd.DataFrame:
    """One row per run of a sweep: identity, status, timings and metrics.

    Args:
        path: a sweep directory (holding ``results.sqlite``) or the store itself.
        summary: add every numeric summary field (``summary.json`` as stored) as a column,
            besides the store's indexed metric columns.

    Columns: the store's ``runs`` columns (``name`` … ``error``, see `RUN_COLUMNS`), the
    metric columns (``distance_m``, ``falls``, ``upright_steps``, ``upright_streak``,
    ``actor_competence``, ``pci``, ``scents_found``, ``steps_per_s``), ``run_dir`` (the run's
    directory, which exists once it is done) and, with ``summary``, the remaining numeric
    summary fields.

    Raises:
        SweepError: no results store at ``path``, or it is not a flocke results store.
    """
    pd = pandas()
    p = Path(path)
    store = p if p.is_file() else p / STORE_FILE
    if not store.is_file():
        raise SweepError(f"no results store {str(store)!r}")
    try:
        con = connect_read_only(store)
    except sqlite3.Error as e:
        raise SweepError(f"cannot open {str(store)!r}: {e}") from None
    try:
        cols = [r[1] for r in con.execute("PRAGMA table_info(runs)")]
        if not cols:
            raise SweepError(f"{str(store)!r} has no runs table (not a flocke results store)")
        metric = [c for c in cols if c not in (*RUN_COLUMNS, "key", "session", "queued_at", "config_json")]
        metric = [c for c in metric if c != "summary_json"]
        wanted = [c for c in RUN_COLUMNS if c in cols] + metric + ["summary_json"]
        cur = con.execute(f"SELECT {', '.join(wanted)} FROM runs ORDER BY queued_at, name")
        rows = cur.fetchall()
    except sqlite3.Error as e:
        raise SweepError(f"cannot read {str(store)!r}: {e}") from None
    finally:
        con.close()
    df = pd.DataFrame(rows, columns=wanted)
    blobs = df.pop("summary_json")
    df["run_dir"] = [str(store.parent / n) for n in df["name"]]
    if summary:
        extra: dict[str, list] = {}
        parsed = [json.loads(b) if isinstance(b, str) and b else {} for b in blobs]
        keys = sorted(
            {
                k
                for d in parsed
                for k, v in d.items()
                if isinstance(v, int | float) and not isinstance(v, bool) and k not in df.columns
            }
        )
        for k in keys:
            extra[k] = [d.get(k) for d in parsed]
        if extra:
            df = pd.concat([df, pd.DataFrame(extra, index=df.index)], axis=1)
    return df
