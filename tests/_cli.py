"""For the tests of bad input and races: in-process `flocke` calls (exit status, output, one line or not) and a
process holding a run directory's lock."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from flocke.cli import main


def cli(capsys, *argv) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``flocke ARGV`` run in this process."""
    capsys.readouterr()
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def one_line(err: str) -> bool:
    """The message is one line, neither a traceback nor an internal error."""
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err and "internal error" not in err


def hold_lock(path: Path) -> subprocess.Popen:
    """A separate process that holds ``path``'s run-directory lock until killed."""
    code = (
        "import sys, time\nfrom flocke import rundir\n"
        f"with rundir.lock({str(path)!r}, 'flocke test-holder'):\n    print('held', flush=True)\n    time.sleep(60)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p
