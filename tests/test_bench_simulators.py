"""Smoke test of the three-simulator benchmark on a thinned B network (benchmarks/bench_simulators.py).

Besides running end to end, it checks what makes the benchmark's comparison mean something:
Brian2 with flocke's equations reproduces flocke's plain-Euler run, and NEST reproduces
Brian2 run with NEST's delta synapses — so a difference between NEST and flocke is the
synapse model, not a mistake in the replay.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("brian2")
pytest.importorskip("nest")

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_simulators.py"


def _bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCH), *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def result() -> dict:
    p = _bench(
        "--bio-seconds", "0.25", "--warmup", "100", "--brian2-device", "numpy",
        "--set", "brain.snn.connectivity=0.1",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout[p.stdout.index("{") :])


@pytest.mark.slow  # the fixture runs three simulators on one network: half a minute
def test_every_simulator_ran_both_plasticity_modes(result):
    for mode in ("plasticity_off", "plasticity_on"):
        res = result["results"][mode]
        keys = ["flocke-euler", "flocke", "nest-open-loop", "brian2-numpy"]
        for key in keys + (["nest-closed-loop"] if mode == "plasticity_off" else []):
            assert res[key]["wall_s"] > 0
            assert res[key]["spikes_per_neuron"] > 0.1, (mode, key)
    assert "brian2-numpy-delta" in result["results"]["plasticity_off"]
    assert result["network"]["plastic_synapses"] > 0


@pytest.mark.slow  # the fixture runs three simulators on one network: half a minute
def test_brian2_with_flockes_equations_reproduces_flocke(result):
    for mode in ("plasticity_off", "plasticity_on"):
        a = result["results"][mode]["brian2-numpy"]["agreement_with_flocke_euler"]
        assert a["total_ratio"] == pytest.approx(1.0, abs=0.02)
        assert a["share_within_tolerance"] >= 0.98


@pytest.mark.slow  # the fixture runs three simulators on one network: half a minute
def test_nest_reproduces_brian2_with_nests_synapse_model(result):
    a = result["results"]["plasticity_off"]["nest-closed-loop"]["agreement_with_brian2_delta"]
    assert a["total_ratio"] == pytest.approx(1.0, abs=0.08)
    assert a["pearson_r"] >= 0.9


def test_bad_input_is_one_line_and_exit_2():
    p = _bench("--simulators", "flocke,neuron")
    assert p.returncode == 2 and "neuron" in p.stderr and "Traceback" not in p.stderr
    p = _bench("--bio-seconds", "0.05", "--warmup", "1", "--set", "brain.snn.connectivity=7")
    assert p.returncode == 2 and "connectivity" in p.stderr and "Traceback" not in p.stderr
