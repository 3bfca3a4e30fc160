"""`flocke plot`: the PNGs a run gets, and bad input."""

from __future__ import annotations

import itertools
import sys

import pytest

from flocke.cli import main
from vizdata import flocke_cli, write_synthetic_run

pytest.importorskip("matplotlib")
PNG = b"\x89PNG\r\n\x1a\n"
ALL = {
    "locomotion",
    "course",
    "learning",
    "gate",
    "forward_model",
    "behavior",
    "modulators",
    "signals",
    "spikes",
    "trajectory",
}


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
    assert set(pngs(out)) == {"locomotion", "course", "learning", "gate", "behavior", "signals", "trajectory"}
    assert "no spike windows" in capsys.readouterr().out


def test_a_real_configuration_b_run_gets_its_network_figures(b_runs, tmp_path):
    run, _ = b_runs
    out = tmp_path / "p"
    assert main(["plot", str(run), "--out", str(out), "--dpi", "40"]) == 0
    assert {"locomotion", "gate", "forward_model", "behavior", "spikes", "trajectory"} <= set(pngs(out))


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


def test_trajectory_map_of_a_run_with_scents(b_runs, tmp_path):
    from flocke import flog
    from flocke.config import PlotConfig
    from flocke.viz.plots import render_trajectory
    from flocke.viz.series import from_log
    from flocke.viz.trajectory import thin_indices, trajectory

    s = from_log(flog.read(b_runs[0] / "log.flog"))
    tm = trajectory(s)
    assert len(tm.step) == 200 and tm.labels() and None not in tm.behavior
    assert tm.sources and tm.sources[-1].outcome == "current"
    assert len(tm.found) == sum(src.outcome == "found" for src in tm.sources)
    x0, x1, y0, y1 = tm.extent()
    assert all(x0 < src.x < x1 and y0 < src.y < y1 for src in tm.sources)
    segs = tm.segments()
    assert segs[0][0] == 0 and segs[-1][1] == 199 and all(a[1] == b[0] for a, b in itertools.pairwise(segs))
    assert all(len({tm.behavior[k] for k in range(a, b)}) == 1 for a, b, _ in segs if b > a)
    keep = thin_indices(tm.behavior, 20)
    changes = {k for k in range(1, 200) if tm.behavior[k] != tm.behavior[k - 1]}
    assert changes <= set(keep.tolist()) and keep[0] == 0 and keep[-1] == 199
    png = render_trajectory(tm, PlotConfig(dpi=40), tmp_path / "t.png")
    assert png.read_bytes().startswith(PNG) and png.stat().st_size > 2000
    assert trajectory(from_log(flog.Flog(1, 0, {}))) is None
