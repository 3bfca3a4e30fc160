"""Izhikevich neurons: flocke's integrator reproduces a finely integrated reference."""

from __future__ import annotations

import math

import pytest

from flocke.neural.izhikevich import NeuronType, firing_rate

RS = NeuronType(0.02, 0.2, -65.0, 8.0)
FS = NeuronType(0.1, 0.2, -65.0, 2.0)


def reference_rate(kind: NeuronType, current: float) -> float:
    """Plain explicit Euler at 0.1 ms, no refinement."""
    return firing_rate(kind, current, h=0.1, n_fine=1, v_refine=math.inf, dv_refine=math.inf)


@pytest.mark.parametrize("kind", [RS, FS], ids=["RS", "FS"])
@pytest.mark.parametrize("current", [4.0, 6.0, 10.0, 15.0, 20.0, 30.0])
def test_rates_within_5_percent_of_the_0p1ms_reference(kind, current):
    ref = reference_rate(kind, current)
    assert ref > 0
    assert firing_rate(kind, current) == pytest.approx(ref, rel=0.05)


def test_plain_coarse_euler_would_not_be_accurate_enough():
    """The refinement matters: 0.5 ms Euler alone misses FS rates by far more than 5 %."""
    ref = reference_rate(FS, 10.0)
    coarse = firing_rate(FS, 10.0, h=0.5, n_fine=1, v_refine=math.inf, dv_refine=math.inf)
    assert abs(coarse / ref - 1) > 0.1


def test_resting_state_is_silent_and_stable():
    assert firing_rate(RS, 0.0) == 0.0 and firing_rate(FS, 0.0) == 0.0
    assert RS.v_rest == pytest.approx(-70.0)
    v = RS.v_rest
    assert abs(0.04 * v * v + 5 * v + 140 - RS.b * v) < 1e-9


def test_fs_fires_faster_than_rs_and_rates_grow_with_current():
    for i in (5.0, 10.0, 20.0):
        assert firing_rate(FS, i) > firing_rate(RS, i)
    assert firing_rate(RS, 5.0) < firing_rate(RS, 10.0) < firing_rate(RS, 20.0)
