"""PPO's deterministic mode (``ppo.deterministic``): the same run on any x86-64 CPU, not only on this one.

A PPO run is already the same from run to run on one machine (one thread, seeded). Across CPU types
it is not: torch picks its CPU kernels by the instruction set it finds (ATen's AVX2 or AVX-512
vector code, MKL's dispatch by vendor and generation, oneDNN's JIT), and each rounds a little
differently; over 24 policy updates the differences grow into another policy. The deterministic
mode removes those choices before torch starts:

- ``ATEN_CPU_CAPABILITY=default``: ATen's portable (non-vectorised) kernels on every CPU;
- ``MKL_CBWR=COMPATIBLE``: MKL's conditional numerical reproducibility, the code path every
  Intel and compatible CPU runs alike;
- oneDNN off (``torch.backends.mkldnn.enabled = False``), one thread for intra- and inter-op
  work, and ``torch.use_deterministic_algorithms(True)``.

The first two are read when torch dispatches its first operation and when MKL first runs — an
import alone fixes neither, so a worker forked from a process that imported torch (the local
pool's) runs the same deterministic run as a fresh process — and `prepare` comes before the run's
first torch operation. A process in which torch has run already is refused (`DeterminismError`)
rather than run under the kernels it picked: ATen's capability, checked in `configure`, is fixed by
the same first operation that would start MKL. Its cost on one core is
measured by ``benchmarks/bench_ppo_determinism.py`` (docs/benchmarks.md).
"""

from __future__ import annotations

import os
from typing import Any

ENV = {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"}


class DeterminismError(RuntimeError):
    """torch was set up in this process before the deterministic mode could fix its CPU kernels."""


def prepare(deterministic: bool) -> None:
    """Before torch runs its first operation: pins the CPU kernels torch and MKL will use (deterministic mode)."""
    if deterministic:
        os.environ.update(ENV)


def configure(torch: Any, deterministic: bool) -> dict:
    """After torch is imported: one thread, and in deterministic mode the settings above; returns them.

    Raises:
        DeterminismError: (deterministic) torch runs other kernels than the portable ones.
    """
    torch.set_num_threads(1)
    if not deterministic:
        return {"deterministic": False}
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:  # set already (once per process): one thread either way for a single CPU learner
        pass
    torch.backends.mkldnn.enabled = False
    torch.use_deterministic_algorithms(True)
    capability = torch.backends.cpu.get_cpu_capability()
    if capability != "DEFAULT":
        raise DeterminismError(
            f"torch runs its {capability} kernels in this process (it was used before ppo.deterministic could "
            "pin them); run the PPO run in a fresh process"
        )
    return {"deterministic": True, "cpu_capability": capability, **ENV}
