"""Configurations as the brain composes them: A keeps the SNN silent, B hands control to the actor."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.configure import resolve
from flocke.train import Run


class _Null:
    def write(self, *a):
        pass

    def flush(self):
        pass


@pytest.fixture(scope="module")
def b_run():
    run = Run(resolve("B", None, steps=10**9, **{"log.stats_every": 10**9}), None)
    ws = []
    for _ in range(6):
        run.advance(run.step + 500, _Null())
        ws.append(run.brain.gate.w)
    return run, ws


def test_a_has_a_present_but_silent_network_and_no_actor():
    run = Run(resolve("A", None, steps=10**9), None)
    net = run.brain.neural.net
    v0 = net.v.copy()
    run.advance(300, _Null())
    assert net.n > 4000 and net.n_synapses > 10**6  # present
    np.testing.assert_array_equal(net.v, v0)  # silent: never driven
    assert run.brain.gate.w == 0.9 and run.brain.cerebellum is None
    assert run.brain.behavior == "walk"


def test_b_moves_w_cpg_from_its_maximum_toward_the_floor(b_run):
    run, ws = b_run
    # w(v_actor = 0) = 0.81: the actor earns control (the behavior layer's stops make it ebb and flow)
    assert min(ws) < 0.5 and max(ws[2:]) < 0.75
    assert np.mean([run.brain.gate.cfg.w_max - w for w in ws]) / 0.5 > 0.5
    assert run.metrics.falls == 0 and run.metrics.max_distance > 1.0


def test_b_network_is_active_and_the_actor_commands_every_joint(b_run):
    run, _ = b_run
    stats = run.brain.neural.window_stats()
    rates = stats["rates_hz"]
    for pop in ("sensory", "hidden_e", "hidden_i", "actor_e", "critic_e", "purkinje", "dcn"):
        assert 0.5 < rates[pop] < 100, (pop, rates[pop])
    assert np.count_nonzero(run.brain.neural.m_actor) == 12


def test_b_babbles_first_then_walks(b_run):
    run, _ = b_run
    # still inside the first 7,000 steps: babbling is the locomotion behavior, unless a stimulus pre-empts it
    assert 0 < run.behavior_steps["motor_babbling"] <= 3000
    assert run.brain.babbling.active()
    assert set(run.behavior_steps) - {"motor_babbling"}  # the planner did react to the world


def test_babbling_that_yields_to_balance_goes_quiet_and_counts_its_ticks(b_run):
    run = Run(resolve("B", None, steps=10**9, **{"brain.babbling.yield_upright": 1.0, "log.stats_every": 10**9}), None)
    run.advance(200, _Null())
    brain = run.brain
    tipping = brain.vestibular.upright < 1.0  # below 1.0 babbling always yields: every tick once the body moves
    assert brain.babbling.yields > 150 and brain.babbling.active()
    assert (brain.motor.noise is None) == tipping
    assert run.summary(1.0, 200)["babbling_yield_ticks"] == brain.babbling.yields
    default, _ = b_run
    assert "babbling_yield_ticks" not in default.summary(1.0, default.step) and default.brain.babbling.yields == 0
