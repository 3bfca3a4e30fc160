"""Reading a sweep's SQLite results store for the dashboard, strictly read-only.

A finished store is opened immutable, so reading it creates no ``-wal`` or ``-shm`` file
beside it; a store whose sweep is still writing (its ``-wal`` file exists) is opened
read-only with its write-ahead log, so the counts include what is not yet checkpointed.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from urllib.parse import quote

WAL_SUFFIX = "-wal"  # the write-ahead log beside a store in WAL mode


def table_counts(path: Path) -> dict | None:
    """Row counts of every table of a results store (read-only; None if unreadable)."""
    live = Path(str(path) + WAL_SUFFIX).exists()  # a sweep still writing: read its WAL too (its files exist)
    uri = f"file:{quote(str(path))}?mode=ro" + ("" if live else "&immutable=1")  # immutable: creates no -wal/-shm
    try:
        con = sqlite3.connect(uri, uri=True, timeout=1.0)
    except sqlite3.Error:
        return None
    try:
        names = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table' ORDER BY name")]
        return {
            n: con.execute(f'SELECT COUNT(*) FROM "{n.replace(chr(34), chr(34) * 2)}"').fetchone()[0] for n in names
        }
    except sqlite3.Error:
        return None
    finally:
        con.close()
