"""`flocke plot`: the PNGs a run gets, and bad input."""

from __future__ import annotations

import sys

import pytest

from flocke.cli import main
from vizdata import flocke_cli, write_synthetic_run

pytest.importorskip("matplotlib")
PNG = b"\x89PNG\r\n\x1a\n"
ALL = {"locomotion", "gate", "forward_model", "behavior", "modulators", "signals", "spikes", "trajectory"}


def pngs(d):
    return {p.stem: p for p in d.glob("*.png")}


def test_every_figure_of_a_full_log(synthetic_run, tmp_path, capsys):
    out = tmp_path / "plots"
    assert main(["plot", str(synthetic_run), "--out", str(out), "--dpi", "50"]) == 0
    files = pngs(out)
    assert set(files) == ALL
    for p in files.values():
        data = p.read_bytes()
        assert data.startswith(PNG) and len(data) > 2000, p
    assert not list(out.glob(".*"))  # no temporary files left
    assert "spikes.png" in capsys.readouterr().out


def test_a_real_run_gets_its_figures_and_a_note_for_the_missing_raster(short_run, tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["plot", str(short_run), "--out", str(out), "--dpi", "50"]) == 0
    assert set(pngs(out)) == {"locomotion", "gate", "behavior", "signals", "trajectory"}
    assert "no spike windows" in capsys.readouterr().out


def test_a_real_configuration_b_run_gets_its_network_figures(tmp_path):
    from vizdata import real_run

    run = real_run(tmp_path / "b", 1200, "--config", "B")
    out = tmp_path / "p"
    assert main(["plot", str(run), "--out", str(out), "--dpi", "40"]) == 0
    assert {"locomotion", "gate", "forward_model", "behavior", "spikes"} <= set(pngs(out))


def test_default_out_dir_and_spike_window_choice(tmp_path, capsys):
    run = write_synthetic_run(tmp_path / "r", steps=2000, spikes=2)
    assert main(["plot", str(run), "--dpi", "40", "--spike-window", "0"]) == 0
    assert "spikes" in pngs(run / "plots")
    assert main(["plot", str(run), "--out", str(tmp_path / "q"), "--dpi", "40", "--spike-window", "5"]) == 0
    assert "spikes" not in pngs(tmp_path / "q")
    assert "out of range" in capsys.readouterr().out


def test_a_log_still_being_written_is_plotted(tmp_path):
    run = write_synthetic_run(tmp_path / "r", steps=3000, spikes=0, summary=False)
    log = run / "log.flog"
    log.write_bytes(log.read_bytes()[:-7])  # cut inside the last frame
    r = flocke_cli("plot", str(run), "--dpi", "40")
    assert r.returncode == 0, r.stderr
    assert "ends inside a frame" in r.stdout
    assert {"locomotion", "behavior"} <= set(pngs(run / "plots"))


@pytest.mark.parametrize("case", ["missing", "not a run", "file as out", "bad dpi"])
def test_bad_input_exits_2(case, tmp_path, synthetic_run):
    args = {
        "missing": [str(tmp_path / "nope")],
        "not a run": [str(tmp_path)],
        "file as out": [str(synthetic_run), "--out", str(synthetic_run / "config.json")],
        "bad dpi": [str(synthetic_run), "--dpi", "0"],
    }[case]
    r = flocke_cli("plot", *args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_without_matplotlib_it_says_how_to_get_it(monkeypatch, synthetic_run, tmp_path, capsys):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(SystemExit) as e:
        main(["plot", str(synthetic_run), "--out", str(tmp_path / "x")])
    assert e.value.code == 2
    assert "flocke[viz]" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
