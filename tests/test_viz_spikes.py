"""Spike windows: parsing, population rates against hand counts, rate traces, thinning."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.viz import spikes as spk
from vizdata import SPIKE_WINDOW


def window(**changes) -> spk.SpikeWindow:
    return spk.from_payload({"step": 1000, **SPIKE_WINDOW, **changes})


def test_population_rates_match_hand_counts():
    w = window()
    assert w.duration_s == pytest.approx(0.5)
    assert spk.population_counts(w) == {"E0": 20, "I0": 10}
    # 20 spikes / (8 neurons · 0.5 s) = 5 Hz; 10 spikes / (2 neurons · 0.5 s) = 10 Hz
    assert spk.population_rates(w) == pytest.approx({"E0": 5.0, "I0": 10.0})


def test_rate_traces_bin_by_hand():
    # 4 neurons in one population, 10 steps of 10 ms; spikes at steps 0, 1, 2 (bin 0) and 7 (bin 1)
    w = spk.from_payload(
        {
            "step": 0,
            "steps": 10,
            "dt": 0.01,
            "n_neurons": 4,
            "populations": [{"name": "P", "start": 0, "stop": 4, "kind": "E"}],
            "t": [0, 1, 2, 7],
            "i": [0, 1, 2, 3],
        }
    )
    starts, rates = spk.rate_traces(w, bin_s=0.05)
    assert starts == pytest.approx([0.0, 0.05])
    # bin 0: 3 spikes / (4 neurons · 0.05 s) = 15 Hz; bin 1: 1 / (4 · 0.05) = 5 Hz
    assert rates["P"] == pytest.approx([15.0, 5.0])
    # a last bin that is shorter than the others divides by its own width: 7 steps per bin
    starts, rates = spk.rate_traces(w, bin_s=0.07)
    assert starts == pytest.approx([0.0, 0.07])
    assert rates["P"] == pytest.approx([3 / (4 * 0.07), 1 / (4 * 0.03)])
    # the mean over bins weighted by their widths is the window's rate
    assert spk.population_rates(w)["P"] == pytest.approx(4 / (4 * 0.1))


@pytest.mark.parametrize(
    "changes, needle",
    [
        ({"t": [0, 1]}, "times"),
        ({"t": [100, *SPIKE_WINDOW["t"][1:]]}, "outside the window"),
        ({"i": [10, *SPIKE_WINDOW["i"][1:]]}, "outside the network"),
        ({"populations": [{"name": "X", "start": 5, "stop": 11, "kind": "E"}]}, "outside"),
        ({"populations": [{"name": "X", "start": 0, "stop": 4, "kind": "Q"}]}, "kind"),
        ({"steps": 0}, "steps"),
    ],
)
def test_malformed_windows_are_refused(changes, needle):
    with pytest.raises(spk.SpikeWindowError, match=needle):
        window(**changes)


def test_missing_keys_are_named():
    with pytest.raises(spk.SpikeWindowError, match="n_neurons"):
        spk.from_payload({k: v for k, v in SPIKE_WINDOW.items() if k != "n_neurons"} | {"step": 0})


def test_thin_keeps_at_most_the_limit_evenly():
    w = window()
    assert len(spk.thin(w, 100)) == w.n_spikes
    keep = spk.thin(w, 6)
    assert len(keep) == 6 and keep[0] == 0 and keep[-1] == w.n_spikes - 1
    assert np.all(np.diff(keep) > 0)
