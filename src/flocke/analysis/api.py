"""`flocke.run`: a training run from Python, writing the same run directory as ``flocke run``."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flocke.analysis.rundata import RunData, open_run
from flocke.config import RunConfig
from flocke.configure import resolve, validate


def _out_dir(path: Path, force: bool) -> Path:
    if path.exists() and not path.is_dir():
        raise ValueError(f"output path {str(path)!r} exists and is not a directory")
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise ValueError(f"output directory {str(path)!r} is not empty (pass force=True to overwrite)")
        shutil.rmtree(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


def run(
    config: RunConfig | str | None = None,
    out: str | Path | None = None,
    *,
    config_file: str | Path | None = None,
    force: bool = False,
    progress: Callable[[int, dict], None] | None = None,
    **overrides: Any,
) -> RunData:
    """Trains one run into a run directory and opens it (`flocke.open_run`).

    The directory holds what ``flocke run`` writes: ``config.json``, ``log.flog``,
    ``summary.json`` and ``checkpoint.msgpack``; the same configuration and seed give the
    same bytes as the command line.

    Args:
        config: a resolved `RunConfig`, or a preset name (``A``, ``B``, ``C``, ``ppo``; None =
            the default) resolved with ``config_file`` and ``overrides``.
        out: the run directory (default: ``runs/<body>-<config><1|2>-s<seed>-<time>``, as the CLI).
        config_file: TOML or JSON overrides (with a preset name only).
        force: replace a non-empty ``out``.
        progress: called every few hundred steps with (step, {"distance", "falls"}).
        **overrides: dotted settings (``steps=2000``, ``seed=7``, ``**{"brain.snn.record_all_spikes": True}``).

    Raises:
        flocke.config.ConfigError: an invalid setting.
        ValueError: ``out`` is not an empty directory (without ``force``), or overrides
            were given together with a `RunConfig`.
        flocke.extras.MissingExtra: the PPO baseline without the ``ppo`` extra.
    """
    from flocke.learners import train

    if isinstance(config, RunConfig):
        if overrides or config_file is not None:
            raise ValueError("overrides and config_file apply to a preset name, not to a resolved RunConfig")
        cfg = validate(config)
    else:
        cfg = resolve(config, config_file, **overrides)
    if cfg.config == "ppo":
        from flocke.experiments.ppo import check_available

        check_available()
    if out is None:
        from flocke.rundir import default_run_dir

        out = default_run_dir(cfg)
    path = _out_dir(Path(out), force)
    try:
        train(cfg, path, progress=progress)
    except BaseException:
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
        raise
    return open_run(path)
