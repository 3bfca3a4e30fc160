"""The network at a checkpoint as NeuroML and PyNN: the forms agree, the file reads back, NEST runs it.

A small configuration-B network (365 neurons, 9,155 synapses: the Go2's populations with smaller
pools) keeps the default tests short; the Go2's full network (4,705 neurons, 3.2 M synapses) runs
in the slow test.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from flocke.analysis.network_snapshot import rates_hz, snapshot
from flocke.cli import main

pytest.importorskip("tables")
neuroml = pytest.importorskip("neuroml")

from flocke.analysis import neuroml as nm  # noqa: E402
from flocke.analysis import pynn_export as pe  # noqa: E402

SMALL = ["--set", "brain.snn.neurons_per_channel=2", "--set", "brain.snn.hidden_ratio=0.5", "--set",
         "brain.snn.actor_pool=2", "--set", "brain.snn.critic_neurons=20", "--set", "brain.snn.purkinje_pool=2",
         "--set", "brain.snn.dcn_pool=2"]  # fmt: skip


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("net") / "run"
    subprocess.run([sys.executable, "-m", "flocke", "run", "--config", "B", "--steps", "300", "--seed", "1",
                    "--out", str(out), *SMALL], check=True, capture_output=True)  # fmt: skip
    return out


@pytest.fixture(scope="module")
def snap(small_run):
    return snapshot(small_run, input_steps=30)


@pytest.fixture(scope="module")
def short(small_run):
    """The same network with two steps of input (a small file, quick to read back and validate)."""
    return snapshot(small_run, input_steps=2)


def test_flockes_izhikevich_is_neuromls_izhikevich2007_cell_with_an_offset_current():
    rng = np.random.default_rng(0)
    for a, b, c, d in ((0.02, 0.2, -65.0, 8.0), (0.1, 0.2, -65.0, 2.0), (0.02, 0.25, -55.0, 0.05)):
        p = nm.izhikevich2007(a, b, c, d)
        v, u, current = rng.uniform(-90, 30, 1000), rng.uniform(-20, 20, 1000), rng.uniform(-10, 30, 1000)
        u2 = u - b * p["vr"]  # the 2007 form's recovery variable
        dv_2003 = 0.04 * v * v + 5 * v + 140 - u + current
        dv_2007 = (p["k"] * (v - p["vr"]) * (v - p["vt"]) - u2 + current + p["offset"]) / p["C"]
        np.testing.assert_allclose(dv_2007, dv_2003, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(a * (b * (v - p["vr"]) - u2), a * (b * v - u), rtol=1e-12, atol=1e-12)
        assert p["vpeak"] == 30.0 and p["offset"] == pytest.approx(-b * p["vr"])


def test_the_snapshot_is_the_checkpoints_network_and_replays_the_run(small_run, snap):
    again = snapshot(small_run, input_steps=5, from_start=True)  # the run run again from step 0 to its checkpoint
    assert again.step == snap.step == 300
    for p, q in zip(snap.projections, again.projections, strict=True):
        assert p.name == q.name and np.array_equal(p.w, q.w) and np.array_equal(p.pre_idx, q.pre_idx)
    np.testing.assert_array_equal(again.inputs, snap.inputs[:5])
    assert snap.n == 365 and snap.n_synapses == 9155 and snap.inputs.shape == (30, 365)
    assert np.array_equal(snap.replayed[0], snap.counts[0])  # open loop on the recorded input: the run's first step
    early = snapshot(small_run, step=120, input_steps=3)
    changed = [not np.array_equal(p.w, q.w) for p, q in zip(early.projections, snap.projections, strict=True)]
    assert early.step == 120 and any(changed)


def test_neuroml_export_reads_back_with_the_same_populations_sizes_weights_and_inputs(short, tmp_path):
    snap = short
    path = nm.write(snap, tmp_path / "net.nml.h5")
    for data in (nm.read(path), nm.read_libneuroml(path)):
        assert data["populations"] == {
            p["name"]: (nm.CELL[p["kind"]], p["stop"] - p["start"]) for p in snap.populations
        }
        assert sorted(data["projections"]) == sorted(p.name for p in snap.projections)
        for p in snap.projections:
            got = data["projections"][p.name]
            assert (got["pre"], got["post"]) == (p.pre, p.post)
            np.testing.assert_array_equal(got["pre_idx"], p.pre_idx)
            np.testing.assert_array_equal(got["post_idx"], p.post_idx)
            np.testing.assert_array_equal(got["weight"], (p.current * nm.NAMP_PER_UNIT).astype(np.float32))
    back = nm.to_snapshot(path)
    assert [(p["name"], p["start"], p["stop"], p["kind"]) for p in back.populations] == [
        (p["name"], p["start"], p["stop"], p["kind"]) for p in snap.populations
    ]
    assert back.kinds == snap.kinds and back.tau_syn == snap.tau_syn and back.h_ms == snap.h_ms
    np.testing.assert_allclose(back.inputs, snap.inputs, rtol=1e-6, atol=1e-6)  # float32 in the file
    cell = nm.read(path)["cells"]["flocke_rs"]
    assert (cell["C"], cell["k"], cell["vpeak"], cell["a"], cell["d"]) == ("1pF", "0.04nS_per_mV", "30mV", "0.02per_ms",
                                                                          "8pA")  # fmt: skip


def test_pyneuroml_validates_the_file(short, tmp_path):
    pytest.importorskip("pyneuroml")
    path = nm.write(short, tmp_path / "net.nml.h5")
    ok, text = nm.validate(path)
    assert ok, text
    assert "whole document" in text and "consistent" in text
    broken = tmp_path / "broken.nml.h5"
    shutil.copy(path, broken)
    import tables

    with tables.open_file(str(broken), "a") as h5:
        arr = h5.get_node("/neuroml/network/projection_sensory_to_hidden_e/sensory_to_hidden_e")
        arr[0, 1] = 10_000  # a postsynaptic cell beyond its population
    assert nm.check_tables(broken) == ["projection sensory_to_hidden_e: a postsynaptic cell outside hidden_e (size 73)"]


def test_nest_through_pynn_runs_the_exported_network(snap, tmp_path):
    pytest.importorskip("pyNN")
    pytest.importorskip("nest")
    script, _ = pe.write(snap, tmp_path / "net.py")
    assert script.read_text().startswith('"""A PyNN model of a flocke spiking network')
    nest = pe.run_nest(script)
    flocke = rates_hz(snap.replayed, snap.populations, snap.dt_ms)
    jump = rates_hz(pe.euler_reference(snap, "delta"), snap.populations, snap.dt_ms)
    exp = rates_hz(pe.euler_reference(snap, "exp"), snap.populations, snap.dt_ms)
    seconds = snap.inputs.shape[0] * snap.dt_ms / 1000
    for p in snap.populations:
        name, spikes = p["name"], jump[p["name"]] * (p["stop"] - p["start"]) * seconds
        if spikes >= 30:  # NEST integrates the exported model as the plain Euler reference does
            assert nest[name] == pytest.approx(jump[name], rel=0.15), name
    for name in ("sensory", "purkinje"):  # driven by the recorded input alone: the synapse model does not matter
        assert nest[name] == pytest.approx(flocke[name], rel=0.10)
        assert jump[name] == pytest.approx(exp[name], rel=0.02)
    assert jump["hidden_i"] > 1.2 * exp["hidden_i"]  # the voltage-jump synapse drives recurrent populations harder


