"""PPO's deterministic mode: torch's portable CPU kernels, pinned before torch runs, the same run whatever the CPU."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from flocke.experiments.backends import LocalBackend
from flocke.experiments.runner import run_sweep
from flocke.experiments.store import Store
from flocke.experiments.sweep import Sweep

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"
TINY = ("ppo.n_steps=64", "ppo.batch_size=32", "ppo.n_epochs=2")  # 4 updates in 300 steps
OTHER_CPU = {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"}


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_the_mode_pins_the_portable_kernels_and_refuses_a_torch_that_ran_already():
    ok = _python(
        "import json, os\n"
        "os.environ.update(ATEN_CPU_CAPABILITY='avx2', MKL_CBWR='AVX2')  # what another machine might set\n"
        "from flocke.experiments import ppo_determinism as d\n"
        "d.prepare(True)\n"
        "import torch\n"
        "info = d.configure(torch, True)\n"
        "print(json.dumps({**info, 'det': torch.are_deterministic_algorithms_enabled(),"
        " 'mkldnn': torch.backends.mkldnn.enabled, 'threads': torch.get_num_threads()}))\n"
    )
    assert ok.returncode == 0, ok.stderr
    info = json.loads(ok.stdout.strip().splitlines()[-1])
    assert info == {"deterministic": True, "cpu_capability": "DEFAULT", "ATEN_CPU_CAPABILITY": "default",
                    "MKL_CBWR": "COMPATIBLE", "det": True, "mkldnn": False, "threads": 1}  # fmt: skip
    late = _python(
        "import torch\n"
        "torch.ones(3).exp()  # torch has picked its kernels\n"
        "from flocke.experiments import ppo_determinism as d\n"
        "d.prepare(True)\n"
        "try:\n"
        "    d.configure(torch, True)\n"
        "except d.DeterminismError as e:\n"
        "    print('refused:', e)\n"
    )
    assert late.returncode == 0 and "refused: torch runs its" in late.stdout and "fresh process" in late.stdout


def test_the_pool_gives_a_fresh_processs_deterministic_run(tmp_path):
    """The pool forks its workers from a server that imported torch already: importing fixes no kernel, so a
    deterministic run there is the run of a fresh `flocke run` process."""
    over = (("ppo.n_steps", 64), ("ppo.batch_size", 32), ("ppo.n_epochs", 1), ("ppo.deterministic", True))
    det = Sweep(configs=("ppo",), terrains=("flat",), seeds=(1,), steps=130, overrides=over)
    res = run_sweep(det, tmp_path / "det", LocalBackend(1))
    assert (res.done, res.failed) == (1, 0)
    with Store(tmp_path / "det") as store:
        (row,) = store.runs("done")
    fresh = _bench().one_run(tmp_path, "fresh", 130, 1, True, ("ppo.n_steps=64", "ppo.batch_size=32", "ppo.n_epochs=1"))
    pooled = {k: v for k, v in row.summary.items() if k not in ("wall_s", "steps_per_s")}
    assert hashlib.sha256(json.dumps(pooled, sort_keys=True).encode()).hexdigest()[:16] == fresh["summary_sha"]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_ppo_determinism", BENCH / "bench_ppo_determinism.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_deterministic_runs_ignore_the_cpus_kernel_choice_and_ordinary_ones_do_not(tmp_path):
    """Another CPU type stands in as the instruction sets torch and MKL are told to use (OTHER_CPU)."""
    one = _bench().one_run
    det_here = one(tmp_path, "det-here", 300, 3, True, TINY)
    det_other = one(tmp_path, "det-other", 300, 3, True, TINY, OTHER_CPU)
    assert (det_here["summary_sha"], det_here["policy_sha"]) == (det_other["summary_sha"], det_other["policy_sha"])
    plain_here = one(tmp_path, "plain-here", 300, 3, False, TINY, {"ATEN_CPU_CAPABILITY": "default"})
    plain_other = one(tmp_path, "plain-other", 300, 3, False, TINY, {"ATEN_CPU_CAPABILITY": "avx2"})
    assert plain_here["policy_sha"] != plain_other["policy_sha"]  # the kernels' rounding reaches the policy
