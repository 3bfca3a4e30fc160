"""`flocke export --nwb`: the file read back with pynwb against the run, nwbinspector's verdict, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flocke
from flocke.cli import main

pynwb = pytest.importorskip("pynwb")
nwbinspector = pytest.importorskip("nwbinspector")


@pytest.fixture(scope="module")
def exported(b_runs, tmp_path_factory):
    """Both B runs exported: {name: (RunData, path of the .nwb)}."""
    out = {}
    for run_dir in b_runs:
        path = tmp_path_factory.mktemp("nwb") / f"{run_dir.name}.nwb"
        assert main(["export", str(run_dir), "--nwb", str(path)]) == 0
        out[run_dir.name] = (flocke.open_run(run_dir), path)
    return out


def test_the_file_holds_the_run(exported):
    run, path = exported["plain"]
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        f = io.read()
        units = f.units.to_dataframe()
        n = run.populations["stop"].max()
        assert len(units) == n == 4705
        assert sum(len(t) for t in units["spike_times"]) == len(run.spikes)
        sp = run.spikes
        for k in (int(sp["neuron"].iloc[0]), int(sp["neuron"].iloc[-1])):
            mine = np.sort(sp["time"][sp["neuron"] == k].to_numpy())
            np.testing.assert_allclose(units["spike_times"][k], mine)
        for p in run.populations.itertuples():
            sel = units.iloc[p.start : p.stop]
            assert set(sel["population"]) == {p.name}
            assert set(sel["cell_type"]) == {"excitatory" if p.kind == "E" else "inhibitory"}
        assert units["obs_intervals"][0].tolist() == [[0.0, 1.0]]  # the one window: steps 0–200
        assert f.units.resolution == 0.005

        beh = f.processing["behavior"]
        pos = beh["Position"]["body_position"]
        np.testing.assert_array_equal(pos.data[:], run.physics[["x", "y", "z"]].to_numpy())
        assert pos.rate == pytest.approx(20.0) and pos.starting_time == pytest.approx(0.05)
        np.testing.assert_array_equal(beh["body_velocity"].data[:], run.physics[["vx", "vy", "vz"]].to_numpy())
        np.testing.assert_array_equal(beh["CompassDirection"]["heading"].data[:], run.physics["heading"].to_numpy())
        names = run.joint_names
        for ts, suffix in (("joint_angles", "q"), ("joint_velocities", "dq"), ("joint_torques", "tau")):
            np.testing.assert_array_equal(beh[ts].data[:], run.physics[[f"{j}_{suffix}" for j in names]].to_numpy())
        assert beh["joint_torques"].unit == "N*m" and ", ".join(names) in beh["joint_torques"].description

        epochs = f.intervals["behavior_epochs"].to_dataframe()
        assert set(epochs["behavior"]) == set(run.physics["behavior"].dropna())
        assert (epochs["stop_time"] > epochs["start_time"]).all()
        assert np.allclose(epochs["start_time"].to_numpy()[1:], epochs["stop_time"].to_numpy()[:-1])  # contiguous
        assert len(epochs) == run.summary["behavior_switches"] + 1

        ev = f.intervals["events"].to_dataframe()
        kinds = ev["kind"].value_counts().to_dict()
        assert kinds.get("scent_found", 0) == run.summary["scents_found"]
        assert kinds.get("behavior_switch", 0) == run.summary["behavior_switches"]
        src = f.intervals["scent_sources"].to_dataframe()
        assert len(src) == len(run.scent_sources) and src["outcome"].iloc[-1] == "current"

        notes = json.loads(f.notes)
        assert notes["config"] == json.loads((run.path / "config.json").read_text())
        assert notes["summary"]["distance_m"] == run.summary["distance_m"]
        assert "go2" in f.session_description and f.subject.subject_id == "go2-seed1"


def test_every_spike_when_the_run_recorded_every_spike(exported):
    run, path = exported["all"]
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        units = io.read().units.to_dataframe()
        assert sum(len(t) for t in units["spike_times"]) == len(run.spikes) > 0
        assert units["obs_intervals"][0].tolist() == [[0.0, 10.0]]  # the windows merge into the whole run


@pytest.mark.parametrize("name", ["plain", "all"])
def test_nwbinspector_finds_nothing_critical(exported, name):
    from nwbinspector import Importance, inspect_nwbfile

    _, path = exported[name]
    found = list(inspect_nwbfile(nwbfile_path=str(path)))
    bad = [m for m in found if m.importance in (Importance.CRITICAL, Importance.ERROR, Importance.PYNWB_VALIDATION)]
    assert not bad, [m.message for m in bad]
    assert {m.check_function_name for m in found} <= {"check_experimenter_exists", "check_institution"}


def test_dandis_configuration_finds_nothing_critical_and_no_error(exported):
    from nwbinspector import Importance, inspect_nwbfile, load_config

    _, path = exported["plain"]
    found = list(inspect_nwbfile(nwbfile_path=str(path), config=load_config("dandi")))
    bad = [m for m in found if m.importance in (Importance.CRITICAL, Importance.ERROR, Importance.PYNWB_VALIDATION)]
    assert not bad, [f"{m.check_function_name}: {m.message}" for m in bad]
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        subject = io.read().subject
        assert subject.species == "http://purl.obolibrary.org/obo/NCBITaxon_32630"  # synthetic construct
        assert (subject.subject_id, subject.sex, subject.age) == ("go2-seed1", "U", "P0D")


def test_subject_and_session_metadata_are_settable(b_runs, tmp_path, capsys):
    from nwbinspector import inspect_nwbfile, load_config

    path = tmp_path / "m.nwb"
    rc = main(["export", str(b_runs[0]), "--nwb", str(path), "--subject-id", "bommel-7", "--species",
               "Canis familiaris", "--sex", "O", "--age", "P30D", "--subject-description", "a test animal",
               "--session-id", "s01", "--session-description", "one test session", "--experimenter", "Doe, Jane",
               "--experimenter", "Roe, Rita", "--institution", "Example University", "--lab", "Locomotion",
               ])  # fmt: skip
    assert rc == 0
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        f = io.read()
        s = f.subject
        assert (s.subject_id, s.species, s.sex, s.age, s.description) == (
            "bommel-7",
            "Canis familiaris",
            "O",
            "P30D",
            "a test animal",
        )
        assert (f.session_id, f.session_description, f.institution, f.lab) == (
            "s01",
            "one test session",
            "Example University",
            "Locomotion",
        )
        assert list(f.experimenter) == ["Doe, Jane", "Roe, Rita"]
    assert list(inspect_nwbfile(nwbfile_path=str(path), config=load_config("dandi"))) == []
    for flags, msg in (
        (["--species", "dog"], "--species: species 'dog'"),
        (["--sex", "male"], "--sex: sex 'male'"),
        (["--age", "30 days"], "--age: age '30 days'"),
        (["--subject-id", "a b"], "--subject-id"),
    ):
        with pytest.raises(SystemExit) as e:
            main(["export", str(b_runs[0]), "--nwb", str(tmp_path / "x.nwb"), *flags])
        assert e.value.code == 2 and msg in capsys.readouterr().err
        assert not (tmp_path / "x.nwb").exists()


def test_export_refuses_bad_input(b_runs, tmp_path, capsys):
    run = str(b_runs[0])

    def err(argv):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        out = capsys.readouterr().err
        assert "Traceback" not in out and len(out.strip().splitlines()) == 1
        return out

    assert "no such run directory" in err(["export", str(tmp_path / "nope"), "--nwb", str(tmp_path / "a.nwb")])
    assert "must end in .nwb" in err(["export", run, "--nwb", str(tmp_path / "a.h5")])
    assert "no such directory" in err(["export", run, "--nwb", str(tmp_path / "no" / "a.nwb")])
    (tmp_path / "x.nwb").write_text("keep me")
    assert "exists" in err(["export", run, "--nwb", str(tmp_path / "x.nwb")])
    assert (tmp_path / "x.nwb").read_text() == "keep me"
    assert "name at least one of --nwb" in err(["export", run])
    assert main(["export", run, "--nwb", str(tmp_path / "x.nwb"), "--force"]) == 0
    assert (tmp_path / "x.nwb").read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    assert not list(tmp_path.glob(".*partial*"))


def test_without_pynwb_it_says_how_to_get_it(b_runs, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(__import__("sys").modules, "pynwb", None)
    with pytest.raises(SystemExit) as e:
        main(["export", str(b_runs[0]), "--nwb", str(tmp_path / "a.nwb")])
    assert e.value.code == 2 and "flocke[nwb]" in capsys.readouterr().err
    assert not (tmp_path / "a.nwb").exists()
