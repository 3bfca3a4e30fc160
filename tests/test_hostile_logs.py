"""Logs and checkpoints written to hurt: what the writer writes reads back, every count, index and step a
frame carries is checked against what a run can hold before anything is allocated or looped over, and a
checkpoint whose state is not finite or not of the run's types is refused before anything is rewritten."""

from __future__ import annotations

import json

import pytest

from flocke import flog
from flocke.configure import resolve
from flocke.run_contract import log_meta, make_env


@pytest.mark.parametrize("body", ["go2", "bommel", "hexapod"])
def test_the_reader_reads_back_every_header_field_the_writer_writes(tmp_path, body):
    cfg = resolve("A", **{"body.name": body, "steps": 100})
    meta = log_meta(cfg, make_env(cfg))
    with flog.FlogWriter(tmp_path / "log.flog", meta):
        pass
    log = flog.read(tmp_path / "log.flog")
    assert log.problems == []
    assert log.meta == json.loads(json.dumps(meta))
