"""The ``--slurm-*`` options of the commands that run sweeps (``flocke ablate``), and the backend they make."""

from __future__ import annotations

import argparse

# flag → SlurmOptions field
FLAGS = {
    "--slurm-partition": "partition",
    "--slurm-time": "time",
    "--slurm-cpus-per-task": "cpus_per_task",
    "--slurm-mem": "mem",
    "--slurm-account": "account",
    "--slurm-qos": "qos",
}


def add_slurm_options(p: argparse.ArgumentParser) -> None:
    """Adds the SLURM options (used with ``--backend slurm``) to a sweep command's parser."""
    g = p.add_argument_group("SLURM (with --backend slurm; --workers is the job array's parallelism)")
    g.add_argument("--slurm-partition", metavar="NAME", help="partition (default: the cluster's default)")
    g.add_argument("--slurm-time", metavar="TIME", help="time limit of one run, e.g. 30, 1:00:00, 1-00:00:00 (1:00:00)")
    g.add_argument("--slurm-cpus-per-task", type=int, metavar="N", help="CPUs per run (default 1; a run is one thread)")
    g.add_argument("--slurm-mem", metavar="MEM", help="memory per run, e.g. 2G (default: the partition's)")
    g.add_argument("--slurm-account", metavar="NAME", help="sbatch --account")
    g.add_argument("--slurm-qos", metavar="NAME", help="sbatch --qos")
    g.add_argument(
        "--slurm-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other sbatch option, e.g. constraint=avx2 (repeatable)",
    )


def given(args: argparse.Namespace) -> list[str]:
    """The SLURM flags the command line set."""
    out = [flag for flag, attr in FLAGS.items() if getattr(args, attr_of(flag), None) is not None]
    if getattr(args, "slurm_option", None):
        out.append("--slurm-option")
    return out


def attr_of(flag: str) -> str:
    """The argparse attribute of a flag (``--slurm-mem`` → ``slurm_mem``)."""
    return flag.lstrip("-").replace("-", "_")


def options(args: argparse.Namespace):
    """`flocke.experiments.slurm.SlurmOptions` from the arguments; `UsageError` names a bad value."""
    from flocke.cli import UsageError
    from flocke.experiments.slurm import SlurmOptions

    kw = {
        field: getattr(args, attr_of(flag)) for flag, field in FLAGS.items() if getattr(args, attr_of(flag)) is not None
    }
    extra = []
    for item in args.slurm_option:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise UsageError(f"--slurm-option {item!r}: expected KEY=VALUE, e.g. constraint=avx2")
        extra.append((key.strip(), value.strip()))
    for flag, field in FLAGS.items():  # one at a time, so the message names the flag
        if field in kw:
            try:
                SlurmOptions(**{field: kw[field]}).check()
            except ValueError as e:
                raise UsageError(f"{flag}: {e}") from None
    opts = SlurmOptions(**kw, parallelism=args.workers, extra=tuple(extra))
    try:
        opts.check()
    except ValueError as e:
        raise UsageError(f"--slurm-option: {e}" if extra else str(e)) from None
    return opts


def backend(args: argparse.Namespace):
    """A `SlurmBackend` for the arguments, its cluster checked (`BackendError` when it does not answer)."""
    from flocke.experiments.slurm import SlurmBackend
    from flocke.extras import require

    require("submitit", "slurm", "--backend slurm")
    b = SlurmBackend(options(args))
    b.connect()  # before anything is written: a missing cluster or partition is bad input
    return b


def command_args(args: argparse.Namespace) -> list[str]:
    """The SLURM flags of a command line that reruns the sweep."""
    parts: list[str] = []
    for flag in FLAGS:
        value = getattr(args, attr_of(flag), None)
        if value is not None:
            parts += [flag, str(value)]
    for item in getattr(args, "slurm_option", []) or []:
        parts += ["--slurm-option", item]
    return parts