def test_export_refuses_bad_network_input(small_run, tmp_path, capsys):
    def err(argv):
        with pytest.raises(SystemExit) as e:
            main(["export", str(small_run), *argv])
        assert e.value.code == 2
        return capsys.readouterr().err

    assert "must end in .nml.h5" in err(["--neuroml", str(tmp_path / "n.nml")])
    assert "must end in .py" in err(["--pynn", str(tmp_path / "n.txt")])
    assert "needs --neuroml or --pynn" in err(["--nwb", str(tmp_path / "a.nwb"), "--step", "10"])
    assert "name at least one of" in err([])
    assert "--step 400: the run's checkpoint stands at step 300" in err(["--pynn", str(tmp_path / "n.py"), "--step",
                                                                         "400"])  # fmt: skip
    assert "--validate needs --neuroml" in err(["--pynn", str(tmp_path / "n.py"), "--validate"])
    assert not any(tmp_path.iterdir())


def test_export_writes_both_from_the_command_line(small_run, tmp_path, capsys):
    rc = main(["export", str(small_run), "--neuroml", str(tmp_path / "n.nml.h5"), "--pynn", str(tmp_path / "n.py"),
               "--input-steps", "4"])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert "365 neurons in 9 populations" in out and "9,155 synapses in 12 projections" in out
    data = np.load(tmp_path / "n.npz")
    assert data["inputs_na"].shape == (4, 365) and int(data["step"]) == 300
    assert json.loads(json.dumps(data["pop_name"].tolist()))[0] == "sensory"


def test_export_into_a_run_being_written_is_refused(small_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(small_run, run)
    holder = subprocess.Popen(  # another writer of the run directory
        [sys.executable, "-c", "import sys, time; from flocke import rundir; "
         "rundir.RunLock(sys.argv[1], 'flocke resume').acquire(); print('held', flush=True); time.sleep(60)", str(run)],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(SystemExit) as e:
            main(["export", str(run), "--pynn", str(run / "net.py"), "--input-steps", "4"])
        err = capsys.readouterr().err
        assert e.value.code == 2 and "is being written by" in err and "flocke resume" in err, err
        assert not (run / "net.py").exists() and not (run / "net.npz").exists()
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.slow
def test_the_go2_network_on_nest(tmp_path_factory):
    """The full Go2 network (4,705 neurons, 3.2 M synapses): export, read back, NEST's rates beside flocke's."""
    pytest.importorskip("pyNN")
    pytest.importorskip("nest")
    out = tmp_path_factory.mktemp("go2") / "run"
    subprocess.run([sys.executable, "-m", "flocke", "run", "--config", "B", "--steps", "1000", "--seed", "1", "--out",
                    str(out)], check=True, capture_output=True)  # fmt: skip
    snap = snapshot(out, input_steps=40)
    assert (snap.n, snap.n_synapses) == (4705, 3218728)
    path = nm.write(snap, out.parent / "net.nml.h5")
    assert nm.read(path)["populations"]["hidden_e"][1] == next(p["stop"] - p["start"] for p in snap.populations
                                                                 if p["name"] == "hidden_e")  # fmt: skip
    script, _ = pe.write(snap, out.parent / "net.py")
    nest = pe.run_nest(script)
    flocke = rates_hz(snap.replayed, snap.populations, snap.dt_ms)
    for name in ("sensory", "purkinje"):
        assert nest[name] == pytest.approx(flocke[name], rel=0.10)
